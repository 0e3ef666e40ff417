"""Exact integer polynomial arithmetic and certified isolation of positive real roots.

Polynomials are lists of Python ints, highest power first. Float coefficients are taken as
the exact rationals they are (every float is m 2^e): :func:`to_int_polys` scales several
polynomials by one common power of two, so that products, sums and resultants of them are
exact and their real roots are those of the given floats.

:func:`positive_roots` isolates the distinct positive real roots of an integer polynomial:
the number of them is an exact Sturm count (:mod:`workbench.symbolic.sturm`); each float
approximation (companion eigenvalues, Newton-polished) is then certified by an exact sign
change of the polynomial over a tight interval around it; where that fails (clustered
roots) the Sturm chain is bisected exactly. A root of even or higher multiplicity is
reported as such, never silently taken for a simple one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..threads import single_thread_blas
from .modular import squarefree_mod_p
from .sturm import _chain, _gcd, _primitive, _sign_changes, _strip

__all__ = ["descartes_count", "to_int_polys", "int_mul", "int_add", "int_sub", "reflect", "even_in_u", "int_sign_at",
           "positive_roots", "RootInterval", "int_to_floats", "int_div_exact", "int_gcd", "int_resultant"]


#: above this degree the positive roots are counted by Descartes' rule on bisected intervals
#: (below it the Sturm chain is cheaper in Python: fewer, larger integer operations)
_DESCARTES_DEGREE = 12


@dataclass(frozen=True)
class RootInterval:
    """A positive real root u of an integer polynomial, certified in ``[lo, hi]``.

    Attributes
    ----------
    value : float
        The root (a point of the interval, to about 1e-15 relative).
    lo, hi : float
        Interval holding exactly this one distinct root.
    multiplicity : int
        Its multiplicity (1 for a simple root).
    slope_sign : int
        Sign of the polynomial just right of the root minus just left of it, halved:
        +1 when it goes from negative to positive, -1 the other way, 0 for an even
        multiplicity (no sign change).
    """

    value: float
    lo: float
    hi: float
    multiplicity: int
    slope_sign: int


def to_int_polys(*polys) -> list[list[int]]:
    """Float coefficient vectors as integer vectors with ONE common power-of-two scale.

    Parameters
    ----------
    *polys : array_like
        Finite real coefficients, highest power first.

    Returns
    -------
    list of list of int
        ``2^e * p`` for each ``p``, the same ``e`` for all (leading zeros kept).

    Raises
    ------
    ValueError
        A coefficient is NaN or infinite.
    """
    arrs = [np.asarray(p, dtype=float).ravel() for p in polys]
    for a in arrs:
        if not np.all(np.isfinite(a)):
            raise ValueError(f"coefficients must be finite, got {a}")
    ratios = [[float(x).as_integer_ratio() for x in a] for a in arrs]
    den = max((d for r in ratios for _, d in r), default=1)
    return [[n * (den // d) for n, d in r] for r in ratios]


def int_mul(a: list[int], b: list[int]) -> list[int]:
    """Product of two integer polynomials.

    Parameters
    ----------
    a, b : list of int
        Integer polynomials, highest power first.

    Returns
    -------
    list of int
        ``a b`` (empty if either is empty).
    """
    if not a or not b:
        return []
    out = [0] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        if x:
            for j, y in enumerate(b):
                out[i + j] += x * y
    return out


def int_add(a: list[int], b: list[int]) -> list[int]:
    """Sum of two integer polynomials (aligned at the constant term).

    Parameters
    ----------
    a, b : list of int
        Integer polynomials, highest power first.

    Returns
    -------
    list of int
        ``a + b``, the length of the longer.
    """
    if len(a) < len(b):
        a, b = b, a
    out = list(a)
    off = len(a) - len(b)
    for i, y in enumerate(b):
        out[off + i] += y
    return out


def int_sub(a: list[int], b: list[int]) -> list[int]:
    """Difference ``a - b`` (aligned at the constant term).

    Parameters
    ----------
    a, b : list of int
        Integer polynomials, highest power first.

    Returns
    -------
    list of int
        ``a - b``.
    """
    return int_add(a, [-y for y in b])


def reflect(p: list[int]) -> list[int]:
    """Coefficients of ``p(-s)``.

    Parameters
    ----------
    p : list of int
        An integer polynomial, highest power first.

    Returns
    -------
    list of int
        The odd-power coefficients negated.
    """
    n = len(p) - 1
    return [c if (n - i) % 2 == 0 else -c for i, c in enumerate(p)]


def even_in_u(h: list[int]) -> list[int]:
    """For an even polynomial ``H(s)``, the coefficients of ``W(u) = H(j sqrt(u))`` (``s^2 = -u``).

    Parameters
    ----------
    h : list of int
        An even integer polynomial, highest power first.

    Returns
    -------
    list of int
        ``W``, highest power of u first.

    Raises
    ------
    ValueError
        If an odd-power coefficient is nonzero.
    """
    h = _strip(list(h)) if any(h) else [0]
    n = len(h) - 1
    out = []
    for i, c in enumerate(h):
        power = n - i
        if power % 2:
            if c:
                raise ValueError("even_in_u: the polynomial is not even")
            continue
        out.append(-c if (power // 2) % 2 else c)
    return out


def int_to_floats(p: list[int]) -> np.ndarray:
    """Float approximations of an integer polynomial's coefficients.

    All are scaled by one power of two so that none overflows (the roots are unchanged).

    Parameters
    ----------
    p : list of int
        An integer polynomial, highest power first.

    Returns
    -------
    ndarray
        The coefficients as floats.
    """
    bits = max((abs(c).bit_length() for c in p), default=0)
    shift = max(0, bits - 960)
    return np.array([float(c >> shift) if c >= 0 else -float((-c) >> shift) for c in p])


def int_sign_at(p: list[int], x: float) -> int:
    """Exact sign of the integer polynomial ``p`` at the float ``x`` (a dyadic rational).

    Parameters
    ----------
    p : list of int
        An integer polynomial, highest power first.
    x : float
        The point.

    Returns
    -------
    int
        -1, 0 or 1.
    """
    m, d = float(x).as_integer_ratio()
    v = 0
    dp = 1
    for i, c in enumerate(p):
        if i:
            dp *= d
            v = v * m + c * dp
        else:
            v = c
    return (v > 0) - (v < 0)


def int_div_exact(p: list[int], d: list[int]) -> list[int]:
    """Quotient ``p / d`` of an exact division of integer polynomials, up to a positive factor.

    Parameters
    ----------
    p : list of int
        An integer polynomial, highest power first.
    d : list of int
        The divisor.

    Returns
    -------
    list of int
        The quotient, made primitive, with a positive leading coefficient.

    Raises
    ------
    ValueError
        When ``d`` does not divide ``p``.
    """
    d = _strip(d)
    if len(d) == 1:
        return _primitive(list(p))
    lc = d[0]
    r = list(p)
    q: list[int] = []
    while len(r) >= len(d):
        c = r[0]
        q = [lc * x for x in q] + [c]
        r = [lc * r[i] - (c * d[i] if i < len(d) else 0) for i in range(len(r))][1:]
    if any(r):
        raise ValueError("int_div_exact: the divisor does not divide the polynomial")
    q = _primitive(q)
    return q if q[0] > 0 else [-x for x in q]


def int_gcd(a: list[int], b: list[int]) -> list[int]:
    """Greatest common divisor of two integer polynomials.

    Parameters
    ----------
    a, b : list of int
        Integer polynomials, highest power first.

    Returns
    -------
    list of int
        Primitive, positive leading coefficient; ``[1]`` when coprime.
    """
    a, b = _strip(list(a)), _strip(list(b))
    if not any(a):
        return _primitive(b) if any(b) else [1]
    if not any(b):
        return _primitive(a)
    return _gcd(a, b)


def int_resultant(f: list[list[int]], g: list[list[int]]) -> list[int]:
    """Resultant in z of two polynomials in (s, z) with integer coefficients.

    Parameters
    ----------
    f, g : list of list of int
        ``f[k]`` is the coefficient of ``z^k`` (an integer polynomial in s, highest power
        first); the degree in z is ``len(f) - 1`` (leading coefficient not identically zero).

    Returns
    -------
    list of int
        ``Res_z(f, g)`` as a polynomial in s (highest power first): the determinant of the
        Sylvester matrix, expanded division-free.
    """
    from .charpoly import cofactor_det

    m, n = len(f) - 1, len(g) - 1
    size = m + n
    rows = []
    for i in range(n):            # z^(n-1-i) f: coefficients of z^(size-1) .. z^0
        row = [None] * size
        for k in range(m + 1):
            row[i + (m - k)] = f[k] if any(f[k]) else None
        rows.append(row)
    for i in range(m):
        row = [None] * size
        for k in range(n + 1):
            row[i + (n - k)] = g[k] if any(g[k]) else None
        rows.append(row)
    det = cofactor_det(rows, [1], mul=int_mul, add=int_add, neg=lambda p: [-c for c in p],
                       is_zero=lambda p: not any(p))
    return _strip(det) if det is not None and any(det) else [0]


def positive_roots(w: list[int]) -> list[RootInterval]:
    """The distinct positive real roots of the integer polynomial ``w``, each certified.

    Parameters
    ----------
    w : list of int
        Highest power first, not identically zero. Roots at 0 are ignored.

    Returns
    -------
    list of RootInterval
        Sorted by value; ``multiplicity`` and ``slope_sign`` exact.
    """
    w = _strip(list(w))
    while len(w) > 1 and w[-1] == 0:
        w = w[:-1]
    if len(w) <= 1:
        return []
    w = _primitive(w)
    if len(w) > _DESCARTES_DEGREE and squarefree_mod_p(w):
        return _descartes_roots(w)
    dw = [c * (len(w) - 1 - i) for i, c in enumerate(w[:-1])]
    chain = _chain(w, dw)
    g = chain[-1]
    if len(g) > 1:                        # multiple roots: isolate the squarefree part
        sq = int_div_exact(w, g)
        roots = _isolate(sq)
        return [_with_multiplicity(w, r) for r in roots]
    count = _positive_count(chain)
    if count == 0:
        return []
    guesses = _float_positive_roots(w)
    cert = _certify(w, guesses, count)
    if cert is None:
        cert = _bisect_isolate(chain, w, count)
    return [RootInterval(v, lo, hi, 1, s) for v, lo, hi, s in cert]


def _descartes_roots(w: list[int]) -> list[RootInterval]:
    """:func:`positive_roots` of a squarefree ``w`` (proven modulo a prime): the roots
    isolated by Descartes' rule on bisected intervals (additions and shifts, where the Sturm
    chain's pseudo-remainders grow to tens of thousands of bits at high degree), each
    certified by the float guess's sign change or else refined exactly in its cell."""
    k, cells = descartes_cells(w)
    if not cells:
        return []
    cert = _certify(w, _float_positive_roots(w), len(cells))
    if cert is None:
        cert = [_refine_cell(w, k, j, d, exact) for j, d, exact in sorted(cells, key=lambda c: c[0] / 2 ** c[1])]
    return [RootInterval(v, lo, hi, 1, s) for v, lo, hi, s in cert]


