"""The two bias models behind h_max, with intervals that count the shared h = 1 reference.

Every signed error of one rule, e_i = G_i / (lambda(h_i) G_1) - 1, divides by the same h = 1
mean G_1, so the errors of a study are correlated: a G_1 that came out 1 % high lowers every
e_i by about 1 %. An interval that treats the e_i as independent is too narrow (about half
the width for the paper study). Here, for one rule:

**The line** e = a (h - 1), least squares through the origin over the samples with h > 1,
x_i = h_i - 1: a = sum(x_i e_i) / sum(x_i^2), and h_max(eps) = 1 + eps / |a|.

- ``slope_se_independent``: sqrt(sum((e_i - a x_i)^2) / (n - 1) / sum(x_i^2)), the residual
  scatter alone (kept for comparison, never the interval);
- ``slope_se``, the delta method with the reference: se^2 = se_resid^2
  + (sum x_i (1 + e_i) / sum x_i^2)^2 s_1^2 / (n_1 G_1^2), s_1 and n_1 the h = 1 samples'
  standard deviation and count; its t-interval has Welch-Satterthwaite degrees of freedom;
- a bootstrap interval (:func:`scipy.stats.bootstrap`, percentile) that resamples the h = 1
  samples and the samples of every h > 1 together, each within its own h, so the reference
  moves in every resample;
- where samples share packings (the same seed in two studies: replicates, sweep points,
  settings), ``cluster`` names the column of the packing and the bootstrap resamples whole
  packings with all their samples (a cluster bootstrap); every ``reference`` group keeps its
  own h = 1 mean;
- ``h_max_lower`` = 1 + eps / B, B the larger |a| bound of the two intervals (the wider).

**The step** e = b for every h > 1 (one bias whatever h): b the mean of the h > 1 errors,
with the same two intervals.

**Lack of fit.** Each model against the per-h means m_k of the errors (K levels): a
generalised least squares fit with the covariance V = diag(s_k^2 / n_k) + r_g^2 (1 + m_k)
(1 + m_l) between levels k, l of one reference group g (r_g the relative standard error of
its G_1), the statistic Q = r' V^-1 r of its residuals, and Welch's (1951) correction for
spreads estimated from n_k - 1 degrees of freedom each: F = Q / (K - 1) / (1 + 2 (K - 2)
Lambda / (K^2 - 1)) against F(K - 1, (K^2 - 1) / (3 Lambda)), Lambda = sum (1 - q_k)^2 /
(n_k - 1), q_k the level's leverage in the weighted fit. For the step without reference
uncertainty this is Welch's heteroscedastic one-way ANOVA (``scipy.stats.f_oneway(...,
equal_var=False)``). Both models have one parameter, so the one with the smaller statistic
is the one the data favour.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from cgscale.stats.campaign import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, CONFIDENCE, is_reference

#: ``interval_method`` of the fits: what the interval of a counts.
METHOD_DELTA_BOOTSTRAP = "delta method + bootstrap over h = 1 and h > 1 samples"
METHOD_CLUSTER = "delta method + cluster bootstrap by {cluster}"

MODEL_COLUMNS = (
    "n",
    "n_reference",
    "slope",
    "slope_se",
    "slope_dof",
    "slope_lo",
    "slope_hi",
    "slope_boot_lo",
    "slope_boot_hi",
    "slope_se_bootstrap",
    "slope_se_independent",
    "interval_method",
    "line_lack_of_fit_p",
    "step_bias",
    "step_bias_se",
    "step_bias_lo",
    "step_bias_hi",
    "step_boot_lo",
    "step_boot_hi",
    "step_lack_of_fit_p",
    "favoured_model",
)


def t_quantile(dof: float) -> float:
    """The two-sided :data:`CONFIDENCE` quantile of Student's t (NaN below 1 dof)."""
    return float(sps.t.ppf(0.5 + CONFIDENCE / 2.0, dof)) if dof >= 1 else math.nan


