"""perception stage of grasp-type-bench."""
