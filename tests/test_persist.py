"""Saving and loading knowledge: the format, warm starts, exact resume, atomic saves, bad files."""

from __future__ import annotations

import errno
import gzip
import json
import os
import pickle
import re

import numpy as np
import pandas as pd
import pytest

from models.pursuit import PursuitModel
from seqq import __version__
from seqq.atomic import atomic_write
from seqq.experiments.cli import main
from seqq.knowledge import SharedKnowledge
from seqq.knowledge_file import FORMAT, FORMAT_VERSION, KnowledgeFileError
from seqq.persist import assign_robots, load

SMALL = dict(n_trials=4, max_trial_steps=30)


def trained(algorithm: str = "improved", trials: int = 2, **params) -> PursuitModel:
    """A model stopped at the end of trial ``trials`` (a trial boundary)."""
    model = PursuitModel(algorithm=algorithm, seed=3, **{**SMALL, **params})
    while model.trials_done < trials:
        model.step()
    return model


def positions(model: PursuitModel) -> np.ndarray:
    return np.column_stack([model.arena.x, model.arena.y])


# -- what is saved ---------------------------------------------------------------------------
@pytest.mark.parametrize("algorithm", ["improved", "conventional", "shared_table"])
def test_save_then_load_keeps_everything_the_team_learned(tmp_path, algorithm: str) -> None:
    model = trained(algorithm)
    path = model.knowledge.save(tmp_path / "k.json")
    k = SharedKnowledge.load(path)
    rules = model.knowledge.rules
    assert (k.rules.keys, k.rules.q, k.rules.uses) == (rules.keys, rules.q, rules.uses)
    assert k.rules.index == rules.index
    assert k.targets.records() == model.knowledge.targets.records()
    saved = k.saved
    assert saved.format_version == FORMAT_VERSION and saved.seqq_version == __version__
    assert saved.params == {
        n: v for n, v in model.params.items() if n not in ("seed", "knowledge", "resume", "engine")
    }
    assert saved.learner["table"] == model.learner.settings.table
    assert saved.learner["epsilon"] == model.learner.epsilon
    learner = model.learner
    assert len(saved.robots) == model.n_predators
    for i, robot in enumerate(saved.robots):
        assert robot.table == {rules.keys[r]: row for r, row in learner.tables[i].items()}
        assert robot.reward_past == learner.reward_past[i]
        assert (robot.pos_past, robot.neg_past) == (learner.pos_past[i], learner.neg_past[i])
        assert robot.omega == learner.omega[i]
        assert robot.expertise == learner.reward_past[i]  # eq. 12 at a boundary ("paper")
    assert saved.run is not None and saved.run.trial == 2


def test_the_file_is_plain_json_one_field_per_line(tmp_path) -> None:
    model = trained()
    path = model.knowledge.save(tmp_path / "k.json")
    text = path.read_text()
    doc = json.loads(text)
    assert doc["format"] == FORMAT and doc["format_version"] == FORMAT_VERSION
    assert list(doc) == [
        "format", "format_version", "seqq_version", "model", "n_sectors", "params", "learner",
        "rules", "targets", "robots", "run",
    ]  # fmt: skip
    assert doc["model"] == ["models.pursuit.model:PursuitModel"]
    assert text.startswith('{\n"format":"seqq-knowledge",\n')
    # one robot per line, so that grep and diff work on it
    robot_lines = [
        line for line in text.splitlines() if line.lstrip().startswith('{"reward_past"')
    ]
    assert len(robot_lines) == model.n_predators
    assert len(text) < 200_000  # small at the paper's size


def test_a_gz_name_compresses_and_load_detects_it(tmp_path) -> None:
    model = trained()
    plain = model.knowledge.save(tmp_path / "k.json")
    packed = model.knowledge.save(tmp_path / "k.json.gz")
    assert packed.read_bytes()[:2] == b"\x1f\x8b"
    assert gzip.decompress(packed.read_bytes()) == plain.read_bytes()
    assert load(packed).rules.q == load(plain).rules.q


def test_load_then_save_writes_the_same_file(tmp_path) -> None:
    model = trained("conventional")
    first = model.knowledge.save(tmp_path / "a.json")
    second = SharedKnowledge.load(first).save(tmp_path / "b.json")
    assert first.read_bytes() == second.read_bytes()


