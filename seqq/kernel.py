"""The compiled step of the pursuit model (``engine="fast"``), over plain arrays.

One call of :func:`run_steps` runs whole model steps: every predator senses, acts and learns
(section 4.3), the preys flee, the surround rule is applied, and the reporters of the step are
written. It does, float operation for float operation and random number for random number,
what the Mesa agents of :mod:`models.pursuit.agents` do with :mod:`seqq.arena`,
:mod:`seqq.guidance`, :mod:`seqq.learning` and :mod:`seqq.learners`, so that both engines give
the same trajectories, rules, Q-values and DataCollector rows (``tests/test_fast.py`` checks
it). Three things make that exact:

- The sensing primitives of :mod:`seqq.sensing` are compiled from their own source, with
  ``math.hypot`` bound to :func:`cpython_hypot`, a copy of CPython's algorithm (numba's
  ``hypot`` is libm's, which differs in the last bit about once in 200 calls).
- ``a ** 2`` in the Python code is ``pow(a, 2.0)`` of the C library; numba would turn a
  constant exponent into ``a * a``, which rounds differently about once in 1,000 calls, so the
  exponent ``two`` comes in at run time.
- Python's ``min``/``max`` of two floats are spelled out (:func:`_min`, :func:`_max`), so that
  signed zeros come out as in CPython.

The robots' cell lists are linked lists that keep the order of Python's lists (append at the
end, remove in place), because the order in which a predator meets preys decides the order of
the knowledge base K, and so ties between targets.

The layout of the arrays is set by :class:`models.pursuit.fast.FastEngine`, which owns them.
"""

from __future__ import annotations

import hashlib
import math
import types as pytypes
from pathlib import Path

import numba
import numpy as np
from numba.core import cgutils, types
from numba.extending import intrinsic

from seqq import sensing

__all__ = ["cpython_hypot", "run_steps"]

TWO_PI = 2.0 * math.pi
AXIS_TOLERANCE = 1e-12
CONTACT_MARGIN = 1e-9
_DBL_MIN = 2.2250738585072014e-308
_SPLIT = 134217729.0  # 2 ** 27 + 1, Veltkamp's splitter


def _drop_stale_cache() -> None:
    """Delete this module's compiled cache when :mod:`seqq.sensing` changed since it was built.

    numba checks only the source file of the function it caches; the kernel compiles the
    sensing primitives into itself, so their file must count too.
    """
    folder = Path(__file__).with_name("__pycache__")
    digest = hashlib.sha256(Path(sensing.__file__).read_bytes()).hexdigest()
    stamp = folder / "kernel.sensing.sha256"
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    try:
        for path in folder.glob("kernel.*.nb[ic]"):
            path.unlink()
        folder.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass  # a read-only install: numba then does not cache either


_drop_stale_cache()
_jit = numba.njit(cache=True, nogil=True)
#: The smallest helpers are inlined into their callers. The entry points hand
#: :func:`unmanaged` arrays down, so a call costs no atomic reference counting (a call with k
#: arrays would otherwise cost 2k atomic operations). Inlining everything would remove the
#: calls too, but makes numba compile for minutes.
_inline = numba.njit(cache=True, nogil=True, inline="always")

# -- column layout, shared with models.pursuit.fast -------------------------------------------
# fp (float parameters)
F_WIDTH, F_HEIGHT, F_RADIUS, F_R2, F_MAX_STEP, F_PREY_STEP, F_MIN_DIST = range(7)
F_BODY, F_SECTOR_WIDTH, F_CELL, F_ALPHA, F_GAMMA, F_R_APPROACH, F_R_AWAY = range(7, 14)
F_EPSILON, F_TWO, F_KCELL = 14, 15, 16
N_FP = 17
# ip (integer parameters)
I_PRED, I_PREY, I_SECTORS, I_NX, I_NY, I_TABLE, I_USE_K, I_SEQUENTIAL = range(8)
I_EGO, I_HULL, I_TTL, I_MAX_TRIAL_STEPS, I_MAX_RULES, I_KGX, I_KGY, I_KM = range(8, 16)
N_IP = 16
# cnt (counters)
C_S0, C_SEARCHING, C_SECTOR1, C_SECTOR4, C_RULES, C_K_NEXT, C_K_SIZE = range(7)
C_STEPS, C_TRIAL_STEP, C_HASH_USED, C_ROWS_USED, C_SURROUNDED, C_MOVES = range(7, 13)
N_CNT = 13
# cl (per cell): heads and tails of the two lists, and the cell's stamp (seqq.arena)
L_STAMP = 4
# rf (robot floats), ri (robot ints)
R_HEADING, R_DIST, R_REWARD = range(3)
R_STATE, R_RULE, R_ACTION, R_MODE, R_PREY, R_GOAL, R_CELL = range(7)
# ki (per prey): in K, moving, seen at, order in K; and its place in the index of K: grid
# cell, next and previous in that cell, next and previous in its claim level
K_IN, K_MOVING, K_SEEN, K_ORDER, K_CELL, K_GNEXT, K_GPREV, K_LNEXT, K_LPREV = range(9)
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


# -- arrays without reference counts ------------------------------------------------------------
@intrinsic
def unmanaged(typingctx, arr):
    """A view of ``arr`` that no reference count tracks (its owner keeps it alive).

    Passing such views to the inlined helpers compiles to plain loads and stores; the entry
    points call it on every array they are given, which the caller holds for the call.
    """
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, signature, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        dst = context.make_array(arr)(context, builder)
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        dst.parent = cgutils.get_null_value(dst.parent.type)
        dst.nitems = src.nitems
        dst.itemsize = src.itemsize
        dst.data = src.data
        dst.shape = src.shape
        dst.strides = src.strides
        return dst._getvalue()

    return arr(arr), codegen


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


