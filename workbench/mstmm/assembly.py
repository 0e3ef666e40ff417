"""Assembly of chains and trees of elements into the overall transfer equation (eqs 22-28).

A system is a tree: every element's output end feeds one input end of another element,
the *root* element's output end is the output boundary (the carrier, eq. 22), and the
input ends that nothing feeds are the input boundaries (the gyro cavities). Each
boundary is "free" (M = Q = 0) or "clamped" (displacements and rotations = 0).

The unknowns are the six non-zero components of every input boundary state (eq. 28:
the zero columns are removed before assembly). Transferring them through the tree
gives every state as ``Z = T(omega) x``; the overall equation collects the six
boundary conditions at the output boundary and the geometric constraints (18) of every
rigid body with several inputs (eqs 24-25), a square system ``U_bar(omega) x = 0`` whose
determinant vanishes at the natural frequencies (eq. 29). This eliminates Z_1,O of
eq. (25) (same roots, a matrix six rows smaller).

Against overflow and cancellation at high frequency, beams are split into segments
(lambda L <= 3 each) and after every beam segment the columns of T are
re-orthonormalised (after the other elements only rescaled): T = Q R (QR in a fixed row metric that balances the units), the
unknowns are changed to R x for every array that carries them, and log det R (> 0, R
with positive diagonal) is carried along, so neither the roots nor the sign of det move.
Without it the columns of a long beam all align with e^(lambda x) and det cancels.
Downstream of a multi-input body (whose constraint rows share the unknowns) the columns
are only rescaled, and a beam there beyond lambda L = FALLBACK_MAX_Z is refused.

:meth:`Tree.reduced_matrix` propagates arrays that carry only the columns of the unknowns
they depend on (a branch: its leaf's six) and rescales columns after the non-beam
elements only when an array's magnitude leaves [LAZY_SCALE_MIN, LAZY_SCALE_MAX] (column
scalings commute with all later steps, so the final matrix and its change of unknowns are
the earlier route's, up to rounding; tested). The earlier full-width route stays as
``Tree._reduced_matrix_reference`` (and serves systems with feedback and :meth:`Tree.states`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..params import ParameterError
from .elements import Beam, Element, Point, RigidBodyElement, SpringSet

__all__ = ["Tree", "Chain", "TopologyError", "TopologyTypeError", "BOUNDARIES", "SystemStates"]

BOUNDARIES = ("free", "clamped")
#: largest lambda*L of a beam propagated with column scaling only (downstream of a
#: multi-input body); above it the result would lose accuracy, so it is refused
FALLBACK_MAX_Z = 20.0
#: the fast propagation rescales the columns after a non-beam element only when the largest
#: entry of the transferred array leaves this range (overflow / underflow guard)
LAZY_SCALE_MIN, LAZY_SCALE_MAX = 1e-100, 1e100


class TopologyError(ParameterError):
    """The description of a chain or tree is inconsistent (dangling element, cycle, ...)."""


class TopologyTypeError(TopologyError, TypeError):
    """A chain or tree argument has the wrong type (a TypeError and a TopologyError)."""


@dataclass
class SystemStates:
    """State vectors of every element at one frequency (a mode shape).

    Attributes:
        omega: circular frequency [rad/s].
        inputs: element name -> list of state vectors (12,) at its input ends.
        outputs: element name -> state vector (12,) at its output end.
    """

    omega: float
    inputs: dict[str, list[np.ndarray]]
    outputs: dict[str, np.ndarray]


class Tree:
    """A tree of elements (eqs 22-28) described by its links.

    Args:
        elements: name -> element.
        links: ``(child, parent)`` or ``(child, parent, port)``: the output end of ``child``
            feeds input end ``port`` (default 0) of ``parent``.
        start: boundary of the input boundaries (leaves): "free" or "clamped", or a mapping
            leaf name -> boundary (leaves not in it are free).
        end: boundary at the output end of the root element: "clamped" or "free".
    """

    def __init__(self, elements: Mapping[str, Element], links: Sequence[Sequence],
                 start: str | Mapping[str, str] = "free", end: str = "clamped") -> None:
        if not isinstance(elements, Mapping):
            raise TopologyTypeError(f"elements must be a mapping name -> element, got {type(elements).__name__}")
        if not elements:
            raise TopologyError("a system needs at least one element")
        self.elements: dict[str, Element] = {}
        for name, el in elements.items():
            if not isinstance(name, str) or not name:
                raise TopologyError(f"element names must be non-empty strings, got {name!r}")
            if not isinstance(el, Element):
                raise TopologyTypeError(f"element {name!r} is a {type(el).__name__}, not an MSTMM element")
            self.elements[name] = el
        self.end = _boundary("end", end)
        self.parent: dict[str, tuple[str, int]] = {}
        self.incoming: dict[tuple[str, int], str] = {}
        if isinstance(links, (str, bytes)) or not hasattr(links, "__iter__"):
            raise TopologyTypeError(f"links must be a list of (child, parent[, port]), got {links!r}")
        for link in links:
            if isinstance(link, (str, bytes)) or not hasattr(link, "__len__") or len(link) not in (2, 3):
                raise TopologyError(f"a link is (child, parent) or (child, parent, port), got {link!r}")
            child, par = link[0], link[1]
            if len(link) == 3 and (isinstance(link[2], bool) or not isinstance(link[2], (int, np.integer))):
                raise TopologyTypeError(f"link {tuple(link)!r}: the port must be an integer, got {link[2]!r}")
            port = int(link[2]) if len(link) == 3 else 0
            for nm in (child, par):
                if nm not in self.elements:
                    raise TopologyError(f"link {tuple(link)!r} names unknown element {nm!r}; "
                                        f"elements are: {', '.join(self.elements)}")
            if child == par:
                raise TopologyError(f"element {child!r} is linked to itself")
            n_in = self.elements[par].n_inputs
            if not 0 <= port < n_in:
                raise TopologyError(f"element {par!r} has {n_in} input end(s); link {tuple(link)!r} "
                                    f"uses port {port}")
            if child in self.parent:
                raise TopologyError(f"the output of element {child!r} is linked twice "
                                    f"(to {self.parent[child][0]!r} and {par!r})")
            if (par, port) in self.incoming:
                raise TopologyError(f"input {port} of element {par!r} is fed twice "
                                    f"(by {self.incoming[(par, port)]!r} and {child!r})")
            self.parent[child] = (par, port)
            self.incoming[(par, port)] = child
        roots = [n for n in self.elements if n not in self.parent]
        if len(roots) != 1:
            if not roots:
                raise TopologyError("every element feeds another one: the links form a cycle")
            lonely = [n for n in roots if not any(k[0] == n for k in self.incoming)]
            raise TopologyError(
                f"dangling element(s): {', '.join(repr(r) for r in roots)} all have an unconnected "
                f"output end, a tree has exactly one (the output boundary)"
                + (f"; {', '.join(repr(r) for r in lonely)} connected to nothing" if lonely else ""))
        self.root = roots[0]
        for name, el in self.elements.items():
            for r in range(1, el.n_inputs):
                if (name, r) not in self.incoming:
                    raise TopologyError(f"input {r} of element {name!r} is not connected (dangling input end)")
        self.order = self._postorder()
        if len(self.order) != len(self.elements):
            stuck = [n for n in self.elements if n not in self.order]
            raise TopologyError(f"elements {stuck} form a cycle and do not reach the root {self.root!r}")
        self.leaves = [n for n in self.order if (n, 0) not in self.incoming]
        if isinstance(start, str):
            self.start = _ReadOnlyDict({leaf: _boundary(f"start of {leaf!r}", start) for leaf in self.leaves})
        else:
            for nm in start:
                if nm not in self.leaves:
                    raise TopologyError(f"start boundary given for {nm!r}, which is not an input boundary; "
                                        f"the input boundaries are: {', '.join(self.leaves)}")
            self.start = _ReadOnlyDict({leaf: _boundary(f"start of {leaf!r}", start.get(leaf, "free"))
                                        for leaf in self.leaves})
        self.n_unknowns = 6 * len(self.leaves)
        pos = {n: i for i, n in enumerate(self.order)}
        for name, el in self.elements.items():
            fb = getattr(el, "feedback", None)
            if fb is not None:
                s = fb.sensor.element
                if s not in self.elements:
                    raise TopologyError(f"feedback of {name!r}: unknown sensor element {s!r}")
                if not isinstance(self.elements[s], (RigidBodyElement, Beam)):
                    raise TopologyError(f"feedback of {name!r}: the sensor must be on a rigid body or beam")
                if pos[s] >= pos[name]:
                    raise TopologyError(f"feedback of {name!r}: sensor element {s!r} must come before it "
                                        f"in the transfer order (upstream)")
        object.__setattr__(self, "_built", True)

    #: what the tree's kernels, counts and matrices (cached on it) are built from
    _STRUCTURE = frozenset(("elements", "start", "end", "parent", "incoming", "root", "order", "leaves",
                            "n_unknowns"))

    def __setattr__(self, name: str, value) -> None:
        if name in self._STRUCTURE and self.__dict__.get("_built"):
            # review2: ch.end = "clamped" after a solve kept the free-end kernel and count
            raise AttributeError(f"Tree.{name} cannot be changed after construction (the kernels, counts "
                                 f"and matrices cached on the tree were built from it): build a new Tree")
        object.__setattr__(self, name, value)

    def __getstate__(self) -> dict:
        """Pickle / copy the structure and the elements, not the caches built on them (compiled
        kernels hold ctypes pointers; a copy builds its own)."""
        return {k: v for k, v in self.__dict__.items() if not k.startswith("_") or k == "_built"}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({len(self.elements)} elements, root={self.root!r}, end={self.end!r})"

    # ------------------------------------------------------------------ evaluation
    def reduced_matrix(self, omega, damped: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """The reduced overall matrix ``U_bar(omega)`` of eq. (28) in transformed unknowns.

        Args:
            omega: circular frequencies [rad/s], array of N.
            damped: use complex stiffness k + i omega c (default: the undamped system).

        Returns:
            (A, logscale): A of shape (N, n, n), ``A = U_bar X`` for a change of unknowns X
            with det X > 0, and logscale (N, n) with ``sum(logscale) = -log det X``, so
            ``det U_bar = det A * exp(logscale.sum(axis=1))``. The null vectors of A are
            the unknowns that :meth:`states` expects (same omega, same X).
        """
        w = np.atleast_1d(np.asarray(omega, float))
        if any(getattr(el, "feedback", None) is not None for el in self.elements.values()):
            A, logscale, _ = self._propagate(w, damped, keep_all=False)
        else:
            A, logscale = self._propagate_fast(w, damped)
        return A, logscale

    def _reduced_matrix_reference(self, omega, damped: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`reduced_matrix` by the earlier propagation (full-width arrays, every column
        rescaled after every element); kept as the reference of benchmarks/mstmm.py and tests."""
        A, logscale, _ = self._propagate(np.atleast_1d(np.asarray(omega, float)), damped, keep_all=False)
        return A, logscale

    def states(self, omega: float, x: np.ndarray, damped: bool = False) -> SystemStates:
        """States at every element end at ``omega`` for the (scaled) unknown vector ``x``."""
        _, _, store = self._propagate(np.array([float(omega)]), damped, keep_all=True)
        x = np.asarray(x)
        ins = {n: [T[0] @ x for T in Ts] for n, Ts in store["in"].items()}
        outs = {n: T[0] @ x for n, T in store["out"].items()}
        return SystemStates(float(omega), ins, outs)

    def point_rows(self, point: Point, omega: float) -> np.ndarray:
        """3x12 map from the state at input end 0 of ``point.element`` to the point's displacement."""
        el = self.elements.get(point.element)
        if el is None:
            raise TopologyError(f"unknown element {point.element!r} for a point; "
                                f"elements are: {', '.join(self.elements)}")
        return _point_rows(el, point, np.array([float(omega)]))[0]

    # ------------------------------------------------------------------ internals
    def _row_metric(self) -> np.ndarray:
        """Fixed weights (12,) of the state rows for the re-orthonormalisation: 1/l for the
        displacements, 1 for the rotations, 1/(F l) for the moments, 1/F for the forces,
        with l the largest element dimension [m] and F the geometric mean of the elements'
        stiffness forces [N]: frequency independent, so it moves no root."""
        if getattr(self, "_D", None) is not None:
            return self._D
        lengths, forces = [], []
        for el in self.elements.values():
            if isinstance(el, Beam):
                lengths.append(el.length)
            elif isinstance(el, RigidBodyElement):
                lengths += [float(np.linalg.norm(el.output - p)) for p in el.inputs]
            elif isinstance(el, SpringSet):
                lengths += [float(np.linalg.norm(mt.position)) for mt in el.mounts]
        ell = max([x for x in lengths if x > 0], default=1.0)
        for el in self.elements.values():
            if isinstance(el, Beam):
                forces += [el.EA, el.EIy / ell ** 2, el.EIz / ell ** 2, el.GJ / ell ** 2]
            elif isinstance(el, SpringSet):
                forces += [k * ell for mt in el.mounts for k in mt.stiffness]
            elif hasattr(el, "stiffness"):
                forces += [k * ell for k in el.stiffness]
                forces += [k / ell for k in getattr(el, "torsional", ())]
        F = float(np.exp(np.mean(np.log(forces)))) if forces else 1.0
        self._D = np.repeat([1 / ell, 1.0, 1 / (F * ell), 1 / F], 3)
        return self._D

    def _postorder(self) -> list[str]:
        children: dict[str, list[str]] = {n: [] for n in self.elements}
        for (par, port), child in sorted(self.incoming.items(), key=lambda kv: (kv[0][0], kv[0][1])):
            children[par].append(child)
        out: list[str] = []
        seen: set[str] = set()
        stack = [(self.root, False)]
        while stack:
            n, done = stack.pop()
            if done:
                out.append(n)
                continue
            if n in seen:
                continue
            seen.add(n)
            stack.append((n, True))
            for c in reversed(children[n]):
                stack.append((c, False))
        return out

    def _propagate_fast(self, omega: np.ndarray, damped: bool):
        """As :meth:`_propagate` (same products, same QR re-orthonormalisation of beam
        segments, same final column scaling, hence the same A up to rounding) with two
        savings: every array carries only the columns (unknowns) it depends on (a branch
        its own leaf's six), and the column rescaling after the non-beam elements is done
        only when needed and once at the end (column scalings commute with every later step,
        so skipping them moves nothing): each array carries a bound of its largest entry
        (times the infinity norm of every element's transfer over the band); only when the
        bound passes LAZY_SCALE_MAX are the entries looked at, and rescaled if the largest
        lies outside [LAZY_SCALE_MIN, LAZY_SCALE_MAX].
        No feedback (the caller falls back to :meth:`_propagate`)."""
        N = omega.size
        n = self.n_unknowns
        dt = complex if damped else float
        logscale = np.zeros((N, n))
        live: list[_Cols] = []
        cons: list[_Cols] = []
        pending: dict[str, _Cols] = {}
        D = self._row_metric()

        def drop(a: _Cols) -> None:
            for i, b in enumerate(live):
                if b is a:
                    del live[i]
                    return

        def rescale(T: _Cols) -> None:
            cm = np.max(np.abs(T.d), axis=1)                    # (N, k)
            s = np.where(cm > 0, cm, 1.0)
            for arr in live:
                com, ia, it = np.intersect1d(arr.c, T.c, assume_unique=True, return_indices=True)
                if com.size:
                    arr.d[..., ia] /= s[:, None, it]
                    smin = float(np.min(s[:, it]))
                    arr.bound = arr.bound / smin if smin > 0 else np.inf
            T.bound = 1.0
            logscale[:, T.c] += np.log(s)

        def lazy(T: _Cols, growth: float) -> None:
            # growth: a bound of the factor by which the element can raise the largest entry
            # (infinity norm of its transfer matrix over the band); the entries are looked at
            # only when the running bound passes LAZY_SCALE_MAX
            T.bound = T.bound * growth
            if T.bound < LAZY_SCALE_MAX:
                return
            m = float(np.max(np.abs(T.d)))
            if not LAZY_SCALE_MIN < m < LAZY_SCALE_MAX:
                rescale(T)
                m = 1.0
            T.bound = m

        def normalise(T: _Cols, el: Element, growth: float = np.inf) -> None:
            if not isinstance(el, Beam):
                lazy(T, growth)
                return
            T.bound = 1.0
            nz = np.any(T.d != 0, axis=(0, 1))
            if not np.all(nz):
                T.d, T.c = T.d[..., nz], T.c[nz]
            S = T.c
            if S.size == 0:
                return
            shared = False
            for c in cons:
                com, ic, _ = np.intersect1d(c.c, S, assume_unique=True, return_indices=True)
                if com.size and np.any(c.d[..., ic] != 0):
                    shared = True
                    break
            if S.size > 12 or shared:
                if np.max(el.lambda_l(omega)) > FALLBACK_MAX_Z:
                    raise RuntimeError(
                        f"MSTMM: beam downstream of a multi-input body reaches lambda*L = "
                        f"{np.max(el.lambda_l(omega)):.1f} > {FALLBACK_MAX_Z:g} in this band; its "
                        f"determinant would lose accuracy to cancellation (re-orthonormalisation "
                        f"after a multi-input body is not implemented): lower f_hi")
                rescale(T)
                return
            Q, R = np.linalg.qr(T.d * D[None, :, None])
            dg = np.diagonal(R, axis1=1, axis2=2)
            ph = np.where(np.abs(dg) > 0, dg / np.where(np.abs(dg) > 0, np.abs(dg), 1.0), 1.0)
            Q = Q * ph[:, None, :]
            R = R * np.conj(ph)[:, :, None]
            Tn = Q / D[None, :, None]
            smax = np.max(np.abs(Tn), axis=(1, 2))
            smax = np.where(smax > 0, smax, 1.0)
            X = None                 # R^-1 / smax, only if another array carries these unknowns
            for arr in live:
                if arr is T:
                    continue
                if not np.intersect1d(arr.c, S, assume_unique=True).size:
                    continue
                if X is None:
                    X = np.linalg.inv(R) / smax[:, None, None]
                if not np.all(np.isin(S, arr.c)):
                    arr.widen(np.union1d(arr.c, S))
                idx = np.searchsorted(arr.c, S)
                sub = arr.d[..., idx]
                if np.any(sub != 0):
                    arr.d[..., idx] = sub @ X
                    arr.bound = np.inf            # unknown after the change of unknowns: look next time
            T.d = Tn / smax[:, None, None]
            logscale[:, S] += np.log(np.abs(np.diagonal(R, axis1=1, axis2=2)).real) + np.log(smax)[:, None]

        def advance(old: _Cols, new: _Cols, el: Element, growth: float = np.inf,
                    base: float | None = None) -> _Cols:
            drop(old)
            live.append(new)
            new.bound = old.bound if base is None else base
            normalise(new, el, growth)
            return new

        wmax2 = float(np.max(omega)) ** 2 if N else 0.0

        leaf_col = {leaf: 6 * i for i, leaf in enumerate(self.leaves)}
        for name in self.order:
            el = self.elements[name]
            ins = []
            for r in range(el.n_inputs):
                child = self.incoming.get((name, r))
                if child is None:
                    c0 = leaf_col[name]
                    d = np.zeros((N, 12, 6), dtype=dt)
                    rows = range(0, 6) if self.start[name] == "free" else range(6, 12)
                    for k, row in enumerate(rows):
                        d[:, row, k] = 1.0
                    T = _Cols(d, np.arange(c0, c0 + 6))
                    live.append(T)
                else:
                    T = pending.pop(child)
                ins.append(T)
            extra = None
            for r in range(1, el.n_inputs):
                Hr, H1 = el.constraint(r)
                cols = np.union1d(ins[r].c, ins[0].c)
                C = _Cols(Hr @ ins[r].wide(cols) - H1 @ ins[0].wide(cols), cols)
                cons.append(C)
                live.append(C)
                P = _Cols(_rigid_apply(el, r, omega, ins[r].d), ins[r].c)
                n0, n2 = _rigid_norms(el, r)
                P.bound = ins[r].bound * (n0 + wmax2 * n2)
                if extra is None:
                    extra = P
                else:
                    b = extra.bound + P.bound
                    extra = extra.plus(P)
                    extra.bound = b
            if extra is not None:
                live.append(extra)
                for a in ins[1:]:
                    drop(a)
            T = ins[0]
            if isinstance(el, RigidBodyElement):
                n0, n2 = _rigid_norms(el, 0)
                T = advance(T, _Cols(_rigid_apply(el, 0, omega, T.d), T.c), el, n0 + wmax2 * n2)
            else:
                for F in el.factors(omega, damped):
                    g = float(np.abs(F[0]).sum(axis=1).max()) if _constant(F) else np.inf
                    T = advance(T, _Cols(_apply(F, T.d), T.c), el, g)
            if extra is not None:
                T_new = T.plus(extra)
                drop(extra)
                T = advance(T, T_new, el, 1.0, base=T.bound + extra.bound)
            pending[name] = T
        T = pending.pop(self.root)
        if not isinstance(self.elements[self.root], Beam):
            # the earlier route's last step: the root's columns rescaled (after a beam root the
            # QR (or its rescale) left them as the earlier route does): the same unknowns x
            # for :meth:`states`
            rescale(T)
        full = np.arange(n)
        rows = T.wide(full)[:, 6:12, :] if self.end == "free" else T.wide(full)[:, 0:6, :]
        A = np.concatenate([rows, *(c.wide(full) for c in cons)], axis=1) if cons else rows.copy()
        return A, logscale

    def _propagate(self, omega: np.ndarray, damped: bool, keep_all: bool):
        N = omega.size
        n = self.n_unknowns
        dt = complex if damped else float
        logscale = np.zeros((N, n))
        live: list[np.ndarray] = []          # every array whose columns are unknowns
        cons: list[np.ndarray] = []
        pending: dict[str, np.ndarray] = {}
        store = {"in": {}, "out": {}}
        sensors = {el.feedback.sensor.element for el in self.elements.values()
                   if getattr(el, "feedback", None) is not None}

        kept: set[int] = set()
        D = self._row_metric()

        def normalise(T: np.ndarray, el: Element) -> None:
            """Re-orthonormalise the columns of T (a change of the unknowns applied to every
            live array, log det R carried into logscale). Without it the columns of a long
            beam all align with e^(lambda x) and det cancels (review defect 2). Only beams
            grow like that; after the other elements the columns are only rescaled."""
            if not isinstance(el, Beam):
                rescale(T)
                return
            S = np.nonzero(np.any(T != 0, axis=(0, 1)))[0]
            if S.size == 0:
                return
            if S.size > 12 or any(np.any(c[..., S] != 0) for c in cons):
                # after a multi-input body the columns of T alone need not be independent
                # (R would hide roots of the branches); keep the column scaling there
                if isinstance(el, Beam) and np.max(el.lambda_l(omega)) > FALLBACK_MAX_Z:
                    raise RuntimeError(
                        f"MSTMM: beam downstream of a multi-input body reaches lambda*L = "
                        f"{np.max(el.lambda_l(omega)):.1f} > {FALLBACK_MAX_Z:g} in this band; its "
                        f"determinant would lose accuracy to cancellation (re-orthonormalisation "
                        f"after a multi-input body is not implemented): lower f_hi")
                rescale(T)
                return
            Q, R = np.linalg.qr(T[..., S] * D[None, :, None])
            dg = np.diagonal(R, axis1=1, axis2=2)
            ph = np.where(np.abs(dg) > 0, dg / np.where(np.abs(dg) > 0, np.abs(dg), 1.0), 1.0)
            Q = Q * ph[:, None, :]
            R = R * np.conj(ph)[:, :, None]
            Tn = Q / D[None, :, None]
            smax = np.max(np.abs(Tn), axis=(1, 2))
            smax = np.where(smax > 0, smax, 1.0)
            X = np.linalg.inv(R) / smax[:, None, None]
            for arr in live:
                if arr is T:
                    arr[..., S] = Tn / smax[:, None, None]
                elif np.any(arr[..., S] != 0):
                    arr[..., S] = arr[..., S] @ X
            logscale[:, S] += np.log(np.abs(np.diagonal(R, axis1=1, axis2=2)).real) + np.log(smax)[:, None]

        def rescale(T: np.ndarray) -> None:
            cm = np.max(np.abs(T), axis=1)                    # (N, n)
            s = np.where(cm > 0, cm, 1.0)
            for arr in live:
                arr /= s[:, None, :]
            logscale[...] += np.log(s)

        def advance(old: np.ndarray, new: np.ndarray, el: Element) -> np.ndarray:
            if id(old) not in kept:
                for i, a in enumerate(live):
                    if a is old:
                        del live[i]
                        break
            live.append(new)
            normalise(new, el)
            return new

        leaf_col = {leaf: 6 * i for i, leaf in enumerate(self.leaves)}
        for name in self.order:
            el = self.elements[name]
            ins = []
            for r in range(el.n_inputs):
                child = self.incoming.get((name, r))
                if child is None:
                    T = np.zeros((N, 12, n), dtype=dt)
                    c0 = leaf_col[name]
                    rows = range(0, 6) if self.start[name] == "free" else range(6, 12)
                    for k, row in enumerate(rows):
                        T[:, row, c0 + k] = 1.0
                    live.append(T)
                else:
                    T = pending.pop(child)
                ins.append(T)
            if keep_all or name in sensors:
                store["in"][name] = ins
                kept.update(id(a) for a in ins)
            # constraints (eq. 18) and force transfer of the extra input ends (eq. 16), taken
            # before the output transfer rescales the columns
            extra = None
            for r in range(1, el.n_inputs):
                Hr, H1 = el.constraint(r)
                C = Hr @ ins[r] - H1 @ ins[0]
                cons.append(C)
                live.append(C)
                P = el.port_transfer(omega, r) @ ins[r]
                extra = P if extra is None else extra + P
            if extra is not None:
                live.append(extra)
                for a in ins[1:]:
                    if id(a) not in kept:
                        live[:] = [b for b in live if b is not a]
            T = ins[0]
            for F in el.factors(omega, damped):
                T = advance(T, F @ T, el)
            if extra is not None:
                T_new = T + extra
                live[:] = [b for b in live if b is not extra]
                T = advance(T, T_new, el)
            if isinstance(el, SpringSet) and el.feedback is not None:
                sp = el.feedback.sensor
                uP = _point_rows(self.elements[sp.element], sp, omega) @ store["in"][sp.element][0]
                G = el.feedback_matrix(omega, damped)
                T = advance(T, T + G @ uP, el)
            if keep_all:
                store["out"][name] = T
                kept.add(id(T))
            pending[name] = T
        T = pending.pop(self.root)
        rows = T[:, 6:12, :] if self.end == "free" else T[:, 0:6, :]
        A = np.concatenate([rows, *cons], axis=1) if cons else rows.copy()
        return A, logscale, store


