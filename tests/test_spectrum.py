"""lti.spectrum.eigvals: NumPy's eigenvalues without NumPy's wrapper, so the same floats, and NumPy's errors."""

import numpy as np
import pytest

from robustarm.lti.spectrum import eigvals


@pytest.mark.parametrize("n", [1, 2, 4, 8, 12])
def test_the_same_floats_as_numpy(n):
    rng = np.random.default_rng(n)
    for _ in range(20):
        a = rng.normal(size=(n, n)) * rng.uniform(0.01, 100.0)
        np.testing.assert_array_equal(eigvals(a), np.linalg.eigvals(a).astype(complex))
    jordan = np.array([[-2.0, 1.0], [0.0, -2.0]])   # defective, real: NumPy returns a real array, we complex
    np.testing.assert_array_equal(eigvals(jordan), np.linalg.eigvals(jordan))


def test_a_non_finite_matrix_raises_as_numpy_does():
    bad = np.array([[np.nan, 1.0], [0.0, 1.0]])
    with pytest.raises(np.linalg.LinAlgError, match="infs or NaNs"):
        eigvals(bad)
    with pytest.raises(np.linalg.LinAlgError):
        eigvals(np.ones((2, 3)))
