"""Shared RT-70 pieces (seed 002, sec. 3, eqs 1-9): printed data, parameters, the reduced model and
the seven-body plant builder. A private package (its name starts with "_"): not a case.

Used by ``cases.rt70_telescope`` (the paper's model, checked) and ``cases.rt70_pointing`` (the
controlled plant), so that neither case imports the other.

Readings (the cases' claims tables list them):
* H_r rows 3-7 came through the extraction with the leading "0" of a number glued to the end of
  the previous one ("-0.21940 .1078" = -0.2194, 0.1078); every "0 ." is split that way.
* P_r is in technical units (kgf m s^2/rad) and Xi_r in kgf m/rad; both are converted to SI with
  g_n. The empty cell of the printed Xi_r (row 7, column 6) is 0.
* The azimuth drive torque M_Dv1 (printed as the x moment of U_1) acts about the azimuth axis z;
  the elevation drive force F_Dv2 on the counterbalance has its reaction on the base.
* Zenith pointing: all centres of mass lie on the azimuth axis; masses, heights and the 36
  non-azimuth pair stiffnesses are not in the paper and are assumed.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import casadi as ca
import numpy as np

from workbench import Param
from workbench import multibody as mb
from workbench import fe_reduced as red
from workbench.memo import BoundedCache
from workbench.params import ParameterError, param_dict, resolve_overrides

__all__ = ["G_N", "SRC", "H_R_EXTRACTED", "OMEGA_R_PRINTED", "P_R_PRINTED_TECH", "XI_R_PRINTED_TECH",
           "F_PRINTED", "TECH_STIFFNESS", "REDUCED_NAMES", "BODY_NAMES", "PARENTS", "REDUCED_INDEX", "PARAMS",
           "reconstruct_h", "ReducedModel", "reduced_model", "pair_stiffness_from_xi", "bodies", "build",
           "pointing_configuration", "azimuth_names", "azimuth_subspace_spectrum", "laplacian_residual"]

G_N = mb.STANDARD_GRAVITY
SRC = "seed 002 sec. 3"
TECH_STIFFNESS = G_N * 1e10          # N m/rad per 1e10 kgf m/rad (the unit of the printed Xi_r)

# --------------------------------------------------------------------------- printed data
#: The rows of H_r exactly as the text extraction delivered them.
H_R_EXTRACTED = (
    "-0.378 -0.3394 0.2688 -0.0243 0.0009 0.0049 0.0628",
    "-0.378 -0.2571 -0.1131 0.0244 -0.0011 0.0085 -0.9598",
    "-0.378-0.1291-0.21940 .1078-0.0086-0.06870 .1452",
    "-0.378 \t 0.7304 \t 0.0372-0.01230 .00090 .0056-0.0019",
    "-0.378-0.2816-0.23220 .0947 \t 0.0071 \t 0.2220 .1992",
    "-0.378-0.3161-0.64410 .97690 .9999-0.9725-0.0315",
    "-0.378-0.2989-0.6297-0.15430 .0041-0.01480 .1143",
)
OMEGA_R_PRINTED = -1000.0 * np.array([0, 0.062, 0.362, 0.511, 0.562, 0.695, 4.147])   # 1/s^2
P_R_PRINTED_TECH = 1e7 * np.array([2.1, 0.4, 0.6472, 1.6, 0.32, 0.0011, 0.4])        # kgf m s^2/rad
XI_R_PRINTED_TECH = 1e10 * np.array([                                                  # kgf m/rad
    [-0.5350, 0.5350, 0, 0, 0, 0, 0],
    [0.5350, -1.4754, 0.5050, 0, 0.2280, 0, 0.2074],
    [0, 0.5050, -0.5890, 0.0840, 0, 0, 0],
    [0, 0, 0.0840, -0.0840, 0, 0, 0],
    [0, 0.2280, 0, 0, -0.2286, 0.0006, 0],
    [0, 0, 0, 0, 0.0006, -0.0006, 0],
    [0, 0.2074, 0, 0, 0, 0, -0.2074]])
#: the printed spectrum f' [Hz] (a claim of the paper, compared in rt70_telescope)
F_PRINTED = np.array([0, 1.2512, 3.0281, 3.5985, 3.7730, 4.1964, 10.2493])

#: physical coordinates of the reduced model (the paper's alpha vector, in its order)
REDUCED_NAMES = ("platform", "base", "main_dish_base", "main_dish", "girder", "counterreflector",
                 "counterbalance")
#: bodies 1..7 of Fig. 2 and the kinematic graph encoded by L_C (eq. 6)
BODY_NAMES = ("platform", "base", "counterbalance", "main_dish_base", "main_dish", "girder",
              "counterreflector")
PARENTS = (0, 1, 2, 2, 4, 2, 6)
#: reduced-model index of body j (1..7)
REDUCED_INDEX = {j: REDUCED_NAMES.index(n) for j, n in enumerate(BODY_NAMES, start=1)}

PARAMS = (
    [Param(f"omega2_{k + 1}", OMEGA_R_PRINTED[k], "1/s^2", f"{SRC}, Omega_r",
           description=f"-w^2 of mode {k + 1}") for k in range(7)]
    + [Param(f"P_{n}", P_R_PRINTED_TECH[k] * G_N, "kg m^2", f"{SRC}, P_r = {P_R_PRINTED_TECH[k]:.4g} kgf m s^2 (x g_n)",
             description=f"azimuth inertia of the {n.replace('_', ' ')}") for k, n in enumerate(REDUCED_NAMES)]
    + [
        # ---- assumed (not in the paper): geometry and masses at zenith pointing
        Param("m_platform", 300e3, "kg", "assumed (paper: MS mass ~1000 t)", description="mass of body 1"),
        Param("m_base", 250e3, "kg", "assumed", description="mass of body 2"),
        Param("m_counterbalance", 150e3, "kg", "assumed", description="mass of body 3"),
        Param("m_main_dish_base", 120e3, "kg", "assumed", description="mass of body 4"),
        Param("m_main_dish", 150e3, "kg", "assumed", description="mass of body 5"),
        Param("m_girder", 25e3, "kg", "assumed", description="mass of body 6"),
        Param("m_counterreflector", 8e3, "kg", "assumed", description="mass of body 7"),
        Param("z_platform", 2.0, "m", "assumed", description="height of body 1's centre"),
        Param("z_base", 20.0, "m", "assumed", description="height of body 2's centre"),
        Param("z_counterbalance", 30.0, "m", "assumed", description="height of body 3's centre"),
        Param("z_main_dish_base", 42.0, "m", "assumed", description="height of body 4's centre"),
        Param("z_main_dish", 48.0, "m", "assumed", description="height of body 5's centre"),
        Param("z_girder", 60.0, "m", "assumed", description="height of body 6's centre"),
        Param("z_counterreflector", 75.0, "m", "assumed", description="height of body 7's centre"),
        Param("tilt_ratio", 0.6, "", "assumed", lower=0.5, upper=10.0,
              description="J_xx = J_yy = ratio * J_zz of every body"),
        Param("f_translation", 20.0, "Hz", "assumed", positive=True,
              description="uncoupled pair frequency of the 3 translations"),
        Param("f_tilt", 15.0, "Hz", "assumed", positive=True,
              description="uncoupled pair frequency of the beta, theta rotations"),
        Param("zeta_pair", 0.0, "", "assumed", lower=0.0, upper=1.0,
              description="pair damping ratio (0: the conservative checks)"),
        Param("azimuth", 0.7, "rad", "assumed", description="pointing azimuth (cyclic coordinate)"),
        Param("friction_az", 2.0e5, "N m", "assumed", lower=0.0,
              description="dry friction torque of the azimuth bearing"),
        Param("friction_el", 5.0e4, "N", "assumed", lower=0.0,
              description="dry friction force of the elevation drive"),
        Param("friction_smoothing", 1e-5, "rad/s", "assumed", positive=True,
              description="tanh smoothing velocity of dry friction"),
        Param("backlash_gap", 10.0 / 206265.0, "rad", "assumed", lower=0.0,
              description="azimuth gear backlash (10 arcsec)"),
        Param("gear_stiffness", 5.0e10, "N m/rad", "assumed", positive=True,
              description="azimuth gear mesh stiffness (load side)"),
        Param("backlash_smoothing", 0.2 / 206265.0, "rad", "assumed", positive=True,
              description="rounding of the backlash corners"),
    ]
)
_PARAM = param_dict(PARAMS)


# --------------------------------------------------------------------------- reduced model
def reconstruct_h(rows=H_R_EXTRACTED) -> np.ndarray:
    """H_r from the extracted rows: every "0 ." is a "0" that belongs to the next number
    (``"-0.21940 .1078"`` -> -0.2194, 0.1078); then the numbers are read one by one."""
    out = []
    for k, row in enumerate(rows, start=1):
        fixed = re.sub(r"0\s+\.", " 0.", row)
        nums = [float(x) for x in re.findall(r"-?\d+\.\d+", fixed)]
        if len(nums) != 7:
            raise ParameterError(f"H_r row {k}: reconstruction gave {len(nums)} entries, expected 7 ({row!r})")
        out.append(nums)
    return np.array(out)


@dataclass(kw_only=True)
class ReducedModel:
    """The numerical example of section 3 and our analysis of it (SI units)."""

    H: np.ndarray
    omega: np.ndarray               # Omega_r [1/s^2]
    P: np.ndarray                   # inertias used [kg m^2/rad] (the printed P_r unless overridden)
    Xi_printed: np.ndarray          # [N m/rad]
    Xi: np.ndarray                  # computed P H Omega H^-1 [N m/rad]
    P_implied: np.ndarray           # inertias implied by the printed Xi [kg m^2/rad]
    f_omega: np.ndarray             # Hz, from Omega_r
    spec_printed: red.Spectrum      # Xi_printed with P
    spec_implied: red.Spectrum      # Xi_printed with implied P
    spec_computed: red.Spectrum     # computed Xi (symmetric part) with P

    @property
    def rel_error(self) -> np.ndarray:
        """|computed - printed| / |printed| where printed != 0 (NaN elsewhere)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            e = np.abs(self.Xi - self.Xi_printed) / np.abs(self.Xi_printed)
        e[self.Xi_printed == 0] = np.nan
        return e

    @property
    def max_rel_error(self) -> float:
        """Largest relative error of Xi_r against the printed non-zero entries."""
        return float(np.nanmax(self.rel_error))

    @property
    def worst_entry(self) -> tuple[int, int]:
        """(row, column), 0-based, of the printed non-zero entry with the largest relative error."""
        e = np.where(np.isfinite(self.rel_error), self.rel_error, -1.0)
        i, j = np.unravel_index(int(np.argmax(e)), e.shape)
        return int(i), int(j)

    @property
    def max_error_of_norm(self) -> float:
        """max |computed - printed| / max |printed| (covers the printed zeros)."""
        return float(np.abs(self.Xi - self.Xi_printed).max() / np.abs(self.Xi_printed).max())