def test_the_file_format_still_imports_from_persist_with_a_warning() -> None:
    from seqq import knowledge_file, persist

    for name in (
        "FORMAT", "FORMAT_VERSION", "KnowledgeFileError", "RobotRecord", "RunState",
        "SavedKnowledge", "document", "encode", "save",
    ):  # fmt: skip
        with pytest.warns(DeprecationWarning, match=f"use seqq.knowledge_file.{name}$"):
            assert getattr(persist, name) is getattr(knowledge_file, name), name
    for name in persist.__all__:
        assert hasattr(persist, name), f"seqq.persist.__all__ names {name}, which is not there"


def test_a_non_finite_value_is_refused_at_save(tmp_path) -> None:
    model = trained()
    model.knowledge.rules.q[1][0] = float("nan")
    with pytest.raises(ValueError, match=r"k\.json: cannot save knowledge: .*not JSON compliant"):
        model.knowledge.save(tmp_path / "k.json")
    assert list(tmp_path.iterdir()) == []


# -- warm starts -----------------------------------------------------------------------------
def test_warm_start_carries_rules_tables_and_expertise(tmp_path) -> None:
    source = trained()
    path = source.knowledge.save(tmp_path / "k.json")
    warm = PursuitModel(knowledge=path, seed=5, **SMALL)
    rules = source.knowledge.rules
    assert warm.knowledge.rules.keys == rules.keys and warm.knowledge.rules.q == rules.q
    assert warm.learner.tables == source.learner.tables
    np.testing.assert_array_equal(warm.learner.reward_past, source.learner.reward_past)
    np.testing.assert_array_equal(warm.learner.omega, source.learner.omega)
    # a new experiment: trial 1, the epsilon schedule restarts, the targets of K are cleared
    assert warm.trial == 1 and warm.epsilon == 0.5 and len(warm.knowledge.targets) == 0
    # the placement is the cold start's with the same seed
    np.testing.assert_array_equal(positions(warm), positions(PursuitModel(seed=5, **SMALL)))
    warm.run_model()
    assert len(warm.trials_frame()) == SMALL["n_trials"]
    # the source is not touched by the new team's learning
    assert source.knowledge.rules.q == SharedKnowledge.load(path).rules.q


def test_warm_start_from_an_object_is_the_same_as_from_its_file(tmp_path) -> None:
    source = trained()
    path = source.knowledge.save(tmp_path / "k.json")
    runs = []
    for given in (path, str(path), SharedKnowledge.load(path), source.knowledge):
        model = PursuitModel(knowledge=given, seed=8, **SMALL)
        model.run_model()
        runs.append(model)
    for other in runs[1:]:
        pd.testing.assert_frame_equal(runs[0].trials_frame(), other.trials_frame())
        assert runs[0].knowledge.rules.q == other.knowledge.rules.q
    # another model's live knowledge is copied, never shared
    assert runs[3].knowledge.rules.q is not source.knowledge.rules.q
    assert source.knowledge.rules.q == SharedKnowledge.load(path).rules.q


def test_a_model_warm_started_from_a_path_pickles(tmp_path) -> None:
    path = trained().knowledge.save(tmp_path / "k.json")
    model = PursuitModel(knowledge=str(path), seed=1, **SMALL)
    for _ in range(5):
        model.step()
    copy = pickle.loads(pickle.dumps(model))
    for _ in range(20):
        model.step()
        copy.step()
    np.testing.assert_array_equal(positions(model), positions(copy))
    assert model.knowledge.rules.q == copy.knowledge.rules.q


def test_a_sweep_file_can_warm_start_from_a_path(tmp_path, monkeypatch, capsys) -> None:
    path = trained().knowledge.save(tmp_path / "k.json")
    sweep = tmp_path / "s.toml"
    sweep.write_text(
        'model = "models.pursuit:PursuitModel"\nreplicates = 1\nmax_steps = 12\n'
        f'[fixed]\nknowledge = "{path.name}"\nn_trials = 2\nmax_trial_steps = 5\n'
    )
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", str(sweep), "--processes", "1", "--no-progress", "--out", "o"]) == 0
    assert (tmp_path / "o").is_dir()