@_jit
def cpython_hypot(dx: float, dy: float) -> float:
    """``math.hypot(dx, dy)`` as CPython 3.11 computes it (``vector_norm``).

    Equal to it bit for bit for normal floats (tested); with subnormal arguments (below
    2.2e-308) the last bit may differ, which distances in an arena never meet.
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


@numba.njit(cache=True, inline="always")
def _min(a: float, b: float) -> float:
    """Python's ``min(a, b)``."""
    return b if b < a else a


@numba.njit(cache=True, inline="always")
def _max(a: float, b: float) -> float:
    """Python's ``max(a, b)``."""
    return b if b > a else a


# -- the sensing primitives, compiled from seqq.sensing's own source ----------------------------
def _compile_sensing() -> dict:
    cmath = pytypes.ModuleType("cpython_math")
    for name in ("atan2", "cos", "sin", "sqrt", "pi", "inf", "nan", "isinf", "isnan"):
        setattr(cmath, name, getattr(math, name))
    cmath.hypot = cpython_hypot
    space = dict(vars(sensing))
    space["math"] = cmath
    names = (
        "sector_of_angle",
        "sector_of",
        "_segment_distance",
        "_trivial_disc_mask",
        "disc_mask_rays",
        "_ray_cosine",
        "_wall_sectors",
        "wall_mask",
        "count_bits",
        "nth_free_sector",
    )
    for name in names:
        fn = getattr(sensing, name)
        copy = pytypes.FunctionType(fn.__code__, space, fn.__name__, fn.__defaults__)
        copy.__qualname__ = fn.__qualname__
        space[name] = numba.njit(cache=True)(copy)
    return space


_S = _compile_sensing()
sector_of = _S["sector_of"]
disc_mask_rays = _S["disc_mask_rays"]
wall_mask = _S["wall_mask"]
count_bits = _S["count_bits"]
nth_free_sector = _S["nth_free_sector"]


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
def _unlink(cl, rl, c, i, lst):
    prev = rl[i, 2 * lst + 1]
    nxt = rl[i, 2 * lst]
    if prev >= 0:
        rl[prev, 2 * lst] = nxt
    else:
        cl[c, 2 * lst] = nxt
    if nxt >= 0:
        rl[nxt, 2 * lst + 1] = prev
    else:
        cl[c, 2 * lst + 1] = prev


@_inline
def _append(cl, rl, c, i, lst):
    tail = cl[c, 2 * lst + 1]
    rl[i, 2 * lst] = -1
    rl[i, 2 * lst + 1] = tail
    if tail >= 0:
        rl[tail, 2 * lst] = i
    else:
        cl[c, 2 * lst] = i
    cl[c, 2 * lst + 1] = i


@_jit
def link_all(order, cell, cl, rl, n_pred):
    """Build the lists from scratch: robot ``order[k]`` goes into cell ``cell[k]``, in order."""
    cl[:, :] = -1
    cl[:, L_STAMP] = 0
    rl[:, :] = -1
    for k in range(order.size):
        i = order[k]
        c = cell[k]
        _append(cl, rl, c, i, 0)
        if i >= n_pred:
            _append(cl, rl, c, i, 1)


@_jit
def dump_lists(cl, rl, lst):
    """Every cell's list ``lst`` in order: ``(members, counts)``, cell after cell."""
    members = np.empty(rl.shape[0], dtype=np.int64)
    counts = np.zeros(cl.shape[0], dtype=np.int64)
    m = 0
    for c in range(cl.shape[0]):
        j = cl[c, 2 * lst]
        while j >= 0:
            members[m] = j
            m += 1
            counts[c] += 1
            j = rl[j, 2 * lst]
    return members[:m], counts


@_jit
def set_position(pos, ri, cl, rl, cnt, fp, ip, i, x, y):
    """:meth:`seqq.arena.Arena.set_position`."""
    pos[i, 0] = x
    pos[i, 1] = y
    size = fp[F_CELL]
    nx = ip[I_NX]
    ny = ip[I_NY]
    cx = int(x / size)
    cy = int(y / size)
    c = (cx if cx < nx else nx - 1) * ny + (cy if cy < ny else ny - 1)
    old = ri[i, R_CELL]
    cnt[C_MOVES] += 1
    moves = cnt[C_MOVES]
    if c != old:
        layer = i >= ip[I_PRED]
        if old >= 0:
            _unlink(cl, rl, old, i, 0)
            cl[old, L_STAMP] = moves
            if layer:
                _unlink(cl, rl, old, i, 1)
        _append(cl, rl, c, i, 0)
        if layer:
            _append(cl, rl, c, i, 1)
        ri[i, R_CELL] = c
    cl[c, L_STAMP] = moves


@_jit
def is_free(pos, cl, rl, fp, ip, x, y, clearance, exclude):
    """:meth:`seqq.arena.Arena.is_free`."""
    c2 = clearance * clearance
    ny = ip[I_NY]
    cx0, cx1, cy0, cy1 = cell_range(x, y, clearance, fp[F_CELL], ip[I_NX], ny)
    for cx in range(cx0, cx1 + 1):
        base = cx * ny
        for c in range(base + cy0, base + cy1 + 1):
            j = cl[c, 0]
            while j >= 0:
                if j != exclude:
                    dx = pos[j, 0] - x
                    dy = pos[j, 1] - y
                    if dx * dx + dy * dy < c2:
                        return False
                j = rl[j, 0]
    return True


@_jit
def neighbours(pos, cl, rl, fp, ip, i, reach, out):
    """:meth:`seqq.arena.Arena.neighbours` into ``out`` (one entry per robot); returns how many."""
    x = pos[i, 0]
    y = pos[i, 1]
    r2 = reach * reach
    ny = ip[I_NY]
    cx0, cx1, cy0, cy1 = cell_range(x, y, reach, fp[F_CELL], ip[I_NX], ny)
    n = 0
    for cx in range(cx0, cx1 + 1):
        base = cx * ny
        for c in range(base + cy0, base + cy1 + 1):
            j = cl[c, 0]
            while j >= 0:
                if j != i:
                    dx = pos[j, 0] - x
                    dy = pos[j, 1] - y
                    if dx * dx + dy * dy <= r2:
                        out[n] = j
                        n += 1
                j = rl[j, 0]
    return n


