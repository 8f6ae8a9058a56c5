"""The reproduction pipeline in quick mode, for the paper and for the foraging experiment:
every file exists, and the report's numbers agree with the data written in the same run."""

from __future__ import annotations

import json
import re
from importlib.metadata import version

import pandas as pd
import pytest

from models.foraging.experiment import EXPERIMENT as FORAGING
from models.pursuit.experiment import EXPERIMENT as PURSUIT
from seqq.experiments.cli import main
from seqq.experiments.reproduce import sweep_spec
from seqq.experiments.stats import bootstrap_median_ratio, mann_whitney

pytestmark = pytest.mark.slow

QUICK = PURSUIT.quick

FIGURES = [
    "fig3_trajectories.png",
    "fig3c_final_state.png",
    "fig4_searching.png",
    "fig4_searching_hull.png",
    "fig5_weights.png",
    "fig6_execution.png",
    "fig6_learning.png",
    "fig6_execution_hull.png",
    "fig6_learning_hull.png",
    "fig_ablation.png",
    "fig_scaling.png",
    "learning_curve_causes.png",
]


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("paper")
    assert main(["reproduce", "--quick", "--all", "--out", str(out), "--no-progress"]) == 0
    return out


def test_every_output_exists(results) -> None:
    for name in ["report.md", "report.html", "reproduce.json", "trajectories.parquet"]:
        assert (results / name).is_file(), name
    for name in FIGURES:
        path = results / "figures" / name
        assert path.is_file() and path.stat().st_size > 10_000, name
    for name in ["claims.csv", "execution.csv", "ablation.csv", "replicates_paper.csv",
                 "scaling.csv", "learning_curve.csv"]:  # fmt: skip
        assert (results / "tables" / name).is_file(), name
    for sweep in PURSUIT.sweeps:
        assert (results / "data" / f"steps_{sweep}.parquet").is_file()
        assert (results / "data" / f"trials_{sweep}.parquet").is_file()
    html = (results / "report.html").read_text()
    assert html.count("<img") == len(FIGURES)
    md = (results / "report.md").read_text()
    for name in FIGURES:
        assert f"figures/{name}" in md


def test_quick_mode_is_quick_and_says_so(results) -> None:
    trials = pd.read_parquet(results / "data" / "trials_paper.parquet")
    assert trials.groupby("run_id")["trial"].max().max() == QUICK.n_trials
    assert trials["run_id"].nunique() == 2 * QUICK.replicates
    assert "**Quick mode**" in (results / "report.md").read_text()


def test_report_numbers_agree_with_the_data(results) -> None:
    trials = pd.read_parquet(results / "data" / "trials_paper.parquet")
    per_run = trials.groupby(["algorithm", "run_id"])["steps"].mean()
    medians = per_run.groupby("algorithm").median()
    table = pd.read_csv(results / "tables" / "execution.csv")
    paper = table[table["sweep"] == "paper"].set_index("algorithm")
    for algorithm in ("improved", "conventional"):
        assert paper.loc[algorithm, "median"] == pytest.approx(medians[algorithm])
        assert paper.loc[algorithm, "replicates"] == QUICK.replicates
    claims = pd.read_csv(results / "tables" / "claims.csv")
    text = claims.loc[claims["claim"].str.contains("execution time")].iloc[0]["measured"]
    assert f"improved {medians['improved']:.1f}" in text
    assert f"conventional {medians['conventional']:.1f}" in text
    md = (results / "report.md").read_text()
    assert text in md
    paper = claims[~claims["claim"].str.contains("number of robots|beyond the paper")]
    assert set(paper["verdict"]) <= {"reproduced", "partly", "not reproduced"}
    steps = pd.read_parquet(results / "data" / "steps_paper.parquet")
    first = steps[steps["Trial"] == 1].groupby(["algorithm", "run_id"])["Searching"].mean()
    searching = claims.loc[claims["claim"].str.contains("searching")].iloc[0]["measured"]
    value = float(re.search(r"improved ([\d.]+)", searching).group(1))
    assert value == pytest.approx(first["improved"].median(), abs=0.006)


