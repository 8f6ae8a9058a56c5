"""Smoke run of the benchmark harness (no timed assertions: figures live in the benchmark)."""

from __future__ import annotations

import json
import re

import pytest

from benchmarks import bench


def test_team_and_arena_keep_the_paper_density():
    for n in bench.SIZES:
        predators, preys = bench.team(n)
        assert predators + preys == n
        assert predators == 5 * preys
        assert abs(n / bench.arena_side(n) ** 2 - 0.24) < 1e-12


def test_measure_times_every_implementation():
    res = bench.measure(24, repeats=2, block=48, warmup=1)
    assert set(res) == set(bench.IMPLEMENTATIONS)
    for figures in res.values():
        assert len(figures["samples"]) == 2
        assert figures["us"] > 0.0


def test_whole_trial_times_the_first_trial_to_its_end():
    res = bench.whole_trial(24, repeats=2)
    assert set(res) == set(bench.TRIAL_IMPLEMENTATIONS)
    for figures in res.values():
        assert len(figures["samples"]) == 2 and figures["us"] > 0.0
        # a trial ends when every prey is caught or at the step limit (500 by default)
        assert all(1 <= steps <= 500 for steps in figures["steps"])
        # steps 3-8 timed on their own, once per seed (these trials last longer)
        assert min(figures["steps"]) >= bench.EARLY_STEPS.stop
        assert len(figures["early"]) == 2 and figures["early_us"] > 0.0
    model = bench.build("improved-fast", 24, bench.SEED)
    while not model.trials_done:
        model.step()
    assert model.steps == res["improved-fast"]["steps"][0]


def test_quick_run_writes_the_doc_the_plot_and_the_raw_results(tmp_path, capsys):
    doc, image, raw = tmp_path / "perf.md", tmp_path / "perf.png", tmp_path / "raw.json"
    doc.write_text(f"# Perf\n\nnotes\n\n{bench.MARK_START}\nold\n{bench.MARK_END}\n\nmore\n")
    argv = ["--quick", "--sizes", "24", "--repeats", "1", "--no-memory"]
    assert bench.main([*argv, "--doc", str(doc), "--plot", str(image), "--json", str(raw)]) == 0
    text = doc.read_text()
    assert "notes" in text and "more" in text and "old" not in text
    assert "| 24 | improved |" in text
    assert "| 24 | improved-fast | " in text.split("first whole trial")[1]
    assert "| steps 3-8 |" in text
    assert image.stat().st_size > 0
    assert set(json.loads(raw.read_text())["sizes"]["24"]) == set(bench.IMPLEMENTATIONS)
    assert "boid_flockers" in capsys.readouterr().out


def test_peak_memory_runs_in_a_fresh_process():
    mem = bench.peak_memory("improved", 24, 2)
    assert mem["peak_mb"] >= mem["imports_mb"] > 0.0


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--sizes", "0"], "--sizes"),
        (["--sizes", "x"], "--sizes"),
        (["--repeats", "0"], "--repeats"),
    ],
)
def test_bad_arguments_exit_2_with_a_message(argv, named, capsys):
    assert bench.main(["--quick", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("python -m benchmarks.bench: error:")
    assert named in err and "actual value" in err and "from" in err


def test_files_that_cannot_be_read_or_written_are_one_line_before_timing(
    tmp_path, capsys, monkeypatch
):
    from seqq.experiments.cli import main as seqq_main

    def never(*args, **kwargs):
        raise AssertionError("timed before the files were checked")

    monkeypatch.setattr(bench, "run", never)
    (tmp_path / "bad.json").write_text("{")
    cases = [
        (
            ["--before", str(tmp_path / "none.json")],
            "--before: cannot read '.*none.json': No such",
        ),
        (
            ["--before", str(tmp_path / "bad.json")],
            "--before: cannot read '.*bad.json': Expecting",
        ),
        (["--json", str(tmp_path)], "--json: cannot write '.*': it is a folder"),
        (["--plot", str(tmp_path / "no" / "p.png")], "--plot: folder '.*no' does not exist"),
        (["--doc", str(tmp_path / "no" / "d.md")], "--doc: folder '.*no' does not exist"),
        (["--bogus"], "unrecognized arguments: --bogus"),
    ]
    for argv, message in cases:
        assert seqq_main(["bench", "--quick", *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.startswith("seqq bench: error: "), err
        assert re.search(message, err), err


def test_growth_is_the_ratio_of_the_two_sizes_per_part_and_figure():
    results = {
        "sizes": {"240": {"a": {"us": 2.0}}, "24000": {"a": {"us": 3.0}}},
        "trial": {
            "240": {"a": {"us": 1.0, "early_us": 4.0}, "b": {"us": 1.0}},
            "24000": {"a": {"us": 1.5, "early_us": 2.0}, "b": {"us": 2.0}},
        },
    }
    assert bench.growth(results) == {"a": 1.5}
    assert bench.growth(results, part="trial") == {"a": 1.5, "b": 2.0}
    assert bench.growth(results, part="trial", key="early_us") == {"a": 0.5}
    assert bench.growth({"sizes": {"240": {}}}) == {}


def test_the_toolkit_cost_benchmark_times_every_row():
    from benchmarks import toolkit_cost

    res = toolkit_cost.measure(repeats=2, steps=3, warmup=1)
    assert set(res) == set(toolkit_cost.IMPLEMENTATIONS)
    assert all(len(f["samples"]) == 2 and f["us"] > 0.0 for f in res.values())
    assert "boid_flockers / this" in toolkit_cost.report(res)
    assert "What the toolkit adds under improved" in toolkit_cost.report(res)
    model = toolkit_cost.build("improved")
    model.step()
    assert model.n_rules > 1 and toolkit_cost.build("improved-empty").n_rules == 1
    calls = toolkit_cost.build("task-calls")
    before = [robot.state for robot in calls.robots]
    calls.step()  # the task's methods alone: no robot senses, chooses or learns
    assert [robot.state for robot in calls.robots] == before


def test_the_toolkit_cost_report_pairs_the_rows_repeat_by_repeat():
    from benchmarks import toolkit_cost

    def row(*samples: float) -> dict:
        return {"us": sorted(samples)[len(samples) // 2], "samples": list(samples)}

    # the machine twice as slow in the second repeat: every row's time doubles with boid's
    res = {
        "improved": row(2.0, 4.0, 2.5),
        "task-calls": row(0.5, 1.0, 0.5),
        "mesa-step": row(0.5, 1.0, 0.5),
        "boid_flockers": row(60.0, 120.0, 60.0),
    }
    lines = toolkit_cost.report(res).splitlines()
    assert "| improved | 2.50 | 24.0 | 30.0 (24.0-30.0) |" in lines
    # the difference is taken within each repeat: 1.0, 2.0 and 1.5 us
    assert lines[-1].endswith("boid_flockers / that = 40.0; per repeat 60.0 (40.0-60.0)")