@_jit
def free_travel(pos, cl, rl, fp, ip, i, ux, uy, length):
    """:meth:`seqq.arena.Arena.free_travel`."""
    x = pos[i, 0]
    y = pos[i, 1]
    width = fp[F_WIDTH]
    height = fp[F_HEIGHT]
    t = length
    if ux > AXIS_TOLERANCE:
        t = _min(t, (width - x) / ux)
    elif ux < -AXIS_TOLERANCE:
        t = _min(t, -x / ux)
    if uy > AXIS_TOLERANCE:
        t = _min(t, (height - y) / uy)
    elif uy < -AXIS_TOLERANCE:
        t = _min(t, -y / uy)
    d = fp[F_MIN_DIST]
    if d > 0.0 and t > 0.0:
        d2 = d * d
        reach = t + d
        size = fp[F_CELL]
        ny = ip[I_NY]
        cx0, cx1, cy0, cy1 = cell_range(x, y, reach, size, ip[I_NX], ny)
        grow = d + 1e-9 * (reach + width + height)
        ex = x + t * ux
        ey = y + t * uy
        k = int(((x if x < ex else ex) - grow) / size)
        if k > cx0:
            cx0 = k
        k = int(((x if x > ex else ex) + grow) / size)
        if k < cx1:
            cx1 = k
        k = int(((y if y < ey else ey) - grow) / size)
        if k > cy0:
            cy0 = k
        k = int(((y if y > ey else ey) + grow) / size)
        if k < cy1:
            cy1 = k
        for cx in range(cx0, cx1 + 1):
            base = cx * ny
            for c in range(base + cy0, base + cy1 + 1):
                j = cl[c, 0]
                while j >= 0:
                    if j != i:
                        fx = x - pos[j, 0]
                        fy = y - pos[j, 1]
                        b = fx * ux + fy * uy
                        if b < 0.0:
                            disc = b * b - (fx * fx + fy * fy - d2)
                            if disc > 0.0:
                                t_hit = -b - math.sqrt(disc)
                                if t_hit < t:
                                    t = t_hit
                    j = rl[j, 0]
    if t < length:
        return _max(0.0, t - CONTACT_MARGIN)
    return t


@_jit
def move(pos, ri, cl, rl, cnt, fp, ip, i, angle, length):
    """:meth:`seqq.arena.Arena.move`."""
    ux = math.cos(angle)
    uy = math.sin(angle)
    t = free_travel(pos, cl, rl, fp, ip, i, ux, uy, length)
    if t > 0.0:
        nx = _min(_max(pos[i, 0] + t * ux, 0.0), fp[F_WIDTH])
        ny = _min(_max(pos[i, 1] + t * uy, 0.0), fp[F_HEIGHT])
        set_position(pos, ri, cl, rl, cnt, fp, ip, i, nx, ny)


@_jit
def go(pos, rf, ri, cl, rl, cnt, fp, ip, i, action, length):
    """``Robot._go``: move along the centre of sector ``action`` and face that way."""
    angle = rf[i, R_HEADING] + (action + 0.5) * fp[F_SECTOR_WIDTH]
    move(pos, ri, cl, rl, cnt, fp, ip, i, angle, length)
    if ip[I_EGO]:
        rf[i, R_HEADING] = angle % TWO_PI


# -- the knowledge base K and the rules repository R ------------------------------------------
# K is indexed two ways, so that choosing a target does not scan it: a grid of its targets by
# position (heads kh[0:G]) and a list per claim count (heads kh[G:G+L], counts kh[G+L:G+2L]);
# kh[G+2L:] holds the grid's cell offsets, nearest first, and kfl their distance floors.
@_inline
def _k_cell(fp, ip, x, y):
    size = fp[F_KCELL]
    cx = min(max(int(x / size), 0), ip[I_KGX] - 1)
    cy = min(max(int(y / size), 0), ip[I_KGY] - 1)
    return cx * ip[I_KGY] + cy


@_inline
def _k_link(ki, kh, p, head, nxt, prv):
    first = kh[head]
    ki[p, nxt] = first
    ki[p, prv] = -1
    if first >= 0:
        ki[first, prv] = p
    kh[head] = p


@_inline
def _k_unlink(ki, kh, p, head, nxt, prv):
    a = ki[p, prv]
    b = ki[p, nxt]
    if a >= 0:
        ki[a, nxt] = b
    else:
        kh[head] = b
    if b >= 0:
        ki[b, prv] = a


@_inline
def _k_levels(ip):
    """``(first level head, first level count, levels)`` in kh."""
    g = ip[I_KGX] * ip[I_KGY]
    levels = ip[I_PRED] + 2
    return g, g + levels, levels


@_inline
def k_level_add(ki, kh, ip, p, level):
    heads, counts, _ = _k_levels(ip)
    _k_link(ki, kh, p, heads + level, K_LNEXT, K_LPREV)
    kh[counts + level] += 1


@_inline
def k_level_remove(ki, kh, ip, p, level):
    heads, counts, _ = _k_levels(ip)
    _k_unlink(ki, kh, p, heads + level, K_LNEXT, K_LPREV)
    kh[counts + level] -= 1


@_inline
def claim(ki, kh, claims, ip, p):
    """One more claim on prey number ``p`` in this step (``TargetPicker.claim``)."""
    level = claims[p]
    claims[p] = level + 1
    if ki[p, K_IN]:
        k_level_remove(ki, kh, ip, p, level)
        k_level_add(ki, kh, ip, p, level + 1)


@_inline
def k_relevel(ki, kh, ip):
    """Every target of K back to claim level 0 (the claims were reset)."""
    heads, counts, levels = _k_levels(ip)
    kh[heads : heads + levels] = -1
    kh[counts : counts + levels] = 0
    for p in range(ip[I_PREY]):
        if ki[p, K_IN]:
            k_level_add(ki, kh, ip, p, 0)


