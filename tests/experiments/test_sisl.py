"""seqq.experiments.sisl: SISL pursuit's mapping to seqq's states and K, and the comparison."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

# the comparison runs on PettingZoo 1.28's pursuit_v6: pip install "seqq[sisl]"
pytest.importorskip("pettingzoo.sisl.pursuit_v6", reason="SISL pursuit_v6 (the sisl extra)")

from seqq.experiments import cli
from seqq.experiments.sisl import (
    ALGORITHMS,
    PursuitSight,
    blocks_of,
    compare,
    evader_state,
    evaders_caught,
    main,
    make_env,
)


def test_evader_state_marks_the_moore_directions() -> None:
    window = np.zeros((7, 7, 3), dtype=np.float32)
    window[3, 6, 2] = 1.0  # row 3, column 6: dx = +3, dy = 0 (east, bit 0)
    window[0, 3, 2] = 2.0  # dx = 0, dy = -3 (direction 6)
    window[5, 1, 2] = 1.0  # dx = -2, dy = +2 (direction 3)
    window[1, 1, 1] = 1.0  # a pursuer: not an evader
    assert evader_state("pursuer_0", window) == (1 << 0) | (1 << 6) | (1 << 3)
    assert evader_state("pursuer_0", np.zeros((7, 7, 3))) == 0


def test_the_window_and_the_sightings_agree_with_the_simulator() -> None:
    env = make_env(5)
    observations, _ = env.reset(seed=3)
    core = env.unwrapped.env
    evaders = {tuple(int(v) for v in core.evader_layer.get_position(k)) for k in range(30)}
    sight = PursuitSight(env)
    for agent, window in observations.items():
        seen = sight(agent, window)
        x, y = seen.position
        near = {(ex, ey) for ex, ey in evaders if abs(ex - x) <= 3 and abs(ey - y) <= 3}
        assert {(tx, ty) for _, tx, ty in seen.targets} == near
        assert all(key == tx * 16 + ty for key, tx, ty in seen.targets)
    assert evaders_caught(env) == 0
    env.close()


def test_blocks_cover_the_episodes_in_order() -> None:
    assert blocks_of(20, 4) == [(1, 5), (6, 10), (11, 15), (16, 20)]
    assert blocks_of(5, 2) == [(1, 2), (3, 5)]
    assert blocks_of(2, 4) == [(1, 1), (2, 2)]


def test_the_comparison_writes_its_table(tmp_path: Path) -> None:
    table = compare(episodes=2, seeds=2, max_cycles=4, n_evaders=3, out=tmp_path, n_blocks=2)
    with (tmp_path / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(ALGORITHMS) * 2 * 2
    assert {r["algorithm"] for r in rows} == set(ALGORITHMS)
    assert all(r["steps"] == "4" for r in rows)
    assert [t["algorithm"] for t in table] == [a for a in ALGORITHMS for _ in range(2)]
    first = next(t for t in table if t["algorithm"] == "random" and t["episodes"] == "1-1")
    mine = [float(r["reward"]) for r in rows if r["algorithm"] == "random" and r["episode"] == "1"]
    assert first["reward"] == pytest.approx(np.mean(mine))
    assert first["reward_low"] <= first["reward"] <= first["reward_high"]
    text = (tmp_path / "table.md").read_text()
    assert "3 evaders, max_cycles=4, 2 training episodes; mean over 2 seeds" in text
    assert text.count("\n| improved |") == 2 and "| random | 2-2 |" in text
    assert (tmp_path / "table.csv").read_text().startswith("algorithm,episodes,caught,")


def test_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["--episodes", "0"]) == 2
    assert "episodes must be an integer in [1, 1000000], actual value: '0'" in (
        capsys.readouterr().err
    )
    out = tmp_path / "t"
    argv = ["sisl", "--episodes", "1", "--seeds", "1", "--max-cycles", "2", "--jobs", "1"]
    assert cli.main([*argv, "--evaders", "2", "--out", str(out)]) == 0
    assert "| conventional | 1-1 |" in (out / "table.md").read_text()
