"""The compiled step of the pursuit model (``engine="fast"``), over plain arrays.

One call of :func:`run_steps` runs whole model steps: every predator senses, acts and learns
(section 4.3), the preys flee, the surround rule is applied, and the reporters of the step are
written. It does, float operation for float operation and random number for random number,
what the Mesa agents of :mod:`models.pursuit.agents` do with :mod:`seqq.arena`,
:mod:`seqq.guidance`, :mod:`seqq.learning` and :mod:`seqq.learners`, so that both engines give
the same trajectories, rules, Q-values and DataCollector rows
(``tests/pursuit/test_fast.py`` checks it). Four things make that exact:

- The sensing primitives of :mod:`seqq.sensing` are compiled from their own source, with
  ``math.hypot`` bound to (an inlined) :func:`cpython_hypot`, a copy of CPython's algorithm
  (numba's ``hypot`` is libm's, which differs in the last bit about once in 200 calls).
- Sine, cosine and arctangent are :mod:`seqq.fpmath`'s, compiled from its source too: the
  same floats as the Python code's, and on every CPU (the C library's are not).
- Squared distances are products on both sides, ``dx * dx + dy * dy``, never ``pow``.
- Python's ``min``/``max`` of two floats are spelled out (:func:`_min`, :func:`_max`), so that
  signed zeros come out as in CPython.

Speed comes from leaving out what the results do not need: reference counts (``_nrt=False``),
arguments (the phases get the arrays as one pointer to a :data:`World`), searches that the
knowledge base K does not need (see :func:`pick`), and calls of ``fmod``, ``frexp`` and
``ldexp`` whose results are exact in the cases met (:func:`_mod_two_pi`, :func:`_hypot`).

The robots' cell lists are linked lists that keep the order of Python's lists (append at the
end, remove in place), because the order in which a predator meets preys decides the order of
the knowledge base K, and so ties between targets.

The layout of the arrays is set by :class:`models.pursuit.fast.FastEngine`, which owns them.
"""

from __future__ import annotations

import hashlib
import math
import types as pytypes
from collections import namedtuple
from pathlib import Path

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from seqq import fpmath, learner_store, sensing
from seqq.learner_store import sample_action

__all__ = ["cpython_hypot", "run_steps"]

TWO_PI = 2.0 * math.pi
AXIS_TOLERANCE = 1e-12
#: How many predators ahead :func:`rule_weights` fetches their rows.
AHEAD = 8
#: Up to this many robots, the searches of a step that need no order (:func:`free_travel`,
#: :func:`neighbours`, :func:`observe` without K or ``seen``) look at every robot instead of
#: walking the cells: the same robots pass each test (the cells hold every robot that can),
#: and the lists' scattered heads cost more than a scan of the positions, which stay cached.
SCAN_ALL = 64
CONTACT_MARGIN = 1e-9
#: See :func:`free_travel`: a divide skipped where its quotient is surely above the move.
WALL_SLACK = 1.0 + 1e-9
_DBL_MIN = 2.2250738585072014e-308
_SPLIT = 134217729.0  # 2 ** 27 + 1, Veltkamp's splitter


def _drop_stale_cache() -> None:
    """Delete the compiled cache when this module, or a module it compiles in, changed since.

    Those are :mod:`seqq.sensing`, :mod:`seqq.fpmath` and :mod:`seqq.learner_store` (whose
    ``sample_action`` the kernel calls); and the cache of
    :mod:`models.pursuit.vector_kernel`, which compiles this module's functions into its own.
    numba checks only the source file of the function it caches. The kernel compiles the
    sensing primitives and the portable sine, cosine and arctangent into itself, so their
    files must count for its functions; and it
    compiles them with its own bindings (:func:`_compile_from`), cached beside their source as
    ``sensing.*`` and ``fpmath.*``, so this file must count for theirs.
    """
    folder = Path(__file__).with_name("__pycache__")
    theirs = Path(sensing.__file__).with_name("__pycache__")
    hasher = hashlib.sha256(Path(sensing.__file__).read_bytes())
    hasher.update(Path(fpmath.__file__).read_bytes())
    hasher.update(Path(learner_store.__file__).read_bytes())  # its sample_action
    hasher.update(Path(__file__).read_bytes())
    digest = hasher.hexdigest()
    stamp = folder / "kernel.sensing.sha256"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    try:
        for where, pattern in (
            (folder, "kernel.*.nb[ic]"),
            (theirs, "sensing.*.nb[ic]"),
            (theirs, "fpmath.*.nb[ic]"),
            (folder, "vector_kernel.*.nb[ic]"),  # compiled with this module's functions
        ):
            for path in where.glob(pattern):
                path.unlink()
        folder.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass  # a read-only install: numba then does not cache either


_drop_stale_cache()
#: The kernel's functions are compiled without numba's reference counting (``_nrt=False``):
#: every array they touch belongs to the caller, who holds it for the call, so the counts would
#: only cost a call of ``NRT_incref``/``NRT_decref`` at each use of an array (up to 40% of
#: the time of a step). Only the functions that allocate keep it (:data:`_jit_nrt`); it has to be
#: asked for explicitly, since callees inherit the caller's setting.
_jit = numba.njit(cache=True, nogil=True, _nrt=False)
_jit_nrt = numba.njit(cache=True, nogil=True, _nrt=True)
#: The smallest helpers are inlined into their callers. Inlining everything would remove the
#: remaining calls too, but makes numba compile for minutes.
_inline = numba.njit(cache=True, nogil=True, inline="always", _nrt=False)

# -- column layout, shared with models.pursuit.fast -------------------------------------------
# float_params: the model's float parameters, and the epsilon of the trial
F_WIDTH, F_HEIGHT, F_RADIUS, F_R2, F_MAX_STEP, F_PREY_STEP, F_MIN_DIST = range(7)
F_BODY, F_SECTOR_WIDTH, F_CELL, F_ALPHA, F_GAMMA, F_R_APPROACH, F_R_AWAY = range(7, 14)
F_EPSILON, F_KCELL = 14, 16  # 15 is free
N_FLOAT_PARAMS = 17
# int_params: the model's integer parameters and switches, and the size of the grid of K
I_PRED, I_PREY, I_SECTORS, I_NX, I_NY, I_TABLE, I_USE_K, I_SEQUENTIAL = range(8)
I_EGO, I_HULL, I_TTL, I_MAX_TRIAL_STEPS, I_MAX_RULES, I_KGX, I_KGY, I_KM = range(8, 16)
I_GUIDE_LIMIT = 16  # 0: no limit
N_INT_PARAMS = 17
# cnt: counters of the run, the trial and the step (the step's reporters among them)
C_S0, C_SEARCHING, C_SECTOR1, C_SECTOR4, C_RULES, C_K_NEXT, C_K_SIZE = range(7)
C_STEPS, C_TRIAL_STEP, C_HASH_USED, C_ROWS_USED, C_SURROUNDED, C_MOVES = range(7, 13)
#: No claim level below this one holds a target of K (see :func:`pick`).
C_K_LOW = 13
#: The claim level whose targets the grid of K holds (-1: none), the grid's coarsening and
#: how many targets it held when it was built (see :func:`k_grid`).
C_K_GRID, C_K_COARSE, C_K_BUILT = 14, 15, 16
N_CNT = 17
# cell_lists, one row per arena cell: head and tail of its list of robots (columns 0, 1) and
# of its list of preys (2, 3), and the cell's stamp (seqq.arena); robot_links, one row per
# robot: its next and previous member in the two lists
L_STAMP = 4
N_CELL_COLUMNS = 5
N_LINK_COLUMNS = 4
# robot_floats and robot_ints: each robot's fields (a prey uses the heading and the state)
R_HEADING, R_DIST, R_REWARD = range(3)
N_ROBOT_FLOATS = 3
R_STATE, R_RULE, R_ACTION, R_MODE, R_PREY, R_GOAL, R_CELL, R_SEEN = range(8)
N_ROBOT_INTS = 8
# target_xy, one row per prey: the position K holds for it; target_fields: whether it is in
# K, moving, seen at, order in K, and its place in target_index: grid cell, next and previous
# in that cell, next and previous in its claim level
K_IN, K_MOVING, K_SEEN, K_ORDER, K_CELL, K_GNEXT, K_GPREV, K_LNEXT, K_LPREV = range(9)
N_TARGET_FIELDS = 9
# predator modes
TRACKING, GUIDED, SEARCHING = 0, 1, 2
# tables
PRIVATE, SHARED, TEAM = 0, 1, 2
# out columns (the reporters the kernel computes)
O_TRIAL_STEP, O_SEARCHING, O_S0, O_SURROUNDED, O_RULES, O_TARGETS = range(6)
O_SECTOR1, O_SECTOR4, O_W1_A1, O_W1_A8, O_W4_A4, O_W4_A5 = range(6, 12)
N_OUT = 12
# statuses
ST_LIMIT, ST_ENDED, ST_GROW = 0, 1, 2


# -- the arrays, by reference -------------------------------------------------------------------
#: The arrays of :func:`run_steps`, which hands them to the phases of a step by one pointer
#: (:func:`_by_ref`): a call with k arrays would otherwise copy 7 to 9 words for each.
World = namedtuple(
    "World",
    "pos robot_floats robot_ints cell_lists robot_links target_xy target_fields target_index "
    "offset_floors free claims taken rule_index rule_keys rule_q rule_uses hash_keys hash_slots "
    "slot_key rows learner_floats approach_dirs cnt float_params int_params near prey_rays "
    "prey_cached_at prey_masks scratch seen",
)


@intrinsic
def _by_ref(typingctx, value):
    """A pointer to ``value``, which is stored in the caller's frame (alive for its call)."""

    def codegen(context, builder, signature, args):
        model = context.data_model_manager[value]
        data = model.as_data(builder, args[0])
        ptr = cgutils.alloca_once(builder, data.type)
        builder.store(data, ptr)
        return ptr

    return types.CPointer(value)(value), codegen


