"""Robust repeated-measures statistics on trimmed means, as the paper ran them in R's WRS2.

The paper compares controllers with WRS2's ``rmanova`` (a one-way repeated-measures ANOVA on
20 % trimmed means with a Huynh–Feldt-type correction of the degrees of freedom) and ``rmmcp``
(all pairwise comparisons of the conditions on trimmed means of difference scores, with Bonferroni
confidence intervals and Rom's / Hochberg's critical p-values). This module reproduces both, and
the primitives they are built from (docs/model.md#statistics; WRS2's ``R/rmanova.R``, ``R/rmmcp.R``).

Input is *wide*: an ``(n, J)`` array with one row per subject (a path) and one column per
condition (a controller). WRS2 takes long data and reshapes it with subjects and conditions in
order of first appearance; build the matrix in that order to get WRS2's row order and signs.

Faithfulness to R
-----------------
The arithmetic follows R's, operation by operation: R's ``mean`` and ``sum`` accumulate
sequentially in ``long double`` (``mean`` with a second correcting pass), and ``var``/``cov``
accumulate ``long double`` products of deviations from the double-rounded means; this module
does the same with ``numpy.longdouble`` (80-bit extended on x86-64 Linux, as in R there).
p-values are ``1 - cdf`` as in R, so a p-value below about 1e-16 becomes exactly 0;
``exact_tail=True`` uses the survival function instead. The F and t distribution functions and
quantiles come from scipy (Boost), not R's nmath; both are accurate to about 1e-15, but their
last bits are not guaranteed to coincide.

Degenerate data follow R's arithmetic instead of raising: a pair of conditions whose difference
scores have zero Winsorized variance has ``se = 0``, so its t statistic is ``±inf`` (p = 0) or, if
the trimmed mean of the differences is also 0, ``nan`` (p = nan, ranked last for ``p_crit``, never
significant). In ``rmanova`` a zero Winsorized covariance matrix gives ``epsilon_hat = nan`` and
so ``nan`` degrees of freedom and p-value; zero residual variation gives ``F = inf``.

Unlike WRS2, which silently deletes subjects with missing cells (``rmmcp``) or returns an
``NA`` statistic (``rmanova``), both functions raise ``ValueError`` on NaN or infinite cells:
drop incomplete subjects yourself, explicitly, before calling them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from decimal import ROUND_HALF_EVEN, Decimal
from numbers import Real

import numpy as np
from scipy import stats as _sps

__all__ = [
    "ROM_CRITICAL_P_05",
    "ROM_CRITICAL_P_01",
    "trimmed_mean",
    "winsorize",
    "winvar",
    "trimse",
    "critical_p_values",
    "RMAnovaResult",
    "PairwiseComparison",
    "rmanova",
    "rmmcp",
    "format_p",
    "format_sig",
    "format_anova",
    "format_contrast",
]

ROM_CRITICAL_P_05: tuple[float, ...] = (
    0.05,
    0.025,
    0.0169,
    0.0127,
    0.0102,
    0.00851,
    0.0073,
    0.00639,
    0.00568,
    0.00511,
)
"""Rom's (1990) critical p-values for a family-wise alpha of .05, by rank (largest p first)."""

ROM_CRITICAL_P_01: tuple[float, ...] = (
    0.01,
    0.005,
    0.00334,
    0.00251,
    0.00201,
    0.00167,
    0.00143,
    0.00126,
    0.00112,
    0.00101,
)
"""Rom's (1990) critical p-values for a family-wise alpha of .01, by rank (largest p first)."""

_LD = np.longdouble


