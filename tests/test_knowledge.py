"""Specification of seqq.knowledge: knowledge base K (eq. 1) and rules repository R (eqs. 2-6)."""

from __future__ import annotations

import itertools
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seqq import __version__
from seqq.knowledge import KnowledgeBase, RulesRepository, SharedKnowledge, Target
from seqq.learning import action_weights
from seqq.sensing import bits_to_key

# --- K: eq. (1) ----------------------------------------------------------------------------


def test_first_sighting_is_stored_as_stationary():
    k = KnowledgeBase()
    k.observe(2, 3.0, 4.0, step=7)
    assert len(k) == 1
    assert 2 in k
    assert 1 not in k
    assert k.targets[2] == Target(key=2, x=3.0, y=4.0, moving=0, seen_at=7)


def test_moving_flag_follows_the_last_two_sightings():
    k = KnowledgeBase()
    k.observe(0, 1.0, 1.0, step=1)
    assert k.targets[0].moving == 0  # first sighting
    k.observe(0, 1.5, 1.0, step=2)
    assert k.targets[0].moving == 1  # moved along x
    assert (k.targets[0].x, k.targets[0].y, k.targets[0].seen_at) == (1.5, 1.0, 2)
    k.observe(0, 1.5, 1.0, step=3)
    assert k.targets[0].moving == 0  # did not move
    k.observe(0, 1.5, 0.5, step=4)
    assert k.targets[0].moving == 1  # moved along y
    assert (k.targets[0].x, k.targets[0].y, k.targets[0].seen_at) == (1.5, 0.5, 4)
    assert len(k) == 1


def test_targets_are_independent():
    k = KnowledgeBase()
    k.observe(0, 1.0, 1.0, 1)
    k.observe(1, 5.0, 5.0, 1)
    k.observe(0, 2.0, 1.0, 2)
    assert k.targets[0].moving == 1
    assert k.targets[1] == Target(1, 5.0, 5.0, 0, 1)


def test_forget_drops_one_entry_and_ignores_unknown_prey():
    k = KnowledgeBase()
    k.observe(0, 1.0, 1.0, 1)
    k.observe(1, 2.0, 2.0, 1)
    k.forget(0)
    k.forget(5)  # no error
    assert list(k.targets) == [1]
    # a forgotten target seen again is a first sighting: stationary
    k.observe(0, 9.0, 9.0, 3)
    assert k.targets[0].moving == 0


def test_ttl_expiry_drops_targets_not_seen_for_more_than_ttl_steps():
    k = KnowledgeBase(ttl=3)
    k.observe(0, 1.0, 1.0, step=2)
    k.observe(1, 1.0, 1.0, step=4)
    k.expire(5)  # 5 - 2 = 3, not more than 3: kept
    assert sorted(k.targets) == [0, 1]
    k.expire(6)  # 6 - 2 = 4 > 3: prey 0 goes; 6 - 4 = 2: prey 1 stays
    assert sorted(k.targets) == [1]
    k.observe(1, 1.0, 1.0, step=8)  # a sighting refreshes the clock
    k.expire(11)
    assert sorted(k.targets) == [1]
    k.expire(12)
    assert len(k) == 0


def test_no_ttl_keeps_targets_forever():
    k = KnowledgeBase()
    k.observe(0, 1.0, 1.0, step=0)
    k.expire(10**9)
    assert 0 in k


def test_clear_forgets_everything():
    k = KnowledgeBase(ttl=5)
    for prey in range(4):
        k.observe(prey, 1.0, 1.0, 0)
    k.clear()
    assert len(k) == 0
    assert k.records() == []


def test_records_are_ordered_by_key_and_are_copies():
    k = KnowledgeBase()
    k.observe(3, 0.5, 0.5, 1)
    k.observe(1, 2.0, 3.0, 1)
    k.observe(1, 2.5, 3.0, 2)
    rows = k.records()
    assert rows == [
        {"key": 1, "x": 2.5, "y": 3.0, "moving": 1, "seen_at": 2},
        {"key": 3, "x": 0.5, "y": 0.5, "moving": 0, "seen_at": 1},
    ]
    rows[0]["x"] = -1.0
    assert k.targets[1].x == 2.5


# --- R: eqs. (2)-(6) -----------------------------------------------------------------------


def test_r0_is_present_first_with_key_zero():
    r = RulesRepository(8)
    assert len(r) == 1
    assert r.keys == [0]
    assert r.index == {0: 0}
    assert r.q == [[0.0] * 8]
    assert r.uses == [0]
    assert r.lookup(0) == 0
    assert len(r) == 1
    assert (r.n_sectors, r.n_actions, r.max_rules) == (8, 8, 256)


def test_r0_weights_are_uniform_random_search():
    # eq. (5): W_0 = [1/N ... 1/N] at any epsilon
    r = RulesRepository(8)
    for epsilon in (0.0, 0.5, 1.0):
        assert action_weights(r.q[0], epsilon) == pytest.approx([1 / 8] * 8)


