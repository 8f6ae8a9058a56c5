"""The knowledge inspector: the rules of R, the targets of K, expertise, sharing, settings."""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import base64
import io
import math
from collections.abc import Callable
from typing import Any

import matplotlib.image
import numpy as np
import pandas as pd
import solara
from matplotlib.ticker import MaxNLocator
from mesa.visualization.utils import update_counter

from seqq import knowledge_file
from seqq.sensing import key_to_bits
from seqq.sharing import wss_weights
from seqq.toolkit.viz.charts import Chart, make_chart_component
from seqq.toolkit.viz.live import live_html
from seqq.toolkit.viz.session import note, reading, scrolling
from seqq.toolkit.viz.svg import (
    FONT,
    Series,
    chart_svg,
    svg,
)

__all__ = [
    "CELLS_MAX",
    "FIGURE_SECONDS",
    "RULES_CHART",
    "RulesTable",
    "SettingsTable",
    "SharingWeights",
    "expertise_svg",
    "inspector_components",
    "knowledge_bytes",
    "make_knowledge_component",
    "rule_weights",
    "rules_frame",
    "settings_frame",
    "shares_picture",
    "sharing_svg",
    "target_number",
    "targets_frame",
]


def rule_weights(model: Any, key: int) -> list[float]:
    """The weight vector (eq. 3) the team acts on in state ``key``: the model's own."""
    return list(model.rule_weights(key))


def rules_frame(model: Any) -> pd.DataFrame:
    """The rules repository R as a table: state bits, weight vector W (eq. 3), best action, uses.

    The most likely action is numbered from 1 as in the paper; actions tied for it are all
    listed (``"2 5"``), and "any" means all weights are equal (``R_0``, or a rule not yet
    learned). The largest Q value keeps 3 significant digits, so a small one does not show as 0.
    """
    rules = model.knowledge.rules
    rows = []
    n = min(len(rules.keys), len(rules.q), len(rules.uses))  # a rule may be being appended
    for r, key in enumerate(rules.keys[:n]):
        w = np.asarray(rule_weights(model, key))
        tied = np.flatnonzero(w >= w.max() - 1e-12) + 1
        best = "any" if tied.size == w.size else " ".join(map(str, tied.tolist()))
        rows.append(
            {
                "rule": f"R{r}",
                "state S": "".join(str(int(b)) for b in key_to_bits(key, rules.n_sectors)),
                "weights W": " ".join(f"{v:.2f}" for v in w),
                "best action": best,
                "max Q": float(f"{max(rules.q[r]):.3g}"),
                "uses": rules.uses[r],
            }
        )
    return pd.DataFrame(
        rows, columns=["rule", "state S", "weights W", "best action", "max Q", "uses"]
    )


def target_number(model: Any, key: int) -> int:
    """A target of K is numbered from 1: its key plus 1."""
    return key + 1


def targets_frame(model: Any, number: Callable[[Any, int], Any] = target_number) -> pd.DataFrame:
    """The knowledge base K (eq. 1): each target's last seen position, moving flag and step.

    ``number(model, key)`` names the target of K's key ``key`` (default: ``key + 1``).
    """
    rows = [
        {
            "target": number(model, t["key"]),
            "x": round(t["x"], 3),
            "y": round(t["y"], 3),
            "moving m": t["moving"],
            "seen at step": t["seen_at"],
        }
        for t in model.knowledge.targets.records()
    ]
    return pd.DataFrame(rows, columns=["target", "x", "y", "moving m", "seen at step"])