@_jit
def k_reindex(kf, ki, kh, claims, fp, ip):
    """Build the index of K from scratch (after a push, or when the claims are reset)."""
    heads, _, levels = _k_levels(ip)
    kh[: heads + 2 * levels] = -1
    kh[heads + levels : heads + 2 * levels] = 0
    for p in range(ip[I_PREY]):
        if ki[p, K_IN]:
            cell = _k_cell(fp, ip, kf[p, 0], kf[p, 1])
            ki[p, K_CELL] = cell
            _k_link(ki, kh, p, cell, K_GNEXT, K_GPREV)
            k_level_add(ki, kh, ip, p, claims[p])


@_inline
def k_observe(kf, ki, kh, claims, cnt, fp, ip, p, x, y, step):
    """:meth:`seqq.knowledge.KnowledgeBase.observe` for prey number ``p``."""
    if ki[p, K_IN] == 0:
        ki[p, K_IN] = 1
        kf[p, 0] = x
        kf[p, 1] = y
        ki[p, K_MOVING] = 0
        ki[p, K_SEEN] = step
        ki[p, K_ORDER] = cnt[C_K_NEXT]
        cnt[C_K_NEXT] += 1
        cnt[C_K_SIZE] += 1
        cell = _k_cell(fp, ip, x, y)
        ki[p, K_CELL] = cell
        _k_link(ki, kh, p, cell, K_GNEXT, K_GPREV)
        k_level_add(ki, kh, ip, p, claims[p])
    else:
        ki[p, K_MOVING] = 1 if (kf[p, 0] != x or kf[p, 1] != y) else 0
        kf[p, 0] = x
        kf[p, 1] = y
        ki[p, K_SEEN] = step
        cell = _k_cell(fp, ip, x, y)
        if cell != ki[p, K_CELL]:
            _k_unlink(ki, kh, p, ki[p, K_CELL], K_GNEXT, K_GPREV)
            ki[p, K_CELL] = cell
            _k_link(ki, kh, p, cell, K_GNEXT, K_GPREV)


@_inline
def k_forget(ki, kh, claims, cnt, ip, p):
    """:meth:`seqq.knowledge.KnowledgeBase.forget` for prey number ``p``."""
    if ki[p, K_IN]:
        ki[p, K_IN] = 0
        cnt[C_K_SIZE] -= 1
        _k_unlink(ki, kh, p, ki[p, K_CELL], K_GNEXT, K_GPREV)
        k_level_remove(ki, kh, ip, p, claims[p])


@_inline
def lookup(rindex, rkeys, rq, ruses, cnt, key):
    """:meth:`seqq.knowledge.RulesRepository.lookup`."""
    rule = rindex[key]
    if rule < 0:
        rule = cnt[C_RULES]
        rindex[key] = rule
        rkeys[rule] = key
        rq[rule, :] = 0.0
        ruses[rule] = 0
        cnt[C_RULES] += 1
    return rule


@_inline
def _hash(key, mask):
    return (key * 2654435761) & mask


@_inline
def find_row(hkey, hslot, max_rules, i, rule):
    """The row of robot ``i``'s own table for ``rule``, or -1."""
    key = i * max_rules + rule
    mask = hkey.size - 1
    h = _hash(key, mask)
    while True:
        k = hkey[h]
        if k == key:
            return hslot[h]
        if k < 0:
            return -1
        h = (h + 1) & mask


@_jit
def add_row(hkey, hslot, slot_key, rows, cnt, max_rules, i, rule):
    """A new zero row of robot ``i``'s own table for ``rule`` (the caller checked space)."""
    key = i * max_rules + rule
    mask = hkey.size - 1
    h = _hash(key, mask)
    while hkey[h] >= 0:
        h = (h + 1) & mask
    slot = cnt[C_ROWS_USED]
    cnt[C_ROWS_USED] += 1
    cnt[C_HASH_USED] += 1
    hkey[h] = key
    hslot[h] = slot
    slot_key[slot] = key
    rows[slot, :] = 0.0
    return slot


@_jit
def rebuild_hash(hkey, hslot, slot_key, used):
    """Index rows ``0 .. used - 1`` by their keys."""
    hkey[:] = -1
    mask = hkey.size - 1
    for slot in range(used):
        key = slot_key[slot]
        h = _hash(key, mask)
        while hkey[h] >= 0:
            h = (h + 1) & mask
        hkey[h] = key
        hslot[h] = slot


@_inline
def _row_max(row):
    best = row[0]
    for k in range(1, row.size):
        if row[k] > best:
            best = row[k]
    return best


@_jit
def sample_action(q, epsilon, u):
    """:func:`seqq.learning.sample_action`."""
    n = q.size
    if u < epsilon and epsilon / n > 0.0:
        return min(int(u / epsilon * n), n - 1)
    best = _row_max(q)
    count = 0
    first = -1
    for k in range(n):
        if q[k] == best:
            if count == 0:
                first = k
            count += 1
    if count == 1:
        return first
    v = (u - epsilon) / (1.0 - epsilon)
    pick = min(int(v * count), count - 1)
    for k in range(n):
        if q[k] == best:
            if pick == 0:
                return k
            pick -= 1
    return first


