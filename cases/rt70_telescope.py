"""RT-70 radio telescope: reduced FE model and seven-body symbolic multibody model (seed 002, sec. 3, eqs 1-9).

The paper reduces the finite-element model of the 70 m fully rotating radio telescope
(RT-70, Suffa) to seven azimuth angles: Omega_r (squared eigenfrequencies), the 7x7
modal matrix H_r and the inertias P_r give the stiffness matrix Xi_r = P_r H_r Omega_r
H_r^-1 (a printed table) and the spectrum f'. It then builds a seven-body symbolic model
(pairs of six coordinates, elementary rotations, L_C, S, A(q) = S Theta S^T, B(q, q'),
forces -C q, -D q', S G_C, S U_C, wind, friction, backlash).

Readings chosen (each is a row of "Seed claims vs workbench"; the printed data, the
parameters and the plant builder live in the private package ``cases._rt70``, shared
with ``rt70_pointing``):
* H_r rows 3-7 came through the extraction with the leading "0" of a number glued to
  the end of the previous one ("-0.21940 .1078" = -0.2194, 0.1078); every "0 ." is
  split that way, which gives 7 entries per row and unit column norms.
* P_r is in technical units (kgf m s^2/rad) and Xi_r in kgf m/rad; both are converted
  to SI with g_n.  The empty cell of the printed Xi_r (row 7, column 6) is 0.
* The azimuth drive torque M_Dv1, printed as the 4th component of U_1 (x moment),
  acts about the azimuth axis z (6th component); the elevation drive force F_Dv2 on
  the counterbalance is a drive mounted on the base (reaction on body 2).
* "L_6^1 = L_2^1 L_6^2 L_7^2 = L_6^2 L_7^6" is two formulas: L_6^1 = L_2^1 L_6^2 and
  L_7^2 = L_6^2 L_7^6; eq. (7)'s "V_C = S^T q'" is V_C^0 = S^T q'.
* The pointing configuration is zenith pointing: all centres of mass lie on the azimuth
  axis; masses, heights and the 36 non-azimuth pair stiffnesses are not in the paper
  and are assumed (marked "assumed" in the parameter table).
"""
from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from cases import _rt70
from cases._rt70 import (BODY_NAMES, F_PRINTED, G_N, H_R_EXTRACTED, P_R_PRINTED_TECH, PARAMS, REDUCED_NAMES,
                         TECH_STIFFNESS, azimuth_subspace_spectrum, pointing_configuration,
                         reduced_model)
from workbench import multibody as mb
from workbench import fe_reduced as red
from workbench.report import figures
from workbench.report.claims import Claim

__all__ = ["TITLE", "PARAMS", "build", "random_configurations", "mass_matrix_checks", "free_simulation",
           "time_rhs", "backlash_start", "Results", "analyse", "claims", "report"]

TITLE = "RT-70 radio telescope: reduced model and seven-body symbolic model"
EXPECTED_SECONDS = 20   # run time hint (s): `workbench run all -j` starts the longest cases first

ARCSEC_PER_RAD = 206265.0
SIDEREAL_RATE = 15.0 / ARCSEC_PER_RAD     # rad/s, the motor's ramp in the backlash start (seed 002 sec. 1)
BACKLASH_ZETA = 0.02                      # pair damping ratio of the backlash-start variant
MASS_ORTHOGONALITY_TOL = 5e-3             # H printed to 4 digits: off-diagonals of H^T P H below this are round-off


def build(**overrides) -> mb.Plant:
    """The seven-body RT-70 plant (seed 002, eqs 2-9).

    A ``workbench.multibody.Plant``, not a ``Model`` (42 coordinates, nonlinear in q).

    Parameters
    ----------
    **overrides
        Keywords as :func:`cases._rt70.build` (``drive``, ``gravity``, ``friction``, ``wind``,
        ``mobility``, ``inertias``) and the parameters of PARAMS by name.

    Returns
    -------
    workbench.multibody.Plant
        The plant.
    """
    return _rt70.build(**overrides)


# --------------------------------------------------------------------------- checks
def random_configurations(n: int, dof: int, scale: float = 0.6, seed: int = 0) -> np.ndarray:
    """``n`` random configurations: angles and translations ~ N(0, scale^2).

    Parameters
    ----------
    n : int
        Number of configurations.
    dof : int
        Coordinates per configuration.
    scale : float, optional
        Standard deviation [rad, m].
    seed : int, optional
        Random seed.

    Returns
    -------
    ndarray
        n x dof.
    """
    return np.random.default_rng(seed).normal(scale=scale, size=(n, dof))


def mass_matrix_checks(plant: mb.Plant, configs: np.ndarray) -> dict:
    """Symmetry, smallest eigenvalue and the kinetic-energy identity of A(q) over configurations.

    Parameters
    ----------
    plant : workbench.multibody.Plant
        The seven-body plant of :func:`build`.
    configs : ndarray
        Configurations, one per row.

    Returns
    -------
    dict
        ``asymmetry``, ``min_eig_ratio``, ``kinetic_energy_rel_error`` (the worst over the
        configurations) and ``configurations``.
    """
    s = plant.system
    T_bodies = mb.kinetic_energy_bodies(s)
    f = ca.Function("chk", [s.q, s.qd], [s.A, s.kinetic_energy(), T_bodies])
    rng = np.random.default_rng(1)
    asym, min_eig, ke_err = 0.0, np.inf, 0.0
    for q in configs:
        qd = rng.normal(size=s.n)
        A, T1, T2 = f(q, qd)
        A = np.array(A)
        asym = max(asym, np.abs(A - A.T).max() / np.abs(A).max())
        ev = np.linalg.eigvalsh(0.5 * (A + A.T))
        min_eig = min(min_eig, ev.min() / ev.max())
        ke_err = max(ke_err, abs(float(T1) - float(T2)) / abs(float(T2)))
    return {"asymmetry": asym, "min_eig_ratio": min_eig, "kinetic_energy_rel_error": ke_err,
            "configurations": len(configs)}


