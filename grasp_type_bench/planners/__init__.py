"""planners stage of grasp-type-bench."""
