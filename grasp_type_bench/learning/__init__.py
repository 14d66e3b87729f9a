"""learning stage of grasp-type-bench."""