def derivative_checks(plant: mb.Plant, configs: np.ndarray, seed: int = 5) -> dict:
    """The paper's derivative identities against independent routes (seed 002 eq. (9)).

    The S' chain (eq. 9) against automatic differentiation, B q' against Lagrange's
    d/dt dT/dq' - dT/dq, and S G_C against -dV_g/dq, each the maximum over ``configs``.

    Parameters
    ----------
    plant : workbench.multibody.Plant
        The telescope's multibody plant.
    configs : ndarray
        Configurations q at which to compare (one per row).
    seed : int
        Seed of the random velocities.

    Returns
    -------
    dict
        ``sdot_chain_vs_ad``, ``bias_vs_lagrange``, ``gravity_vs_potential``: largest
        differences.
    """
    s = plant.system
    f_chk = ca.Function("c2", [s.q, s.qd], [s.S_dot - s.sdot_ad(),
                        ca.mtimes(s.B, s.qd) - (ca.jtimes(ca.gradient(s.kinetic_energy(), s.qd), s.q, s.qd)
                                                - ca.gradient(s.kinetic_energy(), s.q)),
                        ca.mtimes(s.B, s.qd),
                        s.gravity_force() + ca.gradient(mb.gravity_potential(s), s.q), s.gravity_force()])
    rng = np.random.default_rng(seed)
    e_sdot = e_lag = e_grav = 0.0
    for q in configs:
        qd = rng.normal(size=s.n)
        d1, d2, bq, d3, gq = (np.array(x) for x in f_chk(q, qd))
        e_sdot = max(e_sdot, np.abs(d1).max())
        e_lag = max(e_lag, np.abs(d2).max() / np.abs(bq).max())
        e_grav = max(e_grav, np.abs(d3).max() / np.abs(gq).max())
    return {"sdot_chain_vs_ad": float(e_sdot), "bias_vs_lagrange": float(e_lag), "gravity_vs_potential": float(e_grav)}


def free_simulation(plant: mb.Plant, duration: float = 0.5, points: int = 101, seed: int = 3, form: str = "matrix"):
    """Free undamped motion from a perturbed pointing configuration (inputs zero).

    Non-stiff Adams/functional CVODES, so no Jacobian of the 84-state rhs is formed.

    Parameters
    ----------
    plant : workbench.multibody.Plant
        The seven-body plant of :func:`build`.
    duration : float, optional
        Length [s].
    points : int, optional
        Times recorded.
    seed : int, optional
        Seed of the perturbation.
    form : {"matrix", "vector"}, optional
        The form of the right-hand side (``workbench.multibody.Plant.rhs_function``; equal to
        rounding, "vector" builds its integrator about 3x faster).

    Returns
    -------
    SimulationResult
        The motion with its energy record.
    """
    rng = np.random.default_rng(seed)
    q0 = pointing_configuration(plant)
    dq = rng.normal(scale=1e-4, size=plant.n)
    qd0 = rng.normal(scale=1e-3, size=plant.n)
    return mb.simulate(plant, q0 + dq, qd0, np.linspace(0.0, duration, points), rtol=1e-10, atol=1e-12,
                       options={"linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"},
                       form=form)


def time_rhs(plant: mb.Plant, compile: bool = True, repeats: int = 200) -> dict:
    """Time one rhs evaluation: CasADi's virtual machine against generated (and compiled) C.

    Parameters
    ----------
    plant : workbench.multibody.Plant
        The seven-body plant of :func:`build`.
    compile : bool, optional
        Compile the generated C (False: time the generated code's fallback).
    repeats : int, optional
        Evaluations timed.

    Returns
    -------
    dict
        ``compiled``, ``reason``, ``compile_seconds``, ``cached``, ``vm_us`` and
        ``generated_us`` [microseconds per call], ``max_abs_difference``.
    """
    fs = plant.functions()
    with tempfile.TemporaryDirectory() as tmp:
        gen = mb.load_generated(fs, "rt70_plant", tmp, flags=("-O1",), compile=compile)
        x = np.concatenate([pointing_configuration(plant), np.zeros(plant.n)]) + 1e-4
        u = np.zeros(plant.n_inputs)
        out = {"compiled": gen.compiled, "reason": gen.reason, "compile_seconds": gen.compile_seconds,
               "cached": gen.cached}
        for label, f in (("vm", fs[2]), ("generated", gen["rhs"])):
            f(x, u)
            t0 = time.perf_counter()
            for _ in range(repeats):
                f(x, u)
            out[f"{label}_us"] = (time.perf_counter() - t0) / repeats * 1e6
        out["max_abs_difference"] = float(np.abs(np.array(fs[2](x, u)) - np.array(gen["rhs"](x, u))).max())
    return out


@dataclass(kw_only=True)
class BacklashStart:
    """Sidereal-rate start of the 7-DOF azimuth variant through backlash and dry friction."""

    t: np.ndarray                 # s
    error: np.ndarray             # dish azimuth - motor angle [arcsec]
    mean_lag: float               # mean error over the last 2 s [arcsec]
    friction_over_mesh: float     # friction torque / mesh stiffness [arcsec]
    gap: float                    # backlash [arcsec]


