"""Build the reproduction report from a results folder: figures, tables, claims and verdicts.

``seqq report DIR`` reads only what ``seqq reproduce`` (or a sweep run elsewhere) wrote into
``DIR``; every number and figure is computed here from that data, none is typed by hand. It
writes ``DIR/figures/*.png``, ``DIR/tables/*.csv``, ``DIR/data/*.parquet`` (the raw per-step
and per-trial data of each sweep), ``DIR/report.md`` and ``DIR/report.html``.

How time is counted: a *step* is one activation of every robot; *execution time* is the number
of steps of a trial, from placement until every prey is surrounded. A trial that hits the step
limit is censored: it counts at the limit, so means over such trials are lower bounds, and the
completion rate is reported beside them.
"""

from __future__ import annotations

import html
import json
import math
import multiprocessing
import re
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seqq.experiments.batch import load_results
from seqq.experiments.stats import bootstrap_median_ratio, mann_whitney, mean_band, summarize

__all__ = ["arena_of", "build_report", "draw_figure3", "trial_curves"]

ALPHA = 0.05
#: Figure 5's claim: the share of replicates whose rule converged to the paper's actions.
MOST, HALF = 0.8, 0.5
LABELS = {
    "improved": "improved (sequential, K, WSS)",
    "conventional": "conventional (independent)",
    "shared_table": "shared table (Tan 1993)",
    "shared_kb": "shared table + K",
    "shared_kb_wss": "team table + K + WSS",
}
COLORS = {
    "improved": "tab:red",
    "conventional": "tab:blue",
    "shared_table": "tab:cyan",
    "shared_kb": "tab:orange",
    "shared_kb_wss": "tab:purple",
}


@dataclass
class Sweep:
    """One sweep folder read back, with per-replicate metrics."""

    name: str
    steps: pd.DataFrame
    trials: pd.DataFrame
    runs: pd.DataFrame
    definition: dict[str, Any]
    versions: dict[str, str]
    per_run: pd.DataFrame
    _steps_by: dict[str, pd.DataFrame] | None = field(default=None, repr=False)

    def values(self, name: str, default: Any) -> list[Any]:
        """The values the sweep gave parameter ``name`` (a list, even for a fixed one)."""
        values = self.definition["parameters"].get(name, default)
        return values if isinstance(values, list) else [values]

    def value(self, name: str, default: Any) -> Any:
        """The single value of a fixed parameter."""
        return self.values(name, default)[0]

    @property
    def max_trial_steps(self) -> int:
        """The step limit of a trial in this sweep."""
        return int(self.value("max_trial_steps", 500))

    def algorithms(self) -> list[str]:
        """The algorithms of the sweep, in the order of its definition."""
        return self.values("algorithm", "improved")

    def steps_of(self, algorithm: str) -> pd.DataFrame:
        """The per-step rows of ``algorithm`` (split once: the table has a row per step)."""
        if self._steps_by is None:
            self._steps_by = dict(tuple(self.steps.groupby("algorithm", sort=False)))
        return self._steps_by.get(algorithm, self.steps.iloc[:0])


def _read_sweep(folder: Path) -> Sweep:
    res = load_results(folder)
    trials = res.trials
    group = trials.groupby("run_id")
    columns = {
        "algorithm": group["algorithm"].first(),
        "replicate": group["replicate"].first(),
        "seed": group["seed"].first(),
        "trials": group["trial"].count(),
        "exec_mean": group["steps"].mean(),
        "exec_median": group["steps"].median(),
        "completion": group["completed"].mean(),
    }
    if "surrounded" in trials.columns:  # the pursuit model's
        columns["surrounded_mean"] = group["surrounded"].mean()
    per_run = pd.DataFrame(columns).reset_index()
    if {"Trial", "Searching"} <= set(res.steps.columns):  # every toolkit model's too
        first = res.steps[res.steps["Trial"] == 1].groupby("run_id")["Searching"].mean()
        per_run["searching_trial1"] = per_run["run_id"].map(first)
        per_run["searching_run"] = per_run["run_id"].map(
            res.steps.groupby("run_id")["Searching"].mean()
        )
    definition = res.sweep.get("definition", {})
    return Sweep(
        folder.name,
        res.steps,
        trials,
        res.runs,
        definition,
        res.sweep.get("versions", {}),
        per_run,
    )


