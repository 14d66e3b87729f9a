"""objects stage of grasp-type-bench."""
