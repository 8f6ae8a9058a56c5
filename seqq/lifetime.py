"""Letting a finished Mesa model go: a workaround for Mesa 3.3's agent id counters.

Mesa 3.3's ``mesa.Agent`` numbers agents per model with a class-level ``defaultdict`` keyed by
the model (``Agent._ids``), so every model that ever made an agent stays alive for the life of
the process, with its agents, its DataCollector and its arrays (mesa#3179, fixed in mesa#3180
for a later Mesa). A sweep's worker runs thousands of models and a PettingZoo environment
builds one per episode: :func:`release_model` drops that reference once a model is done, and
is harmless where Mesa has no such counter.

This module does not import Mesa.
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["release_model"]


def release_model(model: Any) -> None:
    """Forget ``model`` in Mesa's agent id counters, so that it can be garbage-collected.

    Call it when nothing will make agents for ``model`` again: a new agent of it would number
    from 1 again.
    """
    agent_module = sys.modules.get("mesa.agent")
    counters = getattr(getattr(agent_module, "Agent", None), "_ids", None)
    if isinstance(counters, dict):
        counters.pop(model, None)