# -- figures -------------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return f"figures/{path.name}"


def _matrix(frame: pd.DataFrame, index: str, column: str, value: str) -> np.ndarray:
    table = frame.pivot_table(index=index, columns=column, values=value, aggfunc="mean")
    return table.to_numpy(dtype=float), table.columns.to_numpy()


def figure3(out: Path, traj: pd.DataFrame, arena: tuple[float, float]) -> list[str]:
    """Trajectories in the first trials (a, b) and a final surrounding state (c)."""
    plt = _plt()
    algorithms = traj["algorithm"].unique().tolist()
    fig, axes = plt.subplots(1, len(algorithms), figsize=(5.2 * len(algorithms), 5.2))
    axes = np.atleast_1d(axes)
    for ax, algorithm in zip(axes, algorithms, strict=True):
        t = traj[traj["algorithm"] == algorithm]
        # one path per kind of robot, a NaN between two (trial, robot) paths: drawn in one go,
        # and overlaps do not pile up into a solid colour
        for kind, color, alpha in (("predator", "red", 0.35), ("prey", "black", 0.6)):
            rows = t[t["kind"] == kind]
            keys = rows["trial"].to_numpy() * (int(rows["robot"].max()) + 1 if len(rows) else 1)
            keys = keys + rows["robot"].to_numpy()
            order = np.argsort(keys, kind="stable")
            xy = rows[["x", "y"]].to_numpy()[order]
            cuts = np.flatnonzero(np.diff(keys[order])) + 1
            xy = np.insert(xy, cuts, np.nan, axis=0)
            ax.plot(xy[:, 0], xy[:, 1], "-", linewidth=0.5, color=color, alpha=alpha,
                    rasterized=True)  # fmt: skip
        ends = t[t["step"] == t.groupby("trial")["step"].transform("max")]
        pred, prey = ends[ends["kind"] == "predator"], ends[ends["kind"] == "prey"]
        ax.plot(pred["x"], pred["y"], "*", color="red", markersize=5, label="predator")
        ax.plot(prey["x"], prey["y"], ".", color="black", markersize=7, label="prey")
        n = t["trial"].max()
        ax.set_title(f"{LABELS.get(algorithm, algorithm)}: first {n} trials")
        ax.set_xlim(0, arena[0])
        ax.set_ylim(0, arena[1])
        ax.set_aspect("equal")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle("Figure 3: paths in the first trials; markers at the end of each trial")
    paths = [_save(fig, out / "figures" / "fig3_trajectories.png")]

    snap = _final_snapshot(traj)
    if snap is not None:
        algorithm, s = snap
        fig, ax = plt.subplots(figsize=(5.2, 5.2))
        pred, prey = s[s["kind"] == "predator"], s[s["kind"] == "prey"]
        for x, y in zip(pred["x"], pred["y"], strict=True):
            ax.add_patch(plt.Circle((x, y), 1.0, fill=False, color="red", alpha=0.12))
        ax.plot(pred["x"], pred["y"], "*", color="red", markersize=10, label="predator")
        ax.plot(prey["x"], prey["y"], "o", color="black", markersize=6, label="prey")
        caught = prey[prey["surrounded"]]
        ax.plot(caught["x"], caught["y"], "o", mfc="none", mec="black", markersize=16,
                label="surrounded")  # fmt: skip
        trial, step = int(s["trial"].iloc[0]), int(s["step"].iloc[0])
        ax.set_title(
            f"final state, {LABELS.get(algorithm, algorithm)}, trial {trial}, step {step}"
        )
        ax.set_xlim(0, arena[0])
        ax.set_ylim(0, arena[1])
        ax.set_aspect("equal")
        ax.legend(loc="upper right", fontsize=8)
        paths.append(_save(fig, out / "figures" / "fig3c_final_state.png"))
    return paths


def _final_snapshot(traj: pd.DataFrame) -> tuple[str, pd.DataFrame] | None:
    """The last step of the first trial in which every prey ended surrounded (improved first)."""
    for algorithm in ["improved", *sorted(set(traj["algorithm"].unique()) - {"improved"})]:
        t = traj[traj["algorithm"] == algorithm]
        for _, rows in t.groupby("trial"):
            last = rows[rows["step"] == rows["step"].max()]
            prey = last[last["kind"] == "prey"]
            if len(prey) and prey["surrounded"].all():
                return algorithm, last
    return None