@_jit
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
def rule_weights(rindex, rq, hkey, hslot, rows, fp, ip, key, out):
    """:meth:`models.pursuit.model.PursuitModel.rule_weights` into ``out``."""
    n = ip[I_SECTORS]
    eps = fp[F_EPSILON]
    rule = rindex[key]
    out[:] = 0.0
    if rule >= 0 and ip[I_TABLE] != PRIVATE:
        _add_weights(out, rq[rule], eps)
        return
    count = 0
    if rule >= 0:
        for i in range(ip[I_PRED]):
            slot = find_row(hkey, hslot, ip[I_MAX_RULES], i, rule)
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
@_jit
def observe(pos, rf, cl, rl, kf, ki, kh, claims, free, cnt, fp, ip, i, record, goal):
    """``Predator._observe``: returns ``(key, nearest, best_d2, goal_seen)``."""
    x = pos[i, 0]
    y = pos[i, 1]
    r2 = fp[F_R2]
    n = ip[I_SECTORS]
    heading = rf[i, R_HEADING]
    first_prey = ip[I_PRED]
    ny = ip[I_NY]
    key = 0
    nearest = -1
    best = math.inf
    goal_seen = False
    cx0, cx1, cy0, cy1 = cell_range(x, y, fp[F_RADIUS], fp[F_CELL], ip[I_NX], ny)
    for cx in range(cx0, cx1 + 1):
        base = cx * ny
        for c in range(base + cy0, base + cy1 + 1):
            j = cl[c, 2]
            while j >= 0:
                if free[j - first_prey]:
                    dx = pos[j, 0] - x
                    dy = pos[j, 1] - y
                    d2 = dx * dx + dy * dy
                    if d2 <= r2:
                        key |= 1 << sector_of(dx, dy, heading, n)
                        if j == goal:
                            goal_seen = True
                        if d2 < best or (d2 == best and j < nearest):
                            best = d2
                            nearest = j
                        if record:
                            k_observe(
                                kf, ki, kh, claims, cnt, fp, ip, j - first_prey, pos[j, 0],
                                pos[j, 1], cnt[C_STEPS],
                            )  # fmt: skip
                j = rl[j, 2]
    return key, nearest, best, goal_seen


@_jit
def sense(pos, rf, ri, cl, rl, kf, ki, kh, free, claims, rindex, rkeys, rq, ruses, cnt, fp, ip, i):
    """``Predator.sense``: steps (3.1)-(3.3)."""
    use_k = ip[I_USE_K] != 0
    goal = ri[i, R_GOAL]
    key, nearest, best, goal_seen = observe(
        pos, rf, cl, rl, kf, ki, kh, claims, free, cnt, fp, ip, i, use_k, goal
    )
    ri[i, R_STATE] = key
    ri[i, R_PREY] = nearest
    rf[i, R_DIST] = math.sqrt(best) if nearest >= 0 else 0.0
    ri[i, R_RULE] = lookup(rindex, rkeys, rq, ruses, cnt, key)
    first_prey = ip[I_PRED]
    if use_k and goal >= 0 and not goal_seen and ki[goal - first_prey, 0]:
        g = goal - first_prey
        two = fp[F_TWO]
        near = math.pow(kf[g, 0] - pos[i, 0], two) + math.pow(kf[g, 1] - pos[i, 1], two)
        if near <= fp[F_R2]:
            k_forget(ki, kh, claims, cnt, ip, g)
    if key == 0:
        cnt[C_S0] += 1
        if not (use_k and cnt[C_K_SIZE] > 0):
            cnt[C_SEARCHING] += 1
    else:
        if key & 1:
            cnt[C_SECTOR1] += 1
        if key & 8:
            cnt[C_SECTOR4] += 1
        claim(ki, kh, claims, ip, nearest - first_prey)


@_inline
def _nearer(kf, ki, two, x, y, p, best, best_d2, best_order):
    """``(best, best_d2, best_order)`` after comparing target ``p`` (of the same claims)."""
    dx = kf[p, 0] - x
    dy = kf[p, 1] - y
    if best >= 0 and dx * dx + dy * dy > best_d2 * (1.0 + 1e-12):
        return best, best_d2, best_order  # plainly farther: no need for the pow form
    d2 = math.pow(dx, two) + math.pow(dy, two)
    order = ki[p, K_ORDER]
    if best < 0 or d2 < best_d2 or (d2 == best_d2 and order < best_order):
        return p, d2, order
    return best, best_d2, best_order


@_jit
def pick(kf, ki, kh, kfl, claims, fp, ip, x, y, total):
    """:func:`seqq.guidance.pick_target`: the least-claimed target, the nearest, the oldest.

    The same choice as a scan of K, found as :class:`seqq.guidance.TargetPicker` finds it:
    the targets of the lowest claim level are scanned when they are few; otherwise the grid of
    K is searched nearest cell first, and the search stops when no unvisited cell can hold a
    target as near (``kfl``: lower bounds of the distance to each cell offset, with a margin
    far above rounding). The distance is Python's ``(t.x - x) ** 2 + (t.y - y) ** 2``, two
    calls of ``pow``; a target whose plain ``dx * dx + dy * dy`` exceeds the best so far by
    far more than the two forms can differ is passed over without them. ``total`` is the
    number of targets in K.
    """
    size = ip[I_PREY]
    heads, counts, levels = _k_levels(ip)
    level = 0
    while level < levels and kh[counts + level] == 0:
        level += 1
    if level == levels:
        return -1
    two = fp[F_TWO]
    best = -1
    best_d2 = 0.0
    best_order = 0
    group = kh[counts + level]
    if group <= 12 or group * group <= total or size <= 12:
        p = kh[heads + level]
        while p >= 0:
            best, best_d2, best_order = _nearer(kf, ki, two, x, y, p, best, best_d2, best_order)
            p = ki[p, K_LNEXT]
        return best
    gx = ip[I_KGX]
    gy = ip[I_KGY]
    cell = fp[F_KCELL]
    qx = min(max(int(x / cell), 0), gx - 1)
    qy = min(max(int(y / cell), 0), gy - 1)
    offsets = heads + 2 * levels
    for k in range(ip[I_KM]):
        if best >= 0 and kfl[k] > best_d2:
            break
        cx = qx + kh[offsets + 2 * k]
        cy = qy + kh[offsets + 2 * k + 1]
        if cx < 0 or cx >= gx or cy < 0 or cy >= gy:
            continue
        p = kh[cx * gy + cy]
        while p >= 0:
            if claims[p] == level:
                best, best_d2, best_order = _nearer(
                    kf, ki, two, x, y, p, best, best_d2, best_order
                )
            p = ki[p, K_GNEXT]
    return best