def backlash_start(duration: float = 8.0, points: int = 801, **overrides: float) -> BacklashStart:
    """A sidereal-rate start through backlash and dry friction.

    The motor (load side) moves at the sidereal rate from rest; the main dish's absolute
    azimuth (chain 1-2-4-5) is compared with the motor angle.

    Parameters
    ----------
    duration : float, optional
        Length [s].
    points : int, optional
        Times recorded.
    **overrides : float
        Parameter values by name overriding the nominal ones of ``PARAMS`` [SI units].

    Returns
    -------
    BacklashStart
        The error history [arcsec] and its mean lag.
    """
    bl = build(**{**overrides, "drive": "backlash", "mobility": "azimuth", "wind": False,
                  "zeta_pair": BACKLASH_ZETA})
    t = np.linspace(0.0, duration, points)
    q0 = pointing_configuration(bl)
    a0 = q0[bl.system.index("alpha1")]
    res = mb.simulate(bl, q0, np.zeros(bl.n), t, u=lambda tt: [a0 + SIDEREAL_RATE * tt, SIDEREAL_RATE],
                      rtol=1e-8, atol=1e-12)
    md = [bl.system.index(f"alpha{j}") for j in (1, 2, 4, 5)]
    err = (res.q[:, md].sum(axis=1) - (a0 + SIDEREAL_RATE * t)) * ARCSEC_PER_RAD
    p = bl.parameters
    return BacklashStart(t=t, error=err, mean_lag=float(np.mean(err[t >= duration - 2.0])),
                         friction_over_mesh=p["friction_az"] / p["gear_stiffness"] * ARCSEC_PER_RAD,
                         gap=p["backlash_gap"] * ARCSEC_PER_RAD)


# --------------------------------------------------------------------------- analysis
@dataclass(kw_only=True)
class Results:
    """Numbers of the RT-70 reduced model and the seven-body model at one parameter point (SI)."""

    values: dict
    rm: _rt70.ReducedModel
    column_norms: np.ndarray
    m_printed: float              # max off-diagonal of H^T P H (normalised), printed P
    m_implied: float              # same, implied P
    m_flipped: float              # same, implied P and H(1,6) sign flipped
    asymmetry: float              # of the computed Xi
    asymmetry_implied: float      # of P_implied H Omega H^-1
    laplacian_residual: float     # printed Xi vs the weighted Laplacian of the graph
    k_az: np.ndarray              # pair stiffnesses from Xi [N m/rad]
    plant: mb.Plant
    mass: dict
    derivatives: dict
    sim: object                   # free undamped motion (SimResult with t, energy, energy_drift)
    lin_f: np.ndarray             # Hz, 42-DOF linearisation
    az_f: np.ndarray              # Hz, alpha subspace (printed P)
    az_f_implied: np.ndarray      # Hz, alpha subspace (implied P)
    az_modes: object              # ModalResult of the alpha subspace
    coupling: float
    backlash: BacklashStart
    timing: dict

    @property
    def spectrum_rel_diff(self) -> float:
        """max over modes 2-7 of |f_alpha-subspace / f_(Xi_r, P_r) - 1|."""
        f = self.rm.spec_printed.frequencies_hz
        return float(np.max(np.abs(self.az_f[1:] - f[1:]) / f[1:]))

    def summary(self) -> dict:
        """The case's keys of summary.json.

        Returns
        -------
        dict
            JSON-ready values in SI units, merged into ``summary.json``.
        """
        rm, mm, d = self.rm, self.mass, self.derivatives
        return {
            "natural_frequencies_hz": rm.f_omega,
            "printed_frequencies_hz": F_PRINTED,
            "generalized_frequencies_hz": rm.spec_printed.frequencies_hz,
            "generalized_frequencies_implied_hz": rm.spec_implied.frequencies_hz,
            "stiffness_matrix": rm.Xi,
            "stiffness_matrix_units": "N m/rad",
            "stiffness_max_rel_error": rm.max_rel_error,
            "stiffness_max_error_rel_to_max": rm.max_error_of_norm,
            "symmetric": bool(self.asymmetry < 1e-6),
            "asymmetry": self.asymmetry,
            "implied_inertias": rm.P_implied,
            "implied_inertias_units": "kg m^2/rad",
            "printed_inertias": rm.P,
            "h_reconstructed": rm.H,
            "h_mass_orthogonality_implied": self.m_implied,
            "multibody": {
                "dof": self.plant.n, "inputs": self.plant.input_names,
                "kinetic_energy_rel_error": mm["kinetic_energy_rel_error"],
                "mass_matrix_min_eig_ratio": mm["min_eig_ratio"],
                **d,
                "energy_drift": self.sim.energy_drift, "azimuth_coupling": self.coupling,
                "azimuth_subspace_hz": self.az_f, "azimuth_subspace_implied_hz": self.az_f_implied,
                "linearised_hz": self.lin_f,
                "backlash_mean_lag_arcsec": self.backlash.mean_lag,
                "rhs_timing_us": {k: self.timing[k] for k in ("vm_us", "generated_us")},
                "rhs_compiled": self.timing["compiled"],
            },
        }


def analyse(quick: bool = False, **overrides: float) -> Results:
    """The reduced model, the seven-body model's checks, its linearisation, the backlash start, the timing.

    The reduced model: H_r, Xi_r, P_r and the spectra; the timing: that of the generated code.

    Parameters
    ----------
    quick : bool, optional
        For tests: a 0.05 s free motion instead of 0.5 s (with the vector form of the
        right-hand side, equal to rounding, whose integrator is built faster) and the
        generated code timed without compiling it.
    **overrides : float
        Parameter values by name overriding the nominal ones of ``PARAMS`` [SI units].

    Returns
    -------
    Results
        The case's numbers.
    """
    rm = reduced_model(**{k: v for k, v in overrides.items() if k.startswith(("omega2_", "P_"))})
    H = rm.H
    Hflip = H.copy()
    Hflip[0, 5] = -Hflip[0, 5]
    plant = build(**overrides)
    configs = random_configurations(50, plant.n)
    sim = free_simulation(build(friction=False, wind=False, **overrides), duration=0.05 if quick else 0.5,
                          points=11 if quick else 101, form="vector" if quick else "matrix")
    lin, az_modes, coupling = azimuth_subspace_spectrum(build(friction=False, **overrides))
    _, az_i, _ = azimuth_subspace_spectrum(build(friction=False, inertias="implied", **overrides))
    return Results(
        values=dict(plant.parameters), rm=rm, column_norms=np.linalg.norm(H, axis=0),
        m_printed=red.mass_orthogonality(H, rm.P), m_implied=red.mass_orthogonality(H, rm.P_implied),
        m_flipped=red.mass_orthogonality(Hflip, rm.P_implied), asymmetry=red.asymmetry(rm.Xi),
        asymmetry_implied=red.asymmetry(red.stiffness_from_modes(rm.P_implied, H, rm.omega)),
        laplacian_residual=_rt70.laplacian_residual(rm.Xi_printed), k_az=_rt70.pair_stiffness_from_xi(rm.Xi_printed),
        plant=plant, mass=mass_matrix_checks(plant, configs), derivatives=derivative_checks(plant, configs[:10]),
        sim=sim, lin_f=lin.modes().frequencies_hz, az_f=az_modes.frequencies_hz, az_f_implied=az_i.frequencies_hz,
        az_modes=az_modes, coupling=coupling, backlash=backlash_start(**overrides),
        timing=time_rhs(plant, compile=not quick))