def expertise_svg(model: Any) -> str | None:
    """Each robot's expertise (eq. 12) in this trial and the team weights (None: no own tables)."""
    learner = model.learner
    if learner.settings.table not in ("private", "team"):
        return None
    robots = np.arange(1, learner.n + 1)
    xlim = (0.5, learner.n + 0.5)
    e = np.asarray(learner.expertise(model.trial), dtype=float)
    note = "" if learner.settings.table == "team" else " (unused: private tables)"
    expertise = chart_svg(
        [Series("expertise", robots, e, np.where(e >= 0, "#2ca02c", "#d62728"), bars=True)],
        title=f"Expertise (eq. 12, {learner.settings.expertise}) in trial {model.trial}",
        ylabel="expertise",
        xlim=xlim,
        size=(540, 140),
        legend=False,
    )
    omega = np.asarray(learner.omega, dtype=float)
    weights = chart_svg(
        [Series("team weight", robots, omega, "#1f77b4", bars=True)],
        title="Weights of the robots' tables in R" + note,
        xlabel="robot",
        ylabel="weight ω",
        xlim=xlim,
        size=(540, 150),
        legend=False,
    )
    return expertise + weights


#: At most this many seconds between two redraws of the expertise and the sharing weights
#: while the model plays: at 2,000 robots the two are about 460 kB of SVG and 60 to 100 ms to
#: make, after every step (docs/app.md).
FIGURE_SECONDS = 0.5
#: Up to this many robots the heat map has a rectangle per cell, with its value as a tooltip
#: (400 cells at the paper's size); above, it is one picture of at most a pixel per cell: at
#: 2,000 robots a rectangle per cell was 4 million of them, about 830 MB of SVG.
CELLS_MAX = 40
BLUE = np.array([0x1F, 0x77, 0xB4], dtype=float)


def shares_picture(w: np.ndarray, pixels: int) -> np.ndarray:
    """The heat map of ``w`` as RGB, at most ``pixels`` a side: each pixel a block's mean.

    A pixel's shade is the square root of the mean weight of the cells it covers, drawn over
    white as the rectangles are (``#1f77b4`` at that opacity).
    """
    n = len(w)
    if n > pixels:
        edges = np.linspace(0, n, pixels + 1).round().astype(int)
        sums = np.add.reduceat(np.add.reduceat(w, edges[:-1], axis=0), edges[:-1], axis=1)
        sizes = np.diff(edges)
        w = sums / np.outer(sizes, sizes)
    alpha = np.sqrt(np.clip(w, 0.0, 1.0))[..., None]
    return np.round(255.0 * (1 - alpha) + BLUE * alpha).astype(np.uint8)


def _shares_image(w: np.ndarray, left: float, top: float, side: float) -> str:
    """The heat map as a PNG inside the SVG, its pixels kept square and sharp."""
    picture = shares_picture(w, int(side))
    buffer = io.BytesIO()
    matplotlib.image.imsave(buffer, picture, format="png")
    data = base64.b64encode(buffer.getvalue()).decode()
    return (
        f'<image class="shares" data-n="{len(w)}" data-pixels="{len(picture)}" '
        f'x="{left:.1f}" y="{top:.1f}" width="{side:.1f}" height="{side:.1f}" '
        f'preserveAspectRatio="none" style="image-rendering: pixelated" '
        f'href="data:image/png;base64,{data}"><title>{len(w)} robots: each pixel is the mean '
        f"weight of the cells it covers</title></image>"
    )


