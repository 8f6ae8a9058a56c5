"""The names users import, where the README and docs put them, keep working."""

from __future__ import annotations

import importlib

import pytest

DOCUMENTED = [
    ("models.pursuit", ["PursuitModel", "Predator", "Prey", "PARAMETERS"]),
    ("models.foraging", ["ForagingModel", "Forager", "PARAMETERS"]),
    ("seqq.experiments.batch", ["run_sweep", "load_results", "plan_runs", "dask_executor"]),
    ("seqq.experiments.sweepfile", ["load_sweep", "SweepSpec"]),
    ("seqq.sensing", ["sector_bits", "sector_of", "bits_to_key"]),
    ("seqq.sharing", ["wss_weights", "wss_mix", "expertise", "team_weights"]),
    ("seqq.knowledge", ["SharedKnowledge", "RulesRepository", "KnowledgeBase", "Target"]),
    ("seqq.learners", ["ALGORITHMS", "TeamLearner", "settings_for"]),
    ("seqq.fpmath", ["sin", "cos", "atan2", "ordered_sum"]),
    ("seqq.toolkit", ["LearningModel", "LearningRobot", "moore_bits", "sector_key"]),
    ("seqq.toolkit.viz", ["Portrayal", "Chart", "Comparison", "AppModel", "model_page"]),
    ("seqq.experiments.cli", ["main", "UsageError"]),
]


@pytest.mark.parametrize(("module", "names"), DOCUMENTED)
def test_documented_names_import(module: str, names: list[str]) -> None:
    imported = importlib.import_module(module)
    missing = [name for name in names if not hasattr(imported, name)]
    assert not missing, f"{module} lacks {missing}"


def test_every_public_name_is_defined() -> None:
    for module, _ in DOCUMENTED:
        imported = importlib.import_module(module)
        for name in getattr(imported, "__all__", []):
            assert hasattr(imported, name), f"{module}.__all__ names {name}, which is not there"


def test_the_viz_package_names_what_the_apps_use() -> None:
    """``seqq.toolkit.viz`` exports the pieces an app's ``app.py`` uses, and no others."""
    import re
    from pathlib import Path

    from seqq.toolkit import viz

    root = Path(__file__).resolve().parents[1]
    used = set()
    for app in ("models/pursuit/app.py", "models/foraging/app.py"):
        used |= set(re.findall(r"\bviz\.(\w+)", (root / app).read_text()))
    assert used == set(viz.__all__)
    assert not set(viz._MOVED) & set(viz.__all__)


def test_knowledge_loads_through_its_documented_method(tmp_path) -> None:
    from models.pursuit import PursuitModel
    from seqq.knowledge import SharedKnowledge

    model = PursuitModel(seed=1, n_trials=1, max_trial_steps=10)
    model.run_model()
    loaded = SharedKnowledge.load(model.knowledge.save(tmp_path / "team.json"))
    assert loaded.rules.keys == model.knowledge.rules.keys


def test_the_package_doc_names_only_modules_that_exist() -> None:
    import re

    import seqq

    named = re.findall(r":mod:`([\w.]+)`", seqq.__doc__)
    assert "seqq.toolkit" in named and "seqq.experiments" in named
    for module in named:
        importlib.import_module(module)


def test_the_algorithm_imports_no_mesa() -> None:
    """seqq's own modules (not the toolkit, the experiments, the re-exports, the one Mesa
    adapter seqq.mesa_compat) import no Mesa."""
    import pkgutil
    import subprocess
    import sys

    import seqq

    shims = {"batch", "sweepfile", "__main__", "mesa_compat"}
    names = [
        f"seqq.{m.name}"
        for m in pkgutil.iter_modules(seqq.__path__)
        if not m.ispkg and m.name not in shims
    ]
    assert "seqq.learners" in names and "seqq.knowledge" in names
    code = (
        "import importlib, sys\n"
        f"for name in {names!r}: importlib.import_module(name)\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('mesa', 'solara')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_reading_results_loads_no_model() -> None:
    """`seqq report` on the paper's folders imports its figures and claims, not the model.

    models.pursuit names its classes lazily (seqq.lazy): Mesa, numba and the compiled kernel
    are about 100 MB of a report's memory.
    """
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import seqq.experiments.report, models.pursuit.experiment\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'mesa', 'numba', 'solara'}),"
        " 'models.pursuit.kernel' in sys.modules)\n"
        "from models.pursuit import PursuitModel, Predator\n"
        "import models.pursuit\n"
        "print(PursuitModel.__name__, 'PursuitModel' in dir(models.pursuit))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == ["[] False", "PursuitModel True"], out.stdout
