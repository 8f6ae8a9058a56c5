"""Robustness: every parameter set, fuzzed command lines and sweep files, long and odd runs."""

from __future__ import annotations

import contextlib
import io
import math
import re
import time
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from models.foraging import PARAMETERS as FORAGING_PARAMETERS
from models.pursuit import PARAMETERS, PursuitModel
from seqq.arena import max_random_packing
from seqq.experiments.cli import main
from seqq.experiments.sweepfile import SweepFileError, load_sweep
from tests.pursuit.test_model import run_checked

FUZZ = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


# -- the parameter space ---------------------------------------------------------------------
def unit() -> st.SearchStrategy[float]:
    return st.floats(0.0, 1.0)


@st.composite
def valid_parameters(draw: st.DrawFn) -> dict:
    """Any valid parameter set whose team can be placed, of a size that runs quickly.

    Arenas stay below 30 x 30 and sensing radii above 0.05, since the cell list grows with
    (width / sensing_radius) * (height / sensing_radius); see docs/guarantees.md.
    """
    width, height = draw(st.floats(1.0, 30.0)), draw(st.floats(1.0, 30.0))
    n_predators, n_preys = draw(st.integers(1, 12)), draw(st.integers(1, 6))
    # not below 1e-6: see test_a_subnormal_min_distance_is_handled
    min_distance = draw(st.one_of(st.just(0.0), st.floats(1e-6, 1.5)))
    assume(2 * (n_predators + n_preys) <= max_random_packing(width, height, min_distance))
    epsilon = draw(unit())
    return dict(
        algorithm=draw(st.sampled_from(PARAMETERS["algorithm"].choices)),
        n_predators=n_predators,
        n_preys=n_preys,
        width=width,
        height=height,
        sensing_radius=draw(st.floats(0.05, 60.0)),  # beyond the arena too
        max_step=draw(st.floats(0.01, 3.0)),
        prey_step=draw(st.floats(0.0, 3.0)),
        min_distance=min_distance,
        n_sectors=draw(st.integers(2, 16)),
        alpha=draw(unit()),
        gamma=draw(unit()),
        epsilon=epsilon,
        epsilon_decay=draw(st.floats(0.0, 1.0, exclude_min=True)),
        epsilon_min=draw(st.floats(0.0, epsilon)),
        reward_approach=draw(st.floats(-10.0, 10.0)),
        reward_away=draw(st.floats(-10.0, 10.0)),
        surround=draw(st.sampled_from(PARAMETERS["surround"].choices)),
        body_radius=draw(st.one_of(st.none(), st.floats(0.0, 2.0))),
        frame=draw(st.sampled_from(PARAMETERS["frame"].choices)),
        n_trials=draw(st.integers(1, 4)),
        max_trial_steps=draw(st.integers(1, 30)),
        share_every=draw(st.integers(1, 5)),
        impressibility=draw(unit()),
        expertise=draw(st.sampled_from(PARAMETERS["expertise"].choices)),
        target_ttl=draw(st.one_of(st.none(), st.integers(1, 20))),
        guide_limit=draw(st.one_of(st.none(), st.integers(1, 30))),
        closing_step=draw(st.booleans()),
        knowledge=None,
        resume=False,
        step_data=draw(st.sampled_from(PARAMETERS["step_data"].choices)),
        engine=draw(st.sampled_from(PARAMETERS["engine"].choices)),
        seed=draw(st.integers(0, 2**63 - 1)),
    )


@FUZZ
@given(params=valid_parameters())
def test_any_valid_parameter_set_runs_all_its_trials_with_the_invariants(params: dict) -> None:
    assert set(params) == set(PARAMETERS)  # the whole parameter space
    model = PursuitModel(**params)
    run_checked(model, params["n_trials"] * params["max_trial_steps"] + 2)
    assert not model.running
    assert model.trials_done == params["n_trials"]
    assert len(model.knowledge.rules) <= 2 ** params["n_sectors"]


#: Values no parameter accepts, whatever its kind.
NEVER_VALID = [[1], {"a": 1}, object(), (1, 2), b"1", 1j]


@st.composite
def invalid_value(draw: st.DrawFn) -> tuple[str, object]:
    name = draw(st.sampled_from(sorted(PARAMETERS)))
    p = PARAMETERS[name]
    options: list = list(NEVER_VALID)
    if p.kind is bool:
        options += [0, 1, "yes", 1.0]
    elif p.kind is str:
        options += [3, 2.5, True]
        if p.choices is not None:
            options += ["", "x" + p.choices[0], p.choices[0].upper() + "!"]
    else:
        options += [True, "1", str(p.default), math.nan]
        if p.kind is int:
            options += [1.5, 2.0]
        else:
            options += [math.inf, -math.inf]
        if p.low is not None:
            options += [p.low - 1] + ([p.low] if p.low_open else [])
        if p.high is not None:
            options += [p.high + 1] + ([p.high] if p.high_open else [])
    if not p.allow_none:
        options.append(None)
    return name, draw(st.sampled_from(options))


