"""RT-70 as a controlled plant: model reduction, state estimation and pointing accuracy (seed 002, secs 1, 4).

The paper's purpose (introduction, conclusion): estimate in real time the state components
that are not measured but decide the pointing accuracy (here: the main dish's and the
counter-reflector's azimuth angles, seen only through the drive-side encoder), with an
estimator whose order is a compromise between accuracy and size, and reach a modelled
pointing accuracy of a few arcsec while tracking at sidereal rate.

Readings chosen (each is a row of "Seed claims vs workbench"):
* Pointing configuration is the shared RT-70 model's zenith pointing (``cases._rt70``); the
  pointing angles are the paper's physical coordinates, the absolute azimuth angles of the
  main dish and counter-reflector (yaw of ``pose(j)``).  The on-sky error of an azimuth
  error is ``d_az cos(el)``, so the azimuth error is a conservative measure; the dish-axis
  tilt is reported beside it.
* The drive is a motor (load-side inertia ``J_motor``) acting on the platform through a
  gear with the structure's backlash and mesh stiffness; dry friction on the azimuth
  bearing; the encoder reads the platform angle alpha1.  At zenith the elevation drive and
  the horizontal wind forces do not reach the azimuth angles (coupling 0), so the pointing
  loop is SISO; the elevation force is held at 0 (axis held by its pair stiffness and
  friction).
* Wind: Davenport's spectrum of the along-wind gust speed; the gust torque about the
  azimuth axis (aerodynamic centre off the axis) ``rho C_Maz A D Vbar u'`` and drag
  ``rho C_D A Vbar u'`` on the main dish (quasi-steady, linearised about the mean
  wind, no aerodynamic admittance: conservative).  The mean-wind torque is constant and
  rejected by the estimated input disturbance (integral action); it is left out.
* The Kalman filter's measurement-noise intensity is ``encoder_noise^2 * encoder_sample_period``
  (an explicit encoder sample period, not the simulation step); the simulated noise is held
  over each encoder sample.  The low-order designs are stable only for this noise level (the
  filter bandwidth it sets): the report gives each order's stability at half and double noise.
* Primary pointing statistic: the stationary RMS of the linear closed loop from the PSD
  integral with Davenport's spectrum; the nonlinear runs start from the linear loop's state
  after a preload under the same gust and are given as mean and min-max over seeds.
* The elevation-drive friction uses a smoothing velocity of 1 mm/s (the structure smooths
  both at 1e-5, which makes the 84-state right-hand side stiff at 7.5e4 1/s); below it the
  friction acts as a damper of F/v_s, the axis being at rest.
"""
from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import numpy as np

from workbench.analysis import frequency_response
from tqdm.auto import tqdm
from workbench.memo import BoundedCache
from workbench.report import figures
from workbench.report.claims import Claim

from ._design import (PointingController, design, hinf_error, modal_ranking, modal_truncated, noise_robustness,
                      pointing_rms, tracking_error_linear, truncation_errors)
from ._nonlinear import PointingRun, gust_speed, linear_preload, simulate
from ._plant import ARCSEC, OWN_PARAMS, SRC, STRUCTURE_PARAMS, PointingPlant, build_plant

__all__ = ["TITLE", "PARAMS", "ARCSEC", "FLEX_ORDERS", "build", "PointingPlant", "PointingController", "PointingRun",
           "design", "pointing_rms", "noise_robustness", "tracking_error_linear", "truncation_errors", "modal_ranking",
           "modal_truncated", "simulate", "gust_speed", "linear_preload", "Results", "analyse", "claims", "report"]

TITLE = "RT-70 as a controlled plant: model reduction, state estimation and pointing accuracy"
EXPECTED_SECONDS = 30   # run time hint (s): `workbench run all -j` starts the longest cases first

#: this case's parameters, then the structure's (cases._rt70; its zeta_pair is zeta_structure here)
PARAMS = OWN_PARAMS + STRUCTURE_PARAMS