class Chain(Tree):
    """A chain of elements from the start boundary to the end boundary (eq. 2 repeated).

    Args:
        elements: the elements in transfer order (each with a single input end).
        start, end: "clamped" or "free" boundary at the input end of the first element and
            at the output end of the last.
        names: optional element names (default "e0", "e1", ...).
    """

    def __init__(self, elements: Sequence[Element], start: str = "clamped", end: str = "free",
                 names: Sequence[str] | None = None) -> None:
        if isinstance(elements, (str, bytes, Element, Mapping)) or not hasattr(elements, "__iter__"):
            raise TopologyTypeError(f"elements must be a list of MSTMM elements, got {type(elements).__name__}")
        elements = list(elements)
        if not elements:
            raise TopologyError("a chain needs at least one element")
        names = [f"e{i}" for i in range(len(elements))] if names is None else list(names)
        if len(names) != len(elements) or len(set(names)) != len(names):
            raise TopologyError("Chain names must be unique, one per element")
        for nm, el in zip(names, elements):
            if isinstance(el, Element) and el.n_inputs != 1:
                raise TopologyError(f"element {nm!r} has {el.n_inputs} input ends: use a Tree")
        links = [(names[i], names[i + 1]) for i in range(len(elements) - 1)]
        super().__init__(dict(zip(names, elements)), links, start=_boundary("start", start), end=end)


