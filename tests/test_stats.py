"""Tests for walker.analysis.stats: WRS2's rmanova / rmmcp on trimmed means.

Reference values come from three kinds of source:

* WRS2's published examples (help pages and vignette; Mair & Wilcox 2020), printed
  by R rounded to 4-5 decimals. They are asserted to the printed precision, and our
  full-precision outputs are pinned as regression values.
* Independent recomputations inside this file: exact rational arithmetic (fractions), closed
  forms (F with 2 numerator df, t with 2 df), an eigenvalue form of the Greenhouse–Geisser
  epsilon, the classical RM-ANOVA sums of squares and scipy's paired t test (tr = 0).
* Properties (hypothesis): invariance to subject order and to a common shift, sign flips
  under column swaps, and the rank-wise p_crit rule.
"""

from __future__ import annotations

import dataclasses
import doctest
import math
from fractions import Fraction

import numpy as np
import pytest
import scipy.stats as st
from hypothesis import assume, given, settings
from hypothesis import strategies as hs
from hypothesis.extra.numpy import arrays

import walker.analysis.stats as ws
from walker.analysis.stats import (
    ROM_CRITICAL_P_01,
    ROM_CRITICAL_P_05,
    PairwiseComparison,
    RMAnovaResult,
    critical_p_values,
    format_anova,
    format_contrast,
    format_p,
    format_sig,
    rmanova,
    rmmcp,
    trimmed_mean,
    trimse,
    winsorize,
    winvar,
)

# --------------------------------------------------------------------------------------------
# Data sets
# --------------------------------------------------------------------------------------------

# WRS2 `WineTasting`: 22 tasters x wines A, B, C (columns in WRS2's first-appearance order).
# Source: Tal Galili's R-bloggers post "Post hoc analysis for Friedman's test" (the data WRS2
# ships), found in several public R scripts (same numbers as Hollander & Wolfe's rounding-first-
# base times, coin's / R's `RoundingTimes`). One circulating copy has 5.25 instead of 5.35 for
# taster 13, wine B; that cell is trimmed/Winsorized away in every statistic here, so both copies
# give identical results. Verified: reproduces every value WRS2 prints for rmanova and rmmcp.
WINE = np.array(
    [
        [5.40, 5.50, 5.55],
        [5.85, 5.70, 5.75],
        [5.20, 5.60, 5.50],
        [5.55, 5.50, 5.40],
        [5.90, 5.85, 5.70],
        [5.45, 5.55, 5.60],
        [5.40, 5.40, 5.35],
        [5.45, 5.50, 5.35],
        [5.25, 5.15, 5.00],
        [5.85, 5.80, 5.70],
        [5.25, 5.20, 5.10],
        [5.65, 5.55, 5.45],
        [5.60, 5.35, 5.45],
        [5.05, 5.00, 4.95],
        [5.50, 5.50, 5.40],
        [5.45, 5.55, 5.50],
        [5.55, 5.55, 5.35],
        [5.45, 5.50, 5.55],
        [5.50, 5.45, 5.25],
        [5.65, 5.60, 5.40],
        [5.70, 5.65, 5.55],
        [6.30, 6.30, 6.25],
    ]
)

# WRS2 `bush`: 8 participants x (stick_insect, kangaroo_testicle, fish_eye, witchetty_grub),
# time to retch. Source: Field, Miles & Field (2012), Discovering Statistics Using R, p. 557
# (Bushtucker data), as listed in public test suites (JASP's descriptives: means 8.125, 4.25,
# 4.125, 5.75 agree). Verified: reproduces WRS2's printed rmanova result.
BUSH = np.array(
    [
        [8, 7, 1, 6],
        [9, 5, 2, 5],
        [6, 2, 3, 8],
        [5, 3, 1, 9],
        [8, 4, 5, 8],
        [7, 5, 6, 7],
        [10, 2, 7, 2],
        [12, 6, 8, 1],
    ],
    dtype=float,
)

# A tiny matrix worked by hand below (n = 5, tr = .2: g = 1, h = 3).
HAND = np.array([[1, 2, 4], [2, 3, 3], [3, 5, 7], [4, 4, 8], [5, 7, 9]], dtype=float)

# Random normal data (numpy default_rng(4), rounded to 2 dp, stored literally) on which WRS2's
# rank-wise p_crit rule flags 1-3 (p = .0248) but not 1-2 (p = .0196) or 3-4 (p = .0189).
QUIRK = np.array(
    [
        [-0.65, 0.33, 2.66, 1.96],
        [-1.64, 0.49, 0.38, 1.45],
        [-1.61, 0.74, 1.24, 2.88],
        [0.32, 1.01, -0.49, 3.55],
        [-1.92, 1.6, 0.67, 0.42],
        [-0.66, -0.17, 1.38, 1.19],
        [1.48, -1.33, 1.0, 0.41],
        [0.78, -1.62, 0.66, 1.51],
        [-1.48, 1.49, 1.18, 2.31],
        [0.96, -0.48, 0.2, 1.1],
        [0.75, 1.35, 0.29, 0.69],
        [-0.8, -0.08, 0.76, 1.17],
        [2.06, -0.01, 0.71, 1.76],
        [-0.95, 0.13, 1.01, 2.07],
        [-1.32, 1.87, 0.65, 1.47],
        [0.85, 1.16, 2.06, 1.47],
        [-0.02, 0.82, 0.0, 2.51],
        [-0.78, -0.76, 3.06, 1.16],
        [-1.18, 2.35, 0.67, 2.36],
        [-0.83, 0.25, -0.69, -0.61],
    ]
)