def figure4(out: Path, sweep: Sweep, suffix: str) -> str:
    """Searching predators: (a) by step in trial 1, (b) mean per step in each trial."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    n_predators = int(sweep.value("n_predators", 20))
    for algorithm in sweep.algorithms():
        rows = sweep.steps_of(algorithm)
        color = COLORS.get(algorithm)
        first = rows[rows["Trial"] == 1]
        for column, style in (("Searching", "-"), ("S0", ":")):
            m, x = _matrix(first, "run_id", "TrialStep", column)
            mean, low, high = mean_band(m, clip=(0, n_predators))
            label = f"{algorithm}: {column}"
            a.plot(x, mean, style, color=color, label=label)
            if column == "Searching":
                a.fill_between(x, low, high, color=color, alpha=0.2)
            m, x = _matrix(rows, "run_id", "Trial", column)
            mean, low, high = mean_band(m, clip=(0, n_predators))
            b.plot(x, mean, style, color=color, label=label, marker="o" if len(x) < 15 else None)
            if column == "Searching":
                b.fill_between(x, low, high, color=color, alpha=0.2)
    a.set_xlabel("step within trial 1")
    a.set_ylabel("predators")
    a.set_title("(a) searching predators in the first trial")
    b.set_xlabel("trial")
    b.set_title("(b) mean per step in each trial")
    for ax in (a, b):
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Figure 4 ({sweep.name}): mean over replicates, 95% band")
    return _save(fig, out / "figures" / f"fig4_searching{suffix}.png")


def figure5(out: Path, sweep: Sweep) -> str:
    """Predators seeing a prey in sector 1 (4), and the weight its rule converges to.

    The weight is the larger of actions 1 and 8 (4 and 5), drawn with the ceiling that
    epsilon allows.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4))
    panels = [
        ("Sector1", ("W1_a1", "W1_a8"), 1, "1 or 8"),
        ("Sector4", ("W4_a4", "W4_a5"), 4, "4 or 5"),
    ]
    # each run's last row of each trial, once per algorithm
    by_algorithm = {}
    for algorithm in sweep.algorithms():
        rows = sweep.steps_of(algorithm)
        needed = ["run_id", "Trial", "step", *panels[0][1], *panels[1][1]]
        ends = rows[needed].sort_values("step", kind="stable")
        ends = ends.groupby(["run_id", "Trial"]).tail(1)
        by_algorithm[algorithm] = rows, ends
    for ax, (count, pair, sector, actions) in zip(axes, panels, strict=True):
        twin = ax.twinx()
        for algorithm, (rows, ends) in by_algorithm.items():
            color = COLORS.get(algorithm)
            m, x = _matrix(rows, "run_id", "Trial", count)
            ax.plot(x, np.nanmean(m, axis=0), ":", color=color, label=f"{algorithm}: predators")
            last = ends.assign(converged=ends[list(pair)].max(axis=1))
            m, x = _matrix(last, "run_id", "Trial", "converged")
            mean, low, high = mean_band(m, clip=(0.0, 1.0))
            twin.plot(x, mean, "-", color=color, linewidth=2, label=f"{algorithm}: weight")
            twin.fill_between(x, low, high, color=color, alpha=0.15)
        eps = sweep.steps.groupby("Trial")["Epsilon"].median()
        twin.plot(eps.index, 1 - eps + eps / 8, "--", color="grey", label="ceiling 1 - e + e/N")
        ax.set_xlabel("trial")
        ax.set_ylabel(f"predators seeing a prey in sector {sector}")
        twin.set_ylabel(f"weight of action {actions}")
        twin.set_ylim(0, 1.02)
        ax.set_title(f"rule 'a prey in sector {sector} only'")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = twin.get_legend_handles_labels()
        twin.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower right")
    fig.suptitle(
        f"Figure 5 ({sweep.name}): mean over replicates; the weight is the larger of the "
        "two actions at the end of each trial"
    )
    fig.tight_layout()
    return _save(fig, out / "figures" / "fig5_weights.png")


