"""The compiled step of the vector environment: many copies of the pursuit task in one call.

:func:`vector_step` steps every copy of :class:`models.pursuit.vector.PursuitVectorEnv` by the
same compiled functions as :func:`models.pursuit.kernel.env_step` (one step of the
environment, then the observations), copies side by side on numba's threads, and starts the
next episode of a copy whose episode ended (:func:`new_episode`), as
:class:`~seqq.toolkit.env.ModelParallelEnv`'s ``reset()`` without a seed does on the model.

Each copy draws its random numbers from its own PCG64 generator, numpy's default, stepped here
(:func:`next_double`) from the state that ``numpy.random.default_rng(seed)`` starts with: the
same numbers, in the same order, as the model's ``rng``. The copies share nothing they write,
so the bits do not depend on the number of threads.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from models.pursuit import kernel
from models.pursuit.kernel import (
    C_K_NEXT,
    C_K_SIZE,
    C_MOVES,
    C_SURROUNDED,
    C_TRIAL_STEP,
    I_EGO,
    I_MAX_TRIAL_STEPS,
    I_PRED,
    I_PREY,
    I_USE_K,
    K_IN,
    L_STAMP,
    R_CELL,
    R_GOAL,
    R_HEADING,
    TWO_PI,
    World,
    _by_ref,
    _deref,
    _sincos,
)  # fmt: skip

__all__ = ["next_double", "states", "vector_step"]

#: PCG64's multiplier (numpy's ``PCG_DEFAULT_MULTIPLIER_128``), high and low 64 bits.
PCG_MULTIPLIER = (2549297995355413924 << 64) | 4865540595714422341
#: Tries for one robot's place, as :meth:`seqq.arena.Arena.place_randomly` makes them.
MAX_ATTEMPTS = 1000
#: Statuses of a copy after :func:`vector_step`: its episode goes on, it ended by termination
#: or by truncation (the next has started), or the next episode's robots found no place.
OK, TERMINATED, TRUNCATED, UNPLACED = 0, 1, 2, 3

_jit = numba.njit(cache=True, nogil=True, _nrt=False)


@intrinsic
def _pcg64_next(typingctx, state):
    """PCG64's next 64 bits (numpy's ``pcg64_next64``); ``state``: four uint64.

    ``state`` holds the 128-bit state and increment, high word first; the state steps
    (``state * multiplier + increment``, modulo 2 ** 128) and the output is the XSL-RR of the
    new state: ``high ^ low`` rotated right by ``high >> 58``.
    """
    if not (isinstance(state, types.Array) and state.dtype == types.uint64 and state.ndim == 1):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(state)(context, builder, value=args[0])
        i64, i128 = ir.IntType(64), ir.IntType(128)

        def at(k: int) -> ir.Value:
            index = context.get_constant(types.intp, k)
            return cgutils.get_item_pointer(context, builder, state, ary, [index])

        def wide(k: int) -> ir.Value:
            high = builder.zext(builder.load(at(k)), i128)
            low = builder.zext(builder.load(at(k + 1)), i128)
            return builder.or_(builder.shl(high, ir.Constant(i128, 64)), low)

        s = builder.add(builder.mul(wide(0), ir.Constant(i128, PCG_MULTIPLIER)), wide(2))
        high = builder.trunc(builder.lshr(s, ir.Constant(i128, 64)), i64)
        low = builder.trunc(s, i64)
        builder.store(high, at(0))
        builder.store(low, at(1))
        x = builder.xor(high, low)
        rot = builder.lshr(high, ir.Constant(i64, 58))
        left = builder.and_(builder.neg(rot), ir.Constant(i64, 63))
        return builder.or_(builder.lshr(x, rot), builder.shl(x, left))

    return types.uint64(state), codegen


@_jit
def next_double(state):
    """``Generator.random()`` of numpy's PCG64: 53 random bits, in ``[0, 1)``."""
    return (_pcg64_next(state) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


def pcg64_state(seed: int) -> np.ndarray:
    """The four words of :func:`next_double`'s state for ``numpy.random.default_rng(seed)``."""
    inner = np.random.default_rng(seed).bit_generator.state["state"]
    mask = (1 << 64) - 1
    words = [inner["state"] >> 64, inner["state"] & mask, inner["inc"] >> 64, inner["inc"] & mask]
    return np.array(words, dtype=np.uint64)


@_jit
def new_episode(world, rng, obs, with_target):
    """The next episode of one copy, as ``ModelParallelEnv.reset()`` runs it on the model.

    The model's next trial (``LearningModel._start_trial`` and ``PursuitModel.place``): K
    emptied, no predator heading for a target, every robot placed by
    :meth:`seqq.arena.Arena.place_randomly`'s rejection sampling (two numbers per attempt)
    and given a heading (``rng.uniform(0, 2 pi)`` for each, kept with ``frame="egocentric"``),
    every prey free; then what ``FastEngine.push`` resets (the cell stamps and the move count,
    the preys' cached masks) and the first observations. Returns False when a robot found no
    place in :data:`MAX_ATTEMPTS` attempts.
    """
    w = _deref(world)
    robot_floats, robot_ints = w.robot_floats, w.robot_ints
    cell_lists, robot_links, target_fields, cnt = (
        w.cell_lists,
        w.robot_links,
        w.target_fields,
        w.cnt,
    )
    float_params, int_params = w.float_params, w.int_params
    n_pred = int_params[I_PRED]
    n = n_pred + int_params[I_PREY]
    target_fields[:, K_IN] = 0
    cnt[C_K_NEXT] = 0
    cnt[C_K_SIZE] = 0
    kernel.k_reindex(
        w.target_xy, target_fields, w.target_index, w.claims, float_params, int_params
    )
    for i in range(n_pred):
        robot_ints[i, R_GOAL] = -1
    cell_lists[:, :] = -1
    robot_links[:, :] = -1
    robot_ints[:, R_CELL] = -1
    width = float_params[kernel.F_WIDTH]
    height = float_params[kernel.F_HEIGHT]
    d = float_params[kernel.F_MIN_DIST]
    for i in range(n):
        placed = False
        for _ in range(MAX_ATTEMPTS):
            x = next_double(rng) * width
            y = next_double(rng) * height
            if kernel.is_free(world, x, y, d, i):
                kernel.set_position(world, i, x, y)
                placed = True
                break
        if not placed:
            return False
    ego = int_params[I_EGO] != 0
    for i in range(n):
        heading = 0.0 + TWO_PI * next_double(rng)
        robot_floats[i, R_HEADING] = heading if ego else 0.0
    w.free[:] = True
    cell_lists[:, L_STAMP] = 0
    cnt[C_MOVES] = 0
    cnt[C_SURROUNDED] = 0
    cnt[C_TRIAL_STEP] = 0
    w.prey_masks[:, 0] = -1
    observe(world, obs, with_target)
    return True


@_jit
def observe(world, obs, with_target):
    """:func:`models.pursuit.kernel.observe_all`, and each predator's state from its bits.

    The state is what :func:`models.pursuit.kernel.perceive` would find before the next move
    (see :data:`models.pursuit.kernel.SENSED`).
    """
    w = _deref(world)
    robot_ints, int_params = w.robot_ints, w.int_params
    kernel.observe_all(world, obs, with_target, False)  # no one reads the copies' seen
    n = int_params[kernel.I_SECTORS]
    for i in range(int_params[I_PRED]):
        key = 0
        for b in range(n):
            key |= np.int64(obs[i, b]) << b
        robot_ints[i, kernel.R_STATE] = key


@_jit
def copy_step(world, rng, uniforms, actions, rewards, obs, final_obs, team_reward, with_target):
    """One step of one copy, and its next episode when this one ended. Returns its status.

    The step draws one uniform number per robot, as the environment's step does on the
    model. When the episode ended, ``final_obs`` gets its last observations and ``obs`` the
    next episode's first.
    """
    w = _deref(world)
    cnt, int_params = w.cnt, w.int_params
    for j in range(uniforms.size):
        uniforms[j] = next_double(rng)
    sensing = kernel.SENSE_ONLY if int_params[I_USE_K] else kernel.SENSED
    kernel.play_given(world, actions, uniforms, rewards, team_reward, sensing)
    observe(world, obs, with_target)
    if cnt[C_SURROUNDED] == int_params[I_PREY]:
        status = TERMINATED
    elif cnt[C_TRIAL_STEP] >= int_params[I_MAX_TRIAL_STEPS]:
        status = TRUNCATED
    else:
        return OK
    for i in range(obs.shape[0]):
        for b in range(obs.shape[1]):
            final_obs[i, b] = obs[i, b]
    if not new_episode(world, rng, obs, with_target):
        return UNPLACED
    return status


@numba.njit(cache=True, nogil=True, parallel=True)
def vector_step(
    play, actions, rewards, obs, final_obs, status, rng, uniforms, team_reward, with_target,
    pos, robot_floats, robot_ints, cell_lists, robot_links, target_xy, target_fields,
    target_index, offset_floors, free, claims, taken, rule_index, rule_keys, rule_q, rule_uses,
    hash_keys, hash_slots, slot_key, rows, learner_floats, approach_dirs, cnt, float_params,
    int_params, near, prey_rays, prey_cached_at, prey_masks, scratch, seen,
):  # fmt: skip
    """Step every copy (``play``), or start every copy's episode (``play`` False).

    Copy ``c`` is row ``c`` of every per-copy array (``actions``, ``rewards``, ``obs`` and
    ``final_obs`` by predator in the copy, the state of :data:`models.pursuit.kernel.World`
    but the arrays of R and of the learner's tables, which the environment does not use and
    the copies share unwritten, and the constants ``offset_floors``, ``approach_dirs``,
    ``float_params`` and ``int_params``). ``status[c]`` gets the copy's status (:data:`OK`,
    :data:`TERMINATED`, :data:`TRUNCATED` or :data:`UNPLACED`).
    """
    for c in numba.prange(pos.shape[0]):
        world = _by_ref(
            World(
                pos[c], robot_floats[c], robot_ints[c], cell_lists[c], robot_links[c],
                target_xy[c], target_fields[c], target_index[c], offset_floors, free[c],
                claims[c], taken[c], rule_index, rule_keys, rule_q, rule_uses, hash_keys,
                hash_slots, slot_key, rows, learner_floats, approach_dirs, cnt[c],
                float_params, int_params, near[c], prey_rays[c], prey_cached_at[c],
                prey_masks[c], scratch[c], seen[c],
            )
        )  # fmt: skip
        if play:
            status[c] = copy_step(
                world, rng[c], uniforms[c], actions[c], rewards[c], obs[c], final_obs[c],
                team_reward, with_target,
            )  # fmt: skip
        else:
            status[c] = OK if new_episode(world, rng[c], obs[c], with_target) else UNPLACED


@_jit
def states(pos, robot_floats, free, width, height, egocentric, out):
    """Every copy's ``PursuitParallelEnv.global_state``, row ``c`` of ``out`` for copy ``c``.

    The same floats: ``x / width`` and ``y / height`` of every robot, then (``egocentric``)
    the cosine and sine of its heading (:mod:`seqq.fpmath`'s, compiled), then 1.0 for each
    surrounded prey; each rounded once to float32.
    """
    n = pos.shape[1]
    for c in range(pos.shape[0]):
        k = 0
        for i in range(n):
            out[c, k] = pos[c, i, 0] / width
            out[c, k + 1] = pos[c, i, 1] / height
            k += 2
        if egocentric:
            for i in range(n):
                s, co = _sincos(robot_floats[c, i, R_HEADING])
                out[c, k] = co
                out[c, k + 1] = s
                k += 2
        for p in range(free.shape[1]):
            out[c, k] = 0.0 if free[c, p] else 1.0
            k += 1
