#!/usr/bin/env python3
"""Reference ("peer") fixtures for `vestib::study::stats` (host/src/study/stats/).

The Rust unit tests in host/src/study/stats/*.rs read the JSON files this script
writes to tests/fixtures/stats/ and compare every number to 1e-8 relative
(1e-12 absolute near zero). CI has no Python: the JSON files are committed,
this script only regenerates them.

How to run (from the repository root):

    python3 -m venv ~/.cache/vestib/stats-venv
    ~/.cache/vestib/stats-venv/bin/pip install numpy scipy statsmodels
    ~/.cache/vestib/stats-venv/bin/python tests/peer/stats_fixtures.py

Versions that produced the committed fixtures (also written into every JSON
file under "versions"):

    Python 3.11.7, numpy 2.4.6, scipy 1.17.1, statsmodels 0.15.0

What comes from where:

* Logistic regression: statsmodels.api.Logit(...).fit(method="newton") --
  params, bse, z (tvalues), pvalues, conf_int (95 %), llf, llnull,
  prsquared. Cox & Snell and Nagelkerke R^2 and the omnibus chi-square are
  computed here from statsmodels' llf / llnull with the textbook formulas, and
  again ("*_closed_form") from the exact intercept-only log-likelihood
  n1 ln(n1/n) + n0 ln(n0/n): statsmodels gets llnull by a Nelder-Mead + BFGS fit,
  accurate to only ~1e-10 relative.
* Spearman: scipy.stats.spearmanr; average ranks: scipy.stats.rankdata;
  exact permutation p: scipy.stats.permutation_test(permutation_type="pairings",
  n_resamples=inf) on tie-free data (scipy's two-sided p doubles the smaller
  one-sided p, which equals the |r| >= |r_obs| rule when the permutation
  distribution is symmetric, as it is without ties).
* Chi-square: scipy.stats.chi2_contingency (correction=False for Pearson,
  correction=True for Yates on 2x2, lambda_="log-likelihood" with
  correction=False for G^2), scipy.stats.fisher_exact (two-sided/less/greater).
  The linear-by-linear statistic (N-1) r^2 is computed here with numpy
  (no scipy function exists for it).
* Hosmer-Lemeshow: statsmodels has no Hosmer-Lemeshow test, so the grouping
  rule documented in host/src/study/stats/hosmer_lemeshow.rs is re-implemented
  INDEPENDENTLY below (`hl_independent`, numpy only, written from the prose
  description, not from the Rust code). For information only, the SAS
  PROC LOGISTIC LACKFIT grouping rule is also computed (`hl_sas_rule`); the
  Rust code does not implement it.
* Descriptives: numpy (mean, std/var with ddof=1, min, max, median, sum).
"""

import json
import math
import os
import platform
import sys
import warnings

import numpy as np
import scipy
import scipy.stats as st
import statsmodels
import statsmodels.api as sm

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.normpath(os.path.join(HERE, "..", "fixtures", "stats"))

VERSIONS = {
    "python": platform.python_version(),
    "numpy": np.__version__,
    "scipy": scipy.__version__,
    "statsmodels": statsmodels.__version__,
}


