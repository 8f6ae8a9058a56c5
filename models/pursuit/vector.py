"""The pursuit task's vector environment: ``num_envs`` copies stepped in one compiled call.

    from models.pursuit.env import vector_env
    venv = vector_env(1024, max_trial_steps=200)
    observations, infos = venv.reset(seed=1)          # (1024 * 20, 8) int8
    observations, rewards, terminations, truncations, infos = venv.step(actions)

The interface is :class:`seqq.toolkit.vector.ModelVectorEnv`'s (one row per agent of every
copy, automatic reset, the terminal observation in the infos, copy ``i`` seeded ``seed + i``);
every copy is the same episode, bit for bit, as ``parallel_env(**params)`` after
``reset(seed=that copy's seed)`` with the same actions, and the copies' next episodes are that
environment's ``reset()`` without a seed. :func:`models.pursuit.vector_kernel.vector_step`
steps them all, on numba's threads (``num_threads``), with the same bits on any number.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from models.pursuit import kernel, vector_kernel
from models.pursuit.fast import after_call, before_first_call
from models.pursuit.model import PursuitModel
from models.pursuit.parallel import PursuitParallelEnv
from seqq.arena import PlacementError
from seqq.lifetime import release_model
from seqq.toolkit.vector import ModelVectorEnv, check_num_envs, check_vector_params

__all__ = ["SHARED", "PursuitVectorEnv"]

#: The arrays of :data:`models.pursuit.kernel.World` that every copy shares: constants, and
#: R's and the tables' arrays, which the environment's step does not use.
SHARED = (
    "offset_floors", "approach_dirs", "float_params", "int_params", "rule_index", "rule_keys",
    "rule_q", "rule_uses", "hash_keys", "hash_slots", "slot_key", "rows", "learner_floats",
)  # fmt: skip


class PursuitVectorEnv(ModelVectorEnv):
    """``num_envs`` copies of the pursuit environment in one compiled call (see the module).

    Args:
        num_envs: How many copies (at least 1).
        num_threads: numba threads to step them on (default None: numba's setting, every
            core unless ``NUMBA_NUM_THREADS`` says otherwise).
        **params: ``parallel_env``'s parameters and options (the model's, ``obs_space``,
            ``observe_target``, ``team_reward``), checked as it checks them; ``engine`` may
            only be ``"auto"`` or ``"fast"``: the copies always run compiled.
    """

    def __init__(self, num_envs: int, *, num_threads: int | None = None, **params: Any) -> None:
        self.num_envs = check_num_envs(num_envs)
        check_vector_params(params)
        if params.get("engine", "auto") not in ("auto", "fast"):
            raise ValueError(
                "engine must be 'auto' or 'fast' (the vector environment runs compiled), "
                f"actual value: {params['engine']!r}"
            )
        if num_threads is not None:
            limit = numba.config.NUMBA_NUM_THREADS
            if isinstance(num_threads, bool) or not isinstance(num_threads, int):
                raise TypeError(
                    f"num_threads must be an integer in [1, {limit}] or None, "
                    f"actual value: {num_threads!r}"
                )
            if not 1 <= num_threads <= limit:
                raise ValueError(
                    f"num_threads must be an integer in [1, {limit}] or None, "
                    f"actual value: {num_threads}"
                )
        self.num_threads = num_threads
        self.env = PursuitParallelEnv(PursuitModel, **params)  # checks every parameter
        self._describe(self.env)
        self.options = self.env.options
        self._template = _fresh_arrays(self.env)
        if not self.options["observe_target"]:
            # K changes no move, reward or end of the environment's episode, only the bits
            # of observe_target: without them the copies leave it out (the tests compare)
            self._template["int_params"][kernel.I_USE_K] = 0
        self._state = {
            name: value if name in SHARED else np.repeat(value[None], self.num_envs, axis=0)
            for name, value in self._template.items()
        }
        n = self._template["pos"].shape[0]
        width = self.observation_space.shape[0]
        e, p = self.num_envs, self.n_agents
        self._rng = np.zeros((e, 4), dtype=np.uint64)
        self._uniforms = np.zeros((e, n))
        self._obs = np.zeros((e, p, width), dtype=np.int8)
        self._final = np.zeros_like(self._obs)
        self._rewards = np.zeros((e, p))
        self._status = np.zeros(e, dtype=np.int64)
        # every argument of vector_step but the first two, built once: the copies' arrays
        # are written in place from here on
        self._args = (
            self._rewards, self._obs, self._final, self._status, self._rng, self._uniforms,
            self.options["team_reward"], self.options["observe_target"],
            *(self._state[name] for name in kernel.World._fields),
        )  # fmt: skip

    def reset_copies(self, seeds: list[int]) -> np.ndarray:
        """Every copy afresh, copy ``c`` as ``parallel_env`` after ``reset(seed=seeds[c])``."""
        for name, value in self._template.items():
            if name not in SHARED:
                self._state[name][:] = value
        for c, seed in enumerate(seeds):
            self._rng[c] = vector_kernel.pcg64_state(seed)
        self._call(False, np.zeros((self.num_envs, self.n_agents), dtype=np.int64))
        return self._obs.reshape(self.num_rows, -1).copy()

    def step_copies(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every copy's step in one call of :func:`~models.pursuit.vector_kernel.vector_step`."""
        self._call(True, actions)
        status = self._status
        return (
            self._obs.reshape(self.num_rows, -1).copy(),
            self._rewards.ravel().copy(),
            status == vector_kernel.TERMINATED,
            status == vector_kernel.TRUNCATED,
            self._final,
        )

    def states_of_copies(self) -> np.ndarray:
        """Every copy's state (``PursuitParallelEnv.global_state``) from the copies' arrays."""
        out = np.empty((self.num_envs, *self.state_space.shape), dtype=np.float32)
        model_params = self._template["float_params"]
        vector_kernel.states(
            self._state["pos"], self._state["robot_floats"], self._state["free"],
            float(model_params[kernel.F_WIDTH]), float(model_params[kernel.F_HEIGHT]),
            bool(self._template["int_params"][kernel.I_EGO]), out,
        )  # fmt: skip
        return out

    def _call(self, play: bool, actions: np.ndarray) -> None:
        step = vector_kernel.vector_step
        before_first_call(step, "step of the vector environment")
        restore = None
        if self.num_threads is not None:
            threads = numba.get_num_threads()
            if threads != self.num_threads:
                restore = threads
                numba.set_num_threads(self.num_threads)
        try:
            step(play, actions, *self._args)
        finally:
            if restore is not None:
                numba.set_num_threads(restore)
        after_call()
        if self._status.max() < vector_kernel.UNPLACED:  # the largest status
            return
        self._started = False
        copy = int(np.argmax(self._status == vector_kernel.UNPLACED))
        raise PlacementError(
            f"copy {copy}: a robot found no place in {vector_kernel.MAX_ATTEMPTS} attempts at "
            f"min_distance {self._template['float_params'][kernel.F_MIN_DIST]}; lower "
            "min_distance or the team sizes, or enlarge the arena (reset() starts again)"
        )

    def close(self) -> None:
        """Nothing to release (the copies are arrays); a ``step`` needs a ``reset`` again."""
        self._started = False
        self._closed = True


def _fresh_arrays(env: PursuitParallelEnv) -> dict[str, np.ndarray]:
    """The compiled engine's arrays of a new model, as its first step finds them.

    A model built with ``env``'s parameters, its arrays filled from its objects
    (``FastEngine.push``); only the positions of its robots, which every episode places
    anew, are its own.
    """
    # compiled unless the caller chose an engine (the table's default may be another one)
    model = PursuitModel(**{"engine": "fast", **env.params}, n_trials=1, seed=0)
    fast = model._fast
    if fast is None:
        release_model(model)
        raise ValueError(
            f"the vector environment runs compiled, and engine {model.engine!r} was chosen"
        )
    fast.push(model)
    arrays = dict(zip(kernel.World._fields, fast.world(), strict=True))
    arrays["pos"] = arrays["pos"][: fast.n]
    arrays = {name: np.ascontiguousarray(value).copy() for name, value in arrays.items()}
    release_model(model)
    return arrays
