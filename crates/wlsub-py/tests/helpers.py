"""Independent references: the weighted least squares rule of the paper's (2.2), solved by numpy."""

import numpy as np


def nodes(nu, window):
    return np.arange(-nu, nu + 1) if window == "odd" else np.arange(-nu + 1, nu + 1)


def offsets(nu, window, arity):
    """x_α = c + (2α - b + 1)/(2b), c = 0 (odd) or 1/2 (even) (NOTES.md)."""
    c = 0.0 if window == "odd" else 0.5
    return [c + (2 * a - arity + 1) / (2 * arity) for a in range(arity)]


def wls_rule(lam, x, weight, degree):
    """r(x) = v(x)^T (V^T W V)^-1 V^T W by an SVD least squares solve of W^(1/2) V."""
    lam = np.asarray(lam, dtype=float)
    w = np.array([weight(abs(x - l)) for l in lam])
    v = np.vander(lam, degree + 1, increasing=True)
    s = np.sqrt(w)[:, None]
    # Column j of pinv(W^(1/2) V) W^(1/2) maps the data to the coefficients.
    coeffs = np.linalg.pinv(s * v) @ np.diag(np.sqrt(w))
    return np.vander([x], degree + 1, increasing=True)[0] @ coeffs
