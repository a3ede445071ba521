"""Butcher tableaus as data: ``(c, A, b, e, order, fsal)`` of float64 arrays for the compiled loop.

``c`` (s,) are the stage times, ``A`` (s, s) the strictly lower-triangular
stage weights, ``b`` (s,) the solution weights and ``e`` (s,) the embedded
error weights ``b - b_hat`` (zeros for a method without an error estimate).
``fsal`` ("first same as last") says the last stage is evaluated at the new
solution (``A[-1] == b``), so an accepted step's last stage is the next
step's first. The arrays are read-only module constants; the loop receives
them as arguments, so one compiled loop serves every tableau.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Tableau(NamedTuple):
    """An explicit Runge-Kutta method (numba sees a plain heterogeneous tuple)."""

    c: np.ndarray
    A: np.ndarray
    b: np.ndarray
    e: np.ndarray
    order: int
    fsal: bool


def _frozen(rows) -> np.ndarray:
    arr = np.array(rows, dtype=np.float64)
    arr.setflags(write=False)
    return arr


RK4 = Tableau(
    c=_frozen([0.0, 0.5, 0.5, 1.0]),
    A=_frozen([[0.0, 0.0, 0.0, 0.0],
               [0.5, 0.0, 0.0, 0.0],
               [0.0, 0.5, 0.0, 0.0],
               [0.0, 0.0, 1.0, 0.0]]),
    b=_frozen([1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0]),
    e=_frozen([0.0, 0.0, 0.0, 0.0]),
    order=4,
    fsal=False,
)
"""The classic fourth-order Runge-Kutta method (fixed step only: no error estimate)."""

_DP_B = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0]

DOPRI5 = Tableau(
    c=_frozen([0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0]),
    A=_frozen([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
               [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
               [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0, 0.0],
               [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
               [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0, 0.0],
               [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0, 0.0],
               _DP_B]),
    b=_frozen(_DP_B),
    # b - b_hat (Hairer, Norsett & Wanner's DOPRI5 error coefficients)
    e=_frozen([71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0,
               -1.0 / 40.0]),
    order=5,
    fsal=True,
)
"""Dormand-Prince 5(4): fifth-order solution, fourth-order embedded estimate, FSAL."""

TABLEAUS = {"rk4": RK4, "dopri5": DOPRI5}
"""Tableaus by method name."""