def clean(obj):
    """Make an object JSON-safe: numpy -> python, NaN/inf -> None."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return clean(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def write(name, payload):
    payload = dict(payload)
    payload["versions"] = VERSIONS
    payload["generator"] = "tests/peer/stats_fixtures.py"
    path = os.path.join(OUT, name)
    with open(path, "w") as f:
        json.dump(clean(payload), f, indent=1, sort_keys=True)
        f.write("\n")
    print(f"wrote {path} ({os.path.getsize(path)} bytes)")


# ---------------------------------------------------------------- logistic


def fit_logit(y, cols, names):
    """statsmodels Logit with constant LAST (SPSS order); returns a dict."""
    X = np.column_stack([np.asarray(c, dtype=float) for c in cols] + [np.ones(len(y))])
    model = sm.Logit(np.asarray(y, dtype=float), X)
    res = model.fit(method="newton", maxiter=100, tol=1e-12, disp=False)
    n = len(y)
    llf, llnull = float(res.llf), float(res.llnull)
    cs = 1.0 - math.exp(-(2.0 / n) * (llf - llnull))
    nk = cs / (1.0 - math.exp(2.0 * llnull / n))
    ci = np.asarray(res.conf_int(alpha=0.05))
    k = len(cols)
    chi2 = 2.0 * (llf - llnull)
    # statsmodels computes llnull by numerically fitting the constant-only model
    # (Nelder-Mead then BFGS), which is accurate to ~1e-10 relative only; the exact
    # value has a closed form. Both are recorded, with the statistics from each.
    yv = np.asarray(y, dtype=float)
    n1 = float(yv.sum())
    n0 = n - n1
    ll0 = n1 * math.log(n1 / n) + n0 * math.log(n0 / n)
    cs0 = 1.0 - math.exp(-(2.0 / n) * (llf - ll0))
    chi2_0 = 2.0 * (llf - ll0)
    return {
        "names": list(names) + ["const"],
        "params": res.params,
        "bse": res.bse,
        "z": res.tvalues,
        "wald": np.asarray(res.tvalues) ** 2,
        "pvalues": res.pvalues,
        "odds_ratio": np.exp(res.params),
        "conf_int_low": ci[:, 0],
        "conf_int_high": ci[:, 1],
        "or_ci_low": np.exp(ci[:, 0]),
        "or_ci_high": np.exp(ci[:, 1]),
        "llf": llf,
        "llnull": llnull,
        "minus2ll": -2.0 * llf,
        "prsquared": float(res.prsquared),
        "cox_snell_r2": cs,
        "nagelkerke_r2": nk,
        "omnibus_chi2": chi2,
        "omnibus_df": k,
        "omnibus_p": st.chi2.sf(chi2, k),
        "llnull_closed_form": ll0,
        "cox_snell_r2_closed_form": cs0,
        "nagelkerke_r2_closed_form": cs0 / (1.0 - math.exp(2.0 * ll0 / n)),
        "omnibus_chi2_closed_form": chi2_0,
        "omnibus_p_closed_form": st.chi2.sf(chi2_0, k),
        "fitted": res.predict(X),
        "converged": bool(res.mle_retvals["converged"]),
        "iterations": int(res.mle_retvals["iterations"]),
    }


def try_logit(y, cols, names):
    """Record what statsmodels does on a problematic data set."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            X = np.column_stack([np.asarray(c, dtype=float) for c in cols] + [np.ones(len(y))])
            res = sm.Logit(np.asarray(y, dtype=float), X).fit(
                method="newton", maxiter=100, disp=False)
            outcome = {
                "raised": None,
                "params": res.params,
                "llf": float(res.llf),
                "converged": bool(res.mle_retvals["converged"]),
            }
        except Exception as exc:  # noqa: BLE001 - recording behaviour
            outcome = {"raised": f"{type(exc).__name__}: {exc}"}
    outcome["warnings"] = sorted({f"{w.category.__name__}: {w.message}" for w in caught})
    return outcome


# ------------------------------------------------------- Hosmer-Lemeshow


def hl_independent(y, p, g=10):
    """Independent implementation of the documented vestib rule.

    Rule (from the Rust doc comment, restated): sort observations by
    predicted probability; observations with exactly equal predicted
    probability form a block that is never split. With N observations and
    g requested groups, the cut points are the type-1 (inverse empirical
    CDF) g-quantiles q_k = p_(ceil(k N / g)), k = 1..g-1, and group k is the
    right-closed interval (q_{k-1}, q_k]. Empty intervals disappear, so
    fewer than g groups can result. chi2 = sum over groups of
    (O1-E1)^2/E1 + (O0-E0)^2/E0, df = (number of groups) - 2.
    """
    y = np.asarray(y, dtype=float)
    p = np.asarray(p, dtype=float)
    n = len(p)
    ps = np.sort(p, kind="mergesort")
    cuts = [ps[math.ceil(k * n / g) - 1] for k in range(1, g)]
    # label each observation by the number of cut points strictly below it
    labels = np.array([sum(1 for c in cuts if c < v) for v in p])
    groups = []
    for lab in sorted(set(labels.tolist())):
        m = labels == lab
        nn = int(m.sum())
        o1 = float(y[m].sum())
        e1 = float(p[m].sum())
        groups.append({
            "n": nn, "observed_1": o1, "expected_1": e1,
            "observed_0": nn - o1, "expected_0": nn - e1,
            "p_low": float(p[m].min()), "p_high": float(p[m].max()),
        })
    chi2 = sum((gr["observed_1"] - gr["expected_1"]) ** 2 / gr["expected_1"]
               + (gr["observed_0"] - gr["expected_0"]) ** 2 / gr["expected_0"]
               for gr in groups)
    df = len(groups) - 2
    return {"groups": groups, "chi2": chi2, "df": df, "p": st.chi2.sf(chi2, df)}