def assert_printed(value: float, printed: float, decimals: int) -> None:
    """``value`` rounds to what R printed with ``decimals`` decimals (half-unit tolerance)."""
    assert abs(value - printed) <= 0.5 * 10.0**-decimals * (1 + 1e-9), (value, printed)


# --------------------------------------------------------------------------------------------
# Independent references
# --------------------------------------------------------------------------------------------


def exact_rmanova(x: np.ndarray, tr: float = 0.2) -> dict[str, Fraction]:
    """rmanova's F and epsilons in exact rational arithmetic (the doubles taken as exact)."""
    n, J = x.shape
    g = math.floor(tr * n)
    h = n - 2 * g
    cols = [[Fraction(float(v)) for v in x[:, j]] for j in range(J)]
    tmeans = [sum(sorted(c)[g : n - g]) / h for c in cols]
    win = []
    for c in cols:
        s = sorted(c)
        win.append([min(max(v, s[g]), s[n - g - 1]) for v in c])
    m = sum(tmeans) / J
    qc = h * sum((t - m) ** 2 for t in tmeans)
    cm = [sum(c) / n for c in win]
    rm = [sum(win[j][i] for j in range(J)) / J for i in range(n)]
    gm = sum(cm) / J
    qe = sum((win[j][i] - rm[i] - cm[j] + gm) ** 2 for i in range(n) for j in range(J))
    v = [
        [
            sum((win[a][i] - cm[a]) * (win[b][i] - cm[b]) for i in range(n)) / (n - 1)
            for b in range(J)
        ]
        for a in range(J)
    ]
    vbar = sum(map(sum, v)) / J**2
    vd = sum(v[j][j] for j in range(J)) / J
    vj = [sum(row) / J for row in v]
    a = J * J * (vd - vbar) ** 2 / (J - 1)
    b = sum(e * e for row in v for e in row) - 2 * J * sum(t * t for t in vj) + J * J * vbar**2
    ehat = a / b
    etil = min(Fraction(1), (n * (J - 1) * ehat - 2) / ((J - 1) * (n - 1 - (J - 1) * ehat)))
    return {"F": qc / (qe / (h - 1)), "ehat": ehat, "etil": etil}


def gg_epsilon_eigen(cov: np.ndarray) -> float:
    """Greenhouse–Geisser epsilon from the eigenvalues of the double-centred covariance."""
    J = cov.shape[0]
    c = np.eye(J) - 1.0 / J
    lam = np.linalg.eigvalsh(c @ cov @ c)
    return float(lam.sum() ** 2 / ((J - 1) * (lam**2).sum()))


def independent_rmmcp(x: np.ndarray, tr: float = 0.2, alpha: float = 0.05) -> list[tuple]:
    """(psihat, lower, upper, p) per pair via scipy's trim_mean / mstats.winsorize."""
    n, J = x.shape
    c = J * (J - 1) // 2
    df = n - 2 * math.floor(tr * n) - 1
    q = st.t.isf(alpha / (2 * c), df)
    out = []
    for j in range(J):
        for k in range(j + 1, J):
            d = x[:, j] - x[:, k]
            psi = st.trim_mean(d, tr)
            w = np.asarray(st.mstats.winsorize(d, limits=(tr, tr)))
            se = np.std(w, ddof=1) / ((1 - 2 * tr) * np.sqrt(n))
            out.append((psi, psi - q * se, psi + q * se, 2 * st.t.sf(abs(psi / se), df)))
    return out


# --------------------------------------------------------------------------------------------
# Published WRS2 examples
# --------------------------------------------------------------------------------------------


def test_winetasting_rmanova_matches_published():
    # WRS2: rmanova(WineTasting$Taste, WineTasting$Wine, WineTasting$Taster)
    # -> F = 3.2614, df1 = 1.61, df2 = 20.92, p = 0.06761
    r = rmanova(WINE)
    assert_printed(r.statistic, 3.2614, 4)
    assert_printed(r.df1, 1.61, 2)
    assert_printed(r.df2, 20.92, 2)
    assert_printed(r.p_value, 0.06761, 5)
    assert (r.n, r.J, r.h, r.tr) == (22, 3, 14, 0.2)