def test_team_size_rule_by_hand() -> None:
    e = [0.5, 2.0, -1.0, 2.0]
    assert assign_robots(e, 4) == [0, 1, 2, 3]  # same size: robot i takes over robot i
    assert assign_robots(e, 2) == [1, 3]  # the two most expert (tie: lower index first)
    assert assign_robots(e, 3) == [0, 1, 3]  # kept in their saved order
    # more: the saved ones in order, then copies from the most expert down, cycling
    assert assign_robots(e, 9) == [0, 1, 2, 3, 1, 3, 0, 2, 1]
    assert assign_robots([], 3) == []


@pytest.mark.parametrize("n_predators", [4, 31])
def test_loading_into_another_team_size_follows_the_rule(tmp_path, n_predators: int) -> None:
    source = trained()
    path = source.knowledge.save(tmp_path / "k.json")
    saved = SharedKnowledge.load(path).saved
    chosen = assign_robots([r.expertise for r in saved.robots], n_predators)
    model = PursuitModel(knowledge=path, n_predators=n_predators, seed=2, **SMALL)
    rules = model.knowledge.rules
    assert rules.q == source.knowledge.rules.q  # the shared rules always transfer
    for i, j in enumerate(chosen):
        assert model.learner.tables[i] == source.learner.tables[j]
        assert model.learner.reward_past[i] == source.learner.reward_past[j]
    assert model.learner.omega.sum() == pytest.approx(1.0)
    model.run_model()


@pytest.mark.parametrize(
    ("saved", "current", "pattern"),
    [
        (
            dict(n_sectors=8),
            dict(n_sectors=6),
            r"n_sectors was 8 when it was saved, this model has 6",
        ),
        (dict(frame="egocentric"), dict(frame="world"), r"frame was 'egocentric' .* has 'world'"),
        (
            dict(algorithm="conventional"),
            dict(algorithm="improved"),
            r"algorithm 'conventional' \(table='private'\) was saved, this model has algorithm "
            r"'improved' \(table='team'\)",
        ),
    ],
)
def test_incompatible_settings_fail_clearly(tmp_path, saved, current, pattern) -> None:
    path = trained(**saved).knowledge.save(tmp_path / "old.json")
    with pytest.raises(ValueError, match=re.escape(str(path)) + r"'?: " + pattern):
        PursuitModel(knowledge=path, **current)


def test_algorithms_with_the_same_table_share_knowledge(tmp_path) -> None:
    path = trained("improved").knowledge.save(tmp_path / "k.json")
    model = PursuitModel(algorithm="shared_kb_wss", knowledge=path, **SMALL)
    assert model.knowledge.rules.q == SharedKnowledge.load(path).rules.q
    # other arena, other sensing radius, other rewards: all transfer
    PursuitModel(knowledge=path, width=14.0, height=7.0, sensing_radius=2.0, reward_away=0.0)


# -- exact resume ----------------------------------------------------------------------------
def assert_same_run(a: PursuitModel, b: PursuitModel, start_row: int) -> None:
    rules_a, rules_b = a.knowledge.rules, b.knowledge.rules
    assert (rules_a.keys, rules_a.q, rules_a.uses) == (rules_b.keys, rules_b.q, rules_b.uses)
    assert a.learner.tables == b.learner.tables
    np.testing.assert_array_equal(a.learner.omega, b.learner.omega)
    np.testing.assert_array_equal(a.learner.reward_past, b.learner.reward_past)
    assert a.steps == b.steps and a.trial == b.trial
    pd.testing.assert_frame_equal(a.trials_frame(), b.trials_frame())
    steps_a = a.datacollector.get_model_vars_dataframe().iloc[start_row:]
    steps_b = b.datacollector.get_model_vars_dataframe()
    pd.testing.assert_frame_equal(steps_a.reset_index(drop=True), steps_b)


