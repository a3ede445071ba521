"""H-infinity norms of LTI systems: python-control's Hamiltonian bisection, in NumPy.

python-control 0.10's ``system_norm(sys, p="inf")`` builds its Hamiltonian
with ``gamma**2 I_p - D^T D`` and so fails for systems with fewer inputs than
outputs (such as ``T_xw`` of eq. (4.13): four outputs, two inputs). Padding the
input or output matrix with zero columns or rows makes the system square
without changing a single singular value, so we pad and then bisect.

The bisection is python-control 0.10's own (``control.sysnorm.system_norm``
without Slycot, continuous time), operation for operation, so the norms are
the same floats (``tests/test_imports.py`` compares them); it is written out
here because importing python-control costs a second (it imports SciPy's
signal and stats packages and matplotlib), and every design computes a norm.
"""

from __future__ import annotations

import numpy as np

from .. import _validate
from .spectrum import eigvals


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
    A = np.atleast_2d(_validate.float_array("A", A))
    B = np.atleast_2d(_validate.float_array("B", B))
    n = A.shape[0]
    C = np.eye(n) if C is None else np.atleast_2d(_validate.float_array("C", C))
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.atleast_2d(_validate.float_array("D", D))
    if np.max(eigvals(A).real) >= 0:
        return float("inf")
    outputs, inputs = D.shape
    size = max(outputs, inputs)
    B = np.hstack([B, np.zeros((n, size - inputs))])
    C = np.vstack([C, np.zeros((size - outputs, n))])
    D = np.pad(D, ((0, size - outputs), (0, size - inputs)))
    return float(_linf_norm(A, B, C, D, rtol))


def _linf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, tol: float) -> float:
    """``control.system_norm(control.ss(A, B, C, D), p="inf", tol=tol, method="scipy")`` of a continuous-time
    system with square ``D``: the bisection on the Hamiltonian's imaginary-axis eigenvalues."""
    if np.any(np.isclose(eigvals(A).real, 0.0)):  # a pole on the imaginary axis
        return float("inf")
    identity = np.eye(len(D))
    n = len(A)
    if not D.any():
        # D = 0, every norm a design computes: the same Hamiltonian without the products by zero (A + 0, the
        # identity's products and the inverse of gamma^2 I are exact), filled into one array.
        H = np.empty((2 * n, 2 * n))
        H[:n, :n], H[n:, :n], H[n:, n:] = A, -C.T @ C, -A.T

        def hamiltonian(gamma: float) -> np.ndarray:
            H[:n, n:] = (B * (1.0 / gamma**2)) @ B.T
            return H
    else:
        def hamiltonian(gamma: float) -> np.ndarray:
            inv_r = np.linalg.inv(identity * gamma**2 - D.T @ D)
            top_left = A + B @ inv_r @ D.T @ C
            return np.block([[top_left, B @ inv_r @ B.T], [-C.T @ (identity + D @ inv_r @ D.T) @ C, -top_left.T]])

    def on_axis(gamma: float) -> bool:  # gamma <= the norm: the Hamiltonian has an imaginary eigenvalue
        return bool((np.abs(eigvals(hamiltonian(gamma)).real) <= 1e-8).any())   # np.isclose(., 0)

    lower = np.linalg.norm(D, ord=2)
    upper = max(1.0, 2.0 * lower)
    while on_axis(upper):
        upper *= 2.0
    gamma = upper
    while (upper - lower) / upper > tol:
        gamma = (upper + lower) / 2.0
        if on_axis(gamma):
            lower = gamma
        else:
            upper = gamma
    return gamma   # the last midpoint, as python-control returns
