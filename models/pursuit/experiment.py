"""The paper's experiment: its sweeps, Figures 3-6, the ablation and the claims of Song et al.

``seqq reproduce`` (the default experiment) runs it; ``seqq report DIR`` rebuilds its report
from the folder. :data:`EXPERIMENT` declares:

- the sweeps: ``batch/paper.toml`` (improved against conventional, 50 replicates of 50 trials,
  the paper's settings, disc surround rule), and with ``--all`` ``paper-hull.toml`` (the same
  under the convex-hull rule) and ``ablation.toml`` (the steps between the two algorithms);
- one run per algorithm that records every robot's position in the first 20 trials, drawn as
  Figure 3 (:func:`record_trajectories`), beside the sweeps;
- Figures 4-6 and the ablation's figure, drawn from the sweeps' data;
- the paper's claims (:func:`claims`), each with a verdict computed from the data.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.artist import Artist

from models.pursuit import curves
from models.pursuit.scaling import figure_scaling, scaling_claim
from seqq.experiments.experiment import Experiment, Figure, Quick, Recording, Table
from seqq.experiments.figures import (
    algorithm_color,
    algorithm_label,
    figure_execution,
    figure_learning,
    matrix,
    pyplot,
    save_figure,
)
from seqq.experiments.report import ALPHA, Sweep, execution_table
from seqq.experiments.stats import mann_whitney, mean_band
from seqq.experiments.sweepfile import SweepSpec

__all__ = ["EXPERIMENT", "arena_of", "claims", "draw_figure3", "record_trajectories"]

BASELINE = "conventional"
#: Figure 5's claim: the share of replicates whose rule converged to the paper's actions.
MOST, HALF = 0.8, 0.5
#: Figure 3 records the first this many trials.
TRAJECTORY_TRIALS = 20


# -- Figure 3: trajectories ------------------------------------------------------------------
def record_trajectories(model_cls: type, params: dict[str, Any], n_trials: int) -> pd.DataFrame:
    """Every robot's position after every step of the first ``n_trials`` trials (Figure 3).

    Returns:
        Rows ``trial, step, robot, kind, x, y, surrounded``, where ``step`` counts within the
        trial. Trial 1 starts with its placement (step 0); a later trial's placement happens
        inside its first step, so its rows start at step 1.
    """
    model = model_cls(**{**params, "n_trials": n_trials})
    rows: list[tuple] = []

    def snapshot() -> None:
        caught = {p.index for p in model.preys if p.surrounded}
        # Mesa's position array: the same floats as the arena's, on either engine
        for i, (x, y) in enumerate(model.space.agent_positions.tolist()):
            kind = "predator" if i < model.n_predators else "prey"
            rows.append((model.trial, model.trial_step, i, kind, x, y, i in caught))

    snapshot()
    while model.running:
        model.step()
        snapshot()
    frame = pd.DataFrame(rows, columns=["trial", "step", "robot", "kind", "x", "y", "surrounded"])
    # the closing step moves nothing and would repeat the last snapshot
    return frame.drop_duplicates(["trial", "step", "robot"], keep="first").reset_index(drop=True)


def _record(out: Path, paper: SweepSpec) -> dict[str, list[str]]:
    """The recording step: Figure 3's trajectories into ``out/trajectories.parquet``, drawn.

    ``seqq reproduce`` runs it in a thread while the sweeps run.
    """
    frames = []
    for algorithm in paper.sweep["algorithm"]:
        params = {**paper.fixed, "algorithm": algorithm, "seed": paper.base_seed}
        n = min(TRAJECTORY_TRIALS, params["n_trials"])
        frame = record_trajectories(paper.model_cls, params, n)
        frames.append(frame.assign(algorithm=algorithm))
    pd.concat(frames, ignore_index=True).to_parquet(out / "trajectories.parquet", index=False)
    # from the spec, as the report reads it from sweep.json (which may not be written yet)
    return {"Figure 3": figure3(out, pd.read_parquet(out / "trajectories.parquet"),
                                arena_of(paper.parameters))}  # fmt: skip


def arena_of(parameters: dict[str, Any]) -> tuple[float, float]:
    """The arena's ``(width, height)`` of a sweep's parameters (the first value if swept)."""

    def first(name: str) -> float:
        value = parameters.get(name, 10.0)
        return float(value[0] if isinstance(value, list) else value)

    return first("width"), first("height")


def draw_figure3(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    """Figure 3 from ``out/trajectories.parquet`` (none without it); the paths it drew.

    It reads the folder alone (the arena from the paper sweep's definition), so the report can
    draw it in a second process.
    """
    if not (out / "trajectories.parquet").is_file():
        return []
    definition = json.loads((out / "sweeps" / "paper" / "sweep.json").read_text())
    arena = arena_of(definition.get("definition", {}).get("parameters", {}))
    return figure3(out, pd.read_parquet(out / "trajectories.parquet"), arena)


def robot_paths(rows: pd.DataFrame) -> list[np.ndarray]:
    """The ``(x, y)`` points of each (trial, robot) path in ``rows``, in step order."""
    keys = rows["trial"].to_numpy() * (int(rows["robot"].max()) + 1 if len(rows) else 1)
    keys = keys + rows["robot"].to_numpy()
    order = np.argsort(keys, kind="stable")
    cuts = np.flatnonzero(np.diff(keys[order])) + 1
    return np.split(rows[["x", "y"]].to_numpy()[order], cuts)


class PathLayer(Artist):
    """Many paths in one colour and alpha, drawn as one layer in bounded memory (Figure 3).

    Agg rasterises a path with one cell per pixel its outline crosses, all held until the
    path is filled: one panel's predator paths of Figure 3 (137,000 points) as one path
    took about 230 MB. Here each path is rasterised on its own into the axes' pixels, and
    the paths' coverages are summed and capped at full, as Agg does within one path; the
    result is laid over the axes once with the layer's colour and alpha, so overlaps do not
    pile up into a solid colour. Memory: the axes' pixels and one path's cells.

    Args:
        paths: ``(n, 2)`` arrays of data coordinates, one per path.
        color: Any matplotlib colour.
        alpha: The layer's opacity where a path covers a pixel.
        linewidth: In points.
    """

    def __init__(
        self, paths: list[np.ndarray], color: Any, alpha: float, linewidth: float = 0.5
    ) -> None:
        super().__init__()
        self.paths, self.color, self.layer_alpha, self.linewidth = paths, color, alpha, linewidth
        self.set_zorder(2)  # with the lines, under the markers drawn after it

    def draw(self, renderer: Any) -> None:
        """Rasterise the paths into the axes' pixels and draw the result as an image."""
        from matplotlib.backends.backend_agg import RendererAgg
        from matplotlib.colors import to_rgb
        from matplotlib.path import Path as MplPath
        from matplotlib.transforms import Affine2D

        if not self.get_visible() or not self.paths:
            return
        box = self.axes.bbox
        x0, y0 = math.floor(box.x0), math.floor(box.y0)
        width, height = math.ceil(box.x1) - x0, math.ceil(box.y1) - y0
        canvas = RendererAgg(width, height, renderer.dpi)
        gc = canvas.new_gc()
        gc.set_linewidth(self.linewidth)
        gc.set_foreground("black")
        gc.set_capstyle("projecting")  # a Line2D's defaults
        gc.set_joinstyle("round")
        to_canvas = self.axes.transData + Affine2D().translate(-x0, -y0)
        alpha = np.asarray(canvas.buffer_rgba())[..., 3]
        cover = np.zeros((height, width), np.float32)
        for xy in self.paths:
            canvas.clear()
            canvas.draw_path(gc, MplPath(xy), to_canvas)
            cover += alpha
        cover = np.minimum(cover / 255.0, 1.0)
        image = np.empty((height, width, 4), np.uint8)
        image[..., :3] = np.round(np.array(to_rgb(self.color)) * 255)
        image[..., 3] = np.round(cover * self.layer_alpha * 255)
        out = renderer.new_gc()
        out.set_clip_rectangle(box)
        renderer.draw_image(out, x0, y0, image[::-1])  # its rows from the bottom up
        out.restore()
        gc.restore()


# -- Figures 3-6 ----------------------------------------------------------------------------
def figure3(out: Path, traj: pd.DataFrame, arena: tuple[float, float]) -> list[str]:
    """Trajectories in the first trials (a, b) and a final surrounding state (c)."""
    plt = pyplot()
    algorithms = traj["algorithm"].unique().tolist()
    fig, axes = plt.subplots(1, len(algorithms), figsize=(5.2 * len(algorithms), 5.2))
    axes = np.atleast_1d(axes)
    for ax, algorithm in zip(axes, algorithms, strict=True):
        t = traj[traj["algorithm"] == algorithm]
        for kind, color, alpha in (("predator", "red", 0.35), ("prey", "black", 0.6)):
            ax.add_artist(PathLayer(robot_paths(t[t["kind"] == kind]), color, alpha))
        ends = t[t["step"] == t.groupby("trial")["step"].transform("max")]
        pred, prey = ends[ends["kind"] == "predator"], ends[ends["kind"] == "prey"]
        ax.plot(pred["x"], pred["y"], "*", color="red", markersize=5, label="predator")
        ax.plot(prey["x"], prey["y"], ".", color="black", markersize=7, label="prey")
        n = t["trial"].max()
        ax.set_title(f"{algorithm_label(algorithm)}: first {n} trials")
        ax.set_xlim(0, arena[0])
        ax.set_ylim(0, arena[1])
        ax.set_aspect("equal")
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle("Figure 3: paths in the first trials; markers at the end of each trial")
    paths = [save_figure(fig, out / "figures" / "fig3_trajectories.png")]

    snap = _final_snapshot(traj)
    if snap is not None:
        algorithm, s = snap
        fig, ax = plt.subplots(figsize=(5.2, 5.2))
        pred, prey = s[s["kind"] == "predator"], s[s["kind"] == "prey"]
        for x, y in zip(pred["x"], pred["y"], strict=True):
            ax.add_patch(plt.Circle((x, y), 1.0, fill=False, color="red", alpha=0.12))
        ax.plot(pred["x"], pred["y"], "*", color="red", markersize=10, label="predator")
        ax.plot(prey["x"], prey["y"], "o", color="black", markersize=6, label="prey")
        caught = prey[prey["surrounded"]]
        ax.plot(caught["x"], caught["y"], "o", mfc="none", mec="black", markersize=16,
                label="surrounded")  # fmt: skip
        trial, step = int(s["trial"].iloc[0]), int(s["step"].iloc[0])
        ax.set_title(f"final state, {algorithm_label(algorithm)}, trial {trial}, step {step}")
        ax.set_xlim(0, arena[0])
        ax.set_ylim(0, arena[1])
        ax.set_aspect("equal")
        ax.legend(loc="upper right", fontsize=8)
        paths.append(save_figure(fig, out / "figures" / "fig3c_final_state.png"))
    return paths


def _final_snapshot(traj: pd.DataFrame) -> tuple[str, pd.DataFrame] | None:
    """The last step of the first trial in which every prey ended surrounded (improved first)."""
    for algorithm in ["improved", *sorted(set(traj["algorithm"].unique()) - {"improved"})]:
        t = traj[traj["algorithm"] == algorithm]
        for _, rows in t.groupby("trial"):
            last = rows[rows["step"] == rows["step"].max()]
            prey = last[last["kind"] == "prey"]
            if len(prey) and prey["surrounded"].all():
                return algorithm, last
    return None


def figure4(out: Path, sweep: Sweep, suffix: str) -> str:
    """Searching predators: (a) by step in trial 1, (b) mean per step in each trial."""
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    n_predators = int(sweep.value("n_predators", 20))
    # each run's means, one run read at a time: the numbers a pivot of the whole table gives
    in_first = sweep.step_means(["Searching", "S0"], "TrialStep", trial=1)
    by_trial = sweep.step_means(["Searching", "S0"], "Trial")
    for algorithm in sweep.algorithms():
        rows = by_trial[by_trial["algorithm"] == algorithm]
        color = algorithm_color(algorithm)
        first = in_first[in_first["algorithm"] == algorithm]
        for column, style in (("Searching", "-"), ("S0", ":")):
            m, x = matrix(first, "run_id", "TrialStep", column)
            mean, low, high = mean_band(m, clip=(0, n_predators))
            label = f"{algorithm}: {column}"
            a.plot(x, mean, style, color=color, label=label)
            if column == "Searching":
                a.fill_between(x, low, high, color=color, alpha=0.2)
            m, x = matrix(rows, "run_id", "Trial", column)
            mean, low, high = mean_band(m, clip=(0, n_predators))
            b.plot(x, mean, style, color=color, label=label, marker="o" if len(x) < 15 else None)
            if column == "Searching":
                b.fill_between(x, low, high, color=color, alpha=0.2)
    a.set_xlabel("step within trial 1")
    a.set_ylabel("predators")
    a.set_title("(a) searching predators in the first trial")
    b.set_xlabel("trial")
    b.set_title("(b) mean per step in each trial")
    for ax in (a, b):
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Figure 4 ({sweep.name}): mean over replicates, 95% band")
    return save_figure(fig, out / "figures" / f"fig4_searching{suffix}.png")


def figure5(out: Path, sweep: Sweep) -> str:
    """Predators seeing a prey in sector 1 (4), and the weight its rule converges to.

    The weight is the larger of actions 1 and 8 (4 and 5), drawn with the ceiling that
    epsilon allows.
    """
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4))
    panels = [
        ("Sector1", ("W1_a1", "W1_a8"), 1, "1 or 8"),
        ("Sector4", ("W4_a4", "W4_a5"), 4, "4 or 5"),
    ]
    # each run's means per trial and last row of each trial, once per algorithm
    means = sweep.step_means(["Sector1", "Sector4"], "Trial")
    all_ends = sweep.trial_ends([*panels[0][1], *panels[1][1]])
    by_algorithm = {
        a: (means[means["algorithm"] == a], all_ends[all_ends["algorithm"] == a])
        for a in sweep.algorithms()
    }
    for ax, (count, pair, sector, actions) in zip(axes, panels, strict=True):
        twin = ax.twinx()
        for algorithm, (rows, ends) in by_algorithm.items():
            color = algorithm_color(algorithm)
            m, x = matrix(rows, "run_id", "Trial", count)
            ax.plot(x, np.nanmean(m, axis=0), ":", color=color, label=f"{algorithm}: predators")
            last = ends.assign(converged=ends[list(pair)].max(axis=1))
            m, x = matrix(last, "run_id", "Trial", "converged")
            mean, low, high = mean_band(m, clip=(0.0, 1.0))
            twin.plot(x, mean, "-", color=color, linewidth=2, label=f"{algorithm}: weight")
            twin.fill_between(x, low, high, color=color, alpha=0.15)
        eps = sweep.step_median("Epsilon", "Trial")
        twin.plot(eps.index, 1 - eps + eps / 8, "--", color="grey", label="ceiling 1 - e + e/N")
        ax.set_xlabel("trial")
        ax.set_ylabel(f"predators seeing a prey in sector {sector}")
        twin.set_ylabel(f"weight of action {actions}")
        twin.set_ylim(0, 1.02)
        ax.set_title(f"rule 'a prey in sector {sector} only'")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = twin.get_legend_handles_labels()
        twin.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower right")
    fig.suptitle(
        f"Figure 5 ({sweep.name}): mean over replicates; the weight is the larger of the "
        "two actions at the end of each trial"
    )
    fig.tight_layout()
    return save_figure(fig, out / "figures" / "fig5_weights.png")