def test_winetasting_rmmcp_matches_published():
    # WRS2: rmmcp(...) prints psihat, ci.lower, ci.upper, p.value, p.crit (5 dp) and sig.
    published = [
        ("A", "B", 0.02143, -0.02164, 0.06449, 0.19500, 0.0500, False),
        ("A", "C", 0.11429, 0.02148, 0.20710, 0.00492, 0.0169, True),
        ("B", "C", 0.08214, 0.00891, 0.15538, 0.00878, 0.0250, True),
    ]
    rows = rmmcp(WINE, labels=["A", "B", "C"])
    assert len(rows) == 3
    for row, (g1, g2, psi, lo, hi, p, crit, sig) in zip(rows, published, strict=True):
        assert (row.group1, row.group2) == (g1, g2)
        assert_printed(row.psihat, psi, 5)
        assert_printed(row.ci_lower, lo, 5)
        assert_printed(row.ci_upper, hi, 5)
        assert_printed(row.p_value, p, 5)
        assert row.p_crit == crit
        assert row.significant is sig


def test_bush_rmanova_matches_published():
    # WRS2 (bush melted to long form, 4 foods): F = 2.7528, df 2.31 / 11.55, p = 0.1002
    r = rmanova(BUSH)
    assert_printed(r.statistic, 2.7528, 4)
    assert_printed(r.df1, 2.31, 2)
    assert_printed(r.df2, 11.55, 2)
    assert_printed(r.p_value, 0.1002, 4)


# Our full-precision outputs, pinned (regression values, not R's digits).
PINNED_ANOVA = {
    "wine": (
        3.2614035087719184,
        1.6092307570716629,
        20.919999841931617,
        0.06760864682018553,
        0.7580476947090622,
        0.8046153785358314,
    ),
    "bush": (
        2.7527936767511583,
        2.309192772704643,
        11.545963863523214,
        0.10019996967919875,
        0.5873188395838237,
        0.769730924234881,
    ),
}
PINNED_MCP = {
    "wine": [
        (0.02142857142857148, -0.02163683177429011, 0.06449397463143307, 0.19500453109629512),
        (0.11428571428571425, 0.021475579400654726, 0.20709584917077378, 0.0049155662328632665),
        (0.0821428571428571, 0.008910564248960931, 0.15537515003675328, 0.00877739635342234),
    ],
    "bush": [
        (3.6666666666666665, -0.483001657714643, 7.816334991047976, 0.013596249623047285),
        (4.0, -0.357278407511477, 8.357278407511476, 0.011720538229622823),
        (2.0, -8.099202308875558, 12.099202308875558, 0.4414820635942318),
        (0.0, -5.38801704296522, 5.38801704296522, 1.0),
        (-1.8333333333333333, -9.232655293077825, 5.5659886264111575, 0.3437124768736377),
        (-2.0, -12.548272789708573, 8.548272789708573, 0.46001406690373736),
    ],
}
DATA = {"wine": WINE, "bush": BUSH}