@FUZZ
@given(bad=invalid_value())
def test_any_invalid_value_is_refused_naming_its_parameter(bad: tuple[str, object]) -> None:
    name, value = bad
    with pytest.raises((ValueError, TypeError)) as exc:
        PursuitModel(**{name: value})
    assert name in str(exc.value)
    assert "\n" not in str(exc.value)


@settings(FUZZ, max_examples=20)
@given(name=st.text(min_size=1, max_size=12).filter(lambda s: s not in PARAMETERS))
def test_an_unknown_parameter_is_refused_by_name(name: str) -> None:
    with pytest.raises(TypeError, match="unknown parameter"):
        PursuitModel(**{name: 1})


# -- degenerate settings ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "params",
    [
        dict(n_predators=1),  # one predator
        dict(n_preys=1),  # one prey
        dict(n_predators=1, n_preys=1),
        dict(n_predators=2, n_preys=7),  # more preys than predators
        dict(sensing_radius=40.0),  # senses the whole arena
        dict(width=3.0, height=3.0, sensing_radius=10.0, n_predators=6, n_preys=2),
        dict(min_distance=0.0, body_radius=0.0),  # robots may touch
        dict(max_trial_steps=1, n_trials=3),
        dict(prey_step=0.0, epsilon=0.0, epsilon_min=0.0),
        dict(n_sectors=2, surround="hull"),
    ],
)
@pytest.mark.parametrize("algorithm", ["improved", "conventional"])
def test_degenerate_settings_run_correctly(params: dict, algorithm: str) -> None:
    base = dict(n_trials=2, max_trial_steps=40, seed=1, algorithm=algorithm)
    model = PursuitModel(**{**base, **params})
    run_checked(model, 120)
    assert model.trials_done >= 1


@pytest.mark.parametrize("min_distance", [1.4, 1.9, 2.5, 5.0, 50.0])
def test_nearly_impossible_placement_fails_fast_and_clearly(min_distance: float) -> None:
    start = time.perf_counter()
    try:
        model = PursuitModel(min_distance=min_distance, n_trials=1, max_trial_steps=5, seed=0)
    except ValueError as exc:
        assert re.search(r"min_distance", str(exc)), exc
        assert "lower min_distance or the team sizes, or enlarge the arena" in str(exc)
    else:
        run_checked(model, 5)
    assert time.perf_counter() - start < 5.0


def test_a_subnormal_min_distance_is_handled() -> None:
    model = PursuitModel(min_distance=1e-200, n_trials=1, max_trial_steps=5, seed=0)
    run_checked(model, 5)


@pytest.mark.parametrize(
    "params",
    [dict(width=3000.0, height=3000.0), dict(sensing_radius=1e-6), dict(width=1e6, height=0.5)],
)
def test_huge_or_sparse_arenas_build_fast(params: dict) -> None:
    """The cell list caps its number of cells, so any allowed arena builds at once."""
    start = time.perf_counter()
    model = PursuitModel(n_trials=1, max_trial_steps=5, seed=0, **params)
    assert model.arena.nx * model.arena.ny <= 4096
    run_checked(model, 5)
    assert time.perf_counter() - start < 5.0


def test_zero_trials_and_zero_steps_are_refused() -> None:
    with pytest.raises(ValueError, match=r"n_trials must be an integer in \[1, .*actual value: 0"):
        PursuitModel(n_trials=0)
    with pytest.raises(ValueError, match=r"max_trial_steps must be .*actual value: 0"):
        PursuitModel(max_trial_steps=0)


# -- long runs -------------------------------------------------------------------------------
def memory_after(model: PursuitModel, trials: int) -> int:
    while model.trials_done < trials:
        model.step()
        if model.at_trial_boundary:
            assert len(model.knowledge.rules) <= 2**model.n_sectors
    return tracemalloc.get_traced_memory()[0]