#: the paper's number that the claims check (seed 002 sec. 4: the modelled pointing accuracy), written once
CLAIMS = {"pointing_accuracy_arcsec": 4.0}
PAPER_ACCURACY = CLAIMS["pointing_accuracy_arcsec"]     # arcsec
#: balanced states of the flexible part kept by the estimators of the compromise
FLEX_ORDERS = (0, 2, 4, 6, 8, 10, 14)
QUICK_ORDERS = (0, 14)
#: quick mode: the wind runs end this long after the settle [s] (the runs without wind keep their
#: length: the order-0 backlash limit cycle needs about 1.5 s to build up)
QUICK_WIND_WINDOW = 0.5
#: orders whose nonlinear wind runs are repeated over all SEEDS (the others: SEEDS[0]; run-time budget)
MULTI_SEED_ORDERS = (0, 6, 14)
SEEDS = (1, 2, 3)
W_GRID = (0.05, 2000.0)   # rad/s, the reduction error grid
#: log-spaced points of the stationary-RMS (PSD) quadrature over gust_f_min..gust_f_max: against
#: 4000 points the RMS of every order moves by < 1e-7 relative (9e-8 measured; 1000 points: 2.3e-7)
PSD_POINTS = 1500


def build(**overrides: float) -> PointingPlant:
    """The RT-70 pointing plant.

    A :class:`PointingPlant` holding the nonlinear ``workbench.multibody.Plant`` (the shared
    seven-body model with the dish wind moment and friction; not a ``Model``) and its linear
    design model (motor on the engaged gear).

    Parameters
    ----------
    **overrides : float
        Parameter values by name overriding the nominal ones of ``PARAMS`` [SI units].

    Returns
    -------
    PointingPlant
        The plant.
    """
    return build_plant(**overrides)


# --------------------------------------------------------------------------- analysis
@dataclass(kw_only=True)
class Results:
    """Numbers of the RT-70 pointing study at one parameter point (arcsec, MN m, SI otherwise)."""

    plant: PointingPlant
    orders: tuple
    hsv: np.ndarray                      # Hankel singular values of the stable part (minimal realisation)
    n_hsv_total: int
    truncation: list[dict]
    modal: tuple                         # (split, modal form, ranked reachable modes, weights)
    modal_rows: list                     # (modes kept, order, modal H-inf error, balanced error, BT bound)
    responses: tuple                     # (f [Hz], {label: |dish az / motor torque|})
    ctrls: dict[int, PointingController]
    max_re: dict[int, float]
    robust: dict[int, dict]              # r -> {factor: max Re}
    psd: dict[int, dict | None]
    kalman_std: dict[int, float]
    t_lin: np.ndarray
    e_lin: np.ndarray
    runs: dict[int, list[PointingRun]]
    calm: dict[int, PointingRun]
    seeds: dict[int, tuple]
    seconds: float

    @property
    def stable(self) -> dict[int, bool]:
        """Per balanced order r: the full linear closed loop is stable."""
        return {r: v < 0 for r, v in self.max_re.items()}

    def robust_ok(self, r: int) -> bool:
        """True if the order-``r`` design stays stable with half and double the encoder noise.

        Parameters
        ----------
        r : int
            The balanced order of the flexible part.

        Returns
        -------
        bool
            Whether the full linear loop stays stable at both noise factors.
        """
        return all(v < 0 for v in self.robust[r].values())

    @property
    def limit_cycle_orders(self) -> list[int]:
        """Estimator orders in a backlash limit cycle without wind."""
        return [self.ctrls[r].n_estimator for r in self.calm if self.calm[r].rattles]

    @property
    def recommended(self) -> int | None:
        """The smallest r stable at half and double the encoder noise and free of the limit cycle."""
        clean = [r for r in self.calm if not self.calm[r].rattles and self.robust_ok(r)]
        return min(clean) if clean else None

    def pointing_error(self) -> dict[str, dict]:
        """Per estimator order: stationary (linear PSD) and nonlinear statistics.

        Returns
        -------
        dict
            Estimator order -> RMS and peak errors [arcsec] (mean and range over the seeds), the
            stationary PSD values, the run without wind and the noise robustness.
        """
        pe = {}
        for r, runs in self.runs.items():
            rr = np.array([a.rms() for a in runs])
            pk = np.array([a.peak() for a in runs])
            cm, p = self.calm[r], self.psd[r]
            pe[str(self.ctrls[r].n_estimator)] = {
                "r": r, "rms": float(rr.mean()), "peak": float(pk.mean()),
                "rms_stationary_psd": p["total"], "rms_stationary_psd_wind": p["wind"],
                "rms_stationary_psd_noise": p["noise"],
                "rms_seed_min": float(rr.min()), "rms_seed_max": float(rr.max()),
                "peak_seed_min": float(pk.min()), "peak_seed_max": float(pk.max()),
                "seeds": [int(x) for x in self.seeds[r]],
                "rattles_in_wind": [a.rattles for a in runs],
                "no_wind": {"rms": cm.rms(), "peak": cm.peak(), "torque_std_Nm": cm.torque_std(),
                            "gear_gap_range_arcsec": list(cm.gap_range()), "rattles": cm.rattles},
                "robust_to_noise": {f"x{k:g}": bool(val < 0) for k, val in self.robust[r].items()}}
        return pe

    def best(self) -> dict | None:
        """The pointing-error entry with the smallest stationary RMS.

        Returns
        -------
        dict or None
            An entry of :meth:`pointing_error` (None if no run).
        """
        pe = self.pointing_error()
        return min(pe.values(), key=lambda d: d["rms_stationary_psd"]) if pe else None

    def summary(self) -> dict:
        """The case's keys of summary.json.

        Returns
        -------
        dict
            JSON-ready values in SI units, merged into ``summary.json``.
        """
        rec = self.recommended
        return {
            "pointing_error_arcsec": self.pointing_error(),
            "recommended_order": self.ctrls[rec].n_estimator if rec is not None else None,
            "limit_cycle_orders_no_wind": self.limit_cycle_orders,
            "hankel_singular_values": self.hsv,
            "hankel_singular_values_units": "arcsec per MN m (inputs motor torque, dish wind torque)",
            "truncation": self.truncation,
            "modal_ranking_hz": [float(self.modal[1].frequencies[k] / 2 / np.pi) for k in self.modal[2]],
            "closed_loop_stable": {str(self.ctrls[r].n_estimator): bool(s) for r, s in self.stable.items()},
            "linear_tracking_error_end_arcsec": float(abs(self.e_lin[-1])),
            "elevation_coupling": self.plant.coupling_elevation,
            "claim_arcsec": PAPER_ACCURACY,
            "seconds": self.seconds,
        }


