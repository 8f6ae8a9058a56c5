"""Sine, cosine and arctangent that give the same bits on every machine.

A run of seqq must come out the same on every CPU. ``math.sin``, ``math.cos`` and
``math.atan2`` are the C library's, and glibc picks a variant of each by CPU (with FMA
instructions where the CPU has them); their last bits differ between the variants, and a
robot's heading feeds back into every later step, so a run on one CPU drifts from the same run
on another. numpy's vectorised ``np.sin`` and friends have CPU-dispatched SIMD loops with the
same problem.

The functions here are the algorithms of Sun's fdlibm (as FreeBSD and musl carry them), written
in plain Python floats: only ``+ - * /``, comparisons, :func:`math.copysign` and
:func:`math.frexp`, which IEEE 754 defines exactly, evaluated in the order written. So they give
the same bits on every CPU. They are a little less accurate than glibc's (which round
correctly nearly always): measured against 200-bit references, sine and cosine within 0.75 units
in the last place, and :func:`atan2` within 0.8 for ``x > 0`` and 1.2 for ``x < 0`` (its
quotient ``y / x`` is corrected for its own rounding, which fdlibm's is not). numba compiles
the very same functions for the fast engine (it does not contract ``a * b + c`` into an FMA, since
``fastmath`` is off), so both engines agree with each other and with every machine.

The argument reduction of :func:`sin` and :func:`cos` is fdlibm's "medium" path, which serves
``|x| < 2 ** 20 * pi / 2`` (about 1.6 million radians). Larger arguments raise
:class:`ValueError`: nothing in seqq comes near them.

fdlibm: Copyright (C) 1993 by Sun Microsystems, Inc. Developed at SunSoft, a Sun Microsystems,
Inc. business. Permission to use, copy, modify, and distribute this software is freely granted,
provided that this notice is preserved.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["MAX_ANGLE", "atan2", "cos", "ordered_sum", "sin", "sincos"]


def ordered_sum(values: np.ndarray) -> np.ndarray | float:
    """The sum over the first axis, added in index order: ``((v[0] + v[1]) + v[2]) + ...``.

    ``np.sum`` leaves the order to numpy (pairwise along a contiguous axis, in blocks whose
    shape may change between versions) and ``@`` to BLAS, whose kernels order the products by
    CPU and thread count; an accumulation has only one order. An empty ``values`` sums to 0.
    """
    v = np.asarray(values, dtype=float)
    if v.shape[0] == 0:
        return np.zeros(v.shape[1:]) if v.ndim > 1 else 0.0
    if v.ndim > 1 and v[0].size >= _WIDE:
        # the same additions row by row: numpy accumulates over a first axis column by
        # column, 0.4 us a column, where a row costs 1 us (24 x 2,048: 0.8 ms against 0.04)
        total = v[0].copy()
        for row in v[1:]:
            total += row
        return total
    return np.add.accumulate(v, axis=0)[-1]


#: From how many values a row :func:`ordered_sum` adds row by row.
_WIDE = 128


# -- argument reduction (fdlibm's e_rem_pio2.c, its "medium" case) ---------------------------
_INVPIO2 = 6.36619772367581382433e-01  # 2 / pi
_PIO2_1 = 1.57079632673412561417e00  # the first 33 bits of pi / 2
_PIO2_1T = 6.07710050650619224932e-11  # pi / 2 - _PIO2_1
_PIO2_2 = 6.07710050630396597660e-11  # the next 33 bits of pi / 2
_PIO2_2T = 2.02226624879595063154e-21  # pi / 2 - (_PIO2_1 + _PIO2_2)
_PIO2_3 = 2.02226624871116645580e-21  # the next 33 bits
_PIO2_3T = 8.47842766036889956997e-32  # pi / 2 - (_PIO2_1 + _PIO2_2 + _PIO2_3)
_TOINT = 6755399441055744.0  # 1.5 * 2 ** 52: adding and subtracting it rounds to an integer
_PIO4 = 7.85398163397448278999e-01  # pi / 4, rounded down

#: :func:`sin` and :func:`cos` take ``|x|`` below this: ``2 ** 20 * pi / 2``.
MAX_ANGLE = 1647099.3291652855


def _rem_pio2(x: float) -> tuple[int, float, float]:
    """``x = n * pi / 2 + (y0 + y1)`` with ``|y0 + y1| <= pi / 4``: returns ``(n, y0, y1)``.

    The later rounds run, as in fdlibm, only when the earlier ones cancelled enough bits of
    ``x`` (told by the exponents, as :func:`math.frexp` gives them exactly) for their
    subtractions to be exact.
    """
    fn = x * _INVPIO2 + _TOINT - _TOINT
    n = int(fn)
    r = x - fn * _PIO2_1
    w = fn * _PIO2_1T  # the first round, good to 85 bits
    y0 = r - w
    ex = math.frexp(x)[1]
    if ex - math.frexp(y0)[1] > 16:  # the second round, good to 118 bits
        t = r
        w = fn * _PIO2_2
        r = t - w
        w = fn * _PIO2_2T - ((t - r) - w)
        y0 = r - w
        if ex - math.frexp(y0)[1] > 49:  # the third round, good to 151 bits
            t = r
            w = fn * _PIO2_3
            r = t - w
            w = fn * _PIO2_3T - ((t - r) - w)
            y0 = r - w
    y1 = (r - y0) - w
    return n, y0, y1


# -- the kernels on [-pi/4, pi/4] (fdlibm's k_sin.c and k_cos.c) --------------------------------
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10

_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


def _kernel_sin(x: float, y: float, tail: bool) -> float:
    """``sin(x + y)`` for ``|x + y| <= pi / 4``, ``y`` the tail of ``x`` (used when ``tail``)."""
    z = x * x
    w = z * z
    r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    v = z * x
    if not tail:
        return x + v * (_S1 + z * r)
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


def _kernel_cos(x: float, y: float) -> float:
    """``cos(x + y)`` for ``|x + y| <= pi / 4``, ``y`` the tail of ``x``."""
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


def _reduce(x: float) -> tuple[int, float, float]:
    if not abs(x) < MAX_ANGLE:
        raise ValueError("sin and cos take |x| below 1647099.33 (2 ** 20 * pi / 2) radians")
    return _rem_pio2(x)


def sin(x: float) -> float:
    """The sine of ``x`` radians (``|x|`` below :data:`MAX_ANGLE`), the same on every machine.

    Not-a-number gives not-a-number; an infinite or larger ``x`` raises :class:`ValueError`.
    """
    if x != x:
        return x
    if abs(x) <= _PIO4:
        if abs(x) < 7.450580596923828e-09:  # 2 ** -27: sin(x) rounds to x
            return x
        return _kernel_sin(x, 0.0, False)
    n, y0, y1 = _reduce(x)
    quadrant = n & 3
    if quadrant == 0:
        return _kernel_sin(y0, y1, True)
    if quadrant == 1:
        return _kernel_cos(y0, y1)
    if quadrant == 2:
        return -_kernel_sin(y0, y1, True)
    return -_kernel_cos(y0, y1)


def cos(x: float) -> float:
    """The cosine of ``x`` radians (``|x|`` below :data:`MAX_ANGLE`), the same on every machine.

    Not-a-number gives not-a-number; an infinite or larger ``x`` raises :class:`ValueError`.
    """
    if x != x:
        return x
    if abs(x) <= _PIO4:
        if abs(x) < 7.450580596923828e-09:  # 2 ** -27: cos(x) rounds to 1
            return 1.0
        return _kernel_cos(x, 0.0)
    n, y0, y1 = _reduce(x)
    quadrant = n & 3
    if quadrant == 0:
        return _kernel_cos(y0, y1)
    if quadrant == 1:
        return -_kernel_sin(y0, y1, True)
    if quadrant == 2:
        return -_kernel_cos(y0, y1)
    return _kernel_sin(y0, y1, True)


def sincos(x: float) -> tuple[float, float]:
    """``(sin(x), cos(x))``, the same bits as the two calls, with one argument reduction.

    For a direction's unit vector: a robot's move needs both, and the reduction is about a
    third of each call's work.
    """
    if x != x:
        return x, x
    if abs(x) <= _PIO4:
        if abs(x) < 7.450580596923828e-09:  # 2 ** -27: see sin and cos
            return x, 1.0
        return _kernel_sin(x, 0.0, False), _kernel_cos(x, 0.0)
    n, y0, y1 = _reduce(x)
    s = _kernel_sin(y0, y1, True)
    c = _kernel_cos(y0, y1)
    quadrant = n & 3
    if quadrant == 0:
        return s, c
    if quadrant == 1:
        return c, -s
    if quadrant == 2:
        return -s, -c
    return -c, s


# -- arctangent (fdlibm's s_atan.c and e_atan2.c) -------------------------------------------------
_ATAN_HI = (
    4.63647609000806093515e-01,  # atan(0.5)
    7.85398163397448278999e-01,  # atan(1.0)
    9.82793723247329054082e-01,  # atan(1.5)
    1.57079632679489655800e00,  # atan(inf)
)
_ATAN_LO = (
    2.26987774529616870924e-17,
    3.06161699786838301793e-17,
    1.39033110312309984516e-17,
    6.12323399573676603587e-17,
)
_AT0 = 3.33333333333329318027e-01
_AT1 = -1.99999999998764832476e-01
_AT2 = 1.42857142725034663711e-01
_AT3 = -1.11111104054623557880e-01
_AT4 = 9.09088713343650656196e-02
_AT5 = -7.69187620504482999495e-02
_AT6 = 6.66107313738753120669e-02
_AT7 = -5.83357013379057348645e-02
_AT8 = 4.97687799461593236017e-02
_AT9 = -3.65315727442169155270e-02
_AT10 = 1.62858201153657823623e-02
_PI = 3.1415926535897931160e00
_PI_LO = 1.2246467991473531772e-16
_PIO2 = 1.57079632679489655800e00
_TWO64 = 18446744073709551616.0
_3PIO4 = 2.3561944901923448370e00


def _atan(x: float, c: float) -> float:
    """The arctangent of ``x`` (not a number: any) plus ``c``, a correction far below its last bit.

    ``c`` is added before the result is rounded: :func:`atan2` passes the first-order effect of
    the rounding of ``y / x``.
    """
    ax = abs(x)
    if ax >= 7.378697629483821e19:  # 2 ** 66: atan(x) rounds to +-pi/2
        z = _ATAN_HI[3] + _ATAN_LO[3]
        return -z if x < 0.0 else z
    if ax < 0.4375:
        if ax < 7.450580596923828e-09:  # 2 ** -27
            return x if c == 0.0 else x + c  # keeps the sign of a zero
        part = -1
        t = x
    elif ax < 1.1875:
        if ax < 0.6875:
            part = 0
            t = (2.0 * ax - 1.0) / (2.0 + ax)
        else:
            part = 1
            t = (ax - 1.0) / (ax + 1.0)
    elif ax < 2.4375:
        part = 2
        t = (ax - 1.5) / (1.0 + 1.5 * ax)
    else:
        part = 3
        t = -1.0 / ax
    z = t * t
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    if part < 0:
        return t - (t * (s1 + s2) - c)
    if x < 0.0:
        c = -c
    z = _ATAN_HI[part] - ((t * (s1 + s2) - (_ATAN_LO[part] + c)) - t)
    return -z if x < 0.0 else z


_SPLIT = 134217729.0  # 2 ** 27 + 1, Veltkamp's splitter
_TINY = 2.0**-900
_HUGE = 2.0**900


def _product_error(a: float, b: float, p: float) -> float:
    """The exact rounding error ``a * b - p`` of ``p = a * b`` (Dekker's product)."""
    t = _SPLIT * a
    ah = t - (t - a)
    al = a - ah
    t = _SPLIT * b
    bh = t - (t - b)
    bl = b - bh
    return ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _atan_quotient(ay: float, ax: float) -> float:
    """``atan(ay / ax)`` for finite ``ay, ax > 0``, corrected for the quotient's rounding.

    ``ay = q * ax + rem`` holds exactly for the rounded quotient ``q`` and
    ``rem = (ay - q * ax)``, computed without error from Dekker's product; the true quotient
    is ``q + rem / ax``, and ``atan`` moves by ``(rem / ax) / (1 + q * q)``.
    """
    q = ay / ax
    if not (_TINY < q < _HUGE and _TINY < ax < _HUGE):  # Dekker's split would under/overflow
        return _atan(q, 0.0)
    p = q * ax
    rem = (ay - p) - _product_error(q, ax, p)
    return _atan(q, rem / ax / (1.0 + q * q))


def atan2(y: float, x: float) -> float:
    """The angle of the point ``(x, y)``, in ``[-pi, pi]``; the same bits on every machine.

    The special cases of IEEE 754 and C99 (signed zeros, infinities) are those of
    :func:`math.atan2`; not-a-number in either argument gives not-a-number.
    """
    if x != x or y != y:
        return x + y
    if x == 1.0:
        return _atan(y, 0.0)
    y_neg = math.copysign(1.0, y) < 0.0
    x_neg = math.copysign(1.0, x) < 0.0
    if y == 0.0:
        if not x_neg:
            return y  # atan2(+-0, +anything) = +-0
        return -_PI if y_neg else _PI
    if x == 0.0:
        return -_PIO2 if y_neg else _PIO2
    ax = abs(x)
    ay = abs(y)
    if ax == math.inf:
        corner = _3PIO4 if x_neg else _PIO4
        edge = _PI if x_neg else 0.0
        z = corner if ay == math.inf else edge
        return -z if y_neg else z
    if ay == math.inf or ay > _TWO64 * ax:  # |y / x| > 2 ** 64
        return -_PIO2 if y_neg else _PIO2
    # |y / x| < 2 ** -64 with x < 0 rounds to +-pi: atan's 0 avoids a spurious underflow
    z = 0.0 if x_neg and ay * _TWO64 < ax else _atan_quotient(ay, ax)
    if not x_neg:
        return -z if y_neg else z
    if not y_neg:
        return _PI - (z - _PI_LO)
    return (z - _PI_LO) - _PI
