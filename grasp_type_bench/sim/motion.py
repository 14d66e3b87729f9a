"""Time profiles for the robot's point-to-point motions (approach, lift).

A motion follows a path of control targets (IK waypoints for the arm, mocap poses for the floating
hand) with a path parameter ``s(τ)`` in [0, 1] of normalised time τ. ``"linear"`` is a constant
speed that starts and stops abruptly (the servos then lag and overshoot: the floating hand by
7.6 mm, the arm by 2.4 mm past a 10 cm approach, ``benchmarks/bench_approach.py``);
``"min_jerk"`` is the minimum-jerk profile ``10τ³ − 15τ⁴ + 6τ⁵`` (Flash & Hogan 1985), whose
velocity and acceleration are zero at both ends, as a real arm's trajectory generator plans them.
"""

from __future__ import annotations

__all__ = ["PROFILES", "path_point", "profile"]

#: Valid time profiles.
PROFILES: tuple[str, ...] = ("linear", "min_jerk")


def profile(kind: str, tau: float) -> float:
    """Path parameter s in [0, 1] at normalised time ``tau`` in [0, 1].

    Raises:
        ValueError: ``kind`` is not one of :data:`PROFILES`.
    """
    tau = min(1.0, max(0.0, tau))
    if kind == "min_jerk":
        return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
    if kind == "linear":
        return tau
    raise ValueError(f"motion profile {kind!r} unknown; valid: {list(PROFILES)}")


def path_point(n_targets: int, s: float) -> tuple[int, float]:
    """Segment index and fraction within it of path parameter ``s`` on ``n_targets`` targets
    (``n_targets - 1`` equal segments)."""
    segments = max(1, n_targets - 1)
    u = min(1.0, max(0.0, s)) * segments
    k = min(int(u), segments - 1)
    return k, u - k
