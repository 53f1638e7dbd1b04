"""LS against WLS on noisy data with outliers: refine the samples, compare with the true curve.

    pip install ./crates/wlsub-py matplotlib
    python crates/wlsub-py/examples/ls_vs_wls.py [out.png]

The data are `wlsub noise`'s: 101 samples of sin(2πx) + 0.5 cos(6πx), Gaussian noise σ = 0.1 and
5% of the samples moved by ±1. Each scheme refines the polygon (x_i, y_i) 4 levels; the legend
gives its RMSE against the true function over x ∈ [0.1, 0.9].
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import wlsub


def truth(x):
    return np.sin(2 * np.pi * x) + 0.5 * np.cos(6 * np.pi * x)


def main(out="ls_vs_wls.png"):
    rng = np.random.default_rng(2024)
    x = np.linspace(0, 1, 101)
    y = truth(x) + rng.normal(0, 0.1, x.size)
    outliers = rng.choice(x.size, size=5, replace=False)
    y[outliers] += rng.choice([-1.0, 1.0], size=5)
    samples = np.stack([x, y], axis=1)

    schemes = [
        ("LS, ν = 3", wlsub.Scheme(nu=3), "tab:blue"),
        ("WLS gaussian:4, ν = 4", wlsub.Scheme(weight="gaussian:4", nu=4), "tab:orange"),
        ("WLS inverse:1, ν = 3", wlsub.Scheme(weight="inverse:1", nu=3), "tab:purple"),
        ("robust bisquare, ν = 8, p = 3", wlsub.Scheme(nu=8, degree=3, robust="bisquare"), "tab:green"),
    ]
    fig, ax = plt.subplots(figsize=(10, 5.5), dpi=90)
    fine = np.linspace(0, 1, 1000)
    ax.plot(fine, truth(fine), color="black", lw=2.5, alpha=0.35, label="true curve")
    ax.scatter(x, y, s=10, color="grey", zorder=3, label="noisy samples")
    ax.scatter(x[outliers], y[outliers], s=40, facecolors="none", edgecolors="red", zorder=4, label="outliers")
    for name, scheme, colour in schemes:
        curve = wlsub.refine(samples, scheme, levels=4)
        inside = (curve[:, 0] >= 0.1) & (curve[:, 0] <= 0.9)
        rmse = np.sqrt(np.mean((curve[inside, 1] - truth(curve[inside, 0])) ** 2))
        ax.plot(curve[:, 0], curve[:, 1], color=colour, lw=1.4, label=f"{name}: RMSE {rmse:.4f}")
        print(f"{name:32} RMSE {rmse:.4f}")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title("WLS subdivision of noisy samples with outliers (4 levels)")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
