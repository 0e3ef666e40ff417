"""The RT-70 pointing plant: the shared seven-body model (cases._rt70) with a wind moment on the
main dish, dry friction, the pointing outputs and the linear design model (motor on an engaged
gear). Private to the case rt70_pointing."""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.linalg as sla

from cases import _rt70
from workbench import Param
from workbench import model_reduction as ro
from workbench import multibody as mb
from workbench.memo import BoundedCache
from workbench.params import param_dict, resolve_overrides

__all__ = ["ARCSEC", "SRC", "OWN_PARAMS", "PointingPlant", "build_plant"]

ARCSEC = np.pi / 180.0 / 3600.0        # rad
SRC = "seed 002"

OWN_PARAMS = [
    Param("sidereal_rate", 15.0 * ARCSEC, "rad/s", f"{SRC} sec. 1", positive=True,
          description="tracking rate (daily rotation of the Earth)"),
    Param("dish_diameter", 70.0, "m", f"{SRC} sec. 2 (RT-70)", positive=True, description="main dish diameter"),
    Param("zeta_structure", 0.02, "", "assumed: 1-2 % for steel antenna structures (Gawronski, "
          "Modeling and Control of Antennas and Telescopes, Springer 2008)", lower=1e-4, upper=0.5,
          description="pair damping ratio (the structure's zeta_pair)"),
    Param("J_motor", 2.0e7, "kg m^2", "assumed: drive motors reflected to the load side", positive=True,
          description="load-side motor inertia"),
    Param("zeta_gear", 0.05, "", "assumed", lower=0.0, upper=1.0, description="damping ratio of the engaged gear mesh"),
    Param("friction_smoothing_el", 1e-3, "m/s", "reading (see docstring)", positive=True,
          description="tanh smoothing velocity of the elevation-drive friction"),
    Param("air_density", 1.225, "kg/m^3", "ISA sea level", positive=True, description="air density"),
    Param("wind_speed", 10.0, "m/s", "assumed: operational mean wind at 10 m", positive=True,
          description="mean wind speed V10"),
    Param("surface_drag", 0.005, "", "Davenport, Q. J. R. Meteorol. Soc. 87 (1961) 194-211: open country",
          positive=True, description="surface drag coefficient kappa"),
    Param("C_Maz", 0.05, "", "assumed: azimuth-moment coefficient of a paraboloid, order of Levy, "
          "Structural Engineering of Microwave Antennas (IEEE 1996) wind-tunnel data", lower=0.0,
          description="wind azimuth-moment coefficient (moment / (q A D))"),
    Param("C_D", 1.2, "", "assumed: drag coefficient of a dish (Levy 1996)", lower=0.0,
          description="wind drag coefficient"),
    Param("gust_f_min", 0.01, "Hz", "assumed", positive=True, description="lowest synthesised gust frequency"),
    Param("gust_f_max", 20.0, "Hz", "assumed", positive=True, description="highest synthesised gust frequency"),
    Param("encoder_noise", 0.3 * ARCSEC, "rad", "assumed: one count of a 22-bit absolute encoder "
          "(0.31 arcsec) as RMS noise per encoder sample", lower=0.0,
          description="azimuth encoder noise (RMS per sample)"),
    Param("encoder_sample_period", 1.0e-3, "s", "design choice: encoder read at 1 kHz", positive=True,
          description="encoder sample period; sets the measurement-noise intensity "
                      "encoder_noise^2 * period of the Kalman filter and the hold of the simulated noise"),
    Param("error_scale", 1.0 * ARCSEC, "rad", "Bryson's rule, design choice", positive=True,
          description="acceptable dish pointing error (LQR weight 1/scale^2)"),
    Param("torque_scale", 3.0e4, "N m", "Bryson's rule, design choice: position-loop bandwidth about "
          "0.5 Hz, below the 1.24 Hz first locked-rotor mode", positive=True,
          description="acceptable drive torque (LQR weight 1/scale^2)"),
    Param("kalman_wind_frequency", 0.5, "Hz", "design choice", positive=True,
          description="frequency at which the gust-torque PSD sets the Kalman process noise"),
    Param("disturbance_walk", 1.0e9, "N^2 m^2/s", "design choice", positive=True,
          description="random-walk intensity of the input-disturbance state"),
    Param("dt", 1.0e-3, "s", "numerical choice (RK4, stable for the 60 Hz modes)", positive=True,
          description="simulation step"),
    Param("duration", 2.5, "s", "numerical choice", positive=True, description="simulated time per run"),
    Param("settle", 0.5, "s", "numerical choice: after the linear preload, for the friction and backlash "
          "transients", lower=0.0, description="start-up interval left out of the statistics"),
    Param("preload", 30.0, "s", "numerical choice: about 10 x the slowest dish-visible closed-loop time "
          "constant (2.9 s)", lower=0.0,
          description="the nonlinear runs start from the linear closed loop's state after this long under the same gust"),
]
_OWN = param_dict(OWN_PARAMS)
#: the structure's parameters this case takes (zeta_pair is set by zeta_structure)
STRUCTURE_PARAMS = [p for p in _rt70.PARAMS if p.name != "zeta_pair"]


