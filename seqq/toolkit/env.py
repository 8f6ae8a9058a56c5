"""A toolkit model as a PettingZoo ``ParallelEnv``: other people's learners on seqq's tasks.

:class:`ModelParallelEnv` wraps any :class:`~seqq.toolkit.model.LearningModel`. One episode is
one trial: ``reset(seed=...)`` builds the model (``n_trials=1``), which places everything;
``step(actions)`` makes every agent perform its action, in index order, instead of the action
its rule would choose; nothing is learned by seqq's learner.

By default (the hooks below, as ``models/foraging/env.py`` uses them):

- **Agents**: ``robot_0 .. robot_{n-1}``, the model's robots in the order they act.
- **Observation**: the robot's state bits (:meth:`~seqq.toolkit.robot.LearningRobot.observe`),
  bit k at index k, as int8 in ``Box(0, 1, (n_state_bits,), int8)``, the space most wrappers
  (SuperSuit's among them) expect; ``obs_space="multibinary"`` declares the same bits as
  ``MultiBinary(n_state_bits)`` (a key with more bits is an error). Observing may
  record targets in K, as it does in the model.
- **Action**: ``Discrete(n_actions)``.
- **Reward**: the robot's own :meth:`~seqq.toolkit.robot.LearningRobot.reward`.
- **Termination**: when the model's :meth:`~seqq.toolkit.model.LearningModel.trial_done` says
  the task is done; **truncation** after ``max_trial_steps`` steps. Either ends the episode for
  every agent.
- **State** (:meth:`~ModelParallelEnv.state`, for a centralised critic such as MAPPO's or
  QMIX's mixer): every agent's last observation side by side, agent after agent, in
  ``state_space``, ``Box(0, 1, (n_agents * n_state_bits,), int8)``. Reading it changes
  nothing: the episode goes on as it would without.
- The spaces are built once: the same objects on every call. Every model parameter passes
  through, with the model's own validation and one-line errors.

A model's environment that needs more subclasses :class:`ModelParallelEnv` and overrides the
hooks: :attr:`~ModelParallelEnv.AGENT_NAME`, :attr:`~ModelParallelEnv.OPTIONS` (the
environment's own parameters, checked like the model's), :attr:`~ModelParallelEnv.RENDER_MODES`
and :meth:`~ModelParallelEnv.draw`, :meth:`~ModelParallelEnv.make_observation_space`,
:meth:`~ModelParallelEnv.observe` (every agent's observation, one row each),
:meth:`~ModelParallelEnv.play` (one step with the actions injected: the rewards and the next
observations), and :meth:`~ModelParallelEnv.make_state_space` with
:meth:`~ModelParallelEnv.global_state` (a state of the task's own). ``models/pursuit/env.py``
does, to run on the compiled engine and to give the robots' places as the state.

A model's module gives the PettingZoo constructors with :func:`constructors`:
``parallel_env(**params)`` and ``env(**params)`` (the AEC form, through PettingZoo's own
conversion).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

try:
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
    from pettingzoo.utils import parallel_to_aec
except ImportError:  # pragma: no cover - depends on the environment
    raise ImportError(
        'seqq.toolkit.env needs PettingZoo 1.26 or later: pip install "seqq[marl]"'
    ) from None

from seqq.lifetime import release_model
from seqq.mesa_compat import count_steps
from seqq.params import Param, check_values
from seqq.toolkit.model import LearningModel

__all__ = ["OPTIONS", "ModelParallelEnv", "bits_space", "constructors"]

#: Parameters the environment sets itself.
ENV_SET = ("seed", "n_trials")
#: Values of the ``obs_space`` option.
OBS_SPACES = ("box", "multibinary")

#: The options every model's environment has, besides the model's parameters.
OPTIONS: dict[str, Param] = {
    "obs_space": Param(
        "obs_space",
        str,
        "box",
        "the observations' space: Box(0, 1, (n,), int8), or MultiBinary(n) (the same bits)",
        choices=OBS_SPACES,
    ),
}


def bits_space(n: int, kind: str) -> spaces.Space:
    """The space of ``n`` observation bits: ``Box(0, 1, (n,), int8)`` or ``MultiBinary(n)``."""
    if kind == "multibinary":
        return spaces.MultiBinary(n)
    return spaces.Box(0, 1, (n,), np.int8)


class ModelParallelEnv(ParallelEnv):
    """A PettingZoo ParallelEnv over one trial of a toolkit model.

    Args:
        model_cls: A :class:`~seqq.toolkit.model.LearningModel` subclass.
        render_mode: None, or one of :attr:`RENDER_MODES` (none by default).
        **params: The model's parameters (all but ``seed`` and ``n_trials``, which the
            environment sets) and the environment's :attr:`OPTIONS`; checked now, so a bad
            value fails here.

    Attributes:
        model: The model of the current episode (None before :meth:`reset`).
        options: The environment's options, checked, defaults filled in.
        params: The model's parameters as given.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": [], "is_parallelizable": True}
    #: Agent ``k`` is named ``f"{AGENT_NAME}_{k}"``.
    AGENT_NAME: ClassVar[str] = "robot"
    #: The environment's own parameters (not the model's), checked like the model's; a
    #: subclass adds its own to :data:`OPTIONS` (``{**OPTIONS, ...}``).
    OPTIONS: ClassVar[dict[str, Param]] = OPTIONS
    #: The values of ``render_mode`` that :meth:`render` serves (with :meth:`draw`).
    RENDER_MODES: ClassVar[tuple[str, ...]] = ()

    def __init__(
        self, model_cls: type[LearningModel], render_mode: str | None = None, **params: Any
    ) -> None:
        if render_mode is not None and render_mode not in self.RENDER_MODES:
            allowed = ", ".join(repr(m) for m in (None, *self.RENDER_MODES))
            raise ValueError(
                f"render_mode must be one of {allowed}, actual value: {render_mode!r}"
            )
        for name in ENV_SET:
            if name in params:
                raise TypeError(
                    f"{name} is set by the environment (reset(seed=...)); leave it out"
                )
        known = [n for n in model_cls.PARAMETERS if n not in ENV_SET] + list(self.OPTIONS)
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise TypeError(
                f"unknown parameter {unknown[0]!r}; known parameters: {', '.join(known)}"
            )
        self.options = check_values(
            self.OPTIONS, {k: params.pop(k) for k in self.OPTIONS if k in params}
        )
        self.model_cls = model_cls
        self.params = params
        self.render_mode = render_mode
        name = model_cls.__name__.removesuffix("Model").lower()
        self.metadata = {
            **type(self).metadata,
            "render_modes": list(self.RENDER_MODES),
            "name": f"{name}_v0",
        }
        probe = model_cls(**params, n_trials=1, seed=0)  # validates, and sizes the spaces
        self.possible_agents = [f"{self.AGENT_NAME}_{i}" for i in range(len(probe.robots))]
        self._observation_space = self.make_observation_space(probe)
        self._action_space = spaces.Discrete(probe.knowledge.rules.n_actions)
        self._n_actions = probe.knowledge.rules.n_actions
        #: The space of :meth:`state` (PettingZoo's attribute), built once.
        self.state_space = self.make_state_space(probe)
        release_model(probe)
        self.model: LearningModel | None = None
        self.agents: list[str] = []
        self._observations: np.ndarray | None = None

    # -- the hooks -------------------------------------------------------------------------
    def make_observation_space(self, model: LearningModel) -> spaces.Space:
        """The observation space, built once: the state bits (:func:`bits_space`)."""
        self._width = model.knowledge.rules.n_sectors
        return bits_space(self._width, self.options["obs_space"])

    def observe(self, model: LearningModel) -> np.ndarray:
        """Every agent's observation, row ``k`` for agent ``k`` (a new array each call).

        By default each robot's state bits, bit k at index k, as int8.
        """
        keys = np.fromiter(
            (robot.observe() for robot in model.robots), np.int64, len(model.robots)
        )
        n = self._width
        if keys.size and (keys.min() < 0 or keys.max() >> n):
            bad = int(keys[(keys < 0) | (keys >> n > 0)][0])
            raise ValueError(
                f"observe() must return a state key in [0, {(1 << n) - 1}] (n_state_bits={n}), "
                f"actual value: {bad}"
            )
        bits = np.arange(n)
        return ((keys[:, None] >> bits) & 1).astype(np.int8)

    def play(self, model: LearningModel, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One step with agent ``k`` performing ``actions[k]``: ``(observations, rewards)``.

        By default each robot performs its action and earns its reward, in index order, then
        the model's :meth:`~seqq.toolkit.model.LearningModel.after_robots` runs and
        ``trial_step`` counts on. ``model.steps`` is already counted.
        """
        rewards = np.empty(len(actions))
        for k, (robot, action) in enumerate(zip(model.robots, actions.tolist(), strict=True)):
            robot.action = action
            robot.perform(action)
            rewards[k] = robot.reward()
        model.after_robots()
        model.trial_step += 1
        return self.observe(model), rewards

    def make_state_space(self, model: LearningModel) -> spaces.Space:
        """The space of :meth:`state`, built once (``model``: a probe, as just built).

        By default every agent's observation bits side by side:
        ``Box(0, 1, (n_agents * n_bits,), int8)``. A subclass whose :meth:`global_state`
        gives a state of its own returns that state's space.
        """
        return spaces.Box(0, 1, (len(self.possible_agents) * self._width,), np.int8)

    def global_state(self, model: LearningModel) -> np.ndarray | None:
        """The task's own global state now, in :meth:`make_state_space`'s space; or None.

        None (the default): :meth:`state` gives the agents' last observations side by side.
        It must change nothing (no sensing that records targets, no random numbers), so that
        an episode is the same whether or not a trainer reads the state.
        """
        return None

    def draw(self, model: LearningModel) -> np.ndarray:
        """The picture of ``render_mode="rgb_array"``: an ``(H, W, 3)`` uint8 array."""
        raise NotImplementedError(f"{type(self).__name__} draws nothing")

    # -- PettingZoo's API ------------------------------------------------------------------
    def state(self) -> np.ndarray:
        """The global state of the current step, for a centralised critic (a new array).

        :meth:`global_state`, or by default every agent's last observation (those ``reset``
        or ``step`` returned), agent after agent, as one row. After the episode's end, the
        state of its last step.

        Raises:
            RuntimeError: Before :meth:`reset`, or after :meth:`close`.
        """
        model = self.model
        if model is None or self._observations is None:
            raise RuntimeError("state() before reset(), or after close()")
        own = self.global_state(model)
        if own is not None:
            return own
        return self._observations.reshape(-1).copy()

    def observation_space(self, agent: str) -> spaces.Space:
        """The observation space, the same object on every call."""
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        """``Discrete(n_actions)``, the same object on every call."""
        return self._action_space

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Start an episode: a new model (one trial) seeded with ``seed``.

        Without a seed after an episode, the model's next trial instead, as the model runs
        its trials: everything placed anew by the model's generator, which goes on from
        where it stood (Gymnasium's convention for ``reset()`` without a seed). So the
        episodes after ``reset(seed=s)`` follow from ``s`` too. Without a seed at first, a
        model with a random seed.
        """
        model = self.model
        if seed is None and model is not None:
            model._start_trial()
        else:
            if model is not None:
                release_model(model)  # Mesa 3.3 would keep every episode's model (seqq.lifetime)
            self.model = model = self.model_cls(**self.params, n_trials=1, seed=seed)
        self.agents = names = list(self.possible_agents)
        self._observations = observations = self.observe(model)
        return dict(zip(names, observations, strict=True)), {a: {} for a in names}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        """Every live agent performs its action, in index order; one model step passes.

        After the episode's end, a step without actions returns empty dicts (as PettingZoo's
        own conversions do; SuperSuit's ``black_death`` steps so once more).
        """
        model = self.model
        if model is not None and not self.agents and not actions:
            return {}, {}, {}, {}, {}
        if model is None or not self.agents:
            raise RuntimeError("step() before reset(), or after the episode ended")
        names = self.possible_agents
        try:
            values = [actions[name] for name in names]
        except KeyError as missing:
            raise ValueError(
                f"actions must hold an action for every agent, missing: {missing.args[0]!r}"
            ) from None
        except TypeError:
            raise TypeError(
                f"actions must be a dict of agent name to action, actual value: {actions!r}"
            ) from None
        if len(actions) != len(names):  # more keys than agents: one is no agent of this env
            extra = next(key for key in actions if key not in set(names))
            raise ValueError(
                f"actions must name this environment's agents ({names[0]} .. {names[-1]}), "
                f"actual key: {extra!r}"
            )
        n_actions = self._n_actions
        given = _integer_actions(values)
        if given is None or given.view(np.uint64).max() >= n_actions:  # -1 is huge unsigned
            _bad_action(names, values, n_actions)
        count_steps(model, 1)  # first, as Mesa's Model.step counts it
        observations, rewards = self.play(model, given)
        self._observations = observations
        done = bool(model.trial_done())
        truncated = not done and model.trial_step >= model.max_trial_steps
        result = (
            dict(zip(names, observations, strict=True)),
            dict(zip(names, rewards.tolist(), strict=True)),
            dict.fromkeys(names, done),
            dict.fromkeys(names, truncated),
            {name: {} for name in names},
        )
        if done or truncated:
            self.agents = []
        return result

    def render(self) -> np.ndarray | None:
        """The current picture under ``render_mode="rgb_array"`` (:meth:`draw`); else None."""
        if self.render_mode is None or self.model is None:
            return None
        return self.draw(self.model)

    def close(self) -> None:
        """Drop the model."""
        if self.model is not None:
            release_model(self.model)
        self.model = None
        self._observations = None