def analyse(quick: bool = False, **overrides: float) -> Results:
    """The pointing study: reduced design models, LQG loops, linear and nonlinear checks.

    Reduce the design model (balanced and modal truncation), design the LQG pointing loops of
    increasing estimator order, check them on the full linear plant (stationary RMS, noise
    robustness, sidereal tracking) and on the nonlinear seven-body model (wind, friction,
    backlash, encoder noise).

    Parameters
    ----------
    quick : bool, optional
        For tests: orders r = 0 and 14 only, one seed, coarser frequency grids, the wind runs
        only ``QUICK_WIND_WINDOW`` s past the settle, the nonlinear runs on CasADi's virtual
        machine with the vector form of the right-hand side (equal to rounding; the full study
        compiles the matrix form once).
    **overrides : float
        Parameter values by name overriding the nominal ones of ``PARAMS`` [SI units].

    Returns
    -------
    Results
        The case's numbers.
    """
    t_start = time.perf_counter()
    P = build(**overrides)
    orders = QUICK_ORDERS if quick else FLEX_ORDERS
    hsv, n_hsv, errs, modal, mrows, wf, curves = _reduction(P, orders, 600 if quick else 3000, 500 if quick else 1500)
    ctrls = {r: design(P, r) for r in orders}
    max_re = {r: c.max_real_pole(P) for r, c in ctrls.items()}
    robust = {r: noise_robustness(P, r) for r in orders}
    psd = {r: pointing_rms(P, c, points=1000 if quick else PSD_POINTS) if max_re[r] < 0 else None
           for r, c in ctrls.items()}
    kstd = {r: float(np.sqrt((c.Cdish @ c.P[:-1, :-1] @ c.Cdish.T)[0, 0])) for r, c in ctrls.items()}
    t_lin, e_lin = tracking_error_linear(P, ctrls[orders[-1]])
    runs, calm, seeds = {}, {}, {}
    t_wind = min(P.values["duration"], P.values["settle"] + QUICK_WIND_WINDOW) if quick else None
    for r in tqdm(orders, desc="nonlinear runs per estimator order", disable=None, leave=False):
        if max_re[r] < 0:
            seeds[r] = SEEDS[:1] if quick or r not in MULTI_SEED_ORDERS else SEEDS
            runs[r] = [simulate(P, ctrls[r], seed=sd, duration=t_wind, generated=not quick) for sd in seeds[r]]
            calm[r] = simulate(P, ctrls[r], wind=False, generated=not quick)
    return Results(plant=P, orders=orders, hsv=hsv, n_hsv_total=n_hsv, truncation=errs,
                   modal=modal, modal_rows=mrows, responses=(wf / 2 / np.pi, curves), ctrls=ctrls,
                   max_re=max_re, robust=robust, psd=psd, kalman_std=kstd, t_lin=t_lin, e_lin=e_lin, runs=runs,
                   calm=calm, seeds=seeds, seconds=time.perf_counter() - t_start)