def descartes_count(w: list[int]) -> int:
    """The number of positive real roots of a squarefree integer polynomial, exactly.

    Parameters
    ----------
    w : list of int
        Highest power first, leading coefficient nonzero, no multiple root (not checked:
        a multiple root would bisect forever; the callers prove squarefreeness first).

    Returns
    -------
    int
        Distinct positive roots (see :func:`descartes_cells`).
    """
    return len(descartes_cells(w)[1])


def descartes_cells(w: list[int]) -> tuple[int, list[tuple[int, int, bool]]]:
    """Isolating intervals of the positive roots of a squarefree integer polynomial.

    Descartes' rule of signs bounds the roots in (0, 1) of p by the sign variations of
    (1 + x)^n p(1 / (1 + x)); on bisected intervals it reaches 0 or 1, which are exact counts
    for a squarefree p (Collins & Akritas, SYMSAC 1976). The interval (0, B), B = 2^k above
    every positive root (the local-max bound on the positive roots, :func:`_positive_bound_exponent`,
    so that a large negative or complex root does not add levels of bisection), is mapped to
    (0, 1) first; everything is integer arithmetic (additions and shifts).

    Parameters
    ----------
    w : list of int
        Highest power first, leading coefficient nonzero, no multiple root (not checked).

    Returns
    -------
    tuple
        ``(k, cells)``: each cell ``(j, d, exact)`` is the open interval
        (j 2^(k-d), (j+1) 2^(k-d)) holding exactly one root, or, with ``exact`` True, the
        root u = j 2^(k-d) itself.
    """
    w = _strip(list(w))
    while len(w) > 1 and w[-1] == 0:
        w = w[:-1]
    n = len(w) - 1
    if n < 1:
        return 0, []
    k = _positive_bound_exponent(w)                    # every positive root < B = 2^k
    if k is None:
        return 0, []
    if k >= 0:
        c = [w[n - j] << (k * j) for j in range(n + 1)]        # ascending coefficients of w(B x)
    else:
        c = [w[n - j] << (-k * (n - j)) for j in range(n + 1)]  # of 2^(-k n) w(B x)
    cells, stack = [], [(c, 0, 0)]
    while stack:
        c, j, d = stack.pop()
        v = _variations_on_unit(c)
        if v == 1:
            cells.append((j, d, False))
        if v <= 1:
            continue
        n = len(c) - 1
        left = [cj << (n - i) for i, cj in enumerate(c)]           # 2^n p(x / 2): (0, 1/2)
        right = _taylor_shift(left)                                 # its (1/2, 1) half
        if right[0] == 0:                                           # a root at x = 1/2
            cells.append((2 * j + 1, d + 1, True))
            right = right[1:]
        stack += [(left, 2 * j, d + 1), (right, 2 * j + 1, d + 1)]
    return k, cells