# --------------------------------------------------------------------------- claims
def claims(r: Results) -> list[Claim]:
    """Section 3's printed numbers and the symbolic model's identities, checked against the results.

    Parameters
    ----------
    r : Results
        The results of :func:`analyse`.

    Returns
    -------
    list of Claim
        The claims, each with its reference, the workbench's number and the comparison.
    """
    rm = r.rm
    i, j = rm.worst_entry
    k_f = int(np.argmax(np.abs(rm.f_omega[1:] / F_PRINTED[1:] - 1))) + 1
    k_s = int(np.argmax(np.abs(rm.spec_printed.frequencies_hz[1:] / F_PRINTED[1:] - 1))) + 1
    ratio = rm.P_implied / rm.P
    k_p = int(np.argmax(np.abs(ratio - 1)))
    k_n = int(np.argmax(np.abs(r.column_norms - 1)))
    k_a = int(np.argmax(np.abs(r.az_f[1:] / rm.spec_printed.frequencies_hz[1:] - 1))) + 1
    h16 = float(rm.H[0, 5])
    ident = max(r.mass["kinetic_energy_rel_error"], r.derivatives["bias_vs_lagrange"], r.sim.energy_drift)
    return [
        Claim("H_r_columns", f"H_r's columns are unit-normalised modes (column {k_n + 1}: the farthest from 1)",
              f"{_rt70.SRC}, H_r (rows 3-7 garbled in the extraction)", 1.0, float(r.column_norms[k_n]), "", "atol",
              5e-4, reading="every '0 .' is a leading zero glued to the previous number; reconstructed, the norms "
                            "are 1 to the printed four digits and column 1 is the rigid mode -1/sqrt(7)",
                            reference="paper"),
        Claim("H_r_mass_orthogonal", "H_r is mass-orthogonal (max off-diagonal of H^T P H, normalised) with the "
              f"printed H(1,6) = {h16:+.4f}", f"{_rt70.SRC}, H_r and P_r", 0.0, r.m_implied, "", "atol",
              MASS_ORTHOGONALITY_TOL,
              reading=f"with the inertias the printed Xi_r implies; H(1,6) = {-h16:+.4f} gives {r.m_flipped:.4f}: the "
                      "sign is probably a misprint; comparisons use the printed sign", reference="paper"),
        Claim("Xi_r_table", f"Xi_r = P_r H_r Omega_r H_r^-1 as printed (entry ({i + 1},{j + 1}), the largest "
              "relative error)", f"{_rt70.SRC}, Xi_r table", float(rm.Xi_printed[i, j] / TECH_STIFFNESS),
              float(rm.Xi[i, j] / TECH_STIFFNESS), "1e10 kgf m/rad", "rtol", 0.01,
              reading="P_r converted from kgf m s^2, Xi_r from kgf m/rad (g_n); blank cell (7,6) = 0; rows 3 and "
                      "7 are off by the ratio of implied to printed inertia", reference="paper"),
        Claim("Xi_r_symmetric", "Xi_r is a symmetric stiffness matrix (max|Xi - Xi^T| / max|Xi| of the computed one)",
              f"{_rt70.SRC}, Xi_r table", 0.0, r.asymmetry, "", "atol", 1e-6,
              reading="P H Omega H^-1 is symmetric only when H^T P H is diagonal", reference="paper"),
        Claim("P_r", f"the inertias P_r ({REDUCED_NAMES[k_p].replace('_', ' ')}: the largest departure) are those "
              "of the printed Xi_r", f"{_rt70.SRC}, P_r", float(P_R_PRINTED_TECH[k_p] / 1e7),
              float(rm.P_implied[k_p] / G_N / 1e7), "1e7 kgf m s^2/rad", "rtol", 0.01,
              reading="implied by the printed Xi_r: row-wise least squares of Xi = diag(p) H Omega H^-1; "
                      "confirmed by the mass-orthogonality of H", reference="paper"),
        Claim("f_from_Omega", f"f' from Omega_r (mode {k_f + 1}, the largest difference)", f"{_rt70.SRC}, f'",
              float(F_PRINTED[k_f]), float(rm.f_omega[k_f]), "Hz", "rtol", 2e-3,
              reading="Omega_r printed to 3 digits (0.062 is 0.0618 rounded)", reference="paper"),
        Claim("f_from_Xi_P", f"the spectrum of Xi_r x = -w^2 P_r x is f' (mode {k_s + 1}, the largest difference)",
              f"{_rt70.SRC}, f' (implicitly)", float(F_PRINTED[k_s]), float(rm.spec_printed.frequencies_hz[k_s]),
              "Hz", "rtol", 0.01,
              reading="with the implied P the spectrum is [" + " ".join(f"{x:.4f}" for x in
                                                                          rm.spec_implied.frequencies_hz) + "] Hz",
                                                                          reference="paper"),
        Claim("Xi_r_graph", "Xi_r's pattern is the kinematic graph of L_C (max|Laplacian(w) + Xi| / max|Xi|)",
              f"{_rt70.SRC}, eq. (6) and the Xi_r table", 0.0, r.laplacian_residual, "", "atol", 1e-9,
              reading="pair stiffnesses read off as the edge weights of the tree", reference="paper"),
        Claim("L_C_composition", "L_6^1 = L_2^1 L_6^2 L_7^2 = L_6^2 L_7^6", f"{_rt70.SRC}, after eq. (6)",
              "L_6^1 = L_2^1 L_6^2 L_7^2 = L_6^2 L_7^6", "L_6^1 = L_2^1 L_6^2; L_7^2 = L_6^2 L_7^6",
              comparison="reading", reading="a lost comma", reference="paper"),
        Claim("eq7", "V_C = S^T q'", f"{_rt70.SRC}, eq. (7)", "V_C = S^T q'", "V_C^0 = S^T q'", comparison="reading",
              reading="V_C = M_C q' by eq. (5); S^T q' gives V_C^0", reference="paper"),
        Claim("U_1_azimuth", "the azimuth drive U_1 = [0 0 0 M_Dv1 0 0] (x moment)", f"{_rt70.SRC}, U_C",
              "x moment", "moment about z (azimuth axis)", comparison="reading",
              reading="alpha (about z) is the azimuth angle; an x moment would tilt the platform", reference="paper"),
        Claim("U_3_elevation", "the elevation drive U_3 = [0 F_Dv2 0 0 0 0] acts on body 3 only", f"{_rt70.SRC}, U_C",
              "on body 3 only", "with reaction on the base", comparison="reading",
              reading="a drive mounted on the base; without reaction it would push the whole telescope",
              reference="paper"),
        Claim("eq9_identities", "A(q) = S Theta S^T and B(q, q') of eq. (9) (the largest of: kinetic-energy "
              "identity, B q' vs Lagrange, energy drift of a free motion)", f"{_rt70.SRC}, eqs (8)-(9)", 0.0,
              float(ident), "", "atol", 1e-10,
              reading="S' by the paper's chain equals AD; the energy drift is that of CVODES at rtol 1e-10 over 0.5 s",
              reference="self-check"),
        Claim("seven_body_spectrum", f"the seven-body model reproduces the reduced (Xi_r, P_r) spectrum (mode "
              f"{k_a + 1}, the largest difference)", f"{_rt70.SRC}, f'", float(rm.spec_printed.frequencies_hz[k_a]),
              float(r.az_f[k_a]), "Hz", "rtol", 1e-9,
              reading="zenith pointing, alpha subspace of the linearisation; the reduced (Xi_r, P_r) spectrum itself "
                      "differs from f' (claim f_from_Xi_P)", reference="self-check"),
    ]


