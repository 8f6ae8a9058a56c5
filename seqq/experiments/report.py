"""The report of an experiment's results folder: figures, tables, claims and verdicts.

``seqq report DIR`` reads only what ``seqq reproduce`` (or sweeps run elsewhere) wrote into
``DIR``; every number and figure is computed from that data, none is typed by hand. The
experiment (:class:`seqq.experiments.experiment.Experiment`) declares the sweeps, the figures,
the tables and the claims; this module reads the sweeps and writes the frame around them:
``DIR/figures/*.png``, ``DIR/tables/*.csv``, ``DIR/data/*.parquet`` (the raw per-step and
per-trial data of each sweep), ``DIR/report.md`` and ``DIR/report.html``.

How time is counted: a *step* is one activation of every robot; *execution time* is the number
of steps of a trial, from placement until the task is done. A trial that hits the step limit is
censored: it counts at the limit, so means over such trials are lower bounds, and the
completion rate is reported beside them.
"""

from __future__ import annotations

import html
import importlib
import json
import math
import multiprocessing
import re
import warnings
from collections.abc import Callable, Hashable, Mapping
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seqq.experiments.batch import STEPS, Results, Where, load_results, system_allocator
from seqq.experiments.experiment import DEFAULT_EXPERIMENT, Experiment, load_experiment
from seqq.experiments.stats import bootstrap_median_ratio, mann_whitney, summarize

__all__ = [
    "ALPHA",
    "Sweep",
    "build_report",
    "execution_table",
    "html_page",
    "md_table",
    "read_sweep",
    "verdicts",
]

#: The significance level of every test in the reports.
ALPHA = 0.05
#: Rows of the runs that a batched reduction reads together (:meth:`Sweep.reduce_steps`): one
#: run of the paper's sweep (about 11,000 rows), a few hundred of the team-size sweep's (30-100).
BATCH_ROWS = 10_000