#: balanced truncations by (design model, order), shared by the plants of one design model
_BT_CACHE = BoundedCache(64)


@dataclass(kw_only=True)
class PointingPlant:
    """The nonlinear seven-body plant with wind moments and friction, its output
    functions, and the linear design model (motor and engaged gear added)."""

    plant: mb.Plant                  # nonlinear: inputs M_Dv1 (gear torque), F_Dv2, wind forces, Mz5
    plant_linear: mb.Plant           # the same without friction (for linearisation)
    q0: np.ndarray
    values: dict                     # this case's parameters
    rt_values: dict                  # the structure's parameters
    outputs: ca.Function             # q -> [yaw5, yaw7, tilt5]
    A: np.ndarray                    # design model x = [dq, phi_m | dq', phi_m'] (physical units)
    B: np.ndarray                    # inputs T_motor, M_wind [N m]
    C: np.ndarray                    # outputs encoder, dish_az, cr_az [rad]
    rigid: np.ndarray                # rigid-body mode (coordinates), for the sidereal reference
    coupling_elevation: float        # |F_Dv2 and wind-force channels -> pointing| / |drive -> pointing|
    gear_damping: float              # N m s/rad of the engaged mesh
    _bt: dict = field(default_factory=dict, repr=False)

    @property
    def n_coordinates(self) -> int:
        """Number of generalized coordinates of the seven-body model."""
        return self.plant.n

    def scaled(self) -> ro.StateSpace:
        """Design model with inputs in MN m and outputs in arcsec (balancing is unit dependent).

        Returns
        -------
        control.StateSpace
            Inputs ``T_motor``, ``M_wind``; outputs ``encoder``, ``dish_az``, ``cr_az``.
        """
        return ro.StateSpace(self.A, self.B * 1e6, self.C / ARCSEC, np.zeros((3, 2)),
                             inputs=["T_motor", "M_wind"], outputs=["encoder", "dish_az", "cr_az"])

    def balanced(self, order: int | None = None) -> ro.BalancedTruncation:
        """Balanced truncation of the scaled design model, computed once per order.

        Remembered per design model (:attr:`design_key`) and order, so plants
        that differ only in parameters outside the design model (wind, noise, time step)
        share it.

        Parameters
        ----------
        order : int, optional
            States kept (None: the minimal realisation, tol 1e-9).

        Returns
        -------
        BalancedTruncation
            The reduced model with its Hankel singular values.
        """
        if order not in self._bt:
            def make() -> ro.BalancedTruncation:
                S = self.scaled()
                return (ro.balanced_truncation(S.A, S.B, S.C, tol=1e-9) if order is None
                        else ro.balanced_truncation(S.A, S.B, S.C, order=int(order)))

            self._bt[order] = _BT_CACHE.get((self.design_key, None if order is None else int(order)), make)
        return self._bt[order]

    @property
    def design_key(self) -> str:
        """The design model as a key: SHA-256 of the shapes and bytes of ``A``, ``B``, ``C``."""
        h = hashlib.sha256()
        for M in (self.A, self.B, self.C):
            h.update(repr((M.shape, M.dtype.str)).encode())
            h.update(np.ascontiguousarray(M).tobytes())
        return h.hexdigest()

    def gust_torque_gain(self) -> tuple[float, float]:
        """The dish's azimuth moment and drag force per m/s of gust speed.

        ``rho C A D Vbar`` and ``rho C_D A Vbar``.

        Returns
        -------
        tuple of float
            ``(moment [N m per m/s], force [N per m/s])``.
        """
        v = self.values
        A = np.pi * v["dish_diameter"] ** 2 / 4
        return (v["air_density"] * v["C_Maz"] * A * v["dish_diameter"] * v["wind_speed"],
                v["air_density"] * v["C_D"] * A * v["wind_speed"])