def figure6(out: Path, sweep: Sweep, suffix: str) -> list[str]:
    """Execution times per replicate (box + strip) and the learning curve over trials."""
    plt = _plt()
    rng = np.random.default_rng(0)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    algorithms = sweep.algorithms()
    data = [sweep.per_run.loc[sweep.per_run["algorithm"] == a, "exec_mean"] for a in algorithms]
    ax.boxplot(data, showfliers=False)
    ax.set_xticks(range(1, len(algorithms) + 1), [LABELS.get(a, a) for a in algorithms])
    for k, (values, algorithm) in enumerate(zip(data, algorithms, strict=True), start=1):
        jitter = rng.uniform(-0.12, 0.12, len(values))
        ax.plot(k + jitter, values, "o", color=COLORS.get(algorithm), alpha=0.6, markersize=4)
    ax.set_ylabel("mean execution time per trial (steps)")
    ax.set_title(f"Figure 6 ({sweep.name}): {len(data[0])} replicates")
    ax.grid(alpha=0.3, axis="y")
    paths = [_save(fig, out / "figures" / f"fig6_execution{suffix}.png")]

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    trial_curves(
        sweep,
        [
            (a, "steps", (0, sweep.max_trial_steps)),
            (b, "surrounded", (0, sweep.value("n_preys", 4))),
        ],
    )
    a.axhline(sweep.max_trial_steps, color="grey", linestyle=":", label="step limit (censored)")
    a.set_ylabel("execution time (steps)")
    a.set_title("(a) learning curve")
    b.set_ylabel("preys surrounded at the end of the trial")
    b.set_title("(b) capture progress")
    for ax in (a, b):
        ax.set_xlabel("trial")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    paths.append(_save(fig, out / "figures" / f"fig6_learning{suffix}.png"))
    return paths


def figure_ablation(
    out: Path, sweep: Sweep, name: str = "fig_ablation.png", title: str = "Ablation"
) -> str:
    """Execution time of each ablation step (or of each algorithm of a sweep)."""
    plt = _plt()
    rng = np.random.default_rng(1)
    algorithms = sweep.algorithms()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    data = [sweep.per_run.loc[sweep.per_run["algorithm"] == a, "exec_mean"] for a in algorithms]
    ax.boxplot(data, showfliers=False)
    ax.set_xticks(range(1, len(algorithms) + 1), [LABELS.get(a, a) for a in algorithms],
                  rotation=12, fontsize=8)  # fmt: skip
    for k, (values, algorithm) in enumerate(zip(data, algorithms, strict=True), start=1):
        ax.plot(k + rng.uniform(-0.12, 0.12, len(values)), values, "o",
                color=COLORS.get(algorithm), alpha=0.6, markersize=4)  # fmt: skip
    ax.set_ylabel("mean execution time per trial (steps)")
    ax.set_title(f"{title}: {len(data[0])} replicates per variant")
    ax.grid(alpha=0.3, axis="y")
    return _save(fig, out / "figures" / name)


# -- statistics and claims -----------------------------------------------------------------
def execution_table(sweep: Sweep, baseline: str = "conventional") -> pd.DataFrame:
    """Per algorithm: execution time summary, completion, ratio to the baseline, U test."""
    rows = []
    base = sweep.per_run.loc[sweep.per_run["algorithm"] == baseline, "exec_mean"].to_numpy()
    for algorithm in sweep.algorithms():
        runs = sweep.per_run[sweep.per_run["algorithm"] == algorithm]
        values = runs["exec_mean"].to_numpy()
        s = summarize(values)
        ratio, low, high = bootstrap_median_ratio(values, base)
        u, p = mann_whitney(values, base) if algorithm != baseline else (math.nan, math.nan)
        rows.append(
            {
                "sweep": sweep.name,
                "algorithm": algorithm,
                "replicates": s.n,
                "median": s.median,
                "q1": s.q1,
                "q3": s.q3,
                "iqr": s.iqr,
                "mean": s.mean,
                "completion": runs["completion"].mean(),
                f"ratio_to_{baseline}": ratio,
                "ratio_low": low,
                "ratio_high": high,
                "mwu_U": u,
                "mwu_p": p,
            }
        )
    return pd.DataFrame(rows)


