"""H-infinity norms of LTI systems, through python-control.

python-control 0.10's ``system_norm(sys, p="inf")`` builds its Hamiltonian
with ``gamma**2 I_p - D^T D`` and so fails for systems with fewer inputs than
outputs (such as ``T_xw`` of eq. (4.13): four outputs, two inputs). Padding the
input or output matrix with zero columns or rows makes the system square
without changing a single singular value, so we pad and then call it.
"""

from __future__ import annotations

import numpy as np
import control


def hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray | None = None, D: np.ndarray | None = None,
              *, rtol: float = 1e-9) -> float:
    """``||C (sI - A)^-1 B + D||_inf`` for a stable ``A``; ``inf`` if ``A`` is not stable.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices; ``C`` defaults to the identity (all states are
        outputs) and ``D`` to zero.
    rtol : float
        Relative tolerance of the Hamiltonian bisection.

    Returns
    -------
    float
        The peak gain over frequency (largest singular value).

    Examples
    --------
    >>> round(hinf_norm(np.array([[-2.0]]), np.array([[1.0]])), 6)
    0.5
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.atleast_2d(np.asarray(B, dtype=float))
    n = A.shape[0]
    C = np.eye(n) if C is None else np.atleast_2d(np.asarray(C, dtype=float))
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.atleast_2d(np.asarray(D, dtype=float))
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return float("inf")
    outputs, inputs = D.shape
    size = max(outputs, inputs)
    B = np.hstack([B, np.zeros((n, size - inputs))])
    C = np.vstack([C, np.zeros((size - outputs, n))])
    D = np.pad(D, ((0, size - outputs), (0, size - inputs)))
    return float(control.system_norm(control.ss(A, B, C, D), p="inf", tol=rtol, print_warning=False))
