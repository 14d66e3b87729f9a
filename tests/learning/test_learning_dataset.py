"""Grasp dataset files and the paper's training-set composition."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from learning_synth import synthetic_dataset

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import (
    GraspDataset,
    compose_training_set,
    load_dataset,
)
from grasp_type_bench.learning.errors import DatasetError, InsufficientDataError


def test_save_load_round_trip_without_pickle(tmp_path: Path) -> None:
    ds = synthetic_dataset(n_per_type=30, grids=True)
    path = ds.save(tmp_path / "d.npz")
    with np.load(path, allow_pickle=False) as raw:  # raises if anything needs pickle
        assert int(raw["schema_version"]) == 1
    back = GraspDataset.load(path)
    assert len(back) == 60 and back.protocol_hash == "synthetic"
    for name in ("theta", "planned_type", "executed_type", "label", "grids"):
        np.testing.assert_array_equal(getattr(back, name), getattr(ds, name))
    assert back.features is None
    np.testing.assert_array_equal(back.extras["object_id"], ds.extras["object_id"])


def test_execution_protocol_round_trips_and_survives_concatenation(tmp_path: Path) -> None:
    ds = synthetic_dataset(n_per_type=20)
    assert ds.execution_protocol is None  # built by hand: unknown
    executed = {"arm": True, "physics": {"timestep": 0.004}, "trial": {"hold_time": 0.3}}
    tagged = dataclasses.replace(ds, execution_protocol=executed)
    back = GraspDataset.load(tagged.save(tmp_path / "d.npz"))
    assert back.execution_protocol == executed
    assert GraspDataset.load(ds.save(tmp_path / "old.npz")).execution_protocol is None
    # subsets and the paper's training set keep it; shards without one (older files) do not count
    assert tagged.subset([0, 1]).execution_protocol == executed
    assert compose_training_set(tagged, k=3).execution_protocol == executed
    both = GraspDataset.concatenate([tagged.subset([0, 1]), ds.subset([2, 3])])
    assert both.execution_protocol == executed
    other = dataclasses.replace(ds, execution_protocol={**executed, "arm": False})
    with pytest.raises(DatasetError, match="different execution protocols"):
        GraspDataset.concatenate([tagged, other])
    with pytest.raises(DatasetError, match="not JSON-serialisable"):
        dataclasses.replace(ds, execution_protocol={"x": object()})
    with pytest.raises(DatasetError, match="must be a dict"):
        dataclasses.replace(ds, execution_protocol="v1")  # type: ignore[arg-type]


def test_directory_of_shards_loads_in_name_order(tmp_path: Path) -> None:
    ds = synthetic_dataset(n_per_type=20)
    ds.subset(np.arange(0, 25)).save(tmp_path / "shard-000.npz")
    ds.subset(np.arange(25, 40)).save(tmp_path / "shard-001.npz")
    back = load_dataset(tmp_path)
    np.testing.assert_array_equal(back.theta, ds.theta)
    np.testing.assert_array_equal(back.features, ds.features)


def test_shards_of_different_protocols_are_refused(tmp_path: Path) -> None:
    synthetic_dataset(n_per_type=5, protocol_hash="aaa").save(tmp_path / "a.npz")
    synthetic_dataset(n_per_type=5, protocol_hash="bbb").save(tmp_path / "b.npz")
    with pytest.raises(DatasetError, match="collected under different protocols: 'aaa' and 'bbb'"):
        load_dataset(tmp_path)


def test_schema_errors(tmp_path: Path) -> None:
    ds = synthetic_dataset(n_per_type=5)
    path = ds.save(tmp_path / "d.npz")
    with np.load(path) as raw:
        arrays = {k: raw[k] for k in raw.files}
    arrays["schema_version"] = np.array(99)
    np.savez(tmp_path / "v99.npz", **arrays)
    with pytest.raises(
        DatasetError, match="has dataset schema version 99; this grasp-type-bench reads version 1"
    ):
        GraspDataset.load(tmp_path / "v99.npz")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(DatasetError, match="is not a grasp dataset file"):
        GraspDataset.load(tmp_path / "other.npz")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="no grasp dataset shards"):
        load_dataset(tmp_path / "empty")


def test_validation_messages() -> None:
    with pytest.raises(DatasetError, match=r"theta must have shape \(N, 14\); got \(3, 13\)"):
        GraspDataset(
            np.zeros((3, 13)), np.zeros(3), np.zeros(3), np.zeros(3), features=np.zeros((3, 15))
        )
    with pytest.raises(DatasetError, match="needs features"):
        GraspDataset(np.zeros((3, 14)), np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(DatasetError, match="planned_type holds codes"):
        GraspDataset(
            np.zeros((2, 14)),
            np.array([0, 7]),
            np.zeros(2),
            np.zeros(2),
            features=np.zeros((2, 15)),
        )


def test_composition_is_k_successes_and_2k_failures_per_type() -> None:
    ds = synthetic_dataset(n_per_type=150, seed=1)
    train = compose_training_set(ds, k=20, seed=0)
    assert len(train) == 120
    src = train.extras["source_index"]
    assert len(set(src.tolist())) == 120  # no row twice
    for t in GraspType:
        rows = train.planned_type == int(t)
        assert rows.sum() == 60
        assert train.label[rows].sum() == 20
        np.testing.assert_array_equal(ds.planned_type[src[rows]], int(t))
    np.testing.assert_array_equal(train.theta, ds.theta[src])
    np.testing.assert_array_equal(train.label, ds.label[src])
    again = compose_training_set(ds, k=20, seed=0)
    np.testing.assert_array_equal(again.extras["source_index"], src)
    other = compose_training_set(ds, k=20, seed=1)
    assert not np.array_equal(other.extras["source_index"], src)
    small = compose_training_set(ds, k=5, failure_ratio=3, seed=0)
    assert len(small) == 2 * (5 + 15)


def test_composition_names_every_shortfall() -> None:
    ds = synthetic_dataset(n_per_type=40, seed=0)
    (ps, pf), (ws, wf) = ds.counts(GraspType.PRECISION), ds.counts(GraspType.POWER)
    with pytest.raises(InsufficientDataError) as info:
        compose_training_set(ds, k=20)
    assert str(info.value) == (
        "not enough data to compose the training set ("
        f"precision: need 20 successes and 40 failures, have {ps} successes and {pf} failures; "
        f"power: need 20 successes and 40 failures, have {ws} successes and {wf} failures). "
        "Collect more trials or lower k."
    )
