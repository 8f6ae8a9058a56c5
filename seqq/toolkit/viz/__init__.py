"""The pieces of a model's Solara app: the world, the live charts, the knowledge inspector.

A model's ``app.py`` says how its agents look (a :class:`Portrayal`), which reporters it
plots (a :class:`Chart`) and which parameters it offers (:func:`seqq.toolkit.model_params`),
and makes its page with :func:`model_page`:

- :func:`make_world_component` (:mod:`~seqq.toolkit.viz.world`): the world drawn by the
  browser on a canvas from compact data (a continuous space or a Mesa grid), every agent
  drawn as the portrayal's ``AgentPortrayalStyle`` says, the targets of K as dashed squares,
  the trails (:mod:`~seqq.toolkit.viz.trails`), a legend, and the portrayal's switches;
- :func:`make_chart_component` (:mod:`~seqq.toolkit.viz.charts`): model reporters against
  steps; :func:`TrialsChart`: the execution time of every finished trial (the ``trials``
  table), both SVG text (:mod:`~seqq.toolkit.viz.svg`);
- :func:`inspector_components` (:mod:`~seqq.toolkit.viz.inspector`): the rules of R with their
  action weights (eq. 3) and their number, the targets of K with the download of the team's
  knowledge, each robot's expertise (eq. 12) and team weight, the sharing weights (eq. 13),
  the settings;
- :class:`Comparison` (:mod:`~seqq.toolkit.viz.compare`): two algorithms on one seed, stepped
  together;
- the sidebar's inputs (:mod:`~seqq.toolkit.viz.controls`): every number with its value shown
  and typed, checked as the model checks it, and the warm start from a knowledge file;
- :func:`use_live` (:mod:`~seqq.toolkit.viz.live`): the world and the charts follow the
  model's steps from a thread of their own, without re-rendering the page (:func:`settle`
  waits until they show the newest step);
- :class:`AppModel` and :func:`make_page` (:mod:`~seqq.toolkit.viz.session`): named pages
  around Mesa's own controller, a model per browser session, stepped under a lock so that
  Mesa's "Use Threads" can draw while it steps.

They read what every seqq model has: ``model.knowledge``, ``model.learner``,
``model.datacollector``, ``model.trials_frame()``, ``model.params`` and the class's
``PARAMETERS``, with ``trial``, ``trial_step``, ``trials_done``, ``n_trials``,
``max_trial_steps`` and ``epsilon``. Why a canvas and SVG text rather than matplotlib or
Vega-Lite: docs/app.md.
"""

from seqq.toolkit.viz.charts import Chart, TrialsChart, collected, make_chart_component, trials_svg
from seqq.toolkit.viz.compare import Comparison, Pair
from seqq.toolkit.viz.controls import (
    NumberInput,
    ParameterInputs,
    WarmStart,
    check_inputs,
    upload,
    warm_start,
)
from seqq.toolkit.viz.inspector import (
    RULES_CHART,
    RulesTable,
    SettingsTable,
    SharingWeights,
    expertise_svg,
    inspector_components,
    knowledge_bytes,
    make_knowledge_component,
    rule_weights,
    rules_frame,
    settings_frame,
    shares_picture,
    sharing_svg,
    target_number,
    targets_frame,
)
from seqq.toolkit.viz.live import Follower, live_html, settle, use_live
from seqq.toolkit.viz.page import model_page
from seqq.toolkit.viz.session import AppModel, Pages, make_page, reading
from seqq.toolkit.viz.svg import Frame, Series, chart_svg, marker_path, thin
from seqq.toolkit.viz.trails import Trails, located, position
from seqq.toolkit.viz.world import (
    Layer,
    Mark,
    Portrayal,
    WorldCanvas,
    agent_mark,
    box,
    cells,
    circles,
    decode,
    default_title,
    known_targets,
    legend_svg,
    make_world_component,
    mark_svg,
    ring_mark,
    rings,
    sensing_mark,
    swatch,
    world_frame,
    world_limits,
)

__all__ = [
    "RULES_CHART",
    "AppModel",
    "Chart",
    "Comparison",
    "Follower",
    "Frame",
    "Layer",
    "Mark",
    "NumberInput",
    "Pages",
    "Pair",
    "ParameterInputs",
    "Portrayal",
    "RulesTable",
    "Series",
    "SettingsTable",
    "SharingWeights",
    "Trails",
    "TrialsChart",
    "WarmStart",
    "WorldCanvas",
    "agent_mark",
    "box",
    "cells",
    "chart_svg",
    "check_inputs",
    "circles",
    "collected",
    "decode",
    "default_title",
    "expertise_svg",
    "inspector_components",
    "knowledge_bytes",
    "known_targets",
    "legend_svg",
    "live_html",
    "located",
    "make_chart_component",
    "make_knowledge_component",
    "make_page",
    "make_world_component",
    "mark_svg",
    "marker_path",
    "model_page",
    "position",
    "reading",
    "ring_mark",
    "rings",
    "rule_weights",
    "rules_frame",
    "sensing_mark",
    "settings_frame",
    "settle",
    "shares_picture",
    "sharing_svg",
    "swatch",
    "target_number",
    "targets_frame",
    "thin",
    "trials_svg",
    "upload",
    "use_live",
    "warm_start",
    "world_frame",
    "world_limits",
]
