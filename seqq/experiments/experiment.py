"""A model's experiment: the sweeps that run it and the report that reads them.

An :class:`Experiment` is all that ``seqq reproduce`` and ``seqq report`` know of a model:
which sweep files of ``batch/`` to run, how ``--quick`` shrinks them, which columns and
figures the report has and which claims it checks. Each model declares its own as
``EXPERIMENT`` in ``models/<name>/experiment.py``; ``seqq reproduce --experiment <name>``
finds it there (``pursuit``, the paper's, is the default). A model's further experiments,
each with its own time budget, are ``EXPERIMENT`` of ``models/<model>/experiment_<name>.py``
(pursuit's ``experiment_scaling.py`` is ``seqq reproduce --experiment scaling``): adding one
is adding a file, and the names are found without importing anything.

The figures and claims are the model's own code: callables that take the loaded sweeps (by
name, :class:`seqq.experiments.report.Sweep`) and the output folder. The report's frame
(settings, seeds, timings, tables, the notes on what was not run) is the same for every model.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from seqq.experiments.labels import ABLATION

if TYPE_CHECKING:
    import pandas as pd

    from seqq.experiments.report import Sweep
    from seqq.experiments.sweepfile import SweepSpec

__all__ = [
    "DEFAULT_EXPERIMENT",
    "STANDALONE",
    "Experiment",
    "Figure",
    "Quick",
    "Recording",
    "Standalone",
    "Table",
    "experiment_names",
    "experiment_of_model",
    "load_experiment",
]

#: What ``seqq reproduce`` and ``seqq report`` use when no experiment is named.
DEFAULT_EXPERIMENT = "models.pursuit.experiment:EXPERIMENT"

#: The loaded sweeps by name, as the report hands them to figures and claims.
Sweeps = Mapping[str, "Sweep"]


@dataclass(frozen=True)
class Quick:
    """What ``--quick`` shrinks every sweep of the experiment to."""

    replicates: int
    """Replicates of each parameter combination."""
    n_trials: int
    """Trials of each run."""
    max_trial_steps: int
    """Step limit of a trial; a run's limit becomes ``n_trials * max_trial_steps + 1``."""
    samples: int | None = None
    """A sampling design's base sample N (``[design]``, a power of two); None keeps the
    file's."""

    def __post_init__(self) -> None:
        n = self.samples
        if n is not None and (not isinstance(n, int) or n < 2 or n & (n - 1)):
            raise ValueError(f"samples must be a power of two >= 2 or None, actual value: {n!r}")


@dataclass(frozen=True)
class Table:
    """A table of execution times (``tables/<name>.csv``): one row per sweep and algorithm."""

    name: str
    """The file's stem."""
    sweeps: tuple[str, ...]
    """The sweeps it stacks, those that were run. Built from one sweep, the report shows it
    without its ``sweep`` column."""
    what: str
    """What it holds, in the report's list of tables ("execution summaries")."""
    intro: str = ""
    """A line before it in the report, if any."""


@dataclass(frozen=True)
class Figure:
    """One section of the report: a figure (one or more files), its caption, maybe a table."""

    title: str
    """The section's heading ("Figure 4")."""
    caption: str
    """The text under the heading."""
    draw: Callable[[Sweeps, Path], list[str]]
    """Draws into ``out/figures`` and returns the paths, relative to ``out``; none when the
    sweeps it needs were not run (the section is then left out)."""
    table: str | None = None
    """The name of a :class:`Table` shown below the figure."""
    numbers: Callable[[Sweeps], pd.DataFrame] | None = None
    """A table computed from the sweeps, shown below the figure (its evidence in numbers)."""
    alone: bool = False
    """``draw`` reads only the folder (it is given no sweeps): the report may draw it in a
    second process, and a :class:`Recording` may have drawn it already. It must then be a
    module-level function, so that it pickles."""