@pytest.mark.parametrize("algorithm", ["improved", "conventional", "shared_kb"])
@pytest.mark.parametrize("name", ["k.json", "k.json.gz"])
def test_save_load_continue_is_the_run_that_never_stopped(tmp_path, algorithm, name) -> None:
    params = dict(algorithm=algorithm, seed=11, n_trials=6, max_trial_steps=40, target_ttl=5)
    straight = PursuitModel(**params)
    while straight.trials_done < 3:
        straight.step()
    assert straight.at_trial_boundary
    path = straight.knowledge.save(tmp_path / name)
    boundary = straight.steps
    resumed = PursuitModel.from_checkpoint(path)
    assert resumed.steps == boundary and resumed.trial == 3
    while straight.running:
        straight.step()
        resumed.step()
        np.testing.assert_array_equal(positions(straight), positions(resumed))
        assert [r.heading for r in straight.agents] == [r.heading for r in resumed.agents]
    assert not resumed.running
    assert_same_run(straight, resumed, boundary)


def test_a_finished_run_can_be_extended_exactly(tmp_path) -> None:
    """Train 3 trials, save, later ask for 3 more: the same as 6 trials in one go."""
    short = PursuitModel(seed=4, n_trials=3, max_trial_steps=40)
    short.run_model()  # the closing step included
    path = short.knowledge.save(tmp_path / "k.json")
    longer = PursuitModel.from_checkpoint(path, n_trials=6)
    longer.run_model()
    straight = PursuitModel(seed=4, n_trials=6, max_trial_steps=40)
    straight.run_model()
    assert_same_run(straight, longer, short.trials_frame()["end_step"].iloc[-1])
    # the same through the constructor
    again = PursuitModel(**{**short.params, "knowledge": path, "resume": True, "n_trials": 6})
    again.run_model()
    pd.testing.assert_frame_equal(again.trials_frame(), straight.trials_frame())


def test_resume_with_only_the_latest_step_row(tmp_path) -> None:
    path = trained(trials=2, n_trials=5).knowledge.save(tmp_path / "k.json")
    lean = PursuitModel.from_checkpoint(path, step_data="last")
    full = PursuitModel.from_checkpoint(path)
    lean.run_model()
    full.run_model()
    pd.testing.assert_frame_equal(lean.trials_frame(), full.trials_frame())
    assert len(lean.datacollector.model_vars["Trial"]) == 1


def test_a_save_within_a_trial_warm_starts_but_cannot_resume(tmp_path) -> None:
    model = trained(trials=1)
    model.step()  # trial 2 has begun
    assert not model.at_trial_boundary
    path = model.knowledge.save(tmp_path / "k.json")
    assert json.loads(path.read_text())["run"] is None
    PursuitModel(knowledge=path, **SMALL)
    with pytest.raises(ValueError, match=r"was not saved at a trial boundary, so resume=True"):
        PursuitModel.from_checkpoint(path)


@pytest.mark.parametrize(
    ("change", "pattern"),
    [
        (dict(alpha=0.5), r"alpha was 0\.3 when it was saved, this model has 0\.5; a run resumes"),
        (dict(n_predators=7), r"n_predators was 20 .* has 7"),
        (dict(n_trials=2), r"n_trials must be greater than the 2 trials already run"),
    ],
)
def test_resume_refuses_changed_parameters(tmp_path, change: dict, pattern: str) -> None:
    path = trained().knowledge.save(tmp_path / "k.json")
    with pytest.raises(ValueError, match=pattern):
        PursuitModel.from_checkpoint(path, **change)


def test_resume_needs_knowledge() -> None:
    with pytest.raises(ValueError, match=r"resume=True needs knowledge="):
        PursuitModel(resume=True)


# -- atomic saves ----------------------------------------------------------------------------
def fail_with_enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("target", ["fsync", "replace"])
def test_a_failed_save_keeps_the_previous_file_and_leaves_no_temp(tmp_path, monkeypatch, target):
    model = trained()
    path = model.knowledge.save(tmp_path / "k.json")
    before = path.read_bytes()
    model.step()
    monkeypatch.setattr(os, target, fail_with_enospc)
    with pytest.raises(OSError, match="No space left"):
        model.knowledge.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.json"]


