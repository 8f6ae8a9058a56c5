"""The report reads the per-step table one run at a time: the same numbers as the whole frame.

A small pursuit sweep is read both ways through :func:`seqq.experiments.batch.load_results`: its
tables whole (``results.steps``) and part by part (``results.map``, with columns and run
filters); the report's reductions (:class:`seqq.experiments.report.Sweep`) are checked, number
for number, against the whole-frame formulas the report used before it streamed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from models.pursuit import PursuitModel
from seqq.experiments.batch import load_results, plan_runs, run_sweep
from seqq.experiments.figures import matrix
from seqq.experiments.report import read_sweep
from seqq.experiments.sweepfile import SweepFileError, load_sweep

CASES = [{"n_predators": 6, "n_preys": 2}, {"n_predators": 10, "n_preys": 2}]


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "paper"
    run_sweep(
        PursuitModel,
        {"algorithm": ["improved", "conventional"], "n_trials": 3, "max_trial_steps": 40},
        cases=CASES,
        iterations=3,
        max_steps=121,
        out=out,
        number_processes=1,
        display_progress=False,
    )
    return out


def test_the_methods_read_what_the_tables_hold(folder: Path, tmp_path: Path) -> None:
    whole = load_results(folder)
    scan = load_results(folder)
    pd.testing.assert_frame_equal(scan.read("steps"), whole.steps, check_exact=True)
    pd.testing.assert_frame_equal(scan.runs, whole.runs)
    parts = pd.concat(scan.iter_runs("steps"), ignore_index=True)
    pd.testing.assert_frame_equal(parts, whole.steps, check_exact=True)
    scan.write("steps", tmp_path / "steps.parquet")
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "steps.parquet"), whole.steps, check_exact=True
    )
    assert scan.columns("steps") == list(whole.steps.columns)
    assert {"n_predators", "n_preys"} <= set(whole.runs.columns)  # the cases' parameters


def test_columns_and_where_filter_the_whole_frame(folder: Path) -> None:
    whole = load_results(folder).steps
    columns = ["run_id", "step", "Searching"]
    where = {"algorithm": "improved", "n_predators": [10]}
    some = load_results(folder, columns={"steps": columns}, where=where)
    wanted = whole[(whole["algorithm"] == "improved") & (whole["n_predators"] == 10)]
    pd.testing.assert_frame_equal(
        some.steps, wanted[columns].reset_index(drop=True), check_exact=True
    )
    assert len(some.runs) == len(load_results(folder).runs)  # every record stays listed
    with pytest.raises(ValueError, match="where must name columns of the runs frame"):
        load_results(folder, where={"colour": "red"})


def test_the_methods_read_only_the_runs_that_load_results_chose(
    folder: Path, tmp_path: Path
) -> None:
    whole = load_results(folder).steps
    some = load_results(folder, where={"algorithm": "improved"})
    improved = whole[whole["algorithm"] == "improved"].reset_index(drop=True)
    pd.testing.assert_frame_equal(some.read("steps"), improved, check_exact=True)
    pd.testing.assert_frame_equal(
        pd.concat(some.iter_runs("steps"), ignore_index=True), improved, check_exact=True
    )
    some.write("steps", tmp_path / "improved.parquet")
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "improved.parquet"), improved, check_exact=True
    )
    # a method's where narrows the chosen runs further: both must match
    both = some.read("steps", where={"n_predators": 10})
    assert set(both["algorithm"]) == {"improved"} and set(both["n_predators"]) == {10}
    assert some.run_ids({"algorithm": "conventional"}) == []


def test_a_table_is_read_when_first_asked_for(folder: Path, monkeypatch) -> None:
    read: list[str] = []
    real = pq.read_table

    def counted(path, *args, **kwargs):
        read.append(Path(path).parent.name)
        return real(path, *args, **kwargs)

    monkeypatch.setattr(pq, "read_table", counted)
    results = load_results(folder)
    assert read == []  # the records and the parts' footers, no table's data
    trials = results.trials
    assert set(read) == {"trials"} and len(read) == len(results.finished)
    assert results.tables["trials"] is trials  # read once, then kept
    assert sorted(results.tables) == ["steps", "trials"]
    assert set(read) == {"trials"}  # and steps not yet


def test_report_reductions_equal_the_whole_frame_formulas(folder: Path) -> None:
    sweep = read_sweep(folder, curves=("Searching",))
    steps = load_results(folder).steps
    # read_sweep's curves, as it computed them from the whole frame
    first = steps[steps["Trial"] == 1].groupby("run_id")["Searching"].mean()
    whole = steps.groupby("run_id")["Searching"].mean()
    per_run = sweep.per_run.set_index("run_id")
    assert per_run["searching_trial1"].to_dict() == first.to_dict()
    assert per_run["searching_run"].to_dict() == whole.to_dict()
    # Figure 4's matrices, Figure 5's trial ends and epsilon, the weights claim's final rows
    in_first = sweep.step_means(["Searching", "S0"], "TrialStep", trial=1)
    by_trial = sweep.step_means(["Searching"], "Trial")
    ends = sweep.trial_ends(["W1_a1"])
    for algorithm in sweep.algorithms():
        rows = steps[steps["algorithm"] == algorithm]
        for column in ("Searching", "S0"):
            want = matrix(rows[rows["Trial"] == 1], "run_id", "TrialStep", column)
            got = matrix(
                in_first[in_first["algorithm"] == algorithm], "run_id", "TrialStep", column
            )
            np.testing.assert_array_equal(got[0], want[0])
            np.testing.assert_array_equal(got[1], want[1])
        want = matrix(rows, "run_id", "Trial", "Searching")
        got = matrix(by_trial[by_trial["algorithm"] == algorithm], "run_id", "Trial", "Searching")
        np.testing.assert_array_equal(got[0], want[0])
        last = rows.sort_values("step", kind="stable").groupby(["run_id", "Trial"]).tail(1)
        last = last.sort_values(["run_id", "Trial"], kind="stable")
        mine = ends[ends["algorithm"] == algorithm]
        assert mine["W1_a1"].tolist() == last["W1_a1"].tolist()
        assert mine["step"].tolist() == last["step"].tolist()
    median = steps.groupby("Trial")["Epsilon"].median()
    assert sweep.step_median("Epsilon", "Trial").to_dict() == median.to_dict()
    final = sweep.reduce_steps(lambda rows: rows.tail(1), ["step", "Epsilon"], "final")
    want = steps.sort_values("step").groupby("run_id").tail(1).sort_values("run_id")
    assert final["Epsilon"].tolist() == want["Epsilon"].tolist()


def test_the_whole_frame_is_still_there(folder: Path) -> None:
    sweep = read_sweep(folder)
    pd.testing.assert_frame_equal(sweep.steps, load_results(folder).steps, check_exact=True)
    assert set(sweep.steps_of("improved")["algorithm"]) == {"improved"}
    assert sweep.values("n_predators", None) == [6, 10]


# -- cases: parameters that vary together ----------------------------------------------------
def test_cases_are_crossed_with_the_grid() -> None:
    runs = list(plan_runs(PursuitModel, {"algorithm": ["improved", "conventional"]},
                          cases=CASES, iterations=2))  # fmt: skip
    assert len(runs) == 2 * 2 * 2
    assert {(r.params["algorithm"], r.params["n_predators"]) for r in runs} == {
        (a, n) for a in ("improved", "conventional") for n in (6, 10)
    }
    assert len({r.run_id for r in runs}) == len(runs)


@pytest.mark.parametrize(
    ("cases", "match"),
    [
        ([{"n_predators": 6}, {"n_preys": 2}], "every case must set the same parameters"),
        ([{"algorithm": "improved"}], "both in parameters and in cases"),
        ([{"n_predators": 6}, {"n_predators": 6}], "twice"),
        ([{"n_predators": 0}], "n_predators must be"),
        ([], "at least one case"),
    ],
)
def test_bad_cases_are_refused(cases: list, match: str) -> None:
    with pytest.raises((TypeError, ValueError), match=match):
        list(plan_runs(PursuitModel, {"algorithm": "improved"}, cases=cases))


def test_sweep_files_take_cases(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(
        'model = "models.pursuit:PursuitModel"\n[sweep]\nalgorithm = ["improved"]\n'
        "[[cases]]\nn_predators = 5\nwidth = 5.0\n[[cases]]\nn_predators = 40\nwidth = 14.1\n"
    )
    assert load_sweep(path).cases == [
        {"n_predators": 5, "width": 5.0},
        {"n_predators": 40, "width": 14.1},
    ]
    path.write_text(
        'model = "models.pursuit:PursuitModel"\n[fixed]\nwidth = 5.0\n'
        "[[cases]]\nn_predators = 5\nwidth = 5.0\n"
    )
    with pytest.raises(SweepFileError, match="is in \\[\\[cases\\]\\] and in \\[fixed\\]"):
        load_sweep(path)
