"""Polynomials: the one home of the workbench's polynomial arithmetic.

Two representations, for two kinds of use:

* coefficient vectors, HIGHEST power first (numpy.poly order), with SX or numeric entries:
  :func:`padd`, :func:`psub`, :func:`pneg`, :func:`polymul` (:func:`pmul` is the same
  function), :func:`shift` (P(z - sigma) by Horner's scheme, for numbers, Fractions, SX or
  :class:`Poly` entries). Vectors of unequal length are aligned at the constant term (the
  last entry); each of these functions takes ``lowest_first=True`` for vectors written lowest power
  first (then they are aligned at their first entry);
* :class:`Poly`, a sparse multivariate polynomial with float coefficients that carries,
  beside each coefficient, the sum of the magnitudes added into it and a bound on the number
  of roundings that produced it. :func:`sx_to_poly`, :func:`sx_vector_to_poly` and
  :func:`sx_vector_to_poly_subs` expand CasADi SX expressions into it by replaying their
  instructions (:func:`replay_polynomial`). By the standard model of floating-point
  arithmetic (Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., sec. 3.1,
  Lemma 3.1) every computed coefficient satisfies
  ``|c_computed - c_exact| <= gamma(depth) * mag`` with :func:`gamma`, where ``c_exact`` is
  the coefficient of the polynomial the SX graph defines with its float constants taken as
  exact. The magnitudes also tell a coefficient cancelled to rounding residue from a
  genuinely small one (``1e-4 * g`` next to ``2e9`` is a real term; ``2e9 - 2e9`` is not):
  :meth:`Poly.cleaned`.

Comparisons: :func:`compare_terms` (per coefficient, ``derived - printed`` expanded over the
symbols: an empty :class:`Poly` means the two agree term by term), :func:`agree_term_by_term`
and :func:`univariate_coefficients` (the coefficient vector of an SX expression that is a
polynomial in one symbol, rounding residue of cancellations removed).
"""
from __future__ import annotations

import math
from fractions import Fraction
from functools import lru_cache
from typing import Any, Callable, Sequence

import casadi as ca
import numpy as np

__all__ = ["Poly", "NotPolynomial", "gamma", "sx_to_poly", "sx_vector_to_poly", "sx_vector_to_poly_subs",
           "replay_polynomial", "padd", "psub", "pneg", "polymul", "pmul", "shift", "shift_exact", "compare_terms",
           "agree_term_by_term", "univariate_coefficients"]

_U = 2.0 ** -53            # unit round-off of IEEE double precision


class NotPolynomial(ValueError):
    """The expression is not a polynomial in the given symbols."""


def gamma(k: int) -> float:
    """The rounding-error factor of ``k`` roundings (Higham, Lemma 3.1).

    Parameters
    ----------
    k : int
        Number of roundings along a path of the computation.

    Returns
    -------
    float
        ``gamma_k = k u / (1 - k u)`` with the unit round-off ``u = 2^-53``.

    Raises
    ------
    ArithmeticError
        When ``k u >= 1/2`` (no meaningful bound).
    """
    ku = k * _U
    if ku >= 0.5:
        raise ArithmeticError(f"rounding depth {k} too large for a meaningful error bound")
    return ku / (1.0 - ku)