def reduced_model(H: np.ndarray | None = None, **overrides: float) -> ReducedModel:
    """Analyse the numerical example: Xi_r, symmetry, implied inertias, spectra (SI).

    The printed Xi_r is data.

    Parameters
    ----------
    H : ndarray, optional
        The matrix H of the reduced model (default: the one reconstructed from the paper).
    **overrides : float
        Values of ``omega2_k`` [rad^2/s^2] and ``P_<name>`` (see PARAMS).

    Returns
    -------
    ReducedModel
    """
    v = resolve_overrides(_PARAM, overrides)
    H = reconstruct_h() if H is None else np.asarray(H, dtype=float)
    omega = np.array([v[f"omega2_{k + 1}"] for k in range(7)])
    P = np.array([v[f"P_{n}"] for n in REDUCED_NAMES])
    Xp = XI_R_PRINTED_TECH * G_N
    Xi = red.stiffness_from_modes(P, H, omega)
    P_impl = red.implied_inertias(Xp, H, omega)
    return ReducedModel(H=H, omega=omega, P=P, Xi_printed=Xp, Xi=Xi, P_implied=P_impl,
                        f_omega=red.omega_spectrum(omega), spec_printed=red.generalized_spectrum(Xp, P),
                        spec_implied=red.generalized_spectrum(Xp, P_impl),
                        spec_computed=red.generalized_spectrum(Xi, P))


