"""Model: a linear(ised) system described once, symbolically, in named parameters.

A model is built from blocks that read like the physics:

* ``second_order(M, C, K, B, force)`` for ``M q'' + C q' + K q = B u + force``,
* ``first_order(z, lhs, rhs)`` for ``lhs * z' = rhs`` (a coil current, a filter state),
  where ``rhs`` and ``force`` may use any coordinate, velocity (``m.dot(q)``), first-order
  state or input, so electromechanical couplings need no hand-assembled A,
* or ``state_space(A, B, C, D)`` directly.

From it the model derives, in CasADi SX: the descriptor form ``E x' = F x + G u``,
``A = E^-1 F``, the characteristic polynomial ``det(s E - F)`` (= ``det(M s^2 + C s + K)``
for a purely mechanical model: physical coefficients, leading one ``det M``, no division
by a mass), and numeric/``control.StateSpace`` realisations at the nominal values or
with overrides.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Mapping, Sequence

import casadi as ca
import numpy as np

from .params import ArgumentTypeError, Param, ParameterError, resolve_overrides
from .symbolic.charpoly import charpoly as _charpoly
from .symbolic.charpoly import polymatrix_det
from .symbolic.charpoly import cofactor_det, polymul
from .spectra import spectral_abscissa
from .symbolic.sturm import exact_counts

__all__ = ["Model", "ModelError"]


class ModelError(ValueError):
    """The model's structure or matrices are invalid (singular mass matrix, wrong shapes, ...)."""


@dataclass
class _FirstOrder:
    state: ca.SX
    lhs: ca.SX
    rhs: ca.SX


@dataclass
class _Delayed:
    """A placeholder symbol standing for ``expr(t - k tau)``."""

    placeholder: ca.SX
    expr: ca.SX
    tau: str
    k: int