def _sign_at_dyadic(w: list[int], j: int, e: int) -> int:
    """Exact sign of w(j 2^e) (Horner in integers, scaled by 2^(-e n) when e < 0)."""
    n = len(w) - 1
    v = 0
    if e >= 0:
        x = j << e
        for c in w:
            v = v * x + c
    else:
        for i, c in enumerate(w):
            v = v * j + (c << (-e * i))
    return (v > 0) - (v < 0)


def _refine_cell(w: list[int], k: int, j: int, d: int, exact: bool) -> tuple[float, float, float, int]:
    """(value, lo, hi, slope sign) of the root in a Descartes cell, bisected exactly until its
    float ends are adjacent (or the root is hit)."""
    n = len(w) - 1
    if exact:
        v = math.ldexp(j, k - d)
        dw = [c * (n - i) for i, c in enumerate(w[:-1])]
        return v, v, v, _sign_at_dyadic(dw, j, k - d)
    sl, sh = _sign_at_dyadic(w, j, k - d), _sign_at_dyadic(w, j + 1, k - d)
    while True:
        lo, hi = math.ldexp(j, k - d), math.ldexp(j + 1, k - d)
        if hi <= math.nextafter(lo, math.inf):
            break
        j, d = 2 * j, d + 1
        sm = _sign_at_dyadic(w, j + 1, k - d)
        if sm == 0:
            v = math.ldexp(j + 1, k - d)
            return v, v, v, sh
        if sm == sl:
            j += 1
    return 0.5 * (lo + hi), math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf), sh


