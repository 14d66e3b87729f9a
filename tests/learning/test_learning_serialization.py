"""Model files: round trip, no pickle, schema and protocol-hash checks."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from learning_synth import synthetic_dataset

from grasp_type_bench.grasp_types import GraspType
from grasp_type_bench.learning.dataset import compose_training_set
from grasp_type_bench.learning.errors import (
    ModelFileError,
    ModelNotFoundError,
    ProtocolMismatchError,
)
from grasp_type_bench.learning.inference import infer_grasp
from grasp_type_bench.learning.models import GraspModelConfig
from grasp_type_bench.learning.serialization import load_models, save_models
from grasp_type_bench.learning.training import train_models


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory):
    ds = synthetic_dataset(n_per_type=80, seed=6, grids=True, protocol_hash="abc123")
    models = train_models(ds, GraspModelConfig(k=10, prior_on="all"))
    path = save_models(models, tmp_path_factory.mktemp("model") / "model.npz")
    return ds, models, path


def test_round_trip_gives_identical_predictions(trained) -> None:
    ds, models, path = trained
    back = load_models(path)
    train = compose_training_set(ds, k=10)
    np.testing.assert_array_equal(back.features(train), models.features(train))
    feats = models.features(train)
    for t in GraspType:
        a, b = models.type_models[t], back.type_models[t]
        np.testing.assert_array_equal(
            a.success_probability(feats, train.theta), b.success_probability(feats, train.theta)
        )
        np.testing.assert_array_equal(a.log_prior(train.theta), b.log_prior(train.theta))
    np.testing.assert_array_equal(back.type_free.coef, models.type_free.coef)
    assert back.config == models.config and back.protocol_hash == "abc123"
    assert back.metadata["source_index"] == models.metadata["source_index"]
    p1 = infer_grasp(models.type_models, feats[0], train.theta[0])
    p2 = infer_grasp(back.type_models, feats[0], train.theta[0])
    np.testing.assert_array_equal(p1.best.theta, p2.best.theta)


def test_file_is_plain_arrays(trained) -> None:
    _, _, path = trained
    with np.load(path, allow_pickle=False) as data:
        for key in data.files:
            assert data[key].dtype != object
        meta = json.loads(str(data["meta.json"]))
    assert meta["schema"] == "grasp_type_bench.grasp_model" and meta["schema_version"] == 1
    assert meta["type_models"] == ["precision", "power"]


def _rewrite(path: Path, dest: Path, **changes) -> Path:
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["meta.json"]))
    meta.update(changes)
    arrays["meta.json"] = np.array(json.dumps(meta))
    np.savez(dest, **arrays)
    return dest


def test_schema_version_mismatch_is_a_clear_error(trained, tmp_path: Path) -> None:
    _, _, path = trained
    bad = _rewrite(path, tmp_path / "v2.npz", schema_version=2)
    with pytest.raises(ModelFileError) as info:
        load_models(bad)
    assert str(info.value) == (
        f"{bad} has model schema version 2; this grasp-type-bench reads version 1. "
        "Retrain the model with `grasp-type-bench train`."
    )


def test_protocol_hash_mismatch_is_a_clear_error(trained) -> None:
    _, _, path = trained
    assert load_models(path, expected_protocol_hash="abc123").protocol_hash == "abc123"
    with pytest.raises(ProtocolMismatchError) as info:
        load_models(path, expected_protocol_hash="fff999")
    assert str(info.value) == (
        f"model {path} was trained under protocol hash 'abc123', but protocol hash 'fff999' is in "
        "use; retrain it on data collected under this protocol (`grasp-type-bench train`)"
    )


def test_missing_and_foreign_files(tmp_path: Path) -> None:
    with pytest.raises(ModelNotFoundError, match=r"no model file at .*nope\.npz\. Train one with"):
        load_models(tmp_path / "nope.npz")
    np.savez(tmp_path / "other.npz", x=np.zeros(2))
    with pytest.raises(
        ModelFileError,
        match=re.escape("is not a grasp-type-bench model file (no 'meta.json' entry)"),
    ):
        load_models(tmp_path / "other.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ModelFileError, match="is not a grasp-type-bench model file"):
        load_models(tmp_path / "junk.npz")
