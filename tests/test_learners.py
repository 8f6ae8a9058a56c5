"""Specification of seqq.learners: whose table a robot acts on and learns into, and WSS."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seqq.knowledge import RulesRepository
from seqq.learners import ALGORITHMS, LearnerSettings, TeamLearner, settings_for
from seqq.learning import epsilon_at
from seqq.sharing import team_weights

# eq. (11) with alpha = 0.3, gamma = 0.95 from a zero value into S_0: 0.3 * r
UP = 0.3 * 0.2  # 0.06
DOWN = 0.3 * -0.2  # -0.06


def make(table: str, n: int = 2, n_rules: int = 3, **values) -> TeamLearner:
    """A learner over a repository that already holds rules 1 .. n_rules - 1."""
    rules = RulesRepository(8)
    for key in range(1, n_rules):
        rules.lookup(key)
    return TeamLearner(LearnerSettings(table=table, **values), n, rules)


# --- settings ------------------------------------------------------------------------------


def test_default_settings_are_the_papers():
    s = LearnerSettings()
    assert (s.alpha, s.gamma, s.epsilon) == (0.3, 0.95, 0.5)
    assert (s.table, s.knowledge_base, s.wss, s.sequential) == ("team", True, True, True)
    assert (s.share_every, s.impressibility, s.expertise) == (1, 0.5, "paper")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.alpha = 0.1


@pytest.mark.parametrize(
    ("name", "table", "kb", "wss", "sequential"),
    [
        ("improved", "team", True, True, True),
        ("conventional", "private", False, False, False),
        ("shared_table", "shared", False, False, False),
        ("shared_kb", "shared", True, False, False),
        ("shared_kb_wss", "team", True, True, False),
    ],
)
def test_settings_for_presets(name, table, kb, wss, sequential):
    s = settings_for(name, alpha=0.1, epsilon_decay=0.9, share_every=3)
    assert (s.table, s.knowledge_base, s.wss, s.sequential) == (table, kb, wss, sequential)
    assert (s.alpha, s.epsilon_decay, s.share_every) == (0.1, 0.9, 3)
    assert s.gamma == 0.95


def test_algorithms_are_the_documented_five():
    assert list(ALGORITHMS) == [
        "improved",
        "conventional",
        "shared_table",
        "shared_kb",
        "shared_kb_wss",
    ]


def test_settings_for_rejects_an_unknown_algorithm_listing_the_known_ones():
    message = (
        "algorithm must be one of improved, conventional, shared_table, shared_kb, "
        "shared_kb_wss, actual value: 'best'"
    )
    with pytest.raises(ValueError, match=re.escape(message)):
        settings_for("best")


# --- table="shared": one team table, R ------------------------------------------------------


def test_shared_update_goes_into_the_rules_and_is_seen_at_once_by_another_robot():
    team = make("shared", epsilon=0.0, epsilon_min=0.0)
    team.learn(0, 1, 2, 0.2, 0)
    assert team.rules.q[1] == pytest.approx([0, 0, UP, 0, 0, 0, 0, 0])
    assert team.values(1, 1) is team.rules.q[1]
    # robot 1, greedy, now picks action 2 whatever u is
    assert {team.choose(1, 1, u) for u in (0.0, 0.3, 0.99)} == {2}
    # robot 1's update builds on robot 0's: 0.7 * 0.06 + 0.3 * 0.2 = 0.102
    team.learn(1, 1, 2, 0.2, 0)
    assert team.rules.q[1][2] == pytest.approx(0.102)
    assert team.tables == [{}, {}]


def test_shared_bootstraps_on_the_shared_next_state():
    team = make("shared")
    team.learn(0, 2, 1, 0.2, 0)  # Q(2, 1) = 0.06
    team.learn(1, 1, 0, 0.2, 2)  # 0.3 * (0.2 + 0.95 * 0.06) = 0.0771
    assert team.rules.q[1][0] == pytest.approx(0.0771)


# --- table="private": independent learners -------------------------------------------------


def test_private_tables_are_independent_and_unmet_states_cost_nothing():
    team = make("private", n=3, n_rules=5)
    team.learn(0, 1, 2, 0.2, 0)
    assert team.tables[0] == {1: pytest.approx([0, 0, UP, 0, 0, 0, 0, 0])}
    assert team.tables[1] == {}
    assert team.tables[2] == {}
    # robot 1 never met rule 1: it acts on zeros (uniform weights, like R_0)
    assert team.values(1, 1) == [0.0] * 8
    assert team.values(0, 1)[2] == pytest.approx(UP)
    # the rules repository stays zero under private tables
    assert all(row == [0.0] * 8 for row in team.rules.q)
    # robot 1's own update does not see robot 0's value: 0.3 * -0.2
    team.learn(1, 1, 2, -0.2, 0)
    assert team.tables[1][1][2] == pytest.approx(DOWN)
    assert team.tables[0][1][2] == pytest.approx(UP)
    assert set(team.tables[0]) == {1}
    assert set(team.tables[1]) == {1}


def test_private_bootstraps_on_the_robots_own_next_state():
    team = make("private")
    team.learn(0, 2, 1, 0.2, 0)  # robot 0: Q(2, 1) = 0.06
    team.learn(0, 1, 0, 0.0, 2)  # robot 0: 0.3 * 0.95 * 0.06 = 0.0171
    team.learn(1, 1, 0, 0.0, 2)  # robot 1 never met rule 2: bootstraps on 0
    assert team.tables[0][1][0] == pytest.approx(0.0171)
    assert team.tables[1][1][0] == 0.0
    assert 2 not in team.tables[1]


# --- table="team": own tables, shared rules = sum_j omega_j Q_j -----------------------------


def team_mean(team: TeamLearner, rule: int) -> np.ndarray:
    rows = [t.get(rule, [0.0] * team.n_actions) for t in team.tables]
    return np.asarray(team.omega) @ np.asarray(rows)


def test_team_shared_rule_is_the_weighted_mean_after_each_update():
    team = make("team", n=2, wss=False)
    assert team.omega.tolist() == [0.5, 0.5]
    team.learn(0, 1, 0, 0.2, 0)
    # own table 0.06; shared rule 0.5 * 0.06 + 0.5 * 0
    assert team.tables[0][1][0] == pytest.approx(UP)
    assert team.rules.q[1][0] == pytest.approx(0.03)
    team.learn(1, 1, 0, -0.2, 0)
    assert team.rules.q[1][0] == pytest.approx(0.0)  # 0.5 * 0.06 + 0.5 * -0.06
    assert team.values(0, 1) is team.rules.q[1]


def test_team_robots_bootstrap_on_their_own_tables():
    team = make("team", n=2, wss=False)
    team.learn(0, 2, 1, 0.2, 0)  # robot 0: Q(2, 1) = 0.06; shared 0.03
    team.learn(1, 1, 0, 0.0, 2)  # robot 1 has no rule 2 of its own: 0
    team.learn(0, 1, 0, 0.0, 2)  # robot 0: 0.3 * 0.95 * 0.06 = 0.0171
    assert team.tables[1][1][0] == 0.0
    assert team.tables[0][1][0] == pytest.approx(0.0171)
    assert team.rules.q[1][0] == pytest.approx(0.5 * 0.0171)


def test_team_end_trial_refreshes_the_shared_rules_with_the_expertise_weights():
    team = make("team", n=2, wss=False)
    team.learn(0, 1, 0, 0.2, 0)  # robot 0: +0.2, Q = 0.06
    team.learn(1, 2, 3, -0.2, 0)  # robot 1: -0.2, Q = -0.06
    team.end_trial(1)
    # e = [0.2, -0.2] -> omega = [0.4, 0] / 0.4 = [1, 0]
    assert team.omega.tolist() == [1.0, 0.0]
    assert team.rules.q[1][0] == pytest.approx(UP)
    assert team.rules.q[2][3] == 0.0


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(1, 4),
    script=st.lists(
        st.tuples(
            st.integers(0, 3),  # robot (mod n)
            st.integers(0, 4),  # rule
            st.integers(0, 7),  # action
            st.sampled_from([-0.2, 0.0, 0.2]),
            st.integers(0, 4),  # next rule
            st.booleans(),  # end the trial after this step
        ),
        max_size=40,
    ),
    wss=st.booleans(),
)
def test_team_shared_rules_stay_the_weighted_mean(n, script, wss):
    team = make("team", n=n, n_rules=5, wss=wss)
    trial = 1
    for robot, rule, action, reward, nxt, end in script:
        team.learn(robot % n, rule, action, reward, nxt)
        if end:
            team.end_trial(trial)
            trial += 1
            assert team.omega.sum() == pytest.approx(1.0)
        for r in range(1, 5):
            np.testing.assert_allclose(team.rules.q[r], team_mean(team, r), atol=1e-12)
        assert team.rules.q[0] == [0.0] * 8


# --- R_0 and S_0 ---------------------------------------------------------------------------


@pytest.mark.parametrize("table", ["shared", "private", "team"])
def test_r0_is_never_learned_but_its_reward_counts(table):
    team = make(table)
    team.learn(0, 0, 3, 0.2, 1)
    team.learn(1, 0, 5, -0.2, 0)
    assert team.rules.q[0] == [0.0] * 8
    assert all(0 not in t for t in team.tables)
    assert all(row == [0.0] * 8 for row in team.rules.q)
    assert team.reward_now == [0.2, -0.2]
    team.end_trial(1)
    assert team.rules.q[0] == [0.0] * 8


@pytest.mark.parametrize("table", ["shared", "private", "team"])
def test_a_transition_into_s0_bootstraps_on_zero(table):
    team = make(table)
    team.learn(0, 1, 4, 0.2, 0)
    own = team.rules.q[1] if table == "shared" else team.tables[0][1]
    assert own[4] == pytest.approx(UP)  # 0.3 * (0.2 + 0.95 * 0)
    # repeated: 0.7 * 0.06 + 0.3 * 0.2 = 0.102
    team.learn(0, 1, 4, 0.2, 0)
    assert own[4] == pytest.approx(0.102)


# --- acting --------------------------------------------------------------------------------


def test_choose_counts_uses_and_samples_with_the_trial_epsilon():
    team = make("shared", epsilon=0.4)
    team.learn(0, 1, 6, 0.2, 0)
    # u < 0.4: uniform int(u / 0.4 * 8); u >= 0.4: the best action, 6
    assert team.choose(0, 1, 0.05) == 1
    assert team.choose(1, 1, 0.5) == 6
    # rule 2 is all ties: v = (0.9 - 0.4) / 0.6 = 5/6 -> tie int(5/6 * 8) = 6
    assert team.choose(1, 2, 0.9) == 6
    assert team.rules.uses == [0, 2, 1]


# --- between trials ------------------------------------------------------------------------


def test_end_trial_decays_epsilon_on_schedule():
    team = make("team", epsilon=0.5, epsilon_decay=0.5, epsilon_min=0.1)
    assert team.epsilon == 0.5
    seen = []
    for trial in range(1, 5):
        team.end_trial(trial)
        seen.append(team.epsilon)
        assert team.epsilon == epsilon_at(trial + 1, 0.5, 0.5, 0.1)
    assert seen == [0.25, 0.125, 0.1, 0.1]


@pytest.mark.parametrize("table", ["shared", "private", "team"])
def test_epsilon_decays_under_every_table(table):
    team = make(table)
    team.end_trial(1)
    assert team.epsilon == pytest.approx(0.475)


def test_reward_accounting_feeds_expertise():
    team = make("private", n=3)
    for robot, reward in [(0, 0.2), (0, -0.2), (0, 0.2), (1, -0.2), (2, 0.0)]:
        team.learn(robot, 1, 0, reward, 0)
    assert team.reward_now == pytest.approx([0.2, -0.2, 0.0])
    assert team.pos_now == pytest.approx([0.4, 0.0, 0.0])
    assert team.neg_now == pytest.approx([0.2, 0.2, 0.0])
    # trial 1: e = [0.2, -0.2 / 1, 0]
    np.testing.assert_allclose(team.expertise(1), [0.2, -0.2, 0.0])
    team.end_trial(1)
    assert team.reward_past.tolist() == pytest.approx([0.2, -0.2, 0.0])
    assert team.reward_now == [0.0, 0.0, 0.0]
    assert team.pos_past.tolist() == pytest.approx([0.4, 0.0, 0.0])
    assert team.neg_past.tolist() == pytest.approx([0.2, 0.2, 0.0])
    # trial 2: robot 1 is punished again; -0.2 + (-0.4) / 2
    team.learn(1, 1, 0, -0.2, 0)
    team.learn(1, 1, 0, -0.2, 0)
    team.learn(2, 1, 0, 0.2, 0)
    np.testing.assert_allclose(team.expertise(2), [0.2, -0.4, 0.2])


@pytest.mark.parametrize(
    ("measure", "expected"),
    [
        ("normal", [0.2, -0.2]),
        ("absolute", [0.6, 0.2]),
        ("positive", [0.4, 0.0]),
        ("negative", [0.2, 0.2]),
    ],
)
def test_learner_expertise_with_sign_based_measures(measure, expected):
    team = make("private", expertise=measure)
    for robot, reward in [(0, 0.2), (0, -0.2), (1, -0.2)]:
        team.learn(robot, 1, 0, reward, 0)
    team.end_trial(1)
    team.learn(0, 1, 0, 0.2, 0)
    # robot 0: +0.2 -0.2 | +0.2; robot 1: -0.2 | nothing
    np.testing.assert_allclose(team.expertise(2), expected, atol=1e-12)


def test_wss_three_robots_by_hand():
    team = make("private", n=3, impressibility=0.5)
    team.learn(0, 1, 0, 0.2, 0)  # 0.06
    team.learn(0, 1, 0, 0.2, 0)  # 0.7 * 0.06 + 0.3 * 0.2 = 0.102
    team.learn(1, 1, 0, -0.2, 0)  # -0.06
    team.learn(2, 1, 0, 0.0, 0)  # 0.0
    # e = [0.4, -0.2, 0.0]
    # robot 0 is the most expert: keeps 0.102
    # robot 1: gains [0.6, -, 0.2] / 0.8 -> W = [0.375, 0.5, 0.125]
    #   0.375 * 0.102 + 0.5 * -0.06 + 0.125 * 0 = 0.00825
    # robot 2: gains [0.4, -, -] -> W = [0.5, 0, 0.5]: 0.5 * 0.102 = 0.051
    team.end_trial(1)
    assert team.tables[0][1][0] == pytest.approx(0.102)
    assert team.tables[1][1][0] == pytest.approx(0.00825)
    assert team.tables[2][1][0] == pytest.approx(0.051)
    assert team.tables[1][1][1:] == [0.0] * 7


def test_wss_gives_a_row_to_a_robot_that_never_met_the_state():
    team = make("private", n=2)
    team.learn(0, 1, 0, 0.2, 0)  # robot 0: Q(1, 0) = 0.06
    team.learn(0, 2, 1, 0.0, 1)  # robot 0: Q(2, 1) = 0.3 * 0.95 * 0.06 = 0.0171
    team.learn(1, 1, 0, -0.2, 0)  # robot 1: Q(1, 0) = -0.06; never meets rule 2
    team.end_trial(1)
    # e = [0.2, -0.2]: robot 1 takes half of robot 0's table
    assert team.tables[1][1][0] == pytest.approx(0.5 * -0.06 + 0.5 * 0.06)
    assert team.tables[1][2] == pytest.approx([0, 0.5 * 0.0171, 0, 0, 0, 0, 0, 0])
    assert team.tables[0] == {
        1: pytest.approx([UP, 0, 0, 0, 0, 0, 0, 0]),
        2: pytest.approx([0, 0.0171, 0, 0, 0, 0, 0, 0]),
    }


def test_wss_with_team_tables_then_refreshes_the_shared_rules():
    team = make("team", n=3, impressibility=0.5)
    team.learn(0, 1, 0, 0.2, 0)
    team.learn(0, 1, 0, 0.2, 0)
    team.learn(1, 1, 0, -0.2, 0)
    team.learn(2, 1, 0, 0.0, 0)
    team.end_trial(1)
    # tables after WSS as in the 3-robot case: [0.102, 0.00825, 0.051]
    # omega = team_weights([0.4, -0.2, 0]) = [0.6, 0, 0.2] / 0.8 = [0.75, 0, 0.25]
    np.testing.assert_allclose(team.omega, [0.75, 0.0, 0.25])
    np.testing.assert_allclose(team.omega, team_weights(np.array([0.4, -0.2, 0.0])))
    # 0.75 * 0.102 + 0 * 0.00825 + 0.25 * 0.051 = 0.08925
    assert team.rules.q[1][0] == pytest.approx(0.08925)


def test_wss_runs_only_every_share_every_trials():
    team = make("private", n=2, share_every=2)
    team.learn(0, 1, 0, 0.2, 0)
    team.learn(1, 1, 0, -0.2, 0)
    team.end_trial(1)  # 1 % 2 != 0: no sharing
    assert team.tables[1][1][0] == pytest.approx(DOWN)
    assert team.tables[0][1][0] == pytest.approx(UP)
    team.end_trial(2)  # e = [0.2, -0.2] from the past trial: robot 1 takes half
    assert team.tables[1][1][0] == pytest.approx(0.0)
    assert team.tables[0][1][0] == pytest.approx(UP)


def test_no_wss_when_switched_off_or_under_a_shared_table():
    team = make("private", n=2, wss=False)
    team.learn(0, 1, 0, 0.2, 0)
    team.learn(1, 1, 0, -0.2, 0)
    team.end_trial(1)
    assert team.tables[1][1][0] == pytest.approx(DOWN)
    shared = make("shared", n=2, wss=True)
    shared.learn(0, 1, 0, 0.2, 0)
    shared.end_trial(1)
    assert shared.tables == [{}, {}]
    assert shared.rules.q[1][0] == pytest.approx(UP)


def test_equal_expertise_shares_nothing():
    team = make("private", n=2)
    team.learn(0, 1, 0, 0.2, 0)
    team.learn(1, 1, 1, 0.2, 0)
    team.end_trial(1)  # e = [0.2, 0.2]: identity
    assert team.tables[0] == {1: pytest.approx([UP, 0, 0, 0, 0, 0, 0, 0])}
    assert team.tables[1] == {1: pytest.approx([0, UP, 0, 0, 0, 0, 0, 0])}
