"""Saving, loading and reusing what a team has learned: one JSON file, written atomically.

A knowledge file holds the behaviours database of :mod:`seqq.knowledge` (the rules repository R
and the knowledge base K), each robot's own table and expertise from :mod:`seqq.learners`, the
parameters they were learned under and, when saved at a trial boundary, the run's state (trial
counters, robots, random generator, trials table) so that a run can resume exactly. The schema
is in docs/knowledge-format.md.

The file format itself (writing, reading, checking, and the records :class:`SavedKnowledge`,
:class:`RunState`, :class:`KnowledgeFileError`) is :mod:`seqq.knowledge_file`, below
:mod:`seqq.knowledge`, so that ``SharedKnowledge.save`` and ``SharedKnowledge.load`` can use
it (its names imported from here still work for one release, with a ``DeprecationWarning``).
This module uses loaded knowledge:

- :func:`load` and :func:`from_document` read a file or a parsed document into a
  :class:`~seqq.knowledge.SharedKnowledge`; :func:`snapshot` copies a live one as if saved
  and loaded.
- :func:`read_knowledge` is a model's warm start; :func:`require_same` checks the saved
  parameters against the model's.
- :func:`transfer` copies loaded knowledge into a new team's objects, with the team-size rule of
  :func:`assign_robots`.

Mesa is not needed here: a model supplies its run state as a
:class:`~seqq.knowledge_file.RunState`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from seqq import knowledge_file
from seqq.fpmath import ordered_sum
from seqq.knowledge import SharedKnowledge, Target
from seqq.lazy import moved_names

if TYPE_CHECKING:
    from seqq.learners import TeamLearner

__all__ = [
    "assign_robots",
    "from_document",
    "load",
    "model_classes",
    "read_knowledge",
    "require_same",
    "snapshot",
    "transfer",
]

#: The names of the file format that this module re-exported, now only at their homes.
_FORMAT_NAMES = (
    "FORMAT", "FORMAT_VERSION", "KnowledgeFileError", "RobotRecord", "RunState",
    "SavedKnowledge", "document", "encode", "save",
)  # fmt: skip
_MOVED = {name: f"seqq.knowledge_file.{name}" for name in _FORMAT_NAMES}
_MOVED["atomic_write"] = "seqq.atomic.atomic_write"
__getattr__ = moved_names(__name__, _MOVED)


def load(path: str | os.PathLike[str]) -> SharedKnowledge:
    """Read and validate a knowledge file: :meth:`SharedKnowledge.load`.

    Raises:
        KnowledgeFileError: When the file is missing, unreadable, truncated, corrupted, of
            another version or not a knowledge file; nothing is built in that case.
    """
    return SharedKnowledge.load(path)


def from_document(doc: Any, source: str) -> SharedKnowledge:
    """Validate a parsed document completely, then build the :class:`SharedKnowledge`.

    Raises:
        KnowledgeFileError: For the first problem found, naming ``source`` and the field.
    """
    return SharedKnowledge.from_contents(knowledge_file.check(doc, source))


# -- using loaded knowledge ----------------------------------------------------------------
def snapshot(knowledge: SharedKnowledge) -> SharedKnowledge:
    """A detached, validated copy of ``knowledge`` (live or loaded), as if saved and loaded."""
    if knowledge.saved is not None and knowledge.learner is None:
        source = knowledge.saved.source
    else:
        source = "the given SharedKnowledge"
    doc = json.loads(knowledge_file.encode(knowledge_file.document(knowledge)))
    return from_document(doc, source)


def assign_robots(expertise: Sequence[float], n: int) -> list[int]:
    """The team-size rule: which saved robot each of ``n`` new robots takes over.

    With as many robots as were saved, robot i takes over robot i. With fewer, the ``n`` most
    expert saved robots are kept (ties: the lower index), in their saved order. With more, the
    first ones take over the saved robots in order, and each new robot gets a copy of a saved
    robot, cycling through them from the most expert down.

    Args:
        expertise: The saved robots' expertise values.
        n: The new team size.

    Returns:
        ``n`` indices into the saved robots (empty when none were saved).
    """
    m = len(expertise)
    if m == 0:
        return []
    by_expertise = sorted(range(m), key=lambda i: (-expertise[i], i))
    if n <= m:
        return sorted(by_expertise[:n])
    return [*range(m), *(by_expertise[k % m] for k in range(n - m))]


def transfer(
    source: SharedKnowledge, knowledge: SharedKnowledge, learner: TeamLearner | None
) -> None:
    """Copy loaded knowledge into a new team's (empty) ``knowledge`` and ``learner``.

    The shared rules (keys, Q-values, uses) and the targets always transfer. Each robot's table
    and expertise accumulators transfer by :func:`assign_robots`; when the team size differs,
    the kept robots' ``omega`` are normalised to sum 1.

    Args:
        source: Loaded knowledge (``source.saved`` is set; see :func:`snapshot`).
        knowledge: The new team's knowledge, as built (only ``R_0``, no targets).
        learner: The new team's learner, or None.
    """
    rules, new = source.rules, knowledge.rules
    new.keys = list(rules.keys)
    new.index = dict(rules.index)
    new.q = [list(row) for row in rules.q]
    new.uses = list(rules.uses)
    knowledge.targets.targets = {p: Target(**vars(t)) for p, t in source.targets.targets.items()}
    if learner is None or source.saved is None or not source.saved.robots:
        return
    robots = source.saved.robots
    chosen = assign_robots([r.expertise for r in robots], learner.n)
    for i, j in enumerate(chosen):
        record = robots[j]
        learner.tables[i] = {new.index[k]: list(row) for k, row in record.table.items()}
        learner.reward_past[i] = record.reward_past
        learner.pos_past[i] = record.pos_past
        learner.neg_past[i] = record.neg_past
    omega = np.array([robots[j].omega for j in chosen])
    if len(robots) != learner.n:
        total = ordered_sum(omega)
        omega = omega / total if total > 0 else np.full(learner.n, 1.0 / learner.n)
    learner.omega = omega
    learner._omega = omega.tolist()


def read_knowledge(
    given: Any, algorithm: str, table: str, model: Sequence[str] = ()
) -> SharedKnowledge:
    """The knowledge a model is warm-started from: a file's path, or a copy of a live one.

    Args:
        given: A path (str or os.PathLike) of a knowledge file, or a
            :class:`~seqq.knowledge.SharedKnowledge` (loaded, or another model's).
        algorithm: The warm-started model's algorithm, for the message.
        table: Its kind of table (``seqq.learners.ALGORITHMS[algorithm]["table"]``), which
            must be the saved one.
        model: The warm-started model's class and its task's classes (``module:Name``,
            :func:`model_classes`): a file that names its model must share one of them, by
            name (a subclass, such as an app's, shares its task's class; the module may
            differ). Empty: not checked.

    Raises:
        KnowledgeFileError: A bad file.
        ValueError: An empty path, or knowledge saved under another kind of table.
    """
    if isinstance(given, SharedKnowledge):
        loaded = snapshot(given)
    elif not os.fspath(given):
        raise ValueError("knowledge must be the path of a knowledge file, actual value: ''")
    else:
        loaded = SharedKnowledge.load(given)
    saved = loaded.saved
    if saved.model and model and not _class_names(saved.model) & _class_names(model):
        raise ValueError(
            f"knowledge {saved.source!r}: {_short_name(saved.model[0])} saved it, this model is "
            f"{_short_name(model[0])}; states and actions mean other things in another model, "
            "so the knowledge cannot transfer: load a file this model saved, or start cold "
            "(knowledge=None)"
        )
    if saved.table is not None and saved.table != table:
        from seqq.learners import ALGORITHMS

        same = [name for name, switches in ALGORITHMS.items() if switches["table"] == saved.table]
        raise ValueError(
            f"knowledge {saved.source!r}: algorithm {saved.params.get('algorithm')!r} "
            f"(table={saved.table!r}) was saved, this model has algorithm "
            f"{algorithm!r} (table={table!r}); robot tables and shared rules mean "
            "different things under them, so the knowledge cannot transfer: warm-start "
            f"algorithm={' or '.join(map(repr, same))} from it, or start cold (knowledge=None)"
        )
    return loaded


def model_classes(cls: type, base: type) -> list[str]:
    """``cls`` and the classes of its task: those of its bases that derive from ``base``.

    As ``module:Name``, ``cls`` first, ``base`` itself and mixins left out; what a knowledge
    file's ``model`` holds.
    """
    return [
        f"{c.__module__}:{c.__qualname__}"
        for c in cls.__mro__
        if c is not base and isinstance(c, type) and issubclass(c, base)
    ]


def _class_names(names: Sequence[str]) -> set[str]:
    """The classes' names without their modules.

    A model defined in a script (``__main__``) and imported elsewhere, or moved to another
    module, is still the same model.
    """
    return {name.rpartition(":")[2] for name in names}


def _short_name(name: str) -> str:
    """``module:Name`` as ``Name (module)``."""
    module, _, qualname = name.partition(":")
    return f"{qualname} ({module})"


def require_same(
    source: str,
    saved: Mapping[str, Any],
    current: Mapping[str, Any],
    names: Sequence[str],
    why: str,
) -> None:
    """Raise ValueError for the first of ``names`` whose saved and current values differ.

    A name missing from ``saved`` is not compared (a file from another model).
    """
    for name in names:
        if name in saved and saved[name] != current.get(name):
            raise ValueError(
                f"knowledge {source!r}: {name} was {saved[name]!r} when it was saved, this "
                f"model has {current.get(name)!r}; {why}"
            )