def pair_stiffness_from_xi(Xi: np.ndarray, graph: mb.KinematicGraph | None = None) -> np.ndarray:
    """Azimuth pair stiffness of bodies 1..7 read off a stiffness matrix in the reduced
    ordering: the edge (parent, child) weight is -Xi[child, parent] (body 1's pair to the
    Earth: the residual row sum).  Raises if Xi is not the weighted Laplacian of the graph."""
    w, resid = _pair_weights(Xi, graph)
    if resid > 1e-9:
        raise ParameterError(f"Xi is not the weighted Laplacian of the kinematic graph "
                             f"(mismatch {resid:.3g} of its largest entry)")
    return w


def laplacian_residual(Xi: np.ndarray, graph: mb.KinematicGraph | None = None) -> float:
    """max |L(w) - (-Xi)| / max |Xi| with w the edge weights read off Xi (0: Xi is the weighted
    Laplacian of the kinematic graph)."""
    return _pair_weights(Xi, graph)[1]


# --------------------------------------------------------------------------- seven-body model
def bodies(inertias: str = "printed", **overrides: float) -> list[mb.Body]:
    """The seven bodies at zenith pointing (centres on the azimuth axis), SI units.

    ``inertias``: "printed" (P_r) or "implied" (those the printed Xi_r implies) as J_zz;
    the azimuth pair stiffnesses come from the printed Xi_r.
    """
    v = resolve_overrides(_PARAM, overrides)
    if inertias == "printed":
        Jz = np.array([v[f"P_{n}"] for n in REDUCED_NAMES])
    elif inertias == "implied":
        Jz = reduced_model(**{k: x for k, x in overrides.items() if k.startswith("omega2_")}).P_implied
    else:
        raise ParameterError(f"inertias must be 'printed' or 'implied', got {inertias!r}")
    k_az = pair_stiffness_from_xi(XI_R_PRINTED_TECH * G_N)
    out, z_parent = [], {0: 0.0}
    for j, name in enumerate(BODY_NAMES, start=1):
        p = PARENTS[j - 1]
        m, z, J = v[f"m_{name}"], v[f"z_{name}"], Jz[REDUCED_INDEX[j]]
        Jt = v["tilt_ratio"] * J
        z_parent[j] = z
        kt = m * (2 * np.pi * v["f_translation"]) ** 2
        kr = Jt * (2 * np.pi * v["f_tilt"]) ** 2
        stiff = np.array([kt, kt, kt, kr, kr, k_az[j - 1]])
        mass_like = np.array([m, m, m, Jt, Jt, J])
        damp = 2 * v["zeta_pair"] * np.sqrt(stiff * mass_like)
        out.append(mb.Body(name, m, [Jt, Jt, J], (0.0, 0.0, z - z_parent[p]), stiffness=stiff, damping=damp))
    return out