#: The types of an action that :func:`_integer_actions` takes without looking further.
_INTEGER_TYPES = frozenset(
    {int, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64}
    | {np.intc, np.uintc, np.longlong, np.ulonglong}
)


def _integer_actions(values: list) -> np.ndarray | None:
    """The actions as int64, one per agent; None unless every one is an integer, not a bool.

    An integer is Python's or numpy's, or a 0-d integer array (what a policy's batch gives
    row by row); a float, even 2.0, is refused rather than truncated.
    """
    try:
        if _INTEGER_TYPES.issuperset(map(type, values)):
            return np.fromiter(values, np.int64, len(values))
        given = np.asarray(values)
    except (ValueError, OverflowError):  # arrays of different shapes; beyond int64
        return None
    if given.dtype.kind not in "iu" or given.shape != (len(values),):
        return None
    if any(v.__class__ is bool or v.__class__ is np.bool_ for v in values):
        return None  # a bool among ints is upcast silently
    return given.astype(np.int64, copy=False)


def _bad_action(names: Sequence[str], values: list, n_actions: int) -> None:
    """Raise the one-line error of the first agent whose action is not in ``0 .. n - 1``."""
    for name, value in zip(names, values, strict=True):
        is_int = isinstance(value, (int, np.integer)) or (
            isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iu"
        )
        if not is_int or isinstance(value, (bool, np.bool_)):
            raise TypeError(
                f"action of {name} must be an integer in [0, {n_actions - 1}], actual value: "
                f"{value!r} ({type(value).__name__})"
            )
        if not 0 <= value < n_actions:
            raise ValueError(
                f"action of {name} must be an integer in [0, {n_actions - 1}], "
                f"actual value: {value!r}"
            )


def constructors(
    model_cls: type[LearningModel], env_cls: type[ModelParallelEnv] = ModelParallelEnv
) -> tuple[Callable[..., ModelParallelEnv], Callable[..., Any]]:
    """PettingZoo's module-level constructors for a model: ``(parallel_env, env)``.

    Args:
        model_cls: The model.
        env_cls: The environment class (:class:`ModelParallelEnv` or a subclass with hooks).
    """

    def parallel_env(**params: Any) -> ModelParallelEnv:
        return env_cls(model_cls, **params)

    def env(**params: Any) -> Any:
        return parallel_to_aec(parallel_env(**params))

    parallel_env.__doc__ = f"{model_cls.__name__} as a PettingZoo ParallelEnv (one trial)."
    env.__doc__ = f"{model_cls.__name__} as a PettingZoo AEC env (parallel_to_aec)."
    return parallel_env, env