#: reductions of a design model (see _reduction), a few recent ones
_REDUCTIONS = BoundedCache(4)


def _reduction(P: PointingPlant, orders: tuple, npts: int, nwf: int) -> tuple:
    """Balanced and modal truncation of the design model: Hankel values, truncation errors on
    ``npts`` frequencies, the modal ranking and rows, the responses on ``nwf`` frequencies.

    They depend on the design model only (not on wind, noise or the controller's weights):
    remembered per (design model, orders, grids), returned as copies."""
    key = (P.design_key, tuple(orders), int(npts), int(nwf))
    return copy.deepcopy(_REDUCTIONS.get(key, lambda: _reduce(P, orders, npts, nwf)))


def _reduce(P: PointingPlant, orders: tuple, npts: int, nwf: int) -> tuple:
    """What :func:`_reduction` returns, computed."""
    bt_min = P.balanced(None)
    w = np.geomspace(*W_GRID, npts)
    errs = truncation_errors(P, orders, w=w)
    sp, mf, rank, wts = modal_ranking(P)
    reach = [k for k in rank if wts[k] > 1e-9 * wts.max()]
    S = P.scaled()
    G = frequency_response(S, w).response
    mrows = []
    for m in range(1, len(reach) + 1):
        Mm = modal_truncated(sp, mf, reach[:m])
        bt = P.balanced(Mm.nstates)
        mrows.append((m, Mm.nstates, hinf_error(G, frequency_response(Mm, w).response),
                      hinf_error(G, frequency_response(bt.reduced, w).response), bt.bound))
    wf = np.geomspace(0.5, 200, nwf)
    curves = {f"full ({S.nstates} states)": frequency_response(S, wf, output=1, input=0).magnitude}
    for r in (2, 6):
        curves[f"balanced, order {2 + r}"] = frequency_response(P.balanced(2 + r).reduced, wf, output=1,
                                                                input=0).magnitude
    for m in (1, 3):
        curves[f"modal, {m} mode(s)"] = frequency_response(modal_truncated(sp, mf, reach[:m]), wf, output=1,
                                                           input=0).magnitude
    return bt_min.hsv[:bt_min.r + 2], len(bt_min.hsv), errs, (sp, mf, reach, wts), mrows, wf, curves