@dataclass(frozen=True)
class Recording:
    """An extra step that ``seqq reproduce`` runs beside the sweeps (pursuit's trajectories)."""

    label: str
    """What it does, for the timings ("trajectories and Figure 3")."""
    run: Callable[[Path, SweepSpec], Mapping[str, list[str]]]
    """Given the output folder and the main sweep (quick or not), records and draws; returns
    the paths it drew by figure title, which the report then shows without drawing them."""
    files: tuple[str, ...] = ()
    """The report's lines on the files it writes ("`trajectories.parquet`: ...")."""


@dataclass(frozen=True)
class Experiment:
    """A model's experiment. Checked at construction; see the module docstring."""

    name: str
    """Its short name (the model's folder): ``seqq reproduce --experiment NAME``."""
    title: str
    """The report's heading."""
    model: str
    """The model class every sweep runs, ``"module:Class"``."""
    sweeps: Mapping[str, str]
    """Sweep name -> file in ``batch/``, in the order they run; the first is the main sweep,
    which every report needs."""
    quick: Quick
    """What ``--quick`` runs instead."""
    trial_end: str
    """When a trial is done, for the report's note on time ("every prey is surrounded")."""
    figures: tuple[Figure, ...]
    """The report's sections, in order."""
    claims: Callable[[Sweeps], pd.DataFrame]
    """The claims and their verdicts (``tables/claims.csv``), computed from the sweeps."""
    claims_title: str = "Claims"
    """The heading of the claims' section."""
    tables: tuple[Table, ...] = ()
    """The execution-time tables; the first is the one figures call "execution"."""
    optional: Mapping[str, str] = field(default_factory=dict)
    """The sweeps only ``--all`` runs, with what the report lacks without each (its note)."""
    all_cost: str = ""
    """How much longer ``--all`` takes ("about three times longer"), for that note."""
    baseline: str = ABLATION[0][1]
    """The algorithm the others are compared with (ratios, tests)."""
    comparisons: tuple[tuple[str, str, str], ...] = ABLATION
    """``(variant, reference, question)``: the verdicts of a one-sweep report
    (``seqq report SWEEP_DIR``), for the pairs a sweep has."""
    curves: tuple[str, ...] = ()
    """Per-step columns the experiment is about: each run's mean in trial 1 and over the run
    go into ``tables/replicates_*.csv`` (``<name>_trial1``, ``<name>_run``), and a one-sweep
    report plots them over the steps of a trial."""
    trial_means: tuple[str, ...] = ()
    """Columns of the ``trials`` table whose mean per run goes there too (``<name>_mean``)."""
    recording: Recording | None = None
    """An extra step of ``seqq reproduce``, if any."""

    def __post_init__(self) -> None:
        if not self.sweeps:
            raise ValueError("sweeps must name at least one sweep file, actual value: {}")
        names = list(self.sweeps)
        extra = [n for n in self.optional if n not in names[1:]]
        if extra:
            raise ValueError(
                f"optional must name sweeps other than the main one ({', '.join(names[1:])}), "
                f"actual value: {extra}"
            )
        tables = [t.name for t in self.tables]
        for table in self.tables:
            unknown = [n for n in table.sweeps if n not in names]
            if unknown:
                raise ValueError(
                    f"table {table.name!r} must stack sweeps among {', '.join(names)}, "
                    f"actual value: {unknown}"
                )
        for figure in self.figures:
            if figure.table is not None and figure.table not in tables:
                raise ValueError(
                    f"figure {figure.title!r}: table must be one of {', '.join(tables)}, "
                    f"actual value: {figure.table!r}"
                )

    @property
    def main(self) -> str:
        """The name of the main sweep."""
        return next(iter(self.sweeps))

    @property
    def command(self) -> str:
        """The command that reproduces it."""
        if f"models.{self.name}.experiment:EXPERIMENT" == DEFAULT_EXPERIMENT:
            return "seqq reproduce"
        return f"seqq reproduce --experiment {self.name}"

    @property
    def default_sweeps(self) -> tuple[str, ...]:
        """What runs without ``--all``: every sweep that is not optional."""
        return tuple(n for n in self.sweeps if n not in self.optional)