@pytest.mark.parametrize("name", ["wine", "bush"])
def test_pinned_full_precision(name):
    r = rmanova(DATA[name])
    got = (r.statistic, r.df1, r.df2, r.p_value, r.epsilon_hat, r.epsilon_tilde)
    np.testing.assert_allclose(got, PINNED_ANOVA[name], rtol=1e-13, atol=0)
    rows = rmmcp(DATA[name])
    got = [(w.psihat, w.ci_lower, w.ci_upper, w.p_value) for w in rows]
    np.testing.assert_allclose(got, PINNED_MCP[name], rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("name", ["wine", "bush"])
def test_published_examples_agree_with_independent_recomputation(name):
    x = DATA[name]
    r = rmanova(x)
    ref = exact_rmanova(x)
    assert r.statistic == pytest.approx(float(ref["F"]), rel=1e-13)
    assert r.epsilon_hat == pytest.approx(float(ref["ehat"]), rel=1e-13)
    assert r.epsilon_tilde == pytest.approx(float(ref["etil"]), rel=1e-13)
    winsorized = np.column_stack([winsorize(c) for c in x.T])
    assert r.epsilon_hat == pytest.approx(gg_epsilon_eigen(np.cov(winsorized.T)), rel=1e-12)
    ours = [(w.psihat, w.ci_lower, w.ci_upper, w.p_value) for w in rmmcp(x)]
    np.testing.assert_allclose(ours, independent_rmmcp(x), rtol=1e-12, atol=1e-14)


# --------------------------------------------------------------------------------------------
# Primitives, by hand
# --------------------------------------------------------------------------------------------


def test_primitives_by_hand():
    x = [5, 1, 3, 100, 2]  # g = 1; sorted 1 2 3 5 100
    assert trimmed_mean(x) == 10 / 3
    assert winsorize(x).tolist() == [5, 2, 3, 5, 2]
    assert winvar(x) == pytest.approx(2.3, rel=1e-15)  # mean 3.4, squares 2.56+1.96+.16+...
    assert trimse(x) == pytest.approx(math.sqrt(2.3) / (0.6 * math.sqrt(5)), rel=1e-15)
    assert trimmed_mean(x, tr=0.0) == 22.2
    assert winvar(x, tr=0.0) == pytest.approx(np.var(x, ddof=1), rel=1e-15)
    assert trimmed_mean([4.0, 4.0]) == 4.0 and winvar([4.0, 4.0]) == 0.0


def test_trim_count_uses_double_precision_product():
    # 0.29 * 100 == 28.999999999999996 in doubles, so R (and we) trim 28, not 29.
    x = np.arange(100.0) ** 2
    assert trimmed_mean(x, tr=0.29) == pytest.approx(np.mean(np.sort(x)[28:72]), rel=1e-15)
    assert trimmed_mean(x, tr=0.29) != pytest.approx(np.mean(np.sort(x)[29:71]), rel=1e-9)
    assert trimmed_mean(x, tr=0.29) == pytest.approx(st.trim_mean(x, 0.29), rel=1e-15)


def test_trimse_n37_uses_one_minus_2tr_sqrt_n():
    # x = 1..37, tr = .2: g = floor(7.4) = 7, h = 23; Winsorized sample is 8 (x8), 9..29, 30 (x8),
    # mean 19, sum of squares 16 * 11^2 + 2 * (1^2 + ... + 10^2) = 2706, winvar = 2706 / 36.
    x = np.arange(1.0, 38.0)
    assert winvar(x) == pytest.approx(2706 / 36, rel=1e-15)
    expected = math.sqrt(2706 / 36) / ((1 - 2 * 0.2) * math.sqrt(37))
    assert trimse(x) == pytest.approx(expected, rel=1e-15)
    h_form = math.sqrt(37) * math.sqrt(2706 / 36) / 23  # statsmodels' form, not WRS2's
    assert abs(trimse(x) - h_form) > 1e-3


def test_winsorize_keeps_order_and_ties():
    x = [3, 3, 3, 10, -7, 3, 3, 0, 3, 3]  # n = 10, g = 2: bounds s[2] = 3, s[7] = 3
    assert winsorize(x).tolist() == [3.0] * 10
    assert winvar(x) == 0.0
    assert trimse(x) == 0.0


# --------------------------------------------------------------------------------------------
# rmanova / rmmcp by hand
# --------------------------------------------------------------------------------------------


def test_rmanova_by_hand():
    # Trimmed means 3, 4, 19/3 -> Qc = 3 * 474/81 = 158/9. Winsorized columns
    # (2,2,3,4,4), (3,3,5,4,5), (4,4,7,8,8); double-centred residuals give Qe = 68/15, so
    # F = (158/9) / ((68/15) / 2) = 395/51. V = [[1, .75, 2], [.75, 1, 1.75], [2, 1.75, 4.2]]
    # gives ehat = A/B = (289/450) / (398/450) = 289/398, etil = 2094/2028 > 1 -> 1.
    r = rmanova(HAND)
    assert r.trimmed_means == pytest.approx((3.0, 4.0, 19 / 3), rel=1e-15)
    assert r.statistic == pytest.approx(395 / 51, rel=1e-14)
    assert r.epsilon_hat == pytest.approx(289 / 398, rel=1e-13)
    assert (r.epsilon_tilde, r.df1, r.df2) == (1.0, 2.0, 4.0)
    # F(2, d2) upper tail in closed form: (1 + 2F/d2)^(-d2/2) = (204/994)^2
    assert r.p_value == pytest.approx((204 / 994) ** 2, rel=1e-12)


def test_rmmcp_by_hand_including_zero_se():
    # 1-2: d = (-1,-1,-2,0,-2): trimmed mean -4/3, Winsorized (-1,-1,-2,-1,-2), winvar .3,
    #      se = sqrt(.3)/(.6 sqrt 5) = 1/sqrt 6; with 2 df, p = 1 - |t|/sqrt(2 + t^2).
    # 1-3: d = (-3,-1,-4,-4,-4): trimmed mean -11/3, winvar .3, se = 1/sqrt 6.
    # 2-3: d = (-2,0,-2,-4,-2): trimmed mean -2, every Winsorized value -2 -> se = 0,
    #      t = -inf and R's 2 * (1 - pt(Inf)) = 0.
    rows = rmmcp(HAND)
    t12, t13 = -4 / 3 * math.sqrt(6), -11 / 3 * math.sqrt(6)

    def p_df2(t):
        return 1 - abs(t) / math.sqrt(2 + t * t)

    def q_df2(prob):  # t quantile with 2 df in closed form
        return (2 * prob - 1) / math.sqrt(2 * prob * (1 - prob))

    half = q_df2(1 - 0.05 / 6) / math.sqrt(6)
    assert [(r.group1, r.group2) for r in rows] == [("1", "2"), ("1", "3"), ("2", "3")]
    assert rows[0].psihat == pytest.approx(-4 / 3, rel=1e-15)
    assert rows[0].statistic == pytest.approx(t12, rel=1e-14)
    assert rows[0].p_value == pytest.approx(p_df2(t12), rel=1e-12)
    assert rows[0].ci_lower == pytest.approx(-4 / 3 - half, rel=1e-12)
    assert rows[0].ci_upper == pytest.approx(-4 / 3 + half, rel=1e-12)
    assert rows[1].psihat == pytest.approx(-11 / 3, rel=1e-15)
    assert rows[1].p_value == pytest.approx(p_df2(t13), rel=1e-10)
    assert (rows[2].psihat, rows[2].se, rows[2].statistic) == (-2.0, 0.0, -math.inf)
    assert (rows[2].p_value, rows[2].ci_lower, rows[2].ci_upper) == (0.0, -2.0, -2.0)
    assert [r.p_crit for r in rows] == [0.05, 0.025, 0.0169]
    assert [r.significant for r in rows] == [False, True, True]
    assert all(r.df == 2 for r in rows)


def test_tr0_rmanova_is_classical_rm_anova_with_gg_and_hf():
    rng = np.random.default_rng(7)
    x = rng.normal(size=(12, 4)) + np.array([0.0, 0.3, 0.1, 0.8])
    n, J = x.shape
    r = rmanova(x, tr=0.0)
    gm = x.mean()
    ss_cond = n * ((x.mean(axis=0) - gm) ** 2).sum()
    ss_subj = J * ((x.mean(axis=1) - gm) ** 2).sum()
    ss_err = ((x - gm) ** 2).sum() - ss_cond - ss_subj
    f_classic = (ss_cond / (J - 1)) / (ss_err / ((J - 1) * (n - 1)))
    assert r.statistic == pytest.approx(f_classic, rel=1e-12)
    gg = gg_epsilon_eigen(np.cov(x.T))
    hf = (n * (J - 1) * gg - 2) / ((J - 1) * (n - 1 - (J - 1) * gg))
    assert r.epsilon_hat == pytest.approx(gg, rel=1e-12)
    assert r.epsilon_tilde == pytest.approx(min(1.0, hf), rel=1e-12)
    assert r.p_value == pytest.approx(st.f.sf(f_classic, r.df1, r.df2), rel=1e-10)
    assert r.trimmed_means == pytest.approx(tuple(x.mean(axis=0)), rel=1e-15)


def test_tr0_rmmcp_is_paired_t_test_with_bonferroni_ci():
    rng = np.random.default_rng(11)
    x = rng.normal(size=(15, 3)) * [1.0, 2.0, 0.5] + [0.0, 0.5, 1.5]
    n = x.shape[0]
    rows = rmmcp(x, tr=0.0, alpha=0.1)
    pairs = [(0, 1), (0, 2), (1, 2)]
    for row, (j, k) in zip(rows, pairs, strict=True):
        d = x[:, j] - x[:, k]
        tt = st.ttest_rel(x[:, j], x[:, k])
        half = st.t.isf(0.1 / 6, n - 1) * d.std(ddof=1) / math.sqrt(n)
        assert row.psihat == pytest.approx(d.mean(), rel=1e-13)
        assert row.statistic == pytest.approx(tt.statistic, rel=1e-12)
        assert row.p_value == pytest.approx(tt.pvalue, rel=1e-10)
        assert row.ci_lower == pytest.approx(d.mean() - half, rel=1e-12)
        assert row.ci_upper == pytest.approx(d.mean() + half, rel=1e-12)
        assert row.df == n - 1


# --------------------------------------------------------------------------------------------
# p_crit rule
# --------------------------------------------------------------------------------------------


def test_critical_p_values_tables():
    assert critical_p_values(6) == ROM_CRITICAL_P_05[:6]
    assert critical_p_values(15) == ROM_CRITICAL_P_05 + tuple(0.05 / r for r in range(11, 16))
    assert critical_p_values(15, 0.01) == ROM_CRITICAL_P_01 + tuple(0.01 / r for r in range(11, 16))
    assert critical_p_values(4, 0.1) == (0.1, 0.05, 0.1 / 3, 0.025)
    # exact float comparison, as R's `alpha == .05`: a neighbour of .05 gets Hochberg
    assert critical_p_values(3, 0.05000000000000001) == (
        0.05000000000000001,
        0.05000000000000001 / 2,
        0.05000000000000001 / 3,
    )
    assert critical_p_values(1) == (0.05,)


def assert_rankwise(rows: list[PairwiseComparison], alpha: float) -> None:
    p = np.array([r.p_value for r in rows])
    order = np.argsort(-p, kind="stable")
    assert [rows[i].p_crit for i in order] == list(critical_p_values(len(rows), alpha))
    assert [r.significant for r in rows] == [bool(r.p_value < r.p_crit) for r in rows]


@pytest.mark.parametrize("alpha", [0.05, 0.01, 0.2])
def test_more_than_ten_comparisons(alpha):
    rng = np.random.default_rng(3)
    x = rng.normal(size=(25, 6)) + np.linspace(0, 1.5, 6)
    rows = rmmcp(x, alpha=alpha, labels=list("abcdef"))
    assert len(rows) == 15
    expected_pairs = [(a, b) for i, a in enumerate("abcdef") for b in "abcdef"[i + 1 :]]
    assert [(r.group1, r.group2) for r in rows] == expected_pairs
    assert_rankwise(rows, alpha)
    assert sorted(r.p_crit for r in rows) == sorted(critical_p_values(15, alpha))
    if alpha == 0.05:
        assert min(r.p_crit for r in rows) == 0.05 / 15
    # the CI is Bonferroni at alpha / C whatever the p_crit table
    for r in rows:
        assert r.df == 25 - 2 * 5 - 1
        half = st.t.ppf(1 - alpha / 30, r.df) * r.se
        assert (r.ci_lower, r.ci_upper) == pytest.approx((r.psihat - half, r.psihat + half))


def test_hochberg_for_other_alpha():
    rows = rmmcp(QUIRK, alpha=0.1)
    assert sorted(r.p_crit for r in rows) == sorted(0.1 / k for k in range(1, 7))
    assert_rankwise(rows, 0.1)


def test_rankwise_quirk_is_reproduced():
    # WRS2's step-up adjustment tests the wrong matrix column and never fires: 1-3 (p .0248 <
    # .025) is significant while the smaller p-values of 1-2 (.0196 > .0169) and 3-4 (.0189 >
    # .0127) are not, which a textbook Rom step-up procedure would also reject.
    rows = {(r.group1, r.group2): r for r in rmmcp(QUIRK)}
    assert rows["1", "3"].significant and rows["1", "3"].p_crit == 0.025
    assert not rows["1", "2"].significant and rows["1", "2"].p_crit == 0.0169
    assert not rows["3", "4"].significant and rows["3", "4"].p_crit == 0.0127
    assert rows["1", "2"].p_value < rows["1", "3"].p_value
    assert_rankwise(list(rows.values()), 0.05)


def test_tied_p_values_keep_pair_order_and_nan_sorts_last():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(2, 20))
    x = np.column_stack([a, b, b])  # d12 == d13 exactly; d23 == 0 -> se 0, psihat 0, p nan
    rows = rmmcp(x)
    assert rows[0].p_value == rows[1].p_value
    assert math.isnan(rows[2].p_value) and math.isnan(rows[2].statistic)
    assert rows[2].psihat == 0.0 and rows[2].se == 0.0
    assert [r.p_crit for r in rows] == [0.05, 0.025, 0.0169]
    assert rows[2].significant is False


