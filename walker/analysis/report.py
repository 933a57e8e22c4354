"""Results as the paper reports them: descriptive tables, robust tests, boxplots (PNG).

Input is the rows of a ``trials.csv`` (:func:`walker.simulation.experiment.read_trials`). Comparisons are
paired by path: only paths that every compared controller finished (status ``ok``) enter the
tests (listwise deletion, as WRS2's ``rmmcp`` does; the count is reported).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from walker.analysis import stats
from walker.files.atomic import atomic_write

__all__ = [
    "Descriptive",
    "Comparison",
    "compare",
    "write_compare",
    "PAPER",
    "paper_tables",
]

METRICS = {"resets": "resets", "resets_per_m": "resets per virtual metre"}
"""The metrics every report tests; ``metrics=`` (``walker compare --metric``) adds any numeric
column of trials.csv (docs/model.md#metrics)."""


def metric_title(metric: str) -> str:
    """How a metric is named in tables and plots."""
    return METRICS.get(metric, metric.replace("_", " "))


def check_metric(name: str) -> str:
    """``name`` if it is a metric a report can test, else a ConfigError with the choices."""
    from walker.errors import ConfigError, suggest
    from walker.simulation.sim import RESULT_FIELDS

    numeric = [f for f in RESULT_FIELDS if f not in ("world", "controller", "reset_policy",
                                                     "status", "seed", "path", "user", "users")]
    if name not in METRICS and name not in numeric:
        raise ConfigError(f"unknown metric {name!r}{suggest(name, {*METRICS, *numeric})}")
    return name





@dataclass(frozen=True, slots=True)
class Descriptive:
    controller: str
    n: int
    median: float
    trimmed_mean: float
    mean: float
    q1: float
    q3: float
    total: float = float("nan")
    """The sum over the paths (e.g. all the resets of a run)."""

    @property
    def iqr(self) -> float:
        return self.q3 - self.q1


@dataclass(frozen=True, slots=True)
class Excluded:
    """A trial that did not finish ok (its path is left out of every paired statistic)."""

    controller: str
    path: int
    status: str


@dataclass(frozen=True, slots=True)
class Comparison:
    """One world: descriptives per controller and metric, the robust ANOVA, all contrasts.

    Only paths that every compared controller finished ok enter (paired); ``excluded`` lists the
    trials that did not, with their status. ``descriptive[m]`` is empty when no path is left;
    ``anova[m]`` is None and ``contrasts[m]`` empty when too few are (``note`` says why).
    """

    world: str
    controllers: tuple[str, ...]
    n_paths: int
    n_failed: int
    descriptive: Mapping[str, tuple[Descriptive, ...]]
    anova: Mapping[str, stats.RMAnovaResult | None]
    contrasts: Mapping[str, tuple[stats.PairwiseComparison, ...]]
    excluded: tuple[Excluded, ...] = ()
    note: str = ""
    paths: tuple[int, ...] = ()
    """The paired paths."""
    users: int = 1
    """Users per trial of these rows (a path's value is the mean over its users)."""
    matrix: Mapping[str, np.ndarray] = field(default_factory=dict)
    """Per metric, the paired values: paths × controllers."""

    @property
    def title(self) -> str:
        """``exp2``, or ``exp2, 4 users``."""
        return self.world if self.users == 1 else f"{self.world}, {self.users} users"
    collisions: Mapping[str, float] = field(default_factory=dict)
    """Mean physical contact events per path of each controller (paired paths)."""


def _values(row, metric: str) -> float:
    if metric == "resets_per_m":
        return float(row["resets"]) / float(row["virtual_distance_m"])
    return float(row[metric])


def _describe(name: str, x: np.ndarray) -> Descriptive:
    """Descriptives of a non-empty sample (a single value is its own trimmed mean)."""
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    tmean = stats.trimmed_mean(x, 0.2) if len(x) >= 2 else float(x[0])
    return Descriptive(controller=name, n=len(x), median=float(med), trimmed_mean=tmean,
                       mean=float(np.mean(x)), q1=float(q1), q3=float(q3),
                       total=float(np.sum(x)))


def _too_few(n_ok: int, n_controllers: int, tr: float) -> str:
    """Why the robust tests cannot run on ``n_ok`` paired paths, or "" if they can."""
    if n_controllers < 2:
        return "one controller: nothing to compare"
    if n_ok == 0:
        return "no path was finished by every controller"
    h = n_ok - 2 * math.floor(tr * n_ok)
    if h < 2:
        return (f"{n_ok} paired path{'s' if n_ok != 1 else ''} leave{'s' if n_ok == 1 else ''} "
                f"{h} after trimming {tr:.0%} from each end; the robust ANOVA and the contrasts "
                "need at least 2")
    return ""


def _per_path(rows: Sequence[Mapping[str, str]],
              columns: Sequence[str] = ("resets", "virtual_distance_m", "collisions"),
              ) -> dict[tuple[str, int], dict[str, object]]:
    """One row per (controller, path): a trial of several users becomes the mean over its users
    (``status`` is the first user's that is not ok, else ``"ok"``)."""
    groups: dict[tuple[str, int], list[Mapping[str, str]]] = {}
    for r in rows:
        groups.setdefault((r["controller"], int(r["path"])), []).append(r)
    out = {}
    for key, members in groups.items():
        bad = [m["status"] for m in members if m["status"] != "ok"]
        n = int(members[0].get("users", 1))
        if not bad and len(members) < n:
            bad = [f"missing: {n - len(members)} of {n} users"]
        row: dict[str, object] = {"status": bad[0] if bad else "ok"}
        if not bad:
            for col in columns:
                row[col] = float(np.mean([float(m.get(col, "nan")) for m in members]))
        out[key] = row
    return out


def compare(rows: Sequence[Mapping[str, str]], world: str,
            controllers: Sequence[str] | None = None, *, users: int | None = None,
            metrics: Sequence[str] = (), tr: float = 0.2, alpha: float = 0.05) -> Comparison:
    """Paired comparison of the controllers on one world (paper §Results), for trials of
    ``users`` users (default: the rows' only value); a path's value is the mean over its users."""
    mine = [r for r in rows if r["world"] == world]
    counts = sorted({int(r.get("users", 1)) for r in mine})
    users = users if users is not None else (counts[0] if counts else 1)
    mine = [r for r in mine if int(r.get("users", 1)) == users]
    names = tuple(controllers or dict.fromkeys(r["controller"] for r in mine))
    tested = tuple(dict.fromkeys([*METRICS, *metrics]))
    by = _per_path(mine, ("resets", "virtual_distance_m", "collisions",
                          *(m for m in tested if m not in METRICS)))
    paths = sorted({int(r["path"]) for r in mine})
    ok = [p for p in paths if all(by.get((c, p), {}).get("status") == "ok" for c in names)]
    excluded = tuple(
        Excluded(controller=c, path=p, status=str(by[(c, p)]["status"]) if (c, p) in by
                 else "missing")
        for p in paths if p not in ok for c in names
        if by.get((c, p), {}).get("status") != "ok")
    note = _too_few(len(ok), len(names), tr)
    descriptive, anova, contrasts, matrix = {}, {}, {}, {}
    undefined = False
    for metric in tested:
        x = np.array([[_values(by[(c, p)], metric) for c in names] for p in ok]).reshape(
            len(ok), len(names))
        matrix[metric] = x
        descriptive[metric] = (tuple(_describe(c, x[:, j]) for j, c in enumerate(names))
                               if ok else ())
        a = None if note else stats.rmanova(x, tr)
        if a is not None and not all(map(math.isfinite, (a.statistic, a.df1, a.df2))):
            a = None  # e.g. no variance left after trimming: the test is undefined
            undefined = True
        anova[metric] = a
        contrasts[metric] = () if note else tuple(stats.rmmcp(x, tr, alpha, labels=names))
    if undefined and not note:
        note = ("the robust ANOVA is undefined on these paths for some metric (too little "
                "variance left after trimming)")
    collisions = {c: float(np.mean([float(by[(c, p)]["collisions"]) for p in ok]))
                  for c in names} if ok else {}
    return Comparison(world=world, controllers=names, n_paths=len(ok),
                      n_failed=len(paths) - len(ok), descriptive=descriptive, anova=anova,
                      contrasts=contrasts, excluded=excluded, note=note, collisions=collisions,
                      paths=tuple(ok), users=users, matrix=matrix)


def _json(c: Comparison) -> dict:
    return {
        "world": c.world,
        "users": c.users,
        "controllers": list(c.controllers),
        "paired_paths": c.n_paths,
        "excluded_paths": c.n_failed,
        "excluded_trials": [asdict(e) for e in c.excluded],
        "note": c.note,
        "collisions_per_path": c.collisions,
        "metrics": {
            m: {
                "descriptive": [asdict(d) | {"iqr": d.iqr} for d in c.descriptive[m]],
                "anova": None if c.anova[m] is None else asdict(c.anova[m]),
                "contrasts": [asdict(r) for r in c.contrasts[m]],
            }
            for m in c.descriptive
        },
    }


def _fmt(v: float) -> str:
    return f"{v:.4f}" if abs(v) < 1 else f"{v:.1f}"


def markdown(c: Comparison) -> str:
    """The ``report.md`` text of one world."""
    out = [f"# {c.title}: {', '.join(c.controllers)}", "",
           f"{c.n_paths} paired path{'' if c.n_paths == 1 else 's'}"
           + (f" ({c.n_failed} excluded: not finished by every controller)" if c.n_failed else "")
           + ".", ""]
    if c.note:
        out += [f"Statistics not computed: {c.note}.", ""]
    if c.excluded:
        out += ["Excluded trials (their paths are left out for every controller):", "",
                "| controller | path | status |", "|---|---|---|"]
        out += [f"| {e.controller} | {e.path} | {e.status.replace('|', '/')} |" for e in c.excluded]
        out.append("")
    if c.collisions:
        out += ["Physical contact events per path (the body overlapping a wall or obstacle, "
                "docs/model.md#contact): "
                + ", ".join(f"{k} {v:.2f}" for k, v in c.collisions.items()) + ".", ""]
    for m in c.descriptive:
        title = metric_title(m)
        if not c.descriptive[m]:
            continue
        out += [f"## {title.capitalize()}", "",
                "| controller | median | 20% trimmed mean | mean | IQR |", "|---|---|---|---|---|"]
        for d in c.descriptive[m]:
            out.append(f"| {d.controller} | {_fmt(d.median)} | {_fmt(d.trimmed_mean)} | "
                       f"{_fmt(d.mean)} | {_fmt(d.iqr)} ({_fmt(d.q1)}–{_fmt(d.q3)}) |")
        a = c.anova[m]
        out += ["", "Robust repeated-measures ANOVA on 20% trimmed means (WRS2 `rmanova`): "
                + (stats.format_anova(a) if a else f"not computed ({c.note})"), ""]
        if c.contrasts[m]:
            out += ["Post-hoc pairwise contrasts (WRS2 `rmmcp`):", "",
                    "| contrast | ψ̂ | CI | p | p_crit | significant |", "|---|---|---|---|---|---|"]
            for r in c.contrasts[m]:
                out.append(
                    f"| {r.group1} vs {r.group2} | {stats.format_sig(r.psihat)} | "
                    f"[{stats.format_sig(r.ci_lower)}, {stats.format_sig(r.ci_upper)}] | "
                    f"{stats.format_p(r.p_value)} | {r.p_crit:.4g} | "
                    f"{'yes' if r.significant else 'no'} |")
            out.append("")
    return "\n".join(out)


def boxplot(c: Comparison, path: str | Path,
            *, title: str | None = None, metric: str = "resets",
            published: Mapping[str, float | None] | None = None) -> Path:
    """Boxplot of resets per path for each controller, medians marked (paper Figs. 5–8).

    ``published`` (controller → median) adds the paper's medians as hollow diamonds.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = [list(c.matrix[metric][:, j]) for j in range(len(c.controllers))]
    fig, ax = plt.subplots(figsize=(1.4 + 1.3 * len(data), 4.2), dpi=120)
    if c.paths:
        ax.boxplot(data, tick_labels=list(c.controllers), showfliers=True, widths=0.6,
                   medianprops={"color": "#c0392b", "linewidth": 2})
    else:
        ax.text(0.5, 0.5, "no path finished by every controller", ha="center", va="center",
                transform=ax.transAxes)
    for i, d in enumerate(data, start=1):
        if d:
            med = float(np.median(d))
            ax.annotate(f"{med:g}", (i + 0.33, med), va="center", fontsize=8, color="#c0392b")
    if published:
        xs = [i for i, name in enumerate(c.controllers, start=1) if published.get(name)]
        if xs:
            ax.scatter(xs, [published[c.controllers[i - 1]] for i in xs], marker="D", s=36,
                       facecolors="none", edgecolors="#1f4e9c", linewidths=1.5, zorder=3,
                       label="paper's median")
            ax.legend(loc="upper left", fontsize=8, frameon=False)
    ax.set_ylabel(metric_title(metric))
    ax.set_title(title or f"{c.title}: {metric_title(metric)} per path (n = {c.n_paths})",
                 fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return path


def users_table(rows: Sequence[Mapping[str, str]], world: str,
                controllers: Sequence[str]) -> dict[str, dict[int, float]]:
    """Resets per user per 100 m of virtual walking, per controller and number of users (every
    trial whose users all finished ok)."""
    out: dict[str, dict[int, float]] = {}
    mine = [r for r in rows if r["world"] == world]
    for n in sorted({int(r.get("users", 1)) for r in mine}):
        per = _per_path([r for r in mine if int(r.get("users", 1)) == n])
        for c in controllers:
            ok = [v for (name, _), v in per.items() if name == c and v["status"] == "ok"]
            if ok:
                out.setdefault(c, {})[n] = 100.0 * sum(v["resets"] for v in ok) / sum(
                    v["virtual_distance_m"] for v in ok)
    return out


def _users_markdown(world: str, table: Mapping[str, Mapping[int, float]]) -> str:
    ns = sorted({n for row in table.values() for n in row})
    lines = [f"# {world}: resets per user per 100 m against the number of users", "",
             "| controller | " + " | ".join(f"{n} user{'s' if n > 1 else ''}" for n in ns) + " |",
             "|---|" + "---|" * len(ns)]
    for c, row in table.items():
        lines.append(f"| {c} | " + " | ".join(f"{row[n]:.1f}" if n in row else "–" for n in ns)
                     + " |")
    return "\n".join(lines) + "\n"


def users_plot(world: str, table: Mapping[str, Mapping[int, float]], path: str | Path) -> Path:
    """Resets per user per 100 m against the number of users, one line per controller (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.6, 4.0), dpi=120)
    for c, row in table.items():
        ns = sorted(row)
        ax.plot(ns, [row[n] for n in ns], marker="o", label=c)
    ns = sorted({n for row in table.values() for n in row})
    ax.set_xticks(ns)
    ax.set_xlabel("users in the physical room")
    ax.set_ylabel("resets per user per 100 m")
    ax.set_title(f"{world}: resets against the number of users", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return path


def sweep_tables(rows: Sequence[Mapping[str, str]], controllers: Sequence[str],
                 metric: str = "resets") -> dict[tuple[str, str], dict[str, dict[float, float]]]:
    """Medians of ``metric`` over each swept value, per controller: ``{(world, key): {controller:
    {value: median}}}`` for worlds labelled ``name[key=value]`` with a numeric value (the
    trials every user of which finished ok; users averaged per path)."""
    from walker.files.variants import parse_label

    out: dict[tuple[str, str], dict[str, dict[float, float]]] = {}
    worlds = dict.fromkeys(r["world"] for r in rows)
    for label in worlds:
        base, args = parse_label(label)
        for key, text in args.items():
            try:
                value = float(text)
            except ValueError:
                continue
            per = _per_path([r for r in rows if r["world"] == label],
                            ("resets", "virtual_distance_m", "collisions",
                             *((metric,) if metric not in METRICS else ())))
            for c in controllers:
                vals = [_values(v, metric) for (name, _), v in per.items()
                        if name == c and v["status"] == "ok"]
                if vals:
                    out.setdefault((base, key), {}).setdefault(c, {})[value] = float(
                        np.median(vals))
    return out


def sweep_plot(world: str, key: str, table: Mapping[str, Mapping[float, float]], metric: str,
               path: str | Path) -> Path:
    """The median of ``metric`` against the swept value, one line per controller (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.2), dpi=120)
    for c, row in table.items():
        xs = sorted(row)
        ax.plot(xs, [row[x] for x in xs], marker="o", label=c)
    ax.set_xlabel(key.replace("_", " "))
    ax.set_ylabel(f"median {metric_title(metric)} per path")
    ax.set_title(f"{world}: {metric_title(metric)} against {key.replace('_', ' ')}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return path


def _sweep_markdown(world: str, key: str, metric: str,
                    table: Mapping[str, Mapping[float, float]]) -> str:
    xs = sorted({x for row in table.values() for x in row})
    lines = [f"# {world}: median {metric_title(metric)} per path against {key}", "",
             f"| controller | {' | '.join(f'{x:g}' for x in xs)} |", "|---|" + "---|" * len(xs)]
    for c, row in table.items():
        lines.append(f"| {c} | " + " | ".join(f"{row[x]:g}" if x in row else "–" for x in xs)
                     + " |")
    return "\n".join(lines) + "\n"


def write_compare(rows: Sequence[Mapping[str, str]], out: str | Path,
                  controllers: Sequence[str] | None = None, *, metrics: Sequence[str] = (),
                  paper: bool = False) -> list[Comparison]:
    """``stats.json``, ``report.md`` and a boxplot per world (and number of users) in folder
    ``out``; with several numbers of users also ``users.md`` and ``users-WORLD.png``, resets per
    user per 100 m against the number of users.

    With ``paper``, the boxplots also mark the paper's published medians (:data:`PAPER`).
    """
    out = Path(out)
    worlds = list(dict.fromkeys(r["world"] for r in rows))
    names = list(controllers or dict.fromkeys(r["controller"] for r in rows))
    comps = [compare(rows, w, names, users=n, metrics=metrics) for w in worlds
             for n in sorted({int(r.get("users", 1)) for r in rows if r["world"] == w})]
    (out / "stats.json").write_text(json.dumps(
        [_json(c) for c in comps] if len(comps) > 1 else _json(comps[0]), indent=2) + "\n")
    text = "\n\n".join(markdown(c) for c in comps) + "\n"
    sweeps = {w: users_table(rows, w, names) for w in worlds
              if len({int(r.get("users", 1)) for r in rows if r["world"] == w}) > 1}
    if sweeps:
        text = "\n".join(_users_markdown(w, t) for w, t in sweeps.items()) + "\n" + text
        (out / "users.md").write_text("\n".join(_users_markdown(w, t) for w, t in sweeps.items()))
        for w, t in sweeps.items():
            users_plot(w, t, out / f"users-{w}.png")
    sweep_text = []
    for metric in dict.fromkeys([*METRICS, *metrics]):
        for (w, key), table in sweep_tables(rows, names, metric).items():
            sweep_text.append(_sweep_markdown(w, key, metric, table))
            sweep_plot(w, key, table, metric, out / f"sweep-{w}-{key}-{metric}.png")
    if sweep_text:
        (out / "sweep.md").write_text("\n".join(sweep_text))
        text = "\n".join(sweep_text) + "\n" + text
    (out / "report.md").write_text(text)
    for c in comps:
        stem = c.world if c.users == 1 else f"{c.world}-{c.users}users"
        name = "boxplot.png" if len(comps) == 1 else f"boxplot-{stem}.png"
        published = PAPER.get(c.world, {}).get("medians") if paper and c.users == 1 else None
        boxplot(c, out / name, published=published)
        for m in metrics:
            if m not in METRICS:
                boxplot(c, out / name.replace("boxplot", f"boxplot-{m}"), metric=m)
    return comps


# --- the paper's tables --------------------------------------------------------------------------
PAPER = {
    "exp1": {"medians": {"vispoly": 121, "arc": 153, "apf": 188.5, "s2c": 217.5},
             "anova": "F(1.88, 111.03) = 46.92, p < .0001",
             "contrasts": {"arc": (-32.7, "[28.9, 36.5]"), "apf": (-76.4, "[-101, -51.7]"),
                           "s2c": (-114, "[-143, -85.1]")}},
    "exp2": {"medians": {"vispoly": 87, "arc": 95, "apf": None, "s2c": None},
             "anova": "F(1.66, 97.65) = 1266.94, p < .0001",
             "contrasts": {"arc": (-5.68, "[-2.73, -8.64]"), "apf": (-105, "[-117, -92.1]"),
                           "s2c": (-342, "[-362, -321]")}},
    "exp3": {"medians": {"vispoly": 147.15, "arc": 173, "apf": 180, "s2c": 197},
             "anova": "F(1.84, 108.75) = 29.90, p < .0001",
             "contrasts": {"arc": (-24.8, "[-20.6, -29.0]"), "apf": (-49.6, "[-71.1, -28.0]"),
                           "s2c": (-56.9, "[-71.7, -42.1]")}},
    "exp4": {"medians": {"vispoly": 31, "arc": 37, "apf": 90, "s2c": 213.5},
             "anova": "F(2.04, 120.24) = 319.03, p < .0001",
             "contrasts": {"arc": (-5.68, "[-3.70, -7.67]"), "apf": (-64.3, "[-82.7, -45.9]"),
                           "s2c": (-183, "[-203, -162]")}},
}
"""Published values (paper §Results, Table 1; Exp 2 APF/S2C medians only 'upwards of 150')."""


def paper_tables(comps: Sequence[Comparison]) -> str:
    """Table 1 (Vis-Poly vs each baseline: ψ̂, CI, p) and the medians, next to the paper's."""
    head = ["| experiment | contrast | ψ̂ (walker) | CI (walker) | p (walker) | ψ̂ (paper) | "
            "CI (paper) |", "|---|---|---|---|---|---|---|"]
    lines = ["## Table 1: Vis-Poly vs the other controllers (resets per path)", "", *head]
    med = ["## Median resets per path", "", "| experiment | controller | walker | paper |",
           "|---|---|---|---|"]
    anova = ["## Robust ANOVA", "", "| experiment | walker | paper |", "|---|---|---|"]
    for c in comps:
        paper = PAPER.get(c.world, {})
        rows = {(r.group1, r.group2): r for r in c.contrasts["resets"]}
        for other in ("arc", "apf", "s2c"):
            r = rows.get(("vispoly", other))
            if r is None:
                continue
            p_psi, p_ci = paper.get("contrasts", {}).get(other, ("–", "–"))
            lines.append(
                f"| {c.world} | Vis-Poly vs {other.upper()} | {stats.format_sig(r.psihat)} | "
                f"[{stats.format_sig(r.ci_lower)}, {stats.format_sig(r.ci_upper)}] | "
                f"{stats.format_p(r.p_value)} | {p_psi} | {p_ci} |")
        for d in c.descriptive["resets"]:
            pub = paper.get("medians", {}).get(d.controller, "–")
            med.append(f"| {c.world} | {d.controller} | {d.median:g} | "
                       f"{'> 150' if pub is None else pub} |")
        a = c.anova["resets"]
        anova.append(f"| {c.world} | {stats.format_anova(a) if a else '–'} | "
                     f"{paper.get('anova', '–')} |")
    return "\n".join([*lines, "", *med, "", *anova, ""])


def rescue_table(rows: Sequence[Mapping[str, str]]) -> str:
    """How many resets walker's rescue rules decided (docs/model.md#rescues), per world and
    controller, over the trials that finished ok: all resets, then those whose direction the
    reset escape replaced and those a policy's rescue rule chose (MR2C's stall guard), each with
    its share, and the pauses cut short."""
    groups: dict[tuple[str, str], list[int]] = {}
    for r in rows:
        if r["status"] != "ok":
            continue
        g = groups.setdefault((r["world"], r["controller"]), [0, 0, 0, 0, 0])
        g[0] += 1
        g[1] += int(r["resets"])
        g[2] += int(r["escaped_resets"])
        g[3] += int(r.get("guarded_resets", 0))
        g[4] += int(r.get("pause_releases", 0))
    out = ["## Resets decided by walker's rescues", "",
           "Rules that are in neither the paper nor the authors' code (docs/model.md#rescues): the "
           "reset escape (`escaped_resets`), MR2C's stall guard (`guarded_resets`), the bounded "
           "pause (`pause_releases`).", "",
           "| world | controller | trials | resets | escaped | guarded | pauses cut short |",
           "|---|---|---|---|---|---|---|"]

    def share(n: int, total: int) -> str:
        return f"{n} ({100 * n / total:.2f} %)" if total and n else f"{n}"

    for (world, controller), (n, resets, esc, grd, rel) in sorted(groups.items()):
        out.append(f"| {world} | {controller} | {n} | {resets} | {share(esc, resets)} | "
                   f"{share(grd, resets)} | {rel} |")
    return "\n".join(out) + "\n"
