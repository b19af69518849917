"""The exponential fit of the first fragment length (paper figure 2) and its selection."""
import math

import numpy as np
import pandas as pd

FIT_MODEL = "L1 = a * exp(b * alpha)"
FIT_METHOD = ("linear least squares of ln L1 against alpha (equal weights); 1-sigma "
              "uncertainties from the residual scatter (standard errors)")
FIT_MAX_FRACTION = 0.5


def fit_selection(max_fraction):
    """The selection of the fitted runs, in words."""
    return (f"runs whose first fragment spans at most {max_fraction:g} of the chain, "
            f"L1 <= {max_fraction:g} (n - 1), to stay clear of the cap L1 = n - 1 and of the "
            "fixed far end")


def fit_exponential(alpha, length):
    """Fit L = a exp(b alpha) by least squares on ln L.

    Returns {a, a_err, b, b_err, ln_a, ln_a_err, cov_ln_a_b, n_points, rms_ln,
    alpha_min, alpha_max}; a_err = a * ln_a_err. Needs >= 3 points with >= 2
    distinct alphas and L > 0 (ValueError otherwise).
    """
    x = np.asarray(alpha, dtype=float)
    y = np.asarray(length, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError("alpha and length must be 1-d arrays of the same length")
    if len(x) < 3 or np.unique(x).size < 2:
        raise ValueError(f"an exponential fit needs >= 3 points at >= 2 alphas, got {len(x)}")
    if not np.all(np.isfinite(x)) or not np.all(np.isfinite(y)) or np.any(y <= 0):
        raise ValueError("lengths must be finite and > 0")
    ly = np.log(y)
    A = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(A, ly, rcond=None)
    resid = ly - A @ coef
    dof = len(x) - 2
    s2 = float(resid @ resid) / dof if dof > 0 else 0.0
    cov = s2 * np.linalg.inv(A.T @ A)
    ln_a, b = (float(c) for c in coef)
    ln_a_err, b_err = (float(math.sqrt(max(v, 0.0))) for v in np.diag(cov))
    a = math.exp(ln_a)
    return {"a": a, "a_err": a * ln_a_err, "b": b, "b_err": b_err, "ln_a": ln_a,
            "ln_a_err": ln_a_err, "cov_ln_a_b": float(cov[0, 1]), "n_points": int(len(x)),
            "rms_ln": float(math.sqrt(np.mean(resid ** 2))),
            "alpha_min": float(x.min()), "alpha_max": float(x.max())}


def _fit_or_none(alpha, length):
    try:
        return fit_exponential(alpha, length)
    except ValueError:
        return None


def pm(value, err):
    """value ± err with the error to 2 significant digits."""
    if not err or not math.isfinite(err):
        return f"{value:.4g}"
    digits = max(0, 1 - int(math.floor(math.log10(abs(err)))))
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def first_fragment_fit(df, max_fraction=FIT_MAX_FRACTION):
    """The fit of figure 2: (fit dict, mask of the fitted rows of df).

    Fitted: the rows with L1 <= max_fraction (n - 1) and L1 < n - 1, all n together;
    the dict also holds a fit per n and, for comparison, the fit on every run
    with L1 < n - 1 ("uncapped"). ValueError if the fitted rows allow no fit.
    """
    L = df["first_fragment_length"].to_numpy(float)
    n = df["n"].to_numpy()
    alpha = df["alpha"].to_numpy(float)
    fitted = (L <= max_fraction * (n - 1)) & (L < n - 1)
    out = {"model": FIT_MODEL, "method": FIT_METHOD, "selection": fit_selection(max_fraction),
           "max_fraction": max_fraction}
    try:
        out.update(fit_exponential(alpha[fitted], L[fitted]))
    except ValueError as exc:
        raise ValueError(f"no exponential fit: {exc}") from None
    per_n = {str(k): _fit_or_none(alpha[fitted & (n == k)], L[fitted & (n == k)])
             for k in sorted(set(n[fitted].tolist()))}
    out["per_n"] = {k: v for k, v in per_n.items() if v is not None}
    uncapped = L < n - 1
    fit = _fit_or_none(alpha[uncapped], L[uncapped])
    out["uncapped"] = None if fit is None else dict(fit, selection="every run with L1 < n - 1")
    out["ns"] = sorted(int(k) for k in set(n.tolist()))
    # n-independence: at how many alphas with fitted runs of several n do they all agree
    shared = pd.DataFrame({"a": df["alpha_requested"].to_numpy()[fitted], "L": L[fitted]})
    groups = [g["L"] for _, g in shared.groupby("a") if len(g) > 1]
    out["alphas_with_several_n"] = len(groups)
    out["alphas_where_all_n_agree"] = int(sum(g.nunique() == 1 for g in groups))
    # is the growth exponential over the whole range? the slope b below and above the
    # median alpha of the fitted runs
    split = float(np.median(np.unique(alpha[fitted])))
    out["split_alpha"] = split
    out["halves"] = {"low": _fit_or_none(alpha[fitted & (alpha <= split)],
                                         L[fitted & (alpha <= split)]),
                     "high": _fit_or_none(alpha[fitted & (alpha > split)],
                                          L[fitted & (alpha > split)])}
    out["excluded"] = [[int(k), float(a), int(v)] for k, a, v in
                       zip(n[~fitted], df["alpha_requested"].to_numpy()[~fitted], L[~fitted])]
    return out, fitted
