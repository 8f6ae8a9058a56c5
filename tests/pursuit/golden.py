"""The golden runs: short runs of every algorithm whose digests must never change.

Each run's digest is made of parts, so that a change says what it touched: the positions after
every step, the Q-values (R's values and every robot's table), the learned knowledge (K's
targets, the expertise and the team weights omega), the trial table and the DataCollector's
rows.

``python -m tests.pursuit.golden`` prints the digests of every algorithm on both engines as
JSON, with a canary of the C library's ``sin`` (to tell whether an environment setting reached
the C library); :mod:`tests.pursuit.test_golden` runs it under settings that imitate other
CPUs, and saves a checkpoint under one setting to resume it under another (see :func:`main`).
"""

from __future__ import annotations

import hashlib
import json
import math
import random
import struct
import sys

from models.pursuit import PursuitModel
from seqq.learners import ALGORITHMS

ENGINES = ("fast", "mesa")
PARTS = ("positions", "q_values", "knowledge", "trials", "rows")


def _floats(h: hashlib._Hash, values) -> None:
    values = [float(v) for v in values]
    h.update(struct.pack(f"<{len(values)}d", *values))


GOLDEN_PARAMS = dict(seed=2014, n_trials=3, max_trial_steps=150)
#: The parts that a run resumed from a checkpoint shares with the run that never stopped
#: (its positions and rows start at the checkpoint).
RESUMED_PARTS = ("q_values", "knowledge", "trials")


def digests(algorithm: str, engine: str) -> dict[str, str]:
    """The digest of each part of the golden run of ``algorithm`` on ``engine``."""
    return run_digests(PursuitModel(algorithm=algorithm, engine=engine, **GOLDEN_PARAMS))


def run_digests(model: PursuitModel) -> dict[str, str]:
    """Step ``model`` to its end; the digest of each part of what it did and learned."""
    h = {part: hashlib.sha256() for part in PARTS}
    while model.running:
        model.step()
        _floats(h["positions"], model.arena.x)
        _floats(h["positions"], model.arena.y)
    for row in model.knowledge.rules.q:
        _floats(h["q_values"], row)
    for table in model.learner.tables:
        for rule in sorted(table):
            h["q_values"].update(struct.pack("<q", rule))
            _floats(h["q_values"], table[rule])
    for prey, target in model.knowledge.targets.targets.items():
        h["knowledge"].update(struct.pack("<q", prey))
        _floats(h["knowledge"], vars(target).values())
    _floats(h["knowledge"], model.learner.omega)
    _floats(h["knowledge"], model.learner.expertise(model.trial))
    _floats(h["knowledge"], [model.learner.epsilon])
    h["trials"].update(model.trials_frame().to_csv(index=False).encode())
    rows = model.datacollector.get_model_vars_dataframe()
    h["rows"].update(rows.to_csv().encode())
    return {part: h[part].hexdigest()[:16] for part in PARTS}


def checkpoint(algorithm: str, path: str) -> None:
    """Run the golden run of ``algorithm`` to the end of its second trial and save it there."""
    model = PursuitModel(algorithm=algorithm, **GOLDEN_PARAMS)
    while model.trials_done < 2:
        model.step()
    model.knowledge.save(path)


def libm_canary() -> str:
    """A digest of the C library's ``sin`` over 2,000 arguments: it shows which variant ran."""
    rng = random.Random(1)
    h = hashlib.sha256()
    _floats(h, [math.sin(rng.uniform(0.1, 6.0)) for _ in range(2000)])
    return h.hexdigest()[:16]


def main(argv: list[str]) -> None:
    """Print, as JSON: every golden digest and the canary (no arguments); the digests of the
    runs resumed from checkpoints (``resume ENGINE PATH...``, one checkpoint per algorithm);
    or save those checkpoints (``checkpoint FOLDER``)."""
    if argv[:1] == ["checkpoint"]:
        for algorithm in ALGORITHMS:
            checkpoint(algorithm, f"{argv[1]}/{algorithm}.json")
        return
    if argv[:1] == ["resume"]:
        engine, folder = argv[1], argv[2]
        result = {
            algorithm: {
                engine: run_digests(
                    PursuitModel.from_checkpoint(f"{folder}/{algorithm}.json", engine=engine)
                )
            }
            for algorithm in ALGORITHMS
        }
        print(json.dumps({"digests": result}, sort_keys=True))
        return
    result = {
        algorithm: {engine: digests(algorithm, engine) for engine in ENGINES}
        for algorithm in ALGORITHMS
    }
    print(json.dumps({"digests": result, "libm": libm_canary()}, sort_keys=True))


if __name__ == "__main__":
    main(sys.argv[1:])
