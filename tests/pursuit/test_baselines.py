"""The baselines experiment (models/pursuit/baselines.py) without torch: the tabular learners'
frozen evaluation, the random policy, the tables recomputed from the episodes, the command."""

from __future__ import annotations

import dataclasses
import math
import re
import sys

import numpy as np
import pandas as pd
import pytest

from models.pursuit import baselines as bl
from models.pursuit.env import parallel_env
from models.pursuit.model import PursuitModel
from seqq.experiments.cli import main

SMALL = {**bl.PAPER, "max_trial_steps": 40}
#: A tiny budget for the tabular methods and random (no IPPO: no torch here).
TINY = dataclasses.replace(
    bl.QUICK, checkpoints=(0, 40, 120), seeds=(0, 1, 2), eval_seeds=(10_000, 10_001, 10_002),
    max_trial_steps=40,
)  # fmt: skip


def _train(algorithm: str, steps: int, **params) -> PursuitModel:
    model = PursuitModel(**SMALL, **params, algorithm=algorithm, n_trials=1000,
                         closing_step=False, step_data="last", seed=3)  # fmt: skip
    model.advance(steps)
    return model


@pytest.mark.parametrize("algorithm", ["improved", "conventional", "shared_kb"])
def test_evaluating_does_not_change_the_training(algorithm: str) -> None:
    plain = _train(algorithm, 150)
    watched = _train(algorithm, 50)
    bl.evaluate_tabular(watched, [10_000, 10_001])
    watched.advance(100)
    bl.evaluate_tabular(watched, [10_002])
    watched.advance(150)
    pd.testing.assert_frame_equal(plain.trials_frame(), watched.trials_frame())
    assert plain.knowledge.rules.q == watched.knowledge.rules.q
    assert plain.learner.tables == watched.learner.tables


@pytest.mark.parametrize("algorithm", ["improved", "conventional", "shared_kb"])
def test_an_evaluation_episode_learns_nothing(algorithm: str) -> None:
    trained = _train(algorithm, 200)
    frozen = bl.frozen_model(trained, 10_000)
    assert frozen.params["alpha"] == 0.0
    assert frozen.learner.epsilon == trained.learner.epsilon
    assert frozen.n_trials == 1
    q = [list(row) for row in frozen.knowledge.rules.q]
    tables = [dict(t) for t in frozen.learner.tables]
    assert q == trained.knowledge.rules.q and tables == trained.learner.tables
    assert len(frozen.knowledge.targets) == 0  # K starts empty
    while True:
        frozen.step()
        if frozen.trial_done() or frozen.trial_step == frozen.max_trial_steps:
            break  # the trial's end (WSS, the team's weights) comes after its last move
        now = frozen.knowledge.rules.q
        assert now[: len(q)] == q and all(max(map(abs, row)) == 0 for row in now[len(q) :])
        for mine, before in zip(frozen.learner.tables, tables, strict=True):
            assert {k: v for k, v in mine.items() if k in before} == before
            assert all(max(map(abs, v)) == 0 for k, v in mine.items() if k not in before)


def test_evaluation_episodes_do_not_depend_on_each_other() -> None:
    trained = _train("improved", 200)
    forward = bl.evaluate_tabular(trained, [10_000, 10_001, 10_002])
    backward = bl.evaluate_tabular(trained, [10_002, 10_001, 10_000])
    assert forward == backward[::-1]
    assert all(1 <= r["steps"] <= SMALL["max_trial_steps"] for r in forward)


def test_the_envs_episode_is_the_models_trial() -> None:
    env = parallel_env(**SMALL)
    env.reset(seed=10_001)
    model = PursuitModel(**SMALL, n_trials=1, seed=10_001)
    assert np.array_equal(env.model.space.agent_positions, model.space.agent_positions)