# --------------------------------------------------------------------------- report
def report(r: Results, rep, sections) -> None:
    """Layout: reduced model (H_r, Xi_r, P_r, spectra), seven-body model, checks, linearisation,
    backlash, code generation.

    Parameters
    ----------
    r : Results
        The case's results.
    rep : workbench.report.Report
        The report being written.
    sections : workbench.report.sections.SectionBlocks
        Unused: the case has no sections.
    """
    _report_reduced(r, rep)
    _report_spectra(r, rep)
    _report_seven_body(r, rep)
    _report_linearised(r, rep)


def _report_reduced(r: Results, rep) -> None:
    """Section 3's reduced model: the printed data, the reconstructed H_r, Xi_r against the print."""
    rm = r.rm
    H = rm.H
    rep.heading("The reduced model (section 3)")
    rep.text("Printed data: $\\Omega_r = -1000\\,\\mathrm{diag}(0, 0.062, 0.362, 0.511, 0.562, 0.695, 4.147)$ "
             "1/s², $P_r = 10^7\\,[" + ", ".join(f"{x / 1e7:.4g}" for x in P_R_PRINTED_TECH) + "]$ kgf m s²/rad "
             f"(converted to SI with $g_n$ = {G_N} m/s²), physical coordinates "
             "$\\alpha = [\\alpha_{pl}, \\alpha_{bas}, \\alpha_{bmd}, \\alpha_{md}, \\alpha_{gir}, "
             "\\alpha_{cr}, \\alpha_{cb}]$ (azimuth angles).")
    rep.params([p for p in PARAMS if p.source.startswith("seed")], "parameters from the paper (SI)")
    rep.heading("Reconstruction of the garbled H_r", 3)
    rep.text("Rows 3-7 of $H_r$ came through the extraction with runs of digits glued together. "
             "Rule: every `0 .` is the leading zero of the next number moved to the end of the "
             "previous one (`-0.21940 .1078` = −0.2194, 0.1078); after that each row reads as "
             "seven numbers.")
    rep.table(["row", "extracted text", "reconstructed"],
              [[k + 1, f"`{row.replace(chr(9), ' ')}`", " ".join(f"{x:.4g}" for x in H[k])]
               for k, row in enumerate(H_R_EXTRACTED)], "H_r: extraction and reconstruction")
    rep.table(["check", "value", "expected"],
              [["column 2-norms", " ".join(f"{x:.4f}" for x in r.column_norms), "1 (unit-normalised modes)"],
               ["rigid-body column", f"all {H[0, 0]:.4f}", f"-1/sqrt(7) = {-1 / np.sqrt(7):.4f}"],
               ["max off-diagonal of H^T H (normalised)", f"{np.abs(H.T @ H - np.diag(np.diag(H.T @ H))).max():.3f}",
                "not 0: modes are not Euclidean-orthogonal"],
               ["max off-diag of H^T P H, printed P", f"{r.m_printed:.3f}", "0 for modes of (Xi, P)"],
               ["max off-diag of H^T P H, implied P", f"{r.m_implied:.3f}", "0"],
               [f"same with H(1,6) = {-H[0, 5]:.4f}", f"{r.m_flipped:.4f}", "0"]],
              "checks of the reconstruction")
    rep.text(f"The column norms are 1 to the printed four digits and the first column is the "
             f"rigid-body mode, so the reconstruction is consistent. With the inertias implied by "
             f"the printed stiffness table (below) the columns are mass-orthogonal to "
             f"{r.m_implied:.3f}, the residue sitting almost entirely in column 6; flipping the sign of the "
             f"(not garbled) entry H(1,6) = {H[0, 5]:.4f} brings it to {r.m_flipped:.4f}: that sign is "
             f"probably a misprint. We keep the printed sign for the comparisons below.")

    rep.heading("Stiffness matrix Xi_r = P_r H_r Omega_r H_r^-1", 3)
    rep.equation(r"\Xi_r = P_r H_r \Omega_r H_r^{-1}, \qquad P_r \ddot\xi = \Xi_r \xi")
    rows = []
    for i in range(7):
        for j in range(7):
            p, c = rm.Xi_printed[i, j] / TECH_STIFFNESS, rm.Xi[i, j] / TECH_STIFFNESS
            e = rm.rel_error[i, j]
            rows.append([f"({i + 1},{j + 1})", f"{p:.4f}", f"{c:.4f}",
                         f"{e:.3g}" if np.isfinite(e) else f"abs {abs(c - p):.4f}"])
    rep.table(["entry", "printed [1e10 kgf m/rad]", "computed", "relative error"], rows,
              "Xi_r entry by entry (printed zeros: absolute difference)")
    rep.text(f"Largest relative error over the printed non-zero entries: **{rm.max_rel_error:.3g}**; "
             f"largest difference relative to max|Xi|: {rm.max_error_of_norm:.3g}. "
             f"The computed matrix is **not symmetric**: max|Xi - Xi^T| / max|Xi| = {r.asymmetry:.3g} "
             f"(a stiffness matrix must be symmetric; $P H \\Omega H^{{-1}}$ is symmetric only if "
             f"$H^T P H$ is diagonal). Rows 3 (main-dish base) and 7 (counterbalance) are off by "
             f"the factors {rm.P_implied[2] / rm.P[2]:.3f} and {rm.P_implied[6] / rm.P[6]:.3f}, "
             f"exactly the ratio of implied to used inertia; the other rows agree to a few per cent. "
             f"The printed table is a clean weighted Laplacian of the kinematic graph (zero row sums, "
             f"zeros off the graph's edges) while the computed one has small entries everywhere: "
             f"the paper's table was evidently cleaned (small entries zeroed, symmetrised).")
    rep.table(["body", "P used [1e7 kgf m s^2]", "implied by printed Xi_r", "ratio"],
              [[n, f"{rm.P[k] / G_N / 1e7:.4g}", f"{rm.P_implied[k] / G_N / 1e7:.4g}",
                f"{rm.P_implied[k] / rm.P[k]:.3f}"] for k, n in enumerate(REDUCED_NAMES)],
              "inertias implied by the printed stiffness table (row-wise least squares of "
              "Xi_printed = diag(p) H Omega H^-1)")
    rep.text(f"With the implied inertias the computed matrix is symmetric to {r.asymmetry_implied:.3g} "
             f"and the implied inertias make H mass-orthogonal (table above): the printed table was "
             f"computed with P_bmd ≈ {rm.P_implied[2] / G_N / 1e7:.3g}e7 and P_cb ≈ {rm.P_implied[6] / G_N / 1e7:.2g}e7, "
             f"not {P_R_PRINTED_TECH[2] / 1e7:.4g}e7 and {P_R_PRINTED_TECH[6] / 1e7:.4g}e7.")