def _verdict(better: bool, significant: bool) -> str:
    if better and significant:
        return "reproduced"
    if better:
        return "partly"
    return "not reproduced"


def claims(paper: Sweep, hull: Sweep | None) -> pd.DataFrame:
    """The paper's claims next to what this run measured, with a verdict each."""
    rows = []
    for sweep, rule in ((paper, "disc"), (hull, "hull")):
        if sweep is None:
            continue
        pr = sweep.per_run
        imp = pr[pr["algorithm"] == "improved"]
        con = pr[pr["algorithm"] == "conventional"]
        a, b = imp["searching_trial1"].to_numpy(), con["searching_trial1"].to_numpy()
        _, p = mann_whitney(a, b)
        rows.append(
            {
                "claim": "improved lowers the number of searching predators faster (Fig. 4)",
                "surround": rule,
                "measured": f"mean searching predators per step in trial 1: improved "
                f"{np.median(a):.2f}, conventional {np.median(b):.2f} (medians over replicates); "
                f"Mann-Whitney p = {p:.2g}",
                "verdict": _verdict(np.median(a) < np.median(b), p < ALPHA),
            }
        )
        table = execution_table(sweep)
        t = table.set_index("algorithm").loc["improved"]
        rows.append(
            {
                "claim": "improved needs less execution time than conventional (Fig. 6)",
                "surround": rule,
                "measured": f"median of per-replicate mean steps per trial: improved "
                f"{t['median']:.1f}, conventional "
                f"{table.set_index('algorithm').loc['conventional', 'median']:.1f}; ratio "
                f"{t['ratio_to_conventional']:.2f} (95% CI {t['ratio_low']:.2f}-"
                f"{t['ratio_high']:.2f}); p = {t['mwu_p']:.2g}; completion "
                f"{t['completion']:.0%} vs "
                f"{table.set_index('algorithm').loc['conventional', 'completion']:.0%}",
                "verdict": _verdict(t["ratio_high"] < 1.0 or t["ratio_to_conventional"] < 1.0,
                                    t["ratio_high"] < 1.0 and t["mwu_p"] < ALPHA),
            }
        )  # fmt: skip
    rows.append(_weights_claim(paper))
    return pd.DataFrame(rows)


def _weights_claim(sweep: Sweep) -> dict[str, str]:
    """Figure 5: does the weight of action 1 or 8 (4 or 5) of the improved rules converge?"""
    rows = sweep.steps_of("improved")
    final = rows.sort_values("step").groupby("run_id").tail(1)
    eps = float(final["Epsilon"].median())
    top = 1.0 - eps + eps / 8.0
    w1 = final[["W1_a1", "W1_a8"]].max(axis=1)
    w4 = final[["W4_a4", "W4_a5"]].max(axis=1)
    ok1 = float((w1 >= 0.9 * top).mean())
    ok4 = float((w4 >= 0.9 * top).mean())
    if min(ok1, ok4) >= MOST:
        verdict = "reproduced"
    elif max(ok1, ok4) >= HALF:
        verdict = "partly"
    else:
        verdict = "not reproduced"
    return {
        "claim": "the state-action weights converge, to action 1 or 8 for a prey in sector 1 and "
        "to 4 or 5 for sector 4 (Fig. 5)",
        "surround": "disc",
        "measured": f"final epsilon {eps:.3f}, so a converged weight is {top:.3f}; replicates "
        f"whose rule converged to action 1 or 8: {ok1:.0%}, to action 4 or 5: {ok4:.0%} "
        f"(reproduced needs {MOST:.0%} of replicates for both, partly {HALF:.0%} for one)",
        "verdict": verdict,
    }


# -- the report ----------------------------------------------------------------------------
def trial_curves(sweep: Sweep, panels: list[tuple[Any, str, tuple[float, float]]]) -> None:
    """Per algorithm, the mean of a trials-table column per trial with its 95% band.

    Args:
        sweep: The sweep.
        panels: ``(axes, column, (low, high))``: where to draw which column, and the range
            its band is cut to.
    """
    for algorithm in sweep.algorithms():
        rows = sweep.trials[sweep.trials["algorithm"] == algorithm]
        color = COLORS.get(algorithm)
        for ax, column, clip in panels:
            values = rows.assign(**{column: rows[column].astype(float)})
            m, x = _matrix(values, "run_id", "trial", column)
            mean, low, high = mean_band(m, clip=clip)
            ax.plot(x, mean, color=color, label=LABELS.get(algorithm, algorithm))
            ax.fill_between(x, low, high, color=color, alpha=0.2)