def test_lookup_appends_a_new_state_once():
    r = RulesRepository(8)
    figure_1 = bits_to_key([0, 1, 0, 1, 1, 1, 1, 1])  # 250
    assert r.get(figure_1) is None
    assert len(r) == 1  # get does not append
    assert r.lookup(figure_1) == 1
    assert r.lookup(figure_1) == 1
    assert len(r) == 2
    assert r.get(figure_1) == 1
    assert r.keys == [0, 250]
    assert r.q[1] == [0.0] * 8
    assert r.uses == [0, 0]


def test_rules_are_numbered_in_first_seen_order():
    r = RulesRepository(8)
    for key in (5, 3, 5, 200, 3, 0, 1):
        r.lookup(key)
    assert r.keys == [0, 5, 3, 200, 1]
    assert r.index == {0: 0, 5: 1, 3: 2, 200: 3, 1: 4}
    assert all(r.keys[r.index[k]] == k for k in r.keys)


def test_new_rules_have_their_own_rows():
    r = RulesRepository(4)
    a = r.lookup(1)
    b = r.lookup(2)
    r.q[a][0] = 0.5
    assert r.q[b] == [0.0] * 4
    assert r.q[0] == [0.0] * 4


def test_exhaustive_n4_never_more_than_2_to_the_n_rules():
    r = RulesRepository(4)
    for key in itertools.chain(range(16), reversed(range(16)), range(16)):
        r.lookup(key)
        assert len(r) <= r.max_rules == 16
    assert len(r) == 16
    assert sorted(r.keys) == list(range(16))
    assert r.keys == list(range(16))  # first seen in this order
    for rule in range(16):
        assert sum(action_weights(r.q[rule], 0.5)) == pytest.approx(1.0)


@settings(max_examples=50, deadline=None)
@given(
    keys=st.lists(st.integers(0, 63), max_size=200),
    values=st.lists(st.floats(-1, 1), min_size=6, max_size=6),
    epsilon=st.floats(0, 1),
)
def test_repository_invariants(keys, values, epsilon):
    r = RulesRepository(6)
    for key in keys:
        rule = r.lookup(key)
        assert r.keys[rule] == key
        if rule:
            r.q[rule] = list(values)
    distinct = list(dict.fromkeys([0, *keys]))
    assert r.keys == distinct
    assert len(r) == len(r.q) == len(r.uses) == len(distinct) <= 2**6
    for row in r.q:
        assert len(row) == 6
        assert sum(action_weights(row, epsilon)) == pytest.approx(1.0, abs=1e-12)


def test_shared_knowledge_bundles_r_and_k():
    sk = SharedKnowledge(n_sectors=4, target_ttl=10)
    assert isinstance(sk.rules, RulesRepository)
    assert isinstance(sk.targets, KnowledgeBase)
    assert sk.rules.n_actions == 4
    assert sk.rules.keys == [0]
    assert sk.targets.ttl == 10
    assert len(sk.targets) == 0
    assert SharedKnowledge().rules.n_sectors == 8
    assert SharedKnowledge().targets.ttl is None


# --- saving and loading R and K (the format is seqq.knowledge_file) -------------------------
A_VERSION_1_FILE = {
    "format": "seqq-knowledge",
    "format_version": 1,
    "seqq_version": "0.1.0",
    "n_sectors": 4,
    "params": {"n_sectors": 4, "target_ttl": 5},
    "learner": None,
    "rules": {"keys": [0, 5], "q": [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, -1.0]], "uses": [3, 2]},
    "targets": [{"prey": 1, "x": 2.5, "y": 3.0, "moving": 1, "seen_at": 7}],
    "robots": [],
    "run": None,
}


def test_a_version_1_file_loads_into_r_and_k_and_saves_back(tmp_path):
    path = tmp_path / "team.json"
    path.write_text(json.dumps(A_VERSION_1_FILE))
    sk = SharedKnowledge.load(path)
    assert (sk.rules.n_sectors, sk.rules.n_actions, sk.targets.ttl) == (4, 4, 5)
    assert sk.rules.keys == [0, 5] and sk.rules.index == {0: 0, 5: 1}
    assert sk.rules.q == [[0.0] * 4, [0.5, 0.0, 0.0, -1.0]] and sk.rules.uses == [3, 2]
    assert sk.targets.targets == {1: Target(key=1, x=2.5, y=3.0, moving=1, seen_at=7)}
    assert sk.saved.source == str(path) and sk.saved.params == A_VERSION_1_FILE["params"]
    assert sk.saved.robots == [] and sk.saved.run is None and sk.saved.table is None
    again = json.loads(sk.save(tmp_path / "again.json").read_text())
    assert again == {**A_VERSION_1_FILE, "seqq_version": __version__}
    assert sk.rules.lookup(9) == 2  # a loaded repository goes on appending rules