@_jit
def approach_point(pos, cl, rl, kf, taken, dirs, fp, ip, i, p, scratch, ks):
    """:func:`seqq.guidance.approach_point` for prey number ``p``."""
    d = fp[F_MIN_DIST]
    two = fp[F_TWO]
    x = pos[i, 0]
    y = pos[i, 1]
    w = fp[F_WIDTH]
    h = fp[F_HEIGHT]
    tx = kf[p, 0]
    ty = kf[p, 1]
    n = ip[I_SECTORS]
    keys = scratch[0]
    pxs = scratch[1]
    pys = scratch[2]
    m = 0
    for k in range(n):
        if taken[p, k]:
            continue
        px = tx + d * dirs[k, 0]
        py = ty + d * dirs[k, 1]
        if 0.0 <= px <= w and 0.0 <= py <= h:
            key = math.pow(px - x, two) + math.pow(py - y, two)
            # insertion by (key, k); k only grows, so ties keep their order
            at = m
            while at > 0 and keys[at - 1] > key:
                keys[at] = keys[at - 1]
                ks[at] = ks[at - 1]
                pxs[at] = pxs[at - 1]
                pys[at] = pys[at - 1]
                at -= 1
            keys[at] = key
            ks[at] = k
            pxs[at] = px
            pys[at] = py
            m += 1
    for a in range(m):
        if is_free(pos, cl, rl, fp, ip, pxs[a], pys[a], d / 2.0, i):
            taken[p, ks[a]] = 1
            return pxs[a], pys[a]
    return tx, ty


@_jit
def act(
    pos,
    rf,
    ri,
    cl,
    rl,
    kf,
    ki,
    kh,
    kfl,
    claims,
    taken,
    rq,
    ruses,
    hkey,
    hslot,
    rows,
    dirs,
    cnt,
    fp,
    ip,
    i,
    u,
    scratch,
    near,
):
    """``Predator.act``: step (3.4)."""
    n = ip[I_SECTORS]
    if ri[i, R_STATE] != 0:
        ri[i, R_MODE] = TRACKING
        ri[i, R_GOAL] = -1
        rule = ri[i, R_RULE]
        ruses[rule] += 1
        if ip[I_TABLE] == PRIVATE:
            slot = find_row(hkey, hslot, ip[I_MAX_RULES], i, rule)
            q = rows[slot] if slot >= 0 else rq[0]
        else:
            q = rq[rule]
        action = sample_action(q, fp[F_EPSILON], u)
        ri[i, R_ACTION] = action
        go(pos, rf, ri, cl, rl, cnt, fp, ip, i, action, fp[F_MAX_STEP])
        return
    x = pos[i, 0]
    y = pos[i, 1]
    target = pick(kf, ki, kh, kfl, claims, fp, ip, x, y, cnt[C_K_SIZE]) if ip[I_USE_K] else -1
    if target < 0:
        ri[i, R_MODE] = SEARCHING
        ri[i, R_GOAL] = -1
        action = min(int(u * n), n - 1)
        ri[i, R_ACTION] = action
        go(pos, rf, ri, cl, rl, cnt, fp, ip, i, action, fp[F_MAX_STEP])
        return
    ri[i, R_MODE] = GUIDED
    ri[i, R_GOAL] = target + ip[I_PRED]
    claim(ki, kh, claims, ip, target)
    ax, ay = approach_point(pos, cl, rl, kf, taken, dirs, fp, ip, i, target, scratch, near)
    # nearest_action (seqq.guidance)
    width = TWO_PI / n
    rel = (math.atan2(ay - y, ax - x) - rf[i, R_HEADING]) % TWO_PI
    action = int(rel / width) % n
    ri[i, R_ACTION] = action
    go(
        pos,
        rf,
        ri,
        cl,
        rl,
        cnt,
        fp,
        ip,
        i,
        action,
        _min(fp[F_MAX_STEP], cpython_hypot(ax - x, ay - y)),
    )


@_jit
def learn(
    pos,
    rf,
    ri,
    cl,
    rl,
    kf,
    ki,
    kh,
    claims,
    free,
    rindex,
    rkeys,
    rq,
    ruses,
    hkey,
    hslot,
    slot_key,
    rows,
    lf,
    cnt,
    fp,
    ip,
    i,
):
    """``Predator.learn`` and :meth:`seqq.learners.TeamLearner.learn`: step (3.5)."""
    if ri[i, R_STATE] == 0:
        rf[i, R_REWARD] = 0.0
        return
    key, _, _, _ = observe(pos, rf, cl, rl, kf, ki, kh, claims, free, cnt, fp, ip, i, False, -1)
    next_rule = lookup(rindex, rkeys, rq, ruses, cnt, key)
    j = ri[i, R_PREY]
    now = cpython_hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])
    dist = rf[i, R_DIST]
    if now < dist:
        reward = fp[F_R_APPROACH]
    elif now > dist:
        reward = fp[F_R_AWAY]
    else:
        reward = 0.0
    rf[i, R_REWARD] = reward
    lf[i, 0] += reward
    if reward > 0.0:
        lf[i, 1] += reward
    elif reward < 0.0:
        lf[i, 2] -= reward
    rule = ri[i, R_RULE]
    if rule == 0:
        return
    action = ri[i, R_ACTION]
    alpha = fp[F_ALPHA]
    gamma = fp[F_GAMMA]
    table = ip[I_TABLE]
    if table == SHARED:
        row = rq[rule]
        row[action] = (1.0 - alpha) * row[action] + alpha * (
            reward + gamma * _row_max(rq[next_rule])
        )
        return
    max_rules = ip[I_MAX_RULES]
    slot = find_row(hkey, hslot, max_rules, i, rule)
    if slot < 0:
        slot = add_row(hkey, hslot, slot_key, rows, cnt, max_rules, i, rule)
    nxt = find_row(hkey, hslot, max_rules, i, next_rule)
    next_max = _row_max(rows[nxt]) if nxt >= 0 else 0.0
    old = rows[slot, action]
    new = (1.0 - alpha) * old + alpha * (reward + gamma * next_max)
    rows[slot, action] = new
    if table == TEAM:
        rq[rule, action] += lf[i, 3] * (new - old)


