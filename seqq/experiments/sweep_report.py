"""The report of one sweep of any model that compares algorithms: ``seqq report SWEEP_DIR``.

It serves every model built on :mod:`seqq.toolkit`: it reads the sweep folder's ``trials``
and per-step tables and writes, into the folder,

- ``figures/fig_execution.png``: each replicate's mean steps per trial, per algorithm;
- ``figures/fig_learning.png``: steps and completion per trial, mean and 95% band;
- ``figures/fig_reporters.png``: the model's own reporters (the ones its class declares in
  ``MODEL_REPORTERS``), with the experiment's curves, over the steps of the first and the last
  trial (a point is drawn while at least half the runs are still in that trial);
- ``tables/execution.csv`` and ``tables/verdicts.csv``;
- ``report.md`` and ``report.html``.

Every number comes from the data. The model's experiment (``models/<name>/experiment.py``,
:class:`seqq.experiments.experiment.Experiment`), when it has one, gives the baseline, the
comparisons and the curves; otherwise they are the library's ablation
(:data:`seqq.experiments.labels.ABLATION`). The verdicts compare each pair by the ratio of median
execution times (a bootstrap 95% interval) and a Mann-Whitney U test
(:func:`seqq.experiments.report.verdicts`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import pandas as pd

from seqq.experiments.batch.results import load_results, read_sweep_file, system_allocator
from seqq.experiments.experiment import Experiment, experiment_of_model
from seqq.experiments.figures import (
    declared_reporters,
    figure_execution,
    figure_learning,
    figure_reporters,
)
from seqq.experiments.labels import ABLATION
from seqq.experiments.report import (
    Sweep,
    execution_table,
    html_page,
    md_table,
    read_sweep,
    verdicts,
)

__all__ = ["build_sweep_report", "cut_runs_note"]

_EXECUTION_COLUMNS = [
    "algorithm", "replicates", "median", "q1", "q3", "mean", "completion",
    "ratio_low", "ratio_high", "mwu_p",
]  # fmt: skip


def _swept_besides_algorithm(sweep: Sweep) -> list[str]:
    """The parameters the sweep gives more than one value, the algorithm and the seed aside."""
    names = list(sweep.definition.get("parameters", {}))
    for case in sweep.definition.get("cases") or []:
        names += [name for name in case if name not in names]
    return [n for n in names if n not in ("algorithm", "seed") and len(sweep.values(n, None)) > 1]


def _by_setting(
    sweep: Sweep, others: list[str], compare: Callable[[Sweep], pd.DataFrame]
) -> pd.DataFrame:
    """``compare`` at each setting of ``others`` on its own runs, the setting's values first.

    Pooling the settings would count runs of different settings as replicates of one.
    """
    if not others:
        return compare(sweep)
    frames = []
    finished = sweep.runs[sweep.runs["run_id"].isin(sweep.per_run["run_id"])]
    order = {name: sweep.values(name, None) for name in others}
    settings = sorted(
        finished.groupby(others, sort=False),
        key=lambda group: [order[n].index(v) for n, v in zip(others, group[0], strict=True)],
    )
    for setting, runs in settings:  # in the sweep's order of its values
        ids = set(runs["run_id"])
        part = replace(sweep, per_run=sweep.per_run[sweep.per_run["run_id"].isin(ids)])
        frame = compare(part)
        for k, (name, value) in enumerate(zip(others, setting, strict=True)):
            frame.insert(k, name, value)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def _markdown(
    sweep: Sweep,
    baseline: str,
    table: pd.DataFrame,
    answers: pd.DataFrame,
    figures: list,
    others: list[str],
) -> str:
    d = sweep.definition
    model = d.get("model", "?")
    fixed = {
        k: v[0] if isinstance(v, list) else v
        for k, v in d.get("parameters", {}).items()
        if not isinstance(v, list) or len(v) == 1
    }
    columns = [*others, *_EXECUTION_COLUMNS]
    columns.insert(columns.index("ratio_low"), f"ratio_to_{baseline}")
    design = f"{len(sweep.algorithms())} algorithms"
    if others:
        settings = ", ".join(
            f"`{name}` ({', '.join(map(str, sweep.values(name, None)))})" for name in others
        )
        design += f" at each setting of {settings}"
    lines = [
        f"# {str(model).rpartition(':')[2]}: the algorithms compared (sweep {sweep.name})",
        "",
        f"Model `{model}`; {len(sweep.per_run)} runs: {design}, "
        f"{table['replicates'].max()} replicates each, paired seeds. Fixed parameters: "
        + ", ".join(f"`{k} = {v}`" for k, v in sorted(fixed.items()))
        + ".",
        "",
    ]
    if others:
        lines += [
            "The verdicts and the table compare the algorithms setting by setting, each on its "
            "own runs; the figures pool the settings.",
            "",
        ]
    note = _cut_note(sweep.runs, sweep.definition)
    if note:
        lines += [f"**Warning: {note}**", ""]
    lines += [
        "Execution time is the number of steps of a trial; a trial that hits the step limit "
        "counts at the limit (censored), so its mean is a lower bound: completion is shown "
        "beside it.",
        "",
        "## Verdicts",
        "",
        md_table(answers.drop(columns=["variant", "reference"])) if len(answers) else "",
        "",
        "## Execution time per algorithm",
        "",
        md_table(table[columns]),
        "",
    ]
    lines += [f"![{path}]({path})" for path in figures if path]
    versions = ", ".join(f"{k} {v}" for k, v in sorted(sweep.versions.items()))
    lines += ["", f"Built from the sweep's data by `seqq report`. Versions: {versions}.", ""]
    return "\n".join(lines)


def _runs_the_model(swept: str, model: str) -> bool:
    """Whether the class ``swept`` is the class ``model`` or derives from it (module:Class)."""
    if swept == model:
        return True
    try:
        classes = [
            getattr(importlib.import_module(module), name)
            for module, _, name in (swept.partition(":"), model.partition(":"))
        ]
    except (ImportError, AttributeError, ValueError):
        return False
    return isinstance(classes[0], type) and issubclass(classes[0], classes[1])


def _cut_note(runs: pd.DataFrame, definition: dict[str, Any]) -> str | None:
    """What to say of the runs that ``max_steps`` stopped with trials still to run, or None."""
    if "running" not in runs.columns or not len(runs):
        return None
    ok = runs[runs["status"] == "ok"]
    cut = ok[ok["running"].astype("boolean").fillna(False).astype(bool)]
    if cut.empty:
        return None
    by = ""
    if "algorithm" in cut.columns:
        counts = cut["algorithm"].value_counts().sort_index()
        by = " (" + ", ".join(f"{name}: {n}" for name, n in counts.items()) + ")"
    return (
        f"{len(cut)} of the {len(ok)} runs{by} stopped at max_steps "
        f"({definition.get('max_steps')}) with trials still to run, so each algorithm's "
        "figures count only the trials its runs finished, fewer for the slower one: raise "
        "max_steps and run the sweep again"
    )


def cut_runs_note(folder: str | Path) -> str | None:
    """The warning about the runs of a sweep folder that ``max_steps`` cut short, or None."""
    results = load_results(folder)
    return _cut_note(results.runs, results.sweep.get("definition", {}))


def build_sweep_report(folder: str | Path, experiment: Experiment | None = None) -> Path:
    """Write the figures, tables, ``report.md`` and ``report.html`` of one sweep folder.

    Args:
        folder: The sweep's folder.
        experiment: Whose baseline, comparisons and curves to use; by default the experiment
            declared beside the sweep's model, if any.

    Raises:
        FileNotFoundError: When ``folder`` is not a sweep folder.
        ValueError: When its sweep has no runs of the baseline to compare with, or no
            finished run.
    """
    with system_allocator():
        return _build_sweep_report(Path(folder), experiment)


def _build_sweep_report(folder: Path, experiment: Experiment | None) -> Path:
    swept = str(read_sweep_file(folder).get("definition", {}).get("model", ""))
    if experiment is None:
        experiment = experiment_of_model(swept)
    elif swept and not _runs_the_model(swept, experiment.model):
        raise ValueError(
            f"the sweep in {folder} ran {swept}, and the experiment {experiment.name!r} is "
            f"{experiment.model}'s: give the sweep's own experiment, or none"
        )
    baseline = experiment.baseline if experiment else ABLATION[0][1]
    comparisons = experiment.comparisons if experiment else ABLATION
    curves = experiment.curves if experiment else ()
    trial_means = experiment.trial_means if experiment else ()
    runs = load_results(folder).runs
    if not len(runs) or not (runs["status"] == "ok").any():
        raise ValueError(f"the sweep in {folder} has no finished run yet")
    sweep = read_sweep(folder, curves=curves, trial_means=trial_means)
    if sweep.per_run.empty:
        raise ValueError(
            f"the sweep in {folder} has finished runs, but none of them finished a trial: "
            f"max_steps ({sweep.definition.get('max_steps')}) stopped them first; raise it"
        )
    if baseline not in sweep.algorithms():
        raise ValueError(
            f"the sweep in {folder} must include algorithm {baseline!r}, the baseline; "
            f"it has {', '.join(sweep.algorithms())}"
        )
    others = _swept_besides_algorithm(sweep)
    table = _by_setting(sweep, others, lambda part: execution_table(part, baseline))
    answers = _by_setting(sweep, others, lambda part: verdicts(part, comparisons))
    (folder / "tables").mkdir(exist_ok=True)
    table.to_csv(folder / "tables" / "execution.csv", index=False)
    answers.to_csv(folder / "tables" / "verdicts.csv", index=False)
    figures: list[Any] = [
        figure_execution(folder, sweep, "fig_execution.png", "Execution time"),
        figure_learning(folder, sweep),
        figure_reporters(folder, sweep, declared_reporters(sweep, curves)),
    ]
    markdown = _markdown(sweep, baseline, table, answers, figures, others)
    path = folder / "report.md"
    path.write_text(markdown)
    path.with_suffix(".html").write_text(html_page(markdown))
    return path