class Model:
    """A linear time-invariant model whose matrices are CasADi SX in named parameters.

    Parameters
    ----------
    name : str
        The model's name (a case's name, a legend, the ``control.StateSpace`` name).
    description : str, optional
        One line on what the model is, for reports.

    Raises
    ------
    ArgumentTypeError
        If ``name`` or ``description`` is not a string.

    Examples
    --------
    A mass on a spring with a velocity-feedback gain:

    >>> m = Model("oscillator")
    >>> mass = m.param("m", 1.0, "kg")
    >>> k = m.param("k", 4.0, "N/m")
    >>> g = m.param("g", 0.5, "N s/m")
    >>> q = m.second_order([[mass]], [[g]], [[k]])
    >>> m.charpoly()          # SX: [m, g, k]
    """

    def __init__(self, name: str, description: str = "") -> None:
        if not isinstance(name, str):
            raise ArgumentTypeError(f"Model name must be a string, got {type(name).__name__} {name!r}")
        if not isinstance(description, str):
            raise ArgumentTypeError(f"Model description must be a string, got {type(description).__name__}")
        self.name = name
        self.description = description
        self._params: dict[str, Param] = {}
        self._syms: dict[str, ca.SX] = {}
        self._q: list[ca.SX] = []          # generalized coordinates
        self._v: list[ca.SX] = []          # their velocities
        self._a: list[ca.SX] = []          # their accelerations (for outputs only)
        self._coord_names: list[str] = []
        self._z: list[_FirstOrder] = []    # first-order states
        self._z_pending: dict[str, ca.SX] = {}
        self._u: list[ca.SX] = []
        self._u_names: list[str] = []
        self._mech: tuple | None = None    # (M, C, K, B, force)
        self._direct: tuple | None = None  # (A, B, C, D, names)
        self._outputs: list[tuple[str, ca.SX]] = []
        self._latex: dict[str, str] = {}   # typeset names given to coordinates, states, inputs
        self._cache: dict = {}
        self._delays: list[_Delayed] = []  # delayed terms (m.delayed), in creation order

    # ------------------------------------------------------------------ parameters
    def param(self, name: str, value: float, unit: str = "", source: str = "", **kwargs) -> ca.SX:
        """Declare a parameter and return its SX symbol.

        Parameters
        ----------
        name : str
            Identifier (used by overrides, maps and formulas).
        value : float
            Nominal value in SI units.
        unit : str, optional
            SI unit text; masses ("kg"), inertias and inductances must be positive.
        source : str, optional
            Citation, e.g. "seed 001 after eq. (32)".
        **kwargs
            ``lower``, ``upper``, ``positive``, ``description``, ``latex`` (see
            :class:`~workbench.params.Param`).

        Returns
        -------
        casadi.SX
            The parameter's symbol.

        Raises
        ------
        ArgumentTypeError
            If ``name`` is not a string.
        ParameterError
            If the parameter is declared twice, or its value is not allowed by its unit or bounds.
        """
        if not isinstance(name, str):
            raise ArgumentTypeError(f"parameter name must be a string, got {type(name).__name__} {name!r} "
                                    f"(usage: m.param(name, value, unit, source))")
        if name in self._params:
            raise ParameterError(f"parameter {name!r} is declared twice in model {self.name!r}")
        p = Param(name, value, unit, source, **kwargs)
        sym = ca.SX.sym(name)
        self._params[name] = p
        self._syms[name] = sym
        self._invalidate()
        return sym

    def declare(self, params: "Mapping[str, Param] | Sequence[Param]", **overrides: float) -> dict[str, ca.SX]:
        """Declare every Param of ``params`` (a case's ``PARAMS``), with ``overrides`` applied.

        Parameters
        ----------
        params : mapping of str to Param, or sequence of Param
            The parameters, e.g. a case's ``PARAMS``.
        **overrides : float
            New nominal values by name [SI units].

        Returns
        -------
        dict of str to casadi.SX
            Name -> SX symbol, in the order of ``params``.

        Raises
        ------
        ParameterError
            If an override names no parameter of ``params`` or a value is not allowed.
        """
        from .params import apply_overrides

        return {name: self._declare(p) for name, p in apply_overrides(params, overrides, self.name).items()}

    def _declare(self, p: Param) -> ca.SX:
        return self.param(p.name, p.value, p.unit, p.source, lower=p.lower, upper=p.upper,
                          positive=p.positive, description=p.description, latex=p.latex)

    @property
    def params(self) -> dict[str, Param]:
        """The declared parameters, in declaration order."""
        return dict(self._params)

    @property
    def symbols(self) -> dict[str, ca.SX]:
        """Parameter name -> SX symbol."""
        return dict(self._syms)

    @property
    def p(self) -> ca.SX:
        """All parameter symbols as one SX column, in declaration order."""
        return ca.vertcat(*self._syms.values()) if self._syms else ca.SX(0, 1)

    def values(self, **overrides: float) -> dict[str, float]:
        """Nominal parameter values with ``overrides``.

        Parameters
        ----------
        **overrides : float
            New values by parameter name [SI units].

        Returns
        -------
        dict of str to float
            Every parameter's value, in declaration order.

        Raises
        ------
        ParameterError
            If an override names no parameter or a value is not allowed (NaN, out of bounds).
        """
        return resolve_overrides(self._params, overrides)

    def symbol(self, name: str) -> ca.SX:
        """The SX symbol of the parameter ``name``.

        Parameters
        ----------
        name : str
            A declared parameter.

        Returns
        -------
        casadi.SX
            Its symbol.

        Raises
        ------
        ParameterError
            If the model has no parameter ``name``.
        """
        if name not in self._syms:
            raise ParameterError(f"unknown parameter {name!r}; the model's parameters are: "
                                 f"{', '.join(self._syms) or 'none'}")
        return self._syms[name]

    # ------------------------------------------------------------------ variables
    def coordinates(self, names: str | Sequence[str], latex: str | Sequence[str] | None = None) -> ca.SX:
        """Declare generalized coordinates; return them as SX.

        Parameters
        ----------
        names : str or sequence of str
            ``"x1 x2 x3"`` or a list of names.
        latex : str or sequence of str, optional
            Their typeset names, one per coordinate (a string is split at spaces like
            ``names``), e.g. ``latex=[r"\\xi", "x_{\\Gamma}"]``; by default the rule of
            :func:`~workbench.symbolic.latex.latex_name` (``xi`` -> ``\\xi``).

        Returns
        -------
        casadi.SX
            The coordinates as a column.

        Raises
        ------
        ModelError
            If coordinates are already declared, no name is given, names repeat, or
            ``latex`` has another length than ``names``.
        ArgumentTypeError
            If ``names`` or ``latex`` are not strings.
        """
        if self._q:
            raise ModelError(f"model {self.name!r}: generalized coordinates are already declared")
        if not isinstance(names, str) and not (hasattr(names, "__iter__") and
                                               all(isinstance(n, str) for n in names)):
            raise ArgumentTypeError(f"coordinates: give names as a string or a list of strings, got {names!r}")
        names = names.split() if isinstance(names, str) else list(names)
        if not names:
            raise ModelError("coordinates: give at least one name")
        if len(set(names)) != len(names):
            raise ModelError(f"coordinates: names must be distinct, got {names!r}")
        self._set_latex("coordinates", names, latex)
        self._coord_names = names
        self._q = [ca.SX.sym(n) for n in names]
        self._v = [ca.SX.sym(f"d{n}") for n in names]
        self._a = [ca.SX.sym(f"dd{n}") for n in names]
        return ca.vertcat(*self._q)

    def state(self, name: str, latex: str | None = None) -> ca.SX:
        """Declare a first-order state (e.g. a coil current); give its equation with ``first_order``.

        Parameters
        ----------
        name : str
            The state's name.
        latex : str, optional
            Its typeset name (default: :func:`~workbench.symbolic.latex.latex_name`).

        Returns
        -------
        casadi.SX
            The state's symbol.

        Raises
        ------
        ModelError
            If the name is empty or declared twice.
        ArgumentTypeError
            If ``name`` or ``latex`` is not a string.
        """
        _check_name("state name", name)
        if name in self._z_pending or any(str(z.state) == name for z in self._z):
            raise ModelError(f"state {name!r} is declared twice")
        self._set_latex("state", [name], None if latex is None else [latex])
        s = ca.SX.sym(name)
        self._z_pending[name] = s
        return s

    def input(self, name: str, latex: str | None = None) -> ca.SX:
        """Declare an input (a disturbance force, a base motion, a control voltage).

        Parameters
        ----------
        name : str
            The input's name.
        latex : str, optional
            Its typeset name (default: :func:`~workbench.symbolic.latex.latex_name`).

        Returns
        -------
        casadi.SX
            The input's symbol.

        Raises
        ------
        ModelError
            If the name is empty or declared twice.
        ArgumentTypeError
            If ``name`` or ``latex`` is not a string.
        """
        _check_name("input name", name)
        if name in self._u_names:
            raise ModelError(f"input {name!r} is declared twice")
        self._set_latex("input", [name], None if latex is None else [latex])
        s = ca.SX.sym(name)
        self._u.append(s)
        self._u_names.append(name)
        self._invalidate()
        return s

    def dot(self, expr) -> ca.SX:
        """Time derivative of an expression linear in the coordinates (q -> q').

        Parameters
        ----------
        expr : casadi.SX or array_like
            An expression linear in the generalized coordinates.

        Returns
        -------
        casadi.SX
            The same combination of the velocities.

        Raises
        ------
        ModelError
            If no coordinates are declared yet.
        """
        self._need_coords("dot")
        q, v = ca.vertcat(*self._q), ca.vertcat(*self._v)
        return ca.mtimes(ca.jacobian(ca.SX(expr), q), v)

    def ddot(self, expr) -> ca.SX:
        """Second time derivative of an expression linear in the coordinates (for outputs).

        Parameters
        ----------
        expr : casadi.SX or array_like
            An expression linear in the generalized coordinates.

        Returns
        -------
        casadi.SX
            The same combination of the accelerations (usable in :meth:`output`).

        Raises
        ------
        ModelError
            If no coordinates are declared yet.
        """
        self._need_coords("ddot")
        q, a = ca.vertcat(*self._q), ca.vertcat(*self._a)
        return ca.mtimes(ca.jacobian(ca.SX(expr), q), a)

    # ------------------------------------------------------------------ blocks
    def second_order(self, M, C, K, B=None, force=None, *, singular_limit: bool = False) -> ca.SX:
        """Mechanical block ``M q'' + C q' + K q = B u + force`` (seed 001 eq. (32) form).

        Parameters
        ----------
        M, C, K : array_like or casadi.SX
            n x n mass [kg], damping [N s/m] and stiffness [N/m] matrices (numeric or SX in the
            parameters).
        B : array_like or casadi.SX, optional
            n x n_u input matrix for the declared inputs.
        force : casadi.SX or sequence, optional
            n-vector of further generalized forces, linear in coordinates, velocities
            (``m.dot``), first-order states and inputs.
        singular_limit : bool, optional
            Accept a mass matrix that is singular at the declared values because a mass vanishes
            there (a fully compensated inertia): the model is then a descriptor system, served by
            ``descriptor``, ``charpoly``, ``poles`` and ``is_stable``, while ``numeric`` (which
            inverts E) refuses it. A negative or non-finite mass is refused as always.

        Returns
        -------
        casadi.SX
            The coordinates (declared here as q1..qn if not declared before).

        Raises
        ------
        ModelError
            If the model already has a block or a state-space form, the shapes disagree, or the
            mass matrix is singular, not finite or not positive definite at the nominal values.
        """
        if self._direct is not None:
            raise ModelError(f"model {self.name!r} already has a state-space form")
        if self._mech is not None:
            raise ModelError(f"model {self.name!r} already has a second-order block")
        M, C, K = (_as_sx(X, what) for X, what in ((M, "mass matrix M"), (C, "damping matrix C"),
                                                   (K, "stiffness matrix K")))
        n = M.shape[0]
        for label, X in (("mass matrix M", M), ("damping matrix C", C), ("stiffness matrix K", K)):
            if X.shape[0] != X.shape[1]:
                raise ModelError(f"{label} must be square, got shape {X.shape[0]}x{X.shape[1]}")
            if X.shape != (n, n):
                raise ModelError(f"{label} has shape {X.shape[0]}x{X.shape[1]}, expected {n}x{n} like M")
        if not self._q:
            self.coordinates([f"q{i + 1}" for i in range(n)])
        elif len(self._q) != n:
            raise ModelError(f"mass matrix M is {n}x{n} but {len(self._q)} coordinates are declared")
        if B is None:
            B = ca.SX(n, len(self._u))
        B = _as_sx(B, "input matrix B")
        if B.shape != (n, len(self._u)):
            raise ModelError(f"input matrix B has shape {B.shape[0]}x{B.shape[1]}, expected "
                             f"{n}x{len(self._u)} (declare inputs with m.input first)")
        if force is None:
            force = ca.SX(n, 1)
        elif isinstance(force, (list, tuple)):
            force = ca.vertcat(*[_as_sx(f, "force") for f in force])
        else:
            force = _as_sx(force, "force")
        if force.shape != (n, 1):
            raise ModelError(f"force must be a {n}-vector, got shape {force.shape[0]}x{force.shape[1]}")
        self._mech = (M, C, K, B, force)
        self._check_mass(self.values(), singular_limit=singular_limit)
        self._invalidate()
        return ca.vertcat(*self._q)

    def first_order(self, state: ca.SX, lhs, rhs) -> None:
        """First-order equation ``lhs * state' = rhs`` (e.g. ``L i' = u - R i - Bl (x3' - x2')``).

        Parameters
        ----------
        state : casadi.SX
            A state declared with :meth:`state`.
        lhs : casadi.SX or float
            The coefficient of its derivative (nonzero at the nominal values).
        rhs : casadi.SX
            The right-hand side, linear in coordinates, velocities, first-order states and inputs.

        Raises
        ------
        ModelError
            If ``state`` is not a declared state without an equation, or the model has a
            state-space form.
        """
        name = str(state)
        if name not in self._z_pending:
            raise ModelError(f"first_order: {name!r} is not a declared state (use m.state first)")
        if self._direct is not None:
            raise ModelError(f"model {self.name!r} already has a state-space form")
        lhs, rhs = _as_sx(lhs, f"first_order lhs of {name!r}"), _as_sx(rhs, f"first_order rhs of {name!r}")
        self._z.append(_FirstOrder(self._z_pending.pop(name), lhs, rhs))
        self._invalidate()

    def state_space(self, A, B=None, C=None, D=None, states: Sequence[str] | None = None,
                    outputs: Sequence[str] | None = None) -> None:
        """Give the first-order form ``x' = A x + B u``, ``y = C x + D u`` directly.

        Parameters
        ----------
        A : array_like, casadi.SX or control.StateSpace
            The n x n state matrix [1/s]; or a ``control.StateSpace`` (a ``TransferFunction`` is
            converted with ``control.ss``), whose matrices, state, input and output names are then
            taken over (give no B, C, D).
        B : array_like or casadi.SX, optional
            n x n_u input matrix (default: no input).
        C : array_like or casadi.SX, optional
            Output matrix (default: the identity, every state an output).
        D : array_like or casadi.SX, optional
            Feedthrough (default: zero).
        states : sequence of str, optional
            The state names (default x1..xn).
        outputs : sequence of str, optional
            The output names (default: the state names when C is square, else y1..yp).

        Raises
        ------
        ModelError
            If the model already has blocks or a state-space form, a shape disagrees, or an entry
            is NaN, infinite or complex.
        """
        if self._mech is not None or self._z:
            raise ModelError(f"model {self.name!r} already has second/first-order blocks")
        if self._direct is not None:
            raise ModelError(f"model {self.name!r} already has a state-space form")
        sys = _control_system(A)
        if sys is not None:
            if B is not None or C is not None or D is not None:
                raise ModelError("state_space: give either a control.StateSpace or matrices A, B, C, D, not both")
            A, B, C, D = sys.A, sys.B, sys.C, sys.D
            states = states or list(sys.state_labels)
            outputs = outputs or list(sys.output_labels)
            if self._u_names:
                if len(self._u_names) != sys.ninputs:
                    raise ModelError(f"state_space: the system has {sys.ninputs} inputs but "
                                     f"{len(self._u_names)} are declared ({', '.join(self._u_names)})")
            else:
                for nm in sys.input_labels:
                    self.input(nm)
        A = _as_sx(A, "state matrix A")
        n = A.shape[0]
        if A.shape != (n, n):
            raise ModelError(f"state matrix A must be square, got shape {A.shape[0]}x{A.shape[1]}")
        B = ca.SX(n, len(self._u)) if B is None else _as_sx(B, "input matrix B")
        if B.shape[0] != n:
            raise ModelError(f"input matrix B has {B.shape[0]} rows, expected {n}")
        if self._u and B.shape[1] != len(self._u):
            raise ModelError(f"input matrix B has {B.shape[1]} columns but {len(self._u)} inputs are "
                             f"declared ({', '.join(self._u_names)})")
        C = ca.SX.eye(n) if C is None else _as_sx(C, "output matrix C")
        if C.shape[1] != n:
            raise ModelError(f"output matrix C has {C.shape[1]} columns, expected {n}")
        D = ca.SX(C.shape[0], B.shape[1]) if D is None else _as_sx(D, "feedthrough D")
        if D.shape != (C.shape[0], B.shape[1]):
            raise ModelError(f"feedthrough D has shape {D.shape[0]}x{D.shape[1]}, expected "
                             f"{C.shape[0]}x{B.shape[1]}")
        names = _names("states", states, n) if states else [f"x{i + 1}" for i in range(n)]
        ynames = _names("outputs", outputs, C.shape[0]) if outputs else None
        if not self._u_names:
            self._u_names = [f"u{i + 1}" for i in range(B.shape[1])]
        self._direct = (A, B, C, D, names, ynames)
        self._invalidate()

    def output(self, name: str, expr) -> None:
        """Declare an output.

        Parameters
        ----------
        name : str
            The output's name.
        expr : casadi.SX
            Linear in coordinates, velocities, accelerations (``m.ddot``), first-order states and
            inputs.

        Raises
        ------
        ModelError
            If the output is declared twice.
        ArgumentTypeError
            If ``name`` is not a string.
        """
        if any(n == name for n, _ in self._outputs):
            raise ModelError(f"output {name!r} is declared twice")
        if not isinstance(name, str):
            raise ArgumentTypeError(f"output name must be a string, got {type(name).__name__} {name!r}")
        self._outputs.append((name, _as_sx(expr, f"output {name!r}")))
        self._invalidate()

    # ------------------------------------------------------------------ delays
    def delayed(self, expr, tau) -> ca.SX:
        """A placeholder for ``expr(t - tau)``, to use in ``second_order`` forces and
        ``first_order`` right-hand sides (a delayed feedback, a transport lag).

        Parameters
        ----------
        expr : SX
            Scalar expression linear in the coordinates, their velocities (``m.dot(q)``) and
            the first-order states; its coefficients may hold parameters. A delayed
            acceleration (``m.ddot``) would make the system neutral and is refused; so is a
            delayed input (it does not change the characteristic function).
        tau : SX or str
            The delay [s]: a parameter of the model (its symbol or name), or an integer
            multiple ``k * tau`` of it (commensurate delays). One delay parameter per model.

        Returns
        -------
        SX
            A symbol standing for ``expr(t - k tau)``; the model's characteristic function
            becomes the quasi-polynomial of :meth:`charquasi`.

        Raises
        ------
        ModelError
            ``tau`` is a number, an expression of several parameters, not an integer multiple
            of one parameter, negative at its nominal value, or another delay parameter than
            an earlier term's; ``expr`` is not linear in the states, holds an acceleration,
            an input or another delayed term, or holds no state at all.
        """
        name, k = self._delay_multiple(tau)
        e = _as_sx(expr, "delayed: expr")
        if e.shape != (1, 1):
            raise ModelError(f"delayed: expr must be a scalar, got shape {e.shape[0]}x{e.shape[1]}")
        states = self._delay_states()
        acc = ca.vertcat(*self._a) if self._a else ca.SX(0, 1)
        if acc.numel() and ca.depends_on(e, acc):
            raise ModelError("delayed: expr holds an acceleration (m.ddot): a delayed highest derivative makes "
                             "the system neutral, which is not supported (exact counts of neutral systems need "
                             "conditions on the delay-difference part); delay a position or a velocity instead")
        u = ca.vertcat(*self._u) if self._u else ca.SX(0, 1)
        if u.numel() and ca.depends_on(e, u):
            raise ModelError("delayed: expr holds an input; a delayed input does not change the characteristic "
                             "function: delay the measured signal of the feedback law instead")
        for d in self._delays:
            if ca.depends_on(e, d.placeholder):
                raise ModelError("delayed: expr holds another delayed term; give the delays as k * tau instead")
        if not states.numel() or not ca.depends_on(e, states):
            raise ModelError(f"delayed: expr {e} holds no coordinate, velocity or first-order state")
        known = set(self._syms) | {str(x) for x in ca.symvar(states)}
        stray = [str(x) for x in ca.symvar(e) if str(x) not in known]
        if stray:
            raise ModelError(f"delayed: expr holds {stray[0]!r}, which is neither a parameter nor a state")
        if ca.depends_on(ca.jacobian(e, states), states):
            raise ModelError(f"delayed: expr {e} is not linear in the states")
        label = f"{e}(t-{'' if k == 1 else f'{k}*'}{name})"
        ph = ca.SX.sym(label)
        self._delays.append(_Delayed(ph, e, name, k))
        self._invalidate()
        return ph

    @property
    def delay_parameter(self) -> str | None:
        """Name of the delay parameter of the model's delayed terms (None without delays)."""
        return self._delays[0].tau if self._delays else None

    @property
    def state_symbols(self) -> ca.SX | None:
        """The state vector x = [q, v, z] of a model of blocks as SX symbols (coordinates,
        velocities, first-order states; the order of :attr:`state_names`), None for a model
        given by ``state_space``."""
        if self._direct is not None:
            return None
        zs = [f.state for f in self._z]
        return ca.vertcat(*(self._q + self._v + zs)) if (self._q or zs) else ca.SX(0, 1)

    @property
    def has_delays(self) -> bool:
        """True when the model holds delayed terms (:meth:`delayed`)."""
        return bool(self._delays)

    def charquasi(self) -> list[list[ca.SX]]:
        """The characteristic quasi-polynomial ``sum_k P_k(s) exp(-k s tau)``, as the P_k.

        It is ``det(s E - F0 - sum_k F_k z^k)`` with ``z = exp(-s tau)``, expanded in powers of
        z; computed division-free on the polynomial matrix ``M s^2 + C s + K`` extended by the
        first-order rows, like :meth:`charpoly` (whose result is ``[charpoly]`` for a model
        without delays).

        Returns
        -------
        list of list of SX
            ``[P_0, P_1, ..., P_K]``, each a list of SX coefficients, highest power of s first
            (structural leading zeros dropped); ``P_0`` has the degree of the model's
            state, the others lower (a retarded system).

        Raises
        ------
        ModelError
            A model given by ``state_space`` with delayed terms, or a delayed term that does
            not enter linearly.
        """
        cache = self._cache
        if "charquasi" not in cache:
            if not self._delays:
                cache["charquasi"] = [[c for c in ca.vertsplit(ca.SX(self.charpoly()))]]
            else:
                cache["charquasi"] = self._quasi_coefficients()
        return [list(p) for p in cache["charquasi"]]

    def charpoly_zero_delay(self) -> ca.SX:
        """The characteristic polynomial at tau = 0: ``sum_k P_k`` (the delayed terms acting at once).

        Returns
        -------
        casadi.SX
            Coefficients highest power first, like :meth:`charpoly`.
        """
        parts = self.charquasi()
        n = max(len(p) for p in parts)
        out = [ca.SX(0)] * n
        for p in parts:
            for i, c in enumerate(p):
                out[n - len(p) + i] = out[n - len(p) + i] + c
        return ca.vertcat(*out)

    def _delay_multiple(self, tau) -> tuple[str, int]:
        """(parameter name, k) of a delay ``k * tau``; ModelError naming the argument otherwise."""
        if isinstance(tau, str):
            if tau not in self._syms:
                raise ModelError(f"delayed: tau {tau!r} is not a parameter of model {self.name!r} "
                                 f"(declare it with m.param)")
            sym = self._syms[tau]
        elif isinstance(tau, (ca.SX, ca.MX)):
            sym = ca.SX(tau) if isinstance(tau, ca.SX) else None
            if sym is None or sym.shape != (1, 1):
                raise ModelError("delayed: tau must be a scalar parameter symbol of the model")
        else:
            raise ModelError(f"delayed: tau must be a parameter symbol of the model (declare it with m.param), "
                             f"got {type(tau).__name__} {tau!r}")
        found = [v for v in ca.symvar(sym) if str(v) in self._syms and ca.is_equal(v, self._syms[str(v)])]
        if len(ca.symvar(sym)) != 1 or len(found) != 1:
            raise ModelError(f"delayed: tau must be one parameter of the model (or an integer multiple of it), "
                             f"got the expression {sym}")
        p = found[0]
        name = str(p)
        f = ca.Function("k", [p], [sym])
        k1, k0, k2 = (float(f(v)) for v in (1.0, 0.0, 2.5))
        if k0 != 0.0 or abs(k2 - 2.5 * k1) > 1e-12 * abs(k2) or abs(k1 - round(k1)) > 1e-12 or round(k1) < 1:
            raise ModelError(f"delayed: tau must be a positive integer multiple k * {name} of the delay "
                             f"parameter, got {sym}")
        if self._params[name].value < 0:
            raise ModelError(f"delayed: the delay {name!r} is negative ({self._params[name].value:g} s); "
                             f"a delay must be >= 0")
        if self._delays and self._delays[0].tau != name:
            raise ModelError(f"delayed: model {self.name!r} already delays by {self._delays[0].tau!r}; one delay "
                             f"parameter per model (write other delays as integer multiples of it)")
        return name, int(round(k1))

    def _delay_states(self) -> ca.SX:
        zs = [f.state for f in self._z] + list(self._z_pending.values())
        return ca.vertcat(*(self._q + self._v + zs)) if (self._q or zs) else ca.SX(0, 1)

    def _delay_refusal(self) -> str:
        return (f"model {self.name!r} has delayed terms (delay {self.delay_parameter!r}): its characteristic "
                f"function is the quasi-polynomial m.charquasi(), which workbench.delay analyses "
                f"(crossings, stability_intervals, delay_margin, rightmost_roots); m.charpoly_zero_delay() is "
                f"its polynomial at tau = 0. Delay-free forms (charpoly, A, numeric, poles, is_stable, "
                f"to_statespace) would drop the delay and are refused")

    def _delay_terms(self) -> list[tuple[ca.SX, ca.SX, ca.SX, ca.SX, int]]:
        """Per delayed term: (column c of the stacked [force; rhs] equations, aq, av, az, k), so
        that the term adds ``c (aq q + av v + az z)(t - k tau)`` to them."""
        asm = self._assembled(allow_delays=True)
        if asm["P"] is None:
            raise ModelError(f"model {self.name!r}: delayed terms are supported in second_order forces and "
                             f"first_order right-hand sides, not in a state_space form")
        nq = len(self._q)
        if self._mech is not None:
            force = self._mech[4]
        else:
            force = ca.SX(nq, 1)
        rhs = ca.vertcat(*[f.rhs for f in self._z]) if self._z else ca.SX(0, 1)
        eq = ca.vertcat(force, rhs)
        q = ca.vertcat(*self._q) if nq else ca.SX(0, 1)
        v = ca.vertcat(*self._v) if nq else ca.SX(0, 1)
        z = ca.vertcat(*[f.state for f in self._z]) if self._z else ca.SX(0, 1)
        u = ca.vertcat(*self._u) if self._u else ca.SX(0, 1)
        ph = ca.vertcat(*[d.placeholder for d in self._delays])
        J = ca.jacobian(eq, ph)
        if ca.depends_on(J, ca.vertcat(q, v, z, u, ph)):
            raise ModelError(f"model {self.name!r}: a delayed term does not enter the forces or right-hand "
                             f"sides linearly (it is multiplied by a state, an input or another delayed term)")
        out = []
        for j, d in enumerate(self._delays):
            aq = ca.jacobian(d.expr, q) if nq else ca.SX(1, 0)
            av = ca.jacobian(d.expr, v) if nq else ca.SX(1, 0)
            az = ca.jacobian(d.expr, z) if z.numel() else ca.SX(1, 0)
            out.append((J[:, j], aq, av, az, d.k))
        return out

    def _quasi_coefficients(self) -> list[list[ca.SX]]:
        """det of the polynomial matrix in (s, z), expanded: [P_0, ..., P_K] (highest power first)."""
        asm = self._assembled(allow_delays=True)
        terms = self._delay_terms()
        P = asm["P"]
        n = P[0].shape[0]
        nq = len(self._q)
        K = max(t[4] for t in terms)
        # entry: list over powers of z of ascending-s coefficient lists (None: zero)
        ent = [[[None] * (K + 1) for _ in range(n)] for _ in range(n)]
        for i in range(n):
            for j in range(n):
                poly = [P[d][i, j] for d in range(3)]
                if not all(c.is_zero() for c in poly):
                    ent[i][j][0] = poly
        for c, aq, av, az, k in terms:
            for i in range(n):
                if c[i].is_zero():
                    continue
                for j in range(n):
                    if j < nq:
                        add = [-c[i] * aq[0, j], -c[i] * av[0, j]]
                    else:
                        add = [-c[i] * az[0, j - nq]]
                    if all(a.is_zero() for a in add):
                        continue
                    cur = ent[i][j][k]
                    ent[i][j][k] = add if cur is None else _asc_add(cur, add)
        cells = [[None if all(p is None for p in e) else e for e in row] for row in ent]
        one = [[ca.SX(1)]] + [None] * K
        det = cofactor_det(cells, one, mul=lambda a, b: _bv_mul(a, b, K), add=_bv_add,
                           neg=lambda a: [None if p is None else [-x for x in p] for p in a],
                           is_zero=lambda a: all(p is None or all(x.is_zero() for x in p) for p in a))
        if det is None:
            raise ModelError(f"model {self.name!r}: the characteristic quasi-polynomial is identically zero")
        out = []
        for p in det:
            coeffs = list(reversed(p)) if p is not None else [ca.SX(0)]
            while len(coeffs) > 1 and coeffs[0].is_zero():
                coeffs = coeffs[1:]
            out.append(coeffs)
        while len(out) > 1 and len(out[-1]) == 1 and out[-1][0].is_zero():
            out.pop()
        return out

    def _delay_descriptor(self) -> tuple[ca.SX, list[ca.SX]]:
        """(E, [F_0, F_1, ..., F_K]) of ``E x' = F_0 x + sum_k F_k x(t - k tau)`` (SX), x = [q, v, z]."""
        asm = self._assembled(allow_delays=True)
        E, F0 = asm["E"], asm["F"]
        if not self._delays:
            return E, [F0]
        terms = self._delay_terms()
        nq = len(self._q)
        K = max(t[4] for t in terms)
        Fs = [F0] + [ca.SX(*F0.shape) for _ in range(K)]
        for c, aq, av, az, k in terms:
            row = ca.horzcat(aq, av, az)
            add = ca.vertcat(ca.SX(nq, F0.shape[1]), ca.mtimes(c, row))
            Fs[k] = Fs[k] + add
        return E, Fs

    # ------------------------------------------------------------------ derived forms
    @property
    def n_states(self) -> int:
        """The number of states (rows of the descriptor form)."""
        return self._assembled(allow_delays=True)["E"].shape[0]

    @property
    def state_names(self) -> list[str]:
        """The state names: coordinates, velocities ``d<q>``, first-order states (or as given)."""
        return list(self._assembled(allow_delays=True)["names"])

    @property
    def input_names(self) -> list[str]:
        """The input names, in declaration order."""
        return list(self._u_names)

    @property
    def output_names(self) -> list[str]:
        """The output names (declared outputs, or those of C)."""
        return list(self._assembled()["ynames"])

    @property
    def E(self) -> ca.SX:
        """Descriptor matrix of ``E x' = F x + G u`` (SX)."""
        return self._assembled()["E"]

    @property
    def F(self) -> ca.SX:
        """State matrix of the descriptor form ``E x' = F x + G u`` (SX)."""
        return self._assembled()["F"]

    @property
    def G(self) -> ca.SX:
        """Input matrix of the descriptor form (SX)."""
        return self._assembled()["G"]

    @property
    def A(self) -> ca.SX:
        """State matrix A = E^-1 F (SX in the parameters)."""
        return self._assembled()["A"]

    @property
    def B(self) -> ca.SX:
        """Input matrix B = E^-1 G of ``x' = A x + B u`` (SX)."""
        return self._assembled()["B"]

    @property
    def C(self) -> ca.SX:
        """Output matrix of ``y = C x + D u`` (SX)."""
        return self._assembled()["C"]

    @property
    def D(self) -> ca.SX:
        """Feedthrough matrix of ``y = C x + D u`` (SX)."""
        return self._assembled()["D"]

    def charpoly(self) -> ca.SX:
        """Characteristic polynomial det(s E - F), SX coefficients highest power first.

        For a model of blocks this is det(M s^2 + C s + K) extended by the first-order rows: its
        leading coefficient is det(M) * prod(lhs), its coefficients are polynomials in the
        parameters whenever the matrices are (no division by a mass). A model given by
        ``state_space`` gets the monic det(s I - A).

        Returns
        -------
        casadi.SX
            The ``n_states + 1`` coefficients as a column.

        Raises
        ------
        ModelError
            For a model with delayed terms (:meth:`delayed`), which has no characteristic
            polynomial: the message points to :meth:`charquasi` (the quasi-polynomial) and to
            :meth:`charpoly_zero_delay` (its value at tau = 0), so that no analysis drops the
            delay silently; so do the other delay-free forms (``A``, ``numeric``, ``poles``, ...).
        """
        cache = self._cache
        if "charpoly" not in cache:
            asm = self._assembled()
            if asm["P"] is None:
                cache["charpoly"] = _charpoly(asm["A"])
            else:
                cache["charpoly"] = polymatrix_det(asm["P"])
        return cache["charpoly"]

    def numeric(self, **overrides: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Numeric (A, B, C, D) at the nominal parameter values with ``overrides``.

        Parameters
        ----------
        **overrides : float
            New parameter values by name [SI units].

        Returns
        -------
        tuple of ndarray
            ``(A, B, C, D)``, A in [1/s].

        Raises
        ------
        ModelError
            If the mass matrix is singular at these values or a matrix has NaN or infinite entries.
        ParameterError
            If an override names no parameter or a value is not allowed.
        """
        vals = self.values(**overrides)
        self._check_mass(vals)
        f = self._cache.get("abcd")
        if f is None:
            asm = self._assembled()
            f = ca.Function("abcd", [self.p], [asm["A"], asm["B"], asm["C"], asm["D"]])
            self._cache["abcd"] = f
        out = f(list(vals.values()))
        res = tuple(np.array(o, dtype=float).reshape(o.shape) for o in out)
        self._check_finite_at(dict(zip("ABCD", res)), overrides)
        return res

    def descriptor(self, **overrides: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Numeric (E, F, G) of ``E x' = F x + G u``.

        Unlike :meth:`numeric` this never inverts E, so it also serves a singular limit (a fully
        compensated mass).

        Parameters
        ----------
        **overrides : float
            New parameter values by name [SI units].

        Returns
        -------
        tuple of ndarray
            ``(E, F, G)``.

        Raises
        ------
        ModelError
            If a matrix has NaN or infinite entries at these values.
        """
        vals = self.values(**overrides)
        f = self._cache.get("efg")
        if f is None:
            asm = self._assembled()
            f = ca.Function("efg", [self.p], [asm["E"], asm["F"], asm["G"]])
            self._cache["efg"] = f
        res = tuple(np.array(o, dtype=float).reshape(o.shape) for o in f(list(vals.values())))
        self._check_finite_at(dict(zip("EFG", res)), overrides)
        return res

    def charpoly_at(self, **values: float) -> np.ndarray:
        """Numeric coefficients of det(s E - F), highest power first.

        Parameters
        ----------
        **values : float
            Parameter values overriding the nominal ones (unknown names and bad values raise).

        Returns
        -------
        ndarray
            Always ``n_states + 1`` entries; leading zeros mean that E is singular at these values
            (fewer finite poles).

        Raises
        ------
        ModelError
            If a coefficient is NaN or infinite.
        """
        vals = self.values(**values)
        f = self._cache.get("charpoly_fn")
        if f is None:
            f = ca.Function("charpoly", [self.p], [self.charpoly()])
            self._cache["charpoly_fn"] = f
        c = np.array(f(list(vals.values())), dtype=float).ravel()
        if not np.all(np.isfinite(c)):
            raise ModelError(f"characteristic polynomial of {self.name!r} has NaN or infinite coefficients "
                             f"at {_fmt_overrides(values)}")
        return c

    def poles(self, **overrides: float) -> np.ndarray:
        """Poles [1/s] at the nominal values with ``overrides``.

        The eigenvalues of A, or, when E is singular (a vanishing mass or coil coefficient), the
        finite generalized eigenvalues of the pencil (F, E).

        Parameters
        ----------
        **overrides : float
            New parameter values by name [SI units].

        Returns
        -------
        ndarray of complex
            Sorted by real part, then imaginary part.
        """
        E, F, _ = self.descriptor(**overrides)
        n = E.shape[0]
        if n == 0:
            return np.zeros(0, complex)
        if _full_rank(E):
            A = self.numeric(**overrides)[0]
            p = np.linalg.eigvals(A)
        else:
            import scipy.linalg

            w = scipy.linalg.eigvals(F, E)
            p = w[np.isfinite(w)]
        p = np.asarray(p, complex)
        return p[np.lexsort((p.imag, p.real))]

    def is_stable(self, **overrides: float) -> bool:
        """True iff every pole has Re < 0, at the nominal values with ``overrides``.

        The verdict is the exact root count (integer Sturm sequences,
        :func:`workbench.symbolic.sturm.exact_counts`, the count every Routh table reports) of the
        numeric characteristic polynomial :meth:`charpoly_at`, with leading zeros (a singular E)
        removed, cross-checked with :meth:`poles`. The count is exact for the coefficients as
        computed in floating point from the parameter values; within rounding distance of a
        boundary that may differ from the exact model: :func:`workbench.robust.robust_stability`
        treats the parameter values as exact and bounds the rounding, so it gives the certificate.

        Parameters
        ----------
        **overrides : float
            New parameter values by name [SI units].

        Returns
        -------
        bool
            The verdict.

        Raises
        ------
        ModelError
            If the coefficients are NaN or infinite, the polynomial is identically zero (a singular
            pencil), or the poles are clearly off the imaginary axis (|Re p| > 1e-6 |p|) and the
            two routes disagree: no verdict is given then.
        """
        c = self.charpoly_at(**overrides)
        nz = np.flatnonzero(c)
        if nz.size == 0:
            raise ModelError(f"model {self.name!r}: det(s E - F) is identically zero at "
                             f"{_fmt_overrides(overrides)} (a singular pencil); no stability verdict")
        c = c[nz[0]:]
        if c.size == 1:
            verdict = True            # no finite poles
        else:
            rhp, jw = exact_counts(c)
            verdict = rhp == 0 and jw == 0
        p = self.poles(**overrides)
        if p.size != c.size - 1:
            raise ModelError(f"model {self.name!r}: {p.size} finite poles but the characteristic "
                             f"polynomial has degree {c.size - 1}; no stability verdict")
        if p.size:
            scale = np.abs(p)
            clear = np.abs(p.real) > 1e-6 * np.maximum(scale, 1e-300)
            if np.all(clear) and bool(np.all(p.real < 0)) != verdict:
                raise ModelError(f"model {self.name!r}: the Routh count ({'stable' if verdict else 'unstable'}) "
                                 f"and the eigenvalues (max Re {p.real.max():.6g}) disagree")
        return verdict

    def spectral_abscissa(self, **overrides: float) -> float:
        """max Re of the eigenvalues of A [1/s] at the nominal values with ``overrides``.

        Parameters
        ----------
        **overrides : float
            New parameter values by name [SI units].

        Returns
        -------
        float
            The spectral abscissa [1/s] (negative: asymptotically stable).

        Raises
        ------
        ModelError
            If the state matrix has NaN or infinite entries.
        """
        A = self.numeric(**overrides)[0]
        if not np.all(np.isfinite(A)):
            raise ModelError(f"model {self.name!r}: the state matrix has NaN or infinite entries")
        return spectral_abscissa(A)

    def to_statespace(self, **overrides: float):
        """A ``control.StateSpace`` at the nominal values with ``overrides``.

        It carries the model's name and its state, input and output names. A model with no
        declared input gets one placeholder input ``"none"`` with zero B and D columns
        (python-control cannot index a system with zero inputs): its poles, names and outputs are
        the model's.

        Parameters
        ----------
        **overrides : float
            New parameter values by name [SI units].

        Returns
        -------
        control.StateSpace
            The realisation ``(A, B, C, D)`` of :meth:`numeric`.
        """
        import control

        A, B, C, D = self.numeric(**overrides)
        asm = self._assembled()
        inputs = list(self._u_names)
        if B.shape[1] == 0:
            B, D, inputs = np.zeros((A.shape[0], 1)), np.zeros((C.shape[0], 1)), ["none"]
        return control.ss(A, B, C, D, name=self.name, states=list(asm["names"]),
                          inputs=inputs, outputs=list(asm["ynames"]))

    @classmethod
    def from_control(cls, sys, name: str | None = None, description: str = "", *,
                     params: Mapping[str, tuple | list] | None = None,
                     units: Mapping[str, str] | None = None) -> "Model":
        """A Model holding the python-control system ``sys``, with its state, input and output names.

        Continuous time only. ``params`` names entries of the state-space matrices as parameters,
        so that maps, Hurwitz minors and robust boxes can vary them::

            Model.from_control(G, params={"k": [("A", 1, 0), ("A", 3, 0)], "g": ("B", 1, 0)})

        Parameters
        ----------
        sys : control.StateSpace or control.TransferFunction
            The system (a TransferFunction is realised with ``control.ss`` first, so its entries
            are those of that realisation).
        name : str, optional
            The model's name (default: the system's name, or "system").
        description : str, optional
            One line on what the model is.
        params : mapping, optional
            Parameter name -> one ``(matrix, row, column)`` entry (matrix ``"A"``, ``"B"``,
            ``"C"`` or ``"D"``) or a list of them. The parameter's nominal value is the first
            entry's value; the other entries listed move in proportion (entry = parameter * entry
            / first entry), as ``-k/m`` and ``+k/m`` do.
        units : mapping of str to str, optional
            A parameter's unit.

        Returns
        -------
        Model
            The model, given by :meth:`state_space`.

        Raises
        ------
        ArgumentTypeError
            If ``sys`` is not a python-control system.
        ModelError
            If ``sys`` is discrete-time.
        ValueError
            If an entry of ``params`` is malformed, outside its matrix, taken twice or first with
            the value 0, or ``units`` names no parameter.
        """
        ss = _control_system(sys)
        if ss is None:
            raise ArgumentTypeError(f"from_control: sys must be a control.StateSpace or TransferFunction, "
                                    f"got {type(sys).__name__}")
        if ss.dt not in (0, None):
            raise ModelError(f"from_control: sys is a discrete-time system (dt = {ss.dt}); a Model is continuous")
        m = cls(name if name is not None else (ss.name or "system"), description)
        if not params:
            if units:
                raise ValueError(f"units: {sorted(units)[0]!r} is not in params (none given)")
            m.state_space(ss)
            return m
        mats = {k: np.array(getattr(ss, k), dtype=float) for k in "ABCD"}
        sx = {k: ca.SX(ca.DM(v)) for k, v in mats.items()}
        units = dict(units or {})
        unknown = set(units) - set(params)
        if unknown:
            raise ValueError(f"units: {sorted(unknown)[0]!r} is not one of params ({', '.join(params)})")
        taken: dict[tuple, str] = {}
        for pname, spec in params.items():
            entries = [spec] if isinstance(spec, tuple) else list(spec)
            if not entries:
                raise ValueError(f"params[{pname!r}]: give at least one (matrix, row, column) entry")
            refs = []
            for e in entries:
                if not (isinstance(e, tuple) and len(e) == 3 and e[0] in mats):
                    raise ValueError(f"params[{pname!r}]: an entry must be (matrix, row, column) with matrix "
                                     f"'A', 'B', 'C' or 'D', got {e!r}")
                k, i, j = e
                M = mats[k]
                if not (isinstance(i, (int, np.integer)) and isinstance(j, (int, np.integer))
                        and 0 <= i < M.shape[0] and 0 <= j < M.shape[1]):
                    raise ValueError(f"params[{pname!r}]: entry {e!r} is outside {k} ({M.shape[0]}x{M.shape[1]})")
                if (k, int(i), int(j)) in taken:
                    raise ValueError(f"params[{pname!r}]: entry {e!r} is already parameter "
                                     f"{taken[(k, int(i), int(j))]!r}")
                taken[(k, int(i), int(j))] = pname
                refs.append((k, int(i), int(j), float(M[i, j])))
            ref = refs[0][3]
            if ref == 0.0:
                raise ValueError(f"params[{pname!r}]: the first entry {entries[0]!r} is 0, so it cannot give the "
                                 f"nominal value or the proportions of the others; list a nonzero entry first")
            sym = m.param(pname, ref, units.get(pname, ""), f"{entries[0][0]}[{entries[0][1]}, "
                          f"{entries[0][2]}] of the python-control system")
            for k, i, j, v in refs:
                sx[k][i, j] = sym * (v / ref)
        for nm in ss.input_labels:
            m.input(nm)
        m.state_space(sx["A"], sx["B"], sx["C"], sx["D"], states=list(ss.state_labels),
                      outputs=list(ss.output_labels))
        return m

    def function(self, exprs: Mapping[str, ca.SX] | ca.SX, free: Sequence[str], **fixed: float) -> ca.Function:
        """A ``casadi.Function`` of the ``free`` parameters (one input each, in order).

        Every other parameter is replaced by its nominal value or ``fixed`` override
        (constant-folded).

        Parameters
        ----------
        exprs : mapping of str to casadi.SX, or casadi.SX
            The outputs by name (a single expression is named "out").
        free : sequence of str
            The parameters that stay inputs.
        **fixed : float
            Values of the other parameters overriding the nominal ones.

        Returns
        -------
        casadi.Function
            Inputs named after ``free``, outputs after ``exprs``.

        Raises
        ------
        ParameterError
            If a name is unknown, repeated, or both free and fixed.
        """
        free = list(free)
        for name in free:
            self.symbol(name)
        if len(set(free)) != len(free):
            raise ParameterError(f"free parameters repeated: {free}")
        clash = set(free) & set(fixed)
        if clash:
            raise ParameterError(f"parameter {sorted(clash)[0]!r} is both free and fixed")
        vals = self.values(**fixed)
        if not isinstance(exprs, Mapping):
            exprs = {"out": exprs}
        others = [n for n in self._syms if n not in free]
        subs_from = ca.vertcat(*[self._syms[n] for n in others]) if others else ca.SX(0, 1)
        subs_to = ca.DM([vals[n] for n in others]) if others else ca.DM(0, 1)
        outs = [ca.substitute(ca.SX(e), subs_from, ca.SX(subs_to)) for e in exprs.values()]
        ins = [self._syms[n] for n in free]
        return ca.Function(f"{_function_name(self.name)}_fn", ins, outs, free, list(exprs.keys()))

    def latex(self, expr, digits: int = 6) -> str:
        """LaTeX of an SX expression in the parameters (expanded when it is a polynomial).

        Parameters
        ----------
        expr : casadi.SX
            The expression.
        digits : int, optional
            Significant digits of the coefficients.

        Returns
        -------
        str
            The formula, parameters in their typeset names.
        """
        from .symbolic.latex import latex_name, sx_latex

        names = [p.latex or latex_name(p.name) for p in self._params.values()]
        return sx_latex(expr, list(self._syms.values()), names, digits)

    def pretty(self, expr, digits: int = 6) -> "str | list[str]":
        """A formula in the parameters as readable unicode, for a Python session.

        Parameters
        ----------
        expr : casadi.SX or sequence of casadi.SX
            A scalar expression, or a vector (e.g. :meth:`charpoly`) or list of them (e.g.
            :func:`~workbench.stability.hurwitz_minors`).
        digits : int, optional
            Significant digits of the coefficients.

        Returns
        -------
        str or list of str
            ``"m₁·m₂·L"`` for a scalar (expanded when it is a polynomial in the parameters;
            Greek names as letters, powers as superscripts, ``·`` for products); a list of
            such strings for a vector or a list. :meth:`latex` gives the LaTeX.
        """
        from .symbolic.latex import pretty_from_latex, pretty_name, sx_pretty

        syms = list(self._syms.values())
        names = [(p.latex and pretty_from_latex(p.latex)) or pretty_name(n) for n, p in self._params.items()]
        if isinstance(expr, ca.SX) and expr.numel() == 1:
            return sx_pretty(expr, syms, names, digits)
        items = [expr[k] for k in range(expr.numel())] if isinstance(expr, ca.SX) else list(expr)
        return [sx_pretty(ca.SX(e), syms, names, digits) for e in items]

    @property
    def state_latex(self) -> list[str]:
        """Typeset names of the states, in the order of :attr:`state_names`: the coordinates,
        their velocities (a dot over the letter: ``\\dot{\\xi}``), the first-order states;
        the ``latex=`` given at declaration, else :func:`~workbench.symbolic.latex.latex_name`."""
        from .symbolic.latex import dot_latex

        names, nq = self.state_names, len(self._coord_names)
        out = [self._name_latex(n) for n in names]
        if self._direct is None:
            out[nq:2 * nq] = [dot_latex(self._name_latex(n)) for n in self._coord_names]
        return out

    @property
    def input_latex(self) -> list[str]:
        """Typeset names of the inputs, in the order of :attr:`input_names`."""
        return [self._name_latex(n) for n in self._u_names]

    def param_rows(self) -> list[list[str]]:
        """Rows for a report's parameter table.

        Returns
        -------
        list of list of str
            One row per parameter: name, value, unit, source, description.
        """
        return [[p.name, f"{p.value:.6g}", p.unit, p.source, p.description] for p in self._params.values()]

    def __repr__(self) -> str:
        return f"Model({self.name!r}, params={list(self._params)})"

    # ------------------------------------------------------------------ internals
    def _check_finite_at(self, mats: Mapping[str, np.ndarray], overrides: Mapping[str, float]) -> None:
        for label, X in mats.items():
            if not np.all(np.isfinite(X)):
                raise ModelError(f"model {self.name!r}: matrix {label} has NaN or infinite entries at "
                                 f"{_fmt_overrides(overrides)} (a parameter outside the model's domain, "
                                 f"e.g. the square root of a negative number)")

    def _invalidate(self) -> None:
        self._cache.clear()

    def _name_latex(self, name: str) -> str:
        from .symbolic.latex import latex_name

        return self._latex.get(name) or latex_name(name)

    def _set_latex(self, what: str, names: list[str], latex) -> None:
        if latex is None:
            return
        given = latex.split() if isinstance(latex, str) and what == "coordinates" else latex
        if isinstance(given, str) or not all(isinstance(t, str) for t in given):
            raise ArgumentTypeError(f"{what}: latex must be a string or a list of strings, got {latex!r}")
        given = list(given)
        if len(given) != len(names):
            raise ModelError(f"{what}: latex gives {len(given)} names for {len(names)} ({', '.join(names)})")
        self._latex.update({n: t for n, t in zip(names, given) if t})

    def _need_coords(self, what: str) -> None:
        if not self._q:
            raise ModelError(f"{what}: declare generalized coordinates first (m.coordinates)")

    def _check_mass(self, vals: Mapping[str, float], singular_limit: bool = False) -> None:
        """Fail early on a singular, non-finite or non-positive mass matrix, or a vanishing
        first-order coefficient (an inductance of zero), at ``vals``; with ``singular_limit``
        a vanishing mass (zero diagonal entry, and the singular M it makes) is accepted."""
        if self._z:
            lhs = self._cache.get("lhs_fn")
            if lhs is None:
                lhs = self._cache["lhs_fn"] = ca.Function("lhs", [self.p], [ca.vertcat(*[z.lhs for z in self._z])])
            lv = np.array(lhs(list(vals.values())), dtype=float).ravel()
            for z, v in zip(self._z, lv):
                if not np.isfinite(v) or v == 0:
                    raise ModelError(f"first-order state {str(z.state)!r}: the coefficient of its derivative "
                                     f"is {v:g}; it must be finite and nonzero")
        if self._mech is None:
            return
        M = self._mech[0]
        # keyed on M itself: second_order checks its new M before it clears the cache
        held = self._cache.get("mass_fn")
        if held is None or held[0] is not M:
            held = self._cache["mass_fn"] = (M, ca.Function("M", [self.p], [M]))
        f = held[1]
        Mn = np.array(f(list(vals.values())), dtype=float).reshape(M.shape)
        if not np.all(np.isfinite(Mn)):
            raise ModelError("mass matrix M has NaN or infinite entries at the given parameters")
        d = np.diag(Mn)
        if singular_limit and np.all(d >= 0) and np.any(d == 0):
            return
        if np.any(d <= 0):
            i = int(np.argmin(d))
            raise ModelError(f"mass matrix M has a non-positive diagonal entry M[{i},{i}] = {d[i]:g} "
                             f"(coordinate {self._coord_names[i]!r}): a mass must be positive")
        # rank and definiteness of the equilibrated S M S, S = diag(M)^-1/2 (unit diagonal): a
        # tolerance relative to the largest entry of M itself would call diag(1e16, 1) singular
        sc = 1.0 / np.sqrt(d)
        with np.errstate(over="ignore", invalid="ignore"):
            Ms = Mn * sc[:, None] * sc[None, :]
        if not np.all(np.isfinite(Ms)) or np.linalg.matrix_rank(Ms) < Mn.shape[0]:
            raise ModelError("mass matrix M is singular at the given parameters")
        # a symmetric mass matrix is a kinetic energy: it must be positive definite (a closed
        # loop with acceleration feedback may leave M non-symmetric; then only the above holds)
        if np.allclose(Mn, Mn.T, rtol=1e-12, atol=0.0):
            lam = np.linalg.eigvalsh(0.5 * (Ms + Ms.T))
            if lam[0] <= 0:
                raise ModelError(f"mass matrix M is not positive definite (smallest eigenvalue of "
                                 f"diag(M)^-1/2 M diag(M)^-1/2: {lam[0]:g})")

    def _assembled(self, allow_delays: bool = False) -> dict:
        if self._delays and not allow_delays:
            raise ModelError(self._delay_refusal())
        if "asm" not in self._cache:
            self._cache["asm"] = self._assemble()
        return self._cache["asm"]

    def _assemble(self) -> dict:
        if self._z_pending:
            raise ModelError(f"states {sorted(self._z_pending)} have no equation (use m.first_order)")
        u = ca.vertcat(*self._u) if self._u else ca.SX(0, 1)
        if self._direct is not None:
            A, B, C, D, names, ynames_given = self._direct
            if B.shape[1] and not self._u:
                u = ca.SX(B.shape[1], 1)
            if self._outputs:
                raise ModelError("a state-space model takes its outputs from C; m.output is for "
                                 "models built from blocks")
            if ynames_given:
                ynames = list(ynames_given)
            else:
                ynames = list(names) if C.shape[0] == A.shape[0] else [f"y{i + 1}" for i in range(C.shape[0])]
            return dict(E=ca.SX.eye(A.shape[0]), F=A, G=B, A=A, B=B, C=C, D=D, P=None,
                        names=names, ynames=ynames)
        if self._mech is None and not self._z:
            raise ModelError(f"model {self.name!r} has no equations: use second_order, "
                             "first_order or state_space")
        nq = len(self._q)
        q = ca.vertcat(*self._q) if nq else ca.SX(0, 1)
        v = ca.vertcat(*self._v) if nq else ca.SX(0, 1)
        acc = ca.vertcat(*self._a) if nq else ca.SX(0, 1)
        z = ca.vertcat(*[f.state for f in self._z]) if self._z else ca.SX(0, 1)
        nz = z.shape[0]
        if self._mech is not None:
            M, Cm, K, Bm, force = self._mech
        else:
            M = Cm = K = ca.SX(nq, nq)
            Bm, force = ca.SX(nq, len(self._u)), ca.SX(nq, 1)
        lhs = ca.vertcat(*[f.lhs for f in self._z]) if self._z else ca.SX(0, 1)
        rhs = ca.vertcat(*[f.rhs for f in self._z]) if self._z else ca.SX(0, 1)
        x = ca.vertcat(q, v, z)
        states = ca.vertcat(x, u)
        for label, expr in (("force", force), ("first-order right-hand side", rhs)):
            if expr.numel() and ca.depends_on(ca.jacobian(expr, states), states):
                raise ModelError(f"{label} is not linear in the states and inputs")
        # descriptor form E x' = F x + G u with x = [q, v, z]
        Fq, Fv, Fz, Fu = (ca.jacobian(force, w) for w in (q, v, z, u))
        Rq, Rv, Rz, Ru = (ca.jacobian(rhs, w) for w in (q, v, z, u))
        E = ca.diagcat(ca.SX.eye(nq), M, ca.diag(lhs) if nz else ca.SX(0, 0))
        F = ca.vertcat(
            ca.horzcat(ca.SX(nq, nq), ca.SX.eye(nq), ca.SX(nq, nz)),
            ca.horzcat(Fq - K, Fv - Cm, Fz),
            ca.horzcat(Rq, Rv, Rz),
        )
        G = ca.vertcat(ca.SX(nq, u.shape[0]), Bm + Fu, Ru)
        A = _solve_block_diag(E, F, nq, M, lhs)
        B = _solve_block_diag(E, G, nq, M, lhs)
        # matrix polynomial whose determinant is det(s E - F): [q | z] columns
        P0 = ca.vertcat(ca.horzcat(K - Fq, -Fz), ca.horzcat(-Rq, -Rz))
        P1 = ca.vertcat(ca.horzcat(Cm - Fv, ca.SX(nq, nz)), ca.horzcat(-Rv, ca.diag(lhs) if nz else ca.SX(0, 0)))
        P2 = ca.diagcat(M, ca.SX(nz, nz))
        names = list(self._coord_names) + [f"d{n}" for n in self._coord_names] + [str(f.state) for f in self._z]
        # outputs: substitute accelerations by the velocity rows of x' = A x + B u
        if self._outputs:
            Y = ca.vertcat(*[e for _, e in self._outputs])
            if ca.depends_on(ca.jacobian(Y, ca.vertcat(states, acc)), ca.vertcat(states, acc)):
                raise ModelError("outputs must be linear in the states, accelerations and inputs")
            xdot = ca.mtimes(A, x) + ca.mtimes(B, u)
            Y = ca.substitute(Y, acc, xdot[nq:2 * nq]) if nq else Y
            Cy, Dy = ca.jacobian(Y, x), ca.jacobian(Y, u)
            ynames = [n for n, _ in self._outputs]
        else:
            Cy, Dy, ynames = ca.SX.eye(x.shape[0]), ca.SX(x.shape[0], u.shape[0]), names
        return dict(E=E, F=F, G=G, A=A, B=B, C=Cy, D=Dy, P=[P0, P1, P2], names=names, ynames=ynames)


def _as_sx(x, what: str = "matrix") -> ca.SX:
    """``x`` (numbers, nested lists, numpy, DM or SX) as SX; NaN, infinite, complex, boolean and
    non-numeric entries raise an error naming ``what``."""
    if isinstance(x, ca.SX):
        if x.numel() and x.is_constant():
            _check_entries(what, np.array(ca.DM(x), dtype=float))
        return x
    if isinstance(x, ca.DM):
        _check_entries(what, np.array(x, dtype=float))
        return ca.SX(x)
    if isinstance(x, (list, tuple)):
        rows = [r if isinstance(r, (list, tuple)) else [r] for r in x]
        return ca.vertcat(*[ca.horzcat(*[_as_sx(e, what) for e in r]) for r in rows])
    if isinstance(x, np.ndarray):
        if x.dtype.kind == "O":
            return _as_sx(x.tolist(), what)
        if x.dtype.kind not in "fiu":
            if x.dtype.kind == "c":
                raise ArgumentTypeError(f"{what} has complex entries; a real matrix is required")
            raise ArgumentTypeError(f"{what} must be numeric, got an array of {x.dtype}")
        x = x.astype(float)
        if x.ndim > 2:
            raise ModelError(f"{what} must be a matrix, got an array of shape {x.shape}")
        _check_entries(what, x)
        return ca.SX(ca.DM(x))
    if isinstance(x, (bool, np.bool_)):
        raise ArgumentTypeError(f"{what} entry must be a number or an SX expression, got the bool {x!r}")
    if isinstance(x, (int, float, np.floating, np.integer)):
        _check_entries(what, np.array([float(x)]))
        return ca.SX(float(x))
    if isinstance(x, (complex, np.complexfloating)):
        raise ArgumentTypeError(f"{what} has the complex entry {x!r}; a real matrix is required")
    raise ArgumentTypeError(f"{what}: cannot use {type(x).__name__} {x!r} as a matrix entry "
                            f"(numbers, numpy arrays or CasADi SX in the parameters)")


def _check_name(what: str, name) -> None:
    if not isinstance(name, str):
        raise ArgumentTypeError(f"{what} must be a string, got {type(name).__name__} {name!r}")
    if not name.strip():
        raise ModelError(f"{what} must not be empty")


def _check_entries(what: str, a: np.ndarray) -> None:
    if not np.all(np.isfinite(a)):
        bad = "NaN" if np.any(np.isnan(a)) else "infinite"
        raise ModelError(f"{what} has {bad} entries")


def _names(what: str, names, n: int) -> list[str]:
    names = names.split() if isinstance(names, str) else list(names)
    if len(names) != n or not all(isinstance(v, str) and v for v in names):
        raise ModelError(f"{what}: give {n} non-empty names, got {names!r}")
    if len(set(names)) != n:
        raise ModelError(f"{what}: names must be distinct, got {names!r}")
    return names


def _fmt_overrides(ov: Mapping[str, float]) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in ov.items()) or "the nominal values"