def test_an_interrupted_write_leaves_the_folder_as_it_was(tmp_path, monkeypatch) -> None:
    path = tmp_path / "k.json"
    path.write_bytes(b"old")
    real_fdopen = os.fdopen

    class Interrupting:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            self.fh.write(data[: len(data) // 2])
            raise KeyboardInterrupt

    monkeypatch.setattr(os, "fdopen", lambda fd, mode: Interrupting(real_fdopen(fd, mode)))
    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, b"new content that never lands")
    monkeypatch.undo()
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["k.json"]


# -- bad files -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def good_text(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("good") / "k.json"
    return trained().knowledge.save(path).read_text()


def edit(text: str, field: str, value) -> str:
    doc = json.loads(text)
    where = doc
    *parents, last = field.split(".")
    for part in parents:
        where = where[int(part)] if isinstance(where, list) else where[part]
    if value is DELETE:
        del where[last]
    elif isinstance(where, list):
        where[int(last)] = value
    else:
        where[last] = value
    return json.dumps(doc)


DELETE = object()

BAD_FILES = [
    ("empty", lambda t: "", r"the file is empty"),
    ("truncated", lambda t: t[: len(t) // 2], r"not valid JSON \(truncated or corrupted\?\)"),
    ("corrupted", lambda t: t[:300] + "\x00#%" + t[303:], r"not valid JSON"),
    ("not json", lambda t: "rules = [1, 2]\n", r"not valid JSON"),
    ("a json list", lambda t: "[1, 2]", r"not a seqq knowledge file \(it holds a JSON list"),
    ("foreign json", lambda t: '{"hello": 1}', r"not a seqq knowledge file \(it has no 'format'"),
    ("other format", lambda t: edit(t, "format", "x"), r"not a seqq .* \('format' is 'x'"),
    ("wrong version", lambda t: edit(t, "format_version", 2), r"format version 2 is not supp"),
    ("nan", lambda t: t.replace('"omega":', '"omega":NaN,"x":', 1), r"non-finite number NaN"),
    ("no rules", lambda t: edit(t, "rules", DELETE), r"field rules is missing"),
    ("q not a list", lambda t: edit(t, "rules.q", 3), r"rules\.q must be a list, actual value: 3"),
    (
        "short q row",
        lambda t: edit(t, "rules.q.1", [0.0]),
        r"rules\.q\[1\] must be a list of 8 items, actual length: 1",
    ),
    ("text in q", lambda t: edit(t, "rules.q.1", ["a"] * 8), r"rules\.q\[1\]\[0\] must be a fin"),
    (
        "key too big",
        lambda t: edit(t, "rules.keys.1", 256),
        r"rules\.keys\[1\] must be an integer in \[0, 255\], actual value: 256",
    ),
    (
        "no R_0",
        lambda t: edit(t, "rules.keys.0", 5),
        r"rules\.keys must be a list starting with 0",
    ),
    ("R_0 learned", lambda t: edit(t, "rules.q.0", [1.0] * 8), r"rules\.q\[0\] must be all zeros"),
    (
        "unknown state",
        lambda t: edit(edit(t, "robots.0.table.keys", [77]), "robots.0.table.q", [[0] * 8]),
        r"robots\[0\]\.table\.keys\[0\] must be a distinct state key of rules\.keys",
    ),
    ("bad rng", lambda t: edit(t, "run.rng.state", {"x": 1}), r"run\.rng must be a valid PCG64"),
    ("task not a list", lambda t: edit(t, "run.x", 2.5), r"run\.x must be a list, actual value"),
    (
        "task not plain",
        lambda t: edit(t, "run.y.2", {"a": 1}),
        r"run\.y\[2\] must be a number, string or true/false",
    ),
    (
        "mid-trial",
        lambda t: edit(t, "run.trial", 3),
        r"run\.trials_done must be equal to run\.trial",
    ),
]


@pytest.mark.parametrize(("name", "make", "pattern"), BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_a_bad_file_gives_one_clear_error(tmp_path, good_text, name, make, pattern) -> None:
    path = tmp_path / "bad.json"
    path.write_text(make(good_text))
    with pytest.raises(
        KnowledgeFileError, match=re.escape(f"knowledge file '{path}': ") + pattern
    ):
        SharedKnowledge.load(path)
    # the model refuses it the same way, before it builds anything
    with pytest.raises(KnowledgeFileError, match=pattern) as exc:
        PursuitModel(knowledge=path)
    assert isinstance(exc.value, ValueError)
    # no parser traceback chained to it
    error = exc.value
    assert error.__cause__ is None and (error.__context__ is None or error.__suppress_context__)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    ("field", "value", "pattern"),
    [
        ("run.x.0", "left", r"run\.x\[0\] must be a number, actual value: 'left'"),
        ("run.heading.1", True, r"run\.heading\[1\] must be a number, actual value: True"),
        ("run.surrounded.0", 1, r"run\.surrounded\[0\] must be true or false, actual value: 1"),
        ("run.y", [1.0], r"run\.y has 1 entries, this model needs 24"),
        ("run.heading", DELETE, r"field run\.heading is missing"),
    ],
)
def test_resume_checks_the_tasks_own_state(tmp_path, field: str, value, pattern: str) -> None:
    """The file's run keeps pursuit's state (RunState.task); the model checks it on resume."""
    good = trained().knowledge.save(tmp_path / "k.json").read_text()
    path = tmp_path / "bad.json"
    path.write_text(edit(good, field, value))
    with pytest.raises(ValueError, match=pattern) as exc:
        PursuitModel.from_checkpoint(path)
    assert "\n" not in str(exc.value)


def test_the_run_state_is_the_toolkits_and_the_tasks_is_apart(tmp_path) -> None:
    from seqq.knowledge_file import RUN_FIELDS, RunState

    model = trained()
    run = model.run_state()
    assert set(run.task) == {"x", "y", "heading", "surrounded"}
    # the file writes the task's fields beside the toolkit's, after epsilon, as before
    doc = json.loads(model.knowledge.save(tmp_path / "k.json").read_text())
    keys = list(doc["run"])
    assert keys[: keys.index("epsilon") + 1] == list(RUN_FIELDS[: RUN_FIELDS.index("epsilon") + 1])
    assert keys[keys.index("epsilon") + 1 : keys.index("epsilon") + 5] == list(run.task)
    assert SharedKnowledge.load(tmp_path / "k.json").saved.run == run
    with pytest.raises(ValueError, match=r"RunState\.task may not use the name 'trials'"):
        RunState(**{f: getattr(run, f) for f in RUN_FIELDS}, task={"trials": []})
    # the fields that moved into task still read, and warn for one release
    with pytest.warns(
        DeprecationWarning, match=r"RunState\.x is deprecated.*RunState\.task\['x'\]"
    ):
        assert run.x == run.task["x"]
    with pytest.warns(DeprecationWarning, match=r"RunState\.x is deprecated"):
        old = RunState(**{f: getattr(run, f) for f in RUN_FIELDS}, **run.task)
    assert old == run
    with pytest.raises(AttributeError, match="no attribute 'speed'"):
        run.speed  # noqa: B018


@pytest.mark.parametrize(
    ("make", "pattern"),
    [
        (lambda p, t: None, r"cannot read it: No such file"),
        (lambda p, t: p.mkdir(), r"cannot read it: Is a directory"),
        (lambda p, t: p.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe"), r"not a text file"),
        (
            lambda p, t: p.write_bytes(gzip.compress(t.encode())[:50]),
            r"corrupted or truncated gzip",
        ),
    ],
)
def test_unreadable_files_give_one_clear_error(tmp_path, good_text, make, pattern) -> None:
    path = tmp_path / "k.json"
    make(path, good_text)
    with pytest.raises(
        KnowledgeFileError, match=re.escape(f"knowledge file '{path}': ") + pattern
    ):
        SharedKnowledge.load(path)


def test_every_truncation_is_refused_cleanly(tmp_path, good_text) -> None:
    data = gzip.compress(good_text.encode(), mtime=0)
    for raw in (good_text.encode(), data):
        # every cut that loses the closing brace (a newline after it is optional)
        for cut in np.linspace(0, len(raw) - 2, 60).astype(int):
            path = tmp_path / "cut.json"
            path.write_bytes(raw[:cut])
            with pytest.raises(KnowledgeFileError):
                SharedKnowledge.load(path)


def test_an_empty_knowledge_path_is_refused() -> None:
    with pytest.raises(ValueError, match=r"knowledge must be the path of a knowledge file"):
        PursuitModel(knowledge="")
    with pytest.raises(TypeError, match=r"knowledge must be a str, os.PathLike or Shared"):
        PursuitModel(knowledge=3)


# -- the command line ------------------------------------------------------------------------
def test_cli_saves_after_the_run_and_loads_before_it(tmp_path, capsys) -> None:
    path = tmp_path / "k.json"
    args = ["run", "--trials", "2", "--max-trial-steps", "20", "--seed", "1"]
    assert main([*args, "--save-knowledge", str(path)]) == 0
    assert f"wrote the knowledge to {path}" in capsys.readouterr().out
    saved = SharedKnowledge.load(path)
    assert saved.saved.run.trial == 2
    assert main([*args, "--load-knowledge", str(path), "--save-knowledge", str(path)]) == 0
    # resuming from the command line continues the saved run
    assert main(["run", "--load-knowledge", str(path), "--resume", "--trials", "5"]) == 0
    assert "5 trials," in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "pattern"),
    [
        (["--load-knowledge", "{missing}"], r"knowledge file '.*missing.json': cannot read it"),
        (["--load-knowledge", "{bad}"], r"knowledge file '.*bad.json': not valid JSON"),
        (["--load-knowledge", "{good}", "--n-sectors", "4"], r"n_sectors was 8 .* has 4"),
        (["--resume"], r"resume=True needs knowledge="),
        (["--save-knowledge", "{tmp}/no/such/k.json"], r"--save-knowledge: folder .* does not"),
        (["--save-knowledge", "{tmp}"], r"--save-knowledge: cannot write"),
    ],
)  # fmt: skip
def test_cli_knowledge_errors_are_one_line_with_status_2(tmp_path, capsys, extra, pattern) -> None:
    good = trained().knowledge.save(tmp_path / "good.json")
    (tmp_path / "bad.json").write_text('{"format": "seqq-knowledge", ')
    names = dict(missing=tmp_path / "missing.json", bad=tmp_path / "bad.json", good=good)
    extra = [a.format(tmp=tmp_path, **names) for a in extra]
    capsys.readouterr()
    assert main(["run", "--trials", "1", "--max-trial-steps", "5", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert re.search(pattern, err), err


def test_a_file_warm_starts_only_a_model_of_its_task(tmp_path) -> None:
    from models.foraging import ForagingModel
    from models.pursuit.app import PursuitAppModel

    pursuit = trained().knowledge.save(tmp_path / "pursuit.json")
    foraging = ForagingModel(n_trials=1, max_trial_steps=20, seed=1)
    foraging.run_model()
    foraging.knowledge.save(tmp_path / "foraging.json")
    refused = (
        r"^knowledge '.*pursuit.json': PursuitModel \(models.pursuit.model\) saved it, this "
        r"model is ForagingModel \(models.foraging.model\); states and actions mean other "
        r"things in another model, so the knowledge cannot transfer"
    )
    with pytest.raises(ValueError, match=refused):
        ForagingModel(knowledge=pursuit)
    with pytest.raises(ValueError, match=r"ForagingModel \(models.foraging.model\) saved it"):
        PursuitModel(knowledge=tmp_path / "foraging.json")
    # a subclass (the app's) shares its task's class, both ways
    app = PursuitAppModel(knowledge=pursuit, n_trials=1, max_trial_steps=5, seed=2)
    assert app.knowledge.model == [
        "models.pursuit.app:PursuitAppModel", "models.pursuit.model:PursuitModel"
    ]  # fmt: skip
    download = app.knowledge.save(tmp_path / "app.json")
    assert PursuitModel(knowledge=download, seed=3).knowledge.rules.q == load(pursuit).rules.q
    # a file that names no model (older, or written by other tools) is not checked
    doc = json.loads(pursuit.read_text())
    del doc["model"]
    (tmp_path / "old.json").write_text(json.dumps(doc))
    assert PursuitModel(knowledge=tmp_path / "old.json", seed=3).knowledge.model == [
        "models.pursuit.model:PursuitModel"
    ]
    doc["model"] = ["PursuitModel"]
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(KnowledgeFileError, match=r"model\[0\].*'module:Name'"):
        load(tmp_path / "bad.json")


def test_a_models_file_warm_starts_it_from_another_module(tmp_path) -> None:
    """A model trained in a script (``__main__``) warm-starts where its module is imported."""
    doc = json.loads(trained().knowledge.save(tmp_path / "k.json").read_text())
    doc["model"] = ["__main__:PursuitModel"]
    (tmp_path / "script.json").write_text(json.dumps(doc))
    assert PursuitModel(knowledge=tmp_path / "script.json", seed=1).knowledge.rules.n_sectors == 8