# --------------------------------------------------------------------------------------------
# Result values
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class RMAnovaResult:
    """The result of :func:`rmanova` (WRS2 class ``t1way``, plus the intermediate quantities)."""

    statistic: float
    """The test statistic F on trimmed means."""
    df1: float
    """Numerator degrees of freedom, ``(J - 1) * epsilon_tilde`` (not an integer in general)."""
    df2: float
    """Denominator degrees of freedom, ``(J - 1) * epsilon_tilde * (h - 1)``."""
    p_value: float
    """Upper-tail probability of ``statistic`` under F(df1, df2)."""
    epsilon_hat: float
    """Box / Greenhouse–Geisser epsilon of the Winsorized covariance matrix."""
    epsilon_tilde: float
    """Huynh–Feldt-type correction of ``epsilon_hat`` (full n), capped at 1."""
    trimmed_means: tuple[float, ...]
    """The trimmed mean of each condition, in column order."""
    n: int
    """Number of subjects (rows)."""
    J: int
    """Number of conditions (columns)."""
    h: int
    """Effective sample size after trimming, ``n - 2 * floor(tr * n)``."""
    tr: float
    """Trimming proportion used at each end."""


@dataclass(frozen=True, slots=True, kw_only=True)
class PairwiseComparison:
    """One row of :func:`rmmcp` (a row of WRS2's ``comp`` matrix, with its labels)."""

    group1: str
    """Label of the first condition (column ``j``)."""
    group2: str
    """Label of the second condition (column ``k > j``)."""
    psihat: float
    """Trimmed mean of the difference scores ``x[:, j] - x[:, k]``."""
    ci_lower: float
    """Lower end of the Bonferroni ``1 - alpha / C`` confidence interval for ``psihat``."""
    ci_upper: float
    """Upper end of the Bonferroni ``1 - alpha / C`` confidence interval for ``psihat``."""
    p_value: float
    """Two-sided p-value of the trimmed-mean t test on the difference scores."""
    p_crit: float
    """Critical p-value assigned by rank of ``p_value`` (Rom or Hochberg, see :func:`rmmcp`)."""
    significant: bool
    """``p_value < p_crit`` (strict, as WRS2's ``print.mcp2``); False when ``p_value`` is nan."""
    statistic: float
    """The t statistic ``psihat / se`` (computed but not returned by WRS2)."""
    se: float
    """Standard error of ``psihat`` (:func:`trimse` of the difference scores)."""
    df: int
    """Degrees of freedom of the t test, ``h - 1``."""


# --------------------------------------------------------------------------------------------
# R arithmetic
# --------------------------------------------------------------------------------------------


def _r_sum(values: np.ndarray) -> float:
    """R's ``sum`` of doubles: sequential ``long double`` accumulation, rounded to double."""
    acc = np.add.accumulate(np.asarray(values, dtype=np.float64).astype(_LD))
    return float(acc[-1]) if acc.size else 0.0


def _r_mean(values: np.ndarray) -> float:
    """R's ``mean`` of doubles: two sequential ``long double`` passes, rounded to double."""
    xl = np.asarray(values, dtype=np.float64).astype(_LD)
    n = _LD(xl.size)
    s = np.add.accumulate(xl)[-1] / n
    if math.isfinite(float(s)):
        s = s + np.add.accumulate(xl - s)[-1] / n
    return float(s)


def _r_cov(a: np.ndarray, b: np.ndarray) -> float:
    """R's ``var(a, b)``: long-double sum of deviation products from the double means, / (n-1)."""
    ma = _LD(_r_mean(a))
    mb = _LD(_r_mean(b))
    prods = (a.astype(_LD) - ma) * (b.astype(_LD) - mb)
    return float(np.add.accumulate(prods)[-1] / _LD(a.size - 1))


def _trim_count(n: int, tr: float) -> int:
    """``g = floor(tr * n)``, the product taken in double precision as R does."""
    return math.floor(tr * n)


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def _check_tr(tr: object) -> float:
    if isinstance(tr, bool) or not isinstance(tr, Real) or not 0.0 <= float(tr) < 0.5:
        raise ValueError(f"tr: expected a trimming proportion in [0, 0.5), got {tr!r}")
    return float(tr)