def build_plant(**overrides: float) -> PointingPlant:
    """The RT-70 pointing plant (the seven-body model, 42 coordinates, plus drive and wind).

    Parameters
    ----------
    **overrides : float
        Values of parameters of OWN_PARAMS or of the structure (``cases._rt70.PARAMS``)
        [their units].

    Returns
    -------
    PointingPlant
    """
    mine = {k: v for k, v in overrides.items() if k in _OWN}
    theirs = {k: v for k, v in overrides.items() if k not in _OWN}
    v = resolve_overrides(_OWN, mine)
    theirs["zeta_pair"] = v["zeta_structure"]
    base = _rt70.build(drive="torque", friction=False, wind=True, **theirs)
    rtv = dict(base.parameters)
    s = base.system
    Mz5 = ca.SX.sym("Mz5")
    wind_moment = s.wind_force(5, ca.vertcat(0, 0, 0), ca.vertcat(0, 0, Mz5))
    u = ca.vertcat(base.u, Mz5)
    names = list(base.input_names) + ["Mz5"]
    lin_plant = mb.Plant(s, base.force + wind_moment, u, names)
    a1, y3 = s.index("alpha1"), s.index("y3")
    fric = (s.coordinate_force("alpha1", mb.dry_friction(s.qd[a1], rtv["friction_az"], rtv["friction_smoothing"]))
            + s.coordinate_force("y3", mb.dry_friction(s.qd[y3], rtv["friction_el"], v["friction_smoothing_el"])))
    plant = mb.Plant(s, base.force + wind_moment + fric, u, names)
    plant.parameters = rtv
    q0 = _rt70.pointing_configuration(base)
    # pointing outputs: absolute azimuth (yaw) of the main dish (5) and counter-reflector (7), dish tilt
    R5, R7 = s.pose(5)[1], s.pose(7)[1]
    yaw5 = ca.atan2(R5[1, 0], R5[0, 0])
    yaw7 = ca.atan2(R7[1, 0], R7[0, 0])
    tilt5 = ca.sqrt(R5[0, 2] ** 2 + R5[1, 2] ** 2 + 1e-30)
    outputs = ca.Function("pointing", [s.q], [ca.vertcat(yaw5, yaw7, tilt5)], ["q"], ["y"])
    Cp = np.array(ca.Function("jy", [s.q], [ca.jacobian(ca.vertcat(yaw5, yaw7), s.q)])(q0))
    # linearisation (no friction) and the motor on an engaged gear
    lin = mb.linearise(lin_plant, q0)
    n = lin.M.shape[0]
    N = n + 1
    M = sla.block_diag(lin.M, v["J_motor"])
    K = sla.block_diag(lin.K, 0.0)
    Dm = sla.block_diag(lin.D, 0.0)
    e = np.zeros(N)
    e[n], e[a1] = 1.0, -1.0                            # phi_m - alpha1
    kg = rtv["gear_stiffness"]
    J1 = lin.M[a1, a1]
    cg = 2 * v["zeta_gear"] * np.sqrt(kg * v["J_motor"] * J1 / (v["J_motor"] + J1))
    K += kg * np.outer(e, e)
    Dm += cg * np.outer(e, e)
    iM = lin.input_names.index("M_Dv1")
    Bq = np.zeros((N, 2))
    Bq[n, 0] = 1.0                                     # motor torque acts on the motor
    Bq[:n, 1] = lin.Bu[:, names.index("Mz5")]
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-np.linalg.solve(M, K), -np.linalg.solve(M, Dm)]])
    B = np.vstack([np.zeros((N, 2)), np.linalg.solve(M, Bq)])
    C = np.zeros((3, 2 * N))
    C[0, a1] = 1.0
    C[1:, :n] = Cp
    rigid = np.zeros(N)
    rigid[a1] = rigid[n] = 1.0
    # coupling of the elevation drive and horizontal wind forces into the pointing angles at 1 Hz
    w1 = 2 * np.pi
    G = Cp @ np.linalg.solve(lin.K - w1 ** 2 * lin.M + 1j * w1 * lin.D, lin.Bu)
    others = [i for i, nm in enumerate(lin.input_names) if nm not in ("M_Dv1", "Mz5")]
    coup = float(np.abs(G[:, others]).max() / np.abs(G[:, iM]).max()) if others else 0.0
    return PointingPlant(plant=plant, plant_linear=lin_plant, q0=q0, values=v, rt_values=rtv, outputs=outputs, A=A, B=B,
                         C=C, rigid=rigid, coupling_elevation=coup, gear_damping=float(cg))
