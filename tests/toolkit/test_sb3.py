"""Stable-Baselines3 on the vector environments (runs where stable-baselines3 is installed)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo", reason="needs the marl extra")
pytest.importorskip("stable_baselines3", reason="needs stable-baselines3 (and torch)")

from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

from models.foraging.env import vector_env as foraging_vector_env
from models.pursuit.env import vector_env
from seqq.toolkit.vector import sb3_vec_env

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def test_the_adapter_keeps_sb3s_vecenv_contract() -> None:
    venv = sb3_vec_env(vector_env(3, n_predators=4, n_preys=2, max_trial_steps=5))
    assert venv.num_envs == 12
    venv.seed(7)
    first = venv.reset()
    assert first.shape == (12, 8) and first.dtype == np.int8
    again = sb3_vec_env(vector_env(3, n_predators=4, n_preys=2, max_trial_steps=5))
    again.seed(7)
    assert np.array_equal(again.reset(), first)  # seed() then reset(): copy i gets 7 + i
    for _ in range(5):
        _, rewards, dones, infos = venv.step(np.zeros(12, dtype=np.int64))
        assert rewards.shape == (12,) and dones.dtype == bool and len(infos) == 12
    assert dones.all()  # truncated at max_trial_steps, every copy
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert infos[5]["terminal_observation"].shape == (8,)


def test_the_adapter_warns_nothing_and_gives_every_row_a_dict_of_its_own() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # SB3 warns when render_mode is missing
        venv = sb3_vec_env(vector_env(2, n_predators=3, n_preys=1, max_trial_steps=50))
    venv.reset()
    _, _, _, infos = venv.step(np.zeros(6, dtype=np.int64))
    infos[0]["episode"] = {"r": 1.0}  # as VecMonitor writes into an ended row's info
    assert all(info == {} for info in infos[1:])


def test_ppo_trains_on_the_vector_environment() -> None:
    venv = VecMonitor(sb3_vec_env(vector_env(8, max_trial_steps=40)))
    venv.seed(0)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=1280, n_epochs=2, seed=0, verbose=0)
    model.learn(total_timesteps=3 * 32 * venv.num_envs)
    assert model.num_timesteps >= 3 * 32 * venv.num_envs
    assert len(model.ep_info_buffer) > 0  # episodes ended, were reset and reported
    actions, _ = model.predict(venv.reset(), deterministic=True)
    assert actions.shape == (venv.num_envs,)


def test_any_toolkit_model_trains_through_the_same_adapter() -> None:
    venv = sb3_vec_env(foraging_vector_env(2, n_robots=4, max_trial_steps=30))
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=64, n_epochs=1, seed=0, verbose=0)
    model.learn(total_timesteps=2 * 16 * venv.num_envs)
    assert model.num_timesteps >= 2 * 16 * venv.num_envs
