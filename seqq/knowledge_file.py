"""The knowledge file format: its records, and writing, reading and checking a file.

A knowledge file is one JSON document (docs/knowledge-format.md): the rules repository R and the
knowledge base K of :mod:`seqq.knowledge`, each robot's own table and expertise from
:mod:`seqq.learners`, the parameters they were learned under and, when saved at a trial
boundary, the run's state (:class:`RunState`).

- :func:`save` writes a :class:`~seqq.knowledge.SharedKnowledge` to a file: a temporary file in
  the same folder, flushed and fsynced, then renamed over the target, so a crash or a full disk
  never destroys the previous file, and a failed save removes its temporary file.
- :func:`read` reads and :func:`check` validates a whole document; any problem raises
  :class:`KnowledgeFileError` naming the file and the problem.

This module sits below :mod:`seqq.knowledge` and imports nothing from it (only for types): a
file is read into a :class:`FileContents` of plain values, from which
:meth:`SharedKnowledge.from_contents <seqq.knowledge.SharedKnowledge.from_contents>` builds R and
K. Using loaded knowledge (warm starts, the team-size rule) is :mod:`seqq.persist`.
"""

from __future__ import annotations

import gzip
import json
import math
import os
import random
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from seqq import __version__
from seqq.atomic import atomic_write, reason
from seqq.run_state import RUN_FIELDS, RunState
from seqq.sharing import expertise as expertise_values

if TYPE_CHECKING:
    from seqq.knowledge import SharedKnowledge
    from seqq.learners import TeamLearner

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "RUN_FIELDS",
    "FileContents",
    "KnowledgeFileError",
    "RobotRecord",
    "RunState",
    "SavedKnowledge",
    "check",
    "document",
    "encode",
    "read",
    "save",
]

FORMAT = "seqq-knowledge"
"""The value of the ``format`` field that marks a seqq knowledge file."""
FORMAT_VERSION = 1
"""The version of the schema this seqq writes and reads."""
MAX_SECTORS = 24
MAX_ACTIONS = 1024
_GZIP_MAGIC = b"\x1f\x8b"
_EXACT_INT = 2**53  # larger integers are written as strings (JSON readers use doubles)


class KnowledgeFileError(ValueError):
    """A knowledge file that cannot be read; the message names the file and the problem."""


@dataclass
class RobotRecord:
    """One robot's saved learning state.

    Attributes:
        table: Its own table, state key -> ``Q(s, .)``; empty under ``table="shared"``.
        reward_past: Sum of its rewards over the finished trials (eq. 12).
        pos_past: Sum of its positive rewards over the finished trials.
        neg_past: Sum of its absolute punishments over the finished trials.
        omega: Weight of its table in the shared rules (``table="team"``).
        expertise: Its expertise over the finished trials, with the saved measure.
    """

    table: dict[int, list[float]] = field(default_factory=dict)
    reward_past: float = 0.0
    pos_past: float = 0.0
    neg_past: float = 0.0
    omega: float = 0.0
    expertise: float = 0.0


@dataclass
class SavedKnowledge:
    """What a knowledge file holds besides R and K (``SharedKnowledge.saved`` after a load).

    Attributes:
        source: The file it was read from, or a description of the object it was copied from.
        format_version: The file's schema version.
        seqq_version: The seqq version that wrote it.
        params: The parameters the knowledge was learned under (no seed).
        learner: The learner's settings (``LearnerSettings`` fields) and ``epsilon``, or None.
        robots: Each robot's own table and expertise, in robot order.
        run: The run state when saved at a trial boundary, else None.
        model: The saving model's class and its task's classes (``module:Name``); [] in a
            file that does not say (one written before the field, or by no model).
    """

    source: str
    format_version: int = FORMAT_VERSION
    seqq_version: str = __version__
    params: dict[str, Any] = field(default_factory=dict)
    learner: dict[str, Any] | None = None
    robots: list[RobotRecord] = field(default_factory=list)
    run: RunState | None = None
    model: list[str] = field(default_factory=list)

    @property
    def table(self) -> str | None:
        """Whose table the robots learned into: ``"private"``, ``"shared"``, ``"team"``."""
        return None if self.learner is None else self.learner.get("table")


