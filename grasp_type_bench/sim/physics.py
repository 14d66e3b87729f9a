"""The physics protocol: every simulator setting that decides whether a grasp holds.

Success rates are only comparable at a fixed protocol (docs/method.md §8), so the settings live in
one frozen, hashed place and every result records the hash. The defaults were chosen by the
experiment in ``benchmarks/bench_grasp_hold.py`` (results in ``docs/physics.md``), starting from the
settings measured early (``docs/performance.md``, "Early measurements"): implicit-fast
integration, elliptic friction cones,
impratio 10, a stiff object contact that wins over the hand's by priority.

Named protocols (:data:`PHYSICS_PROTOCOLS`):

- ``v0`` (2026-12-12): time step 2 ms, object contact time constant 4 ms.
- ``v1`` (2026-12-13): time step 4 ms, object contact time constant 8 ms (MuJoCo's floor is 2
  time steps). Half the physics steps per trial for the same simulated time; it kept the hold
  criterion (creep and penetration under 1 mm, ``docs/physics.md``).
- ``v2`` (2026-12-16, the default): time step 5 ms, object and table contact time constant 10 ms
  (the table's now also governs the hand's contacts with it: under MuJoCo's default the light
  finger links sank centimetres into it), fingertips with the grip of the real hand's silicone
  tips (sliding friction 1.5, torsional 0.02 m, winning over the object's by priority), and the
  floating hand's weld anchored at its base (v0 and v1 had MjSpec's default anchor a metre off,
  which made the hand lag and overshoot by up to 33 mm). Measured with the oracle and the hold
  experiment (``docs/physics.md``): the 5 ms step kept every rate and the hold criterion, for
  about a fifth fewer physics steps per trial.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any

import mujoco

from grasp_type_bench.configs import coerce_config
from grasp_type_bench.errors import ConfigError

__all__ = ["DEFAULT_PHYSICS", "PHYSICS_PROTOCOLS", "PhysicsProtocol", "physics_protocol"]

_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}


@dataclass(frozen=True)
class PhysicsProtocol:
    """Simulator settings for a grasp trial. Frozen; part of every result's provenance.

    Attributes:
        name: Protocol identifier, bumped with any change (``"v1"``; the defaults are v1's).
        timestep: Physics step [s].
        integrator: ``"implicitfast"``, ``"implicit"`` or ``"euler"`` (RK4 diverges with
            stiff servos).
        cone: Friction cone, ``"elliptic"`` or ``"pyramidal"`` (pyramidal slipped 10-14 mm).
        impratio: Ratio of frictional to normal constraint impedance (higher = less slip).
        noslip_iterations: Post-solve no-slip iterations (0 = off; doubles step cost).
        solver_iterations: Main constraint-solver iterations.
        object_condim: Contact dimensionality on object contacts (4 = with torsional friction).
        object_friction: Sliding, torsional, rolling friction of object contacts [-, m, m].
        object_solref: Contact time constant and damping ratio for object contacts [s, -].
        object_solimp: Contact impedance for object contacts.
        object_priority: Geom priority of object geoms (so their contact parameters win).
        hand_friction: Sliding friction of the hand's geoms (paper simulation: mu = 1.0).
        tip_contact: Contact parameters of the fingertip spheres that differ from the object's,
            as a dict with any of ``condim``, ``friction`` (sliding, torsional, rolling),
            ``solref``, ``solimp``; given, the tips' contacts (with objects and the table) use
            the object's parameters with these replaced (geom priority above
            ``object_priority``): the real hand's silicone tips grip better than its links.
            None: the tips are like every other hand geom.
        table_solref: Contact time constant and damping ratio of the table top [s, -], set with
            the object's priority so that it governs the hand-table contacts too; None keeps
            MuJoCo's default (0.02 s), under which the light finger links sink centimetres into
            the table at the force their servos push with.
        floating_weld_solref: Time constant and damping ratio of the floating hand's weld to
            its mocap body [s, -].
        floating_weld_anchor: Point of the floating hand's base (its frame) [m] that the weld
            holds on the mocap body. ``(0, 0, 0)`` since v2; v0 and v1 had ``(0, 1, 0)``
            (MjSpec's default equality data, a metre off the base: it coupled the weld's
            translation and rotation, so the hand lagged and overshot its target by up to 33 mm,
            ``benchmarks/bench_approach.py``), kept so that they reproduce their trials.
    """

    name: str = "v2"
    timestep: float = 0.005
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 0
    solver_iterations: int = 100
    object_condim: int = 4
    object_friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    object_solref: tuple[float, float] = (0.01, 1.0)
    object_solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)
    object_priority: int = 1
    hand_friction: float = 1.0
    tip_contact: dict[str, Any] | None = dataclasses.field(
        default_factory=lambda: {"condim": 4, "friction": [1.5, 0.02, 0.0001]}
    )
    table_solref: tuple[float, float] | None = (0.01, 1.0)
    floating_weld_solref: tuple[float, float] = (0.01, 1.0)
    floating_weld_anchor: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not 0.0001 <= self.timestep <= 0.01:
            raise ConfigError(f"timestep must be in [0.0001, 0.01] s, got {self.timestep!r}")
        if self.integrator not in _INTEGRATORS:
            raise ConfigError(
                f"integrator {self.integrator!r} is not supported; valid: {sorted(_INTEGRATORS)}"
            )
        if self.cone not in _CONES:
            raise ConfigError(f"cone {self.cone!r} is not supported; valid: {sorted(_CONES)}")
        if self.impratio < 1.0:
            raise ConfigError(f"impratio must be >= 1, got {self.impratio!r}")
        if self.object_condim not in (1, 3, 4, 6):
            raise ConfigError(
                f"object_condim must be one of 1, 3, 4, 6, got {self.object_condim!r}"
            )
        if self.noslip_iterations < 0 or self.solver_iterations < 1:
            raise ConfigError(
                "noslip_iterations must be >= 0 and solver_iterations >= 1, got "
                f"{self.noslip_iterations!r} and {self.solver_iterations!r}"
            )
        for field in (
            "object_friction",
            "object_solref",
            "object_solimp",
            "floating_weld_solref",
            "floating_weld_anchor",
        ):
            object.__setattr__(self, field, tuple(float(v) for v in getattr(self, field)))
        self._check_tip_contact()
        if self.table_solref is not None:
            object.__setattr__(self, "table_solref", tuple(float(v) for v in self.table_solref))

    def _check_tip_contact(self) -> None:
        if self.tip_contact is None:
            return
        tip = dict(self.tip_contact)
        valid = {"condim", "friction", "solref", "solimp"}
        unknown = sorted(set(tip) - valid)
        if unknown:
            raise ConfigError(f"tip_contact keys {unknown} unknown; valid: {sorted(valid)}")
        if "condim" in tip and tip["condim"] not in (1, 3, 4, 6):
            raise ConfigError(f"tip_contact condim must be 1, 3, 4 or 6, got {tip['condim']!r}")
        for key, size in (("friction", 3), ("solref", 2), ("solimp", 5)):
            if key in tip:
                values = [float(v) for v in tip[key]]
                if len(values) != size:
                    raise ConfigError(f"tip_contact {key} needs {size} numbers, got {tip[key]!r}")
                tip[key] = values
        object.__setattr__(self, "tip_contact", tip)

    def apply_table_contacts(self, geom: mujoco.MjsGeom) -> None:
        """Contact parameters of the table top (no change when ``table_solref`` is None)."""
        if self.table_solref is None:
            return
        geom.priority = self.object_priority
        geom.solref = list(self.table_solref)

    def apply_tip_contacts(self, geom: mujoco.MjsGeom) -> None:
        """Contact parameters of one fingertip geom (no change when ``tip_contact`` is None)."""
        if self.tip_contact is None:
            return
        geom.priority = self.object_priority + 1
        # the object's contact parameters, but for the ones the tips override
        settings: dict[str, Any] = {
            "condim": self.object_condim,
            "friction": list(self.object_friction),
            "solref": list(self.object_solref),
            "solimp": list(self.object_solimp),
            **self.tip_contact,
        }
        for key, value in settings.items():
            setattr(geom, key, value)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form (tuples become lists)."""
        return {
            k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(self).items()
        }

    def hash(self) -> str:
        """SHA-256 of the canonical JSON form: equal settings, equal hash."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()

    def apply_options(self, spec: mujoco.MjSpec) -> None:
        """Write the global simulator options into a spec."""
        opt = spec.option
        opt.timestep = self.timestep
        opt.integrator = _INTEGRATORS[self.integrator]
        opt.cone = _CONES[self.cone]
        opt.impratio = self.impratio
        opt.noslip_iterations = self.noslip_iterations
        opt.iterations = self.solver_iterations

    def apply_object_contacts(self, geom: mujoco.MjsGeom) -> None:
        """Contact parameters of one object collision geom."""
        geom.condim = self.object_condim
        geom.friction = list(self.object_friction)
        geom.solref = list(self.object_solref)
        geom.solimp = list(self.object_solimp)
        geom.priority = self.object_priority


#: The protocol every shipped result and model was produced under.
DEFAULT_PHYSICS = PhysicsProtocol()

#: Named protocols, as ``physics="v0"`` etc. accepts them.
_V1 = PhysicsProtocol(
    name="v1",
    timestep=0.004,
    object_solref=(0.008, 1.0),
    floating_weld_anchor=(0.0, 1.0, 0.0),
    tip_contact=None,
    table_solref=None,
)
PHYSICS_PROTOCOLS: dict[str, PhysicsProtocol] = {
    "v0": dataclasses.replace(_V1, name="v0", timestep=0.002, object_solref=(0.004, 1.0)),
    "v1": _V1,
    DEFAULT_PHYSICS.name: DEFAULT_PHYSICS,
}


def physics_protocol(value: PhysicsProtocol | dict[str, Any] | str | None) -> PhysicsProtocol:
    """Coerce an env/CLI argument (None: the default; a name of :data:`PHYSICS_PROTOCOLS`, a
    protocol or its dict form) to a protocol."""
    if value is None:
        return DEFAULT_PHYSICS
    if isinstance(value, str) and value in PHYSICS_PROTOCOLS:
        return PHYSICS_PROTOCOLS[value]
    if isinstance(value, (PhysicsProtocol, dict)):
        return coerce_config(PhysicsProtocol, value, "physics protocol")
    raise ConfigError(
        f"physics protocol {value!r} not understood; pass one of {sorted(PHYSICS_PROTOCOLS)}, "
        "a dict of PhysicsProtocol fields or a PhysicsProtocol"
    )
