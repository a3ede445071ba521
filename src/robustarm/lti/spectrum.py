"""Eigenvalues of the small real matrices the bisections and searches evaluate by the hundred thousand.

:func:`eigvals` is ``numpy.linalg.eigvals`` of a real square matrix, the same LAPACK call (``dgeev`` through
NumPy's own gufunc) and so the same floats, without the wrapper's checks and conversions: half its cost on
an 8 x 8 matrix (13 us against 26 us here). The H-inf bisection (:mod:`.hinf`) calls it about 37 times a
norm, and a verification computes thousands of norms.
"""

from __future__ import annotations

import numpy as np

try:
    from numpy.linalg import _umath_linalg
except ImportError:   # pragma: no cover - a NumPy without the private gufunc module: the public function
    _umath_linalg = None


def eigvals(a: np.ndarray) -> np.ndarray:
    """The eigenvalues (complex) of a finite real square float64 array ``a``, as ``np.linalg.eigvals(a)`` gives
    them; a failure to converge, or an input NumPy's checks refuse, raises as NumPy does."""
    if _umath_linalg is not None and a.dtype == np.float64 and a.ndim == 2 and a.shape[0] == a.shape[1]:
        with np.errstate(invalid="ignore", over="ignore", divide="ignore", under="ignore"):
            w = _umath_linalg.eigvals(a, signature="d->D")
        if not np.isnan(w).any():
            return w
    return np.asarray(np.linalg.eigvals(a), dtype=complex)   # NumPy's checks and errors