def _report_spectra(r: Results, rep) -> None:
    """The spectra of the reduced model (printed, from Omega_r, from Xi_r and P_r) and its modes."""
    rm = r.rm
    H = rm.H
    cl = {c.id: c for c in claims(r)}
    rep.heading("Spectra", 3)
    rep.equation(r"f = \mathrm{sort}\left(\sqrt{\mathrm{diag}(-\Omega_r)}\right)/(2\pi), \qquad "
                 r"\Xi_r x = -\omega^2 P_r x")
    sp = {"printed f'": F_PRINTED, "from Omega_r": rm.f_omega,
          "Xi printed, P printed": rm.spec_printed.frequencies_hz,
          "Xi printed, P implied": rm.spec_implied.frequencies_hz,
          "Xi computed (sym.), P printed": rm.spec_computed.frequencies_hz}
    rep.table(["mode", *sp], [[k + 1, *(f"{f[k]:.4f}" for f in sp.values())] for k in range(7)],
              "natural frequencies [Hz]")
    c_f = cl["f_from_Omega"]
    rep.text(f"f from Omega_r matches f' to {abs(c_f.relative_error):.2g} ({c_f.workbench:.4f} vs {c_f.paper:.4f} Hz "
             f"at worst, because Omega_r is printed to 3 digits). The printed Xi_r with "
             f"the printed P_r gives modes up to {np.max(np.abs(rm.spec_printed.frequencies_hz[1:] / F_PRINTED[1:] - 1)):.1%} "
             f"away from f'; with the implied inertias the spectrum is back to "
             f"{np.max(np.abs(rm.spec_implied.frequencies_hz[1:] / F_PRINTED[1:] - 1)):.2%}.")
    with rep.axes("spectra", "natural frequencies of the reduced model by four routes", key=True, size=(7, 3.8)) as ax:
        figures.bars(ax, [f"mode {k}" for k in range(1, 8)], dict(list(sp.items())[:4]), ylabel="frequency",
                     yunit="Hz")
    V = rm.spec_implied.shapes
    with rep.axes("mode_shapes", "mode shapes 2-7: columns of H_r against the eigenvectors of (printed Xi_r, "
                  "implied P), unit 2-norm", nrows=2, ncols=3, size=(10, 5.5), sharey=True,
                  titles=[f"mode {k + 1}: {rm.f_omega[k]:.4g} Hz" for k in range(1, 7)]) as axes:
        x = np.arange(7)
        for k, ax in zip(range(1, 7), np.ravel(axes)):
            v = V[:, k] * np.sign(V[:, k] @ H[:, k])
            figures.curves(ax, x, {"H_r column (FE)": H[:, k], "printed Xi_r, implied P": v}, xlabel="",
                           ylabel="mode shape", styles={"H_r column (FE)": {"marker": "o"},
                                                        "printed Xi_r, implied P": {"marker": "x", "ls": "--"}},
                           legend=(k == 1))
            figures.category_ticks(ax, [n.replace("_", " ") for n in REDUCED_NAMES])
            figures.mark(ax, y=0.0, paper=False, color="0.8")


