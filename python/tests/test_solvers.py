"""compdisp.solvers on an operator written in Python: SART from compdisp
against SART written in NumPy from its definition (Kak & Slaney; the
Layered 3D listing), with the per-iteration callback."""
import numpy as np
import pytest

import compdisp


class Blur(compdisp.solvers.LinearOperator):
    """A non-negative 1-D blur (rows x cols), applied matrix-free from Python."""

    def __init__(self, a):
        super().__init__()
        self.a = a.astype(np.float32)

    def rows(self):
        return self.a.shape[0]

    def cols(self):
        return self.a.shape[1]

    def apply(self, x):
        return self.a @ x

    def apply_adjoint(self, y):
        return self.a.T @ y


def blur_matrix(n):
    a = np.zeros((n, n))
    for i in range(n):
        for j, w in ((i - 1, 0.25), (i, 0.5), (i + 1, 0.25)):
            if 0 <= j < n:
                a[i, j] = w
    return a


def sart_numpy(a, b, x, lower, upper, iterations):
    w = 1 / a.sum(axis=1)
    v = 1 / a.sum(axis=0)
    x = np.clip(x, lower, upper)
    for _ in range(iterations):
        x = np.clip(x + v * (a.T @ (w * (b - a @ x))), lower, upper)
    return x


def test_sart_matches_numpy_and_calls_back_every_iteration():
    n = 40
    a = blur_matrix(n)
    truth = np.clip(np.sin(np.arange(n) / 3.0) * 0.6 + 0.5, 0, 1)
    b = (a @ truth).astype(np.float32)
    seen = []

    def callback(k, x):
        seen.append((k, x.copy()))
        return None  # record the residual PSNR

    r = compdisp.solvers.sart(Blur(a), b, lower=0.0, upper=1.0, iterations=12, callback=callback)
    expected = sart_numpy(a.astype(np.float32).astype(np.float64), b.astype(np.float64), np.zeros(n), 0.0, 1.0, 12)
    np.testing.assert_allclose(r["x"], expected, atol=2e-5)
    assert r["iterations"] == 12 and r["status"] == "max iterations"
    assert [k for k, _ in seen] == list(range(13))  # the initial guess and every iterate
    np.testing.assert_allclose(seen[-1][1], r["x"], atol=0)
    # The recorded errors are the residual PSNRs of those iterates, and they improve.
    for (k, x), db in zip(seen, r["error_db"]):
        res = np.sum((b.astype(np.float64) - a @ x) ** 2)
        assert db == pytest.approx(10 * np.log10(n / res), rel=1e-4)
    assert r["error_db"][-1] > r["error_db"][0] + 10


def test_callback_score_and_early_stop():
    n = 20
    a = blur_matrix(n)
    b = (a @ np.full(n, 0.5)).astype(np.float32)
    # A score that stops improving after iteration 3: tolerance 0.5 dB stops there.
    r = compdisp.solvers.sart(Blur(a), b, iterations=50, tolerance_db=0.5, callback=lambda k, x: float(min(k, 3)))
    assert r["status"] == "converged" and r["iterations"] == 4
    assert r["error_db"] == [0.0, 1.0, 2.0, 3.0, 3.0]


def test_projected_gradient_reaches_the_bounded_solution():
    n = 30
    a = blur_matrix(n)
    truth = np.linspace(0.1, 0.9, n)
    b = (a @ truth).astype(np.float32)
    r = compdisp.solvers.projected_gradient(Blur(a), b, lower=0.0, upper=1.0, iterations=300)
    assert np.max(np.abs(a @ r["x"] - b)) < 1e-3


def test_operator_errors():
    class Wrong(Blur):
        def apply(self, x):
            return np.zeros(3, np.float32)

    with pytest.raises(ValueError, match="returned 3 values"):
        compdisp.solvers.sart(Wrong(blur_matrix(8)), np.ones(8, np.float32))
    with pytest.raises(ValueError, match="b: 8 values"):
        compdisp.solvers.sart(Blur(blur_matrix(8)), np.ones(5, np.float32))
