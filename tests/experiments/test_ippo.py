"""IPPO through SuperSuit and Stable-Baselines3 (seqq/experiments/ippo.py), and the baselines
experiment end to end on a tiny budget, every number of its report recomputed from the data.

Skipped where the ``deep`` extra (torch, stable-baselines3, supersuit) is not installed."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
pytest.importorskip("supersuit")

from models.pursuit import baselines as bl  # noqa: E402
from models.pursuit.env import parallel_env  # noqa: E402
from seqq.experiments import ippo  # noqa: E402

SMALL = {**bl.PAPER, "max_trial_steps": 30}
PPO = {"n_steps": 16, "batch_size": 32, "n_epochs": 1}


def _params(model) -> list[np.ndarray]:
    return [p.detach().numpy().copy() for p in model.policy.parameters()]


def _trained(checkpoints: list[int], seed: int = 5) -> tuple[list, list]:
    """Train, keeping each checkpoint's consumed steps and the final weights."""
    seen: list = []
    final: list = []

    def evaluate(policy: ippo.CheckpointPolicy) -> tuple[int, int]:
        rows = bl.evaluate_env(parallel_env(**SMALL), policy.act, [10_000])
        seen.append((policy.env_steps, policy.agent_steps, rows[0]["steps"]))
        final[:] = _params(policy.model)  # the last checkpoint's weights
        return policy.env_steps, policy.agent_steps

    ippo.train(parallel_env(**SMALL), seed=seed, checkpoints=checkpoints, evaluate=evaluate,
               learning_rate=1e-3, **PPO)  # fmt: skip
    return seen, final


def test_checkpoints_count_environment_steps_and_agent_steps() -> None:
    seen, _ = _trained([0, 16, 48])
    assert [(e, a) for e, a, _ in seen] == [(0, 0), (16, 320), (48, 960)]


def test_training_leaves_no_folder_in_the_temporary_directory(tmp_path, monkeypatch) -> None:
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # SB3's default logger's place
    _trained([0, 16, 32])
    assert not list(tmp_path.glob("SB3-*"))  # (torch keeps a cache of its own there)


def test_evaluating_does_not_change_the_training() -> None:
    _, with_evaluations = _trained([0, 16, 32, 48])
    _, without = _trained([0, 48])
    for a, b in zip(with_evaluations, without, strict=True):
        assert np.array_equal(a, b)


def test_the_same_seed_trains_and_evaluates_the_same() -> None:
    first, weights = _trained([0, 32])
    again, weights_again = _trained([0, 32])
    assert first == again
    assert all(np.array_equal(a, b) for a, b in zip(weights, weights_again, strict=True))
    _, other = _trained([0, 32], seed=6)
    assert not all(np.array_equal(a, b) for a, b in zip(weights, other, strict=True))


def test_seeded_resets_repeat_their_episodes() -> None:
    one = ippo.seeded_resets(parallel_env(**SMALL), np.random.default_rng(1))
    two = ippo.seeded_resets(parallel_env(**SMALL), np.random.default_rng(1))
    for _ in range(3):
        a, _ = one.reset()
        b, _ = two.reset()
        assert all(np.array_equal(a[k], b[k]) for k in a)
    with pytest.raises(TypeError, match=r"^rng must be a numpy.random.Generator, actual value"):
        ippo.seeded_resets(parallel_env(**SMALL), 1)


@pytest.mark.parametrize("points", [[], [-1, 5], [0, 5, 5], [10, 4]])
def test_bad_checkpoints_are_refused(points: list[int]) -> None:
    with pytest.raises(ValueError, match=r"^checkpoints must be increasing environment steps"):
        ippo.train(parallel_env(**SMALL), seed=0, checkpoints=points, evaluate=print)


def test_torch_runs_on_one_thread() -> None:
    ippo.require_deep()
    assert torch.get_num_threads() == 1