# --------------------------------------------------------------------------- claims
def claims(r: Results) -> list[Claim]:
    """The paper's pointing claims (secs 1, 4) and the standard theory it relies on, checked.

    Parameters
    ----------
    r : Results
        The results of :func:`analyse`.

    Returns
    -------
    list of Claim
        The claims, each with its reference, the workbench's number and the comparison.
    """
    v = r.plant.values
    best = r.best()
    rec = r.recommended
    pe = r.pointing_error()
    rec_d = pe[str(r.ctrls[rec].n_estimator)] if rec is not None else None
    unrobust = [k for k in r.orders if r.stable[k] and r.robust[k][0.5] >= 0]
    bt_ok = [e["r"] for e in r.truncation if e["within_bound"]]
    last = r.truncation[-1]
    rate = v["sidereal_rate"] / ARCSEC
    return [
        Claim("pointing_accuracy", "modelled pointing accuracy (stationary RMS of the dish azimuth error under "
              "Davenport gusts, best estimator order)", f"{SRC} sec. 4", PAPER_ACCURACY,
              best["rms_stationary_psd"] if best else None, "arcsec", "le",
              reading=f"wind {v['wind_speed']:g} m/s, moment coefficient and tilt stiffnesses assumed; the error is "
                      "mostly quasi-static dish twist under slow gusts that the encoder-only estimator cannot see "
                      "(not tuned towards the paper's value)"
                      + (f"; nonlinear RMS {best['rms']:.3g} ({best['rms_seed_min']:.3g}-{best['rms_seed_max']:.3g}) "
                         "arcsec" if best else ""), reference="paper"),
        Claim("accuracy_required", "the accuracy must be about 1 arcsec (peak dish error without wind, recommended "
              "order)", f"{SRC} sec. 1", 1.0, rec_d["no_wind"]["peak"] if rec_d else None, "arcsec", "le",
              reading="friction and backlash alone are handled by the disturbance estimate, for the orders without "
                      "a limit cycle", reference="paper"),
        Claim("order_compromise", "the estimator order is a compromise between accuracy and size", f"{SRC} sec. 4",
              "qualitative", "stationary RMS " + "; ".join(f"order {k}: {d['rms_stationary_psd']:.3g} arcsec"
                                                          for k, d in pe.items()), comparison="reading",
              reading="the between-order differences of the wind error are small against the seed spread; what the "
                      "order decides here is stability margin and the backlash limit cycle. Low orders are stable "
                      "only because the encoder-noise intensity R_n keeps the Kalman filter's bandwidth low (not "
                      f"because the loop bandwidth is below the first flexible mode): with half the encoder noise "
                      f"r = {unrobust} become unstable on the full plant", reference="paper"),
        Claim("backlash_limit_cycle", "backlash limit cycle", f"{SRC} (not discussed)", "not discussed",
              f"without wind, estimator orders {r.limit_cycle_orders or 'none'} rattle through the "
              f"{r.plant.rt_values['backlash_gap'] / ARCSEC:.3g} arcsec backlash; recommended r = {rec}",
              comparison="reading", reading="limit cycle = gear deflection changes sign after the settle "
                                            "(friction + backlash + encoder noise)", reference="paper"),
        Claim("sidereal_tracking", f"tracking at the sidereal rate ({rate:g} arcsec/s) without steady error "
              f"(linear loop, |error| after {r.t_lin[-1]:g} s)", f"{SRC} sec. 1", 0.0, float(abs(r.e_lin[-1])),
              "arcsec", "atol", 1e-3, reading="rate feedforward through the rigid-body reference", reference="paper"),
        Claim("pointing_angles", "the pointing angles are angles about the azimuth axis", f"{SRC} sec. 4",
              "angles about the azimuth axis", "yaw of the dish and counter-reflector frames", comparison="reading",
              reading="at zenith pointing the azimuth error is not an on-sky error (on-sky = d_az cos(el), 0 at "
                      "el = 90 deg); the azimuth error is used as the conservative measure", reference="paper"),
        Claim("balanced_truncation_bounds", "every reduced design model lies within the balanced-truncation "
              "bounds sigma_{r+1} <= ||G - G_r|| <= 2 sum sigma_{>r} (orders r within)", "standard theory (Glover "
              "1984), used in sec. 4", list(r.orders), bt_ok, comparison="identity",
              reading="the rigid-body part is kept exactly; the error is that of the stable parts, so the double "
                      f"integrator's gain does not hide it. At r = {last['r']} error {last['hinf_error']:.2g} vs "
                      f"bound {last['bound']:.2g}: round-off of the stable part (tolerance {last['tolerance']:.2g}), "
                      "not a test of the bound", reference="self-check"),
    ]


# --------------------------------------------------------------------------- report
def report(r: Results, rep, sections) -> None:
    """Layout: plant, reduction, estimators and controller, the compromise, claims.

    Parameters
    ----------
    r : Results
        The case's results.
    rep : workbench.report.Report
        The report being written.
    sections : workbench.report.sections.SectionBlocks
        Unused: the case has no sections.
    """
    _report_plant(r, rep)
    _report_reduction(r, rep)
    _report_estimators(r, rep)
    _report_compromise(r, rep)


def _report_plant(r: Results, rep) -> None:
    """The plant, its inputs and outputs, and the case's parameters."""
    P, v = r.plant, r.plant.values
    rep.heading("Plant, inputs and outputs")
    rep.text(f"The shared seven-body RT-70 model at zenith pointing ({P.n_coordinates} coordinates, pair damping "
             f"ratio {v['zeta_structure']}), plus a wind moment about the azimuth axis on the main dish, dry "
             f"friction on the azimuth bearing and the elevation drive, and a motor (load-side inertia "
             f"{v['J_motor']:.3g} kg m²) driving the platform through the gear (mesh stiffness "
             f"{P.rt_values['gear_stiffness']:.3g} N m/rad, backlash {P.rt_values['backlash_gap'] / ARCSEC:.3g} arcsec). "
             f"Design model: the linearisation with the gear engaged, {P.A.shape[0]} states; inputs motor "
             f"torque and dish wind torque [MN m], outputs the azimuth encoder (platform angle alpha1), the "
             f"main dish's and counter-reflector's azimuth [arcsec]. The elevation drive and the horizontal "
             f"wind forces reach the pointing azimuths with a relative gain of {P.coupling_elevation:.1g} "
             f"at 1 Hz (decoupled at zenith), so the pointing loop is single-input.")
    rep.params(OWN_PARAMS, "parameters of this case (the structure's are those of rt70_telescope, "
                           "zeta_pair = zeta_structure)")