def build(drive: str = "torque", gravity: bool = True, friction: bool = True, wind: bool = True,
          mobility: str = "full", inertias: str = "printed", **overrides: float) -> mb.Plant:
    """The seven-body RT-70 plant ``A(q) q'' + B q' = Q`` (seed 002, eqs 2-9): a
    ``workbench.multibody.Plant`` (not a ``Model``: 42 coordinates, nonlinear in q).

    Parameters
    ----------
    drive : {"torque", "backlash"}, optional
        "torque" (inputs M_Dv1 [N m], F_Dv2 [N]: the paper's U_C) or "backlash" (azimuth
        through a gear with backlash: inputs motor angle phi_m [rad] and rate [rad/s] on the
        load side, then F_Dv2).
    gravity, friction, wind : bool, optional
        Include S G_C; dry friction on alpha1 and y3; wind inputs (horizontal forces in E^0 on
        bodies 2, 3, 5, 6, 7 [N]).
    mobility : {"full", "azimuth"}, optional
        "full" (6 coordinates per pair, the paper) or "azimuth" (only alpha free, by the
        axis-mobility vectors f).
    inertias : str, optional
        See :func:`bodies`.
    **overrides : float
        Parameter values by name (see PARAMS).

    Returns
    -------
    workbench.multibody.Plant
        The plant.

    Raises
    ------
    ParameterError
        For an unknown option or parameter, or a bad value.
    """
    if drive not in ("torque", "backlash"):
        raise ParameterError(f"drive must be 'torque' or 'backlash', got {drive!r}")
    if mobility not in ("full", "azimuth"):
        raise ParameterError(f"mobility must be 'full' or 'azimuth', got {mobility!r}")
    v = resolve_overrides(_PARAM, overrides)
    bs = bodies(inertias, **overrides)
    if mobility == "azimuth":
        for b in bs:
            b.mobility = (0, 0, 0, 0, 0, 1)
    sysm = _system(bs, gravity)
    Q = sysm.elastic_force() + sysm.damping_force()
    if gravity:
        Q += sysm.gravity_force()
    names, syms = [], []
    a1 = sysm.index("alpha1")
    if drive == "torque":
        M1 = ca.SX.sym("M_Dv1")
        Q += sysm.wrench_force(1, ca.vertcat(0, 0, 0, 0, 0, M1))          # about the azimuth axis
        names.append("M_Dv1"), syms.append(M1)
    else:
        phi, wm = ca.SX.sym("phi_m"), ca.SX.sym("omega_m")
        tau = mb.backlash(phi - sysm.q[a1], wm - sysm.qd[a1], v["gear_stiffness"], v["backlash_gap"],
                          smoothing=v["backlash_smoothing"])
        Q += sysm.coordinate_force("alpha1", tau)
        names += ["phi_m", "omega_m"]
        syms += [phi, wm]
    if mobility == "full":
        F2 = ca.SX.sym("F_Dv2")
        Q += sysm.wrench_force(3, ca.vertcat(0, F2, 0, 0, 0, 0), reaction=True)
        names.append("F_Dv2"), syms.append(F2)
    if friction:
        Q += sysm.coordinate_force("alpha1", mb.dry_friction(sysm.qd[a1], v["friction_az"], v["friction_smoothing"]))
        if mobility == "full":
            y3 = sysm.index("y3")
            Q += sysm.coordinate_force("y3", mb.dry_friction(sysm.qd[y3], v["friction_el"],
                                                             v["friction_smoothing"]))
    if wind:
        for j in (2, 3, 5, 6, 7):      # W_C = [0 | W_2 | W_3 | 0 | W_5 | W_6 | W_7]
            wx, wy = ca.SX.sym(f"Wx{j}"), ca.SX.sym(f"Wy{j}")
            Q += sysm.wind_force(j, ca.vertcat(wx, wy, 0))
            names += [f"Wx{j}", f"Wy{j}"]
            syms += [wx, wy]
    plant = mb.Plant(sysm, Q, ca.vertcat(*syms), names,
                     energy=mb.total_energy(sysm, gravity=gravity))
    plant.parameters = v
    return plant


