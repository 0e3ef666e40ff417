"""A multibody system with its generalized forces and inputs: the controlled plant
``A(q) q'' + B(q, q') q' = Q(q, q', u)`` (seed 002, eq. 9) as CasADi functions.

``x = [q | q']``; ``x' = [q' | A^-1 (Q - B q')]``, the solve done by a numeric linear
solver inside an MX function (no symbolic inverse of the 42x42 mass matrix).
"""
from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np

from ..params import ParameterError
from .energy import total_energy
from .system import MultibodySystem

__all__ = ["Plant"]


class Plant:
    """A :class:`MultibodySystem` with generalized force ``Q`` and inputs ``u``.

    Parameters
    ----------
    system : MultibodySystem
        The multibody system.
    force : casadi.SX
        Generalized force (n x 1 SX in ``system.q``, ``system.qd`` and ``inputs``).
    inputs : casadi.SX, optional
        Input symbols (SX column, may be empty).
    input_names : sequence of str, optional
        Their labels (default u1..um).
    energy : casadi.SX, optional
        Energy whose conservation :meth:`energy_function` exposes (default: kinetic + elastic
        + gravity from :mod:`~workbench.multibody.energy`).
    linsol : str, optional
        CasADi linear solver for ``A q'' = rhs`` ("qr", "ldl", ...).

    Raises
    ------
    ParameterError
        A force of the wrong shape or a wrong number of input names.
    """

    def __init__(self, system: MultibodySystem, force: ca.SX, inputs: ca.SX | None = None,
                 input_names: Sequence[str] | None = None, energy: ca.SX | None = None,
                 linsol: str = "qr") -> None:
        self.system = system
        if force.shape != (system.n, 1):
            raise ParameterError(f"force must be a {system.n}-vector, got shape {force.shape}")
        self.force = force
        self.u = inputs if inputs is not None else ca.SX(0, 1)
        names = list(input_names) if input_names is not None else [f"u{i + 1}" for i in range(self.u.numel())]
        if len(names) != self.u.numel():
            raise ParameterError(f"input_names: {len(names)} names for {self.u.numel()} inputs")
        self.input_names = names
        self.linsol = linsol
        self._energy = energy
        self._cache: dict = {}

    @property
    def n(self) -> int:
        """The number of generalized coordinates."""
        return self.system.n

    @property
    def n_inputs(self) -> int:
        """The number of inputs."""
        return self.u.numel()

    @property
    def state_names(self) -> list[str]:
        """The state names: the coordinates, then their velocities ``d<q>``."""
        names = self.system.coordinate_names
        return names + [f"d{n}" for n in names]

    # ------------------------------------------------------------------ functions
    def mass_function(self) -> ca.Function:
        """The configuration (mass) matrix ``A(q)`` as a function.

        Returns
        -------
        casadi.Function
            ``q -> A`` (kg, kg m and kg m^2 blocks).
        """
        return self._get("A", lambda: ca.Function("A", [self.system.q], [self.system.A], ["q"], ["A"]))

    def bias_function(self) -> ca.Function:
        """The velocity term ``B(q, q')`` of eq. (9) as a function.

        Returns
        -------
        casadi.Function
            ``(q, qd) -> B``.
        """
        s = self.system
        return self._get("B", lambda: ca.Function("B", [s.q, s.qd], [s.B], ["q", "qd"], ["B"]))

    def force_function(self) -> ca.Function:
        """The generalized force and the right-hand side of ``A q'' = b`` as a function.

        Returns
        -------
        casadi.Function
            ``(q, qd, u) -> (Q, b)`` with ``b = Q - B q'``.
        """
        s = self.system
        b = self.force - ca.mtimes(s.B, s.qd)
        return self._get("Q", lambda: ca.Function("Q", [s.q, s.qd, self.u], [self.force, b],
                                                  ["q", "qd", "u"], ["Q", "b"]))

    def rhs_function(self, form: str = "matrix") -> ca.Function:
        """The state derivative ``x' = f(x, u)`` with ``x = [q | q']`` as a function.

        Parameters
        ----------
        form : {"matrix", "vector"}, optional
            How ``A(q) q'' = Q - B(q, q') q'`` (eq. 9) is evaluated. ``"matrix"``: with ``A``
            and ``B`` formed as matrices (:meth:`mass_function`, :meth:`force_function`; the
            functions :meth:`functions` generates as C). ``"vector"``: the same equation with
            the velocity term as products of vectors,
            ``B q' = S (Theta_C (S'^T q') + Phi_C Theta_C V0)``, ``S'^T q' = L_C^T (M_C' q') +
            L_C'^T (M_C q')``, and ``A = S Theta_C S^T`` from its upper triangle (exactly
            symmetric, solved by sparse LDL^T instead of ``linsol``), in one expression with
            common subexpressions shared: equal to the matrix form to rounding (1e-13
            relative on the RT-70 model) at a quarter to a half of its cost on CasADi's
            virtual machine (``benchmarks/rt70_rhs.py``).

        Returns
        -------
        casadi.Function
            ``(x, u) -> xdot`` (MX, linear solve inside).

        Raises
        ------
        ValueError
            An unknown ``form``.
        """
        if form not in ("matrix", "vector"):
            raise ValueError(f"form must be 'matrix' or 'vector', got {form!r}")

        def make():
            n = self.n
            x = ca.MX.sym("x", 2 * n)
            u = ca.MX.sym("u", self.n_inputs)
            q, qd = x[:n], x[n:]
            if form == "matrix":
                A = self.mass_function()(q)
                _, b = self.force_function()(q, qd, u)
                qdd = ca.solve(A, b, self.linsol)
            else:
                A, b = self._mass_and_force_vector()(q, qd, u)
                qdd = ca.solve(A, b, "ldl")
            return ca.Function("rhs", [x, u], [ca.vertcat(qd, qdd)], ["x", "u"], ["xdot"])
        return self._get("rhs" if form == "matrix" else "rhs_vector", make)

    def energy_function(self) -> ca.Function:
        """The mechanical energy ``E(q, q')`` as a function.

        Returns
        -------
        casadi.Function
            ``(q, qd) -> E`` [J] (kinetic + elastic + gravity unless given).
        """
        s = self.system
        E = self._energy if self._energy is not None else total_energy(s)
        return self._get("E", lambda: ca.Function("E", [s.q, s.qd], [E], ["q", "qd"], ["E"]))

    def functions(self) -> list[ca.Function]:
        """The functions worth generating as C.

        Returns
        -------
        list of casadi.Function
            ``A``, ``B`` and ``rhs``.
        """
        return [self.mass_function(), self.bias_function(), self.rhs_function()]

    def rhs(self, q, qd, u=None) -> np.ndarray:
        """Numeric ``x'`` at one point.

        Parameters
        ----------
        q, qd : array_like
            Coordinates and velocities.
        u : array_like, optional
            Inputs (default 0).

        Returns
        -------
        ndarray
            ``[q' | q'']``.

        Raises
        ------
        ParameterError
            Inputs of the wrong length or with NaN.
        """
        x = np.concatenate([np.ravel(q), np.ravel(qd)])
        return np.array(self.rhs_function()(x, self._u(u))).ravel()

    # ------------------------------------------------------------------ private
    def _u(self, u) -> np.ndarray:
        if u is None:
            return np.zeros(self.n_inputs)
        u = np.ravel(np.asarray(u, dtype=float))
        if u.shape != (self.n_inputs,):
            raise ParameterError(f"u must have {self.n_inputs} components ({', '.join(self.input_names)}), "
                                 f"got {u.size}")
        if not np.all(np.isfinite(u)):
            raise ParameterError("u contains NaN or infinite entries")
        return u

    def _mass_and_force_vector(self) -> ca.Function:
        """``(q, qd, u) -> (A, b)`` of the ``"vector"`` form of :meth:`rhs_function`."""
        def make():
            s = self.system
            theta = ca.sparsify(s.Theta_C)
            sd_qd = ca.mtimes(s.L_C.T, ca.mtimes(s.M_C_dot, s.qd)) + ca.mtimes(s.L_C_dot.T, ca.mtimes(s.M_C, s.qd))
            b_qd = ca.mtimes(s.S, ca.mtimes(theta, sd_qd) + ca.mtimes(s.Phi_C, ca.mtimes(theta, s.V0)))
            upper = ca.triu(ca.mtimes(s.S, ca.mtimes(theta, s.S.T)))
            A, b = ca.cse([upper + ca.triu(upper, False).T, self.force - b_qd])
            return ca.Function("Ab", [s.q, s.qd, self.u], [A, b], ["q", "qd", "u"], ["A", "b"])
        return self._get("Ab_vector", make)

    def _get(self, key, make):
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]