@dataclass
class FileContents:
    """A checked knowledge file: R and K as plain values, and the rest.

    Attributes:
        n_sectors: Number of state bits.
        n_actions: Number of actions (``n_sectors`` when the file does not say).
        target_ttl: The saved ``params.target_ttl`` when it is an integer, else None.
        keys: The state key of each rule, ``R_0``'s 0 first.
        q: Each rule's action values.
        uses: How many times each rule chose an action.
        targets: The targets as rows ``{prey, x, y, moving, seen_at}`` (as
            :meth:`seqq.knowledge.KnowledgeBase.records`), one per prey.
        saved: Everything else.
    """

    n_sectors: int
    n_actions: int
    target_ttl: int | None
    keys: list[int]
    q: list[list[float]]
    uses: list[int]
    targets: list[dict[str, Any]]
    saved: SavedKnowledge


# -- writing -------------------------------------------------------------------------------
def document(knowledge: SharedKnowledge) -> dict[str, Any]:
    """The JSON document of ``knowledge``: R, K and whatever the model attached or was loaded.

    The robots, parameters and run state come from the attached learner and model
    (:meth:`SharedKnowledge.attach`), or else from the file ``knowledge`` was loaded from.
    """
    rules = knowledge.rules
    saved = knowledge.saved
    learner = knowledge.learner
    if learner is not None:
        robots = _robots_of(learner)
        settings: dict[str, Any] | None = {**asdict(learner.settings), "epsilon": learner.epsilon}
    else:
        robots = saved.robots if saved is not None else []
        settings = saved.learner if saved is not None else None
    if knowledge.params is not None:
        params = dict(knowledge.params)
    else:
        params = dict(saved.params) if saved is not None else {}
    if knowledge.run_state is not None:
        run = knowledge.run_state()
    else:
        run = saved.run if saved is not None else None
    model = knowledge.model or (saved.model if saved is not None else [])
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "seqq_version": __version__,
        # which model learned it: written where known (files of other tools stay as they were)
        **({"model": list(model)} if model else {}),
        "n_sectors": rules.n_sectors,
        # written only where it differs, so that files of the paper's models stay as they were
        **({"n_actions": rules.n_actions} if rules.n_actions != rules.n_sectors else {}),
        "params": params,
        "learner": settings,
        "rules": {
            "keys": [int(k) for k in rules.keys],
            "q": [[float(v) for v in row] for row in rules.q],
            "uses": [int(u) for u in rules.uses],
        },
        "targets": [
            {
                "prey": int(t.key),
                "x": float(t.x),
                "y": float(t.y),
                "moving": int(t.moving),
                "seen_at": int(t.seen_at),
            }
            for t in (knowledge.targets.targets[p] for p in sorted(knowledge.targets.targets))
        ],
        "robots": [
            {
                "reward_past": r.reward_past,
                "pos_past": r.pos_past,
                "neg_past": r.neg_past,
                "omega": r.omega,
                "expertise": r.expertise,
                "table": {"keys": list(r.table), "q": [list(row) for row in r.table.values()]},
            }
            for r in robots
        ],
        "run": None if run is None else _encode_run(run),
    }


def _robots_of(learner: TeamLearner) -> list[RobotRecord]:
    """Every robot's table (by state key) and expertise accumulators, copied."""
    keys = learner.rules.keys
    n = learner.n
    zeros = np.zeros(n)
    finished = expertise_values(
        learner.reward_past, zeros, 1, learner.settings.expertise,
        past_pos=learner.pos_past, past_neg=learner.neg_past, current_pos=zeros,
        current_neg=zeros,
    )  # fmt: skip
    return [
        RobotRecord(
            table={int(keys[rule]): [float(v) for v in table[rule]] for rule in sorted(table)},
            reward_past=float(learner.reward_past[i]),
            pos_past=float(learner.pos_past[i]),
            neg_past=float(learner.neg_past[i]),
            omega=float(learner.omega[i]),
            expertise=float(finished[i]),
        )
        for i, table in enumerate(learner.tables)
    ]


def _encode_run(run: RunState) -> dict[str, Any]:
    fields = asdict(run)
    task = fields.pop("task")
    out: dict[str, Any] = {}
    for name in RUN_FIELDS:
        out[name] = fields[name]
        if name == "epsilon":
            out.update(task)
    out["rng"] = _big_ints_to_str(out["rng"])
    return out


def _big_ints_to_str(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _big_ints_to_str(v) for k, v in value.items()}
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        return value
    return str(int(value)) if abs(int(value)) >= _EXACT_INT else int(value)


def encode(doc: Mapping[str, Any]) -> str:
    """JSON text of a document: one top-level field per line, one robot per line."""

    def dump(value: Any) -> str:
        return json.dumps(value, separators=(",", ":"), allow_nan=False)

    lines = []
    for key, value in doc.items():
        if key == "robots" and value:
            inner = ",\n  ".join(dump(robot) for robot in value)
            lines.append(f'"{key}":[\n  {inner}\n]')
        else:
            lines.append(f'"{key}":{dump(value)}')
    return "{\n" + ",\n".join(lines) + "\n}\n"


