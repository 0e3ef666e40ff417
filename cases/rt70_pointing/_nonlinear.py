"""Closed-loop runs of the LQG pointing controller on the NONLINEAR seven-body model (friction,
backlash, gusts, encoder noise). Private to the case rt70_pointing.

The step is the case's own RK4 ``mapaccum``: the library's
``workbench.control.closed_loop.observer_loop_simulator`` takes the plant as an SX expression,
while the multibody right-hand side is an MX function (a linear solve with A(q) inside), and
the motor and gear sit between the controller and the plant."""
from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
import scipy.linalg as sla

from workbench import multibody as mb
from workbench.analysis import davenport_gust
from workbench.memo import BoundedCache
from workbench.params import ParameterError

from ._design import PointingController
from ._plant import ARCSEC, PointingPlant

__all__ = ["PointingRun", "simulate", "gust_speed", "linear_preload"]


@dataclass(kw_only=True)
class PointingRun:
    """One closed-loop run on the nonlinear seven-body model (errors in arcsec)."""

    t: np.ndarray
    dish_error: np.ndarray           # yaw5 - reference
    cr_error: np.ndarray             # yaw7 - reference
    estimate_error: np.ndarray       # estimated - true dish azimuth
    encoder_error: np.ndarray        # alpha1 - its reference
    tilt: np.ndarray                 # dish-axis tilt
    torque: np.ndarray               # motor torque [N m]
    gear_gap: np.ndarray             # phi_m - alpha1 [arcsec]
    settle: float
    seconds: float

    def _w(self) -> np.ndarray:
        return self.t >= self.settle

    def rms(self, x: np.ndarray | None = None) -> float:
        """RMS of ``x`` after the settle.

        Parameters
        ----------
        x : ndarray, optional
            A history on the run's times [arcsec] (default: the dish azimuth error).

        Returns
        -------
        float
            [arcsec].
        """
        x = self.dish_error if x is None else x
        return float(np.sqrt(np.mean(x[self._w()] ** 2)))

    def peak(self, x: np.ndarray | None = None) -> float:
        """Largest |x| after the settle.

        Parameters
        ----------
        x : ndarray, optional
            A history on the run's times [arcsec] (default: the dish azimuth error).

        Returns
        -------
        float
            [arcsec].
        """
        x = self.dish_error if x is None else x
        return float(np.abs(x[self._w()]).max())

    def torque_std(self) -> float:
        """Standard deviation of the motor torque after the settle.

        Returns
        -------
        float
            [N m].
        """
        return float(self.torque[self._w()].std())

    def gap_range(self) -> tuple[float, float]:
        """Range of phi_m - alpha1 after the settle (contact at +- half the backlash).

        Returns
        -------
        tuple of float
            ``(min, max)`` [arcsec].
        """
        g = self.gear_gap[self._w()]
        return float(g.min()), float(g.max())

    @property
    def rattles(self) -> bool:
        """Backlash limit cycle: the gear leaves its driving flank and crosses the gap
        (phi_m - alpha1 changes sign after the settle)."""
        lo, hi = self.gap_range()
        return bool(lo < 0.0 < hi)


def gust_speed(t: np.ndarray, values: dict, seed: int) -> np.ndarray:
    """Gust speed u'(t) from Davenport's spectrum over gust_f_min..gust_f_max (600 lines).

    Remembered per grid and seed (the preload and the run of each order share it).

    Parameters
    ----------
    t : ndarray
        Times [s], uniform.
    values : dict
        The plant's parameter values (``wind_speed``, ``surface_drag``, ``gust_f_min``,
        ``gust_f_max``).
    seed : int
        Seed of the random phases.

    Returns
    -------
    ndarray
        The gust speed [m/s] at ``t``.
    """
    t = np.asarray(t, float)
    key = (float(t[0]) if t.size else 0.0, float(t[1] - t[0]) if t.size > 1 else 0.0, t.size, int(seed),
           *(float(values[k]) for k in ("wind_speed", "surface_drag", "gust_f_min", "gust_f_max")))
    u = _gust_cached(key)
    if not np.allclose(t, key[0] + key[1] * np.arange(t.size)):
        return davenport_gust(t, *key[4:], seed=int(seed)).u
    return u