def _report_reduction(r: Results, rep) -> None:
    """Balanced and modal truncation: Hankel values, errors against their bounds, responses."""
    P = r.plant
    rep.heading("Model reduction: balanced and modal truncation")
    n_nz = int(np.sum(r.hsv > 1e-9 * r.hsv[0]))
    rep.text(f"Square-root balanced truncation (`workbench.model_reduction`, scipy only: python-control's "
             f"`balred`/`hsvd` need slycot). The rigid-body azimuth mode (double pole at 0) is split off by an "
             f"additive decomposition and kept; the stable part has {n_nz} non-zero Hankel singular values out "
             f"of {r.n_hsv_total} (the tilt and translation modes are neither reached by the drive nor seen in the "
             f"azimuth outputs). Bound: $\\sigma_{{r+1}} \\le \\|G - G_r\\|_\\infty \\le 2\\sum_{{i>r}}\\sigma_i$.")
    npts = len(r.responses[0])
    rep.table(["balanced states r", "model order", "sigma_{r+1}", "H-inf error of the stable parts (grid)",
               "bound 2 sum sigma_{>r}", "kept unstable part, rel. difference", "within bounds (+- 1e-8 max abs G_s)"],
              [[e["r"], e["order"], f"{e['lower_bound']:.4g}", f"{e['hinf_error']:.4g}", f"{e['bound']:.4g}",
                f"{e['unstable_diff']:.1g}", e["within_bound"]] for e in r.truncation],
              f"balanced truncation error (arcsec per MN m), grid {W_GRID[0]:g}-{W_GRID[1]:g} rad/s, between the "
              "stable parts (the rigid-body double integrator is kept exactly and compared separately)")
    bt_min = P.balanced(None)
    with rep.axes("hankel_singular_values", "Hankel singular values of the stable part of the design model "
                  "(arcsec per MN m)", key=True, size=(6.5, 3.5)) as ax:
        bt_min.plot_hsv(ax)
        figures.limits(ax, x=(0, bt_min.r + 3), y=(max(bt_min.hsv[bt_min.r - 1] / 10, 1e-6), bt_min.hsv[0] * 3))
    sp, mf, reach, wts = r.modal
    rep.table(["rank", "mode f [Hz]", "damping", "static weight drive -> pointing [arcsec/MN m]"],
              [[i + 1, f"{mf.frequencies[k] / 2 / np.pi:.4g}", f"{mf.damping[k]:.3f}", f"{wts[k]:.4g}"]
               for i, k in enumerate(reach)],
              "modes ranked the paper's way (rows of H for the pointing coordinates times the drive's "
              "participation); the other modes have weight < 1e-9 of the largest")
    rep.table(["modes kept", "order", "modal truncation H-inf error", "balanced truncation, same order", "BT bound"],
              [[m, n, f"{em:.4g}", f"{eb:.4g}", f"{b:.4g}"] for m, n, em, eb, b in r.modal_rows],
              "modal vs balanced truncation (arcsec per MN m)")
    f, curves = r.responses
    labels = list(curves)
    styles = {labels[0]: {"color": "k", "lw": 2}, **{k: {"ls": "--"} for k in labels[1:3]},
              **{k: {"ls": ":"} for k in labels[3:]}}
    with rep.axes("frequency_responses", "motor torque to main-dish azimuth: full and reduced models", key=True,
                  size=(7, 4)) as ax:
        figures.curves(ax, f, curves, xlabel="f", xunit="Hz", ylabel="|dish azimuth / motor torque|",
                       yunit="arcsec/MN m", logx=True, logy=True, styles=styles)


