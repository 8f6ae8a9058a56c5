"""Golden runs: the same seed gives the same bits, on both engines and on every CPU.

Pure optimisations must not change a single trajectory or Q-value. If a change to the model's
behaviour is deliberate, update the digests in the same commit and say why in its message.

The slow test runs the golden runs in fresh processes under settings that make this machine
compute as others do: each of OpenBLAS's kernels, numpy without its AVX2, FMA3 and AVX-512
loops, the C library without its FMA and AVX2 variants, and one thread. Every setting must give
the digests below (see docs/guarantees.md).
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from seqq.learners import ALGORITHMS
from tests.pursuit.golden import ENGINES, PARTS, RESUMED_PARTS, digests

ROOT = Path(__file__).resolve().parents[2]

#: The golden digests, one set per algorithm: both engines must give it.
GOLDEN = {
    "conventional": {
        "knowledge": "13b110711fe5e652",
        "positions": "60171f829b871c3f",
        "q_values": "fcf4c40ddb134f61",
        "rows": "48e5db5c78a5b902",
        "trials": "833005e3e85a87dd",
    },
    "improved": {
        "knowledge": "bd8eb044b5feca2a",
        "positions": "b524a66a49583b1a",
        "q_values": "3c56e048d44d57f7",
        "rows": "fed1e06a92c6baa5",
        "trials": "45d0d666f08d9856",
    },
    "shared_kb": {
        "knowledge": "239a030094e02fed",
        "positions": "82efc3326d5f9515",
        "q_values": "b8ca08837a536395",
        "rows": "a2983fb53d3b027f",
        "trials": "c130fc0f6dbb7148",
    },
    "shared_kb_wss": {
        "knowledge": "baaf4ea2c3b7ab55",
        "positions": "ce050ad803f37c4d",
        "q_values": "34ab74a3efaca3e0",
        "rows": "59d0a488110e2f72",
        "trials": "c4baae2cdc78c8d5",
    },
    "shared_table": {
        "knowledge": "6026094a5a15f9f9",
        "positions": "c8d512e68d6781f5",
        "q_values": "828713aba1f3aa5b",
        "rows": "56a08f3ac30326ee",
        "trials": "0bcf24a10b302fff",
    },
}

_NO_SIMD = "AVX2 FMA3 AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"
_ONE_THREAD = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}
_LIBM_NO_FMA = "glibc.cpu.hwcaps=-AVX2,-FMA"

#: The settings, by name: environment variables read when numpy and the C library load.
SETTINGS: dict[str, dict[str, str]] = {
    "default": {},
    **{
        f"openblas-{core}": {"OPENBLAS_CORETYPE": core}
        for core in ("Prescott", "Nehalem", "Sandybridge", "Haswell")
    },
    "numpy-no-simd": {"NPY_DISABLE_CPU_FEATURES": _NO_SIMD},
    "libm-no-fma": {"GLIBC_TUNABLES": _LIBM_NO_FMA},
    "one-thread": _ONE_THREAD,
    "old-cpu-one-thread": {
        "OPENBLAS_CORETYPE": "Prescott",
        "NPY_DISABLE_CPU_FEATURES": _NO_SIMD,
        "GLIBC_TUNABLES": _LIBM_NO_FMA,
        **_ONE_THREAD,
    },
}

#: Variables that would otherwise leak the session's own choices into every setting.
_CLEARED = (
    "OPENBLAS_CORETYPE",
    "NPY_DISABLE_CPU_FEATURES",
    "GLIBC_TUNABLES",
    *_ONE_THREAD,
)


def environment(setting: dict[str, str]) -> dict[str, str]:
    """This process's environment with ``setting`` in place of any such variable of its own."""
    env = {k: v for k, v in os.environ.items() if k not in _CLEARED}
    env.update(setting)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return env


def differences(
    got: dict[str, dict[str, dict[str, str]]],
    engines: tuple[str, ...] = ENGINES,
    parts: tuple[str, ...] = PARTS,
) -> list[str]:
    """What differs from :data:`GOLDEN`, one line per algorithm and engine, naming the parts."""
    lines = []
    for algorithm, want in sorted(GOLDEN.items()):
        for engine in engines:
            have = got.get(algorithm, {}).get(engine, {})
            changed = [part for part in parts if have.get(part) != want[part]]
            if changed:
                lines.append(f"{algorithm} on {engine}: {', '.join(changed)} differ")
    return lines


def test_every_algorithm_has_a_golden_run() -> None:
    assert sorted(GOLDEN) == sorted(ALGORITHMS)


@pytest.mark.parametrize("algorithm", sorted(GOLDEN))
@pytest.mark.parametrize("engine", ENGINES)
def test_golden_run_is_unchanged(algorithm: str, engine: str) -> None:
    got = digests(algorithm, engine)
    changed = [part for part in PARTS if got[part] != GOLDEN[algorithm][part]]
    assert not changed, f"{algorithm} on {engine}: {', '.join(changed)} differ ({got})"