def _positive_bound_exponent(w: list[int]) -> int | None:
    """k with every positive root < 2^k, or None when there is none (no sign variation).

    The local-max bound (Akritas, Strzebonski & Vigklas, Nonlinear Anal. Model. Control 13,
    2008): with a_0 > 0, each negative a_i is paired with the positive a_j (j < i) that gives
    the least (2^t_j |a_i| / a_j)^(1/(i - j)), t_j = 1, 2, ... counting the uses of a_j. For x
    above every paired value each negative term is below its share a_j x^(n-j) / 2^t_j of a
    positive one (the shares of one a_j sum to less than it), so p(x) > 0. Each ratio is
    bounded by a power of two from the bit lengths (|a_i| / a_j < 2^(bits_i - bits_j + 1)),
    which keeps the bound valid; one level more is kept. A large negative or complex root
    (a huge coefficient) then adds no levels of bisection."""
    sign = 1 if w[0] > 0 else -1
    bits = [abs(c).bit_length() for c in w]
    uses = [0] * len(w)
    e = None
    for i in range(1, len(w)):
        if sign * w[i] >= 0:
            continue
        best, best_j = None, None
        for j in range(i):
            if sign * w[j] > 0:
                top = bits[i] - bits[j] + 1 + uses[j] + 1                  # 2^t_j |a_i| / a_j < 2^top
                t = -((-top) // (i - j))                                    # ceil(top / (i - j))
                if best is None or t < best:
                    best, best_j = t, j
        uses[best_j] += 1
        e = best if e is None else max(e, best)
    return None if e is None else 1 + e


def _taylor_shift(c: list[int]) -> list[int]:
    """Ascending coefficients of p(x + 1)."""
    a = list(c)
    n = len(a) - 1
    for i in range(n):
        for j in range(n - 1, i - 1, -1):
            a[j] += a[j + 1]
    return a


def _variations_on_unit(c: list[int]) -> int:
    """Sign variations of (1 + x)^n p(1 / (1 + x)) (ascending ``c``), counted up to 2."""
    a = _taylor_shift(c[::-1])
    v, last = 0, 0
    for x in a:
        if x:
            if last and (x > 0) != (last > 0):
                v += 1
                if v > 1:
                    return v
            last = x
    return v


# --------------------------------------------------------------------------- private functions
def _positive_count(chain: list[list[int]]) -> int:
    at0 = [p[-1] for p in chain]
    atinf = [p[0] for p in chain]
    return _sign_changes(at0) - _sign_changes(atinf)


def _var_at(chain: list[list[int]], x: float) -> int:
    return _sign_changes([int_sign_at(p, x) for p in chain])


def _float_positive_roots(w: list[int]) -> list[float]:
    a = int_to_floats(w)
    n = len(a) - 1
    # scale u so the roots are near 1 (a power of two: exact)
    with np.errstate(all="ignore"):
        mag = abs(a[-1] / a[0]) ** (1.0 / n) if a[-1] != 0 else 1.0
        e = int(np.round(np.log2(mag))) if np.isfinite(mag) and mag > 0 else 0
        sc = 2.0 ** e
        b = a * sc ** (n - np.arange(n + 1.0))
        b = b / np.max(np.abs(b))
    if not np.all(np.isfinite(b)) or e < -1000 or e > 1000:
        b, sc = _scaled_floats(w, e)
    with np.errstate(all="ignore"), single_thread_blas():
        r = np.roots(b)
    r = r[np.abs(r.imag) <= 1e-6 * np.maximum(np.abs(r), 1e-300)].real
    r = np.sort(r[r > 0]) * sc
    coef = [float(c) for c in a]
    dcoef = [c * (n - i) for i, c in enumerate(coef[:-1])]
    out = []
    for x in r:                           # Newton polish on the float polynomial
        x = float(x)
        for _ in range(3):
            f = df = 0.0
            for c in coef:
                f = f * x + c
            for c in dcoef:
                df = df * x + c
            if df == 0.0 or not math.isfinite(f / df) or abs(f / df) > 0.1 * x:
                break
            x -= f / df
        out.append(x)
    return out


def _scaled_floats(w: list[int], e: int) -> tuple[np.ndarray, float]:
    """The coefficients of ``w(2^e v)`` as floats of one common scale (in integers first, so
    that a wide spread of root sizes neither overflows nor underflows), and 2^e."""
    n = len(w) - 1
    if e >= 0:
        b = [c << (e * (n - i)) for i, c in enumerate(w)]
    else:
        b = [c << (-e * i) for i, c in enumerate(w)]     # w(2^e v) times 2^(-e n)
    f = int_to_floats(b)
    return f / np.max(np.abs(f)), math.ldexp(1.0, e)


def _certify(w: list[int], guesses: list[float], count: int):
    """Tight sign-change intervals around the guesses; None unless exactly ``count`` disjoint ones."""
    if len(guesses) != count:
        return None
    out = []
    for r in guesses:
        found = None
        for rel in (2.0 ** -50, 2.0 ** -42, 2.0 ** -30, 2.0 ** -18):
            lo, hi = r * (1 - rel), r * (1 + rel)
            sl, sh = int_sign_at(w, lo), int_sign_at(w, hi)
            if sl and sh and sl != sh:
                found = (r, lo, hi, sh)
                break
        if found is None:
            return None
        out.append(found)
    for a, b in zip(out, out[1:]):
        if not a[2] < b[1]:
            return None
    return out


def _bisect_isolate(chain, w: list[int], count: int):
    """Exact Sturm bisection of (0, bound] into intervals of one root, refined to rounding."""
    lo, hi = 0.0, _root_bound(w)
    stack = [(lo, hi, _var_at_zero(chain), _var_at(chain, hi))]
    cells = []
    while stack:
        a, b, va, vb = stack.pop()
        k = va - vb
        if k == 0:
            continue
        if k == 1:
            cells.append((a, b))
            continue
        m = 0.5 * (a + b)
        if not a < m < b:
            raise ValueError("positive_roots: roots closer than the float spacing cannot be separated")
        vm = _var_at(chain, m)
        stack += [(a, m, va, vm), (m, b, vm, vb)]
    if len(cells) != count:
        raise ValueError("positive_roots: inconsistent Sturm counts")
    out = []
    for a, b in sorted(cells):
        sa, sb = int_sign_at(w, a) if a > 0 else (w[-1] > 0) - (w[-1] < 0), int_sign_at(w, b)
        if sb == 0:
            out.append((b, b, b, -sa))
            continue
        while True:                       # to adjacent floats (a cell may span (0, bound])
            m = 0.5 * (a + b)
            if not a < m < b:
                break
            sm = int_sign_at(w, m)
            if sm == 0:
                a = b = m
                break
            if sm == sb:
                b = m
            else:
                a = m
        out.append((0.5 * (a + b), a, b, sb))
    return out


def _var_at_zero(chain) -> int:
    return _sign_changes([p[-1] for p in chain])


def _root_bound(w: list[int]) -> float:
    """A power of two above every root's magnitude (Cauchy's bound)."""
    lead = abs(w[0])
    m = max(abs(c) for c in w[1:]) if len(w) > 1 else 0
    # 1 + max|a_i/a_0| bounded by a power of two, in integer arithmetic
    q = -(-m // lead) + 1
    return float(2 ** q.bit_length())


def _isolate(sq: list[int]) -> list[tuple[float, float, float, int]]:
    dsq = [c * (len(sq) - 1 - i) for i, c in enumerate(sq[:-1])]
    chain = _chain(sq, dsq)
    count = _positive_count(chain)
    if count == 0:
        return []
    cert = _certify(sq, _float_positive_roots(sq), count)
    return cert if cert is not None else _bisect_isolate(chain, sq, count)


def _with_multiplicity(w: list[int], root) -> RootInterval:
    v, lo, hi, _ = root
    d = list(w)
    mult = 0
    while True:
        dd = [c * (len(d) - 1 - i) for i, c in enumerate(d[:-1])]
        if not dd:
            break
        # the root is a root of d; is it one of its derivative too? (exact: a root of
        # gcd(d, d') inside the isolating interval of the squarefree part)
        g = int_gcd(d, dd)
        mult += 1
        if len(g) == 1 or _var_interval(g, lo, hi) == 0:
            break
        d = g
    sl, sh = int_sign_at(w, lo), int_sign_at(w, hi)
    slope = sh if (sl and sh and sl != sh) else 0
    return RootInterval(v, lo, hi, mult, slope)


def _var_interval(p: list[int], lo: float, hi: float) -> int:
    """Number of distinct roots of p in (lo, hi]."""
    if len(p) <= 1:
        return 0
    dp = [c * (len(p) - 1 - i) for i, c in enumerate(p[:-1])]
    ch = _chain(p, dp)
    return _var_at(ch, lo) - _var_at(ch, hi)