# -- the experiment end to end -----------------------------------------------------------------
TINY = dataclasses.replace(
    bl.QUICK, checkpoints=(0, 32, 64), seeds=(0, 1), eval_seeds=(10_000, 10_001),
    search_lrs=(3e-4, 3e-2, 3e-1), search_steps=32, max_trial_steps=30,
    ppo=(("n_steps", 16), ("batch_size", 32), ("n_epochs", 1)),
)  # fmt: skip


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("baselines")
    report = bl.reproduce_baselines(out, budget=TINY, number_processes=1,
                                    display_progress=False)  # fmt: skip
    return out, report.read_text()


def test_every_method_is_evaluated_at_every_checkpoint(run) -> None:
    out, _ = run
    rows = pd.read_csv(out / "evaluations.csv")
    methods = set(rows["method"])
    search = pd.read_csv(out / "tables" / "search.csv")
    chosen = float(search.loc[search["chosen"], "learning_rate"].iloc[0])
    expected = {*(m for m in bl.METHODS), *(["ippo_tuned"] if chosen != bl.DEFAULT_LR else [])}
    assert methods == expected
    counts = rows.groupby(["method", "seed", "checkpoint"]).size()
    assert len(counts) == len(expected) * len(TINY.seeds) * len(TINY.checkpoints)
    assert (counts == len(TINY.eval_seeds)).all()
    assert set(rows["eval_seed"]) == set(TINY.eval_seeds)
    ppo = rows[rows["method"].str.startswith("ippo")]
    assert (ppo["env_steps"] == ppo["checkpoint"]).all()  # checkpoints are whole rollouts


def test_every_number_of_the_report_is_recomputed(run) -> None:
    out, text = run
    rows = pd.read_csv(out / "evaluations.csv")
    search_rows = pd.read_csv(out / "search.csv")
    names = bl.labels(rows)
    by_seed = rows.groupby(["method", "checkpoint", "seed"])
    seeds = by_seed["steps"].mean()
    completion = by_seed["completed"].mean()
    for (method, point), values in seeds.groupby(level=[0, 1]):
        mean = values.mean()
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| {names[method]} |")
                    and "[" in ln and "%" not in ln)  # fmt: skip
        assert f"{mean:.0f} [" in line
        done = completion.loc[(method, point)].mean()
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| {names[method]} |")
                    and "%" in ln)  # fmt: skip
        assert f"{done:.0%} [" in line
    last = search_rows[search_rows["checkpoint"] == search_rows["checkpoint"].max()]
    for lr, group in last.groupby("learning_rate"):
        assert (
            f"| {lr:g} | {group['steps'].mean():.1f} | {group['completed'].mean():.0%} |" in text
        )
    verdict = pd.read_csv(out / "tables" / "verdict.csv")
    for r in verdict.itertuples():
        at = seeds.xs(r.checkpoint, level=1).groupby(level=0).mean()
        assert r.winner == at.idxmin()
        assert f"{names[r.winner]} wins" in text
    meta = json.loads((out / "reproduce.json").read_text())
    assert f"{meta['wall_seconds'] / 60:.1f} minutes of wall time" in text
    cpu = sum(f.groupby(["method", "seed"])["run_cpu_seconds"].first().sum()
              for f in (rows, search_rows))  # fmt: skip
    assert meta["cpu_seconds"] == pytest.approx(cpu)
    assert (out / "figures" / "baselines.png").is_file()


def test_a_second_run_resumes_and_another_budget_is_refused(run) -> None:
    out, _ = run
    mtimes = {p: p.stat().st_mtime for p in (out / "runs").iterdir()}
    bl.reproduce_baselines(out, budget=TINY, number_processes=1, display_progress=False)
    assert {p: p.stat().st_mtime for p in (out / "runs").iterdir()} == mtimes
    other = dataclasses.replace(TINY, eval_seeds=(10_005,))
    with pytest.raises(ValueError, match=r"^out must be a new folder or one of the same budget"):
        bl.reproduce_baselines(out, budget=other, number_processes=1, display_progress=False)
    assert not math.isnan(pd.read_csv(out / "tables" / "curve.csv")["steps"].iloc[0])
