"""Names that moved keep working for one release and warn, naming their new place."""

from __future__ import annotations

import importlib

import pytest

FORMAT_NAMES = (
    "FORMAT", "FORMAT_VERSION", "KnowledgeFileError", "RobotRecord", "RunState",
    "SavedKnowledge", "document", "encode", "save",
)  # fmt: skip
MOVED = [
    ("seqq.batch", "run_sweep", "seqq.experiments.batch", "run_sweep"),
    ("seqq.batch", "load_results", "seqq.experiments.batch", "load_results"),
    ("seqq.batch", "plan_runs", "seqq.experiments.batch", "plan_runs"),
    ("seqq.batch", "dask_executor", "seqq.experiments.batch", "dask_executor"),
    ("seqq.batch", "SweepAbortedError", "seqq.experiments.batch", "SweepAbortedError"),
    ("seqq.sweepfile", "load_sweep", "seqq.experiments.sweepfile", "load_sweep"),
    ("seqq.sweepfile", "SweepSpec", "seqq.experiments.sweepfile", "SweepSpec"),
    ("seqq.sweepfile", "SweepFileError", "seqq.experiments.sweepfile", "SweepFileError"),
    ("seqq.experiments.batch", "scan_results", "seqq.experiments.batch", "load_results"),
    ("seqq.experiments.batch", "ResultsScan", "seqq.experiments.batch", "Results"),
    *(("seqq.persist", name, "seqq.knowledge_file", name) for name in FORMAT_NAMES),
    ("seqq.persist", "atomic_write", "seqq.atomic", "atomic_write"),
    ("seqq.toolkit.viz", "make_page", "seqq.toolkit.viz.session", "make_page"),
    ("seqq.toolkit.viz", "settle", "seqq.toolkit.viz.live", "settle"),
    ("seqq.toolkit.viz", "chart_svg", "seqq.toolkit.viz.svg", "chart_svg"),
    ("seqq.toolkit.viz", "knowledge_bytes", "seqq.toolkit.viz.inspector", "knowledge_bytes"),
    ("seqq.toolkit.viz", "TrialsChart", "seqq.toolkit.viz.charts", "TrialsChart"),
    ("seqq.toolkit.viz", "world_frame", "seqq.toolkit.viz.world", "world_frame"),
    ("seqq.learners", "LABELS", "seqq.experiments.labels", "LABELS"),
    ("seqq.learners", "ABLATION", "seqq.experiments.labels", "ABLATION"),
]


@pytest.mark.parametrize(("old", "name", "new", "new_name"), MOVED)
def test_a_moved_name_warns_at_the_callers_line_and_still_works(
    old: str, name: str, new: str, new_name: str
) -> None:
    module = importlib.import_module(old)
    message = rf"{old}\.{name} is deprecated.*; use {new}\.{new_name}$"
    with pytest.warns(DeprecationWarning, match=message) as got:
        value = getattr(module, name)
    assert value is getattr(importlib.import_module(new), new_name)
    assert got[0].filename == __file__  # stacklevel=2: the user's line, not the shim's


def test_from_import_of_a_moved_name_warns_too() -> None:
    with pytest.warns(DeprecationWarning, match="use seqq.experiments.batch.run_sweep"):
        from seqq.batch import run_sweep
    from seqq.experiments.batch import run_sweep as new

    assert run_sweep is new


def test_every_moved_name_of_the_viz_package_still_imports() -> None:
    from seqq.toolkit import viz

    for name, path in viz._MOVED.items():
        home, _, new = path.rpartition(".")
        with pytest.warns(DeprecationWarning, match=path):
            assert getattr(viz, name) is getattr(importlib.import_module(home), new)


def test_names_that_never_were_raise_attribute_error() -> None:
    for module in ("seqq.batch", "seqq.sweepfile", "seqq.persist", "seqq.toolkit.viz",
                   "seqq.learners"):  # fmt: skip
        with pytest.raises(AttributeError, match=f"module '{module}' has no attribute 'nope'"):
            importlib.import_module(module).nope  # noqa: B018


def test_the_current_names_and_the_apps_do_not_warn() -> None:
    """In a fresh process, so that the apps' imports run here: none uses a moved name."""
    import subprocess
    import sys

    code = (
        "from seqq.experiments.batch import Results, load_results, run_sweep\n"
        "from seqq.persist import load, read_knowledge\n"
        "from seqq.toolkit.viz import AppModel, Chart, Portrayal, model_page\n"
        "import models.pursuit.app, models.foraging.app, seqq.experiments.report\n"
    )
    # an error for a DeprecationWarning whose message starts with "seqq.": moved_names' own
    flags = ["-W", "error:seqq.:DeprecationWarning"]
    subprocess.run([sys.executable, *flags, "-c", code], check=True, capture_output=True)


def test_a_deprecated_scan_reads_what_load_results_reads(tmp_path) -> None:
    import pandas as pd

    from seqq.experiments.batch import load_results, run_sweep
    from tests.experiments.toy_model import ToyModel

    run_sweep(ToyModel, {"rate": [0.3, 0.6]}, max_steps=5, out=tmp_path, number_processes=1,
              display_progress=False)  # fmt: skip
    with pytest.warns(DeprecationWarning, match="scan_results"):
        from seqq.experiments.batch import scan_results
    scan = scan_results(tmp_path)
    pd.testing.assert_frame_equal(scan.read("steps"), load_results(tmp_path).steps)


def test_the_reports_sweep_scan_is_its_results(tmp_path) -> None:
    from seqq.experiments.report import Sweep

    sweep = Sweep.__new__(Sweep)
    sweep.results = object()
    with pytest.warns(DeprecationWarning, match="use Sweep.results"):
        assert sweep.scan is sweep.results


def _every_module_of_seqq() -> None:
    """Import every module of ``seqq`` (each ``moved_names`` registers on import)."""
    import pkgutil

    import seqq

    for info in pkgutil.walk_packages(seqq.__path__, "seqq."):
        try:
            importlib.import_module(info.name)
        except ImportError:  # a module of an extra that is not installed here
            continue


def _documented_moves() -> dict[str, dict[str, str]]:
    """docs/upgrading.md's moved imports and renames: ``{old module: {old name: new}}``."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "upgrading.md").read_text()
    moves: dict[str, dict[str, str]] = {}
    for line in text.splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith("`seqq."):  # old module | names | new module
            module, new = cells[0].strip("`"), cells[2].strip("`")
            for name in cells[1].split(", "):
                moves.setdefault(module, {})[name.strip("`")] = f"{new}.{name.strip('`')}"
        elif len(cells) == 2 and cells[0].startswith("`seqq."):  # old path | new path: ...
            old = cells[0].strip("`").split("(")[0]
            module, _, name = old.rpartition(".")
            new = cells[1].split("`")[1].split("(")[0]
            moves.setdefault(module, {})[name] = new
    return moves


def test_docs_upgrading_lists_every_moved_name_and_its_new_place() -> None:
    from seqq.lazy import MOVED

    _every_module_of_seqq()
    assert set(MOVED) >= {"seqq.batch", "seqq.toolkit.viz", "seqq.experiments.batch"}
    assert _documented_moves() == MOVED
