"""Smoke run of the benchmark harness (no timed assertions: figures live in the benchmark)."""

from __future__ import annotations

import json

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


def test_quick_run_writes_the_doc_the_plot_and_the_raw_results(tmp_path, capsys):
    doc, image, raw = tmp_path / "perf.md", tmp_path / "perf.png", tmp_path / "raw.json"
    doc.write_text(f"# Perf\n\nnotes\n\n{bench.MARK_START}\nold\n{bench.MARK_END}\n\nmore\n")
    argv = ["--quick", "--sizes", "24", "--repeats", "1", "--no-memory"]
    assert bench.main([*argv, "--doc", str(doc), "--plot", str(image), "--json", str(raw)]) == 0
    text = doc.read_text()
    assert "notes" in text and "more" in text and "old" not in text
    assert "| 24 | improved |" in text
    assert image.stat().st_size > 0
    assert set(json.loads(raw.read_text())["sizes"]["24"]) == set(bench.IMPLEMENTATIONS)
    assert "boid_flockers" in capsys.readouterr().out


def test_peak_memory_runs_in_a_fresh_process():
    mem = bench.peak_memory("improved", 24, 2)
    assert mem["peak_mb"] >= mem["imports_mb"] > 0.0