@dataclass(frozen=True)
class Standalone:
    """An experiment with a pipeline of its own, not sweeps of one model.

    ``seqq reproduce --experiment NAME`` runs it (never ``--all``); it needs modules that seqq
    does not depend on, which an extra brings.
    """

    name: str
    """``seqq reproduce --experiment NAME``."""
    run: str
    """``"module:function"``, called as ``function(out, quick=..., number_processes=...,
    display_progress=...)``; it returns the report's path. Imported only when it runs."""
    needs: tuple[str, ...] = ()
    """The modules it imports beyond seqq's dependencies."""
    extra: str = ""
    """The extra of seqq that brings them (``pip install "seqq[EXTRA]"``)."""
    budget: str = ""
    """How long it takes, for ``--help``."""


#: The standalone experiments, by name.
STANDALONE: dict[str, Standalone] = {
    s.name: s
    for s in [
        Standalone(
            "baselines",
            "models.pursuit.baselines:reproduce_baselines",
            needs=("torch", "stable_baselines3", "supersuit"),
            extra="deep",
            budget="1 to 10 hours on 2 cores (docs/baselines.md)",
        ),
    ]
}


#: A model's further experiment: ``models/<model>/experiment_<name>.py``.
_FURTHER = re.compile(r"^experiment_([a-z][a-z0-9_]*)\.py$")


def _modules() -> dict[str, str]:
    """Short name -> module, for every experiment file under ``models`` (none imported)."""
    found: dict[str, str] = {}
    for folder in sorted(resources.files("models").iterdir(), key=lambda p: p.name):
        if not folder.is_dir():
            continue
        if (folder / "experiment.py").is_file():
            found[folder.name] = f"models.{folder.name}.experiment"
        for file in sorted(folder.iterdir(), key=lambda p: p.name):
            match = _FURTHER.match(file.name)
            if match and match.group(1) not in found:
                found[match.group(1)] = f"models.{folder.name}.{file.name[:-3]}"
    return found


def experiment_names() -> list[str]:
    """The short names that :func:`load_experiment` knows.

    They are the folders of ``models`` with an ``experiment.py`` (the model's experiment) and
    the ``<name>`` of every ``models/<model>/experiment_<name>.py`` (its further ones).
    The standalone experiments (:data:`STANDALONE`) are listed too.
    """
    return sorted([*_modules(), *STANDALONE])


def load_experiment(name: str) -> Experiment:
    """The experiment ``name``.

    Args:
        name: A short name (``"foraging"``: ``models.foraging.experiment``'s ``EXPERIMENT``;
            ``"scaling"``: ``models.pursuit.experiment_scaling``'s) or ``"module:NAME"``.

    Raises:
        ValueError: When there is no such experiment; the message lists the short names.
    """
    if name in STANDALONE:
        raise ValueError(
            f"experiment {name!r} runs on its own (seqq reproduce --experiment {name}); its "
            "folder has its report already"
        )
    if ":" in name:
        module, _, attr = name.partition(":")
    else:
        module, attr = _modules().get(name, f"models.{name}.experiment"), "EXPERIMENT"
    expected = f"experiment must be one of {', '.join(experiment_names())} or 'module:NAME'"
    try:
        found = getattr(importlib.import_module(module), attr, None)
    except ModuleNotFoundError as exc:
        if exc.name is None or not module.startswith(exc.name):  # a module it imports is missing
            raise
        raise ValueError(f"{expected}, actual value: {name!r}") from None
    except (ImportError, ValueError, TypeError) as exc:
        raise ValueError(f"{expected}, actual value: {name!r} ({exc})") from None
    if not isinstance(found, Experiment):
        raise ValueError(f"{expected}: {name} is not an Experiment, actual value: {found!r}")
    return found


def experiment_of_model(model: str) -> Experiment | None:
    """The experiment declared beside a model (``"module:Class"``), if its package has one."""
    package = model.partition(":")[0]
    try:
        found: Any = importlib.import_module(f"{package}.experiment").EXPERIMENT
    except (ImportError, AttributeError):
        return None
    return found if isinstance(found, Experiment) and found.model == model else None