@lru_cache(maxsize=16)
def _gust_cached(key) -> np.ndarray:
    t0, dt, n, seed, V, kappa, lo, hi = key
    if not lo < hi:
        raise ParameterError(f"gust band: gust_f_min ({lo:g} Hz) must be below gust_f_max ({hi:g} Hz)")
    u = davenport_gust(t0 + dt * np.arange(n), V, kappa, lo, hi, seed=seed).u
    u.setflags(write=False)
    return u


_STEP_CACHE = BoundedCache(4)      # the wind and calm runs of one controller may differ in N
_GENERATED: dict = {}


def compiled_rhs(pl: mb.Plant) -> ca.Function:
    """The plant's right-hand side as generated and compiled C (``workbench.multibody.load_generated``,
    gcc -O1, from its on-disk cache after the first run), once per plant; the CasADi function
    itself when no compiler is found."""
    key = id(pl)
    if key not in _GENERATED or _GENERATED[key][0] is not pl:
        tmp = tempfile.TemporaryDirectory(prefix="rt70_rhs_")
        gen = mb.load_generated([pl.rhs_function()], "rt70_rhs", tmp.name, flags=("-O1",))
        _GENERATED[key] = (pl, gen["rhs"], tmp)
    return _GENERATED[key][1]


def simulate(plant: PointingPlant, ctrl: PointingController, wind: bool = True, friction: bool = True,
             backlash: bool = True, noise: bool = True, duration: float | None = None,
             seed: int = 1, preload: bool = True, generated: bool = False) -> PointingRun:
    """Closed loop on the nonlinear 42-coordinate model.

    RK4 with step ``dt`` (one compiled ``mapaccum``), motor and gear (backlash) outside the
    multibody plant, continuous estimator and controller, wind gust held over each step,
    encoder noise (RMS ``encoder_noise`` per sample) held over each ``encoder_sample_period``.

    Parameters
    ----------
    plant : PointingPlant
        The pointing plant.
    ctrl : PointingController
        The controller.
    wind, friction, backlash, noise : bool, optional
        Include the gust, the bearing friction, the gear's backlash, the encoder noise.
    duration : float, optional
        Length of the run [s] (default the parameter ``duration``).
    seed : int, optional
        Seed of the gust (the noise uses ``seed + 1000``).
    preload : bool, optional
        With wind: start from the state of the LINEAR closed loop after ``values["preload"]``
        s under the same gust (exact discretisation), superposed on steady sidereal tracking,
        so that the slow gust response is already stationary at t = 0.
    generated : bool, optional
        The plant's right-hand side as compiled C (:func:`compiled_rhs`, the matrix form of
        eq. 9; compiled once per plant): worth it for many runs. False: the vector form of
        ``Plant.rhs_function`` on CasADi's virtual machine (equal to rounding, under half the
        cost per step of the matrix form there; nothing to compile).

    Returns
    -------
    PointingRun
        The errors [arcsec], torque [N m] and gear gap of the run.

    Raises
    ------
    ParameterError
        A duration shorter than two steps.
    """
    v, rtv = plant.values, plant.rt_values
    T = v["duration"] if duration is None else float(duration)
    dt = v["dt"]
    N = int(round(T / dt))
    if N < 2:
        raise ParameterError(f"duration {T:g} s is shorter than two steps of {dt:g} s")
    pl = plant.plant if friction else plant.plant_linear
    s = pl.system
    n = s.n
    a1 = s.index("alpha1")
    nz = ctrl.n_estimator
    nr = nz - 1
    gap = rtv["backlash_gap"] if backlash else 0.0
    kg = rtv["gear_stiffness"]
    key = (id(plant), id(ctrl), friction, backlash, N, generated)
    # the plant and controller are held with their step, so their ids are not reused meanwhile
    acc = _STEP_CACHE.get(key, lambda: (plant, ctrl, _compile(plant, ctrl, pl, gap, N, generated)))[2]
    # initial state: tracking already (rigid ramp at rate), gear in contact, estimator on the reference
    w_s = v["sidereal_rate"]
    x0 = np.zeros(2 * n + 2 + nz)
    x0[:n] = plant.q0
    x0[n + a1] = w_s
    # steady sidereal tracking: gear loaded on its driving flank by the bearing friction
    T_f = rtv["friction_az"] if friction else 0.0
    x0[2 * n] = plant.q0[a1] + gap / 2 + T_f / kg
    x0[2 * n + 1] = w_s
    x0[2 * n + 2:2 * n + 2 + nr] = ctrl.ref_b
    x0[2 * n + 2 + nr] = -T_f / 1e6                 # d_hat: the friction torque opposing the motion
    t = np.arange(N) * dt
    W = np.zeros((3, N))
    W[0] = t
    if wind:
        W[1] = gust_speed(t, v, seed)
        if preload and v["preload"] > 0:
            xl = linear_preload(plant, ctrl, seed)
            Nn = plant.rigid.size
            x0[:n] += xl[:n]
            x0[n:2 * n] += xl[Nn:Nn + n]
            x0[2 * n] += xl[n]
            x0[2 * n + 1] += xl[Nn + n]
            x0[2 * n + 2:] += xl[2 * Nn:]
    if noise:
        hold = max(1, int(round(v["encoder_sample_period"] / dt)))
        samples = np.random.default_rng(seed + 1000).normal(scale=v["encoder_noise"], size=-(-N // hold))
        W[2] = np.repeat(samples, hold)[:N]
    t0 = time.perf_counter()
    Xk, Tk = acc(x0, W)
    out = np.vstack([np.array(Xk), np.array(Tk)])
    secs = time.perf_counter() - t0
    Xs = np.hstack([x0[:, None], out[:-1]])
    torque = out[-1]
    tt = np.arange(N + 1) * dt
    Q = Xs[:n]
    Y = np.array(plant.outputs.map(N + 1)(Q))
    ref = w_s * tt
    yaw0 = np.array(plant.outputs(plant.q0)).ravel()
    dish = (np.unwrap(Y[0]) - yaw0[0] - ref) / ARCSEC
    cr = (np.unwrap(Y[1]) - yaw0[1] - ref) / ARCSEC
    Z = Xs[2 * n + 2:2 * n + 2 + nz]
    est = (ctrl.Cdish @ Z[:nr]).ravel() - (np.unwrap(Y[0]) - yaw0[0]) / ARCSEC
    enc = (Q[a1] - plant.q0[a1] - ref) / ARCSEC
    gg = (Xs[2 * n] - Q[a1]) / ARCSEC
    return PointingRun(t=tt, dish_error=dish, cr_error=cr, estimate_error=est, encoder_error=enc, tilt=Y[2] / ARCSEC,
                       torque=np.concatenate([[torque[0]], torque]), gear_gap=gg, settle=v["settle"], seconds=secs)


def linear_preload(plant: PointingPlant, ctrl: PointingController, seed: int) -> np.ndarray:
    """The state of the linear closed loop at t = 0 after ``preload`` s from rest under the gust.

    Full design model; zero-order hold over dt, exact.

    Parameters
    ----------
    plant : PointingPlant
        The pointing plant.
    ctrl : PointingController
        The controller.
    seed : int
        Seed of the gust.

    Returns
    -------
    ndarray
        ``[x (physical); z_hat]``.
    """
    v = plant.values
    dt = v["dt"]
    Acl, _, Bw = ctrl.closed_loop(plant)
    Mz, _ = plant.gust_torque_gain()
    n = Acl.shape[0]
    E = sla.expm(np.block([[Acl, Bw * Mz / 1e6], [np.zeros((1, n + 1))]]) * dt)
    Phi, Gam = E[:n, :n], E[:n, n]
    u = gust_speed(-np.arange(int(round(v["preload"] / dt)), 0, -1) * dt, v, seed)
    return _zoh_final_state(Phi, Gam, u)


def _zoh_final_state(Phi: np.ndarray, Gam: np.ndarray, u: np.ndarray, block: int = 500) -> np.ndarray:
    """x_M of x_{k+1} = Phi x_k + Gam u_k from x_0 = 0, in blocks of ``block`` steps:
    x <- Phi^m x + [Phi^(m-1) Gam, ..., Phi Gam, Gam] u_block (the same sum as the step-by-step
    recursion, in another order: equal to rounding; checked in tests against the recursion)."""
    M, n = u.size, Phi.shape[0]
    m = max(1, min(int(block), M))
    G = np.empty((n, m))
    g = Gam.astype(float).copy()
    for j in range(m - 1, -1, -1):        # G[:, j] = Phi^(m-1-j) Gam
        G[:, j] = g
        g = Phi @ g
    Phi_m = np.linalg.matrix_power(Phi, m)
    r = M % m
    x = G[:, m - r:] @ u[:r] if r else np.zeros(n)   # the first, partial block (from x = 0)
    for k0 in range(r, M, m):
        x = Phi_m @ x + G @ u[k0:k0 + m]
    return x


def _compile(plant: PointingPlant, ctrl: PointingController, pl: mb.Plant, gap: float, N: int,
             generated: bool = False) -> ca.Function:
    """RK4 step of plant + motor + gear + estimator/controller, accumulated over N steps;
    inputs per step w = [t, gust u' (m/s), encoder noise (rad)]."""
    v, rtv = plant.values, plant.rt_values
    dt = v["dt"]
    s = pl.system
    n = s.n
    a1 = s.index("alpha1")
    nz = ctrl.n_estimator
    nr = nz - 1
    X = ca.MX.sym("X", 2 * n + 2 + nz)
    w = ca.MX.sym("w", 3)
    q, qd = X[:n], X[n:2 * n]
    phi, om = X[2 * n], X[2 * n + 1]
    z = X[2 * n + 2:]
    y = (q[a1] - plant.q0[a1] + w[2]) / ARCSEC
    xref = ca.DM(ctrl.ref_a) * w[0] + ca.DM(ctrl.ref_b)
    us = -ca.mtimes(ca.DM(ctrl.K), z[:nr] - xref) - z[nr]
    Tm = 1e6 * us
    tau = mb.backlash(phi - q[a1], om - qd[a1], rtv["gear_stiffness"], gap, damping=plant.gear_damping,
                      smoothing=rtv["backlash_smoothing"])
    Mz_gain, F_gain = plant.gust_torque_gain()
    names = pl.input_names
    uvec = [0.0] * len(names)
    uvec[names.index("M_Dv1")] = tau
    uvec[names.index("Wx5")] = F_gain * w[1]
    uvec[names.index("Mz5")] = Mz_gain * w[1]
    rhs = compiled_rhs(pl) if generated else pl.rhs_function(form="vector")
    xp_dot = rhs(ca.vertcat(q, qd), ca.vertcat(*uvec))
    z_dot = (ca.mtimes(ca.DM(ctrl.Az), z) + ca.mtimes(ca.DM(ctrl.Bz), us)
             + ca.mtimes(ca.DM(ctrl.L), y - ca.mtimes(ca.DM(ctrl.Cz), z)))
    f = ca.Function("f", [X, w], [ca.vertcat(xp_dot, om, (Tm - tau) / v["J_motor"], z_dot)])
    k1 = f(X, w)
    k2 = f(X + dt / 2 * k1, w)
    k3 = f(X + dt / 2 * k2, w)
    k4 = f(X + dt * k3, w)
    Xn = X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("acc", [X, w], [Xn, Tm]).mapaccum("run", N, 1)