def test_team_size_verdict_is_computed_from_the_data(results) -> None:
    from models.pursuit.scaling import scaling_claim
    from seqq.experiments.report import read_sweep

    claims = pd.read_csv(results / "tables" / "claims.csv")
    row = claims[claims["claim"].str.contains("number of robots")].iloc[0]
    (want,) = scaling_claim({"scaling": read_sweep(results / "sweeps" / "scaling")})
    assert (row["measured"], row["verdict"]) == (want["measured"], want["verdict"])
    # quick trials cut off most of the large teams': the verdict says where it cannot speak
    assert re.fullmatch(
        r"the advantage (grows|holds|shrinks) with team size from \d+ to \d+ predators(; at "
        r".* a median is beyond the \d+-step limit, so the ratio there is unknown)? \(`--all`'s "
        r"small version, which stops at 40 predators; `seqq reproduce --experiment scaling` "
        r"runs 5 to 160 with trials long enough for all of them\)|cannot say: .*",
        row["verdict"],
    )
    table = pd.read_csv(results / "tables" / "scaling.csv")
    assert set(table["series"]) == {"team", "density"}


def test_the_learning_curve_section_is_computed_from_the_data(results) -> None:
    from models.pursuit import curves
    from seqq.experiments.report import read_sweep

    sweeps = {name: read_sweep(results / "sweeps" / name) for name in PURSUIT.sweeps}
    claims = pd.read_csv(results / "tables" / "claims.csv")
    rows = claims[claims["claim"].str.startswith("(beyond the paper) why improved")]
    why = "(beyond the paper) why"
    want = [r for r in curves.claims_rows(sweeps) if r["claim"].startswith(why)]
    assert list(rows["verdict"]) == [r["verdict"] for r in want]
    assert list(rows["measured"]) == [r["measured"] for r in want]
    table = pd.read_csv(results / "tables" / "learning_curve.csv")
    pd.testing.assert_frame_equal(table, curves.curve_table(sweeps), check_dtype=False)
    md = (results / "report.md").read_text()
    section = md[md.index("## Learning curve") :]
    assert "| surround | variant | replicates |" in section
    assert section.count("| guide_limit 8 |") == 2  # one row per surround rule


def test_settings_and_seeds_are_in_the_report(results) -> None:
    md = (results / "report.md").read_text()
    spec = sweep_spec(PURSUIT, "paper")
    assert f"base seed {spec.base_seed}" in md
    assert "Package versions: " in md and f"mesa {version('mesa')}" in md
    assert "Wall time:" in md
    replicates = pd.read_csv(results / "tables" / "replicates_paper.csv")
    assert replicates["seed"].nunique() == QUICK.replicates  # paired across algorithms


def test_report_rebuilds_from_the_folder_alone(results, capsys) -> None:
    """`seqq report` draws in one process what `seqq reproduce`'s workers drew: the same files."""
    files = sorted([*results.glob("figures/*.png"), *results.glob("tables/*.csv")])
    assert len(files) > 10
    before = {path.name: path.read_bytes() for path in files}
    assert main(["report", str(results)]) == 0
    assert {path.name: path.read_bytes() for path in files} == before


def test_report_of_a_folder_without_results_is_one_line(tmp_path, capsys) -> None:
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("seqq report: error: no paper sweep in") and len(err.splitlines()) == 1


def test_default_is_the_paper_experiment_alone(tmp_path) -> None:
    """Without --all: the paper's sweep, its figures, and a note on what was not run."""
    out = tmp_path / "paper"
    assert main(["reproduce", "--quick", "--out", str(out), "--no-progress"]) == 0
    assert sorted(p.name for p in (out / "sweeps").iterdir()) == ["paper"]
    assert (out / "figures" / "fig6_execution.png").is_file()
    assert not (out / "figures" / "fig6_execution_hull.png").exists()
    md = (out / "report.md").read_text()
    assert "## Not run here" in md and "seqq reproduce --all" in md


