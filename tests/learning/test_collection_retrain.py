"""Retrain end to end on a small collected set: collect -> ``train`` CLI -> load -> plan in the env.

The collection re-runs chosen trials of the collection that produced the bundled model
(``assets/models/grasp_model.md``: builtin-train, seed 0, the collection heuristic): three
successes and six failures per grasp type, found in that run. Re-running them must give the
same outcomes (a trial depends only on (seed, type, index)). k = 3 is the smallest training set
the models accept: PCA-15 needs >= 15 grids (6k = 18) and the prior is fit on all grasps
(4 GMM components need >= 4 points; 3 successes are too few).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402

import grasp_type_bench.envs  # noqa: E402, F401
from grasp_type_bench.cli import main  # noqa: E402
from grasp_type_bench.grasp_types import GraspType  # noqa: E402
from grasp_type_bench.learning.collection import (  # noqa: E402
    COLLECTION_HEURISTIC,
    CollectionConfig,
    collect,
)
from grasp_type_bench.learning.collection_worker import (  # noqa: E402
    data_protocol_hash,
    execution_protocol,
)
from grasp_type_bench.learning.dataset import load_dataset  # noqa: E402
from grasp_type_bench.learning.errors import ProtocolMismatchError  # noqa: E402
from grasp_type_bench.learning.models import GraspModelConfig  # noqa: E402
from grasp_type_bench.learning.serialization import load_models, save_models  # noqa: E402
from grasp_type_bench.learning.training import train_models  # noqa: E402
from grasp_type_bench.objects import object_set  # noqa: E402
from grasp_type_bench.planners import make_planner  # noqa: E402

#: Trials of the bundled model's collection (seed 0): index -> success, per type.
TRIALS = {
    "precision": {**dict.fromkeys((1, 2, 3, 5, 9, 10), False), 0: True, 4: True, 6: True},
    "power": {**dict.fromkeys((3, 6, 7, 9, 10, 12), False), 0: True, 1: True, 2: True},
}


@pytest.fixture(scope="module")
def collected(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("retrain") / "data"
    config = CollectionConfig(
        object_ids=object_set("builtin-train"),
        seed=0,
        heuristic=COLLECTION_HEURISTIC,
        trial_indices={label: tuple(t) for label, t in TRIALS.items()},
    )
    summary = collect(config, out)
    assert summary.new_trials == 18
    return out


def test_rerun_trials_reproduce_the_collection_outcomes(collected: Path) -> None:
    ds = load_dataset(collected)
    for t in GraspType:
        mine = ds.planned_type == int(t)
        got = dict(
            zip(ds.extras["trial_index"][mine].tolist(), ds.label[mine].tolist(), strict=True)
        )
        assert got == TRIALS[t.label]


def test_models_trained_through_the_python_api_check_their_env(
    collected: Path, tmp_path: Path
) -> None:
    # The collected shards carry their execution protocol, so train_models (not only the CLI)
    # records it and the planners refuse an env with other settings.
    dataset = load_dataset(collected)
    assert dataset.execution_protocol == execution_protocol({"spawn_region": "train"})
    models = train_models(dataset, GraspModelConfig(k=3, failure_ratio=2, prior_on="all"))
    assert models.metadata["execution_protocol"] == dataset.execution_protocol
    path = save_models(models, tmp_path / "api.npz")
    planner = make_planner("type-aware", model_path=str(path))
    planner.check_env_protocol(execution_protocol({"arm": True}))  # the env it came from
    with pytest.raises(ProtocolMismatchError, match="arm, env_id differ"):
        planner.check_env_protocol(execution_protocol({"arm": False}))


def test_train_cli_on_the_collected_set_then_plan_in_the_env(
    collected: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    model = tmp_path / "model.npz"
    argv = ["train", "--data", str(collected), "--out", str(model), "--k", "3"]
    argv += ["--failure-ratio", "2"]
    assert main([*argv, "--prior-on", "all"]) == 0
    printed = capsys.readouterr().out
    assert "trained on 18 of 18 grasps" in printed and f"wrote {model}" in printed
    assert "type-free on precision" in printed

    models = load_models(
        model, expected_protocol_hash=data_protocol_hash({"spawn_region": "train"})
    )
    assert models.pca is not None and models.metadata["n_train"] == 18
    # train recorded how the data was executed, for the planners' env check
    assert models.metadata["execution_protocol"] == execution_protocol({"spawn_region": "train"})

    env = gym.make("GraspType-v0", object_ids=["builtin/box_cracker"], spawn_region="train")
    try:
        obs, _ = env.reset(seed=1)
        for name, gtype in (("type-aware", None), ("type-free", GraspType.POWER)):
            planner = make_planner(name, model_path=str(model), seed=0)
            plan = planner.plan(obs, gtype)
            assert plan.score is not None and 0.0 <= plan.score <= 1.0
            assert plan.diagnostics["n_iterations"] >= 0
            assert np.all(np.isfinite(plan.palm_pose))
            _, _, terminated, _, info = env.step(plan.to_action())
            assert terminated and info["planned_type"] == plan.grasp_type.label
            assert isinstance(info["success"], bool)
            obs, _ = env.reset(seed=1)
    finally:
        env.close()