def test_tied_p_values_j4():
    rng = np.random.default_rng(9)
    x = rng.normal(size=(16, 4))
    x[:, 3] = x[:, 2] - (x[:, 0] - x[:, 1])  # d34 == d12
    rows = rmmcp(x)
    assert rows[0].p_value == rows[5].p_value
    assert rows[0].p_crit > rows[5].p_crit  # the tie keeps 1-2 before 3-4
    assert_rankwise(rows, 0.05)


def test_column_reversal_flips_signs():
    rev = rmmcp(WINE[:, ::-1], labels=["C", "B", "A"])
    fwd = {(r.group1, r.group2): r for r in rmmcp(WINE, labels=["A", "B", "C"])}
    assert [(r.group1, r.group2) for r in rev] == [("C", "B"), ("C", "A"), ("B", "A")]
    for r in rev:
        f = fwd[r.group2, r.group1]
        assert r.psihat == pytest.approx(-f.psihat, rel=1e-14)
        assert (r.ci_lower, r.ci_upper) == pytest.approx((-f.ci_upper, -f.ci_lower), rel=1e-14)
        assert r.p_value == pytest.approx(f.p_value, rel=1e-14)
        assert r.p_crit == f.p_crit
    a, b = rmanova(WINE), rmanova(WINE[:, ::-1])
    assert (b.statistic, b.df1, b.df2, b.p_value) == pytest.approx(
        (a.statistic, a.df1, a.df2, a.p_value), rel=1e-13
    )


