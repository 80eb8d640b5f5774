"""Nonlinear-dynamics analysis of the gear response: Poincare sections, their periodicity,
and the largest Lyapunov exponent. Numerics only: no ROS, no I/O."""

from gear_vib_node.analysis.lyapunov import (
    LyapunovResult,
    benettin,
    euclidean,
    gear_lle,
    pair_tolerances,
    scaled_norm,
)
from gear_vib_node.analysis.poincare import (
    detect_period,
    distinct_points,
    mesh_period_s,
    period_label,
    poincare_points,
    point_tolerance,
    revolution_period_s,
    section_times,
)

__all__ = [
    "LyapunovResult",
    "benettin",
    "detect_period",
    "distinct_points",
    "euclidean",
    "gear_lle",
    "mesh_period_s",
    "pair_tolerances",
    "period_label",
    "point_tolerance",
    "poincare_points",
    "revolution_period_s",
    "scaled_norm",
    "section_times",
]