def _report_estimators(r: Results, rep) -> None:
    """The estimators of increasing order, the controller, the linear closed loop."""
    P, v = r.plant, r.plant.values
    rep.heading("Estimators of increasing order and the pointing controller")
    rep.text("For each order the design model is reduced by balanced truncation to 2 + r states, "
             "augmented with an input-disturbance state (estimator order 3 + r; "
             "`workbench.control.closed_loop.augment_input_disturbance`). Kalman filter from the "
             "encoder only: process noise = the gust torque (white, at the Davenport PSD level at "
             f"{v['kalman_wind_frequency']} Hz) and a random walk of the disturbance; sensor noise the "
             f"encoder's, intensity R_n = encoder_noise² x encoder_sample_period ({v['encoder_noise'] / ARCSEC:.2g} "
             f"arcsec RMS per {v['encoder_sample_period'] * 1e3:.3g} ms sample; independent of the simulation step). "
             "LQR (Bryson weights, identical for all orders) on the estimated dish pointing "
             "error; reference = the rigid-body sidereal ramp in the reduced coordinates (rate feedforward). "
             "Every Riccati solution is checked by workbench.control (residual, poles, routes); the closed loop with "
             "the full plant is `observer_closed_loop`.")
    rows = []
    for k, c in r.ctrls.items():
        rb = r.robust[k]
        rows.append([k, c.n_estimator, f"{c.regulator_residual:.1g}", f"{c.estimator_residual:.1g}",
                     f"{r.max_re[k]:.3g}", *(f"{'stable' if x < 0 else 'UNSTABLE'} ({x:.2g})" for x in rb.values()),
                     f"{r.kalman_std[k]:.3g}"])
    rep.table(["r", "estimator order", "LQR residual", "Kalman residual", "max Re pole, full linear loop [1/s]",
               "encoder noise x0.5 (redesigned): max Re", "encoder noise x2: max Re",
               "Kalman std of the dish estimate (design model) [arcsec]"], rows,
              f"designs and the closed loop with the FULL linear plant ({P.A.shape[0]} states); robustness: the "
              "design redone with half and double the encoder noise (R_n / 4, 4 R_n), the poles of the full loop")
    rep.text(f"Linear closed loop (full plant, no wind, no friction) started at rest under the sidereal ramp: "
             f"dish error {np.abs(r.e_lin).max():.3g} arcsec at most, {abs(r.e_lin[-1]):.2g} arcsec after "
             f"{r.t_lin[-1]:.0f} s.")