def save(knowledge: SharedKnowledge, path: str | os.PathLike[str]) -> Path:
    """Write ``knowledge`` to ``path`` atomically; a name ending in ``.gz`` is gzip-compressed.

    Returns:
        The path written.

    Raises:
        ValueError: When a value is not finite (NaN or infinite), which JSON cannot hold.
        OSError: When the file cannot be written; the previous file, if any, is unchanged.
    """
    path = Path(path)
    try:
        text = encode(document(knowledge))
    except ValueError as exc:
        raise ValueError(f"{path}: cannot save knowledge: {exc}") from None
    data = text.encode("utf-8")
    if path.name.endswith(".gz"):
        data = gzip.compress(data, mtime=0)
    atomic_write(path, data)
    return path


# -- reading -------------------------------------------------------------------------------
def read(path: str | os.PathLike[str]) -> FileContents:
    """Read and validate a knowledge file, the work of :meth:`seqq.knowledge.SharedKnowledge.load`.

    Raises:
        KnowledgeFileError: When the file is missing, unreadable, truncated, corrupted, of
            another version or not a knowledge file; nothing is built in that case.
    """
    source = os.fspath(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise KnowledgeFileError(
            f"knowledge file {source!r}: cannot read it: {reason(exc)}"
        ) from None
    return check(_decode(raw, source), source)


def _decode(raw: bytes, source: str) -> Any:
    where = f"knowledge file {source!r}"
    if not raw:
        raise KnowledgeFileError(f"{where}: the file is empty")
    if raw[:2] == _GZIP_MAGIC:
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError, zlib.error) as exc:
            raise KnowledgeFileError(
                f"{where}: corrupted or truncated gzip data ({exc})"
            ) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise KnowledgeFileError(
            f"{where}: not a text file (byte {exc.start} is not UTF-8); "
            "a knowledge file is JSON, optionally gzip-compressed"
        ) from None
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise KnowledgeFileError(
            f"{where}: not valid JSON (truncated or corrupted?): {exc.msg} at line "
            f"{exc.lineno} column {exc.colno}"
        ) from None
    except ValueError as exc:
        raise KnowledgeFileError(f"{where}: {exc}") from None
    except RecursionError:
        raise KnowledgeFileError(f"{where}: JSON nested too deeply") from None


def _reject_constant(name: str) -> None:
    raise ValueError(f"non-finite number {name} is not allowed")


def check(doc: Any, source: str) -> FileContents:
    """Validate a parsed document completely.

    Raises:
        KnowledgeFileError: For the first problem found, naming ``source`` and the field.
    """
    c = _Checker(source)
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        found = (
            f"'format' is {_short(doc.get('format'))}"
            if isinstance(doc, dict) and "format" in doc
            else "it has no 'format' field"
            if isinstance(doc, dict)
            else f"it holds a JSON {type(doc).__name__}, not an object"
        )
        raise KnowledgeFileError(
            f"{c.where}: not a seqq knowledge file ({found}; expected 'format': {FORMAT!r})"
        )
    version = doc.get("format_version")
    if version != FORMAT_VERSION:
        raise KnowledgeFileError(
            f"{c.where}: format version {_short(version)} is not supported; seqq "
            f"{__version__} reads version {FORMAT_VERSION}"
        )
    c.keys("", doc, required=("n_sectors", "rules", "targets", "robots"))
    n = c.int("n_sectors", doc["n_sectors"], 1, MAX_SECTORS)
    n_actions = c.int("n_actions", doc.get("n_actions", n), 1, MAX_ACTIONS)
    keys, q, uses = _rules(c, doc["rules"], n, n_actions)
    targets = _targets(c, doc["targets"])
    known = set(keys)
    robots = [
        _robot(c, f"robots[{i}]", r, n_actions, known)
        for i, r in enumerate(c.list("robots", doc["robots"]))
    ]
    params = c.dict("params", doc.get("params", {}))
    for name, value in params.items():
        if value is not None and not isinstance(value, bool | int | float | str):
            c.fail(f"params.{name}", "a number, string, boolean or null", value)
    learner = doc.get("learner")
    if learner is not None:
        c.dict("learner", learner)
        c.choice("learner.table", learner.get("table"), ("private", "shared", "team"))
        c.number("learner.epsilon", learner.get("epsilon"), 0.0, 1.0)
    model = c.list("model", doc.get("model", []))
    for i, name in enumerate(model):
        if not isinstance(name, str) or ":" not in name:
            c.fail(f"model[{i}]", "a class as 'module:Name'", name)
    run = doc.get("run")
    state = None if run is None else _run(c, run)
    saved = SavedKnowledge(
        source=source,
        format_version=version,
        seqq_version=str(doc.get("seqq_version", "unknown")),
        params=params,
        learner=learner,
        robots=robots,
        run=state,
        model=list(model),
    )
    ttl = params.get("target_ttl")
    return FileContents(
        n_sectors=n,
        n_actions=n_actions,
        target_ttl=ttl if isinstance(ttl, int) and not isinstance(ttl, bool) else None,
        keys=keys,
        q=q,
        uses=uses,
        targets=targets,
        saved=saved,
    )