# --------------------------------------------------------------------------------------------
# Tails and degenerate input
# --------------------------------------------------------------------------------------------


def test_one_minus_cdf_underflows_like_r_and_exact_tail_does_not():
    rng = np.random.default_rng(2)
    x = rng.normal(scale=0.1, size=(40, 3)) + np.array([0.0, 5.0, 10.0])
    r, re = rmanova(x), rmanova(x, exact_tail=True)
    assert r.p_value == 0.0 and 0.0 < re.p_value < 1e-20
    assert r.statistic == re.statistic
    rows, rows_e = rmmcp(x), rmmcp(x, exact_tail=True)
    assert all(w.p_value == 0.0 for w in rows)
    assert all(0.0 < w.p_value < 1e-20 for w in rows_e)
    assert all(w.significant for w in rows)
    assert format_anova(r).endswith("p < .0001")


def test_constant_data_follows_r_arithmetic():
    r = rmanova(np.ones((6, 3)))
    assert math.isnan(r.epsilon_hat) and math.isnan(r.df1) and math.isnan(r.p_value)
    rows = rmmcp(np.ones((6, 3)))
    assert all(math.isnan(w.p_value) and not w.significant for w in rows)
    assert [w.p_crit for w in rows] == [0.05, 0.025, 0.0169]  # all nan: pair order kept


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("x", "kwargs", "match"),
    [
        ([1.0, 2.0, 3.0], {}, r"expected a 2-D .* got an array of shape \(3,\)"),
        (np.ones((5, 1)), {}, r"at least 2 conditions \(columns\), got 1"),
        (np.ones((1, 3)), {}, r"at least 2 subjects \(rows\), got 1"),
        (np.ones((3, 3)), {"tr": 0.4}, r"h = n - 2\*floor\(tr\*n\) = 3 - 2\*1 = 1"),
        ([[1.0, np.nan], [2.0, 3.0]], {}, r"finite values only, got 1 NaN/infinite cell.*\(0, 1\)"),
        ([[1.0, np.inf], [2.0, 3.0]], {}, r"finite values only"),
        ([[1.0, 2.0], [3.0]], {}, r"numeric 2-D"),
        ([["a", "b"], ["c", "d"]], {}, r"cannot be read as float64"),
        (
            np.ones((5, 3)),
            {"tr": 0.5},
            r"tr: expected a trimming proportion in \[0, 0.5\), got 0.5",
        ),
        (np.ones((5, 3)), {"tr": -0.1}, r"got -0.1"),
        (np.ones((5, 3)), {"tr": True}, r"got True"),
        (np.ones((5, 3)), {"tr": "0.2"}, r"got '0.2'"),
    ],
)
def test_rmanova_and_rmmcp_validate_input(x, kwargs, match):
    with pytest.raises(ValueError, match=match):
        rmanova(x, **kwargs)
    with pytest.raises(ValueError, match=match):
        rmmcp(x, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"alpha": 0.0}, r"alpha: expected a family-wise error rate in \(0, 1\), got 0.0"),
        ({"alpha": 1.0}, r"got 1.0"),
        ({"labels": ["a", "b"]}, r"expected 3 labels .* got 2"),
        ({"labels": "abc"}, r"single string 'abc'"),
        ({"labels": ["a", "b", "a"]}, r"distinct labels"),
    ],
)
def test_rmmcp_validates_alpha_and_labels(kwargs, match):
    with pytest.raises(ValueError, match=match):
        rmmcp(HAND, **kwargs)