@pytest.mark.slow
def test_two_thousand_trials_keep_memory_bounded_with_step_data_last() -> None:
    params = dict(
        n_predators=4, n_preys=1, width=4.0, height=4.0, sensing_radius=3.0, n_sectors=4,
        n_trials=2000, max_trial_steps=3, seed=5, closing_step=False,
    )  # fmt: skip
    tracemalloc.start()
    try:
        lean = PursuitModel(**params, step_data="last")
        early = memory_after(lean, 200)
        late = memory_after(lean, 2000)
        full = PursuitModel(**params)
        full_early = memory_after(full, 200)
        full_late = memory_after(full, 500)
    finally:
        tracemalloc.stop()
    # only the trials table grows: one row of 7 values a trial (about 120 bytes)
    lean_rate, full_rate = (late - early) / 1800, (full_late - full_early) / 300
    assert lean_rate < 200, lean_rate
    # one row of 17 values per step grows much faster, even with 3 steps a trial
    assert full_rate > 2 * lean_rate, (full_rate, lean_rate)
    assert len(lean.trials_frame()) == 2000
    assert len(lean.datacollector.model_vars["Trial"]) == 1
    assert len(lean.knowledge.rules) <= 2**4
    assert len(full.datacollector.model_vars["Trial"]) == full.steps + 1
    assert not lean.running or lean.trials_done == 2000


def test_step_data_last_keeps_the_latest_row_and_every_trial() -> None:
    lean = PursuitModel(seed=2, n_trials=3, max_trial_steps=20, step_data="last")
    full = PursuitModel(seed=2, n_trials=3, max_trial_steps=20)
    lean.run_model()
    full.run_model()
    assert lean.trials_frame().equals(full.trials_frame())
    last = full.datacollector.get_model_vars_dataframe().iloc[[-1]].reset_index(drop=True)
    assert lean.datacollector.get_model_vars_dataframe().equals(last)


def test_seqq_batch_refuses_step_data_last_clearly(tmp_path) -> None:
    from seqq.experiments.batch import run_sweep

    summary = run_sweep(
        PursuitModel,
        {"step_data": "last", "n_trials": 1, "max_trial_steps": 3},
        max_steps=5,
        out=tmp_path / "o",
        number_processes=1,
        display_progress=False,
    )
    assert summary.failed == 1
    (record,) = (tmp_path / "o" / "runs").glob("*.json")
    assert "expects one datacollector.collect(self)" in record.read_text()


# -- fuzzing the command line ----------------------------------------------------------------
FLAGS = [f"--{name.replace('_', '-')}" for name in PARAMETERS] + [
    "--trials", "--model", "--out", "--format", "--max-steps", "--progress", "--no-progress",
    "--save-knowledge", "--load-knowledge", "--resume", "--no-resume", "--bogus", "-x", "--",
]  # fmt: skip
VALUES = [
    "0", "1", "2", "-1", "0.5", "3.7", "1e309", "nan", "inf", "-inf", "none", "None", "", "x",
    "improved", "conventional", "hull", "world", "last", "csv", "parquet", "k.json", "out",
    "models.pursuit:PursuitModel", "models.pursuit:Nope", "nothing:X", "os:path", "seqq",
    "k.json", "missing.json", "bad.json", "dir", "k.json/below", "é", "--", "=",
]  # fmt: skip
TOKENS = st.one_of(st.sampled_from(FLAGS), st.sampled_from(VALUES), st.text(max_size=8))
#: Appended to every run so that a valid command line finishes at once.
QUICK = ["--max-steps", "4", "--max-trial-steps", "3", "--n-predators", "3", "--n-preys", "1"]


