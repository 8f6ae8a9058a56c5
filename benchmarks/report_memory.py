"""Peak memory and time of ``seqq report`` on the paper's sweep and on one ten times larger.

Run from the repository root::

    python -m benchmarks.report_memory                   # 50 and 500 replicates
    python -m benchmarks.report_memory --replicates 50   # the paper's sweep alone

It runs ``batch/paper.toml`` with 50 replicates (the paper's) and with ten times as many into
``results/bench/report/`` (once: a sweep resumes, so a second call only reports), then, for each
folder, in a fresh process each:

- ``seqq report DIR``: the report, read part by part (peak RSS of the process and its Figure 3
  process, which ``os.wait4`` gives for the child);
- the baseline, every table of ``load_results(DIR)`` read: the whole per-step table in
  memory, which the report held (with copies) before it streamed.

It prints the megabytes and seconds of each, and their ratio. Paired seeds make replicates
0-49 of the large sweep the paper's own runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The baseline: the whole-frame read (load_results reads a table when it is first asked for).
WHOLE = (
    "from seqq.experiments.batch import load_results; import sys; "
    "dict(load_results(sys.argv[1]).tables)"
)


def generate(folder: Path, replicates: int) -> float:
    """Run the paper's sweep with ``replicates`` into ``folder/sweeps/paper``; its seconds.

    Figure 3's trajectories are recorded beside it, once.
    """
    from models.pursuit.experiment import EXPERIMENT
    from seqq.experiments.sweepfile import load_sweep

    spec = dataclasses.replace(load_sweep(ROOT / "batch" / "paper.toml"), replicates=replicates)
    t0 = time.perf_counter()
    spec.run(folder / "sweeps" / "paper", display_progress=False)
    seconds = time.perf_counter() - t0
    if EXPERIMENT.recording and not (folder / "trajectories.parquet").is_file():
        EXPERIMENT.recording.run(folder, spec)
    return seconds


def measure(argv: list[str]) -> tuple[float, float]:
    """Peak RSS (MB) and wall seconds of ``argv`` run as a child process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    seconds = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{' '.join(argv)} failed with status {status}")
    return usage.ru_maxrss / 1024.0, seconds


def main(argv: list[str] | None = None) -> None:
    """Generate the sweeps if needed, measure, print a table and the JSON of the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--replicates", type=int, nargs="+", default=[50, 500])
    parser.add_argument("--folder", type=Path, default=ROOT / "results" / "bench" / "report")
    args = parser.parse_args(argv)
    rows = []
    for replicates in args.replicates:
        folder = args.folder / f"paper{replicates}"
        sweep_seconds = generate(folder, replicates)
        report_mb, report_s = measure([sys.executable, "-m", "seqq", "report", str(folder)])
        whole_mb, whole_s = measure([sys.executable, "-c", WHOLE, str(folder / "sweeps/paper")])
        rows.append(
            {
                "replicates": replicates,
                "sweep_seconds": round(sweep_seconds, 1),
                "report_peak_mb": round(report_mb),
                "report_seconds": round(report_s, 1),
                "load_results_peak_mb": round(whole_mb),
                "load_results_seconds": round(whole_s, 1),
                "ratio": round(whole_mb / report_mb, 2),
            }
        )
    head = "| replicates | `seqq report` MB | s | `load_results` MB | s | ratio |"
    print(head + "\n|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['replicates']} | {r['report_peak_mb']} | {r['report_seconds']} | "
            f"{r['load_results_peak_mb']} | {r['load_results_seconds']} | {r['ratio']}x |"
        )
    print(json.dumps(rows))


if __name__ == "__main__":  # the sweep's workers are spawned processes
    main()
