"""Shared constants of the objects tests."""

from __future__ import annotations

from grasp_type_bench.objects import CoacdParams

#: Decomposition parameters for tests that exercise the cache mechanics, not hull quality
#: (about 1 s per scan instead of 5-20 s).
CHEAP = CoacdParams(
    threshold=0.3,
    max_convex_hull=-1,
    preprocess_resolution=20,
    resolution=200,
    mcts_nodes=4,
    mcts_iterations=8,
    mcts_max_depth=1,
    merge=False,
)
