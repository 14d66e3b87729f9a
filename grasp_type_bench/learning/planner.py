"""The learned planners of the paper: ``type-aware`` (one model per grasp type, MAP over types)
and ``type-free`` (one model for all grasps, executed with the requested type's controller).

Both see the observation through perception (the heuristic planner's ``features``, so they share
its perception settings), turn the occupancy grid into o' with the model's PCA, initialise theta
from the heuristic's grasp on the face closest to the camera (expressed in the object frame), run
MAP inference and express the result back in the world frame.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from grasp_type_bench.errors import ConfigError
from grasp_type_bench.grasp_types import GraspType, parse_grasp_type
from grasp_type_bench.learning.errors import ModelNotFoundError, ProtocolMismatchError
from grasp_type_bench.paths import assets_dir
from grasp_type_bench.planners.base import GraspPlan, resolve_grasp_type
from grasp_type_bench.planners.heuristic import HeuristicPlanner
from grasp_type_bench.planners.registry import register_planner

if TYPE_CHECKING:
    # scikit-learn and scipy.optimize load with the models, not with this module, so the
    # registry (and the CLI's checks of planner names) does not pay for them
    from grasp_type_bench.learning.inference import InferenceResult
    from grasp_type_bench.learning.training import TrainedModels

__all__ = ["DEFAULT_MODEL_FILE", "TypeAwarePlanner", "TypeFreePlanner", "default_model_path"]

#: File name of the bundled model in ``assets/models/`` (written by ``grasp-type-bench train``).
DEFAULT_MODEL_FILE = "grasp_model.npz"
_OBS_KEYS = ("depth", "intrinsics", "camera_pose")


def default_model_path() -> Path:
    """``assets/models/grasp_model.npz`` of the installed package (it may not exist yet)."""
    return assets_dir() / "models" / DEFAULT_MODEL_FILE


def _result_summary(result: InferenceResult) -> dict[str, Any]:
    return {
        "success_probability": result.success_probability,
        "success_probability_init": result.success_probability_init,
        "objective": result.objective,
        "objective_init": result.objective_init,
        "log_prior": result.log_prior,
        "n_iterations": result.n_iterations,
        "converged": result.converged,
    }


class _LearnedPlanner:
    """Shared machinery: model loading, perception, heuristic initialisation, MAP inference."""

    name = ""
    version = "1.0.0"
    supported_types: tuple[GraspType, ...] = (GraspType.PRECISION, GraspType.POWER)

    def __init__(
        self,
        *,
        model_path: str | None = None,
        protocol_hash: str | None = None,
        prior_weight: float = 0.5,
        max_iterations: int = 200,
        heuristic: Mapping[str, Any] | None = None,
        seed: int | None = None,
        check_protocol: bool = True,
    ) -> None:
        from grasp_type_bench.learning.inference import InferenceConfig
        from grasp_type_bench.learning.serialization import load_models

        path = Path(model_path) if model_path is not None else default_model_path()
        self.model_path = path
        self.check_protocol = bool(check_protocol)
        self.models: TrainedModels = load_models(path, expected_protocol_hash=protocol_hash)
        if self.models.pca is None:
            raise ConfigError(
                f"planner {self.name!r}: model {path} was trained on precomputed features and has "
                "no voxel PCA, so it cannot plan from a depth image; train it on voxel grids"
            )
        self.inference = InferenceConfig(prior_weight=prior_weight, max_iterations=max_iterations)
        # The initial grasp is the heuristic's noise-free grasp on the face closest to the camera
        # unless the heuristic options say otherwise.
        options = {"plan_noise": False, **dict(heuristic or {})}
        self._heuristic = HeuristicPlanner(seed=seed, **options)

    @classmethod
    def validate_kwargs(cls, **kwargs: Any) -> None:
        """Check keyword arguments without loading the model (the registry's ``check``): the
        model file exists and the heuristic options are valid.

        Raises:
            ModelNotFoundError: No model file at ``model_path`` (or the bundled default).
            ConfigError: Invalid heuristic options.
        """
        model_path = kwargs.get("model_path")
        path = Path(model_path) if model_path is not None else default_model_path()
        if not path.is_file():
            raise ModelNotFoundError(
                f"planner {cls.name!r}: no model file at {str(path)!r}; train one with "
                "`grasp-type-bench train --data DIR --out FILE` and pass model_path"
            )
        heuristic = kwargs.get("heuristic") or {}
        if not isinstance(heuristic, Mapping):
            raise ConfigError(
                f"planner {cls.name!r}: heuristic must be a dict of heuristic planner options, "
                f"got {heuristic!r}"
            )
        HeuristicPlanner.validate_kwargs(**{"plan_noise": False, **dict(heuristic)})

    def reset(self, seed: int | None = None) -> None:
        """Re-seed the heuristic initialiser (inference itself is deterministic)."""
        self._heuristic.reset(seed)

    def check_env_protocol(self, protocol: Mapping[str, Any]) -> None:
        """Refuse an env whose execution settings differ from the training data's.

        ``protocol`` is the env's
        :func:`~grasp_type_bench.learning.collection_worker.execution_protocol` (env id and arm,
        physics, camera, trial settings); the benchmark runner passes it before the first plan.
        The model records the same dict of its collection (``train`` writes it). A model without
        that record, or a planner made with ``check_protocol=False``, is not checked.

        Raises:
            ProtocolMismatchError: The settings differ; the message names every differing one.
        """
        trained = self.models.metadata.get("execution_protocol")
        if not self.check_protocol or not isinstance(trained, Mapping):
            return
        from grasp_type_bench.learning.collection_worker import protocol_differences

        differ = protocol_differences(trained, protocol)
        if differ:
            shown = ", ".join(differ[:8]) + (
                f" and {len(differ) - 8} more" if len(differ) > 8 else ""
            )
            raise ProtocolMismatchError(
                f"planner {self.name!r}: model {self.model_path} was trained on data collected "
                f"under other env settings than the env it is asked to plan in ({shown} differ). "
                "Collect and train under these settings (`grasp-type-bench collect`, `train`), "
                "or pass check_protocol=False to use the model anyway."
            )

    def _perceive(
        self, observation: Mapping[str, np.ndarray]
    ) -> tuple[Any, np.ndarray, np.ndarray]:
        """Perception's Features, the 15-D o' and the camera position (3,) [m]."""
        missing = [k for k in _OBS_KEYS if k not in observation]
        if missing:
            raise ConfigError(
                f"planner {self.name!r}: observation lacks {missing}; it needs {list(_OBS_KEYS)}"
            )
        feats = self._heuristic.features(observation)
        assert self.models.pca is not None  # checked at construction
        o = np.asarray(self.models.pca.transform(feats.grid), dtype=np.float64)
        camera = np.asarray(observation["camera_pose"], dtype=np.float64)[:3, 3]
        return feats, o, camera

    def _initial_theta(
        self, feats: Any, camera: np.ndarray, grasp_type: GraspType
    ) -> tuple[np.ndarray, str]:
        from grasp_type_bench.perception import theta_from_world

        init = self._heuristic.plan_features(feats, camera, grasp_type)
        theta0 = theta_from_world(init.palm_pose, init.preshape, feats.frame)
        return np.asarray(theta0, dtype=np.float64), str(init.diagnostics.get("face", ""))

    def _plan_from(
        self,
        feats: Any,
        best: InferenceResult,
        executed_type: GraspType,
        start: float,
        diagnostics: dict[str, Any],
    ) -> GraspPlan:
        from grasp_type_bench.perception import theta_to_world

        palm, preshape = theta_to_world(best.theta, feats.frame)
        return GraspPlan(
            grasp_type=executed_type,
            palm_pose=palm,
            preshape=preshape,
            score=best.success_probability,
            planning_time_s=time.perf_counter() - start,
            diagnostics={
                **_result_summary(best),
                "theta": best.theta.tolist(),
                "theta_init": best.theta_init.tolist(),
                "model": str(self.model_path),
                **diagnostics,
            },
        )


@register_planner("type-aware")
class TypeAwarePlanner(_LearnedPlanner):
    """The paper's grasp-type-aware planner: per-type classifier + GMM prior, MAP over types.

    Without a requested type it optimises every type (each from its type's heuristic grasp) and
    returns the one with the lower objective; with one, only that type.

    Args:
        model_path: Model file (``grasp-type-bench train``); None: the bundled
            ``assets/models/grasp_model.npz``.
        protocol_hash: If given, the protocol hash the model must have been trained under.
        prior_weight: lambda, the weight of the log prior (paper: 0.5).
        max_iterations: L-BFGS-B iteration cap per type.
        heuristic: Options of the heuristic initialiser (``HeuristicConfig`` fields); default
            ``{"plan_noise": False}``.
        seed: Seed of the heuristic initialiser (only matters with ``plan_noise``).
        check_protocol: Let :meth:`check_env_protocol` refuse an env whose execution settings
            differ from those the training data was collected under (default True).

    Raises:
        ModelNotFoundError: No model file. ModelFileError / ProtocolMismatchError: unusable model.
    """

    name = "type-aware"

    def plan(
        self, observation: Mapping[str, np.ndarray], grasp_type: GraspType | None = None
    ) -> GraspPlan:
        """Plan one grasp (see the class docstring); score = predicted success probability."""
        start = time.perf_counter()
        wanted = resolve_grasp_type(self.name, self.supported_types, grasp_type)
        feats, o, camera = self._perceive(observation)
        types = [wanted] if wanted is not None else list(self.models.type_models)
        inits, faces = {}, {}
        for t in types:
            inits[t], faces[t.label] = self._initial_theta(feats, camera, t)
        from grasp_type_bench.learning.inference import infer_grasp

        result = infer_grasp(
            self.models.type_models, o, inits, grasp_type=wanted, config=self.inference
        )
        chosen = result.best.grasp_type
        assert chosen is not None
        per_type = {t.label: _result_summary(r) for t, r in result.per_type.items()}
        return self._plan_from(
            feats,
            result.best,
            chosen,
            start,
            {
                "requested_type": None if wanted is None else wanted.label,
                "init_face": faces,
                "per_type": per_type,
            },
        )


@register_planner("type-free")
class TypeFreePlanner(_LearnedPlanner):
    """The paper's type-free baseline: one classifier + GMM prior over all grasps (M = 1).

    It plans the same configuration whatever the type; the type only selects the controller that
    executes it (paper Sec. V-B). The initial grasp is the heuristic's grasp of ``init_type``.

    Args:
        model_path, protocol_hash, prior_weight, max_iterations, heuristic, seed,
            check_protocol: As for :class:`TypeAwarePlanner`.
        default_type: Type executed when ``plan`` is given none.
        init_type: Type whose heuristic grasp (standoff) initialises inference.
    """

    name = "type-free"

    def __init__(
        self,
        *,
        model_path: str | None = None,
        protocol_hash: str | None = None,
        prior_weight: float = 0.5,
        max_iterations: int = 200,
        heuristic: Mapping[str, Any] | None = None,
        seed: int | None = None,
        default_type: str = "precision",
        init_type: str = "precision",
        check_protocol: bool = True,
    ) -> None:
        super().__init__(
            model_path=model_path,
            protocol_hash=protocol_hash,
            prior_weight=prior_weight,
            max_iterations=max_iterations,
            heuristic=heuristic,
            seed=seed,
            check_protocol=check_protocol,
        )
        self.default_type = parse_grasp_type(default_type)
        self.init_type = parse_grasp_type(init_type)

    def plan(
        self, observation: Mapping[str, np.ndarray], grasp_type: GraspType | None = None
    ) -> GraspPlan:
        """Plan one grasp, to be executed with ``grasp_type`` (default ``default_type``)."""
        start = time.perf_counter()
        wanted = resolve_grasp_type(self.name, self.supported_types, grasp_type)
        executed = self.default_type if wanted is None else wanted
        feats, o, camera = self._perceive(observation)
        theta0, face = self._initial_theta(feats, camera, self.init_type)
        from grasp_type_bench.learning.inference import infer_grasp

        # One model for every type: infer_grasp with a single entry keyed by the executed type.
        result = infer_grasp({executed: self.models.type_free}, o, theta0, config=self.inference)
        return self._plan_from(
            feats,
            result.best,
            executed,
            start,
            {"requested_type": None if wanted is None else wanted.label, "init_face": face},
        )