def test_primitive_validation():
    with pytest.raises(ValueError, match=r"at least 2 values, got 1"):
        trimmed_mean([1.0])
    with pytest.raises(ValueError, match=r"1-D sample"):
        winvar([[1.0, 2.0]])
    with pytest.raises(ValueError, match=r"finite values only"):
        trimse([1.0, math.nan, 2.0])
    with pytest.raises(ValueError, match=r"positive integer, got 0"):
        critical_p_values(0)


def test_results_are_frozen_and_input_not_mutated():
    x = HAND.copy()
    r = rmanova(x)
    rows = rmmcp(x)
    np.testing.assert_array_equal(x, HAND)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.statistic = 0.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        rows[0].p_value = 0.0  # type: ignore[misc]
    assert isinstance(r, RMAnovaResult) and isinstance(r.trimmed_means, tuple)


# --------------------------------------------------------------------------------------------
# Formatting
# --------------------------------------------------------------------------------------------


def test_formatting_paper_style():
    assert format_anova(rmanova(WINE)) == "F(1.61, 20.92) = 3.26, p = .068"
    assert format_p(0.34951) == "p = .350" and format_p(5e-5) == "p < .0001"
    assert format_p(math.nan) == "p = nan"
    assert format_sig(-0.00746) == "-.00746" and format_sig(99.96) == "100"
    assert format_sig(0.0412) == ".0412" and format_sig(-342.4) == "-342"
    row = rmmcp(WINE, labels=["A", "B", "C"])[1]
    assert format_contrast(row) == "A vs. C: psihat = .114 [.0215, .207], p = .005"