def _md_table(frame: pd.DataFrame, floatfmt: str = "{:.3g}") -> str:
    def cell(v: Any) -> str:
        if isinstance(v, float):
            return "" if math.isnan(v) else floatfmt.format(v)
        return str(v).replace("|", "/")

    head = "| " + " | ".join(frame.columns) + " |"
    rule = "|" + "---|" * len(frame.columns)
    body = [
        "| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)
    ]
    return "\n".join([head, rule, *body])


def draw_figure3(out: str | Path, arena: tuple[float, float]) -> list[str]:
    """Figure 3 from ``out/trajectories.parquet`` into ``out/figures``; the paths it drew.

    ``arena``: the width and height of the paper sweep's arena.
    """
    out = Path(out)
    return figure3(out, pd.read_parquet(out / "trajectories.parquet"), arena)


def build_report(
    out: str | Path, *, side_process: bool = False, figure3: list[str] | None = None
) -> Path:
    """Write figures, tables, data and ``report.md``/``report.html`` for the folder ``out``.

    Args:
        out: The results folder.
        side_process: Draw Figure 3 (the trajectories, the largest figure) in a second
            process while this one does the rest: the same files, sooner on two cores. It
            starts a process the way :mod:`multiprocessing` does, so a script that asks for it
            needs the ``if __name__ == "__main__":`` guard (``seqq report`` uses it).
        figure3: What :func:`draw_figure3` returned, when Figure 3 was drawn already
            (``seqq reproduce`` draws it while its sweeps run).

    Returns:
        The path of ``report.md``.

    Raises:
        FileNotFoundError: When ``out`` holds no ``sweeps/paper`` results.
    """
    out = Path(out)
    if not (out / "sweeps" / "paper" / "sweep.json").is_file():
        raise FileNotFoundError(f"no paper sweep in {out}: expected {out}/sweeps/paper")
    with ExitStack() as stack:
        figure3_job = None
        if figure3 is None and side_process and (out / "trajectories.parquet").is_file():
            side = stack.enter_context(
                ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
            )
            figure3_job = side.submit(draw_figure3, out, _arena_of(out))
        return _build_report(out, figure3_job, figure3)


def _arena_of(out: Path) -> tuple[float, float]:
    """The paper sweep's arena, from its definition (without reading its data)."""
    definition = json.loads((out / "sweeps" / "paper" / "sweep.json").read_text())
    return arena_of(definition.get("definition", {}).get("parameters", {}))


def arena_of(parameters: dict[str, Any]) -> tuple[float, float]:
    """The arena's ``(width, height)`` of a sweep's parameters (the first value if swept)."""

    def first(name: str) -> float:
        value = parameters.get(name, 10.0)
        return float(value[0] if isinstance(value, list) else value)

    return first("width"), first("height")


def _build_report(out: Path, figure3_job: Future | None, figure3: list[str] | None) -> Path:
    sweeps = {
        name: _read_sweep(out / "sweeps" / name)
        for name in ("paper", "paper_hull", "ablation")
        if (out / "sweeps" / name / "sweep.json").is_file()
    }
    paper = sweeps["paper"]
    hull = sweeps.get("paper_hull")
    meta_path = out / "reproduce.json"
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
    (out / "tables").mkdir(exist_ok=True)
    (out / "data").mkdir(exist_ok=True)
    with ThreadPoolExecutor(1) as writer:
        # the data files are written while the figures are drawn (pyarrow encodes and
        # compresses without holding the GIL)
        saved = [writer.submit(_save_data, out, name, s) for name, s in sweeps.items()]
        figs = _figures(out, sweeps, figure3_job, figure3)
        execution = pd.concat([execution_table(s) for s in (paper, hull) if s is not None])
        execution.to_csv(out / "tables" / "execution.csv", index=False)
        claim_table = claims(paper, hull)
        claim_table.to_csv(out / "tables" / "claims.csv", index=False)
        ablation = sweeps.get("ablation")
        if ablation is not None:
            execution_table(ablation).to_csv(out / "tables" / "ablation.csv", index=False)
        for job in saved:
            job.result()
    text = _markdown(out, sweeps, meta, figs, execution, claim_table)
    (out / "report.md").write_text(text)
    (out / "report.html").write_text(_html(text))
    return out / "report.md"


