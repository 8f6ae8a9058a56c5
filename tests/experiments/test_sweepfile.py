"""Tests of seqq.experiments.sweepfile: checking sweep files and the ``seqq sweep`` command."""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest

from seqq.experiments.batch import load_results, run_sweep
from seqq.experiments.sweepfile import (
    SweepFileError,
    SweepSpec,
    add_sweep_arguments,
    load_sweep,
    sweep_command,
)
from tests.experiments.toy_model import ToyModel

ROOT = Path(__file__).resolve().parents[2]
TIMING = ["started", "finished", "wall_seconds", "host", "pid"]

VALID = """\
model = "tests.experiments.toy_model:ToyModel"
replicates = 2
max_steps = 30
data_collection_period = 2
base_seed = 7
seed_mode = "independent"
description = "a toy sweep"

[fixed]
n_trials = 2
label = "b"

[sweep]
rate = [0.25, 0.75]
"""


def write(tmp_path: Path, text: str, name: str = "toy.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="seqq sweep")
    add_sweep_arguments(parser)
    return parser.parse_args(argv)


def test_a_valid_file_loads_into_a_frozen_spec(tmp_path: Path) -> None:
    spec = load_sweep(write(tmp_path, VALID))
    assert spec.model_cls is ToyModel
    assert (spec.replicates, spec.max_steps, spec.data_collection_period) == (2, 30, 2)
    assert (spec.base_seed, spec.seed_mode, spec.description) == (7, "independent", "a toy sweep")
    assert spec.fixed == {"n_trials": 2, "label": "b"}
    assert spec.sweep == {"rate": [0.25, 0.75]}
    assert spec.parameters == {"n_trials": 2, "label": "b", "rate": [0.25, 0.75]}
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.replicates = 3  # type: ignore[misc]


def test_defaults_and_canonical_values(tmp_path: Path) -> None:
    spec = load_sweep(
        write(tmp_path, 'model = "tests.experiments.toy_model:ToyModel"\n[sweep]\nrate = [0, 1]\n')
    )
    assert (spec.replicates, spec.max_steps, spec.seed_mode, spec.fixed) == (1, 1000, "paired", {})
    assert spec.sweep == {"rate": [0.0, 1.0]}
    assert all(type(v) is float for v in spec.sweep["rate"])


def test_running_a_spec_equals_run_sweep(tmp_path: Path) -> None:
    spec = load_sweep(write(tmp_path, VALID))
    summary = spec.run(tmp_path / "out", number_processes=1, display_progress=False)
    assert (summary.total, summary.done, summary.failed) == (4, 4, 0)
    results = load_results(tmp_path / "out")
    assert results.sweep["definition"]["seed_mode"] == "independent"
    assert set(results.steps["step"] % 2) <= {0, 1}  # even steps and each run's last
    assert sorted(results.runs["rate"].unique()) == [0.25, 0.75]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            'model = "tests.experiments.toy_model:ToyModel"\nrepeats = 3\n',
            r"unknown key 'repeats'; known keys: model, replicates",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[sweeps]\nrate = [0.5]\n',
            r"unknown section 'sweeps'.*\[fixed\], \[sweep\]",
        ),
        ("replicates = 2\n", r"key 'model' is missing; write model"),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[fixed]\nmax_steps = 5\n',
            r"\[fixed\] key 'max_steps' is not a parameter of ToyModel; .*"
            r"\(top-level keys must come before the first \[section\]\)",
        ),
        (
            'model = "tests.experiments.toy_model.ToyModel"\n',
            r"key 'model' must be a string \"module:Class\", "
            r"actual value: 'tests.experiments.toy_model.ToyModel'",
        ),
        ("model = 3\n", r"key 'model' must be a string \"module:Class\", actual value: 3"),
        (
            'model = "no_such_package.models:Model"\n',
            r"key 'model': cannot import module 'no_such_package.models' \(ModuleNotFoundError",
        ),
        (
            'model = "tests.experiments.toy_model:NoModel"\n',
            r"key 'model': module 'tests.experiments.toy_model' has no 'NoModel'",
        ),
        (
            'model = "tests.experiments.toy_model:CRASH_ENV"\n',
            r"key 'model' must name a class, actual value: "
            r"'tests.experiments.toy_model:CRASH_ENV' is a str",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\nreplicates = 0\n',
            r"key 'replicates': replicates must be an integer in \[1, inf., actual value: 0",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\nreplicates = "50"\n',
            r"key 'replicates': replicates must be an integer .*actual value: '50'",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\nmax_steps = 2.5\n',
            r"key 'max_steps': max_steps must be an integer in \[1, inf., actual value: 2.5",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\nseed_mode = "crn"\n',
            r"key 'seed_mode': seed_mode must be one of 'paired', 'independent', "
            r"actual value: 'crn'",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\nbase_seed = -1\n',
            r"key 'base_seed': base_seed must be an integer in \[0, 9223372036854775807\], "
            r"actual value: -1",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\nfixed = 3\n',
            r"'fixed' must be a section \[fixed\] of parameters, actual value: 3",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[fixed]\nspeed = 2\n',
            r"\[fixed\] key 'speed' is not a parameter of ToyModel; "
            r"known parameters: rate, n_trials",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[fixed]\nrate = 1.5\n',
            r"\[fixed\] key 'rate': rate must be a number in \[0, 1\], actual value: 1.5",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[fixed]\nrate = [0.5]\n',
            r"\[fixed\] key 'rate' must be a single value; a swept parameter goes in \[sweep\]",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[sweep]\nlabel = ["a", "c"]\n',
            r"\[sweep\] key 'label': label must be one of 'a', 'b', actual value: 'c'",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[sweep]\nn_trials = [1, true]\n',
            r"\[sweep\] key 'n_trials': n_trials must be an integer .*actual value: True",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[sweep]\nrate = []\n',
            r"\[sweep\] key 'rate' must be a non-empty list of values, actual value: \[\]",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[sweep]\nrate = 0.5\n',
            r"\[sweep\] key 'rate' must be a non-empty list of values, actual value: 0.5",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[sweep]\nseed = [1, -2]\n',
            r"\[sweep\] key 'seed': seed must be an integer in \[0, ",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n'
            "[fixed]\nrate = 0.5\n[sweep]\nrate = [0.1]\n",
            r"parameter 'rate' is in both \[fixed\] and \[sweep\]",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\nmax_steps = \n',
            r"invalid TOML: .*\(at line 2, column 13\)",
        ),
        (
            'model = "tests.experiments.toy_model:ToyModel"\n[sweep]\nn_trials = [1, 2, 1]\n',
            r"\[sweep\] key 'n_trials' lists the value 1 twice; each combination must be a "
            r"distinct run$",
        ),
        (  # what depends on several parameters, for every combination, before any run
            'model = "models.pursuit:PursuitModel"\n[sweep]\nn_predators = [20, 200]\n',
            r"the runs with n_predators=200: cannot place 204 robots at min_distance 0\.6 in a "
            r"10 x 10 arena",
        ),
        (
            'model = "models.foraging:ForagingModel"\n[fixed]\nepsilon = 0.005\n'
            '[sweep]\nalgorithm = ["improved", "conventional"]\n',
            r"the runs with algorithm='improved': epsilon must be in \[epsilon_min=0\.01, 1\]",
        ),
    ],
)
def test_mistakes_name_the_file_and_the_key(tmp_path: Path, text: str, match: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(SweepFileError, match=match) as info:
        load_sweep(path)
    assert str(info.value).startswith(f"{path}: ")


def test_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match=r"sweep file not found: .*absent.toml"):
        load_sweep(tmp_path / "absent.toml")


