"""Sweep files with a [design] section: Sobol' designs through SALib, run by seqq sweep."""

from __future__ import annotations

import json
import re
import textwrap
from pathlib import Path

import numpy as np
import pytest

from seqq.experiments.batch import MissingExtraError, load_results
from seqq.experiments.sweepfile import SweepFileError, load_sweep, sweep_command
from tests.experiments.test_sweepfile import parse

pytest.importorskip("SALib", reason="the sensitivity extra is not installed")

DESIGNED = """\
model = "tests.experiments.toy_model:ToyModel"
replicates = 2
max_steps = 20
base_seed = 3
seed_mode = "independent"

[fixed]
n_trials = 2

[design]
method = "sobol"
samples = 4
seed = 11

[design.ranges]
rate = [0.2, 0.8]
n_agents = [0, 2]
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "design.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_the_design_is_salibs_saltelli_sample_mapped_to_the_ranges(tmp_path: Path) -> None:
    from SALib.sample import sobol

    spec = load_sweep(write(tmp_path, DESIGNED))
    design = spec.design
    assert design.names == ["rate", "n_agents"] and design.size == 4 * (2 + 2)
    unit = sobol.sample(
        {"num_vars": 2, "names": ["rate", "n_agents"], "bounds": [[0, 1]] * 2},
        4,
        calc_second_order=False,
        scramble=True,
        seed=11,
    )
    points = design.points()
    assert [p["rate"] for p in points] == pytest.approx(0.2 + 0.6 * unit[:, 0])
    # an int parameter: each of 0, 1, 2 with a third of the unit interval
    assert [p["n_agents"] for p in points] == np.floor(unit[:, 1] * 3).astype(int).tolist()
    assert all(isinstance(p["n_agents"], int) for p in points)
    # coinciding points (an int column swapped for one that floors alike) run once
    cases = design.cases()
    assert len(cases) == len({tuple(p.values()) for p in points})
    assert spec.cases == []


def test_seqq_sweep_runs_every_point_records_the_design_and_resumes(tmp_path: Path) -> None:
    path = write(tmp_path, DESIGNED)
    out = tmp_path / "out"
    argv = [str(path), "--out", str(out), "--processes", "1", "--no-progress"]
    assert sweep_command(parse(*argv)) == 0
    spec = load_sweep(path)
    recorded = json.loads((out / "sweep.json").read_text())["definition"]
    design = recorded["design"]
    assert design["samples"] == 4 and design["seed"] == 11 and design["method"] == "sobol"
    assert design["points"] == [list(p.values()) for p in spec.design.points()]
    assert recorded["cases"] == spec.design.cases()
    runs = load_results(out).runs
    assert len(runs) == 2 * len(spec.design.cases())
    assert runs["seed"].nunique() == len(runs)  # independent seeds, each recorded
    before = sorted(p.name for p in (out / "runs").iterdir())
    assert sweep_command(parse(*argv)) == 0  # a resume runs nothing new
    assert sorted(p.name for p in (out / "runs").iterdir()) == before


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (("samples = 4", "samples = 6"), r"\[design\] key 'samples' must be a power of two .*, "
         r"actual value: 6"),
        (("samples = 4", "samples = 1"), r"\[design\] key 'samples': samples must be an integer "
         r"in \[2, 1048576\], actual value: 1"),
        (("samples = 4\n", ""), r"\[design\] key 'samples' is missing"),
        (('method = "sobol"', 'method = "morris"'), r"\[design\] key 'method': method must be "
         r"one of 'sobol', actual value: 'morris'"),
        (("seed = 11", "seeds = 11"), r"\[design\] key 'seeds' is not known; known keys"),
        (("rate = [0.2, 0.8]", "speed = [0.2, 0.8]"), r"\[design.ranges\] key 'speed' is not a "
         r"parameter of ToyModel; known parameters: rate"),
        (("rate = [0.2, 0.8]", "rate = [0.8, 0.2]"), r"\[design.ranges\] key 'rate' must have "
         r"low < high, actual value: \[0.8, 0.2\]"),
        (("rate = [0.2, 0.8]", "rate = [0.2, 1.5]"), r"\[design.ranges\] key 'rate': rate must "
         r"be a number in \[0, 1\], actual value: 1.5"),
        (("rate = [0.2, 0.8]", "rate = [0.2]"), r"\[design.ranges\] key 'rate' must be \[low, "
         r"high\], actual value: \[0.2\]"),
        (("n_agents = [0, 2]", "n_agents = [0, 2.5]"), r"\[design.ranges\] key 'n_agents' must "
         r"be \[low, high\] of integers, actual value: \[0, 2.5\]"),
        (("rate = [0.2, 0.8]", 'label = ["a", "b"]'), r"\[design.ranges\] key 'label' must be a "
         r"number parameter, actual type: str"),
        (("n_trials = 2", "n_trials = 2\nrate = 0.5"), r"parameter 'rate' is in "
         r"\[design.ranges\] and in \[fixed\] or \[sweep\]; keep one"),
        (("[design]", "[[cases]]\nn_agents = 1\n\n[design]"), r"a sweep file has \[design\] or "
         r"\[\[cases\]\], not both"),
    ],
)  # fmt: skip
def test_bad_design_sections_are_one_line_naming_the_value(
    tmp_path: Path, change: tuple[str, str], match: str
) -> None:
    text = DESIGNED.replace(*change)
    with pytest.raises(SweepFileError, match=match) as info:
        load_sweep(write(tmp_path, text))
    assert "\n" not in str(info.value) and str(info.value).startswith(str(tmp_path))


def hide_salib(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make every ``import SALib...`` fail, as on a machine without the extra."""
    import builtins

    real = builtins.__import__

    def no_salib(name: str, *args, **kwargs):
        if name == "SALib" or name.startswith("SALib."):
            raise ImportError("No module named 'SALib'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_salib)


def test_seqq_sweep_without_salib_names_the_extra(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    hide_salib(monkeypatch)
    with pytest.raises(MissingExtraError, match=re.escape("pip install 'seqq[sensitivity]'")):
        load_sweep(write(tmp_path, DESIGNED))
    path = write(tmp_path, DESIGNED)
    assert sweep_command(parse(str(path), "--out", str(tmp_path / "o"), "--no-progress")) == 2
    err = capsys.readouterr().err
    assert err == "seqq sweep: error: Sobol' designs need SALib: pip install 'seqq[sensitivity]'\n"
