"""Letting a finished Mesa model go: workarounds for two references Mesa keeps.

- Mesa 3.3's ``mesa.Agent`` numbers agents per model with a class-level ``defaultdict`` keyed by
  the model (``Agent._ids``), so every model that ever made an agent stays alive for the life of
  the process, with its agents, its DataCollector and its arrays (mesa#3179, fixed in mesa#3180
  for Mesa 3.4).
- On every Mesa version, ``Cell.get_neighborhood`` is a class-wide ``functools.cache`` keyed by
  the cell, so every grid model's cells (and through them its grid and agents) stay alive.

A sweep's worker runs thousands of models and a PettingZoo environment builds one per episode:
:func:`release_model` drops both references once a model is done, and is harmless where Mesa
has neither. The private names are in :mod:`seqq.mesa_compat`.

This module does not import Mesa: a process that never imported it has nothing to release.
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["release_model"]


def release_model(model: Any) -> None:
    """Forget ``model`` in Mesa's agent id counters and its cell caches, so that it can go.

    Call it when nothing will make agents for ``model`` again: a new agent of it would number
    from 1 again. The cell caches are class-wide, so other live grid models lose their cached
    neighbourhoods too; Mesa rebuilds them on demand.
    """
    if "mesa" not in sys.modules:
        return
    from seqq.mesa_compat import clear_cell_caches, forget_agent_ids

    forget_agent_ids(model)
    clear_cell_caches()