def figure6(out: Path, sweep: Sweep, suffix: str) -> list[str]:
    """Execution times per replicate (box + strip) and the learning curve over trials."""
    plt = pyplot()
    rng = np.random.default_rng(0)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    algorithms = sweep.algorithms()
    data = [sweep.per_run.loc[sweep.per_run["algorithm"] == a, "exec_mean"] for a in algorithms]
    ax.boxplot(data, showfliers=False)
    ax.set_xticks(range(1, len(algorithms) + 1), [algorithm_label(a) for a in algorithms])
    for k, (values, algorithm) in enumerate(zip(data, algorithms, strict=True), start=1):
        jitter = rng.uniform(-0.12, 0.12, len(values))
        ax.plot(k + jitter, values, "o", color=algorithm_color(algorithm), alpha=0.6, markersize=4)
    ax.set_ylabel("mean execution time per trial (steps)")
    ax.set_title(f"Figure 6 ({sweep.name}): {len(data[0])} replicates")
    ax.grid(alpha=0.3, axis="y")
    paths = [save_figure(fig, out / "figures" / f"fig6_execution{suffix}.png")]

    n_preys = sweep.value("n_preys", 4)
    progress = ("surrounded", (0, n_preys), "preys surrounded at the end of the trial",
                "(b) capture progress")  # fmt: skip
    paths.append(figure_learning(out, sweep, f"fig6_learning{suffix}.png", progress))
    return paths