def _rules(
    c: _Checker, value: Any, n: int, n_actions: int
) -> tuple[list[int], list[list[float]], list[int]]:
    c.keys("rules", value, required=("keys", "q", "uses"))
    keys = [
        c.int(f"rules.keys[{i}]", k, 0, 2**n - 1)
        for i, k in enumerate(c.list("rules.keys", value["keys"]))
    ]
    if not keys or keys[0] != 0:
        c.fail("rules.keys", "a list starting with 0 (the rule R_0)", value["keys"])
    if len(keys) > 2**n:
        c.fail("rules.keys", f"at most 2 ** n_sectors = {2**n} rules", actual=f"{len(keys)} rules")
    if len(set(keys)) != len(keys):
        c.fail("rules.keys", "distinct state keys", value["keys"])
    q = c.list("rules.q", value["q"], len(keys))
    rows = [c.row(f"rules.q[{i}]", row, n_actions) for i, row in enumerate(q)]
    if any(v != 0.0 for v in rows[0]):
        c.fail("rules.q[0]", "all zeros (R_0 is never learned)", rows[0])
    uses = [
        c.int(f"rules.uses[{i}]", u, 0)
        for i, u in enumerate(c.list("rules.uses", value["uses"], len(keys)))
    ]
    return keys, rows, uses


def _targets(c: _Checker, value: Any) -> list[dict[str, Any]]:
    out = []
    for i, t in enumerate(c.list("targets", value)):
        w = f"targets[{i}]"
        c.keys(w, t, required=("prey", "x", "y", "moving", "seen_at"))
        out.append(
            {
                "prey": c.int(f"{w}.prey", t["prey"], 0),
                "x": c.number(f"{w}.x", t["x"]),
                "y": c.number(f"{w}.y", t["y"]),
                "moving": c.int(f"{w}.moving", t["moving"], 0, 1),
                "seen_at": c.int(f"{w}.seen_at", t["seen_at"]),
            }
        )
    if len({t["prey"] for t in out}) != len(out):
        c.fail("targets", "one entry per prey", [t["prey"] for t in out])
    return out


def _robot(c: _Checker, w: str, value: Any, n: int, known: set[int]) -> RobotRecord:
    names = ("reward_past", "pos_past", "neg_past", "omega", "expertise")
    c.keys(w, value, required=(*names, "table"))
    table = value["table"]
    c.keys(f"{w}.table", table, required=("keys", "q"))
    keys = c.list(f"{w}.table.keys", table["keys"])
    rows = c.list(f"{w}.table.q", table["q"], len(keys))
    own: dict[int, list[float]] = {}
    for i, (key, row) in enumerate(zip(keys, rows, strict=True)):
        k = c.int(f"{w}.table.keys[{i}]", key, 0)
        if k not in known or k in own:
            c.fail(f"{w}.table.keys[{i}]", "a distinct state key of rules.keys", key)
        own[k] = c.row(f"{w}.table.q[{i}]", row, n)
    return RobotRecord(table=own, **{name: c.number(f"{w}.{name}", value[name]) for name in names})