def _function_name(name: str) -> str:
    """``name`` as a valid casadi.Function name (python-control calls systems "sys[0]")."""
    ident = re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_")
    return ident if ident[:1].isalpha() else f"m_{ident}".rstrip("_")


def _control_system(x):
    """``x`` as a ``control.StateSpace`` if it is a python-control system, else None."""
    mod = type(x).__module__ or ""
    if not mod.startswith("control"):
        return None
    import control

    if isinstance(x, control.StateSpace):
        return x
    if isinstance(x, control.TransferFunction):
        return control.ss(x)
    raise ArgumentTypeError(f"cannot use a {type(x).__name__} as a model; give a control.StateSpace "
                            f"or control.TransferFunction")


def _solve_block_diag(E: ca.SX, X: ca.SX, nq: int, M: ca.SX, lhs: ca.SX) -> ca.SX:
    """E^-1 X for E = diag(I, M, diag(lhs)) without inverting the identity block."""
    top = X[:nq, :]
    mid = X[nq:2 * nq, :]
    bot = X[2 * nq:, :]
    if nq:
        if all(M[i, j].is_zero() for i in range(nq) for j in range(nq) if i != j):
            mid = ca.mtimes(ca.diag(1 / ca.diag(M)), mid)
        else:
            mid = ca.solve(M, mid)
    if bot.shape[0]:
        bot = ca.mtimes(ca.diag(1 / lhs), bot)
    return ca.vertcat(top, mid, bot)