# -- the preys (models.pursuit.agents.Prey) and the surround rules -----------------------------
@_jit
def blocked_mask(pos, rf, cl, rl, fp, ip, j, pr, pc, near):
    """:func:`seqq.surround.blocked_mask` for robot ``j``."""
    x = pos[j, 0]
    y = pos[j, 1]
    width = fp[F_WIDTH]
    height = fp[F_HEIGHT]
    radius = fp[F_RADIUS]
    body = fp[F_BODY]
    heading = rf[j, R_HEADING]
    n = ip[I_SECTORS]
    if x >= radius and width - x >= radius and y >= radius and height - y >= radius:
        mask = 0
    else:
        mask = wall_mask(x, y, 0.0, width, 0.0, height, radius, heading, n)
    full = (1 << n) - 1
    if body > 0.0:
        count = neighbours(pos, cl, rl, fp, ip, j, radius + body, near)
        p = j - ip[I_PRED]
        rays = pr[p]  # this prey's boundary rays, kept while its heading stays (pc[p, 3])
        for a in range(count):
            if mask == full:
                break
            k = near[a]
            if pc[p, 3] != heading:  # seqq.sensing.boundary_rays; NaN: none yet
                step = TWO_PI / n
                rays[0, 0] = math.cos(heading)
                rays[1, 0] = math.sin(heading)
                for s in range(1, n):
                    angle = heading + s * step
                    rays[0, s] = math.cos(angle)
                    rays[1, s] = math.sin(angle)
                pc[p, 3] = heading
            mask |= disc_mask_rays(
                pos[k, 0] - x, pos[k, 1] - y, body, radius, heading, n, rays[0], rays[1]
            )
    else:
        count = neighbours(pos, cl, rl, fp, ip, j, radius, near)
        for a in range(count):
            k = near[a]
            mask |= 1 << sector_of(pos[k, 0] - x, pos[k, 1] - y, heading, n)
    return mask, count


@_jit
def inside_hull(pos, cl, rl, fp, ip, j, near, bearings):
    """``PursuitModel._inside_predator_hull`` with :func:`seqq.surround.inside_hull`."""
    count = neighbours(pos, cl, rl, fp, ip, j, fp[F_RADIUS], near)
    x = pos[j, 0]
    y = pos[j, 1]
    m = 0
    for a in range(count):
        k = near[a]
        if k < ip[I_PRED]:
            px = pos[k, 0]
            py = pos[k, 1]
            if px != x or py != y:
                bearings[m] = math.atan2(py - y, px - x)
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
def changed(cl, cnt, fp, ip, x, y, reach, since):
    """:meth:`seqq.arena.Arena.changed`."""
    if cnt[C_MOVES] <= since:
        return False
    ny = ip[I_NY]
    cx0, cx1, cy0, cy1 = cell_range(x, y, reach, fp[F_CELL], ip[I_NX], ny)
    for cx in range(cx0, cx1 + 1):
        base = cx * ny
        for c in range(base + cy0, base + cy1 + 1):
            if cl[c, L_STAMP] > since:
                return True
    return False


@_jit
def prey_mask(pos, rf, cl, rl, cnt, fp, ip, j, pr, near, pc, pm):
    """``Prey.sense``: :func:`blocked_mask`, computed again only when something near moved.

    ``pc[p]`` holds the prey's ``(x, y, heading)`` and ``pm[p]`` the move count and the
    mask of its last computation (move count -1: none).
    """
    p = j - ip[I_PRED]
    x = pos[j, 0]
    y = pos[j, 1]
    heading = rf[j, R_HEADING]
    since = pm[p, 0]
    body = fp[F_BODY]
    reach = fp[F_RADIUS] + body if body > 0.0 else fp[F_RADIUS]
    if (
        since >= 0
        and pc[p, 0] == x
        and pc[p, 1] == y
        and pc[p, 2] == heading
        and not changed(cl, cnt, fp, ip, x, y, reach, since)
    ):
        return pm[p, 1], 0
    mask, count = blocked_mask(pos, rf, cl, rl, fp, ip, j, pr, pc, near)
    if count >= 0:
        pc[p, 0] = x
        pc[p, 1] = y
        pc[p, 2] = heading
        pm[p, 0] = cnt[C_MOVES]
        pm[p, 1] = mask
    return mask, count


@_jit
def update_surrounded(
    pos, rf, ri, cl, rl, ki, kh, claims, free, cnt, fp, ip, scratch, near, pr, pc, pm
):
    """``PursuitModel._update_surrounded``."""
    first_prey = ip[I_PRED]
    full = (1 << ip[I_SECTORS]) - 1
    for p in range(ip[I_PREY]):
        if not free[p]:
            continue
        j = first_prey + p
        if ip[I_HULL]:
            caught, _ = inside_hull(pos, cl, rl, fp, ip, j, near, scratch[0])
        else:
            mask, _ = prey_mask(pos, rf, cl, rl, cnt, fp, ip, j, pr, near, pc, pm)
            ri[j, R_STATE] = mask
            caught = mask == full
        if caught:
            free[p] = False
            cnt[C_SURROUNDED] += 1
            k_forget(ki, kh, claims, cnt, ip, p)