def test_reproduce_json_names_the_experiment(results) -> None:
    meta = json.loads((results / "reproduce.json").read_text())
    assert meta["experiment"] == "models.pursuit.experiment:EXPERIMENT"
    assert meta["sweeps"] == list(PURSUIT.sweeps)
    assert meta["side_seconds"].keys() == {"trajectories and Figure 3"}


# -- the foraging experiment, by the same code ------------------------------------------------
@pytest.fixture(scope="module")
def foraging(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("foraging")
    argv = ["reproduce", "--experiment", "foraging", "--quick", "--out", str(out)]
    assert main([*argv, "--processes", "2", "--no-progress"]) == 0
    return out


def test_foraging_reproduces_its_own_figures_and_tables(foraging) -> None:
    assert sorted(p.name for p in (foraging / "sweeps").iterdir()) == ["foraging"]
    figures = ["fig_execution.png", "fig_learning.png", "fig_reporters.png"]
    assert sorted(p.name for p in (foraging / "figures").iterdir()) == figures
    for name in figures:
        assert (foraging / "figures" / name).stat().st_size > 10_000, name
    tables = ["claims.csv", "execution.csv", "replicates_foraging.csv"]
    assert sorted(p.name for p in (foraging / "tables").iterdir()) == tables
    assert not (foraging / "trajectories.parquet").exists()
    md = (foraging / "report.md").read_text()
    assert md.startswith(f"# {FORAGING.title}\n")
    assert "**Quick mode**" in md and "## Verdicts" in md and "## Not run here" not in md
    assert "until every unit of food is home" in md
    assert (foraging / "report.html").read_text().count("<img") == len(figures)
    replicates = pd.read_csv(foraging / "tables" / "replicates_foraging.csv")
    assert len(replicates) == 5 * FORAGING.quick.replicates
    assert {"delivered_mean", "searching_trial1", "targets_run"} <= set(replicates.columns)


def test_foraging_verdicts_are_computed_from_its_data(foraging) -> None:
    trials = pd.read_parquet(foraging / "data" / "trials_foraging.parquet")
    assert trials.groupby("run_id")["trial"].max().max() == FORAGING.quick.n_trials
    per_run = trials.groupby(["algorithm", "run_id"])["steps"].mean()
    completion = trials.groupby("algorithm")["completed"].mean()
    claims = pd.read_csv(foraging / "tables" / "claims.csv")
    # every question of the ablation, in its order: the sweep has all five algorithms
    assert list(zip(claims["variant"], claims["reference"], claims["question"], strict=True)) == [
        *FORAGING.comparisons
    ]
    for row in claims.itertuples():
        a, b = per_run[row.variant].to_numpy(), per_run[row.reference].to_numpy()
        ratio, low, high = bootstrap_median_ratio(a, b)
        assert (row.ratio_of_medians, row.ratio_low, row.ratio_high) == pytest.approx(
            (ratio, low, high)
        )
        p = mann_whitney(a, b)[1]
        assert row.mwu_p == pytest.approx(p, nan_ok=True)
        assert row.completion_variant == pytest.approx(completion[row.variant])
        assert row.completion_reference == pytest.approx(completion[row.reference])
        significant = p < 0.05  # False for nan
        if significant and high < 1:
            assert row.answer == f"yes: {1 - ratio:.0%} fewer steps"
        elif significant and low > 1:
            assert row.answer == f"no: {ratio - 1:.0%} more steps"
        else:
            assert row.answer == "no measurable difference"
        assert row.question in (foraging / "report.md").read_text()


def test_foraging_report_rebuilds_from_the_folder_alone(foraging) -> None:
    before = pd.read_csv(foraging / "tables" / "claims.csv")
    (foraging / "report.md").unlink()
    assert main(["report", str(foraging)]) == 0  # reproduce.json names the experiment
    pd.testing.assert_frame_equal(before, pd.read_csv(foraging / "tables" / "claims.csv"))
    assert (foraging / "report.md").read_text().startswith(f"# {FORAGING.title}\n")
    assert not (foraging / "figures" / "fig3_trajectories.png").exists()