def _report_seven_body(r: Results, rep) -> None:
    """The seven-body symbolic model (eqs 2-9) and its checks."""
    rep.heading("The seven-body symbolic model (eqs 2-9)")
    rep.text("Elementary rotations (angles beta, theta, alpha about x, y, z, in that order), "
             "parallel displacement, pair transformation, Euler matrix (the paper's formalism, which "
             "`workbench.multibody` implements; the plant has no M, C, K of its own to render: A(q) and "
             "B(q, q') are checked below):")
    rep.equation(r"C^{1}(\beta)=\begin{bmatrix}1&0&0\\0&\cos\beta&-\sin\beta\\0&\sin\beta&\cos\beta\end{bmatrix},\;"
                 r"C^{2}(\theta)=\begin{bmatrix}\cos\theta&0&\sin\theta\\0&1&0\\-\sin\theta&0&\cos\theta\end{bmatrix},\;"
                 r"C^{3}(\alpha)=\begin{bmatrix}\cos\alpha&-\sin\alpha&0\\\sin\alpha&\cos\alpha&0\\0&0&1\end{bmatrix}")
    rep.equation(r"C^{jc}_j = C^1(\beta) C^2(\theta) C^3(\alpha),\quad "
                 r"T(r)=\begin{bmatrix}E&0\\\langle r\rangle&E\end{bmatrix},\quad "
                 r"\langle r\rangle=\begin{bmatrix}0&-z&y\\z&0&-x\\-y&x&0\end{bmatrix},\quad "
                 r"L^{jc}_j = T(r^j_{jc})\begin{bmatrix}C^{jc}_j&0\\0&C^{jc}_j\end{bmatrix}")
    rep.equation(r"\varepsilon = \left[C^{3T}(\alpha)C^{2T}(\theta)e_x \;\middle|\; C^{3T}(\alpha)e_y \;\middle|\; e_z\right],\quad "
                 r"M^{jc}_j=\begin{bmatrix}C^{jc,T}_j&0\\0&\varepsilon\end{bmatrix}\|f^j\|,\quad "
                 r"V^{jc,j}_j = M^{jc}_j \dot q^j_{jc}")
    rep.equation(r"L^i_j = T^i_{jc} L^{jc}_j,\quad L^i_k = L^i_j L^j_k,\quad V^0_C = L_C^T M_C \dot q_C = S^T\dot q_C,"
                 r"\quad S = M_C^T L_C")
    rep.equation(r"A(q) = S\Theta_C S^T,\quad B(q,\dot q) = S\Theta_C\dot S^T + S\Phi^0_C\Theta_C S^T,\quad "
                 r"\dot S = \dot M_C^T L_C + M_C^T \dot L_C,\quad \dot L^i_j = L^i_j\Phi^{i,j}_j")
    rep.equation(r"A\ddot q + B\dot q = -Cq - D\dot q + S G_C + S U_C + S W_C + Q_n,\quad "
                 r"\Phi=\begin{bmatrix}\langle\omega\rangle&0\\\langle v\rangle&\langle\omega\rangle\end{bmatrix}")
    g = r.plant.system.graph
    with rep.axes("kinematic_graph", "kinematic graph encoded by L_C: 0 Earth, " + ", ".join(
            f"{j} {n.replace('_', ' ')}" for j, n in enumerate(BODY_NAMES, start=1)), key=True, size=(7, 4.8)) as ax:
        g.plot(ax)
    pat = g.pattern()
    rep.table(["L_C row"] + [str(j) for j in range(1, 8)],
              [[i + 1] + [("E" if i == j else f"L^{i + 1}_{j + 1}") if pat[i, j] else "0" for j in range(7)]
               for i in range(7)], "block pattern of L_C from the graph (compare eq. 6)")
    rep.params([p for p in PARAMS if p.source.startswith("assumed")], "assumed parameters (not in the paper)")
    rep.table(["pair (parent-body)", "azimuth stiffness [N m/rad]", "from printed Xi_r [1e10 kgf m/rad]"],
              [[f"{g.parents[j - 1]}-{j} ({BODY_NAMES[j - 1]})", f"{r.k_az[j - 1]:.4g}",
                f"{r.k_az[j - 1] / TECH_STIFFNESS:.4f}"] for j in range(1, 8)],
              "pair stiffnesses chosen from Xi_r (the graph's edge weights)")
    rep.text(f"Model size: {r.plant.n} generalized coordinates, inputs {', '.join(r.plant.input_names)}. "
             "Drives: azimuth torque $M_{Dv1}$ about the azimuth axis on body 1, elevation force "
             "$F_{Dv2}$ along y on body 3 with its reaction on the base; dry friction "
             "(tanh-smoothed Coulomb) on alpha1 and y3; wind forces on bodies 2, 3, 5, 6, 7; the "
             "variant `build(drive='backlash')` drives alpha1 through a gear with backlash.")

    rep.heading("Checks of the symbolic model", 3)
    mm, d = r.mass, r.derivatives
    rep.table(["check", "result", "independent route"],
              [["kinetic energy 1/2 q'^T A q' vs sum of 1/2 V^T Theta V",
                f"max rel. error {mm['kinetic_energy_rel_error']:.2g} ({mm['configurations']} configurations)",
                "homogeneous-transform chain, v = R^T p', <w> = R^T R'"],
               ["A(q) symmetric positive definite",
                f"asymmetry {mm['asymmetry']:.2g}, min eig/max eig {mm['min_eig_ratio']:.3g}",
                f"numpy eigvalsh over {mm['configurations']} random configurations (angles ~ N(0, 0.6^2))"],
               ["S' chain (eq. 9) vs automatic differentiation", f"max abs difference {d['sdot_chain_vs_ad']:.2g}",
                "jtimes(S, q, q')"],
               ["B q' vs Lagrange's d/dt dT/dq' - dT/dq", f"max rel. difference {d['bias_vs_lagrange']:.2g}",
                "CasADi AD of T"],
               ["S G_C vs -dV_g/dq", f"max rel. difference {d['gravity_vs_potential']:.2g}",
                "potential from body heights"],
               ["energy of a free undamped motion (0.5 s, CVODES rtol 1e-10)",
                f"relative drift {r.sim.energy_drift:.2g}", "E = 1/2 q'^T A q' + 1/2 q^T C q + V_g"],
               ["azimuth coordinates decoupled at zenith pointing", f"max coupling in M, K {r.coupling:.2g}",
                "blocks of the linearisation"]],
              "checks that make the symbolic model trustworthy")
    with rep.axes("energy_drift", f"relative energy error of the free undamped {r.plant.n}-DOF motion",
                  size=(7, 3)) as ax:
        figures.curves(ax, r.sim.t, {"(E - E0)/|E0|": (r.sim.energy - r.sim.energy[0]) / abs(r.sim.energy[0])},
                       xlabel="t", xunit="s", ylabel="(E - E0)/|E0|", legend=False)