@dataclass(frozen=True)
class Study:
    """One rule's samples as the models need them (every array one entry per sample)."""

    value: np.ndarray
    """G_i, the measure's value."""
    factor: np.ndarray
    """lambda(h_i): the theory is lambda times the h = 1 mean."""
    h: np.ndarray
    reference: np.ndarray
    """True for an h = 1 sample."""
    group: np.ndarray
    """Index of the reference group each sample is divided by (0 for one study)."""
    cluster: np.ndarray
    """Index of the packing each sample comes from (its own index where none is shared)."""
    cluster_name: str | None = None

    @property
    def x(self) -> np.ndarray:
        return self.h - 1.0

    @property
    def above(self) -> np.ndarray:
        return ~self.reference

    @classmethod
    def of(
        cls,
        samples: pd.DataFrame,
        factor: np.ndarray,
        *,
        reference: str | None = None,
        cluster: str | None = None,
    ) -> Study:
        """From the samples of one rule (``gradient``, ``h``; ``reference`` and ``cluster``
        name columns), ``factor`` the theory factor of each; samples with no finite value
        are left out."""
        value = samples["gradient"].to_numpy(np.float64)
        keep = np.isfinite(value) & np.isfinite(factor)
        frame = samples[keep]
        groups = (
            pd.factorize(frame[reference], sort=True)[0]
            if reference is not None
            else np.zeros(len(frame), dtype=np.int64)
        )
        clusters = (
            pd.factorize(frame[cluster].astype(str), sort=True)[0]
            if cluster is not None
            else np.arange(len(frame), dtype=np.int64)
        )
        h = frame["h"].to_numpy(np.float64)
        return cls(
            value=value[keep],
            factor=np.asarray(factor, dtype=np.float64)[keep],
            h=h,
            reference=np.array([is_reference(v) for v in h], dtype=bool),
            group=np.asarray(groups, dtype=np.int64),
            cluster=np.asarray(clusters, dtype=np.int64),
            cluster_name=cluster,
        )

    def reference_means(self, weights: np.ndarray | None = None) -> np.ndarray:
        """G_1 of every group (weights: resample counts per sample, shape (..., n))."""
        w = np.ones_like(self.value) if weights is None else weights
        n_groups = int(self.group.max()) + 1 if self.group.size else 0
        out = []
        for g in range(n_groups):
            mask = self.reference & (self.group == g)
            out.append((w[..., mask] * self.value[mask]).sum(-1) / w[..., mask].sum(-1))
        return np.stack(out, axis=-1) if out else np.empty(0)

    def errors(self, means: np.ndarray | None = None) -> np.ndarray:
        """e_i of every sample against its group's reference."""
        means = self.reference_means() if means is None else means
        return self.value / (self.factor * means[self.group]) - 1.0


def _weighted_models(study: Study, weights: np.ndarray) -> np.ndarray:
    """(a, b) of every resample, ``weights`` the count of each sample in it (B, n)."""
    means = study.reference_means(weights)  # (B, groups)
    above = study.above
    e = study.value[above] / (study.factor[above] * means[..., study.group[above]]) - 1.0
    w = weights[..., above]
    x = study.x[above]
    a = (w * x * e).sum(-1) / (w * x * x).sum(-1)
    b = (w * e).sum(-1) / w.sum(-1)
    return np.stack([a, b])


def _counts(picks: np.ndarray, n: int) -> np.ndarray:
    """How often each of ``n`` items is drawn in every resample (``picks``: (..., m) indices)."""
    picks = np.asarray(picks).astype(np.int64)
    shape = picks.shape[:-1]
    flat = picks.reshape(-1, picks.shape[-1])
    offsets = np.arange(flat.shape[0])[:, None] * n
    counts = np.bincount((flat + offsets).ravel(), minlength=flat.shape[0] * n)
    return counts.reshape(*shape, n).astype(np.float64)


