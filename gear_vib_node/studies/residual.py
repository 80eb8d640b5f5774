"""Present vs traditional model: the residual factor of the paper's Table 3 and Fig. 7.

m = (DTE_present - DTE_traditional) / DTE_traditional, in percent, for a DTE measure of
each model run at the same operating point: ``dte_max`` (the largest dynamic
transmission error along the line of action, the paper's "transmission error-Max") and
``dte_oloa_max`` (off the line of action), and ``dte_rms``, the fluctuation about the
mean, which leaves out the static shift of the mean that the centre separation causes.
Each model runs from its own static equilibrium through the same transient; see
``sweep.evaluate_point``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gear_vib_node.batch.sweep import Point, evaluate_point
from gear_vib_node.config.params import Params


@dataclass(frozen=True)
class Residual:
    """One operating point of the comparison (values in m, factors in percent)."""

    shaft_stiffness: float
    speed_rpm: float
    torque_nm: float
    present_dte_max: float
    traditional_dte_max: float
    present_oloa_max: float
    traditional_oloa_max: float
    present_dte_rms: float
    traditional_dte_rms: float

    @property
    def m_loa(self) -> float:
        """Residual factor along the line of action (%)."""
        return 100.0 * (self.present_dte_max - self.traditional_dte_max) / \
            self.traditional_dte_max

    @property
    def m_rms(self) -> float:
        """Residual factor of the DTE fluctuation (RMS about the mean) (%)."""
        return 100.0 * (self.present_dte_rms - self.traditional_dte_rms) / \
            self.traditional_dte_rms

    @property
    def m_oloa(self) -> float:
        """Residual factor off the line of action (%)."""
        return 100.0 * (self.present_oloa_max - self.traditional_oloa_max) / \
            self.traditional_oloa_max


def residual(base: Params, shaft_stiffness: float, speed_rpm: float, torque_nm: float,
             transient_cycles: int = 200, record_cycles: int = 100) -> Residual:
    """Both models at one operating point."""
    keys = ["supports.shaft_stiffness_xy", "operating.speed_rpm"]
    grid = np.linspace(0.0, 1.0, 2)
    rows = {}
    for kind in ("present", "traditional"):
        p = base.updated({"model.kind": kind, "operating.pinion_torque": torque_nm})
        rows[kind] = evaluate_point(p.to_json(), keys, Point(shaft_stiffness, speed_rpm),
                                    transient_cycles, record_cycles, False, grid)["row"]
    return Residual(shaft_stiffness, speed_rpm, torque_nm,
                    rows["present"]["dte_max"], rows["traditional"]["dte_max"],
                    rows["present"]["dte_oloa_max"], rows["traditional"]["dte_oloa_max"],
                    rows["present"]["dte_rms"], rows["traditional"]["dte_rms"])