def pointing_configuration(plant: mb.Plant) -> np.ndarray:
    """Zenith pointing at the parameter ``azimuth``.

    The static equilibrium under gravity with alpha1 held (no force determines the free
    azimuth).

    Parameters
    ----------
    plant : workbench.multibody.Plant
        The telescope's multibody plant.

    Returns
    -------
    ndarray
        The generalised coordinates q0 [rad, m].
    """
    s = plant.system
    q0 = np.zeros(s.n)
    q0[s.index("alpha1")] = plant.parameters["azimuth"]
    return mb.static_equilibrium(plant, q0, fixed=["alpha1"])


def azimuth_names(plant: mb.Plant | None = None) -> list[str]:
    """The seven relative azimuth angles alpha1..alpha7."""
    return [f"alpha{j}" for j in range(1, 8)]


def azimuth_subspace_spectrum(plant: mb.Plant) -> tuple[mb.LinearisedPlant, mb.ModalResult, float]:
    """Linearise at the pointing configuration; modes of the alpha coordinates and their coupling.

    Parameters
    ----------
    plant : workbench.multibody.Plant
        The telescope's multibody plant.

    Returns
    -------
    lin : LinearisedPlant
        The linearisation at :func:`pointing_configuration`.
    modes : ModalResult
        The modes of the seven azimuth angles alone.
    coupling : float
        Their coupling with the other 35 coordinates.
    """
    lin = mb.linearise(plant, pointing_configuration(plant))
    names = azimuth_names(plant)
    return lin, lin.restrict(names).modes(), lin.coupling(names)


# --------------------------------------------------------------------------- private functions
#: symbolic systems by their bodies' data and gravity (the variants of one structure -- friction,
#: wind, drive -- differ only in their forces and share the system), a few recent ones
_SYSTEMS = BoundedCache(8)


def _system(bs: list[mb.Body], gravity: bool) -> mb.MultibodySystem:
    """The MultibodySystem of the bodies ``bs`` on the RT-70 graph, built once per bodies' data."""
    key = (bool(gravity), tuple((b.name, b.mass, b.inertia.tobytes(), b.offset.tobytes(), b.mobility,
                                 b.stiffness.tobytes(), b.damping.tobytes()) for b in bs))
    return _SYSTEMS.get(key, lambda: mb.MultibodySystem(mb.KinematicGraph(PARENTS, BODY_NAMES, "earth"), bs,
                                                        gravity=(0.0, 0.0, -G_N) if gravity else (0.0, 0.0, 0.0)))


def _pair_weights(Xi: np.ndarray, graph: mb.KinematicGraph | None) -> tuple[np.ndarray, float]:
    g = graph or mb.KinematicGraph(PARENTS, BODY_NAMES, "earth")
    idx = [REDUCED_INDEX[j] for j in range(1, 8)]
    K = -np.asarray(Xi, dtype=float)[np.ix_(idx, idx)]      # body order, positive definite form
    w = np.zeros(7)
    for p, j in g.edges():
        w[j - 1] = -K[j - 1, p - 1] if p else K[0, 0] - sum(-K[0, c - 1] for c in g.children(1))
    scale = np.abs(K).max()
    return w, float(np.abs(g.laplacian(w) - K).max() / scale)