@_jit
def prey_act(pos, rf, ri, cl, rl, free, cnt, fp, ip, j, u, pr, near, pc, pm):
    """``Prey.act``: flee into a free sector."""
    if not free[j - ip[I_PRED]]:
        return
    n = ip[I_SECTORS]
    mask, _ = prey_mask(pos, rf, cl, rl, cnt, fp, ip, j, pr, near, pc, pm)
    ri[j, R_STATE] = mask
    n_free = n - count_bits(mask)
    if mask == 0 or n_free == 0:
        return
    sector = nth_free_sector(mask, n, min(int(u * n_free), n_free - 1))
    go(pos, rf, ri, cl, rl, cnt, fp, ip, j, sector, fp[F_PREY_STEP])


# -- whole steps -------------------------------------------------------------------------------
@_jit
def run_steps(
    uniforms, pos, rf, ri, cl, rl, kf, ki, kh, kfl, free, claims, taken, rindex, rkeys, rq,
    ruses, hkey, hslot, slot_key, rows, lf, dirs, cnt, fp, ip, near, pr, pc, pm, scratch, out,
):  # fmt: skip
    """Run up to ``len(uniforms)`` steps; row t of ``uniforms`` has step t's uniform numbers.

    Returns ``(steps_run, status)``: :data:`ST_ENDED` when the last step ended the trial (its
    reporters are left to the caller, which ends the trial first), :data:`ST_GROW` when the
    tables need more room before the next step, :data:`ST_LIMIT` otherwise. ``near`` is a
    scratch buffer of at least one entry per robot.
    """
    uniforms, pos, rf, ri, cl, rl = (
        unmanaged(uniforms),
        unmanaged(pos),
        unmanaged(rf),
        unmanaged(ri),
        unmanaged(cl),
        unmanaged(rl),
    )
    kf, ki, kh, kfl, free, claims, taken = (
        unmanaged(kf),
        unmanaged(ki),
        unmanaged(kh),
        unmanaged(kfl),
        unmanaged(free),
        unmanaged(claims),
        unmanaged(taken),
    )
    rindex, rkeys, rq, ruses = unmanaged(rindex), unmanaged(rkeys), unmanaged(rq), unmanaged(ruses)
    hkey, hslot, slot_key, rows, lf = (
        unmanaged(hkey),
        unmanaged(hslot),
        unmanaged(slot_key),
        unmanaged(rows),
        unmanaged(lf),
    )
    dirs, cnt, fp, ip, near, pr, pc, pm, out = (
        unmanaged(dirs),
        unmanaged(cnt),
        unmanaged(fp),
        unmanaged(ip),
        unmanaged(near),
        unmanaged(pr),
        unmanaged(pc),
        unmanaged(pm),
        unmanaged(out),
    )
    scratch = unmanaged(scratch)
    n_pred = ip[I_PRED]
    n_prey = ip[I_PREY]
    n = n_pred + n_prey
    max_trial = ip[I_MAX_TRIAL_STEPS]
    ttl = ip[I_TTL]
    weights = scratch[3]
    sequential = ip[I_SEQUENTIAL] != 0
    own = ip[I_TABLE] != SHARED
    for s in range(uniforms.shape[0]):
        if own and (
            cnt[C_ROWS_USED] + n_pred > rows.shape[0]
            or 2 * (cnt[C_HASH_USED] + n_pred) > hkey.size
        ):
            return s, ST_GROW
        u = uniforms[s]
        cnt[C_STEPS] += 1
        cnt[C_S0] = 0
        cnt[C_SEARCHING] = 0
        cnt[C_SECTOR1] = 0
        cnt[C_SECTOR4] = 0
        claims[:] = 0
        taken[:, :] = 0
        k_relevel(ki, kh, ip)
        for k in range(3 * n_pred):
            # sequential: sense, act, learn for each predator in turn; else each phase for all
            if sequential:
                phase = k % 3
                i = k // 3
            else:
                phase = k // n_pred
                i = k % n_pred
            if phase == 0:
                sense(pos, rf, ri, cl, rl, kf, ki, kh, free, claims, rindex, rkeys, rq, ruses,
                      cnt, fp, ip, i)  # fmt: skip
            elif phase == 1:
                act(pos, rf, ri, cl, rl, kf, ki, kh, kfl, claims, taken, rq, ruses, hkey, hslot,
                    rows, dirs, cnt, fp, ip, i, u[i], scratch, near)  # fmt: skip
            else:
                learn(pos, rf, ri, cl, rl, kf, ki, kh, claims, free, rindex, rkeys, rq, ruses,
                      hkey, hslot, slot_key, rows, lf, cnt, fp, ip, i)  # fmt: skip
        for phase in range(3):
            # the surround rule, the preys' flight, the surround rule again
            if phase == 1:
                for j in range(n_pred, n):
                    prey_act(pos, rf, ri, cl, rl, free, cnt, fp, ip, j, u[j], pr, near, pc, pm)
            else:
                update_surrounded(pos, rf, ri, cl, rl, ki, kh, claims, free, cnt, fp, ip,
                                  scratch, near, pr, pc, pm)  # fmt: skip
        if ttl >= 0:
            step = cnt[C_STEPS]
            for p in range(n_prey):
                if ki[p, 0] and step - ki[p, 2] > ttl:
                    k_forget(ki, kh, claims, cnt, ip, p)
        cnt[C_TRIAL_STEP] += 1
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
        report_weights(rindex, rq, hkey, hslot, rows, fp, ip, weights, row)
    return uniforms.shape[0], ST_LIMIT


@_jit
def report_weights(rindex, rq, hkey, hslot, rows, fp, ip, weights, row):
    """The Figure 5 reporters W1_a1, W1_a8, W4_a4 and W4_a5 into ``row``."""
    n = ip[I_SECTORS]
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
            rule_weights(rindex, rq, hkey, hslot, rows, fp, ip, 1 << (sector - 1), weights)
            done = sector
        row[columns[c]] = weights[action - 1]


@_jit
def weights_of(rindex, rq, hkey, hslot, rows, fp, ip, key, out):
    """:func:`rule_weights`, for callers outside the kernel."""
    rule_weights(rindex, rq, hkey, hslot, rows, fp, ip, key, out)
