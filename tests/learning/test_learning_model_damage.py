"""Damaged model files: truncated, corrupt, or with bad metadata or arrays, every one is a
ModelFileError naming the file and what is wrong (never a raw zip/zlib/JSON/numpy error), and
non-finite parameters are refused at load."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from grasp_type_bench.errors import GraspTypeBenchError
from grasp_type_bench.learning.errors import ModelFileError
from grasp_type_bench.learning.planner import default_model_path
from grasp_type_bench.learning.serialization import load_models
from grasp_type_bench.planners import make_planner

BUNDLED = default_model_path()


@pytest.fixture(scope="module")
def arrays() -> dict[str, np.ndarray]:
    with np.load(BUNDLED, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def blob() -> bytes:
    return BUNDLED.read_bytes()


def _refused(path: Path, match: str | None = None) -> str:
    with pytest.raises(ModelFileError) as info:
        load_models(path)
    assert type(info.value) is ModelFileError
    message = str(info.value)
    assert str(path) in message and "\n" not in message, message
    if match is not None:
        assert match in message, message
    return message


def test_truncated_at_any_offset(blob: bytes, tmp_path: Path) -> None:
    offsets = sorted({0, 1, 3, 4, 30, 100, *np.linspace(200, len(blob) - 1, 60).astype(int)})
    kinds: set[str] = set()
    for n in offsets:
        path = tmp_path / f"cut-{n}.npz"
        path.write_bytes(blob[:n])
        message = _refused(path)
        kinds.add(message.split("(")[1].split(":")[0] if "corrupt (" in message else message)
    assert len(offsets) > 50 and len(kinds) >= 2  # several failure modes were reached


def test_corrupted_bytes(blob: bytes, tmp_path: Path, arrays: dict[str, np.ndarray]) -> None:
    rng = np.random.default_rng(19)
    refused = 0
    for i in range(40):
        data = bytearray(blob)
        for pos in rng.integers(0, len(blob), size=int(rng.integers(1, 4))):
            data[pos] ^= int(rng.integers(1, 256))
        path = tmp_path / f"flip-{i}.npz"
        path.write_bytes(bytes(data))
        try:
            back = load_models(path)
        except ModelFileError as exc:
            assert str(path) in str(exc)
            refused += 1
            continue
        # a flip in a field the zip format does not check (a timestamp): the model is unchanged
        np.testing.assert_array_equal(back.type_free.coef, arrays["model/type_free/coef"])
        assert back.pca is not None
        np.testing.assert_array_equal(back.pca.components, arrays["pca/components"])
    assert refused >= 30


def test_foreign_files(tmp_path: Path) -> None:
    (tmp_path / "empty.npz").write_bytes(b"")
    _refused(tmp_path / "empty.npz", "not an npz archive")
    np.save(tmp_path / "single.npy", np.zeros(3))
    _refused(tmp_path / "single.npy", "not an npz archive")
    (tmp_path / "pickle.npz").write_bytes(b"\x80\x04K\x01.")
    _refused(tmp_path / "pickle.npz", "not an npz archive")
    zip_only = tmp_path / "zip.npz"
    zip_only.write_bytes(b"PK\x03\x04" + b"\0" * 40)
    _refused(zip_only, "truncated or corrupt (BadZipFile")


def _meta(arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    meta: dict[str, Any] = json.loads(str(arrays["meta.json"]))
    return meta


Edit = Callable[[dict[str, np.ndarray]], None]


def _set_meta(**changes: Any) -> Edit:
    def edit(a: dict[str, np.ndarray]) -> None:
        meta = _meta(a)
        for key, value in changes.items():
            if value is _DELETE:
                meta.pop(key, None)
            else:
                meta[key] = value
        a["meta.json"] = np.array(json.dumps(meta))

    return edit


_DELETE = object()


def _put(key: str, value: Any) -> Edit:
    def edit(a: dict[str, np.ndarray]) -> None:
        if value is _DELETE:
            del a[key]
        else:
            a[key] = np.asarray(value)

    return edit


def _poke(key: str, index: tuple[int, ...], value: float) -> Edit:
    def edit(a: dict[str, np.ndarray]) -> None:
        arr = a[key].copy()
        arr[index] = value
        a[key] = arr

    return edit


DAMAGE: dict[str, tuple[Edit, str]] = {
    "meta-not-json": (_put("meta.json", "{schema: 1"), "'meta.json': not valid JSON"),
    "meta-a-list": (_put("meta.json", "[1, 2]"), "expected a JSON object, got list"),
    "meta-not-a-string": (_put("meta.json", np.zeros(3)), "expected a JSON string, got a float64"),
    "meta-missing": (_put("meta.json", _DELETE), "no 'meta.json' entry"),
    "schema-missing": (_set_meta(schema=_DELETE), "schema None, expected"),
    "schema-other": (_set_meta(schema="x"), "schema 'x', expected"),
    "version-2": (_set_meta(schema_version=2), "has model schema version 2;"),
    "version-string": (_set_meta(schema_version="1"), "has model schema version '1';"),
    "version-true": (_set_meta(schema_version=True), "has model schema version True;"),
    "hash-number": (_set_meta(protocol_hash=5), "'protocol_hash' must be a str, got 5"),
    "has-pca-string": (_set_meta(has_pca="yes"), "'has_pca' must be a bool, got 'yes'"),
    "config-missing": (_set_meta(config=_DELETE), "'config' must be a dict, got None"),
    "config-unknown": (_set_meta(config={"kk": 1}), "bad 'config' (GraspModelConfig.__init__()"),
    "config-bad-value": (_set_meta(config={"k": "20"}), "bad 'config' (k must be an integer"),
    "metadata-list": (_set_meta(metadata=[1]), "'metadata' must be a dict, got [1]"),
    "types-empty": (_set_meta(type_models=[]), "'type_models' must list distinct grasp types"),
    "types-twice": (_set_meta(type_models=["power", "power"]), "must list distinct grasp types"),
    "types-unknown": (_set_meta(type_models=["grip"]), "got ['grip']"),
    "types-string": (_set_meta(type_models="power"), "'type_models' must be a list"),
    "coef-missing": (_put("model/power/coef", _DELETE), "missing model array 'model/power/coef'"),
    "coef-short": (_put("model/power/coef", np.zeros(28)), "has shape (28,); expected (29,)"),
    "coef-int": (_put("model/power/coef", np.zeros(29, dtype=int)), "has dtype int64"),
    "coef-nan": (_poke("model/power/coef", (3,), np.nan), "'model/power/coef' has 1 non-finite"),
    "intercept-inf": (_put("model/precision/intercept", np.inf), "has 1 non-finite value(s)"),
    "means-shape": (
        _put("model/type_free/gmm_means", np.zeros((3, 14))),
        "'model/type_free/gmm_means' has shape (3, 14); expected ('K', 14)",
    ),
    "weights-2d": (_put("model/power/gmm_weights", np.ones((4, 1)) / 4), "with K >= 1 GMM"),
    "weights-negative": (
        _poke("model/power/gmm_weights", (0,), -0.1),
        "are not positive weights summing to 1",
    ),
    "covariance-inf": (
        _poke("model/power/gmm_covariances", (0, 0, 0), np.inf),
        "'model/power/gmm_covariances' has 1 non-finite",
    ),
    "covariance-singular": (
        _put("model/power/gmm_covariances", np.zeros((4, 14, 14))),
        "'model/power/gmm_covariances' are not positive definite",
    ),
    "pca-missing": (_put("pca/components", _DELETE), "missing PCA array 'pca/components'"),
    "pca-nan": (_poke("pca/mean", (5,), np.nan), "PCA array 'pca/mean' must hold finite floats"),
    "pca-shape": (_put("pca/grid_shape", np.array([20, 20])), "damaged PCA arrays (VoxelPCA"),
    "pca-shape-float": (_put("pca/grid_shape", np.ones(3)), "'pca/grid_shape' [1.0, 1.0, 1.0]"),
    "pca-samples": (_put("pca/n_samples", np.zeros(2, dtype=int)), "'pca/n_samples'"),
}


@pytest.mark.parametrize("case", list(DAMAGE))
def test_damaged_content_is_named(case: str, arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    edit, expected = DAMAGE[case]
    damaged = dict(arrays)
    edit(damaged)
    path = tmp_path / f"{case}.npz"
    np.savez(path, **damaged)  # type: ignore[arg-type]
    _refused(path, expected)


def test_nan_classifier_message_is_exact(arrays: dict[str, np.ndarray], tmp_path: Path) -> None:
    damaged = dict(arrays)
    _poke("model/precision/coef", (0,), np.nan)(damaged)
    path = tmp_path / "nan.npz"
    np.savez(path, **damaged)  # type: ignore[arg-type]
    with pytest.raises(ModelFileError) as info:
        load_models(path)
    assert str(info.value) == (
        f"{path}: model array 'model/precision/coef' has 1 non-finite value(s) (NaN or inf); the "
        "model is unusable. Retrain it with `grasp-type-bench train`."
    )


def test_the_bundled_models_still_load() -> None:
    for name in ("grasp_model.npz", "grasp_model_ycb.npz"):
        models = load_models(BUNDLED.with_name(name))
        assert models.pca is not None and set(models.type_models)


@pytest.mark.parametrize("planner", ["type-aware", "type-free"])
def test_a_planner_given_a_damaged_model_raises_one_line(
    planner: str, blob: bytes, tmp_path: Path
) -> None:
    # what the bench (and its CLI validation) sees for a bad --planner-kwargs model_path
    path = tmp_path / "cut.npz"
    path.write_bytes(blob[: len(blob) // 2])
    with pytest.raises(GraspTypeBenchError) as info:
        make_planner(planner, model_path=str(path))
    assert isinstance(info.value, ModelFileError)
    assert str(info.value) == (
        f"{path} is not a grasp-type-bench model file: it is truncated or corrupt (BadZipFile: "
        "File is not a zip file). Copy it again or retrain it with `grasp-type-bench train`."
    )