def _asc_add(a: list, b: list) -> list:
    """Sum of two coefficient lists aligned at their first (lowest-power) entry."""
    if len(a) < len(b):
        a, b = b, a
    out = list(a)
    for i, x in enumerate(b):
        out[i] = out[i] + x
    return out


def _bv_add(a: list, b: list) -> list:
    """Sum of two polynomials in (s, z) held as lists over powers of z (ascending) of
    ascending-s coefficient lists (None for zero)."""
    if len(a) < len(b):
        a, b = b, a
    out = list(a)
    for i, y in enumerate(b):
        if y is not None:
            out[i] = y if out[i] is None else _asc_add(out[i], y)
    return out


def _bv_mul(a: list, b: list, K: int) -> list:
    """Product of two polynomials in (s, z) (the representation of :func:`_bv_add`); ``K`` is
    the highest delay multiple of one entry (the product's z-degree grows past it)."""
    out: list = [None] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        if x is None:
            continue
        for j, y in enumerate(b):
            if y is None:
                continue
            t = polymul(x, y)
            out[i + j] = t if out[i + j] is None else _asc_add(out[i + j], t)
    return out


def _full_rank(E: np.ndarray) -> bool:
    """True if the square ``E`` is nonsingular, judged on its row- and column-equilibrated form:
    a tolerance relative to the largest entry of ``E`` itself would call diag(1e16, 1) singular.
    A zero row or column is singular whatever the scale."""
    E = np.asarray(E, float)
    r = np.max(np.abs(E), axis=1)
    if E.size == 0:
        return True
    if np.any(r == 0) or not np.all(np.isfinite(r)):
        return False
    Es = E / r[:, None]
    c = np.max(np.abs(Es), axis=0)
    if np.any(c == 0):
        return False
    return bool(np.linalg.matrix_rank(Es / c[None, :]) == E.shape[0])
