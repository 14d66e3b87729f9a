"""bench stage of grasp-type-bench."""