def test_doctests():
    result = doctest.testmod(ws, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


# --------------------------------------------------------------------------------------------
# Properties
# --------------------------------------------------------------------------------------------

int_matrices = hs.tuples(hs.integers(5, 30), hs.integers(2, 5)).flatmap(
    lambda shape: arrays(np.float64, shape, elements=hs.integers(-20, 20).map(float))
)
float_matrices = hs.tuples(hs.integers(5, 30), hs.integers(2, 5)).flatmap(
    lambda shape: arrays(
        np.float64, shape, elements=hs.floats(-1e3, 1e3, allow_nan=False, width=64)
    )
)
trims = hs.sampled_from([0.0, 0.1, 0.2, 0.25])


def anova_tuple(r: RMAnovaResult) -> np.ndarray:
    return np.array([r.statistic, r.df1, r.df2, r.p_value, r.epsilon_hat, r.epsilon_tilde])


def mcp_array(rows: list[PairwiseComparison]) -> np.ndarray:
    return np.array([[w.psihat, w.ci_lower, w.ci_upper, w.p_value, w.se] for w in rows])


@settings(max_examples=60, deadline=None)
@given(x=float_matrices, tr=trims, seed=hs.integers(0, 2**32 - 1))
def test_row_permutation_invariance(x, tr, seed):
    assume(x.shape[0] - 2 * math.floor(tr * x.shape[0]) >= 2)
    perm = np.random.default_rng(seed).permutation(x.shape[0])
    a, b = rmanova(x, tr), rmanova(x[perm], tr)
    np.testing.assert_allclose(anova_tuple(b), anova_tuple(a), rtol=1e-12, atol=1e-12)
    ra, rb = rmmcp(x, tr), rmmcp(x[perm], tr)
    np.testing.assert_allclose(mcp_array(rb), mcp_array(ra), rtol=1e-12, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(x=int_matrices, tr=trims, shift=hs.integers(-1000, 1000))
def test_common_shift_leaves_f_and_p_unchanged(x, tr, shift):
    assume(x.shape[0] - 2 * math.floor(tr * x.shape[0]) >= 2)
    a, b = rmanova(x, tr), rmanova(x + shift, tr)
    assume(np.isfinite(anova_tuple(a)).all() and a.statistic < 1e8)
    np.testing.assert_allclose(anova_tuple(b), anova_tuple(a), rtol=1e-9, atol=1e-12)
    assert b.trimmed_means == pytest.approx(tuple(m + shift for m in a.trimmed_means))
    np.testing.assert_allclose(
        mcp_array(rmmcp(x + shift, tr)), mcp_array(rmmcp(x, tr)), rtol=1e-12, atol=1e-12
    )


@settings(max_examples=60, deadline=None)
@given(x=float_matrices, tr=trims, data=hs.data())
def test_swapping_two_columns_flips_their_comparison(x, tr, data):
    n, J = x.shape
    assume(n - 2 * math.floor(tr * n) >= 2)
    j = data.draw(hs.integers(0, J - 2))
    k = data.draw(hs.integers(j + 1, J - 1))
    y = x.copy()
    y[:, [j, k]] = y[:, [k, j]]
    names = [str(i) for i in range(J)]
    swapped = names.copy()
    swapped[j], swapped[k] = swapped[k], swapped[j]
    orig = {(r.group1, r.group2): r for r in rmmcp(x, tr, labels=names)}
    for r in rmmcp(y, tr, labels=swapped):
        if (r.group1, r.group2) in orig:
            o, sign = orig[r.group1, r.group2], 1.0
        else:
            o, sign = orig[r.group2, r.group1], -1.0
        lo, hi = (o.ci_lower, o.ci_upper) if sign > 0 else (-o.ci_upper, -o.ci_lower)
        np.testing.assert_allclose(
            [r.psihat, r.ci_lower, r.ci_upper, r.p_value],
            [sign * o.psihat, lo, hi, o.p_value],
            rtol=1e-12,
            atol=1e-12,
        )
    np.testing.assert_allclose(
        anova_tuple(rmanova(y, tr)), anova_tuple(rmanova(x, tr)), rtol=1e-12, atol=1e-12
    )


@settings(max_examples=40, deadline=None)
@given(x=int_matrices, alpha=hs.sampled_from([0.05, 0.01, 0.1]))
def test_p_crit_is_rankwise(x, alpha):
    rows = rmmcp(x, alpha=alpha)
    assert len(rows) == x.shape[1] * (x.shape[1] - 1) // 2
    assert_rankwise(rows, alpha)
    for r in rows:
        if np.isfinite(r.se):
            assert r.ci_lower <= r.psihat <= r.ci_upper


# --------------------------------------------------------------------------------------------
# Against an independent implementation: hypothesize (a Python port of Wilcox's Rallfun, which
# matches R's rmmcp to ~4e-15). Its hoch=False is WRS2's Rom/Hochberg rule.
# --------------------------------------------------------------------------------------------
def _check_against_hypothesize(x):
    hyp = pytest.importorskip("hypothesize.utilities")  # in the test extra
    ref = hyp.rmmcp(np.asarray(x, dtype=float), tr=0.2, alpha=0.05, hoch=False)
    rows = rmmcp(x)
    assert len(rows) == ref["psihat"].shape[0]
    ours = np.array([(w.psihat, w.ci_lower, w.ci_upper, w.p_value) for w in rows])
    theirs = np.column_stack([ref["psihat"][:, 2:5], ref["test"][:, 3]])
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-12)
    p = theirs[:, 3]
    if len(np.unique(p)) == len(p):  # tied p-values: hypothesize permutes p_crit
        np.testing.assert_array_equal([w.p_crit for w in rows], ref["test"][:, 4])


@pytest.mark.parametrize("name", ["wine", "bush"])
def test_rmmcp_equals_hypothesize_on_published_data(name):
    _check_against_hypothesize(DATA[name])


@settings(max_examples=60, deadline=None)
@given(n=hs.integers(6, 30), j=hs.integers(2, 5), seed=hs.integers(0, 2**32 - 1),
       discrete=hs.booleans())
def test_rmmcp_equals_hypothesize_on_random_data(n, j, seed, discrete):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, j)) + rng.normal(size=(1, j))
    if discrete:  # reset counts are integers with ties
        x = np.round(20 * x)
    assume(not np.any(np.ptp(x, axis=0) == 0))  # a constant column: undefined in both
    _check_against_hypothesize(x)
