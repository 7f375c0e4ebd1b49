"""Linear handling criteria as the thesis states them: Bayar's 3-, 4- and 5-axle statements and Ni,
Hu and Li's 4-axle stability factors (thesis §3.5, 3.62–3.63), each a special case of the general
n-axle formulas of :class:`~handling.model.linear.LinearCriteria` (docs/design.md §6), which this
module re-exports with the neutral band and :func:`classify`.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import SpecificationError
from ..model.linear import (NEUTRAL, NEUTRAL_TOLERANCE, OVERSTEER, UNDERSTEER, LinearCriteria, classify,
                            finite_or_none, speed_limit)

__all__ = ["NEUTRAL", "NEUTRAL_TOLERANCE", "OVERSTEER", "UNDERSTEER", "LinearCriteria", "bayar_factor",
           "bayar_five_axle", "bayar_four_axle", "bayar_three_axle", "classify", "finite_or_none", "ni_hu_li",
           "speed_limit"]


def bayar_factor(positions: Sequence[float], cornering_stiffness: Sequence[float]) -> float:
    """Bayar's S = Σ x_i C_i, N m/rad (axle positions + forward, stiffnesses > 0 per axle).

    Notes
    -----
    docs/design.md §6; thesis §3.5 (Bayar's 3-, 4- and 5-axle statements are its sign for n = 3, 4,
    5, see :func:`bayar_three_axle` and friends). S < 0 understeer, S = 0 neutral, S > 0 oversteer.
    """
    return float(np.dot(np.asarray(positions, float), np.asarray(cornering_stiffness, float)))


def _thesis_statement(front: float, rear: float) -> str:
    """The thesis's absolute-value form: understeer for |front| < |rear| (positive stiffnesses)."""
    if abs(front) == abs(rear):
        return NEUTRAL
    return UNDERSTEER if abs(front) < abs(rear) else OVERSTEER


def bayar_three_axle(a: float, b: float, c: float, c_front: float, c_middle: float, c_rear: float) -> str:
    """Bayar's three-axle statement as printed in the thesis (§3.5).

    Parameters
    ----------
    a, b, c : float
        Distances of the first, second and third axle from the CG, m (a ahead, b and c behind).
    c_front, c_middle, c_rear : float
        Axle cornering stiffnesses, N/rad (either all positive, or all negative as in the SAE
        convention the thesis also uses).

    Notes
    -----
    Neutral for a C_f = b C_m + c C_r, understeer for ``|a C_f| < |b C_m + c C_r|``, oversteer for
    ``|a C_f| > |b C_m + c C_r|``. It is the sign of S = Σ x_i C_i with x = (a, −b, −c).
    """
    return _thesis_statement(a * c_front, b * c_middle + c * c_rear)


def bayar_four_axle(a: float, b: float, c: float, d: float, c1: float, c2: float, c3: float, c4: float) -> str:
    """Bayar's four-axle statement (thesis §3.5): a, b ahead of the CG, c, d behind it.

    Notes
    -----
    Neutral for a C_1 + b C_2 = c C_3 + d C_4, understeer for ``|a C_1 + b C_2| < |c C_3 + d C_4|``;
    the sign of S with x = (a, b, −c, −d).
    """
    return _thesis_statement(a * c1 + b * c2, c * c3 + d * c4)


def bayar_five_axle(a: float, b: float, d: float, e: float, c1: float, c2: float, c4: float, c5: float) -> str:
    """The thesis's extension to five axles (§3.5), axle 3 at the CG.

    Notes
    -----
    Neutral for a C_1 + b C_2 = d C_4 + e C_5, understeer for ``|a C_1 + b C_2| < |d C_4 + e C_5|``;
    the sign of S with x = (a, b, 0, −d, −e) — valid only when the third axle sits at the CG
    (the middle axle's stiffness then does not enter), as on the 10RWTV.
    """
    return _thesis_statement(a * c1 + b * c2, d * c4 + e * c5)


def ni_hu_li(mass: float, a: float, b: float, c: float, d: float, track_width: float,
             lateral_stiffness: Sequence[float], longitudinal_stiffness: Sequence[float],
             complete: bool = False) -> dict[str, float]:
    """Ni, Hu and Li's four-axle stability factors, as printed in the thesis (3.62), (3.39), (3.63).

    Parameters
    ----------
    mass : float
        m, kg.
    a, b, c, d : float
        Distances of axles 1, 2 (ahead of the CG) and 3, 4 (behind it) from the CG, m.
    track_width : float
        B, m.
    lateral_stiffness, longitudinal_stiffness : sequence of 4 floats
        Per-*wheel* cornering stiffnesses K_y1..K_y4 (N/rad) and longitudinal slip stiffnesses
        K_x1..K_x4 (N per unit slip).
    complete : bool
        Use the complete A = Σ_{i<j} K_yi K_yj (x_i − x_j)² (all six axle pairs) instead of the
        printed (3.63), which has only the four front–rear pairs.

    Returns
    -------
    dict
        ``K_skid``, ``K_ackermann`` (s²/m²) and ``A``.

    Notes
    -----
    .. math::
        K_{skid} = \\frac{2m(cK_{y3} + dK_{y4} - aK_{y1} - bK_{y2})}
                        {4A + B^2 \\sum K_x \\sum K_y},\\qquad
        K_{Ack} = \\frac{m(cK_{y3} + dK_{y4} - aK_{y1} - bK_{y2})}{2A}

    with (3.63) :math:`A = (a+c)^2K_{y1}K_{y3} + (a+d)^2K_{y1}K_{y4} + (b+c)^2K_{y2}K_{y3} +
    (b+d)^2K_{y2}K_{y4}`. With axle stiffnesses C_i = 2K_yi and C_x = ΣK_x per side these are the
    general K = −mS/(CQ − S²) and K_skid = −mS/(CQ − S² + C C_x B²/2) *provided that*
    4A = CQ − S² = 4 Σ_{i<j} K_yi K_yj (x_i − x_j)² (Lagrange's identity). The printed (3.63)
    omits the pairs (1, 2) and (3, 4), i.e. (a − b)² K_y1 K_y2 + (c − d)² K_y3 K_y4, so as printed
    it is the general formula only when those vanish. The numerators — and hence the sign, which
    is all the thesis uses — agree in every case. ``complete=True`` restores the missing pairs.
    """
    ky = [float(k) for k in lateral_stiffness]
    kx = [float(k) for k in longitudinal_stiffness]
    if len(ky) != 4 or len(kx) != 4:
        raise SpecificationError("Ni, Hu and Li's formulas are for four axles: give four K_y and four K_x")
    k1, k2, k3, k4 = ky
    area = ((a + c) ** 2 * k1 * k3 + (a + d) ** 2 * k1 * k4 + (b + c) ** 2 * k2 * k3 + (b + d) ** 2 * k2 * k4)
    if complete:
        area += (a - b) ** 2 * k1 * k2 + (c - d) ** 2 * k3 * k4
    numerator = c * k3 + d * k4 - a * k1 - b * k2
    return {"K_skid": 2 * mass * numerator / (4 * area + track_width ** 2 * sum(kx) * sum(ky)),
            "K_ackermann": mass * numerator / (2 * area), "A": area}