def hl_sas_rule(y, p, g=10):
    """SAS PROC LOGISTIC LACKFIT grouping (information only, not in Rust).

    Target M = floor(N/g + 0.5); blocks of equal predicted probability are
    not split; a block of size b joins the current group (holding c) when
    c < M and c + floor(b/2) <= M, else it starts a new group; a last group
    holding no more than floor(N/(2g)) subjects ("[0.05 N]" for g = 10 in the
    SAS/STAT PROC LOGISTIC documentation) is merged into the previous one.
    """
    y = np.asarray(y, dtype=float)
    p = np.asarray(p, dtype=float)
    n = len(p)
    order = np.argsort(p, kind="mergesort")
    m_target = int(math.floor(n / g + 0.5))
    blocks = []
    i = 0
    while i < n:
        j = i
        while j + 1 < n and p[order[j + 1]] == p[order[i]]:
            j += 1
        blocks.append(order[i:j + 1])
        i = j + 1
    groups = [list(blocks[0])]
    for b in blocks[1:]:
        c = len(groups[-1])
        if c < m_target and c + len(b) // 2 <= m_target:
            groups[-1].extend(b)
        else:
            groups.append(list(b))
    if len(groups) > 1 and len(groups[-1]) <= n // (2 * g):
        last = groups.pop()
        groups[-1].extend(last)
    chi2 = 0.0
    out = []
    for gr in groups:
        idx = np.array(gr)
        o1, e1, nn = float(y[idx].sum()), float(p[idx].sum()), len(idx)
        chi2 += (o1 - e1) ** 2 / e1 + ((nn - o1) - (nn - e1)) ** 2 / (nn - e1)
        out.append({"n": nn, "observed_1": o1, "expected_1": e1})
    df = len(groups) - 2
    return {"groups": out, "chi2": chi2, "df": df, "p": st.chi2.sf(chi2, df)}


# -------------------------------------------------------------- helpers


def describe(v):
    v = np.asarray(v, dtype=float)
    ok = v[~np.isnan(v)]
    return {
        "n": int(ok.size), "missing": int(v.size - ok.size),
        "mean": ok.mean(), "sd": ok.std(ddof=1), "variance": ok.var(ddof=1),
        "min": ok.min(), "max": ok.max(), "median": np.median(ok), "sum": ok.sum(),
        "values": v,
    }


def spearman_case(name, x, y):
    r = st.spearmanr(x, y)
    return {"name": name, "x": x, "y": y, "r": r.statistic, "p": r.pvalue,
            "rank_x": st.rankdata(x), "rank_y": st.rankdata(y)}


def linear_by_linear(t):
    t = np.asarray(t, dtype=float)
    n = t.sum()
    r_idx = np.arange(1, t.shape[0] + 1, dtype=float)
    c_idx = np.arange(1, t.shape[1] + 1, dtype=float)
    rm = (t.sum(axis=1) * r_idx).sum() / n
    cm = (t.sum(axis=0) * c_idx).sum() / n
    cov = (t * np.outer(r_idx - rm, c_idx - cm)).sum()
    vr = (t.sum(axis=1) * (r_idx - rm) ** 2).sum()
    vc = (t.sum(axis=0) * (c_idx - cm) ** 2).sum()
    r = cov / math.sqrt(vr * vc)
    m2 = (n - 1) * r * r
    return m2, st.chi2.sf(m2, 1)


def chi2_case(name, table):
    t = np.asarray(table)
    plain = st.chi2_contingency(t, correction=False)
    g2 = st.chi2_contingency(t, correction=False, lambda_="log-likelihood")
    lbl, lbl_p = linear_by_linear(t)
    exp = plain.expected_freq
    case = {
        "name": name, "table": t,
        "chi2": plain.statistic, "p": plain.pvalue, "df": plain.dof,
        "expected": exp,
        "g2": g2.statistic, "g2_p": g2.pvalue,
        "linear_by_linear": lbl, "linear_by_linear_p": lbl_p,
        "cells_expected_below_5": int((exp < 5).sum()),
        "min_expected": exp.min(),
    }
    if t.shape == (2, 2):
        yates = st.chi2_contingency(t, correction=True)
        case["yates_chi2"] = yates.statistic
        case["yates_p"] = yates.pvalue
        case["fisher_p"] = st.fisher_exact(t, alternative="two-sided").pvalue
        case["fisher_p_less"] = st.fisher_exact(t, alternative="less").pvalue
        case["fisher_p_greater"] = st.fisher_exact(t, alternative="greater").pvalue
    return case