def _bootstrap(study: Study, seed: int) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """Percentile intervals of (a, b), and the standard error of a: resampled within every
    (group, h) stratum, or whole clusters."""
    rng = np.random.default_rng(np.random.SeedSequence([BOOTSTRAP_SEED, seed]))
    n = study.value.size
    if study.cluster_name is not None:
        n_clusters = int(study.cluster.max()) + 1
        # membership: the count of each sample when its cluster is drawn once
        member = np.zeros((n_clusters, n))
        member[study.cluster, np.arange(n)] = 1.0

        def statistic(picks: np.ndarray, axis: int = -1) -> np.ndarray:
            return _weighted_models(study, _counts(picks, n_clusters) @ member)

        data: tuple[np.ndarray, ...] = (np.arange(n_clusters),)
    else:
        # every (group, h) stratum resampled within itself, from its values directly
        keys = sorted({(int(g), float(h)) for g, h in zip(study.group, study.h, strict=True)})
        members = [np.flatnonzero((study.group == g) & (study.h == h)) for g, h in keys]
        data = tuple(study.value[index] for index in members)
        factors = [float(study.factor[index].mean()) for index in members]
        reference_of = {g: i for i, (g, h) in enumerate(keys) if is_reference(h)}
        levels = [(i, g, h - 1.0) for i, (g, h) in enumerate(keys) if not is_reference(h)]
        sxx = float(
            sum(
                (h - 1.0) ** 2 * len(members[i])
                for i, (g, h) in enumerate(keys)
                if not is_reference(h)
            )
        )
        n_above = sum(len(members[i]) for i, _, _ in levels)

        def statistic(*values: np.ndarray, axis: int = -1) -> np.ndarray:
            sum_xe = sum_e = 0.0
            for i, g, x in levels:
                if g not in reference_of:
                    return np.full((2, *values[i].shape[:-1]), np.nan)
                g1 = values[reference_of[g]].mean(axis=-1, keepdims=True)
                e = (values[i] / (factors[i] * g1) - 1.0).sum(axis=-1)
                sum_xe = sum_xe + x * e
                sum_e = sum_e + e
            return np.stack([sum_xe / sxx, sum_e / n_above])

    if any(d.size < 2 for d in data):
        return (math.nan, math.nan, math.nan), (math.nan, math.nan)
    result = sps.bootstrap(
        data,
        statistic,
        n_resamples=BOOTSTRAP_RESAMPLES,
        batch=1_000,
        vectorized=True,
        paired=False,
        confidence_level=CONFIDENCE,
        method="percentile",
        rng=rng,
    )
    lo, hi = result.confidence_interval
    se = result.standard_error
    return (float(lo[0]), float(hi[0]), float(se[0])), (float(lo[1]), float(hi[1]))


def _lack_of_fit(study: Study, errors: np.ndarray, design: str) -> tuple[float, float]:
    """``(F, p)`` of the model (``line`` or ``step``) against the per-level means (Welch's
    heteroscedastic form, generalised to the shared reference and to the line)."""
    above = study.above
    levels = sorted(
        {(int(g), float(h)) for g, h in zip(study.group[above], study.h[above], strict=True)}
    )
    k = len(levels)
    if k < 2:
        return math.nan, math.nan
    means, variances, counts, groups, xs = [], [], [], [], []
    for g, h in levels:
        values = errors[above & (study.group == g) & (study.h == h)]
        if values.size < 2:
            return math.nan, math.nan
        means.append(values.mean())
        variances.append(values.var(ddof=1) / values.size)
        counts.append(values.size)
        groups.append(g)
        xs.append(h - 1.0)
    m = np.asarray(means)
    v = np.asarray(variances)
    if not np.all(v > 0):
        return math.nan, math.nan
    groups_arr = np.asarray(groups)
    cov = np.diag(v)
    for g in set(groups):
        ref = study.value[study.reference & (study.group == g)]
        rel_var = ref.var(ddof=1) / ref.size / ref.mean() ** 2 if ref.size > 1 else 0.0
        c = np.where(groups_arr == g, 1.0 + m, 0.0)
        cov += rel_var * np.outer(c, c)
    z = np.asarray(xs) if design == "line" else np.ones(k)
    inv = np.linalg.inv(cov)
    coef = float(z @ inv @ m / (z @ inv @ z))
    r = m - coef * z
    # Welch (1951): the spread of each level is estimated from n_k - 1 degrees of freedom;
    # lambda sums (1 - leverage of the level)^2 / (n_k - 1), the leverage of the one
    # parameter's weighted fit w_k z_k^2 / sum(w z^2), w_k = 1 / v_k
    w = 1.0 / v
    leverage = w * z * z / float((w * z * z).sum())
    lam = float(((1.0 - leverage) ** 2 / (np.asarray(counts) - 1.0)).sum())
    f = float(r @ inv @ r) / (k - 1) / (1.0 + 2.0 * (k - 2) / (k * k - 1.0) * lam)
    dof2 = (k * k - 1.0) / (3.0 * lam)
    return f, float(sps.f.sf(f, k - 1, dof2))


