"""Hard polynomial families (near-axis pairs, repeated roots, split clusters, widely scaled
spectra), their 60-digit reference counts (mpmath's Durand-Kerner roots, started from numpy's
float roots) and an affine companion model, shared by the exact-count tests."""
import casadi as ca
import mpmath
import numpy as np
from hypothesis import strategies as st

from workbench import Model

FAMILIES = ("random", "near_axis", "repeated", "split", "wide")
#: the tests compare only polynomials whose roots all lie farther than this (relative) from
#: the imaginary axis, where a float verdict is meaningful
OFF_AXIS = 1e-9


def _roots_for(family: str, n: int, rng: np.random.Generator) -> np.ndarray:
    out = []
    while len(out) < n:
        room = n - len(out)
        mag = 10.0 ** rng.uniform(-5, 5) if family == "wide" else 10.0 ** rng.uniform(-1, 1)
        sign = rng.choice([-1.0, 1.0])
        if family in ("near_axis", "repeated", "split"):
            rel = sign * 10.0 ** rng.uniform(-8, -4)
        else:
            rel = sign * rng.uniform(0.05, 1.0)
        if room >= 2 and rng.random() < 0.7:
            r = mag * (rel + 1j * np.sqrt(1 - rel ** 2))
            pair = [r, np.conj(r)]
            if family == "repeated" and room >= 4:
                out += pair * 2
            elif family == "split" and room >= 4:
                d = mag * 10.0 ** rng.uniform(-7, -4)
                out += pair + [r + d, np.conj(r + d)]
            else:
                out += pair
        else:
            out.append(mag * rel if family != "wide" else mag * sign)
    return np.array(out[:n])


def hard_polynomial(family: str, n: int, seed: int) -> np.ndarray:
    """The coefficients (highest power first) of a degree-``n`` polynomial of ``family`` drawn
    with the generator seeded by ``seed``: the examples of :func:`polynomials`."""
    rng = np.random.default_rng(seed)
    if family == "random":
        a = rng.standard_normal(n + 1)
        a[0] = abs(a[0]) + 0.1
    else:
        r = _roots_for(family, n, rng)
        a = np.poly(r).real * 10.0 ** rng.uniform(-3, 3)
    return a


@st.composite
def polynomials(draw):
    family = draw(st.sampled_from(FAMILIES))
    n = draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2 ** 32 - 1))
    return hard_polynomial(family, n, seed)


#: Durand-Kerner's settings (mpmath.polyroots) for both starts
_DK = dict(maxsteps=400, extraprec=400, asc=True)
#: relative size of the nudge that breaks the float roots' conjugate symmetry (a real start
#: stays real under a real polynomial's iteration, and a pair would never be found)
_NUDGE = 1e-10


def _float_start(a: np.ndarray) -> list | None:
    """numpy's float roots of ``a``, each nudged off its conjugate, as a start for the
    60-digit iteration; None where numpy gives no finite roots."""
    try:
        with np.errstate(all="ignore"):
            z = np.roots(a)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if len(z) != len(a) - 1 or not np.all(np.isfinite(z)):
        return None
    size = np.abs(z)
    size[size == 0] = size.max() if size.max() > 0 else 1.0
    turn = np.exp(1j * (np.arange(len(z)) + 1.0))
    return [mpmath.mpc(complex(w)) for w in z + _NUDGE * size * turn]


def _counts(roots) -> tuple:
    rel = min(abs(r.real) / abs(r) if r != 0 else mpmath.mpf(0) for r in roots)
    rhp = sum(1 for r in roots if r.real > 0)
    return rhp, 0, float(rel)


def reference_roots(coeffs: list, start: list | None = None):
    """60-digit roots (Durand-Kerner, mpmath.polyroots) of the mpf ``coeffs`` (highest power
    first, nonzero leading) from ``start`` (mpmath's circle when None), or None if they do
    not converge. Call under ``mpmath.workdps(60)``."""
    try:
        return mpmath.polyroots(coeffs[::-1], roots_init=start, **_DK)
    except mpmath.libmp.NoConvergence:
        return None


_MEMO: dict = {}


def reference(a: np.ndarray):
    """(rhp, jw, min |Re|/|r|) from 60-digit roots of the given floats, or None.

    The roots are mpmath's Durand-Kerner iteration at 60 digits (400 bits more inside, at
    most 400 steps, converged when every root's last step is below the 60-digit epsilon),
    started from numpy's float roots. Where that start does not converge, or ends with a
    root within OFF_AXIS of the imaginary axis, mpmath's own start (a circle) decides, and
    None if that does not converge either. Memoised on the floats.
    """
    a = np.asarray(a, dtype=float)
    key = a.tobytes()
    if key not in _MEMO:
        _MEMO[key] = _reference(a)
    return _MEMO[key]


def _reference(a: np.ndarray, float_start: bool = True):
    """:func:`reference` without the memory; ``float_start=False`` is mpmath's circle start only."""
    with mpmath.workdps(60):
        coeffs = [mpmath.mpf(float(x)) for x in a]
        nz = next(i for i, c in enumerate(coeffs) if c != 0)
        coeffs = coeffs[nz:]
        if len(coeffs) == 1:
            return 0, 0, np.inf
        start = _float_start(a[nz:]) if float_start else None
        roots = reference_roots(coeffs, start) if start is not None else None
        if roots is not None:
            counts = _counts(roots)
            if counts[2] > OFF_AXIS:
                return counts
        # no convergence, or a root on or near the axis (where the two starts may end on
        # different sides, as a triple root at 0 does): mpmath's own start decides
        roots = reference_roots(coeffs)
        return None if roots is None else _counts(roots)


def affine_model(p, e, f) -> Model:
    """Companion model with characteristic polynomial p + x e + y f (monic p)."""
    n = len(p) - 1
    m = Model("affine")
    x, y = m.param("x", 0.0), m.param("y", 0.0)
    A = ca.SX(n, n)
    for k in range(n - 1):
        A[k, k + 1] = 1
    for k in range(n):
        A[n - 1, k] = -(p[n - k] + x * e[n - k] + y * f[n - k])
    m.state_space(A)
    return m