class _Cols:
    """An array (N, 12 or 6, k) of states (or constraint rows) in terms of the unknowns ``c``
    (sorted column indices into the n unknowns); the other columns are zero."""

    __slots__ = ("d", "c", "bound")

    def __init__(self, d: np.ndarray, c: np.ndarray) -> None:
        self.d, self.c = d, c
        self.bound = 1.0          # an upper bound of max |d| (see _propagate_fast)

    def wide(self, cols: np.ndarray) -> np.ndarray:
        """The data on the columns ``cols`` (a sorted superset of ``c``), zeros elsewhere."""
        if cols.size == self.c.size:
            return self.d
        out = np.zeros(self.d.shape[:2] + (cols.size,), dtype=self.d.dtype)
        out[..., np.searchsorted(cols, self.c)] = self.d
        return out

    def widen(self, cols: np.ndarray) -> None:
        self.d, self.c = self.wide(cols), cols

    def plus(self, other: "_Cols") -> "_Cols":
        cols = np.union1d(self.c, other.c)
        return _Cols(self.wide(cols) + other.wide(cols), cols)


def _constant(F: np.ndarray) -> bool:
    """F (N, 12, 12) is one matrix broadcast over N (or N = 1)."""
    return F.ndim == 3 and (F.shape[0] == 1 or F.strides[0] == 0)


