"""SuperSuit's wrappers on the models' default environments, checked by PettingZoo's tests.

Each wrapper refused the old ``MultiBinary`` observations; with ``Box(0, 1, (n,), int8)`` every
one wraps both models' environments, and the wrapped result passes PettingZoo's API tests.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo", reason="needs the marl extra")
supersuit = pytest.importorskip("supersuit", reason="needs supersuit (the dev extra)")

from pettingzoo.test import api_test, parallel_api_test  # noqa: E402

from models.foraging import env as foraging_env  # noqa: E402
from models.pursuit import env as pursuit_env  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning", "ignore::DeprecationWarning")

#: Every wrapper that refused MultiBinary observations: name -> how it wraps an environment.
WRAPPERS = {
    "black_death_v3": supersuit.black_death_v3,
    "pad_observations_v0": supersuit.pad_observations_v0,
    "agent_indicator_v0": lambda e: supersuit.agent_indicator_v0(e, type_only=False),
    "frame_stack_v1": lambda e: supersuit.frame_stack_v1(e, 3),
    "dtype_v0": lambda e: supersuit.dtype_v0(e, np.float32),
    "flatten_v0": supersuit.flatten_v0,
    "normalize_obs_v0": lambda e: supersuit.normalize_obs_v0(
        supersuit.dtype_v0(e, np.float32), env_min=-1.0, env_max=1.0
    ),
}
#: The wrappers that take the AEC form too (black_death is a parallel wrapper only).
AEC_WRAPPERS = [name for name in WRAPPERS if name != "black_death_v3"]
MODELS = {
    "pursuit": (pursuit_env, {"max_trial_steps": 60}),
    "foraging": (foraging_env, {"n_robots": 6, "max_trial_steps": 60}),
}


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize("wrapper", list(WRAPPERS))
def test_every_wrapper_takes_the_default_parallel_env(model: str, wrapper: str) -> None:
    module, params = MODELS[model]
    wrapped = WRAPPERS[wrapper](module.parallel_env(**params))
    parallel_api_test(wrapped, num_cycles=200)
    observations, _ = wrapped.reset(seed=3)
    agent = wrapped.possible_agents[0]
    assert observations[agent] in wrapped.observation_space(agent)


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize("wrapper", AEC_WRAPPERS)
def test_every_wrapper_takes_the_default_aec_env(model: str, wrapper: str) -> None:
    module, params = MODELS[model]
    api_test(WRAPPERS[wrapper](module.env(**params)), num_cycles=100)


def test_the_wrapped_observations_are_the_envs_bits() -> None:
    raw = pursuit_env.parallel_env(max_trial_steps=20)
    wrapped = supersuit.frame_stack_v1(
        supersuit.dtype_v0(pursuit_env.parallel_env(), np.float32), 2
    )
    a, _ = raw.reset(seed=5)
    b, _ = wrapped.reset(seed=5)
    for agent in raw.possible_agents:
        assert b[agent].shape == (16,)
        assert np.array_equal(b[agent][..., -8:].ravel(), a[agent].astype(np.float32))