def test_differences_name_the_parts() -> None:
    got = json.loads(json.dumps({a: {e: dict(d) for e in ENGINES} for a, d in GOLDEN.items()}))
    assert differences(got) == []
    got["improved"]["mesa"]["q_values"] = "0" * 16
    got["improved"]["mesa"]["rows"] = "0" * 16
    assert differences(got) == ["improved on mesa: q_values, rows differ"]


def _python(setting: dict[str, str], *args: str) -> str:
    """Run ``python ARGS`` from the checkout under ``setting``; its output (it must succeed)."""
    proc = subprocess.run(
        [sys.executable, *args],
        cwd=ROOT,
        env=environment(setting),
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.strip()


def _run(setting: dict[str, str], *args: str) -> dict:
    out = _python(setting, "-m", "tests.pursuit.golden", *args)
    return json.loads(out.splitlines()[-1]) if out else {}


def _cpu_has_fma() -> bool:
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return " fma " in flags or flags.rstrip().endswith(" fma")


@pytest.mark.slow
def test_golden_runs_are_the_same_under_every_cpu_setting() -> None:
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = dict(zip(SETTINGS, pool.map(_run, SETTINGS.values()), strict=True))
    report = [
        f"{name}: {line}"
        for name, result in results.items()
        for line in differences(result["digests"])
    ]
    assert not report, "\n".join(report)
    if sys.platform == "linux" and _cpu_has_fma():
        # the C library's FMA variants were really switched off, so the setting tested them
        assert results["libm-no-fma"]["libm"] != results["default"]["libm"]


@pytest.mark.slow
def test_a_checkpoint_resumes_on_another_cpu_as_the_run_that_never_stopped(tmp_path) -> None:
    """Saved at the end of trial 2 on an imitated old CPU; resumed here on either engine."""
    _run(SETTINGS["old-cpu-one-thread"], "checkpoint", str(tmp_path))
    for engine in ENGINES:
        got = _run(SETTINGS["default"], "resume", engine, str(tmp_path))["digests"]
        assert not differences(got, (engine,), RESUMED_PARTS)


def _reproduce(args: tuple[str, dict[str, str]]) -> Path:
    out, setting = args
    _python(setting, "-m", "seqq", "reproduce", "--quick", "--out", out, "--no-progress")
    return Path(out)


@pytest.mark.slow
def test_reproduction_gives_the_same_tables_on_an_old_cpu(tmp_path: Path) -> None:
    import pandas as pd

    jobs = [
        (str(tmp_path / "default"), SETTINGS["default"]),
        (str(tmp_path / "old"), SETTINGS["old-cpu-one-thread"]),
    ]
    with ThreadPoolExecutor(max_workers=2) as pool:
        here, old = pool.map(_reproduce, jobs)
    tables = sorted(p.name for p in (here / "tables").glob("*.csv"))
    assert tables and tables == sorted(p.name for p in (old / "tables").glob("*.csv"))
    differ = [
        n
        for n in tables
        if (here / "tables" / n).read_bytes() != (old / "tables" / n).read_bytes()
    ]
    assert not differ, f"tables that differ: {differ}"
    for path in sorted((here / "data").glob("*.parquet")):
        pd.testing.assert_frame_equal(
            pd.read_parquet(path), pd.read_parquet(old / "data" / path.name), check_exact=True
        )


#: The knowledge file each golden run saves (fast engine), byte for byte but its ``model``
#: line: the same on every Mesa version and CPU (it holds seqq's version, so a release
#: changes these).
GOLDEN_FILES = {
    "conventional": "1265ec1c89467e5f",
    "improved": "b8fb4f0d922271eb",
    "shared_kb": "ce681516a2e96161",
    "shared_kb_wss": "8458da07c5a7a9f5",
    "shared_table": "00ca1554d9a814ae",
}


@pytest.mark.parametrize("algorithm", sorted(GOLDEN_FILES))
def test_golden_knowledge_file_is_unchanged(algorithm: str, tmp_path: Path) -> None:
    from models.pursuit import PursuitModel
    from tests.pursuit.golden import GOLDEN_PARAMS

    model = PursuitModel(algorithm=algorithm, engine="fast", **GOLDEN_PARAMS)
    model.run_model()
    model.knowledge.save(tmp_path / "team.json")
    lines = (tmp_path / "team.json").read_bytes().splitlines(keepends=True)
    # the model's line, added after these digests were taken; every other byte is as it was
    assert lines.pop(4) == b'"model":["models.pursuit.model:PursuitModel"],\n'
    digest = hashlib.sha256(b"".join(lines)).hexdigest()[:16]
    assert digest == GOLDEN_FILES[algorithm]
