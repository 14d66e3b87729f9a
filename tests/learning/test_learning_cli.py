"""``grasp-type-bench train`` end to end, as a subprocess."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from learning_synth import synthetic_dataset

from grasp_type_bench.cli import main
from grasp_type_bench.learning.serialization import load_models


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, "-m", "grasp_type_bench.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def test_train_writes_a_model_and_prints_the_table(tmp_path: Path) -> None:
    data = tmp_path / "data"
    ds = synthetic_dataset(n_per_type=70, seed=13, grids=True, protocol_hash="cli")
    ds.subset(np.arange(70)).save(data / "shard-000.npz")
    ds.subset(np.arange(70, 140)).save(data / "shard-001.npz")
    out = tmp_path / "m" / "model.npz"
    proc = _run(
        "train",
        "--data",
        str(data),
        "--out",
        str(out),
        "--k",
        "8",
        "--prior-on",
        "all",
        "--seed",
        "3",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    # k = 8 successes and 8 failures (balanced, the default) per type
    assert lines[0].startswith("trained on 32 of 140 grasps from ")
    assert (
        "k = 8, failure ratio 1, C = 0.1, standardised, prior on all, seed 3, "
        "features from voxel PCA, protocol hash cli" in lines[0]
    )
    assert lines[1].split()[:2] == ["classifier", "(leave-one-out)"]
    assert [ln.split()[0] for ln in lines[3:6]] == ["precision", "power", "type-free"]
    assert lines[-1] == f"wrote {out}"
    models = load_models(out)
    assert models.config.k == 8 and models.config.prior_on == "all" and models.config.seed == 3
    assert models.config.C == 0.1 and models.config.standardize
    assert models.pca is not None and models.protocol_hash == "cli"


def test_train_reports_missing_data_as_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = tmp_path / "few.npz"
    synthetic_dataset(n_per_type=10, seed=1).save(data)
    status = main(["train", "--data", str(data), "--out", str(tmp_path / "m.npz")])
    assert status == 1
    assert capsys.readouterr().err.startswith(
        "grasp-type-bench train: error: not enough data to compose the training set (precision: "
        "need 200 successes and 200 failures"
    )
    assert not (tmp_path / "m.npz").exists()