def sharing_svg(model: Any) -> str | None:
    """Eq. (13)'s sharing weights ``W`` as a heat map (None: the algorithm does not share).

    Row ``i``, column ``j``: the share of robot ``j``'s table that robot ``i`` takes at a
    sharing step with this trial's expertise; every row sums to 1. The shade is the square
    root of the weight, so that the small shares beside the diagonal still show. Above
    :data:`CELLS_MAX` robots the cells are one picture (:func:`shares_picture`).
    """
    learner = model.learner
    if not learner.settings.wss or learner.n == 0:
        return None
    e = np.asarray(learner.expertise(model.trial), dtype=float)
    w = wss_weights(e, learner.settings.impressibility)
    n = len(e)
    width, height = 540.0, 300.0
    top, left = 26.0, 70.0
    side = height - top - 40.0
    cell = side / n
    body = [
        f'<text x="{width / 2:.1f}" y="15" text-anchor="middle" {FONT}>Sharing weights W '
        f"(eq. 13), impressibility {learner.settings.impressibility:g}, trial "
        f"{model.trial}</text>"
    ]
    if n <= CELLS_MAX:
        for i, row in enumerate(w.tolist()):
            for j, share in enumerate(row):
                body.append(
                    f'<rect class="share" data-i="{i + 1}" data-j="{j + 1}" data-w="{share!r}" '
                    f'x="{left + j * cell:.2f}" y="{top + i * cell:.2f}" width="{cell:.2f}" '
                    f'height="{cell:.2f}" fill="#1f77b4" '
                    f'fill-opacity="{math.sqrt(share):.3f}"><title>robot {i + 1} takes '
                    f"{share:.3f} of robot {j + 1}'s table</title></rect>"
                )
    else:
        body.append(_shares_image(w, left, top, side))
    body.append(
        f'<rect x="{left:.1f}" y="{top:.1f}" width="{side:.1f}" height="{side:.1f}" '
        'fill="none" stroke="black" stroke-width="0.8"/>'
    )
    for k in MaxNLocator(nbins=5, integer=True).tick_values(1, n):
        if 1 <= k <= n:
            c = (k - 0.5) * cell
            body.append(
                f'<text x="{left + c:.1f}" y="{top + side + 13:.1f}" text-anchor="middle" '
                f'{FONT}>{k:.0f}</text><text x="{left - 5:.1f}" y="{top + c + 4:.1f}" '
                f'text-anchor="end" {FONT}>{k:.0f}</text>'
            )
    body.append(
        f'<text x="{left + side / 2:.1f}" y="{top + side + 30:.1f}" text-anchor="middle" '
        f"{FONT}>robot j (whose table)</text>"
    )
    cy = top + side / 2
    body.append(
        f'<text x="{left - 32:.1f}" y="{cy:.1f}" text-anchor="middle" '
        f'transform="rotate(-90 {left - 32:.1f} {cy:.1f})" {FONT}>robot i (who learns)</text>'
    )
    key = left + side + 30
    body.append(
        f'<text x="{key:.1f}" y="{top + 12:.1f}" {FONT}>shade: the weight</text>'
        + "".join(
            f'<rect x="{key:.1f}" y="{top + 22 + 20 * k:.1f}" width="14" height="14" '
            f'fill="#1f77b4" fill-opacity="{math.sqrt(v):.3f}" stroke="#ccc"/>'
            f'<text x="{key + 20:.1f}" y="{top + 33 + 20 * k:.1f}" {FONT}>{v:g}</text>'
            for k, v in enumerate((1.0, 0.5, 0.1, 0.01))
        )
    )
    return svg(width, height, body, "Sharing weights W (eq. 13)")


def knowledge_bytes(model: Any) -> bytes:
    """The model's knowledge as a knowledge file (docs/knowledge-format.md), for download.

    Load it with ``SharedKnowledge.load`` or pass its path as the model's ``knowledge=``.
    """
    with reading(model):
        return knowledge_file.encode(knowledge_file.document(model.knowledge)).encode()


def _shown(value: Any) -> str:
    """A setting as text; loaded knowledge by the file it came from."""
    saved = getattr(value, "saved", None)
    return f"knowledge from {saved.source}" if saved is not None else str(value)


def settings_frame(model: Any) -> pd.DataFrame:
    """Every parameter of ``model``: the value in effect, the default and what it means."""
    rows = [
        {
            "parameter": name,
            "value": _shown(model.params[name]),
            "default": str(param.default),
            "meaning": param.help,
        }
        for name, param in type(model).PARAMETERS.items()
    ]
    return pd.DataFrame(rows, columns=["parameter", "value", "default", "meaning"])