def test_sweep_file_error_is_a_value_error() -> None:
    assert issubclass(SweepFileError, ValueError)
    assert issubclass(SweepSpec, object) and dataclasses.is_dataclass(SweepSpec)


# --- the command line ---------------------------------------------------------------------


def test_sweep_command_returns_0_when_every_run_is_ok(tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = parse(
        str(write(tmp_path, VALID)), "--out", str(out), "--processes", "1", "--no-progress"
    )
    assert sweep_command(args) == 0
    assert len(load_results(out).runs) == 4


def test_sweep_command_returns_1_when_a_run_fails(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, VALID.replace("n_trials = 2", "n_trials = 2\nfail_at = 1"))
    args = parse(str(path), "--out", str(tmp_path / "out"), "--processes", "1")
    assert sweep_command(args) == 1
    out = capsys.readouterr().out
    assert "sweep: 4 runs, 0 ok (0 resumed), 4 failed" in out
    assert out.rstrip().endswith(": RuntimeError: toy failure at step 1")
    # without the progress bar, the one line goes to stderr, prefixed once
    args = parse(str(path), "--out", str(tmp_path / "quiet"), "--processes", "1", "--no-progress")
    assert sweep_command(args) == 1
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("seqq sweep: 4 runs, 0 ok (0 resumed), 4 failed, ")
    assert line.endswith(": RuntimeError: toy failure at step 1")


def test_sweep_command_default_out_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write(tmp_path, VALID, name="alpha.toml")
    monkeypatch.chdir(tmp_path)
    assert sweep_command(parse(str(path), "--processes", "1", "--no-progress")) == 0
    assert (tmp_path / "results" / "sweeps" / "alpha" / "sweep.json").is_file()


@pytest.mark.parametrize(
    ("text", "argv", "match"),
    [
        ("model = 3\n", [], r"toy.toml: key 'model' must be a string"),
        (
            VALID,
            ["--processes", "0"],
            r"number_processes must be an integer in \[1, inf., or None, actual value: 0",
        ),
        (
            VALID,
            ["--dask-workers", "0"],
            r"--dask-workers must be an integer in \[1, inf., actual value: 0",
        ),
    ],
)
def test_sweep_command_returns_2_with_one_line_for_bad_input(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    text: str,
    argv: list[str],
    match: str,
) -> None:
    args = parse(str(write(tmp_path, text)), "--out", str(tmp_path / "out"), *argv)
    assert sweep_command(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("seqq sweep: error: ")
    assert re.search(match, err)


def test_sweep_command_refuses_a_folder_with_another_sweep(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path / "out")
    first = write(tmp_path, VALID)
    assert sweep_command(parse(str(first), "--out", out, "--processes", "1", "--no-progress")) == 0
    second = write(tmp_path, VALID.replace("max_steps = 30", "max_steps = 31"), "other.toml")
    assert (
        sweep_command(parse(str(second), "--out", out, "--processes", "1", "--no-progress")) == 2
    )
    err = capsys.readouterr().err
    assert "holds a different sweep (max_steps: 30 in the folder, 31 now)" in err
    assert "new folder" in err


def test_dask_workers_and_scheduler_are_mutually_exclusive(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as info:
        parse("x.toml", "--dask-workers", "2", "--scheduler", "tcp://127.0.0.1:8786")
    assert info.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_bad_input_from_a_real_process_prints_no_traceback(tmp_path: Path) -> None:
    path = write(tmp_path, '[fixed]\nrate = 0.5\nmodel = "tests.experiments.toy_model:ToyModel"\n')
    code = (
        "import argparse, sys\n"
        "from seqq.experiments.sweepfile import add_sweep_arguments, sweep_command\n"
        "parser = argparse.ArgumentParser(prog='seqq sweep')\n"
        "add_sweep_arguments(parser)\n"
        "sys.exit(sweep_command(parser.parse_args(sys.argv[1:])))\n"
    )
    env = os.environ | {
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    }
    done = subprocess.run(
        [sys.executable, "-c", code, str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"seqq sweep: error: {path}: key 'model' is missing at the top (it is in [fixed]; "
        'top-level keys must come before the first [section]); write model = "module:Class"'
    ]
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_sweep_command_on_a_local_dask_cluster(tmp_path: Path) -> None:
    pytest.importorskip("distributed", reason="the dask extra is not installed")
    path = write(tmp_path, VALID)
    serial, dask = tmp_path / "serial", tmp_path / "dask"
    assert (
        sweep_command(parse(str(path), "--out", str(serial), "--processes", "1", "--no-progress"))
        == 0
    )
    assert (
        sweep_command(parse(str(path), "--out", str(dask), "--dask-workers", "2", "--no-progress"))
        == 0
    )
    a, b = load_results(serial), load_results(dask)
    for name in a.tables:
        pd.testing.assert_frame_equal(a.tables[name], b.tables[name])
    pd.testing.assert_frame_equal(a.runs.drop(columns=TIMING), b.runs.drop(columns=TIMING))


def test_run_sweep_checks_every_combination_before_any_run(tmp_path: Path) -> None:
    from models.foraging import ForagingModel

    with pytest.raises(ValueError, match=r"^the runs with n_patches=15: n_patches=15 of "):
        run_sweep(ForagingModel, {"n_patches": [1, 15]}, out=tmp_path / "out")
    assert not (tmp_path / "out").exists()  # refused before the folder is made
