"""One exception hierarchy: one protocol-mismatch class for every stage, typed errors that carry
their values (no message parsing)."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import grasp_type_bench
from grasp_type_bench import bench, learning
from grasp_type_bench.bench import errors as bench_errors
from grasp_type_bench.errors import (
    ConfigError,
    GraspTypeBenchError,
    ObjectSettleError,
    ProtocolMismatchError,
)
from grasp_type_bench.learning import errors as learning_errors
from grasp_type_bench.sim import constants as C


def test_one_protocol_mismatch_error_for_bench_and_learning() -> None:
    assert bench_errors.ProtocolMismatchError is ProtocolMismatchError
    assert learning_errors.ProtocolMismatchError is ProtocolMismatchError
    assert bench.ProtocolMismatchError is learning.ProtocolMismatchError
    assert grasp_type_bench.ProtocolMismatchError is ProtocolMismatchError
    assert issubclass(ProtocolMismatchError, ConfigError)
    # a model's mismatch is caught by the bench's name, and a store's by the learning one's
    with pytest.raises(bench_errors.ProtocolMismatchError):
        raise learning_errors.ProtocolMismatchError("model trained under another protocol")
    with pytest.raises(learning_errors.ProtocolMismatchError):
        raise bench_errors.ProtocolMismatchError("results of another protocol")


def test_an_object_that_does_not_settle_raises_a_typed_error_with_its_id() -> None:
    env = gym.make("GraspTypeFloating-v0", object_ids=["builtin/box_cube"])
    try:
        off_table = np.eye(4)
        off_table[:3, 3] = [1.5, 0.0, C.TABLE_TOP_Z + 0.1]
        with pytest.raises(ObjectSettleError) as info:
            env.reset(seed=0, options={"object": "builtin/box_cube", "pose": off_table})
        err = info.value
        assert isinstance(err, GraspTypeBenchError)
        assert err.object_id == "builtin/box_cube" and err.placements == 1
        assert err.physics == "v2" and err.problem.startswith("it left the table")
        assert str(err).startswith(
            "object 'builtin/box_cube' did not come to rest on the table under physics "
            "protocol 'v2' after 1 placement(s): it left the table (object at "
        )
        # workers send it to the parent process: it pickles with its attributes
        back = pickle.loads(pickle.dumps(err))
        assert (back.object_id, back.problem, str(back)) == (err.object_id, err.problem, str(err))
        _obs, info_ok = env.reset(seed=0)  # the next reset works
        assert info_ok["object_id"] == "builtin/box_cube"
    finally:
        env.close()