# ------------------------------------------------------------------ main


def main():
    os.makedirs(OUT, exist_ok=True)

    # ---------------- Spector & Mazzeo (1980), statsmodels.datasets.spector
    spector = sm.datasets.spector.load_pandas().data
    gpa = spector["GPA"].to_numpy(float)
    tuce = spector["TUCE"].to_numpy(float)
    psi = spector["PSI"].to_numpy(float)
    grade = spector["GRADE"].to_numpy(float)
    fit = fit_logit(grade, [gpa, tuce, psi], ["GPA", "TUCE", "PSI"])
    gpa_missing = gpa.copy()
    gpa_missing[[3, 17]] = np.nan
    write("spector.json", {
        "source": "Spector & Mazzeo (1980), statsmodels.datasets.spector",
        "data": {"GPA": gpa, "TUCE": tuce, "PSI": psi, "GRADE": grade},
        "logit": fit,
        "hosmer_lemeshow": hl_independent(grade, fit["fitted"]),
        "hosmer_lemeshow_sas_rule_info_only": hl_sas_rule(grade, fit["fitted"]),
        "spearman": [
            spearman_case("GPA~TUCE", gpa, tuce),
            spearman_case("GPA~GRADE", gpa, grade),
            spearman_case("TUCE~PSI", tuce, psi),
        ],
        "describe": {"GPA": describe(gpa), "TUCE": describe(tuce),
                     "GPA_with_missing": describe(gpa_missing)},
    })

    # ---------------- study-like data: minutes/day vs dizziness (n = 52)
    rng = np.random.default_rng(20240611)
    n = 52
    sedentary = np.round(rng.normal(500, 80, n))
    light = np.round(rng.normal(300, 60, n))
    moderate = np.round(np.clip(rng.normal(30, 12, n), 0, None))
    vigorous = np.round(np.clip(rng.gamma(1.5, 3.5, n), 0, None))
    eta = -1.0 + 0.006 * (sedentary - 500) - 0.004 * (light - 300) \
        - 0.03 * (moderate - 30) - 0.05 * (vigorous - 5)
    dizzy = (rng.random(n) < 1 / (1 + np.exp(-eta))).astype(float)
    names = ["sedentary_min", "light_min", "moderate_min", "vigorous_min"]
    cols = [sedentary, light, moderate, vigorous]
    sfit = fit_logit(dizzy, cols, names)
    write("study.json", {
        "source": "seeded numpy (default_rng(20240611)), rounded minutes/day",
        "data": dict(zip(names, cols), dizzy=dizzy),
        "names": names,
        "logit": sfit,
        "hosmer_lemeshow": hl_independent(dizzy, sfit["fitted"]),
        "hosmer_lemeshow_sas_rule_info_only": hl_sas_rule(dizzy, sfit["fitted"]),
        "spearman": [spearman_case(f"{nm}~dizzy", c, dizzy) for nm, c in zip(names, cols)]
        + [spearman_case("sedentary~light", sedentary, light),
           spearman_case("moderate~vigorous", moderate, vigorous)],
    })

    # ---------------- Hosmer-Lemeshow with heavy ties (few covariate patterns)
    rng = np.random.default_rng(7)
    n = 90
    level = rng.integers(0, 3, n).astype(float)       # 0/1/2
    sex = rng.integers(0, 2, n).astype(float)
    eta = -0.8 + 0.7 * level - 0.5 * sex
    yt = (rng.random(n) < 1 / (1 + np.exp(-eta))).astype(float)
    tfit = fit_logit(yt, [level, sex], ["level", "sex"])
    write("hl_ties.json", {
        "source": "seeded numpy (default_rng(7)); 6 covariate patterns -> tie blocks",
        "data": {"level": level, "sex": sex, "y": yt},
        "logit": tfit,
        "hosmer_lemeshow": hl_independent(yt, tfit["fitted"]),
        "hosmer_lemeshow_sas_rule_info_only": hl_sas_rule(yt, tfit["fitted"]),
    })

    # ---------------- logit edge cases
    x5 = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    y5 = np.array([0.0, 1.0, 0.0, 1.0, 1.0])
    xs = np.arange(1.0, 11.0)
    ys = (xs > 5).astype(float)
    zq = np.array([3.0, 1.0, 4.0, 1.0, 5.0, 5.0, 2.0, 6.0, 5.0, 3.0])  # rows 4, 5 identical
    xq = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    yq = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    rng = np.random.default_rng(99)
    nc = 30
    sed = np.round(rng.normal(600, 60, nc))
    mod = np.round(rng.normal(40, 10, nc))
    light_c = 1440.0 - sed - mod          # sums to 1440 with sed and mod
    const_col = np.full(nc, 42.0)
    yc = (rng.random(nc) < 0.5).astype(float)
    write("logit_edge.json", {
        "n5": {"x": x5, "y": y5, "logit": fit_logit(y5, [x5], ["x"])},
        "complete_separation": {"x": xs, "y": ys,
                                "statsmodels": try_logit(ys, [xs], ["x"])},
        "quasi_separation": {"x": xq, "z": zq, "y": yq,
                             "statsmodels": try_logit(yq, [xq, zq], ["x", "z"])},
        "constant": {"sedentary_min": sed, "light_min": const_col, "y": yc,
                     "statsmodels": try_logit(yc, [sed, const_col], ["sedentary_min", "light_min"])},
        "collinear": {"sedentary_min": sed, "moderate_min": mod, "light_min": light_c, "y": yc,
                      "statsmodels": try_logit(yc, [sed, mod, light_c],
                                               ["sedentary_min", "moderate_min", "light_min"])},
    })

    # ---------------- Spearman / ranks
    rng = np.random.default_rng(5)
    xt = np.round(rng.normal(0, 3, 40))
    yt2 = np.round(xt + rng.normal(0, 3, 40))
    x7 = np.array([3.1, 1.2, 5.5, 4.0, 2.2, 7.3, 6.1])
    y7 = np.array([2.0, 1.5, 3.9, 5.2, 0.4, 6.6, 4.4])

    def stat(x, y):
        return st.spearmanr(x, y).statistic

    # One sample permuted against a fixed y (as in the scipy.stats.spearmanr
    # docs): all 7! pairings are enumerated.
    exact7 = st.permutation_test((x7,), lambda xp: stat(xp, y7), permutation_type="pairings",
                                 n_resamples=np.inf, alternative="two-sided")
    write("spearman.json", {
        "cases": [
            spearman_case("ties_n40", xt, yt2),
            spearman_case("n5", [1.0, 2.0, 3.0, 4.0, 5.0], [2.0, 1.0, 4.0, 3.0, 5.0]),
            spearman_case("n5_ties", [1.0, 2.0, 2.0, 4.0, 5.0], [5.0, 3.0, 4.0, 3.0, 1.0]),
            spearman_case("n7", x7, y7),
        ],
        "exact_permutation": {"x": x7, "y": y7, "r": stat(x7, y7),
                              "p": exact7.pvalue, "n_perm": math.factorial(7)},
        "rankdata": [
            {"x": v, "ranks": st.rankdata(v)} for v in (
                [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0, 5.0, 3.0, 5.0],
                [2.0, 2.0, 2.0, 2.0],
                [-1.5, 0.0, -1.5, 10.0, 0.0, -7.0],
            )
        ],
    })

    # ---------------- chi-square
    write("chi2.json", {"cases": [
        chi2_case("2x2_basic", [[12, 5], [7, 18]]),
        chi2_case("2x2_zero_cell", [[0, 5], [6, 3]]),
        chi2_case("2x2_two_zero_cells", [[3, 0], [0, 4]]),
        chi2_case("2x2_classic", [[1, 9], [11, 3]]),
        chi2_case("2x2_large", [[120, 80], [95, 105]]),
        chi2_case("2x2_symmetric", [[5, 5], [5, 5]]),
        chi2_case("2x2_small", [[2, 7], [8, 2]]),
        chi2_case("2x2_tiny_yates_floor", [[3, 4], [4, 4]]),
        chi2_case("2x3", [[10, 20, 30], [25, 15, 5]]),
        chi2_case("3x3_sparse", [[3, 1, 0], [2, 6, 1], [0, 2, 7]]),
        chi2_case("3x4", [[15, 22, 13, 8], [9, 18, 20, 11], [4, 7, 12, 19]]),
        chi2_case("4x2", [[20, 5], [15, 10], [8, 12], [3, 22]]),
    ]})


if __name__ == "__main__":
    sys.exit(main())