def test_the_random_policy_plays_whole_episodes() -> None:
    env = parallel_env(**SMALL)
    act = bl.RandomPolicy(8, np.random.default_rng(0))
    rows = bl.evaluate_env(env, act, [10_000, 10_001])
    again = bl.evaluate_env(env, bl.RandomPolicy(8, np.random.default_rng(0)), [10_000, 10_001])
    assert rows == again
    for row in rows:
        assert row["completed"] == (row["surrounded"] == SMALL["n_preys"])
        assert row["completed"] or row["steps"] == SMALL["max_trial_steps"]


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"checkpoints": (10, 20)}, r"^checkpoints must start at 0 and increase, actual value"),
        ({"checkpoints": (0, 20, 20)}, r"^checkpoints must start at 0 and increase"),
        ({"eval_seeds": (0, 9)}, r"^seeds, eval_seeds, search_seeds and search_eval_seeds "
                                 r"must be disjoint"),
        ({"search_lrs": (1e-3, 1e-2, 1e-1)}, r"^search_lrs must hold SB3's default 0.0003"),
        ({"seeds": ()}, r"^seeds must not be empty, actual value: \(\)$"),
    ],
)  # fmt: skip
def test_a_bad_budget_is_refused(changes: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(bl.QUICK, **changes)


def test_the_full_budget_reaches_two_million_agent_steps() -> None:
    full = bl.FULL
    assert full.checkpoints[-1] * full.params["n_predators"] >= 2_000_000
    assert len(full.seeds) >= 5 and len(full.search_lrs) >= 3
    # every checkpoint is a whole number of PPO's default rollouts (2,048 steps)
    assert all(c % 2048 == 0 for c in full.checkpoints)
    assert full.params == {**bl.PAPER, "max_trial_steps": 500}


# -- the tables, recomputed from the episodes --------------------------------------------------
@pytest.fixture(scope="module")
def evaluations() -> pd.DataFrame:
    """The tabular methods and random on the tiny budget, one process."""
    methods = [m for m in bl.METHODS.values() if m.kind != "ippo"]
    frames = [bl.run_task(task) for task in bl._tasks(TINY, methods)]
    return pd.concat(frames, ignore_index=True)


def test_every_run_is_evaluated_at_every_checkpoint(evaluations: pd.DataFrame) -> None:
    counts = evaluations.groupby(["method", "seed", "checkpoint"]).size()
    assert (counts == len(TINY.eval_seeds)).all()
    assert len(counts) == 5 * len(TINY.seeds) * len(TINY.checkpoints)
    tabular = evaluations[evaluations["method"] != "random"]
    # the tabular learners stop at the checkpoint exactly
    assert (tabular["env_steps"] == tabular["checkpoint"]).all()
    assert (evaluations["agent_steps"] == evaluations["env_steps"] * 20).all()
    cpu = tabular.groupby(["method", "seed"])["cpu_seconds"]
    assert (cpu.apply(lambda c: c.is_monotonic_increasing)).all()
    assert (evaluations.groupby(["method", "seed"])["run_cpu_seconds"].nunique() == 1).all()


def test_the_same_seed_gives_the_same_rows(evaluations: pd.DataFrame) -> None:
    task = bl._tasks(TINY, [bl.METHODS["improved_gl8"]])[1]
    again = bl.run_task(task).drop(columns=["cpu_seconds", "run_cpu_seconds"])
    mine = evaluations[(evaluations["method"] == "improved_gl8") & (evaluations["seed"] == 1)]
    pd.testing.assert_frame_equal(
        again.reset_index(drop=True),
        mine.drop(columns=["cpu_seconds", "run_cpu_seconds"]).reset_index(drop=True),
        check_like=True,
    )


def test_the_curve_table_is_recomputed_from_the_episodes(evaluations: pd.DataFrame) -> None:
    from scipy.stats import t as student

    curve = bl.curve_table(evaluations, TINY.max_trial_steps)
    for row in curve.itertuples():
        mine = evaluations[(evaluations["method"] == row.method)
                           & (evaluations["checkpoint"] == row.checkpoint)]  # fmt: skip
        by_seed = mine.groupby("seed")
        steps = by_seed["steps"].mean().to_numpy()
        done = by_seed["completed"].mean().to_numpy()
        half = student.ppf(0.975, len(steps) - 1) / math.sqrt(len(steps))
        assert row.seeds == len(TINY.seeds)
        assert row.steps == pytest.approx(steps.mean())
        assert row.steps_low == pytest.approx(max(1.0, steps.mean() - half * steps.std(ddof=1)))
        assert row.steps_high == pytest.approx(min(40.0, steps.mean() + half * steps.std(ddof=1)))
        assert row.completion == pytest.approx(done.mean())
        assert row.completion_high == pytest.approx(
            min(1.0, done.mean() + half * done.std(ddof=1))
        )
        assert row.cpu_seconds == pytest.approx(by_seed["cpu_seconds"].first().mean())


def _levels_by_hand(curve: pd.DataFrame, level: tuple[float, float]) -> dict[str, int | None]:
    found: dict[str, int | None] = {}
    for method in curve["method"].unique():
        rows = curve[curve["method"] == method].sort_values("checkpoint")
        found[method] = None
        for r in rows.itertuples():
            if r.steps <= level[0] and r.completion >= level[1]:
                found[method] = r.checkpoint
                break
    return found


@pytest.mark.parametrize("level", [(40.0, 0.0), (30.0, 0.3), (1.0, 1.0)])
def test_the_level_table_is_the_first_checkpoint_at_the_level(
    evaluations: pd.DataFrame, level: tuple[float, float]
) -> None:
    curve = bl.curve_table(evaluations, TINY.max_trial_steps)
    runs = bl.per_seed(evaluations)
    table = bl.level_table(curve, runs, [level])
    by_hand = _levels_by_hand(curve, level)
    for row in table.itertuples():
        assert row.reached == (by_hand[row.method] is not None)
        if row.reached:
            assert row.checkpoint == by_hand[row.method]
            at = runs[(runs["method"] == row.method) & (runs["checkpoint"] == row.checkpoint)]
            ok = ((at["steps"] <= level[0]) & (at["completion"] >= level[1])).sum()
            assert row.seeds_at_level == f"{ok}/{len(at)}"
            assert row.cpu_seconds == pytest.approx(at["cpu_seconds"].mean())


def test_the_verdict_names_the_fastest_at_each_end(evaluations: pd.DataFrame) -> None:
    curve = bl.curve_table(evaluations, TINY.max_trial_steps)
    verdict = bl.verdict_table(curve, bl.per_seed(evaluations))
    assert list(verdict["budget"]) == ["small", "large"]
    assert list(verdict["checkpoint"]) == [TINY.checkpoints[1], TINY.checkpoints[-1]]
    for row in verdict.itertuples():
        at = curve[curve["checkpoint"] == row.checkpoint].sort_values("steps")
        assert row.winner_steps == pytest.approx(at["steps"].min())
        assert row.runner_up_steps == pytest.approx(at["steps"].iloc[1])
        assert row.winner_steps <= row.runner_up_steps
        best = at.iloc[0]
        second = at.iloc[1]
        assert row.clear == (best["steps_high"] < second["steps_low"])


def test_the_search_picks_the_fastest_rate() -> None:
    rows = pd.DataFrame({
        "learning_rate": [1e-3, 1e-3, 3e-4, 3e-4, 1e-2, 1e-2],
        "checkpoint": [64] * 6, "env_steps": [64] * 6, "cpu_seconds": [1.0] * 6,
        "steps": [50, 40, 40, 40, 40, 40], "completed": [True, True, False, True, True, True],
    })  # fmt: skip
    table = bl.search_table(rows)
    assert list(table["learning_rate"]) == [3e-4, 1e-3, 1e-2]
    assert list(table["chosen"]) == [False, False, True]  # 40 = 40, then completion 100% > 50%


def test_the_report_shows_the_tables_numbers(evaluations: pd.DataFrame, tmp_path) -> None:
    search = pd.DataFrame({
        "learning_rate": [3e-4, 3e-3], "checkpoint": [64, 64], "env_steps": [64, 64],
        "cpu_seconds": [2.0, 3.0], "steps": [30, 35], "completed": [True, False],
        "run_cpu_seconds": [2.5, 3.5], "method": ["ippo", "ippo_lr0.003"], "seed": [100, 100],
    })  # fmt: skip
    meta = {"command": "seqq reproduce --experiment baselines --quick", "wall_seconds": 61.0,
            "cpu_seconds": 90.0, "processes": 1}  # fmt: skip
    path = bl.write_report(tmp_path, {"evaluations": evaluations, "search": search}, TINY, meta)
    text = path.read_text()
    assert (tmp_path / "figures" / "baselines.png").is_file()
    reread = pd.read_csv(tmp_path / "evaluations.csv")
    curve = bl.curve_table(reread, TINY.max_trial_steps)
    names = bl.labels(reread)
    for row in curve.itertuples():
        cell = f"{row.steps:.0f} [{row.steps_low:.0f}, {row.steps_high:.0f}]"
        line = next(
            ln
            for ln in text.splitlines()
            if ln.startswith(f"| {names[row.method]} |") and "[" in ln and "%" not in ln
        )
        assert cell in line
    verdict = pd.read_csv(tmp_path / "tables" / "verdict.csv")
    for row in verdict.itertuples():
        assert f"{names[row.winner]} wins" in text
        assert f"| {row.winner_steps:.1f} |" in text
    assert "| 0.0003 | 30.0 | 100% | 2 | yes |" in text
    assert "1.0 minutes of wall time, 1.5 minutes of CPU time" in text
    assert re.search(r"Training seeds \[0, 1, 2\]; 3 held-out episodes", text)


# -- the command -------------------------------------------------------------------------------
def test_without_torch_the_command_names_the_extra(monkeypatch, capsys, tmp_path) -> None:
    monkeypatch.setitem(sys.modules, "torch", None)  # find_spec("torch") is None
    out = tmp_path / "out"
    assert main(["reproduce", "--experiment", "baselines", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert re.fullmatch(
        r"seqq reproduce --experiment baselines: error: needs torch(, \w+)*, which are not "
        r'installed; install them with: pip install "seqq\[deep\]"\n',
        err,
    )
    assert not out.exists()


def test_baselines_is_not_part_of_all() -> None:
    from models.pursuit.experiment import EXPERIMENT

    assert "baselines" not in EXPERIMENT.sweeps


def test_the_standalone_experiment_is_listed_but_not_loaded_as_sweeps() -> None:
    from seqq.experiments.experiment import experiment_names, load_experiment

    assert "baselines" in experiment_names()
    with pytest.raises(ValueError, match=r"^experiment 'baselines' runs on its own \(seqq "
                       r"reproduce --experiment baselines\)"):  # fmt: skip
        load_experiment("baselines")


def test_all_is_refused_for_the_standalone_experiment(monkeypatch, capsys, tmp_path) -> None:
    from seqq.experiments import experiment

    fake = dataclasses.replace(experiment.STANDALONE["baselines"], needs=("numpy",))
    monkeypatch.setitem(experiment.STANDALONE, "baselines", fake)
    out = tmp_path / "out"
    assert main(["reproduce", "--experiment", "baselines", "--all", "--out", str(out)]) == 2
    assert capsys.readouterr().err == (
        "seqq reproduce: error: --all: experiment baselines has no optional parts; leave it out\n"
    )
    assert not out.exists()


def test_the_module_names_the_extra_without_torch(monkeypatch, capsys) -> None:
    monkeypatch.setitem(sys.modules, "torch", None)
    assert bl.main(["--budget", "quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.endswith('install them with: pip install "seqq[deep]"\n')


def test_a_stopped_run_is_reported_with_its_unfinished_runs(evaluations, tmp_path) -> None:
    import json

    runs = tmp_path / "runs"
    runs.mkdir()
    (tmp_path / "budget.json").write_text(json.dumps(dataclasses.asdict(TINY)))
    for (method, seed), frame in evaluations.groupby(["method", "seed"]):
        frame.to_csv(runs / f"main-{method}-seed{seed}.csv", index=False)
    for lr, steps in zip(TINY.search_lrs, (40, 30, 35), strict=True):
        name = bl.ippo_method(lr).name
        rows = pd.DataFrame({
            "stage": "search", "method": name, "learning_rate": lr, "seed": 100,
            "checkpoint": [0, 64], "env_steps": [0, 64], "agent_steps": [0, 1280],
            "cpu_seconds": [0.0, 1.0], "eval_seed": 20_000, "steps": [40, steps],
            "completed": [False, True], "surrounded": [2, 4], "run_cpu_seconds": 2.0,
        })  # fmt: skip
        rows.to_csv(runs / f"search-{name}-seed100.csv", index=False)
    assert bl.budget_of(tmp_path) == TINY
    text = bl.report_from_runs(tmp_path, command="python -m models.pursuit.baselines").read_text()
    # the search chose 3e-3 (30 steps): the default's and the searched rate's main runs are due
    missing = [f"`main-ippo-seed{s}`" for s in TINY.seeds]
    missing += [f"`main-ippo_tuned-seed{s}`" for s in TINY.seeds]
    assert (
        "Not finished when this report was built (stopped for time): " + ", ".join(missing) + "."
        in text
    )
    assert "| 0.003 | 30.0 | 100% | 1 | yes |" in text
    # its wall time is read from the files, and says so
    assert "minutes of wall time (from the last start of the command to its last run's" in text
