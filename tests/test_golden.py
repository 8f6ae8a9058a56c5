"""Golden runs: pure optimisations must not change a single trajectory or Q-value.

If a change to the model's behaviour is deliberate, update the digests in the same commit and
say why in its message.
"""

from __future__ import annotations

import hashlib
import struct

import pytest

from models.pursuit import PursuitModel

GOLDEN = {
    "improved": "e6040358a06c093f37cff7e8a3e45b8c",
    "conventional": "cceb65c2f0ebc3f6eb8fc370b57376c5",
}


def digest(algorithm: str) -> str:
    model = PursuitModel(algorithm=algorithm, seed=2014, n_trials=3, max_trial_steps=150)
    h = hashlib.sha256()
    while model.running:
        model.step()
        h.update(struct.pack(f"{model.arena.n}d", *model.arena.x))
        h.update(struct.pack(f"{model.arena.n}d", *model.arena.y))
    for row in model.knowledge.rules.q:
        h.update(struct.pack(f"{len(row)}d", *row))
    for table in model.learner.tables:
        for rule in sorted(table):
            h.update(struct.pack(f"i{len(table[rule])}d", rule, *table[rule]))
    h.update(model.trials_frame().to_csv(index=False).encode())
    return h.hexdigest()[:32]


@pytest.mark.parametrize("algorithm", sorted(GOLDEN))
def test_golden_run_is_unchanged(algorithm: str) -> None:
    assert digest(algorithm) == GOLDEN[algorithm]