def fit_models(study: Study, *, seed: int = 0, bootstrap: bool = True) -> dict[str, Any]:
    """The line and the step of one rule, with every interval (:data:`MODEL_COLUMNS`);
    ``bootstrap=False`` leaves the bootstrap intervals out (NaN: scans over many windows)."""
    out: dict[str, Any] = dict.fromkeys(MODEL_COLUMNS, math.nan)
    above = study.above
    out["n"] = int(above.sum())
    out["n_reference"] = int(study.reference.sum())
    out["favoured_model"] = ""
    out["interval_method"] = (
        METHOD_CLUSTER.format(cluster=study.cluster_name)
        if study.cluster_name is not None
        else METHOD_DELTA_BOOTSTRAP
    )
    x = study.x[above]
    sxx = float((x * x).sum())
    n_groups = int(study.group.max()) + 1 if study.group.size else 0
    ref_counts = [int((study.reference & (study.group == g)).sum()) for g in range(n_groups)]
    if x.size < 2 or sxx == 0 or not n_groups or min(ref_counts) < 1:
        return out
    means = study.reference_means()
    e_all = study.errors(means)
    e = e_all[above]
    groups = study.group[above]
    a = float((x * e).sum() / sxx)
    b = float(e.mean())
    n = x.size
    v_resid = float(((e - a * x) ** 2).sum()) / (n - 1) / sxx
    v_step = float(e.var(ddof=1)) / n
    # the references: d a / d G_1g = -sum_{i in g} x_i (1 + e_i) / (sxx G_1g)
    ref_line, ref_step, dof_line, dof_step = [], [], [], []
    for g in range(n_groups):
        ref = study.value[study.reference & (study.group == g)]
        in_g = groups == g
        if ref.size < 2:
            continue
        rel_var = float(ref.var(ddof=1)) / ref.size / float(means[g]) ** 2
        ref_line.append((float((x[in_g] * (1 + e[in_g])).sum()) / sxx) ** 2 * rel_var)
        ref_step.append((float((1 + e[in_g]).sum()) / n) ** 2 * rel_var)
        dof_line.append(ref.size - 1)
        dof_step.append(ref.size - 1)
    v_line = v_resid + sum(ref_line)
    v_b = v_step + sum(ref_step)

    def satterthwaite(parts: list[float], dofs: list[int], total: float) -> float:
        denominator = sum(p * p / d for p, d in zip(parts, dofs, strict=True))
        return total * total / denominator if denominator > 0 else math.inf

    out["slope_dof"] = satterthwaite([v_resid, *ref_line], [n - 1, *dof_line], v_line)
    step_dof = satterthwaite([v_step, *ref_step], [n - 1, *dof_step], v_b)
    t_line, t_step = t_quantile(out["slope_dof"]), t_quantile(step_dof)
    se_line, se_step = math.sqrt(v_line), math.sqrt(v_b)
    out.update(
        slope=a,
        slope_se=se_line,
        slope_lo=a - t_line * se_line,
        slope_hi=a + t_line * se_line,
        slope_se_independent=math.sqrt(v_resid),
        step_bias=b,
        step_bias_se=se_step,
        step_bias_lo=b - t_step * se_step,
        step_bias_hi=b + t_step * se_step,
    )
    if bootstrap:
        boot_line, boot_step = _bootstrap(study, seed)
        out["slope_boot_lo"], out["slope_boot_hi"], out["slope_se_bootstrap"] = boot_line
        out["step_boot_lo"], out["step_boot_hi"] = boot_step
    f_line, out["line_lack_of_fit_p"] = _lack_of_fit(study, e_all, "line")
    f_step, out["step_lack_of_fit_p"] = _lack_of_fit(study, e_all, "step")
    if math.isfinite(f_line) and math.isfinite(f_step):
        out["favoured_model"] = "line" if f_line <= f_step else "step"
    return out


def slope_bound(fit: dict[str, Any]) -> float:
    """The largest |a| either interval of the slope allows (the wider of the two)."""
    ends = [
        fit.get(k, math.nan) for k in ("slope_lo", "slope_hi", "slope_boot_lo", "slope_boot_hi")
    ]
    finite = [abs(v) for v in ends if v is not None and math.isfinite(v)]
    return max(finite) if finite else math.nan


def slope_range(fit: dict[str, Any]) -> tuple[float, float]:
    """The union of the two intervals of the slope (the band a figure draws)."""
    lows = [fit.get(k, math.nan) for k in ("slope_lo", "slope_boot_lo")]
    highs = [fit.get(k, math.nan) for k in ("slope_hi", "slope_boot_hi")]
    lows = [v for v in lows if math.isfinite(v)]
    highs = [v for v in highs if math.isfinite(v)]
    return (min(lows) if lows else math.nan, max(highs) if highs else math.nan)


#: power of the smallest detectable effect: (z(0.975) + z(0.8)) se, a 5 % two-sided test
#: that finds an effect of that size four times in five
DETECTION_POWER = 0.8


@dataclass(frozen=True)
class MeansRatio:
    """The ratio of two independent means with its :data:`CONFIDENCE` interval."""

    ratio: float
    lo: float
    hi: float
    dof: float