def _check_alpha(alpha: object) -> float:
    if isinstance(alpha, bool) or not isinstance(alpha, Real) or not 0.0 < float(alpha) < 1.0:
        raise ValueError(f"alpha: expected a family-wise error rate in (0, 1), got {alpha!r}")
    return float(alpha)


def _as_float_array(x: object, name: str, ndim: int) -> np.ndarray:
    shape_word = "1-D sample" if ndim == 1 else "2-D (n subjects x J conditions) array"
    try:
        arr = np.array(x, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as e:
        raise ValueError(
            f"{name}: expected a numeric {shape_word}, got {type(x).__name__} "
            f"that cannot be read as float64 ({e})"
        ) from None
    if arr.ndim != ndim:
        raise ValueError(f"{name}: expected a {shape_word}, got an array of shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(
            f"{name}: expected finite values only, got {int(bad.sum())} NaN/infinite cell(s) "
            f"(first at index {where if ndim > 1 else where[0]}); WRS2 would drop incomplete "
            f"subjects silently, walker does not: remove them explicitly"
        )
    return arr


def _check_sample(x: object, name: str = "x") -> np.ndarray:
    arr = _as_float_array(x, name, 1)
    if arr.size < 2:
        raise ValueError(f"{name}: expected at least 2 values, got {arr.size}")
    return arr


def _check_matrix(x: object, tr: float) -> np.ndarray:
    arr = _as_float_array(x, "x", 2)
    n, J = arr.shape
    if J < 2:
        raise ValueError(
            f"x: expected at least 2 conditions (columns), got {J} "
            f"(array of shape {arr.shape}; rows are subjects, columns conditions)"
        )
    if n < 2:
        raise ValueError(
            f"x: expected at least 2 subjects (rows), got {n} "
            f"(array of shape {arr.shape}; rows are subjects, columns conditions)"
        )
    g = _trim_count(n, tr)
    if n - 2 * g < 2:
        raise ValueError(
            f"x: expected at least 2 subjects left after trimming, got h = n - 2*floor(tr*n) = "
            f"{n} - 2*{g} = {n - 2 * g} (n = {n}, tr = {tr}); use more subjects or a smaller tr"
        )
    return arr


def _check_labels(labels: Sequence[str] | None, J: int) -> tuple[str, ...]:
    if labels is None:
        return tuple(str(j + 1) for j in range(J))
    if isinstance(labels, str | bytes):
        raise ValueError(
            f"labels: expected a sequence of {J} condition labels, got the single string {labels!r}"
        )
    out = tuple(str(label) for label in labels)
    if len(out) != J:
        raise ValueError(
            f"labels: expected {J} labels (one per column of x), got {len(out)}: {out!r}"
        )
    if len(set(out)) != J:
        raise ValueError(f"labels: expected {J} distinct labels, got duplicates in {out!r}")
    return out


# --------------------------------------------------------------------------------------------
# Primitives
# --------------------------------------------------------------------------------------------


def _trimmed_mean(x: np.ndarray, tr: float) -> float:
    n = x.size
    g = _trim_count(n, tr)
    if g == 0:
        return _r_mean(x)
    return _r_mean(np.sort(x)[g : n - g])


def _winsorize(x: np.ndarray, tr: float) -> np.ndarray:
    n = x.size
    g = _trim_count(n, tr)
    s = np.sort(x)
    return np.clip(x, s[g], s[n - g - 1])


def _winvar(x: np.ndarray, tr: float) -> float:
    w = _winsorize(x, tr)
    return _r_cov(w, w)


def _trimse(x: np.ndarray, tr: float) -> float:
    return math.sqrt(_winvar(x, tr)) / ((1 - 2 * tr) * math.sqrt(x.size))


def trimmed_mean(x: Sequence[float] | np.ndarray, tr: float = 0.2) -> float:
    """Mean after dropping the ``g = floor(tr * n)`` smallest and ``g`` largest values.

    Identical to R's ``mean(x, trim = tr)`` and to ``scipy.stats.trim_mean(x, tr)``.

    Parameters
    ----------
    x : array_like, shape (n,)
        The sample; at least 2 finite values.
    tr : float, default 0.2
        Proportion trimmed from each end, in [0, 0.5). ``tr * n`` is rounded down in double
        precision, as in R (so ``tr = 0.29`` trims 28 of 100 values).

    Returns
    -------
    float
        The trimmed mean of the remaining ``h = n - 2g`` values.

    Raises
    ------
    ValueError
        If ``x`` is not a 1-D sample of at least 2 finite numbers or ``tr`` is out of range.

    Examples
    --------
    >>> trimmed_mean([1, 2, 3, 4, 100])          # g = 1: mean of 2, 3, 4
    3.0
    >>> trimmed_mean([1, 2, 3, 4, 100], tr=0.0)  # no trimming: the ordinary mean
    22.0
    """
    tr = _check_tr(tr)
    return _trimmed_mean(_check_sample(x), tr)


def winsorize(x: Sequence[float] | np.ndarray, tr: float = 0.2) -> np.ndarray:
    """Winsorize: pull the ``g`` lowest values up and the ``g`` highest down, keeping order.

    With ``s`` the sorted sample and ``g = floor(tr * n)``, every value below ``s[g]`` becomes
    ``s[g]`` and every value above ``s[n - g - 1]`` becomes ``s[n - g - 1]`` (WRS2 ``winval``).

    Parameters
    ----------
    x : array_like, shape (n,)
        The sample; at least 2 finite values.
    tr : float, default 0.2
        Proportion Winsorized at each end, in [0, 0.5).

    Returns
    -------
    numpy.ndarray, shape (n,)
        A new float64 array in the original order.

    Raises
    ------
    ValueError
        If ``x`` is not a 1-D sample of at least 2 finite numbers or ``tr`` is out of range.

    Examples
    --------
    >>> winsorize([5, 1, 3, 100, 2]).tolist()    # g = 1: 1 -> 2, 100 -> 5
    [5.0, 2.0, 3.0, 5.0, 2.0]
    """
    tr = _check_tr(tr)
    return _winsorize(_check_sample(x), tr)


def winvar(x: Sequence[float] | np.ndarray, tr: float = 0.2) -> float:
    """Winsorized variance: the sample variance (denominator ``n - 1``) of :func:`winsorize`.

    Parameters
    ----------
    x : array_like, shape (n,)
        The sample; at least 2 finite values.
    tr : float, default 0.2
        Proportion Winsorized at each end, in [0, 0.5).

    Returns
    -------
    float
        ``var(winsorize(x, tr), ddof=1)``; 0 for a sample whose Winsorized values are all equal.

    Raises
    ------
    ValueError
        If ``x`` is not a 1-D sample of at least 2 finite numbers or ``tr`` is out of range.

    Examples
    --------
    >>> winvar([5, 1, 3, 100, 2])                # variance of 5, 2, 3, 5, 2
    2.3
    >>> winvar([7, 7, 7, 7, 9])                  # 9 is pulled down to 7
    0.0
    """
    tr = _check_tr(tr)
    return _winvar(_check_sample(x), tr)


def trimse(x: Sequence[float] | np.ndarray, tr: float = 0.2) -> float:
    """Standard error of the trimmed mean, ``sqrt(winvar(x)) / ((1 - 2 tr) sqrt(n))`` (WRS2).

    Note the ``(1 - 2 tr) sqrt(n)`` denominator: it differs from the ``h / sqrt(n)`` form (used
    e.g. by statsmodels) whenever ``tr * n`` is not an integer.

    Parameters
    ----------
    x : array_like, shape (n,)
        The sample; at least 2 finite values.
    tr : float, default 0.2
        Proportion trimmed from each end, in [0, 0.5).

    Returns
    -------
    float
        The standard error.

    Raises
    ------
    ValueError
        If ``x`` is not a 1-D sample of at least 2 finite numbers or ``tr`` is out of range.

    Examples
    --------
    >>> round(trimse([5, 1, 3, 100, 2]), 12)    # sqrt(2.3) / (0.6 * sqrt(5))
    1.130388330521
    """
    tr = _check_tr(tr)
    return _trimse(_check_sample(x), tr)


def critical_p_values(n_comparisons: int, alpha: float = 0.05) -> tuple[float, ...]:
    """The critical p-values ``rmmcp`` hands out by rank (largest p-value first), as WRS2 does.

    For ``alpha`` exactly 0.05 or 0.01 these are Rom's (1990) constants for the first 10 ranks
    and ``alpha / rank`` beyond; for any other ``alpha`` they are Hochberg's ``alpha / rank``.

    Parameters
    ----------
    n_comparisons : int
        Number of comparisons C, at least 1.
    alpha : float, default 0.05
        Family-wise error rate, in (0, 1).

    Returns
    -------
    tuple of float
        ``C`` values, the r-th for the comparison with the r-th largest p-value.

    Raises
    ------
    ValueError
        If ``n_comparisons`` is not a positive integer or ``alpha`` is out of range.

    Examples
    --------
    >>> critical_p_values(3)
    (0.05, 0.025, 0.0169)
    >>> critical_p_values(3, alpha=0.1)
    (0.1, 0.05, 0.03333333333333333)
    >>> critical_p_values(12)[-2:] == (0.05 / 11, 0.05 / 12)
    True
    """
    alpha = _check_alpha(alpha)
    if (
        isinstance(n_comparisons, bool)
        or not isinstance(n_comparisons, int | np.integer)
        or n_comparisons < 1
    ):
        raise ValueError(f"n_comparisons: expected a positive integer, got {n_comparisons!r}")
    c = int(n_comparisons)
    if alpha == 0.05:
        table = ROM_CRITICAL_P_05
    elif alpha == 0.01:
        table = ROM_CRITICAL_P_01
    else:
        return tuple(alpha / r for r in range(1, c + 1))
    return (table + tuple(alpha / r for r in range(len(table) + 1, c + 1)))[:c]


# --------------------------------------------------------------------------------------------
# rmanova
# --------------------------------------------------------------------------------------------


def rmanova(
    x: Sequence[Sequence[float]] | np.ndarray, tr: float = 0.2, *, exact_tail: bool = False
) -> RMAnovaResult:
    """One-way repeated-measures ANOVA on trimmed means (WRS2 ``rmanova``, Wilcox 2012, 8.1).

    With Winsorized columns ``Y``, trimmed means ``m_j``, their mean ``m`` and
    ``h = n - 2 floor(tr n)``: ``Qc = h sum_j (m_j - m)^2``, ``Qe`` is the sum of squared
    double-centred residuals of ``Y`` and ``F = Qc / (Qe / (h - 1))``. The degrees of freedom
    ``J - 1`` and ``(J - 1)(h - 1)`` are multiplied by ``epsilon_tilde``, a Huynh–Feldt-type
    correction (with the full ``n``, capped at 1) of the Greenhouse–Geisser epsilon of the
    Winsorized covariance matrix.

    Parameters
    ----------
    x : array_like, shape (n, J)
        One row per subject, one column per condition; finite values only, ``J >= 2`` and at
        least 2 subjects left after trimming (``h >= 2``).
    tr : float, default 0.2
        Proportion trimmed from each end of every column, in [0, 0.5).
    exact_tail : bool, default False
        False computes ``p = 1 - cdf`` exactly as R does (so p-values below about 1e-16 are 0);
        True uses the survival function, accurate far into the tail.

    Returns
    -------
    RMAnovaResult
        ``statistic``, ``df1``, ``df2``, ``p_value`` and the intermediate quantities.

    Raises
    ------
    ValueError
        If ``x`` is not a finite 2-D array of the sizes above, or ``tr`` is out of range.

    Notes
    -----
    With ``tr = 0`` the statistic is the classical repeated-measures F, ``epsilon_hat`` the
    Greenhouse–Geisser and ``epsilon_tilde`` the (capped) Huynh–Feldt epsilon. Degenerate data
    follow R's arithmetic (see the module docstring): e.g. constant columns give nan.

    Examples
    --------
    >>> x = [[1, 2, 4], [2, 3, 3], [3, 5, 7], [4, 4, 8], [5, 7, 9], [6, 6, 12]]
    >>> res = rmanova(x)                          # n = 6: g = 1 value trimmed at each end
    >>> res.trimmed_means, res.h
    ((3.5, 4.5, 7.0), 4)
    >>> round(res.statistic, 9), round(res.epsilon_tilde, 9)
    (15.954545455, 0.914473684)
    >>> print(format_anova(res))
    F(1.83, 5.49) = 15.95, p = .006
    """
    tr = _check_tr(tr)
    arr = _check_matrix(x, tr)
    n, J = arr.shape
    g = _trim_count(n, tr)
    h = n - 2 * g
    cols = [arr[:, j] for j in range(J)]
    win = np.column_stack([_winsorize(c, tr) for c in cols])
    tmeans = np.array([_trimmed_mean(c, tr) for c in cols])

    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        qc = np.float64(h) * _r_sum((tmeans - _r_mean(tmeans)) ** 2)
        row_means = np.array([_r_mean(win[i, :]) for i in range(n)])
        col_means = np.array([_r_mean(win[:, j]) for j in range(J)])
        resid = win - row_means[:, None] - col_means[None, :] + _r_mean(win.ravel(order="F"))
        qe = np.float64(_r_sum((resid**2).ravel(order="F")))
        statistic = qc / (qe / np.float64(h - 1))

        v = np.empty((J, J))
        for j in range(J):
            for k in range(j, J):
                v[j, k] = v[k, j] = _r_cov(win[:, j], win[:, k])
        vbar = np.float64(_r_mean(v.ravel(order="F")))
        vbard = np.float64(_r_mean(np.diag(v)))
        vbarj = np.array([_r_mean(v[j, :]) for j in range(J)])
        a = J * J * (vbard - vbar) ** 2 / (J - 1)
        b = _r_sum((v * v).ravel(order="F")) - 2 * J * _r_sum(vbarj**2) + J * J * vbar**2
        ehat = np.float64(a) / np.float64(b)
        etil = (n * (J - 1) * ehat - 2) / ((J - 1) * (n - 1 - (J - 1) * ehat))
        etil = np.minimum(np.float64(1.0), etil)  # nan stays nan, as R's min(1, NaN)
        df1 = (J - 1) * etil
        df2 = (J - 1) * etil * (h - 1)
        if exact_tail:
            p = _sps.f.sf(statistic, df1, df2)
        else:
            p = 1.0 - _sps.f.cdf(statistic, df1, df2)

    return RMAnovaResult(
        statistic=float(statistic),
        df1=float(df1),
        df2=float(df2),
        p_value=float(p),
        epsilon_hat=float(ehat),
        epsilon_tilde=float(etil),
        trimmed_means=tuple(float(m) for m in tmeans),
        n=n,
        J=J,
        h=h,
        tr=tr,
    )


# --------------------------------------------------------------------------------------------
# rmmcp
# --------------------------------------------------------------------------------------------


def rmmcp(
    x: Sequence[Sequence[float]] | np.ndarray,
    tr: float = 0.2,
    alpha: float = 0.05,
    labels: Sequence[str] | None = None,
    *,
    exact_tail: bool = False,
) -> list[PairwiseComparison]:
    """All pairwise comparisons of dependent conditions on trimmed means (WRS2 ``rmmcp``).

    For every pair ``j < k`` (order 1-2, 1-3, ..., 1-J, 2-3, ...) the difference scores
    ``d = x[:, j] - x[:, k]`` are tested with a one-sample trimmed-mean t test:
    ``psihat = trimmed_mean(d)``, ``se = trimse(d)``, ``t = psihat / se`` on ``h - 1`` degrees of
    freedom. The confidence interval is Bonferroni, ``psihat ± t_{1 - alpha/(2C)} se`` with
    ``C = J(J-1)/2``. The comparisons are ranked by p-value, largest first (ties keep the pair
    order, nan last), and the r-th gets ``critical_p_values(C, alpha)[r]``; this plain rank-wise
    assignment (no step-up carry-over) is what WRS2 outputs.

    Parameters
    ----------
    x : array_like, shape (n, J)
        One row per subject, one column per condition; finite values only, ``J >= 2`` and at
        least 2 subjects left after trimming (``h >= 2``).
    tr : float, default 0.2
        Proportion trimmed from each end of every difference score, in [0, 0.5).
    alpha : float, default 0.05
        Family-wise error rate, in (0, 1). Exactly 0.05 or 0.01 selects Rom's table, anything
        else Hochberg's ``alpha / rank``.
    labels : sequence of str, optional
        ``J`` distinct condition labels, in column order; default ``"1"``, ``"2"``, ...
    exact_tail : bool, default False
        False computes ``p = 2 (1 - cdf(|t|))`` exactly as R does; True uses the survival
        function. The ranking for ``p_crit`` uses whichever p-values are returned.

    Returns
    -------
    list of PairwiseComparison
        ``C`` rows in WRS2's order.

    Raises
    ------
    ValueError
        If ``x`` is not a finite 2-D array of the sizes above, or ``tr``, ``alpha`` or
        ``labels`` is invalid.

    Examples
    --------
    >>> x = [[1, 2, 4], [2, 3, 3], [3, 5, 7], [4, 4, 8], [5, 7, 9], [6, 6, 12]]
    >>> rows = rmmcp(x, labels=["A", "B", "C"])
    >>> [(r.group1, r.group2, r.psihat, r.p_crit, r.significant) for r in rows]
    [('A', 'B', -1.0, 0.05, False), ('A', 'C', -3.75, 0.0169, True), ('B', 'C', -2.5, 0.025, False)]
    >>> print(format_contrast(rows[2]))
    B vs. C: psihat = -2.50 [-5.91, .913], p = .038
    """
    tr = _check_tr(tr)
    alpha = _check_alpha(alpha)
    arr = _check_matrix(x, tr)
    n, J = arr.shape
    names = _check_labels(labels, J)
    df = n - 2 * _trim_count(n, tr) - 1
    pairs = [(j, k) for j in range(J) for k in range(j + 1, J)]
    c = len(pairs)
    crit_t = float(_sps.t.ppf(1 - (alpha / c) / 2, df))

    raw = []
    for j, k in pairs:
        d = arr[:, j] - arr[:, k]
        psihat = _trimmed_mean(d, tr)
        se = _trimse(d, tr)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.float64(psihat) / np.float64(se)
        if exact_tail:
            p = 2.0 * float(_sps.t.sf(abs(t), df))
        else:
            p = 2.0 * (1.0 - float(_sps.t.cdf(abs(t), df)))
        raw.append((j, k, psihat, se, float(t), p))

    pvals = np.array([r[5] for r in raw])
    order = np.argsort(-pvals, kind="stable")  # largest first, ties in pair order, nan last
    dvec = critical_p_values(c, alpha)
    p_crit = np.empty(c)
    p_crit[order] = dvec

    rows = []
    for (j, k, psihat, se, t, p), pc in zip(raw, p_crit, strict=True):
        half = crit_t * se
        rows.append(
            PairwiseComparison(
                group1=names[j],
                group2=names[k],
                psihat=psihat,
                ci_lower=psihat - half,
                ci_upper=psihat + half,
                p_value=p,
                p_crit=float(pc),
                significant=bool(p < pc),
                statistic=t,
                se=se,
                df=df,
            )
        )
    return rows


# --------------------------------------------------------------------------------------------
# Formatting (paper style)
# --------------------------------------------------------------------------------------------


def _strip_leading_zero(text: str) -> str:
    if text.startswith("0."):
        return text[1:]
    if text.startswith("-0."):
        return "-" + text[2:]
    return text


def format_p(p: float) -> str:
    """Format a p-value in the paper's style, without a leading zero.

    ``"p < .0001"`` below .0001, ``"p = .0004"`` (4 dp) below .001, else ``"p = .350"`` (3 dp).

    Examples
    --------
    >>> format_p(0.0), format_p(0.00042), format_p(0.34951), format_p(1.0)
    ('p < .0001', 'p = .0004', 'p = .350', 'p = 1.000')
    """
    if math.isnan(p):
        return "p = nan"
    if p < 1e-4:
        return "p < .0001"
    return "p = " + _strip_leading_zero(f"{p:.4f}" if p < 1e-3 else f"{p:.3f}")


def format_sig(value: float, digits: int = 3) -> str:
    """Round to ``digits`` significant figures, plain notation, no leading zero (paper tables).

    Examples
    --------
    >>> [format_sig(v) for v in (-32.71, -0.09294, 0.88249, -101.2, 1266.9, -3.7, 0.0)]
    ['-32.7', '-.0929', '.882', '-101', '1270', '-3.70', '0']
    """
    if not math.isfinite(value):
        return str(value)
    if value == 0:
        return "0"
    exact = Decimal(value)
    rounded = exact
    for _ in range(2):  # a second pass if rounding carried into a new digit (99.96 -> 100)
        quantum = Decimal(1).scaleb(rounded.adjusted() - digits + 1)
        rounded = exact.quantize(quantum, rounding=ROUND_HALF_EVEN)
    return _strip_leading_zero(f"{rounded:f}")


def format_anova(result: RMAnovaResult) -> str:
    """``"F(df1, df2) = F, p ..."`` with 2 decimals, as in the paper's text.

    Examples
    --------
    >>> r = RMAnovaResult(statistic=46.921, df1=1.8821, df2=111.0339, p_value=1e-20,
    ...                   epsilon_hat=0.6, epsilon_tilde=0.627, trimmed_means=(1.0, 2.0, 3.0, 4.0),
    ...                   n=100, J=4, h=60, tr=0.2)
    >>> format_anova(r)
    'F(1.88, 111.03) = 46.92, p < .0001'
    """
    return (
        f"F({result.df1:.2f}, {result.df2:.2f}) = {result.statistic:.2f}, "
        f"{format_p(result.p_value)}"
    )


def format_contrast(row: PairwiseComparison, digits: int = 3) -> str:
    """``"A vs. B: psihat = -5.68 [-8.64, -2.73], p < .0001"`` (``digits`` significant figures).

    Examples
    --------
    >>> r = PairwiseComparison(group1="Vis. Poly.", group2="ARC", psihat=-5.6812,
    ...                        ci_lower=-8.6391, ci_upper=-2.7262, p_value=2e-9, p_crit=0.0169,
    ...                        significant=True, statistic=-6.1, se=0.93, df=59)
    >>> format_contrast(r)
    'Vis. Poly. vs. ARC: psihat = -5.68 [-8.64, -2.73], p < .0001'
    """
    return (
        f"{row.group1} vs. {row.group2}: psihat = {format_sig(row.psihat, digits)} "
        f"[{format_sig(row.ci_lower, digits)}, {format_sig(row.ci_upper, digits)}], "
        f"{format_p(row.p_value)}"
    )