def _report_linearised(r: Results, rep) -> None:
    """The linearisation at pointing, the drives with friction and backlash, the generated code."""
    rm = r.rm
    rep.heading("Linearisation at the pointing configuration", 3)
    rep.text(f"Linearised at zenith pointing (static equilibrium under gravity, azimuth {r.values['azimuth']:g} rad "
             "held), $M\\,\\delta\\ddot q + D\\,\\delta\\dot q + K\\,\\delta q = B_u\\,\\delta u$ with "
             "$M = A(q_0)$, $K = -\\partial Q/\\partial q$, $D = -\\partial Q/\\partial\\dot q$; the "
             "seven alpha coordinates form an invariant subspace.")
    f_red = rm.spec_printed.frequencies_hz
    rep.table(["mode", "printed f' [Hz]", "reduced: printed Xi_r, P_r", "7-body alpha subspace (P_r)",
               "rel. diff.", "7-body alpha subspace (implied P)"],
              [[k + 1, f"{F_PRINTED[k]:.4f}", f"{f_red[k]:.4f}", f"{r.az_f[k]:.4f}",
                f"{abs(r.az_f[k] - f_red[k]) / f_red[k]:.2g}" if f_red[k] > 0 else "-",
                f"{r.az_f_implied[k]:.4f}"] for k in range(7)],
              "azimuth spectrum of the linearised seven-body model")
    ff = r.lin_f
    az_idx = [int(np.argmin(np.abs(ff - f))) for f in r.az_f[1:]]
    n = np.arange(1, len(ff) + 1)
    az_only = np.full(len(ff), np.nan)
    az_only[az_idx] = ff[az_idx]
    with rep.axes("linearised_spectrum", f"spectrum of the {r.plant.n}-DOF linearisation at zenith pointing",
                  size=(7, 3.5)) as ax:
        figures.curves(ax, n, {f"all {len(ff)} modes": np.where(ff > 0, ff, np.nan), "azimuth modes": az_only},
                       xlabel="mode number", ylabel="frequency", yunit="Hz", logy=True,
                       styles={f"all {len(ff)} modes": {"ls": "none", "marker": "o", "ms": 4},
                               "azimuth modes": {"ls": "none", "marker": "x", "ms": 8, "color": "r"}})
    with rep.axes("azimuth_modes", "mode shapes of the seven-body model's azimuth subspace (relative pair "
                  "coordinates)", size=(7, 4), titles=["azimuth-subspace modes (relative pair angles α_j)"]) as ax:
        r.az_modes.plot(ax)

    rep.heading("Drives with dry friction and backlash", 3)
    b = r.backlash
    with rep.axes("backlash_tracking", f"sidereal-rate start through backlash ({b.gap:.3g} arcsec) and dry friction "
                  "(7-DOF azimuth variant, open-loop motor angle)", size=(7, 3.2)) as ax:
        figures.curves(ax, b.t, {"dish azimuth - motor": b.error}, xlabel="t", xunit="s",
                       ylabel="dish azimuth - motor", yunit="arcsec", legend=False)
    rep.text(f"The motor (load side) moves at {SIDEREAL_RATE * ARCSEC_PER_RAD:g} arcsec/s from rest (pair damping "
             f"ratio {BACKLASH_ZETA} here); the dish first waits for the gear to close the half gap and for the bearing "
             f"friction to break away, then oscillates about a lag; its mean over the last 2 s is {b.mean_lag:.3g} "
             f"arcsec (the gap is {b.gap:.3g} arcsec, friction torque / mesh stiffness = {b.friction_over_mesh:.2g} "
             f"arcsec). The closed loop is the case rt70_pointing.")

    rep.heading("Code generation", 3)
    tm = r.timing
    how = ((f"compiled with gcc -O1 in {tm['compile_seconds']:.1f} s"
            + (", loaded from the compiled-code cache" if tm.get("cached") else "")) if tm["compiled"]
           else f"not compiled: {tm['reason']}")
    rep.text(f"A(q), B(q,q') and the right-hand side are generated as C by CasADi's CodeGenerator ({how}). "
             f"One rhs evaluation from Python: CasADi virtual machine {tm['vm_us']:.0f} µs, generated "
             f"{tm['generated_us']:.0f} µs (difference {tm['max_abs_difference']:.2g}); "
             f"`benchmarks/rt70_rhs.py` times them side by side, batched.")