class Poly:
    """Sparse polynomial ``{exponent tuple: coefficient}`` over ``nvars`` variables, with the
    magnitude sum of every coefficient and a bound on its number of roundings.

    Parameters
    ----------
    terms : mapping, optional
        ``{exponents: coefficient}``; zero coefficients are not stored in :attr:`terms`.
    nvars : int
        Number of variables (length of every exponent tuple).
    mag : mapping, optional
        ``{exponents: sum of magnitudes}``; defaults to ``|coefficient|`` (an exact
        coefficient). A key may be present here with a coefficient that cancelled to 0:
        its exact value may still be nonzero, within ``gamma(depth) * mag``.
    depth : int
        Bound on the number of roundings along any path that produced a coefficient.

    Attributes
    ----------
    terms : dict
        The nonzero coefficients.
    mag : dict
        The magnitude sums (a superset of the keys of :attr:`terms`).
    nvars, depth : int
        As given.
    """

    __slots__ = ("terms", "mag", "nvars", "depth")

    def __init__(self, terms=None, nvars: int = 0, mag=None, depth: int = 0) -> None:
        self.nvars, self.depth = nvars, depth
        terms = terms or {}
        if mag is None:
            mag = {k: abs(float(v)) for k, v in terms.items()}
        else:
            mag = {k: float(v) for k, v in mag.items()}
            for k, v in terms.items():
                mag.setdefault(k, abs(float(v)))
        self.terms = {k: float(v) for k, v in terms.items() if v != 0}
        self.mag = mag

    @classmethod
    def _raw(cls, terms: dict, mag: dict, nvars: int, depth: int) -> "Poly":
        """Construct without copying (``terms`` already free of zeros, ``mag`` complete)."""
        p = cls.__new__(cls)
        p.terms, p.mag, p.nvars, p.depth = terms, mag, nvars, depth
        return p

    @classmethod
    def const(cls, c: float, nvars: int) -> "Poly":
        """The constant ``c`` (taken as exact).

        Parameters
        ----------
        c : float
            The value.
        nvars : int
            Number of variables.

        Returns
        -------
        Poly
        """
        k = (0,) * nvars
        c = float(c)
        return cls._raw({k: c} if c != 0 else {}, {k: abs(c)}, nvars, 0)

    @classmethod
    def var(cls, i: int, nvars: int) -> "Poly":
        """The variable number ``i``.

        Parameters
        ----------
        i : int
            Its position (0-based).
        nvars : int
            Number of variables.

        Returns
        -------
        Poly
        """
        e = [0] * nvars
        e[i] = 1
        return cls._raw({tuple(e): 1.0}, {tuple(e): 1.0}, nvars, 0)

    # ------------------------------------------------------------------ queries
    def is_zero(self) -> bool:
        """Whether the polynomial is exactly zero.

        Returns
        -------
        bool
            True when no term is stored, not even one cancelled to 0 in floating point.
        """
        return not any(self.mag.values())

    def is_const(self) -> bool:
        """Whether the polynomial is a constant.

        Returns
        -------
        bool
            True when no term with a nonzero coefficient or magnitude depends on a variable.
        """
        return all(not any(k) for k, m in self.mag.items() if m != 0 or k in self.terms)

    def const_value(self) -> float:
        """The constant term.

        Returns
        -------
        float
        """
        return self.terms.get((0,) * self.nvars, 0.0)

    def degrees(self) -> tuple[int, ...]:
        """The largest exponent of each variable.

        Returns
        -------
        tuple of int
            Over every stored term, cancelled ones included.
        """
        if not self.mag:
            return (0,) * self.nvars
        return tuple(map(max, zip(*self.mag)))

    def error_bound(self) -> float:
        """The rounding bound of the coefficients.

        Returns
        -------
        float
            A factor ``f`` with ``|computed - exact| <= f * mag`` for every coefficient.
        """
        return 1.01 * gamma(self.depth)

    # ------------------------------------------------------------------ arithmetic
    def __add__(self, o: "Poly") -> "Poly":
        t, m = dict(self.terms), dict(self.mag)
        for k, mk in o.mag.items():
            v = t.get(k, 0.0) + o.terms.get(k, 0.0)
            if v != 0:
                t[k] = v
            else:
                t.pop(k, None)
            m[k] = m.get(k, 0.0) + mk
        return Poly._raw(t, m, self.nvars, max(self.depth, o.depth) + 1)

    def __neg__(self) -> "Poly":
        return Poly._raw({k: -v for k, v in self.terms.items()}, dict(self.mag), self.nvars, self.depth)

    def __sub__(self, o: "Poly") -> "Poly":
        return self + (-o)

    def __mul__(self, o: "Poly") -> "Poly":
        tm = _product_arrays(self, o) if len(self.mag) * len(o.mag) >= _VECTOR_PRODUCT else None
        if tm is not None:
            t, m = tm
        else:
            t, m = {}, {}
            ot, st = o.terms, self.terms
            for k1, m1 in self.mag.items():
                v1 = st.get(k1, 0.0)
                for k2, m2 in o.mag.items():
                    k = tuple(a + b for a, b in zip(k1, k2))
                    t[k] = t.get(k, 0.0) + v1 * ot.get(k2, 0.0)
                    m[k] = m.get(k, 0.0) + m1 * m2
        # one rounding for the product, at most min(#terms) - 1 for the accumulation
        acc = max(min(len(self.mag), len(o.mag)), 1)
        return Poly._raw({k: v for k, v in t.items() if v != 0}, m, self.nvars, self.depth + o.depth + acc)

    def scale(self, c: float) -> "Poly":
        """The product with a number (exact for 1, -1, 2 and 0.5, one rounding otherwise).

        Parameters
        ----------
        c : float
            The factor.

        Returns
        -------
        Poly
        """
        return Poly._raw({k: v * c for k, v in self.terms.items() if v * c != 0},
                         {k: v * abs(c) for k, v in self.mag.items()},
                         self.nvars, self.depth + (0 if c in (1.0, -1.0, 2.0, 0.5) else 1))

    def div_const(self, den: "Poly") -> "Poly":
        """The quotient by a nonzero constant.

        One more rounding per term; the magnitudes are scaled by ``mag(den) / |den|`` so that a
        denominator computed with cancellation widens the bound as it should.

        Parameters
        ----------
        den : Poly
            A nonzero constant.

        Returns
        -------
        Poly
        """
        c = den.const_value()
        grow = den.mag.get((0,) * den.nvars, abs(c)) / abs(c)
        return Poly._raw({q: v / c for q, v in self.terms.items()},
                         {q: v / abs(c) * grow for q, v in self.mag.items()}, self.nvars,
                         self.depth + den.depth + 1)

    def reciprocal(self) -> "Poly":
        """The reciprocal of a nonzero constant.

        Returns
        -------
        Poly
            ``1 / self``, its error bounded as in :meth:`constant_function`.

        Raises
        ------
        NotPolynomial
            ``self`` is not a constant.
        """
        return Poly.constant_function(ca.OP_INV, [self])

    def power(self, n: int) -> "Poly":
        """The power by repeated multiplication (each product's rounding is bounded).

        Parameters
        ----------
        n : int
            The exponent, >= 0.

        Returns
        -------
        Poly
        """
        out = Poly.const(1.0, self.nvars)
        for _ in range(n):
            out = out * self
        return out

    @staticmethod
    def constant_function(op: int, args: Sequence["Poly"]) -> "Poly":
        """A CasADi operation ``op`` (``sqrt``, ``sin``, ``/``, ...) applied to constant
        polynomials, as a constant whose error bound covers the operands' bounds and the
        rounding of the operation.

        The operands' exact values lie within ``gamma(depth) * mag`` of their computed values
        (at least two units in the last place are assumed); the result's deviation over the
        corners of that range, doubled, plus eight units of round-off of the result is the
        bound. Fixed parameters inside a non-polynomial function (``sqrt(k * m)``) so enter
        the expansion as constants.

        Parameters
        ----------
        op : int
            The CasADi operation code (``casadi.OP_SQRT``, ...).
        args : sequence of Poly
            One or two constant polynomials.

        Returns
        -------
        Poly
            A constant.

        Raises
        ------
        NotPolynomial
            An operand is not constant, or the value or its bound is not finite.
        """
        if not all(a.is_const() for a in args):
            raise NotPolynomial(f"CasADi operation {op} of a non-constant expression is not polynomial")
        nv = args[0].nvars
        vals = [a.const_value() for a in args]
        errs = []
        for a, v in zip(args, vals):
            e = gamma(a.depth) * a.mag.get((0,) * nv, 0.0) if a.depth else 0.0
            errs.append(max(e, 2.0 * float(np.spacing(abs(v)))) if e > 0 else 0.0)
        f = _numeric_op(op, len(args))
        v = f(*vals)
        corners = [f(*c) for c in _corners(vals, errs)]
        bound = 2.0 * max((abs(c - v) for c in corners), default=0.0) + 8.0 * _U * abs(v)
        if not (np.isfinite(v) and np.isfinite(bound)):
            raise NotPolynomial(f"CasADi operation {op} of the constant(s) {vals} is not finite")
        depth = max(a.depth for a in args) + 1
        m = max(abs(v), bound / gamma(depth))
        return Poly._raw({(0,) * nv: v} if v != 0 else {}, {(0,) * nv: m}, nv, depth)

    # ------------------------------------------------------------------ comparison, values
    def cleaned(self, rtol: float = 1e-12) -> "Poly":
        """The polynomial without the coefficients that are rounding residue of a cancellation.

        Parameters
        ----------
        rtol : float
            A coefficient below ``rtol`` times the magnitudes summed into it is residue.

        Returns
        -------
        Poly
        """
        keep = {k: v for k, v in self.terms.items() if abs(v) > rtol * self.mag[k]}
        return Poly._raw(keep, dict(self.mag), self.nvars, self.depth)

    def equals(self, other: "Poly", rtol: float = 1e-12) -> bool:
        """Term-by-term equality up to rounding.

        Parameters
        ----------
        other : Poly
            The polynomial to compare with.
        rtol : float
            Relative size of a residue (of each term's magnitude).

        Returns
        -------
        bool
        """
        return not (self - other).cleaned(rtol).terms

    def __call__(self, *values) -> float:
        """The value at a point: ``p(x1, x2, ...)`` or ``p([x1, x2, ...])``."""
        if len(values) == 1 and np.ndim(values[0]) == 1:
            values = tuple(values[0])
        return float(sum(c * np.prod([x ** e for x, e in zip(values, k)]) for k, c in self.terms.items()))

    def dense(self, degrees: Sequence[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Dense coefficient and magnitude tensors of shape ``(d_1 + 1, ..., d_n + 1)``.

        Parameters
        ----------
        degrees : sequence of int, optional
            Raise the per-variable degrees above the polynomial's own (zero padding).

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            Coefficients and magnitudes, indexed by the exponents.
        """
        own = self.degrees()
        degrees = own if degrees is None else tuple(max(a, b) for a, b in zip(own, degrees))
        shape = tuple(d + 1 for d in degrees)
        C = np.zeros(shape)
        M = np.zeros(shape)
        for k, v in self.terms.items():
            C[k] = v
        for k, v in self.mag.items():
            M[k] = v
        return C, M

    def __repr__(self) -> str:
        return f"Poly({self.terms})"


@lru_cache(maxsize=None)
def _numeric_op(op: int, nargs: int) -> Callable:
    """A float function evaluating the CasADi operation ``op`` (one or two arguments)."""
    xs = [ca.SX.sym(f"x{i}") for i in range(nargs)]
    e = ca.SX.unary(op, xs[0]) if nargs == 1 else ca.SX.binary(op, xs[0], xs[1])
    fn = ca.Function("op", xs, [e])
    return lambda *v: float(fn(*v))


def _corners(vals: list, errs: list) -> list:
    if len(vals) == 1:
        return [(vals[0] - errs[0],), (vals[0] + errs[0],)]
    return [(a, b) for a in (vals[0] - errs[0], vals[0] + errs[0]) for b in (vals[1] - errs[1], vals[1] + errs[1])]


# ---------------------------------------------------------------------------- SX expansion
def replay_polynomial(f: ca.Function, cls, nv: int, inputs=None) -> list:
    """Expand every output of an SX Function as a polynomial of class ``cls`` by replaying
    its instructions.

    Parameters
    ----------
    f : casadi.Function
        An SX Function.
    cls : type
        The polynomial class: ``const(c, nv)``, ``var(i, nv)``, ``+ - *``, unary ``-``,
        ``scale(c)``, ``is_const()``, ``const_value()``, ``div_const(c)``, ``reciprocal()``,
        ``power(n)`` and ``constant_function(op, args)`` (an operation that is not polynomial,
        applied to constants).
    nv : int
        Number of variables.
    inputs : callable, optional
        ``inputs(j)`` is the polynomial of input entry ``j`` (a fixed value or a variable);
        by default entry ``j`` is variable ``j``.

    Returns
    -------
    list
        One polynomial per output (outputs that are never written are the zero polynomial).

    Raises
    ------
    NotPolynomial
        A division by a non-constant, a negative or non-integer power of a non-constant, or a
        non-polynomial operation (sqrt, sin, ...) of a non-constant.
    """
    w: dict[int, Any] = {}
    results: list = [None] * f.n_out()
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins, outs = f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_CONST:
            w[outs[0]] = cls.const(f.instruction_constant(k), nv)
        elif op == ca.OP_INPUT:
            w[outs[0]] = cls.var(ins[1], nv) if inputs is None else inputs(ins[1])
        elif op == ca.OP_OUTPUT:
            results[outs[0]] = w[ins[0]]
        elif op == ca.OP_ADD:
            w[outs[0]] = w[ins[0]] + w[ins[1]]
        elif op == ca.OP_SUB:
            w[outs[0]] = w[ins[0]] - w[ins[1]]
        elif op == ca.OP_MUL:
            w[outs[0]] = w[ins[0]] * w[ins[1]]
        elif op == ca.OP_NEG:
            w[outs[0]] = -w[ins[0]]
        elif op == ca.OP_SQ:
            w[outs[0]] = w[ins[0]] * w[ins[0]]
        elif op == ca.OP_TWICE:
            w[outs[0]] = w[ins[0]].scale(2.0)
        elif op == ca.OP_ASSIGN:
            w[outs[0]] = w[ins[0]]
        elif op == ca.OP_DIV:
            den = w[ins[1]]
            if not den.is_const() or den.const_value() == 0:
                raise NotPolynomial("division by a non-constant expression")
            w[outs[0]] = w[ins[0]].div_const(den)
        elif op == ca.OP_INV:
            den = w[ins[0]]
            if not den.is_const() or den.const_value() == 0:
                raise NotPolynomial("reciprocal of a non-constant expression")
            w[outs[0]] = den.reciprocal()
        elif op in (ca.OP_CONSTPOW, ca.OP_POW):
            base, ex = w[ins[0]], w[ins[1]]
            e = ex.const_value() if ex.is_const() else None
            if e is not None and e >= 0 and e == int(e):
                w[outs[0]] = base.power(int(e))
            elif e is not None and base.is_const():
                w[outs[0]] = cls.constant_function(op, [base, ex])
            else:
                raise NotPolynomial("power with a non-integer or negative exponent")
        else:
            args = [w[i] for i in ins if i >= 0]
            if not 1 <= len(args) <= 2 or not all(a.is_const() for a in args):
                raise NotPolynomial(f"CasADi operation {op} is not polynomial")
            w[outs[0]] = cls.constant_function(op, args)
    return [cls.const(0.0, nv) if r is None else r for r in results]


def _function(outs: list, syms: Sequence[ca.SX]) -> ca.Function:
    return ca.Function("poly", [ca.vertcat(*syms)] if len(syms) else [ca.SX.sym("_none", 0)], outs)


def sx_to_poly(expr, syms: Sequence[ca.SX]) -> Poly:
    """Expand a scalar SX expression into a :class:`Poly` over ``syms``.

    Parameters
    ----------
    expr : casadi.SX
        A scalar expression.
    syms : sequence of casadi.SX
        The symbols (the variables of the polynomial, in this order).

    Returns
    -------
    Poly

    Raises
    ------
    ValueError
        ``expr`` is not a scalar.
    NotPolynomial
        On a division by a non-constant, a non-integer power, or a non-polynomial function
        (sqrt, sin, ...) of a symbol.
    """
    expr = ca.SX(expr)
    if expr.numel() != 1:
        raise ValueError(f"sx_to_poly: expected a scalar expression, got shape {expr.shape}")
    return replay_polynomial(_function([expr], syms), Poly, len(syms))[0]


def sx_vector_to_poly(expr, syms: Sequence[ca.SX]) -> list[Poly]:
    """:func:`sx_to_poly` for each entry of an SX column (one pass over a shared graph).

    Parameters
    ----------
    expr : casadi.SX
        A column (or any shape, taken entry by entry in column-major order).
    syms : sequence of casadi.SX
        The symbols.

    Returns
    -------
    list of Poly

    Raises
    ------
    NotPolynomial
        As :func:`sx_to_poly`.
    """
    expr = ca.SX(expr)
    return replay_polynomial(_function([expr[k] for k in range(expr.numel())], syms), Poly, len(syms))


def sx_vector_to_poly_subs(expr, all_syms: Sequence[ca.SX], free: Sequence[int],
                           values: Sequence[float]) -> list[Poly]:
    """Each entry of ``expr`` as a :class:`Poly` in the symbols at positions ``free``, every
    other symbol replaced by its value.

    The values enter as exact floats: the products of fixed values are rounded and bounded
    here, not folded beforehand; a fixed value inside a non-polynomial function
    (``sqrt(k * m)``) becomes a constant with a bounded error
    (:meth:`Poly.constant_function`).

    Parameters
    ----------
    expr : casadi.SX
        The expressions, in the symbols ``all_syms``.
    all_syms : sequence of casadi.SX
        Every symbol ``expr`` may use.
    free : sequence of int
        Positions in ``all_syms`` of the polynomial's variables (in this order).
    values : sequence of float
        A value for every symbol of ``all_syms`` (those at ``free`` are ignored).

    Returns
    -------
    list of Poly

    Raises
    ------
    NotPolynomial
        ``expr`` is not polynomial in the free symbols.
    """
    expr = ca.SX(expr)
    f = ca.Function("poly", [ca.vertcat(*all_syms)], [expr[k] for k in range(expr.numel())])
    pos = {int(j): i for i, j in enumerate(free)}
    nv = len(free)
    return replay_polynomial(f, Poly, nv, inputs=lambda j: (Poly.var(pos[j], nv) if j in pos
                                                            else Poly.const(float(values[j]), nv)))


# ---------------------------------------------------------------------------- coefficient vectors
def padd(a: Sequence, b: Sequence, *, lowest_first: bool = False) -> list:
    """The sum of two coefficient vectors.

    Parameters
    ----------
    a, b : sequence
        Coefficients (SX or numbers), highest power first unless ``lowest_first``.
    lowest_first : bool
        The vectors are written lowest power first.

    Returns
    -------
    list
        ``a + b`` in the same order.

    Raises
    ------
    TypeError
        An argument is not a sequence of coefficients.
    """
    a, b = _aligned(a, b, lowest_first)
    return [x + y for x, y in zip(a, b)]


def pneg(a: Sequence) -> list:
    """``-a`` for a coefficient vector (either order).

    Parameters
    ----------
    a : sequence
        Coefficients (SX or numbers).

    Returns
    -------
    list
    """
    return [-x for x in _list(a)]


def psub(a: Sequence, b: Sequence, *, lowest_first: bool = False) -> list:
    """The difference ``a - b`` of two coefficient vectors (see :func:`padd`).

    Parameters
    ----------
    a, b : sequence
        Coefficients, highest power first unless ``lowest_first``.
    lowest_first : bool
        The vectors are written lowest power first.

    Returns
    -------
    list
    """
    return padd(a, pneg(b), lowest_first=lowest_first)


def polymul(a: Sequence, b: Sequence) -> list:
    """The product of two coefficient vectors (the same in either power order).

    Structural zeros (SX zeros, numeric 0) are skipped, so an SX product stays small.

    Parameters
    ----------
    a, b : sequence
        Coefficients (SX, DM or numbers), in the same power order.

    Returns
    -------
    list
        The ``len(a) + len(b) - 1`` coefficients; SX where an input holds SX or MX entries,
        numbers for numeric input.

    Raises
    ------
    TypeError
        An argument is not a sequence of coefficients.
    """
    a, b = _list(a), _list(b)
    symbolic = any(isinstance(x, (ca.SX, ca.MX)) for x in a + b)
    out: list = [None] * (len(a) + len(b) - 1)
    for i, ai in enumerate(a):
        if _is_zero(ai):
            continue
        for j, bj in enumerate(b):
            if _is_zero(bj):
                continue
            term = ai * bj
            out[i + j] = term if out[i + j] is None else out[i + j] + term
    zero = ca.SX(0) if symbolic else 0.0
    return [zero if o is None else o for o in out]


#: the product of two coefficient vectors (the same function as :func:`polymul`)
pmul = polymul


def shift(coeffs: Sequence, sigma) -> list:
    """Coefficients (highest power first) of ``Q(z) = P(z - sigma)`` by Horner's scheme.

    A root ``lambda`` of P is the root ``lambda + sigma`` of Q: Q is Hurwitz iff every root
    of P has ``Re lambda < -sigma`` (the stability margin ``sigma`` [1/s]).

    Parameters
    ----------
    coeffs : sequence
        Coefficients of P, highest power first: floats, Fractions, SX or :class:`Poly`
        (a Poly is multiplied by ``-sigma`` with :meth:`Poly.scale`, so its rounding is
        bounded).
    sigma : float or Fraction
        The shift.

    Returns
    -------
    list
        The coefficients of Q, same length and kind.
    """
    c = list(coeffs)
    mul = (lambda p, s: p.scale(s)) if c and isinstance(c[0], Poly) else (lambda p, s: p * s)
    out = [c[0]]
    for ck in c[1:]:
        new = [out[0]]
        for i in range(1, len(out)):
            new.append(out[i] + mul(out[i - 1], -sigma))
        new.append(mul(out[-1], -sigma) + ck)
        out = new
    return out


def shift_exact(a: Sequence[float], sigma: float) -> list[Fraction]:
    """:func:`shift` of the float coefficients ``a`` by the float ``sigma`` in exact rational
    arithmetic (every float taken exactly).

    Parameters
    ----------
    a : sequence of float
        Coefficients, highest power first.
    sigma : float
        The shift [1/s].

    Returns
    -------
    list of Fraction
    """
    return shift([Fraction(float(x)) for x in a], Fraction(float(sigma)))


# ---------------------------------------------------------------------------- comparisons
def compare_terms(derived, printed, syms: Sequence[ca.SX], tol: float = 1e-12) -> list[Poly]:
    """Per coefficient ``k``, ``derived[k] - printed[k]`` expanded as a :class:`Poly` over
    ``syms``, cancelled rounding residue (relative ``tol``) removed.

    Parameters
    ----------
    derived, printed : casadi.SX or list of SX
        Vectors of the same length, in the same power order.
    syms : sequence of casadi.SX
        The symbols the coefficients are polynomials in.
    tol : float
        Relative size of a residue (of the magnitudes summed into the term).

    Returns
    -------
    list of Poly
        Empty polynomials where the two agree term by term.

    Raises
    ------
    ValueError
        Different lengths, or an argument that is not a vector.
    NotPolynomial
        A coefficient is not a polynomial in ``syms``.
    """
    d, p = _column(derived, "derived"), _column(printed, "printed")
    if len(d) != len(p):
        raise ValueError(f"compare_terms: {len(d)} derived vs {len(p)} printed coefficients")
    return [(sx_to_poly(x, syms) - sx_to_poly(y, syms)).cleaned(tol) for x, y in zip(d, p)]


def agree_term_by_term(derived, printed, syms: Sequence[ca.SX], tol: float = 1e-12) -> bool:
    """True when :func:`compare_terms` finds no differing term.

    Parameters
    ----------
    derived, printed, syms, tol
        As :func:`compare_terms`.

    Returns
    -------
    bool
    """
    return all(not diff.terms for diff in compare_terms(derived, printed, syms, tol))


def univariate_coefficients(expr, sym: ca.SX, rtol: float = 1e-12) -> np.ndarray | None:
    """The coefficients (highest power first) of ``expr`` as a polynomial in one symbol.

    Coefficients that are rounding residue of a cancellation (below ``rtol`` times the
    magnitudes summed into them) are set to zero; leading zeros are dropped.

    Parameters
    ----------
    expr : casadi.SX
        A scalar expression.
    sym : casadi.SX
        One SX symbol.
    rtol : float
        Relative size of a residue.

    Returns
    -------
    numpy.ndarray or None
        The coefficients (``[0.0]`` for the zero polynomial), or None when ``expr`` is not a
        polynomial in ``sym`` (a division by ``sym``, sqrt, ...).

    Raises
    ------
    ValueError
        ``expr`` is not a scalar or ``sym`` not one symbol.
    """
    expr = ca.SX(expr)
    if expr.numel() != 1:
        raise ValueError(f"univariate_coefficients: expected a scalar expression, got shape {expr.shape}")
    if not sym.is_symbolic() or sym.numel() != 1:
        raise ValueError("univariate_coefficients: sym must be one SX symbol")
    try:
        p = replay_polynomial(ca.Function("upoly", [sym], [expr]), Poly, 1)[0]
    except NotPolynomial:
        return None
    C, M = p.dense()
    c = np.where(np.abs(C) > rtol * M, C, 0.0)[::-1]
    nz = np.flatnonzero(c)
    return c[nz[0]:] if nz.size else np.zeros(1)


# ---------------------------------------------------------------------------- private
def _is_zero(x) -> bool:
    if isinstance(x, ca.SX):
        return x.is_zero()
    return x == 0


def _list(a) -> list:
    if isinstance(a, (ca.SX, ca.DM, ca.MX)):
        return [a[k] for k in range(a.numel())]
    if isinstance(a, (str, bytes)) or not hasattr(a, "__len__"):
        raise TypeError(f"a polynomial is a sequence of coefficients, got {type(a).__name__}")
    return list(a)


def _aligned(a, b, lowest_first: bool) -> tuple[list, list]:
    a, b = _list(a), _list(b)
    n = max(len(a), len(b))
    pad_a = [ca.SX(0) if (a and isinstance(a[0], ca.SX)) else 0] * (n - len(a))
    pad_b = [ca.SX(0) if (b and isinstance(b[0], ca.SX)) else 0] * (n - len(b))
    if lowest_first:
        return a + pad_a, b + pad_b
    return pad_a + a, pad_b + b


def _column(v, name: str) -> list:
    if isinstance(v, ca.SX):
        if v.shape[1] != 1 and v.shape[0] != 1:
            raise ValueError(f"compare_terms: {name} must be a vector, got shape {v.shape}")
        return [v[k] for k in range(v.numel())]
    return [ca.SX(x) for x in v]


#: term pairs from which a product of Poly is formed with arrays (below: the plain loop is faster)
_VECTOR_PRODUCT = 256


def _product_arrays(p: Poly, q: Poly) -> tuple[dict, dict] | None:
    """The terms and magnitudes of ``p * q`` as :meth:`Poly.__mul__`'s loop forms them: every
    pair of terms in the loop's order (``p``'s terms outer), each sum accumulated in that order
    (``np.add.at`` adds one pair after another), the keys in the order they first occur, so
    that the result is the loop's to the bit. None (the loop then) for exponents that are
    negative or too large for an integer code of a key, or for more than a few million pairs
    (the arrays' memory)."""
    if len(p.mag) * len(q.mag) > 4_000_000 or p.nvars == 0:
        return None
    e1, e2 = list(p.mag), list(q.mag)
    cols1, cols2 = list(zip(*e1)), list(zip(*e2))
    radix = [max(a) + max(b) + 1 for a, b in zip(cols1, cols2)]       # Python ints: no overflow
    if min(map(min, cols1 + cols2)) < 0 or math.prod(radix) >= 2 ** 62:
        return None
    k1, k2 = np.array(e1, dtype=np.int64), np.array(e2, dtype=np.int64)
    keys = (k1[:, None, :] + k2[None, :, :]).reshape(-1, p.nvars)
    weights = np.concatenate([[1], np.cumprod(np.array(radix[:0:-1], dtype=np.int64))])[::-1]
    codes = keys @ weights
    _, first, inverse = np.unique(codes, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")          # the keys in the order they first occur
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    slot = rank[inverse.ravel()]
    vals, mags = _outer(p.terms, p.mag, q.terms, q.mag)
    tv, mv = np.zeros(order.size), np.zeros(order.size)
    np.add.at(tv, slot, vals)
    np.add.at(mv, slot, mags)
    out_keys = [tuple(r) for r in keys[first[order]].tolist()]
    return dict(zip(out_keys, tv.tolist())), dict(zip(out_keys, mv.tolist()))


def _outer(pt: dict, pm: dict, qt: dict, qm: dict) -> tuple[np.ndarray, np.ndarray]:
    """Products of every pair of coefficients and of magnitudes, ``p``'s terms outer (raveled)."""
    v1 = np.array([pt.get(k, 0.0) for k in pm], dtype=float)
    v2 = np.array([qt.get(k, 0.0) for k in qm], dtype=float)
    m1, m2 = np.array(list(pm.values()), dtype=float), np.array(list(qm.values()), dtype=float)
    return np.multiply.outer(v1, v2).ravel(), np.multiply.outer(m1, m2).ravel()
