"""Time simulation of a multibody :class:`~workbench.multibody.plant.Plant` with a CasADi
integrator (CVODES by default), and the energy drift of a free motion."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from ..params import ParameterError, check_real_array
from .linearise import _vector
from .plant import Plant

__all__ = ["SimulationResult", "simulate", "SimulationError"]


class SimulationError(RuntimeError):
    """The integrator failed (its status is in the message)."""


@dataclass
class SimulationResult:
    """States of a multibody simulation on its time grid.

    Attributes
    ----------
    t
        Times [s].
    q
        Coordinates, (len(t), n).
    qd
        Velocities, (len(t), n).
    names
        The coordinate names.
    energy
        The mechanical energy [J] at each time (None without an energy record).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    names: list[str]
    energy: np.ndarray | None = None

    def coordinate(self, name: str) -> np.ndarray:
        """One coordinate's history.

        Parameters
        ----------
        name : str
            The coordinate.

        Returns
        -------
        ndarray
            Its values at ``t``.

        Raises
        ------
        ParameterError
            An unknown coordinate.
        """
        if name not in self.names:
            raise ParameterError(f"unknown coordinate {name!r}; coordinates are: {', '.join(self.names)}")
        return self.q[:, self.names.index(name)]

    @property
    def energy_drift(self) -> float:
        """``max |E(t) - E(0)| / |E(0)|`` (NaN without an energy record)."""
        if self.energy is None:
            return float("nan")
        return float(np.abs(self.energy - self.energy[0]).max() / abs(self.energy[0]))

    def plot(self, ax=None, names: Sequence[str] | None = None, scale: float = 1.0, unit: str = ""):
        """Chosen coordinates against time.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (default: a new figure).
        names : sequence of str, optional
            The coordinates (default: all).
        scale : float, optional
            Factor on the values.
        unit : str, optional
            The unit on the vertical axis.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3.5))
        for n in names or self.names:
            ax.plot(self.t, self.coordinate(n) * scale, label=n)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"coordinate {unit}".strip())
        ax.legend(fontsize=7, ncol=3)
        return ax


def simulate(plant: Plant, q0: Sequence[float], qd0: Sequence[float], t: Sequence[float],
             u: Sequence[float] | Callable[[float], Sequence[float]] | None = None,
             method: str = "cvodes", rtol: float = 1e-10, atol: float = 1e-12,
             record_energy: bool = True, options: dict | None = None, form: str = "matrix") -> SimulationResult:
    """Integrate ``x' = f(x, u)`` over the grid ``t`` (zero-order hold on ``u`` if callable).

    Parameters
    ----------
    plant : Plant
        The multibody plant.
    q0, qd0 : sequence of float
        Initial coordinates and velocities.
    t : sequence of float
        Increasing time grid [s], at least two points.
    u : sequence of float or callable, optional
        Constant input vector, or a function ``t -> u`` sampled at each grid point.
    method : str, optional
        CasADi integrator plugin ("cvodes", "idas", "rk", "collocation").
    rtol, atol : float, optional
        Tolerances of "cvodes" and "idas".
    record_energy : bool, optional
        Record the mechanical energy at each time.
    options : dict, optional
        Further integrator options.
    form : {"matrix", "vector"}, optional
        The form of the right-hand side (:meth:`Plant.rhs_function`): "vector" is equal to
        rounding with about a third of the operations, and its integrator (with the Jacobian
        CVODES builds) is made 3-4x faster.

    Returns
    -------
    SimulationResult
        The states (and energy) on ``t``.

    Raises
    ------
    ParameterError
        A bad grid or initial state.
    ValueError
        An unknown ``form``.
    SimulationError
        The integrator returned non-finite states (its status in the message).
    """
    t = check_real_array("t (time grid)", t)
    if t.ndim != 1 or t.size < 2:
        raise ParameterError("t: the time grid needs at least two points")
    if not np.all(np.diff(t) > 0):
        raise ParameterError("t: the time grid must be strictly increasing")
    n = plant.n
    x0 = np.concatenate([_vector(q0, n, "q0"), _vector(qd0, n, "qd0")])
    x = ca.MX.sym("x", 2 * n)
    p = ca.MX.sym("p", plant.n_inputs)
    ode = plant.rhs_function(form)(x, p)
    opts = {"abstol": atol, "reltol": rtol} if method in ("cvodes", "idas") else {}
    opts.update(options or {})
    const_u = not callable(u)
    if const_u:
        F = ca.integrator("sim", method, {"x": x, "p": p, "ode": ode}, t[0], t[1:], opts)
        sol = F(x0=x0, p=plant._u(u))
        X = np.hstack([x0[:, None], np.array(sol["xf"])])
        _check(F, X)
    else:
        X = np.zeros((2 * n, t.size))
        X[:, 0] = x0
        dt = np.diff(t)
        uniform = np.allclose(dt, dt[0], rtol=1e-12)
        Fu = ca.integrator("sim", method, {"x": x, "p": p, "ode": ode}, 0.0, float(dt[0]), opts) if uniform else None
        for k in range(t.size - 1):
            Fk = Fu or ca.integrator("sim", method, {"x": x, "p": p, "ode": ode}, 0.0, float(dt[k]), opts)
            X[:, k + 1] = np.array(Fk(x0=X[:, k], p=plant._u(u(t[k])))["xf"]).ravel()
        _check(None, X)
    res = SimulationResult(t, X[:n].T, X[n:].T, list(plant.system.coordinate_names))
    if record_energy:
        E = plant.energy_function().map(t.size)
        res.energy = np.array(E(X[:n], X[n:])).ravel()
    return res


def _check(F, X) -> None:
    if not np.all(np.isfinite(X)):
        status = F.stats().get("return_status", "?") if F is not None else "?"
        raise SimulationError(f"simulate: the integrator returned non-finite states (status {status})")