def _run(c: _Checker, value: Any) -> RunState:
    ints = ("trial", "trial_step", "trials_done", "trials_completed", "last_trial_steps", "steps")
    c.keys("run", value, required=RUN_FIELDS)
    got = {name: c.int(f"run.{name}", value[name], 0) for name in ints}
    # the model's own fields: lists of plain JSON values, which the model checks on resume
    task = {}
    for name in (k for k in value if k not in RUN_FIELDS):
        task[name] = c.list(f"run.{name}", value[name])
        for i, v in enumerate(task[name]):
            if not isinstance(v, bool | int | float | str) or v != v:
                c.fail(f"run.{name}[{i}]", "a number, string or true/false", v)
    counts = c.dict("run.counts", value["counts"])
    for name, v in counts.items():
        c.int(f"run.counts.{name}", v, 0)
    trials = c.dict("run.trials", value["trials"])
    for name, column in trials.items():
        c.list(f"run.trials.{name}", column, got["trials_done"])
    if got["trial"] < 1 or got["trials_done"] != got["trial"]:
        c.fail("run.trials_done", f"equal to run.trial (a trial boundary), run.trial is "
               f"{got['trial']}", got["trials_done"])  # fmt: skip
    end = trials.get("end_step")
    if end and end[-1] != got["steps"]:
        c.fail("run.steps", "the end_step of the last trial", got["steps"])
    return RunState(
        **got,
        epsilon=c.number("run.epsilon", value["epsilon"], 0.0, 1.0),
        counts=counts,
        rng=_rng_state(c, value["rng"]),
        random=_random_state(c, value["random"]),
        trials=trials,
        task=task,
    )


def _rng_state(c: _Checker, value: Any) -> dict[str, Any]:
    def ints(v: Any) -> Any:
        if isinstance(v, dict):
            return {k: ints(x) for k, x in v.items()}
        return int(v) if isinstance(v, str) and v.lstrip("-").isdigit() else v

    state = ints(c.dict("run.rng", value))
    name = state.get("bit_generator")
    cls = getattr(np.random, name, None) if isinstance(name, str) else None
    if not (isinstance(cls, type) and issubclass(cls, np.random.BitGenerator)):
        c.fail("run.rng.bit_generator", "the name of a numpy bit generator", name)
    try:
        cls().state = state
        problem = None
    except (ValueError, TypeError, KeyError, OverflowError) as exc:
        problem = f"{type(exc).__name__}: {exc}"
    if problem is not None:
        c.fail("run.rng", f"a valid {name} state", actual=problem)
    return state


def _random_state(c: _Checker, value: Any) -> list[Any] | None:
    if value is None:
        return None
    c.list("run.random", value, 3)
    try:
        random.Random().setstate((value[0], tuple(value[1]), value[2]))
        problem = None
    except (ValueError, TypeError, OverflowError) as exc:
        problem = f"{type(exc).__name__}: {exc}"
    if problem is not None:
        c.fail("run.random", "a random.Random state", actual=problem)
    return value


class _Checker:
    """Type and range checks of a parsed document, each failing with the field's name."""

    def __init__(self, source: str) -> None:
        self.where = f"knowledge file {source!r}"

    def fail(self, field_name: str, expected: str, value: Any = None, actual: str = "") -> None:
        """Raise for ``field_name``; ``actual`` replaces the shown value when given."""
        shown = actual or f"actual value: {_short(value)}"
        raise KnowledgeFileError(f"{self.where}: {field_name} must be {expected}, {shown}")

    def dict(self, name: str, value: Any) -> dict[str, Any]:
        if not isinstance(value, dict):
            self.fail(name, "a JSON object", value)
        return value

    def keys(self, name: str, value: Any, required: Sequence[str]) -> None:
        self.dict(name or "the document", value)
        missing = [k for k in required if k not in value]
        if missing:
            prefix = f"{name}." if name else ""
            raise KnowledgeFileError(f"{self.where}: field {prefix}{missing[0]} is missing")

    def list(self, name: str, value: Any, length: int | None = None) -> list[Any]:
        if not isinstance(value, list):
            self.fail(name, "a list", value)
        if length is not None and len(value) != length:
            raise KnowledgeFileError(
                f"{self.where}: {name} must be a list of {length} items, "
                f"actual length: {len(value)}"
            )
        return value

    def int(self, name: str, value: Any, low: int | None = None, high: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(name, "an integer", value)
        if (low is not None and value < low) or (high is not None and value > high):
            self.fail(name, f"an integer in [{low}, {'inf' if high is None else high}]", value)
        return value

    def number(
        self, name: str, value: Any, low: float | None = None, high: float | None = None
    ) -> float:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            self.fail(name, "a finite number", value)
        if (low is not None and value < low) or (high is not None and value > high):
            self.fail(name, f"a number in [{low}, {high}]", value)
        return float(value)

    def row(self, name: str, value: Any, n: int) -> list[float]:
        self.list(name, value, n)
        return [self.number(f"{name}[{k}]", v) for k, v in enumerate(value)]

    def choice(self, name: str, value: Any, choices: Sequence[str]) -> str:
        if value not in choices:
            self.fail(name, f"one of {', '.join(map(repr, choices))}", value)
        return value


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