def call(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = main(argv)
        except SystemExit as exc:  # --help, and only --help, exits through argparse
            assert exc.code == 0 and any(a in ("-h", "--help") for a in argv), argv
            status = 0
    return status, err.getvalue()


def check_outcome(status: int, err: str, allowed: tuple[int, ...] = (0, 2)) -> None:
    assert status in allowed, (status, err)
    assert "Traceback" not in err, err
    if status == 2:
        assert len(err.strip().splitlines()) == 1, err
        assert "error" in err


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    PursuitModel(n_trials=1, max_trial_steps=2, seed=1).knowledge.save("k.json")
    Path("bad.json").write_text('{"format": "seqq-kno')
    Path("dir").mkdir()
    return tmp_path


@FUZZ
@given(tokens=st.lists(TOKENS, max_size=8))
def test_fuzzed_run_command_lines_never_trace_back(workdir: Path, tokens: list[str]) -> None:
    check_outcome(*call(["run", *tokens, *QUICK]))


FORAGING_FLAGS = [f"--{name.replace('_', '-')}" for name in FORAGING_PARAMETERS]
FORAGING_TOKENS = st.one_of(
    st.sampled_from(FORAGING_FLAGS), st.sampled_from(VALUES), st.text(max_size=8)
)
FORAGING_QUICK = ["--model", "models.foraging:ForagingModel", "--max-steps", "4"]


@FUZZ
@given(tokens=st.lists(FORAGING_TOKENS, max_size=8))
def test_fuzzed_foraging_command_lines_never_trace_back(workdir: Path, tokens: list[str]) -> None:
    """The second model's flags and values too: one line and status 2 for any bad one."""
    check_outcome(*call(["run", *FORAGING_QUICK, *tokens, "--max-trial-steps", "3"]))


@FUZZ
@given(tokens=st.lists(TOKENS, max_size=6), command=st.sampled_from(["run", "sweep", "nope", ""]))
def test_fuzzed_command_lines_never_trace_back(
    workdir: Path, tokens: list[str], command: str
) -> None:
    argv = [command, *tokens] if command else tokens
    assume(argv)  # no argument at all prints the usage to stdout, with status 2
    if command == "run":
        argv += QUICK
    if command == "sweep":
        argv += ["--processes", "1", "--no-progress"]
    # sweep FILE with a real sweep file is fuzzed below; here FILE is never a valid sweep
    check_outcome(*call(argv))


# -- fuzzing sweep files ---------------------------------------------------------------------
SWEEP = """\
model = "models.pursuit:PursuitModel"
replicates = 1
max_steps = 6
base_seed = 3
seed_mode = "paired"
description = "fuzz"

[fixed]
n_trials = 1
max_trial_steps = 3
n_predators = 3
n_preys = 1

[sweep]
algorithm = ["improved", "conventional"]
"""
TOML_VALUES = [
    "-1", "0", "1", "2.5", '"x"', "[]", "{}", "true", "1e400", "nan", "inf", '""', "[1, 'a']",
    '"models.pursuit:Nope"', '"os:path"', "[[1]]", '"improved"', "9999999999999999999999",
]  # fmt: skip


@st.composite
def mutated_sweep(draw: st.DrawFn) -> str:
    lines = SWEEP.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["delete", "duplicate", "value", "insert", "swap", "key"]))
        i = draw(st.integers(0, len(lines) - 1))
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "value" and "=" in lines[i]:
            key = lines[i].split("=")[0]
            lines[i] = f"{key}= {draw(st.sampled_from(TOML_VALUES))}"
        elif op == "insert":
            at = draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:at] + draw(st.text(max_size=4)) + lines[i][at:]
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "key":
            lines.insert(i, f"{draw(st.sampled_from(['bogus', *PARAMETERS]))} = 1")
        if not lines:
            lines = [""]
    return "\n".join(lines) + "\n"


SWEEP_TEXT = st.one_of(mutated_sweep(), st.text(max_size=200))


def sweep_kind(path: Path) -> str:
    """``"invalid"``, ``"small"`` (valid and quick to run) or ``"big"`` (valid, too long)."""
    try:
        spec = load_sweep(path)
    except SweepFileError:
        return "invalid"
    combos = math.prod(len(v) for v in spec.sweep.values())
    return "small" if spec.max_steps <= 20 and spec.replicates * combos <= 4 else "big"


@FUZZ
@given(text=SWEEP_TEXT)
def test_fuzzed_sweep_files_load_or_fail_with_one_clear_error(workdir: Path, text: str) -> None:
    path = workdir / "fuzz.toml"
    path.write_text(text, encoding="utf-8")
    try:
        load_sweep(path)
    except SweepFileError as exc:
        message = str(exc)
        assert message.startswith(str(path)), message
        assert exc.__cause__ is None


@FUZZ
@given(text=SWEEP_TEXT)
def test_fuzzed_sweep_files_run_or_fail_with_status_2(workdir: Path, text: str) -> None:
    path = workdir / "fuzz.toml"
    path.write_text(text, encoding="utf-8")
    kind = sweep_kind(path)
    assume(kind != "big")  # a valid sweep too long to run in a test
    out = workdir / "o" / str(abs(hash(text)))
    status, err = call(
        ["sweep", str(path), "--processes", "1", "--no-progress", "--out", str(out)]
    )
    # 1 is a valid sweep whose runs failed (for example a team that cannot be placed)
    check_outcome(status, err, allowed=(0, 1) if kind == "small" else (2,))


def test_the_base_sweep_file_is_valid_and_runs(workdir: Path) -> None:
    path = workdir / "base.toml"
    path.write_text(SWEEP)
    assert sweep_kind(path) == "small"
    status, err = call(["sweep", str(path), "--processes", "1", "--no-progress", "--out", "o"])
    assert status == 0, err
