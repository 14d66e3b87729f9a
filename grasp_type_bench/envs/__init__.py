"""envs stage of grasp-type-bench."""