@dataclass
class Sweep:
    """One sweep folder read back, with per-replicate metrics.

    The per-step table is not held: it grows with replicates times steps (1.1 million rows
    for the paper's sweep). Figures and claims reduce it one run at a time
    (:meth:`step_means`, :meth:`trial_ends`, :meth:`reduce_steps`), each run's part read with
    only the columns they need, and keep only the small results. :attr:`steps` still gives
    the whole table, read on demand, for a user who wants it.
    """

    name: str
    results: Results
    trials: pd.DataFrame
    runs: pd.DataFrame
    definition: dict[str, Any]
    versions: dict[str, str]
    per_run: pd.DataFrame
    _reduced: dict[Any, Any] = field(default_factory=dict, repr=False)

    def values(self, name: str, default: Any) -> list[Any]:
        """The values the sweep gave parameter ``name`` (a list, even for a fixed one).

        A parameter set by the sweep's cases lists each case's value, in their order.
        """
        cases = self.definition.get("cases") or []
        if cases and name in cases[0]:
            return list(dict.fromkeys(case[name] for case in cases))
        values = self.definition["parameters"].get(name, default)
        return values if isinstance(values, list) else [values]

    def value(self, name: str, default: Any) -> Any:
        """The single value of a fixed parameter."""
        return self.values(name, default)[0]

    def parameter(self, name: str) -> Any:
        """The single value of a fixed parameter, the model's default when the sweep left it."""
        if name in self.definition["parameters"]:
            return self.value(name, None)
        module, _, cls = str(self.definition.get("model", "")).partition(":")
        return getattr(importlib.import_module(module), cls).PARAMETERS[name].default

    @property
    def max_trial_steps(self) -> int:
        """The step limit of a trial in this sweep."""
        return int(self.value("max_trial_steps", 500))

    def algorithms(self) -> list[str]:
        """The algorithms of the sweep, in the order of its definition."""
        if "algorithm" in self.definition["parameters"]:
            return self.values("algorithm", None)
        return [self.parameter("algorithm")]

    @property
    def step_columns(self) -> list[str]:
        """The columns of the per-step table."""
        return self.results.columns(STEPS)

    @property
    def scan(self) -> Results:
        """Deprecated: :attr:`results`."""
        warnings.warn(
            "Sweep.scan is deprecated and will be removed in the next release; use Sweep.results",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.results

    @property
    def steps(self) -> pd.DataFrame:
        """The whole per-step table, read on first use and then kept (it can be large)."""
        return self.results.steps

    def steps_of(self, algorithm: str) -> pd.DataFrame:
        """The per-step rows of ``algorithm`` (from :attr:`steps`)."""
        if "steps_by" not in self._reduced:
            self._reduced["steps_by"] = dict(tuple(self.steps.groupby("algorithm", sort=False)))
        return self._reduced["steps_by"].get(algorithm, self.steps.iloc[:0])

    def reduce_steps(
        self,
        function: Callable[[pd.DataFrame], pd.DataFrame],
        columns: list[str],
        key: Hashable,
        where: Where | None = None,
        *,
        batched: bool = False,
    ) -> pd.DataFrame:
        """``function`` of each run's per-step rows, stacked in ``run_id`` order.

        Each run's rows come with ``run_id``, ``algorithm`` and ``columns`` only, sorted by
        ``step``; one run at a time is in memory. The result is kept under ``key``.

        With ``batched``, ``function`` gets the rows of a few consecutive runs at once (up to
        :data:`BATCH_ROWS` rows, see :meth:`Results.map`) and must keep them apart
        by ``run_id``, as a ``groupby("run_id", ...)`` does: the same result, with much less
        overhead on sweeps of many short runs.
        """
        key = (key, tuple(columns), tuple(sorted((where or {}).items())), batched)
        if key not in self._reduced:
            algorithm = self.algorithms()[0]
            has_algorithm = "algorithm" in self.step_columns

            def one(rows: pd.DataFrame) -> pd.DataFrame:
                if not has_algorithm:
                    rows.insert(1, "algorithm", algorithm)
                return _own_text(function(rows))

            wanted = list(dict.fromkeys(["run_id", "algorithm", *columns]))
            rows = BATCH_ROWS if batched else None
            parts = self.results.map(one, STEPS, columns=wanted, where=where, batch_rows=rows)
            self._reduced[key] = (
                pd.concat(parts, ignore_index=True)
                if parts
                else pd.DataFrame(columns=["run_id", "algorithm", *columns])
            )
        return self._reduced[key]

    def step_means(self, values: list[str], by: str, *, trial: int | None = None) -> pd.DataFrame:
        """Each run's mean of the per-step ``values`` per value of ``by`` (``Trial``, ...).

        Args:
            values: Per-step columns.
            by: The column to group a run's rows by.
            trial: Only the rows of this trial, if given.

        Returns:
            Rows ``run_id, algorithm, <by>, <values>``: one per run and value of ``by``, the
            numbers a ``pivot_table`` of the whole table gives.
        """

        def means(rows: pd.DataFrame) -> pd.DataFrame:
            if trial is not None:
                rows = rows[rows["Trial"] == trial]
            return rows.groupby(["run_id", "algorithm", by])[values].mean().reset_index()

        columns = [*values, by, *(["Trial"] if trial is not None else [])]
        return self.reduce_steps(means, columns, ("means", by, trial), batched=True)

    def trial_ends(self, values: list[str]) -> pd.DataFrame:
        """Each run's last per-step row of every trial.

        Rows ``run_id, algorithm, Trial, step, <values>``.
        """

        def ends(rows: pd.DataFrame) -> pd.DataFrame:
            return rows.groupby(["run_id", "Trial"]).tail(1)

        return self.reduce_steps(ends, ["Trial", "step", *values], "ends", batched=True)

    def step_median(self, value: str, by: str) -> pd.Series:
        """The median of the per-step ``value`` over every row of the sweep, per ``by``.

        Exact, as the whole table's ``groupby(by)[value].median()``: from the count of each
        value in each run.
        """

        def counts(rows: pd.DataFrame) -> pd.DataFrame:
            return rows.groupby([by, value]).size().rename("n").reset_index()

        table = self.reduce_steps(counts, [by, value], ("counts", by, value), batched=True)
        table = table.groupby([by, value])["n"].sum().reset_index()
        medians = {}
        for group, rows in table.groupby(by):
            x, n = rows[value].to_numpy(dtype=float), rows["n"].to_numpy()
            total, upto = int(n.sum()), np.cumsum(n)
            hi = x[np.searchsorted(upto, total // 2, side="right")]
            lo = hi if total % 2 else x[np.searchsorted(upto, total // 2 - 1, side="right")]
            medians[group] = hi if total % 2 else (hi + lo) / 2
        return pd.Series(medians, name=value, dtype=float).rename_axis(by)


def _own_text(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with text columns of its own, the same values.

    A run's text columns are Arrow arrays; a slice of them, such as ``rows.tail(1)``, keeps
    the run's whole buffers, and ``copy()`` shares them: the last row of 1,000 runs held
    0.6 GB. A round trip through Python strings copies only the rows kept.
    """
    for name in frame.columns:
        if isinstance(frame[name].dtype, pd.StringDtype):
            frame[name] = frame[name].astype(object).astype(frame[name].dtype)
    return frame


def read_sweep(
    folder: str | Path, *, curves: tuple[str, ...] = (), trial_means: tuple[str, ...] = ()
) -> Sweep:
    """Read a sweep folder and compute each run's metrics.

    The trials table is read whole; the per-step table one run at a time (see
    :class:`Sweep`).

    Args:
        folder: The sweep's folder.
        curves: Per-step columns whose mean in trial 1 and over the run each run gets
            (``<name>_trial1``, ``<name>_run``, the name in lower case).
        trial_means: Columns of the ``trials`` table whose mean each run gets (``<name>_mean``).
    """
    folder = Path(folder)
    results = load_results(folder)
    trials = results.trials
    definition = results.sweep.get("definition", {})
    if "algorithm" not in trials.columns:  # a sweep that left it at the model's default
        blank = Sweep(folder.name, results, trials, results.runs, definition, {}, pd.DataFrame())
        trials = trials.assign(algorithm=blank.parameter("algorithm"))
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
    for name in trial_means:
        if name in trials.columns:
            columns[f"{name}_mean"] = group[name].mean()
    per_run = pd.DataFrame(columns).reset_index()
    versions = results.sweep.get("versions", {})
    sweep = Sweep(folder.name, results, trials, results.runs, definition, versions, per_run)
    names = [n for n in curves if {"Trial", n} <= set(sweep.step_columns)]
    if names:

        def curve_means(rows: pd.DataFrame) -> pd.DataFrame:
            first = rows[rows["Trial"] == 1].groupby("run_id")[names].mean()
            whole = rows.groupby("run_id")[names].mean()
            return first.add_suffix("_trial1").join(whole.add_suffix("_run")).reset_index()

        means = sweep.reduce_steps(curve_means, ["Trial", *names], "curves", batched=True)
        means = means.set_index("run_id")
        for name in names:
            for suffix in ("trial1", "run"):
                per_run[f"{name.lower()}_{suffix}"] = per_run["run_id"].map(
                    means[f"{name}_{suffix}"]
                )
    return sweep


# -- statistics ------------------------------------------------------------------------------
def _exec_means(sweep: Sweep, algorithm: str) -> np.ndarray:
    return sweep.per_run.loc[sweep.per_run["algorithm"] == algorithm, "exec_mean"].to_numpy()


def execution_table(sweep: Sweep, baseline: str) -> pd.DataFrame:
    """Per algorithm: execution time summary, completion, ratio to the baseline, U test."""
    rows = []
    base = _exec_means(sweep, baseline)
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


def verdicts(sweep: Sweep, comparisons: tuple[tuple[str, str, str], ...]) -> pd.DataFrame:
    """One row per comparison ``(variant, reference, question)`` the sweep has both sides of.

    Each row has the ratio of median execution times with its bootstrap 95% interval, the
    Mann-Whitney p and the answer: "yes" when the variant takes fewer steps, its interval
    below 1 and p below :data:`ALPHA`; "no" with more steps on the same terms; else "no
    measurable difference".
    """
    algorithms = set(sweep.algorithms())
    rows = []
    for variant, reference, question in comparisons:
        if variant not in algorithms or reference not in algorithms:
            continue
        a, b = _exec_means(sweep, variant), _exec_means(sweep, reference)
        ratio, low, high = bootstrap_median_ratio(a, b)
        _, p = mann_whitney(a, b)
        significant = not math.isnan(p) and p < ALPHA
        if high < 1.0 and significant:
            answer = f"yes: {1.0 - ratio:.0%} fewer steps"
        elif low > 1.0 and significant:
            answer = f"no: {ratio - 1.0:.0%} more steps"
        else:
            answer = "no measurable difference"
        rows.append(
            {
                "question": question,
                "variant": variant,
                "reference": reference,
                "ratio_of_medians": ratio,
                "ratio_low": low,
                "ratio_high": high,
                "mwu_p": p,
                "answer": answer,
            }
        )
    return pd.DataFrame(rows)


def md_table(frame: pd.DataFrame, floatfmt: str = "{:.3g}") -> str:
    """``frame`` as a Markdown table: floats as ``floatfmt``, NaN as an empty cell."""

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


# -- the report ------------------------------------------------------------------------------
def build_report(
    out: str | Path,
    experiment: Experiment | str | None = None,
    *,
    side_process: bool = False,
    drawn: Mapping[str, list[str]] | None = None,
    executor: Executor | None = None,
) -> Path:
    """Write figures, tables, data and ``report.md``/``report.html`` for the folder ``out``.

    Args:
        out: The results folder.
        experiment: The experiment, or its name for
            :func:`~seqq.experiments.experiment.load_experiment`; by default the one
            ``out/reproduce.json`` names, else the paper's.
        side_process: Draw the figures that need only the folder (``Figure.alone``, such as
            pursuit's trajectories, the largest) in a second process while this one does the
            rest: the same files, sooner on two cores. It starts a process the way
            :mod:`multiprocessing` does, so a script that asks for it needs the
            ``if __name__ == "__main__":`` guard (``seqq report`` uses it).
        drawn: Figures drawn already, by title (``seqq reproduce``'s recording step draws its
            own while the sweeps run).
        executor: Draw the other figures in its workers (``seqq reproduce`` gives its own,
            idle once the sweeps are done), each given the sweeps, while this process writes
            the tables, the claims and the data files: the same files, sooner on several
            cores. Each worker then holds what its figure reads.

    Returns:
        The path of ``report.md``.

    Raises:
        FileNotFoundError: When ``out`` holds no results of the experiment's main sweep.
        ValueError: When ``experiment`` names no experiment.
    """
    out = Path(out)
    experiment = _experiment_of(out, experiment)
    main = experiment.main
    if not (out / "sweeps" / main / "sweep.json").is_file():
        raise FileNotFoundError(f"no {main} sweep in {out}: expected {out}/sweeps/{main}")
    drawn = dict(drawn or {})
    with ExitStack() as stack:
        stack.enter_context(system_allocator())
        jobs: dict[str, Future] = {}
        alone = [f for f in experiment.figures if f.alone and f.title not in drawn]
        if side_process and alone:
            side = stack.enter_context(
                ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
            )
            jobs = {f.title: side.submit(f.draw, {}, out) for f in alone}
        return _build_report(out, experiment, jobs, drawn, executor)


def _experiment_of(out: Path, experiment: Experiment | str | None) -> Experiment:
    if isinstance(experiment, Experiment):
        return experiment
    if experiment is None:
        meta = out / "reproduce.json"
        recorded = json.loads(meta.read_text()).get("experiment") if meta.is_file() else None
        experiment = recorded or DEFAULT_EXPERIMENT
    return load_experiment(experiment)


def _build_report(
    out: Path,
    experiment: Experiment,
    jobs: dict[str, Future],
    drawn: dict[str, list[str]],
    executor: Executor | None = None,
) -> Path:
    sweeps = {
        name: read_sweep(
            out / "sweeps" / name, curves=experiment.curves, trial_means=experiment.trial_means
        )
        for name in experiment.sweeps
        if (out / "sweeps" / name / "sweep.json").is_file()
    }
    meta_path = out / "reproduce.json"
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
    (out / "tables").mkdir(exist_ok=True)
    (out / "data").mkdir(exist_ok=True)
    with ThreadPoolExecutor(1) as writer:
        # the data files are written while the figures are drawn (pyarrow encodes and
        # compresses without holding the GIL)
        saved = [writer.submit(_save_data, out, name, s) for name, s in sweeps.items()]
        if executor is not None:
            jobs = jobs | {
                f.title: executor.submit(f.draw, sweeps, out)
                for f in experiment.figures
                if not f.alone and f.title not in drawn and f.title not in jobs
            }
        else:
            figs = _figures(out, experiment, sweeps, jobs, drawn)
        tables = {}
        for table in experiment.tables:
            frames = [execution_table(sweeps[n], experiment.baseline)
                      for n in table.sweeps if n in sweeps]  # fmt: skip
            if frames:
                tables[table.name] = pd.concat(frames)
                tables[table.name].to_csv(out / "tables" / f"{table.name}.csv", index=False)
        claim_table = experiment.claims(sweeps)
        claim_table.to_csv(out / "tables" / "claims.csv", index=False)
        if executor is not None:
            figs = _figures(out, experiment, sweeps, jobs, drawn)
        for job in saved:
            job.result()
    text = _markdown(experiment, sweeps, meta, figs, tables, claim_table)
    (out / "report.md").write_text(text)
    (out / "report.html").write_text(html_page(text))
    return out / "report.md"


def _save_data(out: Path, name: str, sweep: Sweep) -> None:
    sweep.results.write(STEPS, out / "data" / f"steps_{name}.parquet")
    sweep.trials.to_parquet(out / "data" / f"trials_{name}.parquet", index=False)
    sweep.per_run.to_csv(out / "tables" / f"replicates_{name}.csv", index=False)


def _figures(
    out: Path,
    experiment: Experiment,
    sweeps: dict[str, Sweep],
    jobs: dict[str, Future],
    drawn: dict[str, list[str]],
) -> dict[str, list[str]]:
    """Draw the experiment's figures (those not drawn already); their paths by title."""
    figs = dict(drawn)
    for figure in experiment.figures:
        if figure.title not in figs and figure.title not in jobs:
            figs[figure.title] = figure.draw({} if figure.alone else sweeps, out)
    return {**figs, **{title: job.result() for title, job in jobs.items()}}


def _settings_text(main: Sweep, reps: int) -> tuple[str, str, str]:
    """What the main sweep ran, how its seeds were drawn, and epsilon's start, for Settings."""
    d = main.definition
    design = d.get("design")
    if design:
        ranges = ", ".join(f"{n} [{design['ranges'][n][0]}, {design['ranges'][n][1]}]"
                           for n in design["names"])  # fmt: skip
        runs = (
            f"{len(main.per_run)} runs in `{main.name}`: the {len(design['points'])} points of "
            f"a Sobol' design (Saltelli's sampling through SALib {design.get('salib', '?')}, "
            f"N = {design['samples']}, design seed {design['seed']}) times "
            f"{d.get('iterations')} replicate{'' if d.get('iterations') == 1 else 's'}, over "
            f"{ranges} (an int parameter takes each "
            "whole value of its range with equal chance)"
        )
    elif d.get("cases"):
        runs = f"{reps} replicates per algorithm and case in `{main.name}`"
    else:
        runs = f"{reps} replicates per algorithm in `{main.name}`"
    seeds = (
        "replicate r of every algorithm shares one seed, so the comparison is paired"
        if d.get("seed_mode") == "paired"
        else "every run has its own seed"
    )
    varied = {*(d.get("cases") or [{}])[0], *(design or {}).get("ranges", {})}
    start = "each run's value" if "epsilon" in varied else main.parameter("epsilon")
    return runs, seeds, f"- Epsilon starts at {start} and"


def _markdown(
    experiment: Experiment,
    sweeps: dict[str, Sweep],
    meta: dict[str, Any],
    figs: dict[str, list[str]],
    tables: dict[str, pd.DataFrame],
    claim_table: pd.DataFrame,
) -> str:
    main = sweeps[experiment.main]
    d = main.definition
    reps = (
        int(d.get("iterations", 0))
        if d.get("cases")
        else int(main.per_run.groupby("algorithm").size().min())
    )
    lines = [
        f"# {experiment.title}",
        "",
        "Every number and figure below is computed from the data in this folder by `seqq report`.",
    ]
    if meta.get("quick"):
        lines += [
            "",
            f"**Quick mode**: {reps} replicates of {main.value('n_trials', '?')} short "
            "trials. This checks the pipeline; it is far too small for the verdicts to mean "
            "anything.",
        ]
    lines += ["", f"## {experiment.claims_title}", "", md_table(claim_table), ""]
    runs, seeds, epsilon = _settings_text(main, reps)
    lines += [
        "## Settings",
        "",
        f"- Sweeps: {', '.join(sweeps)}; {runs}.",
        f"- Seeds: derived from base seed {d.get('base_seed')} ({d.get('seed_mode')} mode: "
        f"{seeds}); every run's seed is in `tables/replicates_*.csv`.",
        f"- Wall time: {meta.get('wall_seconds', float('nan')):.0f} s "
        f"({meta.get('executor', 'unknown executor')}); per stage: "
        + ", ".join(f"{k} {v:.0f} s" for k, v in meta.get("stage_seconds", {}).items())
        + "".join(
            f"; {k} {v:.0f} s alongside them" for k, v in meta.get("side_seconds", {}).items()
        ),
        f"{epsilon} is multiplied by `epsilon_decay` after every trial, with a floor of "
        "`epsilon_min`.",
        "- Time is counted in steps: one step activates every robot once. A trial's execution "
        f"time is its number of steps until {experiment.trial_end}. A trial that reaches "
        f"the limit of {main.max_trial_steps} steps is censored: it counts at the limit, so "
        "mean execution times are lower bounds, and completion rates are reported beside them.",
        "",
        f"Parameters of the `{main.name}` sweep:",
        "",
        md_table(
            pd.DataFrame(
                [(k, ", ".join(map(str, main.values(k, None)))) for k in d["parameters"]],
                columns=["parameter", "value"],
            )
        ),
        "",
        "Package versions: " + ", ".join(f"{k} {v}" for k, v in sorted(main.versions.items())),
        "",
    ]
    declared = {t.name: t for t in experiment.tables}
    for figure in experiment.figures:
        if not figs.get(figure.title):
            continue
        lines += [f"## {figure.title}", "", figure.caption, ""]
        lines += [f"![{figure.title}]({p})" for p in figs[figure.title]]
        lines += [""]
        if figure.table in tables:
            table = declared[figure.table]
            shown = tables[figure.table]
            if len(table.sweeps) == 1:
                shown = shown.drop(columns=["sweep"])
            lines += [table.intro, ""] if table.intro else []
            lines += [md_table(shown), ""]
        if figure.numbers is not None:
            lines += [md_table(figure.numbers(sweeps)), ""]
    missing = [name for name in experiment.optional if name not in sweeps]
    if missing:
        cost = f" ({experiment.all_cost})" if experiment.all_cost else ""
        lines += [
            "## Not run here",
            "",
            f"This folder has no {' and no '.join(experiment.optional[m] for m in missing)}: "
            f"`{experiment.command} --all` runs them too{cost}.",
            "",
        ]
    kinds = [t.what for t in experiment.tables]
    listed = ", ".join(["per-replicate metrics", *kinds[:1], "claims", *kinds[1:]])
    lines += [
        "## Data",
        "",
        "- `data/steps_<sweep>.parquet`: model reporters per step of every run.",
        "- `data/trials_<sweep>.parquet`: one row per trial of every run.",
        f"- `tables/*.csv`: {listed}.",
        *(f"- {line}" for line in (experiment.recording.files if experiment.recording else ())),
        "- `sweeps/<sweep>/`: the raw sweep folders"
        " (`seqq.experiments.batch.load_results` reads them).",
        "",
    ]
    return "\n".join(lines)


def html_page(markdown: str) -> str:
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