@solara.component
def RulesTable(model: Any) -> None:
    """The shared rules repository R, refreshed after every step."""
    update_counter.get()
    with reading(model):
        frame = rules_frame(model)
    rules, learner = model.knowledge.rules, model.learner
    with scrolling():
        note(
            f"<b>Rules repository R</b>: {len(frame)} of at most {rules.max_rules} rules "
            f"(eq. 6). Weights are eq. (3) at ε = {model.epsilon:.3f}"
            + (
                ", averaged over the robots' private tables."
                if learner.settings.table == "private"
                else "."
            )
        )
        solara.DataFrame(frame, items_per_page=10)


def make_knowledge_component(number: Callable[[Any, int], Any] = target_number) -> Callable:
    """A component: the knowledge base K, the download of the knowledge, the expertise.

    ``number(model, key)`` names the target of K's key ``key``; below the download, each
    robot's expertise (eq. 12) and team weight, for algorithms with the robots' own tables.
    The table of K follows Mesa's redraw; the expertise follows the model by itself, at most
    every :data:`FIGURE_SECONDS` (:func:`~seqq.toolkit.viz.live.use_live`).
    """

    @solara.component
    def KnowledgeAndExpertise(model: Any) -> None:
        update_counter.get()
        with reading(model):
            frame = targets_frame(model, number)
        algorithm = model.params["algorithm"]

        def make() -> str:
            with reading(model):
                chart = expertise_svg(model)
            if chart is None:
                return _line(f"<code>{algorithm}</code> learns one shared table: no per-robot "
                             "expertise.")  # fmt: skip
            return chart

        with scrolling():
            uses_k = model.learner.settings.knowledge_base
            note(
                f"<b>Knowledge base K</b> (eq. 1): {len(frame)} target(s)"
                + ("" if uses_k else f"; <code>{algorithm}</code> does not use K")
            )
            solara.DataFrame(frame, items_per_page=8)
            solara.FileDownload(
                lambda: knowledge_bytes(model),
                filename=f"knowledge-{algorithm}-trial{model.trial}.json",
                label="Download the knowledge (JSON)",
            )
            live_html(model, make, period=FIGURE_SECONDS)

    return KnowledgeAndExpertise


def _line(text: str) -> str:
    """A line of HTML text, as :func:`~seqq.toolkit.viz.session.note` puts it on the page."""
    return f'<div style="margin: 4px 0">{text}</div>'


@solara.component
def SettingsTable(model: Any) -> None:
    """The parameters of the running model (the sidebar's inputs take effect on Reset)."""
    frame = solara.use_memo(lambda: settings_frame(model), [model])
    with scrolling():
        note("<b>Settings of the running model</b> (sidebar changes apply on Reset)")
        solara.DataFrame(frame, items_per_page=10)


@solara.component
def SharingWeights(model: Any) -> None:
    """Eq. (13)'s sharing weights between the robots, for the algorithms that share.

    Redrawn by a follower, at most every :data:`FIGURE_SECONDS`.
    """

    def make() -> str:
        with reading(model):
            chart = sharing_svg(model)
        if chart is None:
            return _line(
                f"<b>Sharing weights W</b> (eq. 13): <code>{model.params['algorithm']}</code> "
                "does not share tables between robots (no WSS)."
            )
        return chart

    with scrolling():
        live_html(model, make, period=FIGURE_SECONDS)


#: The number of rules in R against steps.
RULES_CHART = Chart(
    "Rules in the shared repository R", {"Rules": "#1f77b4"}, "rules", legend=False
)


def inspector_components(number: Callable[[Any, int], Any] = target_number) -> list[Callable]:
    """The knowledge inspector's components.

    The rules of R, K (its targets named by ``number``) with the download and the expertise,
    the number of rules against steps, the settings and the sharing weights.
    """
    return [
        RulesTable,
        make_knowledge_component(number),
        make_chart_component(RULES_CHART),
        SettingsTable,
        SharingWeights,
    ]