@intrinsic
def _deref(typingctx, ptr):
    """The value ``ptr`` points to (from :func:`_by_ref`)."""
    if not isinstance(ptr, types.CPointer):
        return None

    def codegen(context, builder, signature, args):
        return context.data_model_manager[ptr.dtype].load_from_data_pointer(builder, args[0])

    return ptr.dtype(ptr), codegen


@intrinsic
def _prefetch(typingctx, arr, index):
    """Ask the CPU to bring ``arr[index]`` into the cache (a hint: no effect on results).

    Of a 2-D array, the start of row ``index``.
    """
    if not isinstance(arr, types.Array) or arr.ndim not in (1, 2):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(arr)(context, builder, value=args[0])
        at = [args[1]] + [context.get_constant(types.intp, 0)] * (arr.ndim - 1)
        ptr = cgutils.get_item_pointer(context, builder, arr, ary, at, wraparound=False)
        byte_ptr = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [byte_ptr, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        # a read, to be kept in every cache level, of data
        builder.call(fn, [builder.bitcast(ptr, byte_ptr), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return types.none(arr, index), codegen


@intrinsic
def _lowest_bit(typingctx, mask):
    """The index of the lowest set bit of the int64 ``mask`` (not 0): ``llvm.cttz``."""
    if mask != types.int64:
        return None

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fnty = ir.FunctionType(i64, [i64, ir.IntType(1)])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.cttz.i64")
        return builder.call(fn, [args[0], ir.Constant(ir.IntType(1), 1)])

    return types.int64(mask), codegen


@_inline
def _near_mask(pos, n_robots, x, y, reach2):
    """Bit ``j`` set for each robot ``j`` within ``sqrt(reach2)`` of ``(x, y)`` (64 at most).

    A loop without a branch: the tests of a scan over every robot come out true for a few
    robots in an order the CPU cannot predict, and a mispredicted branch costs more than the
    whole test. The callers then visit the set bits in index order (:func:`_lowest_bit`).
    """
    mask = np.int64(0)
    for j in range(n_robots):
        fx = x - pos[j, 0]
        fy = y - pos[j, 1]
        mask |= np.int64(fx * fx + fy * fy <= reach2) << j
    return mask


# -- CPython's float semantics -----------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _two_prod(a: float, b: float) -> tuple[float, float]:
    """``a * b`` and its exact rounding error (Dekker, with Veltkamp's split)."""
    p = a * b
    t = _SPLIT * a
    ah = t - (t - a)
    al = a - ah
    t = _SPLIT * b
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@intrinsic
def _float_bits(typingctx, x):
    """The IEEE 754 bits of the float64 ``x``, as an int64."""
    if not isinstance(x, types.Float) or x.bitwidth != 64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(x), codegen


@intrinsic
def _bits_float(typingctx, bits):
    """The float64 whose IEEE 754 bits are the int64 ``bits``."""
    if not isinstance(bits, types.Integer) or bits.bitwidth != 64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(bits), codegen


@_inline
def _hypot(dx, dy):
    """:func:`cpython_hypot`, inlined where it is called.

    ``frexp`` and ``ldexp`` are calls into the C library; for the normal floats of distances
    their results are read from and written into the bits of the floats instead, exactly.
    """
    x = abs(dx)
    y = abs(dy)
    top = x if x > y else y
    if math.isinf(top):
        return top
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if top == 0.0:
        return top
    biased = (_float_bits(top) >> 52) & 0x7FF
    if 0 < biased <= 2044:  # top and 2 ** -exp normal, with exp = frexp(top)[1] = biased - 1022
        scale = _bits_float((2045 - biased) << 52)  # ldexp(1.0, -exp)
    else:
        _, exp = math.frexp(top)
        if exp < -1023:
            return _DBL_MIN * cpython_hypot(dx / _DBL_MIN, dy / _DBL_MIN)
        scale = math.ldexp(1.0, -exp)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    for v in (x, y):
        v = v * scale
        hi, lo = _two_prod(v, v)
        s = csum + hi
        frac2 += hi - (s - csum)
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_prod(-h, h)
    s = csum + hi
    frac2 += hi - (s - csum)
    csum = s
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return h / scale


@_jit
def cpython_hypot(dx: float, dy: float) -> float:
    """``math.hypot(dx, dy)`` as CPython 3.11 computes it (``vector_norm``).

    Equal to it bit for bit for normal floats (tested); with subnormal arguments (below
    2.2e-308) the last bit may differ, which distances in an arena never meet.
    """
    return _hypot(dx, dy)


@numba.njit(cache=True, inline="always")
def _min(a: float, b: float) -> float:
    """Python's ``min(a, b)``."""
    return b if b < a else a


@numba.njit(cache=True, inline="always")
def _max(a: float, b: float) -> float:
    """Python's ``max(a, b)``."""
    return b if b > a else a


@_inline
def _mod_two_pi(x):
    """Python's ``x % TWO_PI``, without a call of ``fmod`` when ``|x| < 2 TWO_PI``.

    There ``fmod(x, TWO_PI)`` is ``x``, or ``x -+ TWO_PI``, which is exact (Sterbenz); Python
    then adds ``TWO_PI`` to a negative remainder and turns a zero one into ``+0.0``.
    """
    if -TWO_PI < x < TWO_PI:
        r = x
    elif TWO_PI <= x < 2.0 * TWO_PI:
        r = x - TWO_PI
    elif -2.0 * TWO_PI < x <= -TWO_PI:
        r = x + TWO_PI
    else:
        return x % TWO_PI
    if r < 0.0:
        return r + TWO_PI
    if r == 0.0:
        return 0.0
    return r


# -- the sensing primitives, compiled from seqq.sensing's own source ----------------------------
@_inline
def _sector_of_angle(angle, heading, n_sectors):
    """:func:`seqq.sensing.sector_of_angle`, with :func:`_mod_two_pi` for its ``% TWO_PI``.

    The one primitive not compiled from its source: the others call this copy instead.
    """
    rel = _mod_two_pi(angle - heading)
    k = int(rel / (TWO_PI / n_sectors))
    if k == n_sectors:
        k = 0
    return k


def _compile_from(module: pytypes.ModuleType, space: dict, names: tuple[str, ...]) -> dict:
    """Compile the functions ``names`` of ``module`` from their own source, in ``space``.

    Each is a copy of the function whose globals are ``space`` (the module's, with the
    caller's bindings), so that the functions it calls are the compiled ones.
    """
    for name in names:
        fn = getattr(module, name)
        copy = pytypes.FunctionType(fn.__code__, space, fn.__name__, fn.__defaults__)
        copy.__qualname__ = fn.__qualname__
        space[name] = numba.njit(cache=True, _nrt=False)(copy)
    return space


@_inline
def _frexp(x):
    """``math.frexp(x)``, read from the bits of ``x`` when it is a normal float (exactly).

    The C library's ``frexp`` is a call that the compiler cannot see through; the argument
    reduction of :func:`seqq.fpmath.sin` and :func:`~seqq.fpmath.cos` asks for two exponents.
    """
    bits = _float_bits(x)
    biased = (bits >> 52) & 0x7FF
    if 0 < biased < 0x7FF:
        return _bits_float((bits & ~(0x7FF << 52)) | (1022 << 52)), biased - 1022
    mantissa, exp = math.frexp(x)
    return mantissa, np.int64(exp)


@_jit
def frexp(x: float) -> tuple[float, int]:
    """:func:`_frexp`, for callers outside the kernel (the tests)."""
    return _frexp(x)


def _fpmath_space() -> dict:
    """:mod:`seqq.fpmath`'s globals, with :func:`_frexp` for its ``math.frexp``."""
    cmath = pytypes.ModuleType("cpython_math")
    for name in ("copysign", "inf"):
        setattr(cmath, name, getattr(math, name))
    cmath.frexp = _frexp
    return {**vars(fpmath), "math": cmath}


#: :mod:`seqq.fpmath`'s sine, cosine and arctangent, compiled from its source.
_FPMATH = _compile_from(
    fpmath,
    _fpmath_space(),
    (
        "_rem_pio2",
        "_kernel_sin",
        "_kernel_cos",
        "_reduce",
        "sin",
        "cos",
        "sincos",
        "_atan",
        "_product_error",
        "_atan_quotient",
        "atan2",
    ),
)
_sin = _FPMATH["sin"]
_cos = _FPMATH["cos"]
_sincos = _FPMATH["sincos"]
_atan2 = _FPMATH["atan2"]


def _compile_sensing() -> dict:
    cmath = pytypes.ModuleType("cpython_math")
    for name in ("sqrt", "pi", "inf", "nan", "isinf", "isnan"):
        setattr(cmath, name, getattr(math, name))
    cmath.hypot = _hypot
    compiled_fpmath = pytypes.ModuleType("fpmath")
    compiled_fpmath.sin = _sin
    compiled_fpmath.cos = _cos
    compiled_fpmath.sincos = _sincos
    compiled_fpmath.atan2 = _atan2
    space = dict(vars(sensing))
    space["math"] = cmath
    space["fpmath"] = compiled_fpmath
    space["sector_of_angle"] = _sector_of_angle
    names = (
        "sector_of",
        "_segment_distance",
        "_trivial_disc_mask",
        "_disc_mask_by_sectors",
        "disc_mask_rays",
        "_ray_cosine",
        "_wall_sectors",
        "wall_mask",
        "_wall_sectors_rays",
        "wall_mask_rays",
        "count_bits",
        "nth_free_sector",
    )
    return _compile_from(sensing, space, names)


_SENSING = _compile_sensing()
sector_of = _SENSING["sector_of"]
disc_mask_rays = _SENSING["disc_mask_rays"]
wall_mask = _SENSING["wall_mask"]
wall_mask_rays = _SENSING["wall_mask_rays"]
count_bits = _SENSING["count_bits"]
nth_free_sector = _SENSING["nth_free_sector"]


# -- the cell lists (seqq.arena) ----------------------------------------------------------------
@_inline
def cell_range(x, y, reach, size, nx, ny):
    """:meth:`seqq.arena.Arena.cell_range`."""
    nx1 = nx - 1
    ny1 = ny - 1
    cx0 = min(max(int((x - reach) / size), 0), nx1)
    cx1 = min(int((x + reach) / size), nx1)
    cy0 = min(max(int((y - reach) / size), 0), ny1)
    cy1 = min(int((y + reach) / size), ny1)
    return cx0, cx1, cy0, cy1


@_inline
def _unlink(cell_lists, robot_links, c, i, lst):
    prev = robot_links[i, 2 * lst + 1]
    nxt = robot_links[i, 2 * lst]
    if prev >= 0:
        robot_links[prev, 2 * lst] = nxt
    else:
        cell_lists[c, 2 * lst] = nxt
    if nxt >= 0:
        robot_links[nxt, 2 * lst + 1] = prev
    else:
        cell_lists[c, 2 * lst + 1] = prev


@_inline
def _append(cell_lists, robot_links, c, i, lst):
    tail = cell_lists[c, 2 * lst + 1]
    robot_links[i, 2 * lst] = -1
    robot_links[i, 2 * lst + 1] = tail
    if tail >= 0:
        robot_links[tail, 2 * lst] = i
    else:
        cell_lists[c, 2 * lst] = i
    cell_lists[c, 2 * lst + 1] = i


@_jit
def link_all(order, cell, cell_lists, robot_links, n_pred):
    """Build the lists from scratch: robot ``order[k]`` goes into cell ``cell[k]``, in order."""
    cell_lists[:, :] = -1
    cell_lists[:, L_STAMP] = 0
    robot_links[:, :] = -1
    for k in range(order.size):
        i = order[k]
        c = cell[k]
        _append(cell_lists, robot_links, c, i, 0)
        if i >= n_pred:
            _append(cell_lists, robot_links, c, i, 1)


@_jit_nrt
def dump_lists(cell_lists, robot_links, lst):
    """Every cell's list ``lst`` in order: ``(members, counts)``, cell after cell."""
    members = np.empty(robot_links.shape[0], dtype=np.int64)
    counts = np.zeros(cell_lists.shape[0], dtype=np.int64)
    m = 0
    for c in range(cell_lists.shape[0]):
        j = cell_lists[c, 2 * lst]
        while j >= 0:
            members[m] = j
            m += 1
            counts[c] += 1
            j = robot_links[j, 2 * lst]
    return members[:m], counts


@_jit
def set_position(world, i, x, y):
    """:meth:`seqq.arena.Arena.set_position`."""
    w = _deref(world)
    pos, robot_ints, cell_lists, robot_links = w.pos, w.robot_ints, w.cell_lists, w.robot_links
    cnt, float_params, int_params = w.cnt, w.float_params, w.int_params
    pos[i, 0] = x
    pos[i, 1] = y
    size = float_params[F_CELL]
    nx = int_params[I_NX]
    ny = int_params[I_NY]
    cx = int(x / size)
    cy = int(y / size)
    c = (cx if cx < nx else nx - 1) * ny + (cy if cy < ny else ny - 1)
    old = robot_ints[i, R_CELL]
    cnt[C_MOVES] += 1
    moves = cnt[C_MOVES]
    if c != old:
        layer = i >= int_params[I_PRED]
        if old >= 0:
            _unlink(cell_lists, robot_links, old, i, 0)
            cell_lists[old, L_STAMP] = moves
            if layer:
                _unlink(cell_lists, robot_links, old, i, 1)
        _append(cell_lists, robot_links, c, i, 0)
        if layer:
            _append(cell_lists, robot_links, c, i, 1)
        robot_ints[i, R_CELL] = c
    cell_lists[c, L_STAMP] = moves


@_jit
def is_free(world, x, y, clearance, exclude):
    """:meth:`seqq.arena.Arena.is_free`."""
    w = _deref(world)
    pos, cell_lists, robot_links = w.pos, w.cell_lists, w.robot_links
    float_params, int_params = w.float_params, w.int_params
    c2 = clearance * clearance
    ny = int_params[I_NY]
    cx0, cx1, cy0, cy1 = cell_range(x, y, clearance, float_params[F_CELL], int_params[I_NX], ny)
    for cx in range(cx0, cx1 + 1):
        base = cx * ny
        for c in range(base + cy0, base + cy1 + 1):
            j = cell_lists[c, 0]
            while j >= 0:
                if j != exclude:
                    dx = pos[j, 0] - x
                    dy = pos[j, 1] - y
                    if dx * dx + dy * dy < c2:
                        return False
                j = robot_links[j, 0]
    return True


@_jit
def neighbours(world, i, reach, out):
    """:meth:`seqq.arena.Arena.neighbours` into ``out`` (one entry per robot); returns how many."""
    w = _deref(world)
    pos, cell_lists, robot_links = w.pos, w.cell_lists, w.robot_links
    float_params, int_params = w.float_params, w.int_params
    x = pos[i, 0]
    y = pos[i, 1]
    r2 = reach * reach
    n = 0
    n_robots = int_params[I_PRED] + int_params[I_PREY]
    if n_robots <= SCAN_ALL:  # in index order, not the cells': the callers need no order
        mask = _near_mask(pos, n_robots, x, y, r2) & ~(np.int64(1) << i)
        while mask != 0:
            out[n] = _lowest_bit(mask)
            n += 1
            mask &= mask - 1
        return n
    ny = int_params[I_NY]
    cx0, cx1, cy0, cy1 = cell_range(x, y, reach, float_params[F_CELL], int_params[I_NX], ny)
    for cx in range(cx0, cx1 + 1):
        base = cx * ny
        for c in range(base + cy0, base + cy1 + 1):
            j = cell_lists[c, 0]
            while j >= 0:
                if j != i:
                    dx = pos[j, 0] - x
                    dy = pos[j, 1] - y
                    if dx * dx + dy * dy <= r2:
                        out[n] = j
                        n += 1
                j = robot_links[j, 0]
    return n


@_inline
def _hit(pos, j, x, y, ux, uy, d2, t):
    """``t``, or the travel along ``(ux, uy)`` from ``(x, y)`` that meets robot ``j`` if shorter.

    The mover meets ``j`` when their centres come ``sqrt(d2)`` apart, moving towards it.
    """
    fx = x - pos[j, 0]
    fy = y - pos[j, 1]
    b = fx * ux + fy * uy
    if b < 0.0:
        disc = b * b - (fx * fx + fy * fy - d2)
        if disc > 0.0:
            t_hit = -b - math.sqrt(disc)
            if t_hit < t:
                return t_hit
    return t


@_jit
def free_travel(world, i, ux, uy, length):
    """:meth:`seqq.arena.Arena.free_travel`."""
    w = _deref(world)
    pos, cell_lists, robot_links = w.pos, w.cell_lists, w.robot_links
    float_params, int_params = w.float_params, w.int_params
    x = pos[i, 0]
    y = pos[i, 1]
    width = float_params[F_WIDTH]
    height = float_params[F_HEIGHT]
    t = length
    # a wall's quotient only when the wall may lie within the move: a room beyond t * |u| by
    # WALL_SLACK (far above rounding) makes the quotient above t, which _min leaves out
    if ux > AXIS_TOLERANCE and not width - x > t * ux * WALL_SLACK:
        t = _min(t, (width - x) / ux)
    elif ux < -AXIS_TOLERANCE and not x > t * -ux * WALL_SLACK:
        t = _min(t, -x / ux)
    if uy > AXIS_TOLERANCE and not height - y > t * uy * WALL_SLACK:
        t = _min(t, (height - y) / uy)
    elif uy < -AXIS_TOLERANCE and not y > t * -uy * WALL_SLACK:
        t = _min(t, -y / uy)
    d = float_params[F_MIN_DIST]
    n_robots = int_params[I_PRED] + int_params[I_PREY]
    if d > 0.0 and t > 0.0 and n_robots <= SCAN_ALL:
        # the least t_hit over every robot is the least over the cells' robots (below):
        # only a robot within t + d of the start (and a margin far above rounding) can stop
        # the move, and most are farther, a test whose outcome the CPU predicts
        d2 = d * d
        reach = t + d + 1e-9 * (t + d + float_params[F_WIDTH] + float_params[F_HEIGHT])
        reach2 = reach * reach
        near = _near_mask(pos, n_robots, x, y, reach2) & ~(np.int64(1) << i)
        while near != 0:
            t = _hit(pos, _lowest_bit(near), x, y, ux, uy, d2, t)
            near &= near - 1
    elif d > 0.0 and t > 0.0:
        d2 = d * d
        reach = t + d
        size = float_params[F_CELL]
        ny = int_params[I_NY]
        cx0, cx1, cy0, cy1 = cell_range(x, y, reach, size, int_params[I_NX], ny)
        margin = 1e-9 * (reach + width + height)
        grow = d + margin
        ex = x + t * ux
        ey = y + t * uy
        # A robot that can be hit lies ahead ((q - p) . u > 0) within d of the path, or
        # within d of its end: in the box of the band p + a u + b (-uy, ux), 0 <= a <= t,
        # |b| <= d, and of the disc round the end, grown by the margin.
        sx = grow * abs(uy) + margin
        sy = grow * abs(ux) + margin
        k = int(_min(x - sx, ex - grow) / size)
        if k > cx0:
            cx0 = k
        k = int(_max(x + sx, ex + grow) / size)
        if k < cx1:
            cx1 = k
        k = int(_min(y - sy, ey - grow) / size)
        if k > cy0:
            cy0 = k
        k = int(_max(y + sy, ey + grow) / size)
        if k < cy1:
            cy1 = k
        for cx in range(cx0, cx1 + 1):
            base = cx * ny
            for c in range(base + cy0, base + cy1 + 1):
                j = cell_lists[c, 0]
                while j >= 0:
                    if j != i:
                        t = _hit(pos, j, x, y, ux, uy, d2, t)
                    j = robot_links[j, 0]
    if t < length:
        return _max(0.0, t - CONTACT_MARGIN)
    return t


@_jit
def move(world, i, angle, length):
    """:meth:`seqq.arena.Arena.move`."""
    w = _deref(world)
    pos, float_params = w.pos, w.float_params
    uy, ux = _sincos(angle)
    # a hint: the cell a whole move ends in, whose list set_position reads, into the cache
    # while free_travel runs (most moves go their whole length)
    int_params = w.int_params
    size = float_params[F_CELL]
    nx = int_params[I_NX]
    ny = int_params[I_NY]
    end_x = _min(_max(pos[i, 0] + length * ux, 0.0), float_params[F_WIDTH])
    end_y = _min(_max(pos[i, 1] + length * uy, 0.0), float_params[F_HEIGHT])
    cx = min(int(end_x / size), nx - 1)
    cy = min(int(end_y / size), ny - 1)
    _prefetch(w.cell_lists, cx * ny + cy)
    t = free_travel(world, i, ux, uy, length)
    if t > 0.0:
        new_x = _min(_max(pos[i, 0] + t * ux, 0.0), float_params[F_WIDTH])
        new_y = _min(_max(pos[i, 1] + t * uy, 0.0), float_params[F_HEIGHT])
        set_position(world, i, new_x, new_y)


@_jit
def go(world, i, action, length):
    """``Robot._go``: move along the centre of sector ``action`` and face that way."""
    w = _deref(world)
    robot_floats, float_params, int_params = w.robot_floats, w.float_params, w.int_params
    angle = robot_floats[i, R_HEADING] + (action + 0.5) * float_params[F_SECTOR_WIDTH]
    move(world, i, angle, length)
    if int_params[I_EGO]:
        robot_floats[i, R_HEADING] = _mod_two_pi(angle)


# -- the knowledge base K and the rules repository R ------------------------------------------
# K is indexed two ways, so that choosing a target does not scan it: a list per claim count
# (heads target_index[G:G+L], counts target_index[G+L:G+2L]) and a grid by position (heads
# target_index[0:G]) of the targets of one claim level, cnt[C_K_GRID]: only the least-claimed
# targets are ever searched, and they are a small part of K once the predators have claimed
# K's targets a few times over. The grid's cells are c x c cells of the finest grid, which
# has about one prey per cell, with c = cnt[C_K_COARSE] chosen for about one target per cell
# when it is built (for cnt[C_K_BUILT] targets; pick builds it again when the level holds
# four times fewer or more). target_index[G+2L:] holds the finest grid's cell offsets,
# nearest first, and offset_floors their distance floors (times c ** 2 for coarser ones).
@_inline
def _k_dims(int_params, coarse):
    """``(columns, rows)`` of the grid of K when its cells are ``coarse`` cells wide."""
    return (int_params[I_KGX] + coarse - 1) // coarse, (int_params[I_KGY] + coarse - 1) // coarse


@_inline
def _k_cell(cnt, float_params, int_params, x, y):
    coarse = cnt[C_K_COARSE]
    gx, gy = _k_dims(int_params, coarse)
    size = float_params[F_KCELL] * coarse
    cx = min(max(int(x / size), 0), gx - 1)
    cy = min(max(int(y / size), 0), gy - 1)
    return cx * gy + cy


@_inline
def _k_grid_add(target_xy, target_fields, target_index, cnt, float_params, int_params, p):
    cell = _k_cell(cnt, float_params, int_params, target_xy[p, 0], target_xy[p, 1])
    target_fields[p, K_CELL] = cell
    _k_link(target_fields, target_index, p, cell, K_GNEXT, K_GPREV)


@_inline
def _k_link(target_fields, target_index, p, head, nxt, prv):
    first = target_index[head]
    target_fields[p, nxt] = first
    target_fields[p, prv] = -1
    if first >= 0:
        target_fields[first, prv] = p
    target_index[head] = p


@_inline
def _k_unlink(target_fields, target_index, p, head, nxt, prv):
    a = target_fields[p, prv]
    b = target_fields[p, nxt]
    if a >= 0:
        target_fields[a, nxt] = b
    else:
        target_index[head] = b
    if b >= 0:
        target_fields[b, prv] = a


@_inline
def _k_levels(int_params):
    """``(first level head, first level count, levels)`` in target_index."""
    g = int_params[I_KGX] * int_params[I_KGY]
    levels = int_params[I_PRED] + 2
    return g, g + levels, levels


@_inline
def k_level_add(target_fields, target_index, int_params, p, level):
    heads, counts, _ = _k_levels(int_params)
    _k_link(target_fields, target_index, p, heads + level, K_LNEXT, K_LPREV)
    target_index[counts + level] += 1


@_inline
def k_level_remove(target_fields, target_index, int_params, p, level):
    heads, counts, _ = _k_levels(int_params)
    _k_unlink(target_fields, target_index, p, heads + level, K_LNEXT, K_LPREV)
    target_index[counts + level] -= 1


@_inline
def claim(target_xy, target_fields, target_index, claims, cnt, float_params, int_params, p):
    """One more claim on prey number ``p`` in this step (``TargetPicker.claim``)."""
    level = claims[p]
    claims[p] = level + 1
    if target_fields[p, K_IN]:
        if level == cnt[C_K_GRID]:
            _k_unlink(target_fields, target_index, p, target_fields[p, K_CELL], K_GNEXT, K_GPREV)
        elif level + 1 == cnt[C_K_GRID]:
            _k_grid_add(target_xy, target_fields, target_index, cnt, float_params, int_params, p)
        k_level_remove(target_fields, target_index, int_params, p, level)
        k_level_add(target_fields, target_index, int_params, p, level + 1)


@_inline
def k_relevel(target_fields, target_index, int_params):
    """Every target of K back to claim level 0 (the claims were reset)."""
    heads, counts, levels = _k_levels(int_params)
    target_index[heads : heads + levels] = -1
    target_index[counts : counts + levels] = 0
    for p in range(int_params[I_PREY]):
        if target_fields[p, K_IN]:
            k_level_add(target_fields, target_index, int_params, p, 0)


@_jit
def k_reindex(target_xy, target_fields, target_index, claims, float_params, int_params):
    """Build the claim lists of K from scratch (after a push).

    The grid is left to :func:`pick`, which builds it when it needs it: every step starts
    without one (:func:`run_steps`).
    """
    heads, _, levels = _k_levels(int_params)
    target_index[: heads + 2 * levels] = -1
    target_index[heads + levels : heads + 2 * levels] = 0
    for p in range(int_params[I_PREY]):
        if target_fields[p, K_IN]:
            k_level_add(target_fields, target_index, int_params, p, claims[p])


@_inline
def k_grid(target_xy, target_fields, target_index, cnt, float_params, int_params, level, group):
    """Grid the ``group`` targets of claim level ``level``, about one per cell."""
    coarse = max(1, int(math.sqrt(int_params[I_KGX] * int_params[I_KGY] / group)))
    gx, gy = _k_dims(int_params, coarse)
    target_index[: gx * gy] = -1
    cnt[C_K_GRID] = level
    cnt[C_K_COARSE] = coarse
    cnt[C_K_BUILT] = group
    heads, _, _ = _k_levels(int_params)
    p = target_index[heads + level]
    while p >= 0:
        _k_grid_add(target_xy, target_fields, target_index, cnt, float_params, int_params, p)
        p = target_fields[p, K_LNEXT]


@_inline
def k_observe(
    target_xy, target_fields, target_index, claims, cnt, float_params, int_params, p, x, y, step
):
    """:meth:`seqq.knowledge.KnowledgeBase.observe` for prey number ``p``."""
    if target_fields[p, K_IN] == 0:
        target_fields[p, K_IN] = 1
        target_xy[p, 0] = x
        target_xy[p, 1] = y
        target_fields[p, K_MOVING] = 0
        target_fields[p, K_SEEN] = step
        target_fields[p, K_ORDER] = cnt[C_K_NEXT]
        cnt[C_K_NEXT] += 1
        cnt[C_K_SIZE] += 1
        level = claims[p]
        k_level_add(target_fields, target_index, int_params, p, level)
        if level < cnt[C_K_LOW]:
            cnt[C_K_LOW] = level
        if level == cnt[C_K_GRID]:
            _k_grid_add(target_xy, target_fields, target_index, cnt, float_params, int_params, p)
    else:
        target_fields[p, K_MOVING] = 1 if (target_xy[p, 0] != x or target_xy[p, 1] != y) else 0
        target_xy[p, 0] = x
        target_xy[p, 1] = y
        target_fields[p, K_SEEN] = step
        if claims[p] == cnt[C_K_GRID]:
            cell = _k_cell(cnt, float_params, int_params, x, y)
            if cell != target_fields[p, K_CELL]:
                _k_unlink(
                    target_fields, target_index, p, target_fields[p, K_CELL], K_GNEXT, K_GPREV
                )
                target_fields[p, K_CELL] = cell
                _k_link(target_fields, target_index, p, cell, K_GNEXT, K_GPREV)


@_inline
def k_forget(target_fields, target_index, claims, cnt, int_params, p):
    """:meth:`seqq.knowledge.KnowledgeBase.forget` for prey number ``p``."""
    if target_fields[p, K_IN]:
        target_fields[p, K_IN] = 0
        cnt[C_K_SIZE] -= 1
        if claims[p] == cnt[C_K_GRID]:
            _k_unlink(target_fields, target_index, p, target_fields[p, K_CELL], K_GNEXT, K_GPREV)
        k_level_remove(target_fields, target_index, int_params, p, claims[p])


@_inline
def lookup(rule_index, rule_keys, rule_q, rule_uses, cnt, key):
    """:meth:`seqq.knowledge.RulesRepository.lookup`."""
    rule = rule_index[key]
    if rule < 0:
        rule = cnt[C_RULES]
        rule_index[key] = rule
        rule_keys[rule] = key
        rule_q[rule, :] = 0.0
        rule_uses[rule] = 0
        cnt[C_RULES] += 1
    return rule


@_inline
def _hash(key, mask):
    return (key * 2654435761) & mask


@_inline
def find_row(hash_keys, hash_slots, max_rules, i, rule):
    """The row of robot ``i``'s own table for ``rule``, or -1."""
    key = i * max_rules + rule
    mask = hash_keys.size - 1
    h = _hash(key, mask)
    while True:
        k = hash_keys[h]
        if k == key:
            return hash_slots[h]
        if k < 0:
            return -1
        h = (h + 1) & mask


@_jit
def add_row(hash_keys, hash_slots, slot_key, rows, cnt, max_rules, i, rule):
    """A new zero row of robot ``i``'s own table for ``rule`` (the caller checked space)."""
    key = i * max_rules + rule
    mask = hash_keys.size - 1
    h = _hash(key, mask)
    while hash_keys[h] >= 0:
        h = (h + 1) & mask
    slot = cnt[C_ROWS_USED]
    cnt[C_ROWS_USED] += 1
    cnt[C_HASH_USED] += 1
    hash_keys[h] = key
    hash_slots[h] = slot
    slot_key[slot] = key
    rows[slot, :] = 0.0
    return slot


@_jit
def rebuild_hash(hash_keys, hash_slots, slot_key, used):
    """Index rows ``0 .. used - 1`` by their keys."""
    hash_keys[:] = -1
    mask = hash_keys.size - 1
    for slot in range(used):
        key = slot_key[slot]
        h = _hash(key, mask)
        while hash_keys[h] >= 0:
            h = (h + 1) & mask
        hash_keys[h] = key
        hash_slots[h] = slot


@_inline
def _row_max(row):
    best = row[0]
    for k in range(1, row.size):
        if row[k] > best:
            best = row[k]
    return best


@_inline
def _add_weights(total, q, epsilon):
    """``total += action_weights(q, epsilon)`` (:func:`seqq.learning.action_weights`)."""
    n = q.size
    best = _row_max(q)
    ties = 0
    for k in range(n):
        if q[k] == best:
            ties += 1
    base = epsilon / n
    share = (1.0 - epsilon) / ties
    for k in range(n):
        total[k] += base + share if q[k] == best else base


@_jit
def rule_weights(
    rule_index, rule_q, hash_keys, hash_slots, rows, float_params, int_params, key, out, slots
):
    """:meth:`models.pursuit.model.PursuitModel.rule_weights` into ``out``.

    Under private tables every predator's row of the rule is looked up, at a place in the
    hash and in the rows that the previous one does not hint at: the lookups (into ``slots``,
    one entry per predator) and the reads of the rows are each fetched :data:`AHEAD`
    predators in advance, so that their cache misses overlap.
    """
    n = int_params[I_SECTORS]
    eps = float_params[F_EPSILON]
    rule = rule_index[key]
    out[:] = 0.0
    if rule >= 0 and int_params[I_TABLE] != PRIVATE:
        _add_weights(out, rule_q[rule], eps)
        return
    count = 0
    if rule >= 0:
        n_pred = int_params[I_PRED]
        max_rules = int_params[I_MAX_RULES]
        mask = hash_keys.size - 1
        for i in range(n_pred):
            if i + AHEAD < n_pred:
                h = _hash((i + AHEAD) * max_rules + rule, mask)
                _prefetch(hash_keys, h)
                _prefetch(hash_slots, h)
            slots[i] = find_row(hash_keys, hash_slots, max_rules, i, rule)
        for i in range(n_pred):
            if i + AHEAD < n_pred and slots[i + AHEAD] >= 0:
                ahead = rows[slots[i + AHEAD]]
                _prefetch(ahead, 0)
                _prefetch(ahead, n - 1)
            slot = slots[i]
            if slot >= 0:
                _add_weights(out, rows[slot], eps)
                count += 1
    if count == 0:
        for k in range(n):
            out[k] = 1.0 / n
        return
    for k in range(n):
        out[k] = out[k] / count


# -- the predators (models.pursuit.agents.Predator) --------------------------------------------
@_inline
def _sensed(pos, free, first_prey, j, x, y, r2, heading, n):
    """``(d2, bit)``: prey ``j``'s squared distance from ``(x, y)`` and its sector's bit.

    The bit is 0 when the prey is not free or lies beyond the sensing radius.
    """
    if not free[j - first_prey]:
        return 0.0, 0
    dx = pos[j, 0] - x
    dy = pos[j, 1] - y
    d2 = dx * dx + dy * dy
    if d2 > r2:
        return d2, 0
    return d2, 1 << sector_of(dx, dy, heading, n)


@_jit
def observe(world, i, record, goal, keep):
    """``Predator.observe``: returns ``(key, nearest, best_d2, goal_seen)``.

    With ``keep`` (before acting) the preys sensed go into row i of ``seen``, in the order
    ``Predator.seen`` lists them, and their number into ``robot_ints[i, R_SEEN]`` (a row that
    sensing writes anyway: the count of a predator that senses nothing touches no other memory).
    """
    w = _deref(world)
    seen = w.seen
    kept = 0
    pos, robot_floats, cell_lists, robot_links = w.pos, w.robot_floats, w.cell_lists, w.robot_links
    target_xy, target_fields, target_index = w.target_xy, w.target_fields, w.target_index
    claims, free, cnt = w.claims, w.free, w.cnt
    float_params, int_params = w.float_params, w.int_params
    x = pos[i, 0]
    y = pos[i, 1]
    r2 = float_params[F_R2]
    n = int_params[I_SECTORS]
    heading = robot_floats[i, R_HEADING]
    first_prey = int_params[I_PRED]
    ny = int_params[I_NY]
    key = 0
    nearest = -1
    best = math.inf
    goal_seen = False
    n_prey = int_params[I_PREY]
    if not (record or keep) and first_prey + n_prey <= SCAN_ALL:
        # nothing recorded in K nor kept in seen, whose order is the cells': every prey
        for j in range(first_prey, first_prey + n_prey):
            d2, bit = _sensed(pos, free, first_prey, j, x, y, r2, heading, n)
            if bit:
                key |= bit
                goal_seen |= j == goal
                if d2 < best:  # index order: the first of equals has the least index
                    best = d2
                    nearest = j
        return key, nearest, best, goal_seen
    cx0, cx1, cy0, cy1 = cell_range(
        x, y, float_params[F_RADIUS], float_params[F_CELL], int_params[I_NX], ny
    )
    for cx in range(cx0, cx1 + 1):
        base = cx * ny
        for c in range(base + cy0, base + cy1 + 1):
            j = cell_lists[c, 2]
            while j >= 0:
                d2, bit = _sensed(pos, free, first_prey, j, x, y, r2, heading, n)
                if bit:
                    key |= bit
                    goal_seen |= j == goal
                    if keep:
                        if kept < seen.shape[1]:  # room: see models.pursuit.fast.seen_width
                            seen[i, kept] = j
                        kept += 1
                    if d2 < best or (d2 == best and j < nearest):
                        best = d2
                        nearest = j
                    if record:
                        k_observe(
                            target_xy, target_fields, target_index, claims, cnt, float_params,
                            int_params, j - first_prey, pos[j, 0], pos[j, 1], cnt[C_STEPS],
                        )  # fmt: skip
                j = robot_links[j, 2]
    if keep:
        w.robot_ints[i, R_SEEN] = kept
    return key, nearest, best, goal_seen


@_jit
def sense(world, i):
    """``Predator.sense``: steps (3.1)-(3.3): :func:`perceive`, then the rule looked up in R."""
    w = _deref(world)
    perceive(world, i)
    w.robot_ints[i, R_RULE] = lookup(
        w.rule_index, w.rule_keys, w.rule_q, w.rule_uses, w.cnt, w.robot_ints[i, R_STATE]
    )


@_jit
def perceive(world, i):
    """What :func:`sense` does but the lookup in R: the state, the preys sensed, K's upkeep."""
    w = _deref(world)
    pos, robot_floats, robot_ints = w.pos, w.robot_floats, w.robot_ints
    target_xy, target_fields, target_index = w.target_xy, w.target_fields, w.target_index
    claims, cnt = w.claims, w.cnt
    float_params, int_params = w.float_params, w.int_params
    use_k = int_params[I_USE_K] != 0
    goal = robot_ints[i, R_GOAL]
    key, nearest, best, goal_seen = observe(world, i, use_k, goal, True)
    robot_ints[i, R_STATE] = key
    robot_ints[i, R_PREY] = nearest
    robot_floats[i, R_DIST] = math.sqrt(best) if nearest >= 0 else 0.0
    first_prey = int_params[I_PRED]
    if use_k and goal >= 0 and not goal_seen and target_fields[goal - first_prey, K_IN]:
        g = goal - first_prey
        dx = target_xy[g, 0] - pos[i, 0]
        dy = target_xy[g, 1] - pos[i, 1]
        if dx * dx + dy * dy <= float_params[F_R2]:
            k_forget(target_fields, target_index, claims, cnt, int_params, g)
    if key == 0:
        cnt[C_S0] += 1
        if not (use_k and cnt[C_K_SIZE] > 0):
            cnt[C_SEARCHING] += 1
    else:
        if key & 1:
            cnt[C_SECTOR1] += 1
        if key & 8:
            cnt[C_SECTOR4] += 1
        claim(
            target_xy, target_fields, target_index, claims, cnt, float_params, int_params,
            nearest - first_prey,
        )  # fmt: skip


@_inline
def _nearer(target_xy, target_fields, x, y, p, best, best_d2, best_order):
    """``(best, best_d2, best_order)`` after comparing target ``p`` (same claims).

    The nearer by ``dx * dx + dy * dy`` wins, the earlier entry of K on a tie.
    """
    dx = target_xy[p, 0] - x
    dy = target_xy[p, 1] - y
    d2 = dx * dx + dy * dy
    order = target_fields[p, K_ORDER]
    if best < 0 or d2 < best_d2 or (d2 == best_d2 and order < best_order):
        return p, d2, order
    return best, best_d2, best_order


@_jit
def pick(world, x, y):
    """``TargetPicker.pick``: :func:`least_claimed`, or -1 when it has ``guide_limit`` claims."""
    w = _deref(world)
    p = least_claimed(world, x, y)
    limit = w.int_params[I_GUIDE_LIMIT]
    if p >= 0 and limit > 0 and w.claims[p] >= limit:
        return -1
    return p


@_jit
def least_claimed(world, x, y):
    """:func:`seqq.guidance.pick_target`: the least-claimed target, the nearest, the oldest.

    The same choice as a scan of K, and as :class:`seqq.guidance.TargetPicker`'s: the
    targets of the lowest claim level are scanned when they are few; otherwise they are
    gridded (:func:`k_grid`, unless the grid holds them already and was built for a group
    within four times of this one's size), the grid is searched nearest cell first, and the
    search stops when no unvisited cell can hold a target as near (``offset_floors``: lower
    bounds of the distance to each cell offset, with a margin far above rounding).

    The lowest claimed level is looked for from ``cnt[C_K_LOW]`` up, not from 0: there are
    as many levels as predators, and when K holds few targets they climb high within a step.
    K is not empty, so a level at or above it holds a target.
    """
    w = _deref(world)
    target_xy, target_fields, target_index = w.target_xy, w.target_fields, w.target_index
    offset_floors, cnt = w.offset_floors, w.cnt
    float_params, int_params = w.float_params, w.int_params
    if cnt[C_K_SIZE] == 0:
        return -1
    heads, counts, levels = _k_levels(int_params)
    level = cnt[C_K_LOW]
    while target_index[counts + level] == 0:
        level += 1
    cnt[C_K_LOW] = level
    best = -1
    best_d2 = 0.0
    best_order = 0
    group = target_index[counts + level]
    if group <= 12:
        p = target_index[heads + level]
        while p >= 0:
            best, best_d2, best_order = _nearer(
                target_xy, target_fields, x, y, p, best, best_d2, best_order
            )
            p = target_fields[p, K_LNEXT]
        return best
    built = cnt[C_K_BUILT]
    if cnt[C_K_GRID] != level or 4 * group <= built or group >= 4 * built:
        # a grid for this level, built anew once claims have thinned it (or filled it)
        # fourfold: a search then visits a few cells however few targets are left, and the
        # rebuilds cost one look at each target per fourfold change
        k_grid(target_xy, target_fields, target_index, cnt, float_params, int_params, level, group)
    coarse = cnt[C_K_COARSE]
    gx, gy = _k_dims(int_params, coarse)
    size = float_params[F_KCELL] * coarse
    floor = float(coarse * coarse)
    qx = min(max(int(x / size), 0), gx - 1)
    qy = min(max(int(y / size), 0), gy - 1)
    offsets = heads + 2 * levels
    for k in range(int_params[I_KM]):
        if best >= 0 and floor * offset_floors[k] > best_d2:
            break
        cx = qx + target_index[offsets + 2 * k]
        cy = qy + target_index[offsets + 2 * k + 1]
        if cx < 0 or cx >= gx or cy < 0 or cy >= gy:
            continue
        p = target_index[cx * gy + cy]
        while p >= 0:
            best, best_d2, best_order = _nearer(
                target_xy, target_fields, x, y, p, best, best_d2, best_order
            )
            p = target_fields[p, K_GNEXT]
    return best


@_inline
def _insert(keys, sectors, pxs, pys, lo, at, key, k, px, py):
    """Put ``(key, k, px, py)`` into the sorted rows ``lo .. at - 1``, ordered by ``(key, k)``."""
    while at > lo and (keys[at - 1] > key or (keys[at - 1] == key and sectors[at - 1] > k)):
        keys[at] = keys[at - 1]
        sectors[at] = sectors[at - 1]
        pxs[at] = pxs[at - 1]
        pys[at] = pys[at - 1]
        at -= 1
    keys[at] = key
    sectors[at] = k
    pxs[at] = px
    pys[at] = py


@_jit
def approach_point(world, i, p, sectors):
    """:func:`seqq.guidance.approach_point` for prey number ``p``.

    The points are sorted by ``(key, k)`` with the key ``(px - x) ** 2 + (py - y) ** 2`` (as
    products), as :mod:`seqq.guidance` sorts them; ``sectors`` is room for their sector
    numbers, one entry per sector.
    """
    w = _deref(world)
    pos, target_xy, taken, approach_dirs = w.pos, w.target_xy, w.taken, w.approach_dirs
    float_params, int_params, scratch = w.float_params, w.int_params, w.scratch
    d = float_params[F_MIN_DIST]
    x = pos[i, 0]
    y = pos[i, 1]
    width = float_params[F_WIDTH]
    height = float_params[F_HEIGHT]
    tx = target_xy[p, 0]
    ty = target_xy[p, 1]
    n = int_params[I_SECTORS]
    keys = scratch[0]
    pxs = scratch[1]
    pys = scratch[2]
    m = 0
    for k in range(n):
        if taken[p, k]:
            continue
        px = tx + d * approach_dirs[k, 0]
        py = ty + d * approach_dirs[k, 1]
        if 0.0 <= px <= width and 0.0 <= py <= height:
            ex = px - x
            ey = py - y
            _insert(keys, sectors, pxs, pys, 0, m, ex * ex + ey * ey, k, px, py)
            m += 1
    for a in range(m):
        if is_free(world, pxs[a], pys[a], d / 2.0, i):
            taken[p, sectors[a]] = 1
            return pxs[a], pys[a]
    return tx, ty


@_jit
def act(world, i, u):
    """``Predator.act``: step (3.4)."""
    w = _deref(world)
    pos, robot_floats, robot_ints = w.pos, w.robot_floats, w.robot_ints
    target_xy, target_fields, target_index = w.target_xy, w.target_fields, w.target_index
    claims, cnt, near = w.claims, w.cnt, w.near
    rule_q, rule_uses = w.rule_q, w.rule_uses
    hash_keys, hash_slots, rows = w.hash_keys, w.hash_slots, w.rows
    float_params, int_params = w.float_params, w.int_params
    n = int_params[I_SECTORS]
    if robot_ints[i, R_STATE] != 0:
        robot_ints[i, R_MODE] = TRACKING
        robot_ints[i, R_GOAL] = -1
        rule = robot_ints[i, R_RULE]
        rule_uses[rule] += 1
        if int_params[I_TABLE] == PRIVATE:
            slot = find_row(hash_keys, hash_slots, int_params[I_MAX_RULES], i, rule)
            q = rows[slot] if slot >= 0 else rule_q[0]
        else:
            q = rule_q[rule]
        action = sample_action(q, float_params[F_EPSILON], u)
        robot_ints[i, R_ACTION] = action
        go(world, i, action, float_params[F_MAX_STEP])
        return
    x = pos[i, 0]
    y = pos[i, 1]
    target = pick(world, x, y) if int_params[I_USE_K] else -1
    if target < 0:
        robot_ints[i, R_MODE] = SEARCHING
        robot_ints[i, R_GOAL] = -1
        action = min(int(u * n), n - 1)
        robot_ints[i, R_ACTION] = action
        go(world, i, action, float_params[F_MAX_STEP])
        return
    robot_ints[i, R_MODE] = GUIDED
    robot_ints[i, R_GOAL] = target + int_params[I_PRED]
    claim(target_xy, target_fields, target_index, claims, cnt, float_params, int_params, target)
    ax, ay = approach_point(world, i, target, near)
    # nearest_action (seqq.guidance)
    width = TWO_PI / n
    rel = _mod_two_pi(_atan2(ay - y, ax - x) - robot_floats[i, R_HEADING])
    action = int(rel / width) % n
    robot_ints[i, R_ACTION] = action
    go(world, i, action, _min(float_params[F_MAX_STEP], _hypot(ax - x, ay - y)))


@_inline
def move_reward(pos, robot_floats, robot_ints, float_params, i):
    """``Predator.reward``: nearer the prey sensed before acting, farther, or neither."""
    j = robot_ints[i, R_PREY]
    now = _hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])
    dist = robot_floats[i, R_DIST]
    if now < dist:
        return float_params[F_R_APPROACH]
    if now > dist:
        return float_params[F_R_AWAY]
    return 0.0


@_jit
def learn(world, i):
    """``Predator.learn`` and :meth:`seqq.learners.TeamLearner.learn`: step (3.5)."""
    w = _deref(world)
    pos, robot_floats, robot_ints = w.pos, w.robot_floats, w.robot_ints
    rule_index, rule_keys, rule_q, rule_uses = w.rule_index, w.rule_keys, w.rule_q, w.rule_uses
    hash_keys, hash_slots, slot_key, rows = w.hash_keys, w.hash_slots, w.slot_key, w.rows
    learner_floats, cnt = w.learner_floats, w.cnt
    float_params, int_params = w.float_params, w.int_params
    if robot_ints[i, R_STATE] == 0:
        robot_floats[i, R_REWARD] = 0.0
        return
    key, _, _, _ = observe(world, i, False, -1, False)
    next_rule = lookup(rule_index, rule_keys, rule_q, rule_uses, cnt, key)
    reward = move_reward(pos, robot_floats, robot_ints, float_params, i)
    robot_floats[i, R_REWARD] = reward
    learner_floats[i, 0] += reward
    if reward > 0.0:
        learner_floats[i, 1] += reward
    elif reward < 0.0:
        learner_floats[i, 2] -= reward
    rule = robot_ints[i, R_RULE]
    if rule == 0:
        return
    action = robot_ints[i, R_ACTION]
    alpha = float_params[F_ALPHA]
    gamma = float_params[F_GAMMA]
    table = int_params[I_TABLE]
    if table == SHARED:
        row = rule_q[rule]
        row[action] = (1.0 - alpha) * row[action] + alpha * (
            reward + gamma * _row_max(rule_q[next_rule])
        )
        return
    max_rules = int_params[I_MAX_RULES]
    slot = find_row(hash_keys, hash_slots, max_rules, i, rule)
    if slot < 0:
        slot = add_row(hash_keys, hash_slots, slot_key, rows, cnt, max_rules, i, rule)
    nxt = find_row(hash_keys, hash_slots, max_rules, i, next_rule)
    next_max = _row_max(rows[nxt]) if nxt >= 0 else 0.0
    old = rows[slot, action]
    new = (1.0 - alpha) * old + alpha * (reward + gamma * next_max)
    rows[slot, action] = new
    if table == TEAM:
        rule_q[rule, action] += learner_floats[i, 3] * (new - old)


# -- the preys (models.pursuit.agents.Prey) and the surround rules -----------------------------
@_jit
def blocked_mask(world, j):
    """:func:`seqq.surround.blocked_mask` for robot ``j``."""
    w = _deref(world)
    pos, robot_floats, near = w.pos, w.robot_floats, w.near
    prey_rays, prey_cached_at = w.prey_rays, w.prey_cached_at
    float_params, int_params = w.float_params, w.int_params
    x = pos[j, 0]
    y = pos[j, 1]
    width = float_params[F_WIDTH]
    height = float_params[F_HEIGHT]
    radius = float_params[F_RADIUS]
    body = float_params[F_BODY]
    heading = robot_floats[j, R_HEADING]
    n = int_params[I_SECTORS]
    # every wall at least the radius away: the wall's mask is 0
    walls = not (x >= radius and width - x >= radius and y >= radius and height - y >= radius)
    full = (1 << n) - 1
    if body > 0.0:
        count = neighbours(world, j, radius + body, near)
        p = j - int_params[I_PRED]
        rays = prey_rays[p]  # this prey's boundary rays, kept while its heading stays
        if (walls or count > 0) and prey_cached_at[p, 3] != heading:  # NaN: none yet
            step = TWO_PI / n  # seqq.sensing.boundary_rays
            rays[1, 0], rays[0, 0] = _sincos(heading)
            for s in range(1, n):
                rays[1, s], rays[0, s] = _sincos(heading + s * step)
            prey_cached_at[p, 3] = heading
        mask = 0
        if walls:
            mask = wall_mask_rays(
                x, y, 0.0, width, 0.0, height, radius, heading, n, rays[0], rays[1]
            )
        for a in range(count):
            if mask == full:
                break
            k = near[a]
            mask |= disc_mask_rays(
                pos[k, 0] - x, pos[k, 1] - y, body, radius, heading, n, rays[0], rays[1]
            )
    else:
        mask = wall_mask(x, y, 0.0, width, 0.0, height, radius, heading, n) if walls else 0
        count = neighbours(world, j, radius, near)
        for a in range(count):
            k = near[a]
            mask |= 1 << sector_of(pos[k, 0] - x, pos[k, 1] - y, heading, n)
    return mask, count


@_jit_nrt
def inside_hull(world, j, bearings):
    """``PursuitModel._inside_predator_hull`` with :func:`seqq.surround.inside_hull`."""
    w = _deref(world)
    pos, float_params, int_params, near = w.pos, w.float_params, w.int_params, w.near
    count = neighbours(world, j, float_params[F_RADIUS], near)
    x = pos[j, 0]
    y = pos[j, 1]
    m = 0
    for a in range(count):
        k = near[a]
        if k < int_params[I_PRED]:
            px = pos[k, 0]
            py = pos[k, 1]
            if px != x or py != y:
                bearings[m] = _atan2(py - y, px - x)
                m += 1
    if m < 3:
        return False, count
    b = bearings[:m]
    b.sort()
    gap = b[0] + 2.0 * math.pi - b[m - 1]
    for a in range(m - 1):
        gap = _max(gap, b[a + 1] - b[a])
    return gap < math.pi, count


@_jit
def changed(world, x, y, reach, since):
    """:meth:`seqq.arena.Arena.changed`."""
    w = _deref(world)
    cell_lists, cnt, float_params, int_params = w.cell_lists, w.cnt, w.float_params, w.int_params
    if cnt[C_MOVES] <= since:
        return False
    ny = int_params[I_NY]
    cx0, cx1, cy0, cy1 = cell_range(x, y, reach, float_params[F_CELL], int_params[I_NX], ny)
    for cx in range(cx0, cx1 + 1):
        base = cx * ny
        for c in range(base + cy0, base + cy1 + 1):
            if cell_lists[c, L_STAMP] > since:
                return True
    return False


@_jit
def prey_mask(world, j):
    """``Prey.sense``: :func:`blocked_mask`, computed again only when something near moved.

    ``prey_cached_at[p, :3]`` holds the prey's ``(x, y, heading)`` and ``prey_masks[p]`` the
    move count and the mask of its last computation (move count -1: none).
    """
    w = _deref(world)
    pos, robot_floats, cnt = w.pos, w.robot_floats, w.cnt
    prey_cached_at, prey_masks = w.prey_cached_at, w.prey_masks
    float_params, int_params = w.float_params, w.int_params
    p = j - int_params[I_PRED]
    x = pos[j, 0]
    y = pos[j, 1]
    heading = robot_floats[j, R_HEADING]
    since = prey_masks[p, 0]
    body = float_params[F_BODY]
    reach = float_params[F_RADIUS] + body if body > 0.0 else float_params[F_RADIUS]
    if (
        since >= 0
        and prey_cached_at[p, 0] == x
        and prey_cached_at[p, 1] == y
        and prey_cached_at[p, 2] == heading
        and not changed(world, x, y, reach, since)
    ):
        return prey_masks[p, 1], 0
    mask, count = blocked_mask(world, j)
    if count >= 0:
        prey_cached_at[p, 0] = x
        prey_cached_at[p, 1] = y
        prey_cached_at[p, 2] = heading
        prey_masks[p, 0] = cnt[C_MOVES]
        prey_masks[p, 1] = mask
    return mask, count


@_jit
def update_surrounded(world):
    """``PursuitModel._update_surrounded``."""
    w = _deref(world)
    robot_ints, free, cnt, scratch = w.robot_ints, w.free, w.cnt, w.scratch
    target_fields, target_index, claims = w.target_fields, w.target_index, w.claims
    int_params = w.int_params
    first_prey = int_params[I_PRED]
    full = (1 << int_params[I_SECTORS]) - 1
    for p in range(int_params[I_PREY]):
        if not free[p]:
            continue
        j = first_prey + p
        if int_params[I_HULL]:
            caught, _ = inside_hull(world, j, scratch[0])
        else:
            mask, _ = prey_mask(world, j)
            robot_ints[j, R_STATE] = mask
            caught = mask == full
        if caught:
            free[p] = False
            cnt[C_SURROUNDED] += 1
            k_forget(target_fields, target_index, claims, cnt, int_params, p)


@_jit
def prey_act(world, j, u):
    """``Prey.act``: flee into a free sector."""
    w = _deref(world)
    robot_ints, free, float_params, int_params = w.robot_ints, w.free, w.float_params, w.int_params
    if not free[j - int_params[I_PRED]]:
        return
    n = int_params[I_SECTORS]
    mask, _ = prey_mask(world, j)
    robot_ints[j, R_STATE] = mask
    n_free = n - count_bits(mask)
    if mask == 0 or n_free == 0:
        return
    sector = nth_free_sector(mask, n, min(int(u * n_free), n_free - 1))
    go(world, j, sector, float_params[F_PREY_STEP])


# -- whole steps -------------------------------------------------------------------------------
@_jit
def reset_claims(world):
    """No target of K claimed yet (``TargetPicker.reset`` with new claims)."""
    w = _deref(world)
    w.claims[:] = 0
    k_relevel(w.target_fields, w.target_index, w.int_params)
    w.cnt[C_K_LOW] = 0
    w.cnt[C_K_GRID] = -1


@_jit
def begin_step(world):
    """The start of a step: the step counted, its counters, claims and approach points reset."""
    w = _deref(world)
    cnt = w.cnt
    cnt[C_STEPS] += 1
    cnt[C_S0] = 0
    cnt[C_SEARCHING] = 0
    cnt[C_SECTOR1] = 0
    cnt[C_SECTOR4] = 0
    w.taken[:, :] = 0
    reset_claims(world)


@_jit
def end_step(world, u):
    """``PursuitModel.after_robots``, and ``trial_step`` counted on.

    The surround rule, the preys' flight (prey ``j`` uses ``u[j]``), the surround rule again,
    and the targets of K too old for ``target_ttl`` forgotten.
    """
    w = _deref(world)
    target_fields, target_index, claims, cnt = w.target_fields, w.target_index, w.claims, w.cnt
    int_params = w.int_params
    n_pred = int_params[I_PRED]
    n_prey = int_params[I_PREY]
    update_surrounded(world)
    for j in range(n_pred, n_pred + n_prey):
        prey_act(world, j, u[j])
    update_surrounded(world)
    ttl = int_params[I_TTL]
    if ttl >= 0:
        step = cnt[C_STEPS]
        for p in range(n_prey):
            if target_fields[p, K_IN] and step - target_fields[p, K_SEEN] > ttl:
                k_forget(target_fields, target_index, claims, cnt, int_params, p)
    cnt[C_TRIAL_STEP] += 1


@_jit
def run_steps(
    uniforms, pos, robot_floats, robot_ints, cell_lists, robot_links, target_xy, target_fields,
    target_index, offset_floors, free, claims, taken, rule_index, rule_keys, rule_q, rule_uses,
    hash_keys, hash_slots, slot_key, rows, learner_floats, approach_dirs, cnt, float_params,
    int_params, near, prey_rays, prey_cached_at, prey_masks, scratch, seen, out,
):  # fmt: skip
    """Run up to ``len(uniforms)`` steps; row t of ``uniforms`` has step t's uniform numbers.

    Returns ``(steps_run, status)``: :data:`ST_ENDED` when the last step ended the trial (its
    reporters are left to the caller, which ends the trial first), :data:`ST_GROW` when the
    tables need more room before the next step, :data:`ST_LIMIT` otherwise. ``near`` is a
    scratch buffer of at least one entry per robot.
    """
    world = _by_ref(
        World(
            pos, robot_floats, robot_ints, cell_lists, robot_links, target_xy, target_fields,
            target_index, offset_floors, free, claims, taken, rule_index, rule_keys, rule_q,
            rule_uses, hash_keys, hash_slots, slot_key, rows, learner_floats, approach_dirs, cnt,
            float_params, int_params, near, prey_rays, prey_cached_at, prey_masks, scratch, seen
        )
    )  # fmt: skip
    n_pred = int_params[I_PRED]
    n_prey = int_params[I_PREY]
    max_trial = int_params[I_MAX_TRIAL_STEPS]
    weights = scratch[3]
    sequential = int_params[I_SEQUENTIAL] != 0
    own = int_params[I_TABLE] != SHARED
    for s in range(uniforms.shape[0]):
        if own and (
            cnt[C_ROWS_USED] + n_pred > rows.shape[0]
            or 2 * (cnt[C_HASH_USED] + n_pred) > hash_keys.size
        ):
            return s, ST_GROW
        u = uniforms[s]
        begin_step(world)
        for k in range(3 * n_pred):
            # sequential: sense, act, learn for each predator in turn; else each phase for all
            if sequential:
                phase = k % 3
                i = k // 3
            else:
                phase = k // n_pred
                i = k % n_pred
            if phase == 0:
                sense(world, i)
            elif phase == 1:
                act(world, i, u[i])
            else:
                learn(world, i)
        end_step(world, u)
        if cnt[C_SURROUNDED] == n_prey or cnt[C_TRIAL_STEP] >= max_trial:
            return s + 1, ST_ENDED
        row = out[s]
        row[O_TRIAL_STEP] = cnt[C_TRIAL_STEP]
        row[O_SEARCHING] = cnt[C_SEARCHING]
        row[O_S0] = cnt[C_S0]
        row[O_SURROUNDED] = cnt[C_SURROUNDED]
        row[O_RULES] = cnt[C_RULES]
        row[O_TARGETS] = cnt[C_K_SIZE]
        row[O_SECTOR1] = cnt[C_SECTOR1]
        row[O_SECTOR4] = cnt[C_SECTOR4]
        report_weights(
            rule_index, rule_q, hash_keys, hash_slots, rows, float_params, int_params, weights,
            near, row,
        )  # fmt: skip
    return uniforms.shape[0], ST_LIMIT


# -- the environment's step (models.pursuit.env): given actions, nothing learned -------------
@_jit
def act_given(world, i, action):
    """``models.pursuit.parallel.act_given``: predator ``i`` moves along ``action`` as told."""
    w = _deref(world)
    robot_ints = w.robot_ints
    robot_ints[i, R_ACTION] = action
    if robot_ints[i, R_STATE] != 0:
        robot_ints[i, R_MODE] = TRACKING
        robot_ints[i, R_GOAL] = -1
    else:
        robot_ints[i, R_MODE] = GUIDED if robot_ints[i, R_GOAL] >= 0 else SEARCHING
    go(world, i, action, w.float_params[F_MAX_STEP])


@_jit
def observe_all(world, obs, with_target, keep):
    """``models.pursuit.parallel.observe_all``: every predator's observation into ``obs``.

    Row i: the sector bits of predator i's state; with ``with_target``, then the sector of
    the target of K it would head for (one bit, none when it senses a prey or K has nothing).
    The claims start afresh, as at the start of a step. With ``keep``, the preys sensed go
    into ``seen`` (``Predator.seen``), as :func:`observe` keeps them.
    """
    w = _deref(world)
    pos, robot_floats, robot_ints = w.pos, w.robot_floats, w.robot_ints
    target_xy, target_fields, target_index = w.target_xy, w.target_fields, w.target_index
    claims, cnt, float_params, int_params = w.claims, w.cnt, w.float_params, w.int_params
    n = int_params[I_SECTORS]
    first_prey = int_params[I_PRED]
    use_k = int_params[I_USE_K] != 0
    reset_claims(world)
    for i in range(first_prey):
        key, nearest, best, _ = observe(world, i, use_k, -1, keep)
        robot_ints[i, R_PREY] = nearest
        robot_floats[i, R_DIST] = math.sqrt(best) if nearest >= 0 else 0.0
        for b in range(n):
            obs[i, b] = (key >> b) & 1
        if not with_target:
            continue
        for b in range(n, 2 * n):
            obs[i, b] = 0
        goal = -1
        if key != 0:
            claim(
                target_xy, target_fields, target_index, claims, cnt, float_params, int_params,
                nearest - first_prey,
            )  # fmt: skip
        elif use_k:
            x = pos[i, 0]
            y = pos[i, 1]
            p = pick(world, x, y)
            if p >= 0:
                claim(target_xy, target_fields, target_index, claims, cnt, float_params,
                      int_params, p)  # fmt: skip
                goal = p + first_prey
                dx = target_xy[p, 0] - x
                dy = target_xy[p, 1] - y
                obs[i, n + sector_of(dx, dy, robot_floats[i, R_HEADING], n)] = 1
        robot_ints[i, R_GOAL] = goal


@_jit
def env_step(
    actions, uniforms, rewards, obs, team_reward, with_target, play, pos, robot_floats,
    robot_ints, cell_lists, robot_links, target_xy, target_fields, target_index, offset_floors,
    free, claims, taken, rule_index, rule_keys, rule_q, rule_uses, hash_keys, hash_slots,
    slot_key, rows, learner_floats, approach_dirs, cnt, float_params, int_params, near,
    prey_rays, prey_cached_at, prey_masks, scratch, seen,
):  # fmt: skip
    """One step of the environment, then the observations (``play`` 0: the observations only).

    Predator i senses and performs ``actions[i]`` and earns ``rewards[i]`` (the model's reward
    of its move, plus ``team_reward`` for each prey surrounded in the step), in index order;
    then the preys flee with the uniform numbers ``uniforms[j]`` and the surround rule runs
    (:func:`end_step`). Nothing is learned. :func:`observe_all` writes ``obs``.
    """
    world = _by_ref(
        World(
            pos, robot_floats, robot_ints, cell_lists, robot_links, target_xy, target_fields,
            target_index, offset_floors, free, claims, taken, rule_index, rule_keys, rule_q,
            rule_uses, hash_keys, hash_slots, slot_key, rows, learner_floats, approach_dirs, cnt,
            float_params, int_params, near, prey_rays, prey_cached_at, prey_masks, scratch, seen
        )
    )  # fmt: skip
    if play:
        play_given(world, actions, uniforms, rewards, team_reward, SENSE_RULES)
    observe_all(world, obs, with_target, True)


#: How :func:`play_given` senses: as the model (:func:`sense`, R's rule looked up), without R
#: (:func:`perceive`), or not at all: the state, the nearest prey, its distance and the preys
#: seen were sensed since nothing but the predator itself moved (:data:`SENSED`).
SENSE_RULES, SENSE_ONLY, SENSED = 0, 1, 2


@_jit
def play_given(world, actions, uniforms, rewards, team_reward, sensing):
    """The step of :func:`env_step` (without the observations), sensing by ``sensing``.

    R's rules only say which rule a predator would learn into, and K only the bits of the
    environment's ``observe_target``: the vector environment leaves R out, and K too without
    those bits; then a predator's sensing before it moves gives what the last observations
    gave (no prey has moved since, nor the predator), and is not done again (:data:`SENSED`).
    """
    w = _deref(world)
    pos, robot_floats, robot_ints, cnt = w.pos, w.robot_floats, w.robot_ints, w.cnt
    float_params, int_params = w.float_params, w.int_params
    begin_step(world)
    for i in range(int_params[I_PRED]):
        if sensing == SENSE_RULES:
            sense(world, i)
        elif sensing == SENSE_ONLY:
            perceive(world, i)
        act_given(world, i, actions[i])
        reward = 0.0
        if robot_ints[i, R_STATE] != 0:
            reward = move_reward(pos, robot_floats, robot_ints, float_params, i)
        robot_floats[i, R_REWARD] = reward
        rewards[i] = reward
    before = cnt[C_SURROUNDED]
    end_step(world, uniforms)
    caught = cnt[C_SURROUNDED] - before
    if caught > 0:
        for i in range(int_params[I_PRED]):
            rewards[i] += team_reward * caught


@_jit
def report_weights(
    rule_index, rule_q, hash_keys, hash_slots, rows, float_params, int_params, weights, slots, row
):
    """The Figure 5 reporters W1_a1, W1_a8, W4_a4 and W4_a5 into ``row``."""
    n = int_params[I_SECTORS]
    columns = (O_W1_A1, O_W1_A8, O_W4_A4, O_W4_A5)
    sectors = (1, 1, 4, 4)
    actions = (1, 8, 4, 5)
    done = -1
    for c in range(4):
        sector = sectors[c]
        action = actions[c]
        if max(sector, action) > n:
            row[columns[c]] = math.nan
            continue
        if sector != done:
            rule_weights(
                rule_index, rule_q, hash_keys, hash_slots, rows, float_params, int_params,
                1 << (sector - 1), weights, slots,
            )  # fmt: skip
            done = sector
        row[columns[c]] = weights[action - 1]


@_jit_nrt
def weights_of(
    rule_index, rule_q, hash_keys, hash_slots, rows, float_params, int_params, key, out
):
    """:func:`rule_weights`, for callers outside the kernel."""
    slots = np.empty(int_params[I_PRED], dtype=np.int64)
    rule_weights(
        rule_index, rule_q, hash_keys, hash_slots, rows, float_params, int_params, key, out, slots
    )
