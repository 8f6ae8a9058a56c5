"""The report of one sweep of any model: the foraging model's, from a small sweep."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from models.foraging.experiment import EXPERIMENT
from seqq.experiments.cli import main
from seqq.experiments.sweep_report import build_sweep_report

SWEEP = """
model = "models.foraging:ForagingModel"
replicates = 3
max_steps = 301
data_collection_period = 5
base_seed = 7
seed_mode = "paired"

[fixed]
n_trials = 3
max_trial_steps = 100

[sweep]
algorithm = [{algorithms}]
"""


def _sweep(tmp_path: Path, algorithms: str) -> Path:
    spec = tmp_path / "small.toml"
    spec.write_text(SWEEP.format(algorithms=algorithms))
    out = tmp_path / "small"
    assert main(["sweep", str(spec), "--out", str(out), "--processes", "1", "--no-progress"]) == 0
    return out


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = _sweep(tmp_path_factory.mktemp("sweep"), '"conventional", "shared_table", "shared_kb"')
    assert main(["report", str(out)]) == 0
    return out


def test_every_output_exists(report: Path) -> None:
    for name in ["report.md", "report.html", "tables/execution.csv", "tables/verdicts.csv"]:
        assert (report / name).is_file(), name
    for name in ["fig_execution.png", "fig_learning.png", "fig_reporters.png"]:
        assert (report / "figures" / name).stat().st_size > 10_000, name
    md = (report / "report.md").read_text()
    assert md.startswith("# ForagingModel: the algorithms compared")
    assert "Does the knowledge base K help (on a shared table)?" in md


def test_the_numbers_are_the_datas(report: Path) -> None:
    trials = pd.concat(pd.read_parquet(p) for p in sorted((report / "trials").rglob("*.parquet")))
    table = pd.read_csv(report / "tables" / "execution.csv").set_index("algorithm")
    per_run = trials.groupby(["algorithm", "run_id"])["steps"].mean()
    for algorithm, values in per_run.groupby(level=0):
        assert table.loc[algorithm, "median"] == pytest.approx(values.median())
        assert table.loc[algorithm, "replicates"] == 3
    verdicts = pd.read_csv(report / "tables" / "verdicts.csv")
    assert list(verdicts["variant"]) == ["shared_table", "shared_kb"]
    assert verdicts["answer"].str.match(r"^(yes|no)").all()


def test_a_sweep_without_the_baseline_is_one_line(tmp_path: Path, capsys) -> None:
    out = _sweep(tmp_path, '"improved"')
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("must include algorithm 'conventional', the baseline; it has improved")
    assert len(err.splitlines()) == 1


def test_the_experiment_beside_the_model_gives_the_baseline(report: Path, tmp_path: Path) -> None:
    """Given another experiment, its baseline and comparisons are the report's."""
    folder = tmp_path / "copy"
    shutil.copytree(report, folder)
    other = replace(
        EXPERIMENT, baseline="shared_table", comparisons=(("shared_kb", "shared_table", "K?"),)
    )
    build_sweep_report(folder, other)
    table = pd.read_csv(folder / "tables" / "execution.csv").set_index("algorithm")
    assert table.loc["shared_table", "ratio_to_shared_table"] == 1.0
    verdicts = pd.read_csv(folder / "tables" / "verdicts.csv")
    assert list(verdicts["question"]) == ["K?"]
    # without one, the model's own: foraging's, whose baseline is conventional
    build_sweep_report(folder)
    assert "ratio_to_conventional" in pd.read_csv(folder / "tables" / "execution.csv")


def test_a_second_swept_parameter_is_compared_setting_by_setting(tmp_path: Path) -> None:
    """Runs of different settings are never pooled as replicates of one."""
    spec = tmp_path / "two.toml"
    spec.write_text(
        SWEEP.format(algorithms='"conventional", "shared_table"').replace(
            "replicates = 3", "replicates = 2"
        )
        + "n_robots = [6, 3]\n"
    )
    out = tmp_path / "two"
    assert main(["sweep", str(spec), "--out", str(out), "--processes", "1", "--no-progress"]) == 0
    assert main(["report", str(out)]) == 0
    table = pd.read_csv(out / "tables" / "execution.csv")
    assert list(zip(table["n_robots"], table["algorithm"], strict=True)) == [
        (6, "conventional"), (6, "shared_table"), (3, "conventional"), (3, "shared_table")
    ]  # fmt: skip
    assert (table["replicates"] == 2).all()
    trials = pd.concat(pd.read_parquet(p) for p in sorted((out / "trials").rglob("*.parquet")))
    per_run = trials.groupby(["n_robots", "algorithm", "run_id"])["steps"].mean()
    medians = per_run.groupby(level=[0, 1]).median()
    for row in table.itertuples():
        assert row.median == pytest.approx(medians[(row.n_robots, row.algorithm)])
    verdicts = pd.read_csv(out / "tables" / "verdicts.csv")
    assert list(verdicts["n_robots"]) == [6, 3]
    md = (out / "report.md").read_text()
    assert "2 algorithms at each setting of `n_robots` (6, 3), 2 replicates each" in md
    assert "| n_robots | algorithm | replicates |" in md


