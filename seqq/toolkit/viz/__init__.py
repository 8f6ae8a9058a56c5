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

The package itself names what an app's ``app.py`` uses (the list below, as the two models'
apps use it); every other piece is imported from its module (``seqq.toolkit.viz.svg``, ...).
Those names still import from the package for one release, with a ``DeprecationWarning``.
"""

from seqq.lazy import moved_names
from seqq.toolkit.viz.charts import Chart
from seqq.toolkit.viz.compare import Comparison
from seqq.toolkit.viz.page import model_page
from seqq.toolkit.viz.session import AppModel
from seqq.toolkit.viz.trails import located, position
from seqq.toolkit.viz.world import (
    Layer,
    Mark,
    Portrayal,
    agent_mark,
    box,
    cells,
    circles,
    ring_mark,
    rings,
    sensing_mark,
    swatch,
)

__all__ = [
    "AppModel",
    "Chart",
    "Comparison",
    "Layer",
    "Mark",
    "Portrayal",
    "agent_mark",
    "box",
    "cells",
    "circles",
    "located",
    "model_page",
    "position",
    "ring_mark",
    "rings",
    "sensing_mark",
    "swatch",
]

#: The names the package exported before, now only in their modules.
_MOVED = {
    "Follower": "seqq.toolkit.viz.live.Follower",
    "Frame": "seqq.toolkit.viz.svg.Frame",
    "NumberInput": "seqq.toolkit.viz.controls.NumberInput",
    "Pages": "seqq.toolkit.viz.session.Pages",
    "Pair": "seqq.toolkit.viz.compare.Pair",
    "ParameterInputs": "seqq.toolkit.viz.controls.ParameterInputs",
    "RULES_CHART": "seqq.toolkit.viz.inspector.RULES_CHART",
    "RulesTable": "seqq.toolkit.viz.inspector.RulesTable",
    "Series": "seqq.toolkit.viz.svg.Series",
    "SettingsTable": "seqq.toolkit.viz.inspector.SettingsTable",
    "SharingWeights": "seqq.toolkit.viz.inspector.SharingWeights",
    "Trails": "seqq.toolkit.viz.trails.Trails",
    "TrialsChart": "seqq.toolkit.viz.charts.TrialsChart",
    "WarmStart": "seqq.toolkit.viz.controls.WarmStart",
    "WorldCanvas": "seqq.toolkit.viz.world.WorldCanvas",
    "chart_svg": "seqq.toolkit.viz.svg.chart_svg",
    "check_inputs": "seqq.toolkit.viz.controls.check_inputs",
    "collected": "seqq.toolkit.viz.charts.collected",
    "decode": "seqq.toolkit.viz.world.decode",
    "default_title": "seqq.toolkit.viz.world.default_title",
    "expertise_svg": "seqq.toolkit.viz.inspector.expertise_svg",
    "inspector_components": "seqq.toolkit.viz.inspector.inspector_components",
    "knowledge_bytes": "seqq.toolkit.viz.inspector.knowledge_bytes",
    "known_targets": "seqq.toolkit.viz.world.known_targets",
    "legend_svg": "seqq.toolkit.viz.world.legend_svg",
    "live_html": "seqq.toolkit.viz.live.live_html",
    "make_chart_component": "seqq.toolkit.viz.charts.make_chart_component",
    "make_knowledge_component": "seqq.toolkit.viz.inspector.make_knowledge_component",
    "make_page": "seqq.toolkit.viz.session.make_page",
    "make_world_component": "seqq.toolkit.viz.world.make_world_component",
    "mark_svg": "seqq.toolkit.viz.world.mark_svg",
    "marker_path": "seqq.toolkit.viz.svg.marker_path",
    "reading": "seqq.toolkit.viz.session.reading",
    "rule_weights": "seqq.toolkit.viz.inspector.rule_weights",
    "rules_frame": "seqq.toolkit.viz.inspector.rules_frame",
    "settings_frame": "seqq.toolkit.viz.inspector.settings_frame",
    "settle": "seqq.toolkit.viz.live.settle",
    "shares_picture": "seqq.toolkit.viz.inspector.shares_picture",
    "sharing_svg": "seqq.toolkit.viz.inspector.sharing_svg",
    "target_number": "seqq.toolkit.viz.inspector.target_number",
    "targets_frame": "seqq.toolkit.viz.inspector.targets_frame",
    "thin": "seqq.toolkit.viz.svg.thin",
    "trials_svg": "seqq.toolkit.viz.charts.trials_svg",
    "upload": "seqq.toolkit.viz.controls.upload",
    "use_live": "seqq.toolkit.viz.live.use_live",
    "warm_start": "seqq.toolkit.viz.controls.warm_start",
    "world_frame": "seqq.toolkit.viz.world.world_frame",
    "world_limits": "seqq.toolkit.viz.world.world_limits",
}
__getattr__ = moved_names(__name__, _MOVED)