def _save_data(out: Path, name: str, sweep: Sweep) -> None:
    sweep.steps.to_parquet(out / "data" / f"steps_{name}.parquet", index=False)
    sweep.trials.to_parquet(out / "data" / f"trials_{name}.parquet", index=False)
    sweep.per_run.to_csv(out / "tables" / f"replicates_{name}.csv", index=False)


def _figures(
    out: Path,
    sweeps: dict[str, Sweep],
    figure3_job: Future | None,
    figure3: list[str] | None,
) -> dict[str, list[str]]:
    """Draw the report's figures; their paths by figure."""
    paper = sweeps["paper"]
    hull = sweeps.get("paper_hull")
    figs: dict[str, list[str]] = {}
    if figure3 is not None:
        figs["3"] = figure3
    elif figure3_job is None and (out / "trajectories.parquet").is_file():
        figs["3"] = draw_figure3(out, _arena_of(out))
    figs["4"] = [figure4(out, paper, "")]
    figs["5"] = [figure5(out, paper)]
    figs["6"] = figure6(out, paper, "")
    if hull is not None:
        figs["4"].append(figure4(out, hull, "_hull"))
        figs["6"] += figure6(out, hull, "_hull")
    ablation = sweeps.get("ablation")
    if ablation is not None:
        figs["ablation"] = [figure_ablation(out, ablation)]
    if figure3_job is not None:
        figs = {"3": figure3_job.result(), **figs}
    return figs


#: What the optional sweeps add, for the report's note when they were not run.
_MISSING = {
    "paper_hull": "run under the convex-hull surround rule",
    "ablation": "ablation",
}


