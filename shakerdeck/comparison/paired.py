"""Paired statistics of two variants over seeds: the differences d_k = b_k − a_k of the same seed k.

With K seeds the mean difference has the standard error s_d/√K and t = mean/SE follows Student's t with K − 1
degrees of freedom when the variants agree. A variant *differs* when the two-sided p of t is below ``ALPHA``
(1 %); otherwise it *agrees within* |mean| + t_crit·SE (the 99 % bound on the true difference). On a
cell-by-cell field the same t of each cell is its z; with no difference, mean z² = (K − 1)/(K − 3) and
|z| > 3 happens in a known fraction of the cells (:func:`field_comparison` reports both).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

ALPHA = 0.01


def paired_difference(a: np.ndarray, b: np.ndarray, alpha: float = ALPHA) -> dict:
    """Statistics of ``b − a`` paired by index (NaN pairs dropped); see the module docstring."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    d = b[ok] - a[ok]
    k = int(d.size)
    out: dict = {
        "n": k,
        "mean_a": float(np.mean(a[ok])) if k else math.nan,
        "mean_b": float(np.mean(b[ok])) if k else math.nan,
    }
    if k < 2:
        return {
            **out,
            "mean": float(d.mean()) if k else math.nan,
            "se": math.nan,
            "t": math.nan,
            "p": math.nan,
            "verdict": "undecided",
            "text": f"undecided ({k} paired seed{'s' if k != 1 else ''})",
        }
    mean = float(d.mean())
    se = float(d.std(ddof=1) / math.sqrt(k))
    crit = float(stats.t.ppf(1.0 - alpha / 2.0, k - 1))
    if se == 0.0:
        t, p = (0.0, 1.0) if mean == 0.0 else (math.copysign(math.inf, mean), 0.0)
    else:
        t = mean / se
        p = float(2.0 * stats.t.sf(abs(t), k - 1))
    rel = mean / abs(out["mean_a"]) if out["mean_a"] else math.nan
    if p < alpha:
        verdict, text = "differ", f"differ by {mean:+.3g} ± {se:.2g} ({rel:+.0%})"
    else:
        verdict, text = "agree", f"agree within {abs(mean) + crit * se:.3g}"
    return {
        **out,
        "mean": mean,
        "se": se,
        "t": t,
        "p": p,
        "t_crit": crit,
        "relative": rel,
        "verdict": verdict,
        "text": text,
    }


def field_comparison(a: np.ndarray, b: np.ndarray) -> dict:
    """Cell-by-cell paired z of ``b − a`` for fields stacked over seeds (shape (K, ny, nx), NaN = empty cell).

    Returns the number of cells with a z (every seed filled, a spread), mean z², its expectation with no
    difference (K − 1)/(K − 3) (K > 3), and the fraction of cells with |z| > 3 with its expectation.
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    k = a.shape[0]
    d = b - a
    full = np.all(np.isfinite(d), axis=0)
    sd = np.std(np.where(full, d, 0.0), axis=0, ddof=1) if k > 1 else np.zeros(d.shape[1:])
    use = full & (sd > 0)
    z = np.mean(d[:, use], axis=0) / (sd[use] / math.sqrt(k)) if k > 1 else np.array([])
    expect_z2 = (k - 1) / (k - 3) if k > 3 else math.nan
    expect_frac = float(2.0 * stats.t.sf(3.0, k - 1)) if k > 1 else math.nan
    return {
        "n_seeds": k,
        "n_cells": int(use.sum()),
        "mean_z2": float(np.mean(z**2)) if z.size else math.nan,
        "mean_z2_expected": expect_z2,
        "frac_abs_z_gt_3": float(np.mean(np.abs(z) > 3)) if z.size else math.nan,
        "frac_abs_z_gt_3_expected": expect_frac,
    }