def ratio_of_means(
    a: tuple[float, float, int], b: tuple[float, float, int], *, log: bool = False
) -> MeansRatio:
    """mean_a / mean_b of two independent samples, each ``(mean, standard deviation, n)``,
    with its interval by the delta method: relative variances sd^2 / (n mean^2) added, t
    with Welch-Satterthwaite's degrees of freedom from them. ``log``: the interval of the
    log of the ratio, exponentiated (asymmetric, never below 0); else ratio +- t se."""
    parts = [sd**2 / (n * mean**2) for mean, sd, n in (a, b)]
    dof = sum(parts) ** 2 / sum(v**2 / (n - 1) for v, (_, _, n) in zip(parts, (a, b), strict=True))
    ratio = a[0] / b[0]
    half = t_quantile(dof) * math.sqrt(sum(parts))
    if log:
        return MeansRatio(ratio, ratio * math.exp(-half), ratio * math.exp(half), dof)
    return MeansRatio(ratio, ratio - ratio * half, ratio + ratio * half, dof)


def smallest_detectable(se: float) -> float:
    """The smallest effect a difference with standard error ``se`` detects (5 %, 80 %)."""
    z = float(sps.norm.ppf(0.5 + CONFIDENCE / 2.0) + sps.norm.ppf(DETECTION_POWER))
    return z * se if math.isfinite(se) else math.nan


def bias_difference(
    first: pd.DataFrame,
    second: pd.DataFrame,
    h: float,
    factor: float,
    *,
    cluster: str = "seed",
    seed: int = 0,
) -> dict[str, float]:
    """The signed bias at ``h`` of ``first`` minus that of ``second`` (each against its own
    h = 1 mean, theory ``factor`` x the mean), with a cluster bootstrap interval: the union
    of the two studies' ``cluster`` values (seeds) is resampled jointly, so a packing both
    studies share moves in both and their correlation is counted, whichever sign it has.

    Returns ``difference``, ``difference_lo``, ``difference_hi``, ``difference_se`` (the
    bootstrap's), ``correlation`` (of the paired values at h over shared clusters; NaN
    without) and ``smallest_detectable`` (:func:`smallest_detectable`)."""
    keys = sorted(set(first[cluster]) | set(second[cluster]))
    index = {k: i for i, k in enumerate(keys)}

    def sums(frame: pd.DataFrame) -> np.ndarray:
        """Per cluster: h = 1 sum and count, sum and count at h."""
        out = np.zeros((len(keys), 4))
        at_one = frame["h"].map(is_reference).astype(bool)
        at_h = np.isclose(frame["h"].astype(float), h, rtol=0.0, atol=1e-9)
        for mask, column in ((at_one, 0), (at_h, 2)):
            part = frame[mask]
            rows = part[cluster].map(index).to_numpy(np.int64)
            np.add.at(out[:, column], rows, part["gradient"].to_numpy(np.float64))
            np.add.at(out[:, column + 1], rows, 1.0)
        return out

    s_first, s_second = sums(first), sums(second)

    def bias(counts: np.ndarray, s: np.ndarray) -> np.ndarray:
        t = counts @ s
        return (t[..., 2] / t[..., 3]) / (factor * t[..., 0] / t[..., 1]) - 1.0

    ones = np.ones(len(keys))
    d = float(bias(ones, s_first) - bias(ones, s_second))
    out = {"difference": d}

    def statistic(picks: np.ndarray, axis: int = -1) -> np.ndarray:
        counts = _counts(picks, len(keys))
        return bias(counts, s_first) - bias(counts, s_second)

    result = sps.bootstrap(
        (np.arange(len(keys)),),
        statistic,
        n_resamples=BOOTSTRAP_RESAMPLES,
        batch=1_000,
        vectorized=True,
        confidence_level=CONFIDENCE,
        method="percentile",
        rng=np.random.default_rng(np.random.SeedSequence([BOOTSTRAP_SEED, seed])),
    )
    out["difference_lo"] = float(result.confidence_interval.low)
    out["difference_hi"] = float(result.confidence_interval.high)
    out["difference_se"] = float(result.standard_error)
    out["smallest_detectable"] = smallest_detectable(out["difference_se"])
    paired = first[np.isclose(first["h"], h, atol=1e-9)].merge(
        second[np.isclose(second["h"], h, atol=1e-9)], on=cluster
    )
    out["correlation"] = (
        float(np.corrcoef(paired["gradient_x"], paired["gradient_y"])[0, 1])
        if len(paired) > 2
        else math.nan
    )
    return out