def _markdown(
    out: Path,
    sweeps: dict[str, Sweep],
    meta: dict[str, Any],
    figs: dict[str, list[str]],
    execution: pd.DataFrame,
    claim_table: pd.DataFrame,
) -> str:
    paper = sweeps["paper"]
    d = paper.definition
    reps = int(paper.per_run.groupby("algorithm").size().min())
    lines = [
        "# Reproduction of Song et al. (2014)",
        "",
        "Every number and figure below is computed from the data in this folder by `seqq report`.",
    ]
    if meta.get("quick"):
        lines += [
            "",
            f"**Quick mode**: {reps} replicates of {paper.value('n_trials', '?')} short "
            "trials. This checks the pipeline; it is far too small for the verdicts to mean "
            "anything.",
        ]
    lines += ["", "## The paper's claims", "", _md_table(claim_table), ""]
    lines += [
        "## Settings",
        "",
        f"- Sweeps: {', '.join(sweeps)}; {reps} replicates per algorithm in `paper`.",
        f"- Seeds: derived from base seed {d.get('base_seed')} ({d.get('seed_mode')} mode: "
        "replicate r of every algorithm shares one seed, so the comparison is paired); every "
        "run's seed is in `tables/replicates_*.csv`.",
        f"- Wall time: {meta.get('wall_seconds', float('nan')):.0f} s "
        f"({meta.get('executor', 'unknown executor')}); per stage: "
        + ", ".join(f"{k} {v:.0f} s" for k, v in meta.get("stage_seconds", {}).items())
        + "".join(
            f"; {k} {v:.0f} s alongside them" for k, v in meta.get("side_seconds", {}).items()
        ),
        "- Epsilon starts at 0.5 and is multiplied by `epsilon_decay` after every trial, with "
        "a floor of `epsilon_min`.",
        "- Time is counted in steps: one step activates every robot once. A trial's execution "
        "time is its number of steps until every prey is surrounded. A trial that reaches "
        f"the limit of {paper.max_trial_steps} steps is censored: it counts at the limit, so "
        "mean execution times are lower bounds, and completion rates are reported beside them.",
        "",
        "Parameters of the `paper` sweep:",
        "",
        _md_table(
            pd.DataFrame(
                [(k, ", ".join(map(str, paper.values(k, None)))) for k in d["parameters"]],
                columns=["parameter", "value"],
            )
        ),
        "",
        "Package versions: " + ", ".join(f"{k} {v}" for k, v in sorted(paper.versions.items())),
        "",
    ]
    captions = {
        "3": "Figure 3. Positions of every robot after every step of the first trials "
        "(predators red asterisks, preys black dots), one seed per algorithm, and a final "
        "surrounding state.",
        "4": "Figure 4. Searching predators (no prey sensed and no target in K; dotted: no prey "
        "sensed, S0). (a) By step within the first trial, mean over the replicates still in "
        "their first trial. (b) Mean per step in each trial.",
        "5": "Figure 5. Predators that sense a prey in sector 1 (resp. 4), and the weight of the "
        "action the rule for a prey in that sector only converges to: the larger of actions 1 "
        "and 8 (resp. 4 and 5), at the end of each trial. Epsilon-greedy weights cannot exceed "
        "the dashed ceiling.",
        "6": "Figure 6. Mean execution time per trial of each replicate (box and strip), the "
        "learning curve over trials, and the preys surrounded at the end of each trial.",
        "ablation": "Ablation. Each step adds one component, from independent learners to the "
        "full sequential method.",
    }
    for key in ("3", "4", "5", "6", "ablation"):
        if key not in figs:
            continue
        title = "Ablation" if key == "ablation" else f"Figure {key}"
        lines += [f"## {title}", "", captions[key], ""]
        lines += [f"![{title}]({p})" for p in figs[key]]
        lines += [""]
        if key == "6":
            lines += ["Execution time per replicate:", "", _md_table(execution), ""]
        if key == "ablation":
            ab = pd.read_csv(out / "tables" / "ablation.csv")
            lines += [_md_table(ab.drop(columns=["sweep"])), ""]
    missing = [name for name in ("paper_hull", "ablation") if name not in sweeps]
    if missing:
        lines += [
            "## Not run here",
            "",
            f"This folder has no {' and no '.join(_MISSING[m] for m in missing)}: "
            "`seqq reproduce --all` runs them too (about three times longer).",
            "",
        ]
    lines += [
        "## Data",
        "",
        "- `data/steps_<sweep>.parquet`: model reporters per step of every run.",
        "- `data/trials_<sweep>.parquet`: one row per trial of every run.",
        "- `tables/*.csv`: per-replicate metrics, execution summaries, claims, ablation.",
        "- `trajectories.parquet`: positions behind Figure 3.",
        "- `sweeps/<sweep>/`: the raw sweep folders (`seqq.batch.load_results` reads them).",
        "",
    ]
    return "\n".join(lines)


def _html(markdown: str) -> str:
    """A small Markdown-to-HTML conversion of the report (headings, lists, tables, images)."""
    out: list[str] = []
    table: list[str] = []

    def inline(text: str) -> str:
        text = html.escape(text)
        text = re.sub(r"!\[([^\]]*)\]\(([^)]+)\)", r'<img alt="\1" src="\2">', text)
        text = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", text)
        return re.sub(r"`([^`]+)`", r"<code>\1</code>", text)

    def flush() -> None:
        if table:
            rows = [r.strip("|").split("|") for r in table if not re.match(r"^\|(-+\|)+$", r)]
            out.append("<table>")
            for k, row in enumerate(rows):
                tag = "th" if k == 0 else "td"
                out.append("<tr>" + "".join(f"<{tag}>{inline(c.strip())}</{tag}>" for c in row))
            out.append("</table>")
            table.clear()

    for line in markdown.splitlines():
        if line.startswith("|"):
            table.append(line)
            continue
        flush()
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            out.append(f"<h{level}>{inline(line.lstrip('# '))}</h{level}>")
        elif line.startswith("- "):
            out.append(f"<li>{inline(line[2:])}</li>")
        elif line.strip():
            out.append(f"<p>{inline(line)}</p>")
    flush()
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #ccc;"
        "padding:3px 6px}img{max-width:100%}"
    )
    return f"<!doctype html><html><head><meta charset='utf-8'><style>{style}</style>" + (
        "<title>seqq reproduction</title></head><body>" + "\n".join(out) + "</body></html>"
    )
