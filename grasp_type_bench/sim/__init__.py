"""sim stage of grasp-type-bench."""