def test_a_pursuit_sweep_reports_its_own_reporters(tmp_path: Path) -> None:
    """The pursuit model declares every shared reporter too: the bookkeeping ones are not drawn."""
    spec = tmp_path / "pursuit.toml"
    spec.write_text(
        'model = "models.pursuit:PursuitModel"\nreplicates = 2\nmax_steps = 101\nbase_seed = 1\n'
        "[fixed]\nn_trials = 2\nmax_trial_steps = 50\n"
        '[sweep]\nalgorithm = ["improved", "conventional"]\n'
    )
    out = tmp_path / "pursuit"
    assert main(["sweep", str(spec), "--out", str(out), "--processes", "1", "--no-progress"]) == 0
    assert main(["report", str(out)]) == 0
    md = (out / "report.md").read_text()
    assert "figures/fig_reporters.png" in md
    assert (out / "figures" / "fig_reporters.png").stat().st_size > 10_000


def test_runs_cut_by_max_steps_are_said_in_the_sweep_summary_and_the_report(
    tmp_path: Path, capsys
) -> None:
    spec = tmp_path / "cut.toml"
    # 3 trials of up to 100 steps do not fit in 120 steps: every run is cut
    spec.write_text(SWEEP.format(algorithms='"conventional", "shared_kb"').replace("301", "120"))
    out = tmp_path / "cut"
    assert main(["sweep", str(spec), "--out", str(out), "--processes", "1", "--no-progress"]) == 0
    said = capsys.readouterr().err  # with --no-progress, only when something is wrong
    assert "6 runs, 6 ok" in said
    assert "warning: 6 of the runs stopped at max_steps (120) with trials still to run" in said
    assert main(["report", str(out)]) == 0
    err = capsys.readouterr().err
    assert "seqq report: warning: 6 of the 6 runs (conventional: 3, shared_kb: 3) stopped" in err
    md = (out / "report.md").read_text()
    assert "**Warning: 6 of the 6 runs (conventional: 3, shared_kb: 3) stopped at max_steps" in md


def test_a_full_sweep_gives_no_cut_warning(report: Path, capsys) -> None:
    assert "Warning" not in (report / "report.md").read_text()
    assert main(["report", str(report)]) == 0
    assert "warning" not in capsys.readouterr().err


def test_a_sweep_that_leaves_the_algorithm_at_its_default_is_one_line(
    tmp_path: Path, capsys
) -> None:
    spec = tmp_path / "alpha.toml"
    spec.write_text(SWEEP.replace("algorithm = [{algorithms}]", "alpha = [0.1, 0.5]"))
    out = tmp_path / "alpha"
    assert main(["sweep", str(spec), "--out", str(out), "--processes", "1", "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "must include algorithm 'conventional', the baseline" in err


def test_a_missing_folder_or_one_without_a_finished_trial_is_one_line(
    tmp_path: Path, capsys
) -> None:
    assert main(["report", str(tmp_path / "nowhere")]) == 2
    assert "no such folder: " in capsys.readouterr().err
    spec = tmp_path / "short.toml"
    spec.write_text(SWEEP.format(algorithms='"conventional"').replace("301", "50"))
    out = tmp_path / "short"
    assert main(["sweep", str(spec), "--out", str(out), "--processes", "1", "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert "has finished runs, but none of them finished a trial: max_steps (50)" in err


def test_another_models_experiment_is_refused_in_one_line(report: Path, capsys) -> None:
    assert main(["report", str(report), "--experiment", "pursuit"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "ForagingModel, and the experiment 'pursuit' is models.pursuit:PursuitModel" in err
