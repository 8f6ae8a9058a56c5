"""The seqq command line: runs, output files, and one-line errors with exit status 2."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys

import pandas as pd
import pytest

from seqq.experiments.cli import main


def test_run_prints_trials_and_summary(capsys: pytest.CaptureFixture) -> None:
    status = main(["run", "--trials", "2", "--max-trial-steps", "30", "--seed", "3"])
    out = capsys.readouterr().out
    assert status == 0
    assert "trial  steps  completed" in out
    assert "2 trials," in out and "rules" in out
    assert "stopped by --max-steps" not in out


def test_run_cut_by_max_steps_says_so(capsys: pytest.CaptureFixture) -> None:
    status = main(["run", "--trials", "3", "--max-steps", "40", "--seed", "3"])
    out = capsys.readouterr().out
    assert status == 0
    assert "0 trials, 0 completed" in out
    assert "stopped by --max-steps 40, in trial 1 of 3 (0 ended); the run had not finished" in out


@pytest.mark.parametrize("algorithm", ["improved", "conventional"])
def test_run_writes_steps_and_trials(tmp_path, algorithm: str, capsys) -> None:
    out = tmp_path / "out"
    args = ["run", "--algorithm", algorithm, "--trials", "2", "--max-trial-steps", "20"]
    assert main([*args, "--seed", "1", "--out", str(out), "--format", "parquet"]) == 0
    steps = pd.read_parquet(out / "steps.parquet")
    trials = pd.read_parquet(out / "trials.parquet")
    assert {"Step", "Searching", "S0", "Surrounded", "Rules", "Trial"} <= set(steps.columns)
    assert list(trials["trial"]) == [1, 2]
    assert not list(out.glob(".*tmp"))  # no temporary file left behind
    assert main([*args, "--seed", "1", "--out", str(tmp_path / "csv")]) == 0
    again = pd.read_csv(tmp_path / "csv" / "steps.csv")
    pd.testing.assert_frame_equal(steps, again, check_dtype=False)


@pytest.mark.parametrize(
    ("argv", "pattern"),
    [
        (["run", "--alpha", "3"], r"alpha must be a number in \[0, 1\], actual value: 3\.0"),
        (["run", "--alpha", "x"], r"alpha must be a number in \[0, 1\], actual value: 'x'"),
        (["run", "--seed", "1.5"], r"seed must be an integer"),
        (["run", "--algorithm", "best"], r"algorithm must be one of"),
        (["run", "--bogus"], r"unrecognized arguments: --bogus$"),  # no near option
        (
            ["run", "--n_predators", "3"],  # a parameter as Python spells it
            r"unrecognized arguments: --n_predators 3; did you mean --n-predators\?$",
        ),
        (["run", "--sensing-radiuss", "2"], r"; did you mean --sensing-radius\?$"),
        (
            ["run", "--n_predators=3", "--max_trial_steps", "9"],
            r"did you mean --n-predators for --n_predators, --max-trial-steps for "
            r"--max_trial_steps\?$",
        ),
        (["reproduce", "--quik"], r"unrecognized arguments: --quik; did you mean --quick\?$"),
        (["run", "--n-predators", "900"], r"cannot place 904 robots"),
        (["run", "--max-steps", "0"], r"--max-steps must be an integer >= 1"),
        (["run", "--model", "nothing"], r"--model must look like 'module:Class'"),
        (["run", "--model", "no_such_module:X"], r"cannot import module 'no_such_module'"),
        (["run", "--model", "beacons.py:BeaconModel"], r"not a file: write 'beacons:BeaconModel'"),
        (
            ["run", "--model", "models.foraging.agents:Forager", "--trials", "1"],
            r"must name a model class .*'models.foraging.agents:Forager' \(a Mesa Agent, not",
        ),
        (["run", "--closing-step", "false"], r"unrecognized arguments: false"),
        (["nope"], r"unknown command 'nope'"),
    ],
)
def test_bad_input_is_one_line_with_status_2(argv: list[str], pattern: str, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    assert re.search(pattern, err), err


def test_help_shows_defaults_and_ranges(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["run", "--help"])
    assert exc.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "--sensing-radius" in out and "(default: 1.0)" in out
    assert "--trials" in out and "--seed" in out and "[0, 1]" in out
    assert re.search(r"--closing-step or --no- ?closing-step \(default: True\)", out)


def test_console_script_entry_point_runs() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "seqq.experiments.cli", "run", "--n-trials", "0"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("seqq run: error: n_trials must be an integer in [1,")
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    ("flags", "said"),
    [
        (["--seed", "-1"], "seed must be an integer in [0, 9223372036854775807], or None, "
         "actual value: -1"),
        (["--seed", "1.5"], "seed must be an integer in [0, 9223372036854775807], or None, "
         "actual value: '1.5'"),
        (["--alpha", "abc"], "alpha must be a number in [0, 1], actual value: 'abc'"),
    ],
)  # fmt: skip
def test_a_bad_flag_value_is_the_models_one_line_whatever_is_wrong(flags, said, capsys) -> None:
    """A value out of range and a text that is no number get the same kind of message."""
    assert main(["run", *flags]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == f"seqq run: error: {said}"


@pytest.mark.parametrize("command", ["reproduce", "report", "app"])
def test_a_missing_dependency_is_one_line_before_any_work(
    command: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture, tmp_path
) -> None:
    import seqq.experiments.cli

    monkeypatch.setitem(seqq.experiments.cli.NEEDS, command, ("numpy", "seqq_no_such_module"))
    assert main([command, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"seqq {command}: error: needs seqq_no_such_module, which are not installed; "
        "install them with: pip install seqq_no_such_module"
    )
    assert not (tmp_path / "out").exists()


def test_the_sisl_extra_is_named_when_missing(monkeypatch, capsys) -> None:
    import seqq.experiments.cli

    monkeypatch.setitem(seqq.experiments.cli.NEEDS, "sisl", ("numpy", "seqq_no_pygame"))
    assert main(["sisl"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "seqq sisl: error: needs seqq_no_pygame, which are not installed; "
        'install them with: pip install "seqq[sisl]"'
    )


def test_the_dask_extra_is_named_when_missing(monkeypatch, capsys, tmp_path) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    out = tmp_path / "out"
    assert main(["sweep", "batch/paper.toml", "--out", str(out), "--dask-workers", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'pip install "seqq[dask]"' in err
    assert not out.exists()


def test_run_finds_a_model_module_in_the_current_folder(tmp_path, monkeypatch, capsys) -> None:
    from tests.toolkit.test_model import tutorial_blocks

    (tmp_path / "line_model.py").write_text(tutorial_blocks()[0])
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(tmp_path))])
    monkeypatch.delitem(sys.modules, "line_model", raising=False)
    assert main(["run", "--model", "line_model:LineModel", "--trials", "2", "--seed", "1"]) == 0
    assert "trial" in capsys.readouterr().out
    sys.modules.pop("line_model", None)


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "--trials", "1"],
        ["run", "--trials", "1", "--format", "parquet"],
        ["sweep", "batch/foraging.toml", "--processes", "1"],
        ["reproduce", "--quick", "--processes", "1"],
        pytest.param(["sisl"], marks=pytest.mark.skipif(
            not all(importlib.util.find_spec(m) for m in ("pettingzoo", "pygame", "pymunk")),
            reason="seqq sisl needs the sisl extra",
        )),
    ],
    ids=["run", "run-parquet", "sweep", "reproduce", "sisl"],
)  # fmt: skip
def test_an_output_folder_that_cannot_be_written_is_one_line_before_the_run(
    argv: list[str], tmp_path, capsys, monkeypatch
) -> None:
    import seqq.experiments.reproduce
    import seqq.experiments.sisl
    import seqq.experiments.sweepfile

    def never(*args, **kwargs):
        raise AssertionError("the command ran before it checked its output folder")

    monkeypatch.setattr(seqq.experiments.reproduce, "reproduce", never)
    monkeypatch.setattr(seqq.experiments.sisl, "compare", never)
    monkeypatch.setattr(seqq.experiments.sweepfile.SweepSpec, "run", never)
    monkeypatch.setattr("seqq.experiments.cli._drive", never)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for out, message in [
        (blocker, r"--out must be a folder, actual value: '.*a-file' is a file$"),
        (blocker / "below", r"--out: cannot create the folder '.*below': Not a directory$"),
    ]:
        assert main([*argv, "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err
        assert re.search(message, err), err


def test_save_knowledge_into_a_folder_is_one_line_before_the_run(tmp_path, capsys) -> None:
    assert main(["run", "--trials", "1", "--save-knowledge", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(f"--save-knowledge: cannot write '{tmp_path}': it is a folder"), err