def _report_compromise(r: Results, rep) -> None:
    """The compromise: stationary linear RMS against the nonlinear seven-body runs."""
    P, v = r.plant, r.plant.values
    paper_acc = PAPER_ACCURACY
    rep.heading("The compromise: stationary linear RMS and the nonlinear seven-body model")
    multi = [k for k in r.seeds if len(r.seeds[k]) > 1]
    t_wind = float(next(iter(r.runs.values()))[0].t[-1]) if r.runs else v["duration"]   # shorter when quick
    calm_len = f"; {v['duration']:g} s without wind" if t_wind != v["duration"] else ""
    rep.text(f"Primary statistic: the stationary RMS of the dish azimuth error of the LINEAR closed loop (full "
             f"design model), from the PSD integral of |H(f)|² times Davenport's spectrum over "
             f"{v['gust_f_min']:g}-{v['gust_f_max']:g} Hz (`workbench.analysis.stationary_rms`), plus the encoder "
             f"noise's share (Lyapunov equation). Most of it is the quasi-static twist of the dish under slow gusts "
             f"(f S(f) peaks near 0.014 Hz), which no estimator order changes. The nonlinear runs ({t_wind:g} s, "
             f"statistics after {v['settle']:g} s{calm_len}) start from the linear closed loop's state after a "
             f"{v['preload']:g} s preload under the same gust (about 10 slow time constants), superposed on steady "
             f"tracking; a {t_wind - v['settle']:g} s window of a gust whose energy sits at periods of ~70 s "
             f"is one sample, so they are given as mean and min-max over seeds {list(SEEDS)} for orders r = "
             f"{multi} and seed {SEEDS[0]} for the others.")
    pe = r.pointing_error()
    rows, crow = [], []
    for k in r.orders:
        c = r.ctrls[k]
        if k not in r.runs:
            rows.append([k, c.n_estimator, "unstable"] + [""] * 5)
            continue
        d = pe[str(c.n_estimator)]
        span = f" ({d['rms_seed_min']:.3g}-{d['rms_seed_max']:.3g})" if len(d["seeds"]) > 1 else " (1 seed)"
        pspan = f" ({d['peak_seed_min']:.3g}-{d['peak_seed_max']:.3g})" if len(d["seeds"]) > 1 else ""
        rows.append([k, c.n_estimator, f"{d['rms_stationary_psd']:.3g}", f"{d['rms']:.3g}{span}",
                     f"{d['peak']:.3g}{pspan}", f"{np.mean([a.rms(a.cr_error) for a in r.runs[k]]):.3g}",
                     f"{np.mean([a.rms(a.estimate_error) for a in r.runs[k]]):.3g}",
                     sum(a.rattles for a in r.runs[k])])
        cm = r.calm[k]
        g = cm.gap_range()
        crow.append([k, c.n_estimator, f"{cm.rms():.3g}", f"{cm.peak():.3g}", f"{cm.torque_std():.3g}",
                     f"{g[0]:.3g} .. {g[1]:.3g}", "LIMIT CYCLE" if cm.rattles else "no",
                     "yes" if r.robust_ok(k) else "no"])
    rep.table(["r", "estimator order", "stationary RMS, linear PSD (primary)", "nonlinear RMS mean (min-max)",
               "nonlinear peak mean (min-max)", "CR RMS", "estimate error RMS", "runs with backlash crossing"], rows,
              f"dish azimuth pointing error [arcsec], wind {v['wind_speed']} m/s (Davenport), bearing friction, "
              f"{P.rt_values['backlash_gap'] / ARCSEC:.3g} arcsec backlash, encoder noise; paper: {paper_acc:g} arcsec")
    rep.table(["r", "estimator order", "dish RMS", "dish peak", "motor torque std [N m]",
               "gear deflection phi_m - alpha1 [arcsec]", "backlash limit cycle", "stable at x0.5 and x2 noise"], crow,
              f"no wind (friction, backlash, encoder noise), {v['settle']:g}-{v['duration']:g} s; gear in contact "
              f"beyond +-{P.rt_values['backlash_gap'] / ARCSEC / 2:.3g} arcsec, a limit cycle = the deflection "
              f"changes sign (crosses the backlash); torque_scale {v['torque_scale']:.3g} N m")
    rec = r.recommended
    top = max(r.runs) if r.runs else None
    rep.text(f"Estimator orders in a backlash limit cycle without wind: {r.limit_cycle_orders or 'none'}. Recommended: "
             f"the smallest order stable at half and double the encoder noise and free of the limit cycle: "
             + (f"r = {rec} (estimator order {r.ctrls[rec].n_estimator})." if rec is not None else "none.")
             + (f" The dish-axis tilt under the gust drag reaches {r.runs[top][0].tilt.max():.3g} arcsec; no azimuth "
                f"drive can correct it (it is set by the assumed tilt stiffnesses of the structure)."
                if top is not None else ""))
    if r.runs:
        ks = list(r.runs)
        ords = np.array([r.ctrls[k].n_estimator for k in ks], dtype=float)
        m = np.array([[np.mean([a.rms() for a in r.runs[k]]), min(a.rms() for a in r.runs[k]),
                       max(a.rms() for a in r.runs[k])] for k in ks])
        with rep.axes("compromise", "estimator order vs pointing error", key=True, size=(6.5, 3.8)) as ax:
            figures.curves(ax, ords, {"stationary RMS (linear PSD)": [r.psd[k]["total"] for k in ks],
                                      "nonlinear RMS, no wind": [r.calm[k].rms() for k in ks]},
                           xlabel="estimator order", ylabel="dish azimuth pointing error", yunit="arcsec", logy=True,
                           styles={"stationary RMS (linear PSD)": {"color": "k", "marker": "^"},
                                   "nonlinear RMS, no wind": {"marker": "s", "ls": "--"}})
            figures.error_bars(ax, ords, m[:, 0], m[:, 1], m[:, 2], label="nonlinear RMS, seed mean (min-max)")
            figures.mark(ax, y=paper_acc, label=f"paper: {paper_acc:g} arcsec")
        shown = ks[:: max(1, len(ks) // 3)]
        t = r.runs[shown[0]][0].t
        traces = {f"order {r.ctrls[k].n_estimator}": r.runs[k][0].dish_error for k in shown}
        traces[f"no wind, order {r.ctrls[top].n_estimator}"] = r.calm[top].dish_error[:t.size]
        with rep.axes("pointing_error", "dish azimuth pointing error in time (shaded: the settle, left out of the "
                      "statistics)", size=(7, 3.5)) as ax:
            figures.curves(ax, t, traces, xlabel="t", xunit="s", ylabel="azimuth pointing error", yunit="arcsec")
            figures.band(ax, 0.0, max(v["settle"], 1e-9), color="0.6", alpha=0.2)