def _figure4(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    hull = sweeps.get("paper_hull")
    return [figure4(out, sweeps["paper"], ""), *([figure4(out, hull, "_hull")] if hull else [])]


def _figure5(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    return [figure5(out, sweeps["paper"])]


def _figure6(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    hull = sweeps.get("paper_hull")
    return figure6(out, sweeps["paper"], "") + (figure6(out, hull, "_hull") if hull else [])


def _figure_ablation(sweeps: Mapping[str, Sweep], out: Path) -> list[str]:
    ablation = sweeps.get("ablation")
    return [figure_execution(out, ablation, "fig_ablation.png", "Ablation")] if ablation else []


# -- the claims ----------------------------------------------------------------------------
def _verdict(better: bool, significant: bool) -> str:
    if better and significant:
        return "reproduced"
    if better:
        return "partly"
    return "not reproduced"


def paper_claims(paper: Sweep, hull: Sweep | None) -> pd.DataFrame:
    """The paper's claims next to what this run measured, with a verdict each."""
    rows = []
    for sweep, rule in ((paper, "disc"), (hull, "hull")):
        if sweep is None:
            continue
        pr = sweep.per_run
        imp = pr[pr["algorithm"] == "improved"]
        con = pr[pr["algorithm"] == "conventional"]
        a, b = imp["searching_trial1"].to_numpy(), con["searching_trial1"].to_numpy()
        _, p = mann_whitney(a, b)
        rows.append(
            {
                "claim": "improved lowers the number of searching predators faster (Fig. 4)",
                "surround": rule,
                "measured": f"mean searching predators per step in trial 1: improved "
                f"{np.median(a):.2f}, conventional {np.median(b):.2f} (medians over replicates); "
                f"Mann-Whitney p = {p:.2g}",
                "verdict": _verdict(np.median(a) < np.median(b), p < ALPHA),
            }
        )
        table = execution_table(sweep, BASELINE)
        t = table.set_index("algorithm").loc["improved"]
        rows.append(
            {
                "claim": "improved needs less execution time than conventional (Fig. 6)",
                "surround": rule,
                "measured": f"median of per-replicate mean steps per trial: improved "
                f"{t['median']:.1f}, conventional "
                f"{table.set_index('algorithm').loc['conventional', 'median']:.1f}; ratio "
                f"{t['ratio_to_conventional']:.2f} (95% CI {t['ratio_low']:.2f}-"
                f"{t['ratio_high']:.2f}); p = {t['mwu_p']:.2g}; completion "
                f"{t['completion']:.0%} vs "
                f"{table.set_index('algorithm').loc['conventional', 'completion']:.0%}",
                "verdict": _verdict(t["ratio_high"] < 1.0 or t["ratio_to_conventional"] < 1.0,
                                    t["ratio_high"] < 1.0 and t["mwu_p"] < ALPHA),
            }
        )  # fmt: skip
    rows.append(_weights_claim(paper))
    return pd.DataFrame(rows)


def _weights_claim(sweep: Sweep) -> dict[str, str]:
    """Figure 5: does the weight of action 1 or 8 (4 or 5) of the improved rules converge?"""
    columns = ["step", "Epsilon", "W1_a1", "W1_a8", "W4_a4", "W4_a5"]
    final = sweep.reduce_steps(
        lambda rows: rows.groupby("run_id").tail(1), columns, "final", batched=True
    )
    final = final[final["algorithm"] == "improved"]
    eps = float(final["Epsilon"].median())
    top = 1.0 - eps + eps / 8.0
    w1 = final[["W1_a1", "W1_a8"]].max(axis=1)
    w4 = final[["W4_a4", "W4_a5"]].max(axis=1)
    ok1 = float((w1 >= 0.9 * top).mean())
    ok4 = float((w4 >= 0.9 * top).mean())
    if min(ok1, ok4) >= MOST:
        verdict = "reproduced"
    elif max(ok1, ok4) >= HALF:
        verdict = "partly"
    else:
        verdict = "not reproduced"
    return {
        "claim": "the state-action weights converge, to action 1 or 8 for a prey in sector 1 and "
        "to 4 or 5 for sector 4 (Fig. 5)",
        "surround": "disc",
        "measured": f"final epsilon {eps:.3f}, so a converged weight is {top:.3f}; replicates "
        f"whose rule converged to action 1 or 8: {ok1:.0%}, to action 4 or 5: {ok4:.0%} "
        f"(reproduced needs {MOST:.0%} of replicates for both, partly {HALF:.0%} for one)",
        "verdict": verdict,
    }


def claims(sweeps: Mapping[str, Sweep]) -> pd.DataFrame:
    """The paper's claims next to what this run measured, with a verdict each."""
    table = paper_claims(sweeps["paper"], sweeps.get("paper_hull"))
    beyond = [*scaling_claim(sweeps), *curves.claims_rows(sweeps)]
    return pd.concat([table, pd.DataFrame(beyond)], ignore_index=True)


EXPERIMENT = Experiment(
    name="pursuit",
    title="Reproduction of Song et al. (2014)",
    model="models.pursuit:PursuitModel",
    sweeps={
        "paper": "paper.toml",
        "paper_hull": "paper-hull.toml",
        "ablation": "ablation.toml",
        "scaling": "scaling.toml",
        **curves.SWEEPS,
    },
    optional={
        "paper_hull": "run under the convex-hull surround rule",
        "ablation": "ablation",
        "scaling": "team-size experiment",
        "curve_causes": "learning-curve section (the suspects: learning, epsilon's decay)",
        "guide_limit": "learning-curve section (K's pick rule: guide_limit)",
    },
    all_cost="about six times longer",
    quick=Quick(replicates=3, n_trials=4, max_trial_steps=120),
    trial_end="every prey is surrounded",
    baseline=BASELINE,
    curves=("Searching",),
    trial_means=("surrounded",),
    tables=(
        Table(
            "execution",
            ("paper", "paper_hull"),
            "execution summaries",
            "Execution time per replicate:",
        ),
        Table("ablation", ("ablation",), "ablation"),
    ),
    claims=claims,
    claims_title="The paper's claims",
    figures=(
        Figure(
            "Figure 3",
            "Figure 3. Positions of every robot after every step of the first trials "
            "(predators red asterisks, preys black dots), one seed per algorithm, and a final "
            "surrounding state.",
            draw_figure3,
            alone=True,
        ),
        Figure(
            "Figure 4",
            "Figure 4. Searching predators (no prey sensed and no target in K; dotted: no prey "
            "sensed, S0). (a) By step within the first trial, mean over the replicates still "
            "in their first trial. (b) Mean per step in each trial.",
            _figure4,
        ),
        Figure(
            "Figure 5",
            "Figure 5. Predators that sense a prey in sector 1 (resp. 4), and the weight of "
            "the action the rule for a prey in that sector only converges to: the larger of "
            "actions 1 and 8 (resp. 4 and 5), at the end of each trial. Epsilon-greedy weights "
            "cannot exceed the dashed ceiling.",
            _figure5,
        ),
        Figure(
            "Figure 6",
            "Figure 6. Mean execution time per trial of each replicate (box and strip), the "
            "learning curve over trials, and the preys surrounded at the end of each trial.",
            _figure6,
            table="execution",
        ),
        Figure(
            "Ablation",
            "Ablation. Each step adds one component, from independent learners to the full "
            "sequential method.",
            _figure_ablation,
            table="ablation",
        ),
        Figure(
            "Team size",
            "Team size, the abstract's motivation (a small version: up to 40 predators and "
            "trials of at most 1,000 steps; `seqq reproduce --experiment scaling` runs 5 to "
            "160 predators with trials long enough to finish, and guide_limit 8). Top: 5 to "
            "40 predators (preys 1:5) at the paper's density, "
            "in an arena of side 10 sqrt(n / 20); bottom: the paper's 20 predators at other "
            "densities. The Kaplan-Meier median execution time of each cell's trials (a "
            "trial cut off at the limit counts as longer, not as the limit; a triangle where "
            "fewer than half completed, so the median is beyond the limit), the share of "
            "trials completed, and each algorithm's ratio of medians to conventional with "
            "its bootstrap 95% interval over runs (a downward triangle: only a bound, as "
            "conventional's median is beyond the limit). Numbers in `tables/scaling.csv`; "
            "the verdict, and the sizes it cannot speak for, in the claims table.",
            figure_scaling,
        ),
        Figure(
            "Learning curve",
            "Why improved gets slower over trials. Mean execution time per block of 5 trials "
            "(95% band over the replicates, log scale) of improved with the paper's settings, "
            "with each suspect turned off on its own (no learning: alpha 0; epsilon held at "
            "0.5), with guide_limit (at most N predators track or head for one target of K, "
            "not in the paper), and of conventional, on the seeds of the paper's sweeps "
            "(numbers in `tables/learning_curve.csv`; the verdicts in the claims table; "
            "models/pursuit/Readme.md reads them).",
            curves.draw_curves,
            numbers=curves.curve_table,
        ),
    ),
    recording=Recording(
        "trajectories and Figure 3",
        _record,
        files=("`trajectories.parquet`: positions behind Figure 3.",),
    ),
)
