"""VoxelPCA: sklearn fit, plain-array npz round trip, schema checks."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.decomposition import PCA

from grasp_type_bench.errors import AssetNotFoundError, ConfigError
from grasp_type_bench.perception import (
    PCA_SCHEMA_VERSION,
    PCAFileError,
    PerceptionInputError,
    VoxelPCA,
)


@pytest.fixture(scope="module")
def grids() -> np.ndarray:
    # Structured random occupancy: blobs of varying size and position, like object grids.
    rng = np.random.default_rng(0)
    idx = np.indices((20, 20, 20)).reshape(3, -1).T
    out = np.zeros((60, 20, 20, 20), dtype=bool)
    for n in range(60):
        centre = rng.uniform(6, 14, 3)
        radii = rng.uniform(2, 6, 3)
        inside = (((idx - centre) / radii) ** 2).sum(axis=1) <= 1
        out[n] = inside.reshape(20, 20, 20) | (np.indices((20, 20, 20))[2] == rng.integers(0, 6))
    return out


@pytest.mark.parametrize("whiten", [False, True])
def test_transform_matches_sklearn(grids, whiten) -> None:
    model = VoxelPCA.fit(grids, 15, whiten=whiten)
    ref = PCA(n_components=15, svd_solver="full", whiten=whiten).fit(
        grids.reshape(60, -1).astype(float)
    )
    assert model.n_components == 15 and model.grid_shape == (20, 20, 20)
    np.testing.assert_array_equal(model.components, ref.components_)
    np.testing.assert_allclose(
        model.transform(grids), ref.transform(grids.reshape(60, -1)), atol=1e-12
    )
    one = model.transform(grids[3])
    assert one.shape == (15,) and one.dtype == np.float64
    np.testing.assert_array_equal(one, model.transform(grids[3].ravel()))
    np.testing.assert_allclose(
        model.inverse_transform(one),
        ref.inverse_transform(one[None])[0].reshape(20, 20, 20),
        atol=1e-12,
    )


def test_save_load_round_trip_gives_identical_features(grids, tmp_path) -> None:
    model = VoxelPCA.fit(grids[:40])
    path = model.save(tmp_path / "sub" / "pca.npz")
    assert path.is_file() and not list(path.parent.glob("*.tmp"))
    loaded = VoxelPCA.load(path)
    np.testing.assert_array_equal(loaded.transform(grids), model.transform(grids))
    for name in (
        "components",
        "mean",
        "explained_variance",
        "explained_variance_ratio",
        "singular_values",
    ):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(model, name))
    assert (loaded.n_samples, loaded.whiten, loaded.noise_variance) == (
        40,
        False,
        model.noise_variance,
    )
    # Plain arrays only: the file opens without pickle.
    with np.load(path, allow_pickle=False) as data:
        assert int(data["schema_version"]) == PCA_SCHEMA_VERSION
        assert all(data[key].dtype != object for key in data.files)


def _rewrite(path, **changes):
    with np.load(path, allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    arrays.update(changes)
    for key in [k for k, v in changes.items() if v is None]:
        del arrays[key]
    np.savez(path, **arrays)


def test_bad_schema_version_is_refused_with_a_clear_message(grids, tmp_path) -> None:
    path = VoxelPCA.fit(grids).save(tmp_path / "pca.npz")
    _rewrite(path, schema_version=np.array(99))
    with pytest.raises(PCAFileError) as info:
        VoxelPCA.load(path)
    assert str(info.value) == (
        f"{path} has VoxelPCA schema version 99, this grasp-type-bench reads version "
        f"{PCA_SCHEMA_VERSION}: refit the PCA (VoxelPCA.fit) and save it again"
    )


def test_other_bad_files(grids, tmp_path) -> None:
    path = VoxelPCA.fit(grids).save(tmp_path / "pca.npz")
    _rewrite(path, components=None)
    with pytest.raises(PCAFileError, match=r"lacks VoxelPCA arrays \['components'\]"):
        VoxelPCA.load(path)
    other = tmp_path / "other.npz"
    np.savez(other, weights=np.zeros(3))
    with pytest.raises(PCAFileError, match="is not a VoxelPCA file: format ''"):
        VoxelPCA.load(other)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file")
    with pytest.raises(PCAFileError, match="is not a readable plain-array npz file"):
        VoxelPCA.load(junk)
    pickled = tmp_path / "pickled.npz"
    np.savez(
        pickled, format=np.array("grasp_type_bench.VoxelPCA"), obj=np.array([{}], dtype=object)
    )
    with pytest.raises(PCAFileError, match="is not a readable plain-array npz file"):
        VoxelPCA.load(pickled)
    with pytest.raises(AssetNotFoundError, match="no VoxelPCA file at"):
        VoxelPCA.load(tmp_path / "missing.npz")


def test_fit_and_transform_input_errors(grids) -> None:
    with pytest.raises(
        ConfigError,
        match=r"n_components must be between 1 and min\(n_grids, n_voxels\) = 10, got 15",
    ):
        VoxelPCA.fit(grids[:10])
    model = VoxelPCA.fit(grids)
    with pytest.raises(PerceptionInputError, match=r"expects grids of shape \(20, 20, 20\)"):
        model.transform(np.zeros((10, 10, 10)))