def _apply(F: np.ndarray, d: np.ndarray) -> np.ndarray:
    """F @ d for F (N, 12, 12), a constant F broadcast over N taken as one 12x12 matrix."""
    if F.ndim == 3 and F.shape[0] > 1 and F.strides[0] == 0:
        return F[0] @ d
    with np.errstate(invalid="ignore", over="ignore"):         # a pole's inf: NaN, flagged by the callers
        return F @ d


def _rigid_norms(el: RigidBodyElement, port: int) -> tuple[float, float]:
    """Infinity norms of U0 and U2 of a rigid body's port transfer (growth bounds)."""
    cache = el.__dict__.setdefault("_norms", {})
    if port not in cache:
        U0, U2 = el._parts(port)
        cache[port] = (float(np.abs(U0).sum(axis=1).max()), float(np.abs(U2).sum(axis=1).max()))
    return cache[port]


def _rigid_apply(el: RigidBodyElement, port: int, omega: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``port_transfer(omega, port) @ d`` as ``U0 @ d + omega^2 (U2 @ d)`` (eqs 17, 21): two
    constant products instead of building the (N, 12, 12) matrices."""
    U0, U2 = el._parts(port)
    out = U0 @ d
    if np.any(U2):
        out += (omega ** 2)[:, None, None] * (U2 @ d)
    return out


def _point_rows(el: Element, point: Point, omega: np.ndarray) -> np.ndarray:
    """(N, 3, 12) map from the state at input end 0 of ``el`` to the displacement of ``point``."""
    if isinstance(el, RigidBodyElement):
        return np.broadcast_to(el.point_rows(point.offset), (omega.size, 3, 12))
    if isinstance(el, Beam):
        x = float(point.offset[0])
        if not 0 <= x <= el.length:
            raise ParameterError(f"point on beam {point.element!r}: x = {x:g} m is outside [0, {el.length:g}]")
        return el.transfer_at(omega, x)[:, 0:3, :]
    raise ParameterError(f"point on element {point.element!r}: only rigid bodies and beams have material "
                         f"points, not {type(el).__name__}")


class _ReadOnlyDict(dict):
    """A dict that cannot be changed in place (a tree's input boundaries: review2)."""

    def _refuse(self, *args, **kwargs):
        raise TypeError("a Tree's start boundaries cannot be changed after construction: build a new Tree")

    __setitem__ = __delitem__ = update = pop = popitem = clear = setdefault = __ior__ = _refuse

    def __reduce__(self):
        return (type(self), (dict(self),))

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self


def _boundary(what: str, bc: str) -> str:
    if bc not in BOUNDARIES:
        raise TopologyError(f"{what} boundary must be one of {BOUNDARIES}, got {bc!r}")
    return bc
