"""Saturated amplifier, current limit and compensator stroke: passive, clipped linear law and MPC.

The paper's servo law (eq. 4) drives the coil with u = K1 (u_bx - u_dp) = K1 Kdp ((K0 + 1) x1 - x3).
A real amplifier saturates: its output voltage is limited to |u| <= U_max and its current
limiter holds |i| <= I_max (when |i| would exceed I_max it lowers its voltage to hold the
current, a current loop of bandwidth w_ilim); the compensator's moving mass has a finite stroke
|x3 - x2| <= s_max (end stops: stiff bumpers of stiffness k_stop beyond s_max). The limits
U_max, I_max, s_max are parameters of the case. The study declares, on the library's
closed-loop layer (:mod:`workbench.control`):

* the plant: the case's Model with the coil ODE at K1 = 0 (the amplifier's voltage u as its
  control input, the force F on the machine as its disturbance), judged by the force R into the
  base and the machine's displacement x1, with the current i and the stroke x3 - x2 as limited
  signals; the amplifier is an :class:`~workbench.control.Actuator` (the voltage it applies is the
  command clipped to the range that keeps the current within I_max, then to +-U_max) and the end
  stops a nonlinear input of the state;
* the laws: ``passive`` (the amplifier off: u = 0, the coil closed through R, the case's K1 = 0);
  ``clipped_linear``: the paper's law at the case's operating point (K0 = 1000, half the critical
  K1), sampled at Ts and clipped by the amplifier; ``mpc``: an MPC whose stage cost is the
  force into the base R^2 plus rho_u u^2, the voltage limit as its input bound and the current
  and stroke as soft limits (exact L1 penalty), predicting with the linear plant (no limiter,
  no stops) and, like the law, without knowledge of the force on the machine;
* the loads: a harmonic force (amplitude and frequency sweeps, then removed: the free response
  after it shows a limit cycle or divergence) and a random force with a flat one-sided PSD S_F
  over [f_lo, f_hi].
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import control
import numpy as np

from workbench import Model, Param
from workbench.control import MPC, Actuator, LinearLaw, Plant, compare, simulate
from workbench.report import figures
from workbench.report.claims import Claim

from .model import K0_FIG6, force_response

__all__ = ["ORDER", "SETTINGS", "CONTROLLERS", "F_BAND", "law_gain", "make_plant", "clipped_law", "make_mpc",
           "harmonic_force", "random_force", "steady_state", "linear_region_amplitude", "ElectroSaturation", "study"]

ORDER = 30

SETTINGS = [
    Param("k_stop", 1e5, "N/m", "chosen: elastomer end-stop bumper", positive=True,
          description="end-stop stiffness beyond s_max"),
    Param("w_ilim", 1e4, "rad/s", "chosen: amplifier current-limit loop bandwidth (1.6 kHz)", positive=True,
          description="current limiter bandwidth"),
    Param("Ts", 1e-3, "s", "chosen: controller sample of the law and the MPC", positive=True,
          description="sampling period"),
    Param("N_mpc", 12, "", "chosen: 12 ms horizon (the soft constraints double the QP size)", positive=True,
          description="MPC horizon [steps]"),
    Param("rho_u", 1e-2, "N^2/V^2", "chosen: 1 V of input costs as much as 0.1 N of base force",
          positive=True, description="MPC effort weight"),
    Param("substeps", 10, "", "chosen: simulation grid Ts / 10 = 0.1 ms (RK4 through the limiter: w_ilim h = 1)",
          positive=True, description="grid points per sample"),
    Param("f_harm", 5.0, "Hz", "chosen: between the first-stage and the compensator modes", positive=True,
          description="frequency of the amplitude sweep"),
    Param("F_sweep", 3.0, "N", "chosen: above the clipped law's linear region", positive=True,
          description="force amplitude of the frequency sweep"),
    Param("S_F", 0.5, "N^2/Hz", "chosen: flat one-sided PSD, 1-50 Hz (4.95 N rms)", positive=True,
          description="random force PSD level"),
]
_S = {p.name: p.value for p in SETTINGS}
F_BAND = (1.0, 50.0)                     # Hz, band of the random force
CONTROLLERS = ("passive", "clipped_linear", "mpc")
LABELS = {"passive": "passive (amplifier off)", "clipped_linear": "linear law (K1, K0), clipped by the amplifier",
          "mpc": "MPC (base-force cost, limits as constraints)"}
_DECAY_OK = 1.0


def law_gain(model: Model, K0: float, K1: float) -> np.ndarray:
    """Row k of the linear law u = k x: K1 Kdp ((K0 + 1) x1 - x3) (seed 001 eq. (4)).

    Parameters
    ----------
    model : Model
        The isolator's model (its ``Kdp`` and state names).
    K0, K1 : float
        The law's gains (K0 dimensionless, K1 as in the model).

    Returns
    -------
    ndarray
        k, one entry per state [V per state unit].
    """
    v = model.values()
    k = np.zeros(model.n_states)
    names = model.state_names
    k[names.index("x1")] = K1 * v["Kdp"] * (K0 + 1.0)
    k[names.index("x3")] = -K1 * v["Kdp"]
    return k


def _statespace(model: Model, stops: bool):
    """The Model at K1 = 0 as a control.StateSpace with inputs u [V], F [N] (and the end-stop force
    F_stop [N] on m3, its reaction on m2), outputs R [N], x1 [m], i [A], stroke x3 - x2 [m]."""
    A0, B, C, D = model.numeric(K1=0.0, K0=0.0)
    A1, _, _, _ = model.numeric(K1=1.0, K0=0.0)
    names, v = model.state_names, model.values()
    ix1, ix2, ix3, iv2, iv3, ii = (names.index(n) for n in ("x1", "x2", "x3", "dx2", "dx3", "i"))
    b_u = -(A1 - A0)[:, ix3] / v["Kdp"]        # A(K1) = A0 + K1 b_u Kdp (x1 - x3) at K0 = 0
    cols, inputs = [b_u, B[:, 0]], ["u", "F"]
    if stops:
        e = np.zeros(len(names))
        e[iv3], e[iv2] = 1.0 / v["m3"], -1.0 / v["m2"]
        cols, inputs = cols + [e], inputs + ["F_stop"]
    Cy = np.zeros((4, len(names)))
    Cy[0] = C[model.output_names.index("R")]
    Cy[1, ix1], Cy[2, ii], Cy[3, ix3], Cy[3, ix2] = 1.0, 1.0, 1.0, -1.0
    return control.ss(A0, np.column_stack(cols), Cy, np.zeros((4, len(cols))), name="electrodynamic_amplifier",
                      states=names, inputs=inputs, outputs=["R", "x1", "i", "stroke"])


def make_plant(model: Model, limits: dict, settings: dict | None = None, *, nonlinear: bool = True) -> Plant:
    """The isolator with the amplifier's voltage and current limits and the end stops (``nonlinear``),
    or its linear part (the MPC's prediction model and the closed forms).

    Parameters
    ----------
    model : Model
        The case's model (its parameter values, overrides included).
    limits : dict
        ``U_max`` [V], ``I_max`` [A], ``s_max`` [m].
    settings : dict, optional
        Overrides of :data:`SETTINGS` (``k_stop``, ``w_ilim``).
    nonlinear : bool
        With the amplifier's limiter and the end stops.

    Returns
    -------
    Plant
    """
    s = {**_S, **(settings or {})}
    out = ["R", "x1", "i", "stroke"]
    if not nonlinear:
        return Plant(_statespace(model, False), control=["u"], disturbance=["F"], outputs=out)
    names, v = model.state_names, model.values()
    ix2, ix3, iv2, iv3, ii = (names.index(n) for n in ("x2", "x3", "dx2", "dx3", "i"))
    U, I, smax, L, Rc, Bl = limits["U_max"], limits["I_max"], limits["s_max"], v["L"], v["R"], v["Bl"]
    wl, ks = s["w_ilim"], s["k_stop"]

    def amplifier(c, x):
        """The voltage applied: the command held within what keeps |i| <= I_max (a current loop of
        bandwidth w_ilim), then within +-U_max."""
        vrel, i = x[iv3] - x[iv2], x[ii]
        hi = Rc * I + Bl * vrel + L * wl * (I - i)
        lo = -Rc * I + Bl * vrel - L * wl * (I + i)
        if isinstance(x, np.ndarray):   # a recorded point (every grid point of a run): no CasADi call
            return _fmin(_fmax(_fmin(_fmax(c, lo), hi), -U), U)
        return ca.fmin(ca.fmax(ca.fmin(ca.fmax(c, lo), hi), -U), U)

    def end_stops(x):
        """The bumpers' force on m3 [N] beyond the stroke s_max (its reaction on m2)."""
        st = x[ix3] - x[ix2]
        return -ks * (ca.fmax(st - smax, 0.0) + ca.fmin(st + smax, 0.0))
    amp = Actuator("u", amplifier, (-U, U), command="u_cmd", name="amplifier")
    return Plant(_statespace(model, True), control=["u"], disturbance=["F"], outputs=out, devices=[amp],
                 nonlinear={"F_stop": end_stops})


def clipped_law(model: Model, K0: float, K1: float, U_max: float | None, Ts: float | None = None) -> LinearLaw:
    """The paper's law u = K1 Kdp ((K0 + 1) x1 - x3) (seed 001 eq. (4)), its voltage clipped.

    Parameters
    ----------
    model : Model
        The isolator's model.
    K0, K1 : float
        The law's gains.
    U_max : float or None
        The voltage limit [V]: the law is clipped at +-U_max (None: unclipped).
    Ts : float, optional
        Sampling period [s] (default: the simulation's).

    Returns
    -------
    LinearLaw
    """
    return LinearLaw(-law_gain(model, K0, K1)[None, :], bounds={"u": (-U_max, U_max)} if U_max else None, Ts=Ts,
                     name="clipped_linear")


def make_mpc(linear: Plant, limits: dict, settings: dict | None = None) -> MPC:
    """The MPC on the linear plant: stage cost R^2 + rho_u u^2 per sample, DARE terminal cost,
    |u| <= U_max, soft |i| <= I_max and |x3 - x2| <= s_max, the machine's force not measured.

    Parameters
    ----------
    linear : Plant
        The plant's linear part (:func:`make_plant` with ``nonlinear=False``).
    limits : dict
        ``U_max`` [V], ``I_max`` [A], ``s_max`` [m].
    settings : dict, optional
        Overrides of :data:`SETTINGS` (``Ts``, ``N_mpc``, ``rho_u``).

    Returns
    -------
    MPC
    """
    s = {**_S, **(settings or {})}
    U, I, smax = (limits[k] for k in ("U_max", "I_max", "s_max"))
    return MPC(linear, Ts=s["Ts"], horizon=int(s["N_mpc"]), cost={"R": 1.0}, effort={"u": s["rho_u"]},
               bounds={"u": (-U, U)}, soft={"i": (-I, I), "stroke": (-smax, smax)}, measured=False, name="mpc")


def harmonic_force(F0: float, f: float, T: float | None = None):
    """F0 sin(2 pi f t) as a function of time.

    Parameters
    ----------
    F0 : float
        Amplitude [N].
    f : float
        Frequency [Hz].
    T : float, optional
        The force is zero from this time on [s] (default: never).

    Returns
    -------
    callable
        ``t`` [s] (scalar or array) -> force [N].
    """
    if T is None:
        return lambda t: F0 * np.sin(2 * np.pi * f * np.asarray(t))
    return lambda t: F0 * np.sin(2 * np.pi * f * np.asarray(t)) * (np.asarray(t) < T - 1e-12)


def random_force(S: float, band: tuple[float, float], T: float, dt: float, seed: int = 0):
    """Gaussian force with the flat one-sided PSD ``S`` on ``band``.

    Random phases, inverse FFT: rms = sqrt(S (f_hi - f_lo)) exactly for the realisation's
    amplitude spectrum.

    Parameters
    ----------
    S : float
        One-sided power spectral density [N^2/Hz].
    band : tuple of float
        ``(f_lo, f_hi)`` [Hz].
    T : float
        Length of the record [s].
    dt : float
        Grid step [s].
    seed : int
        Seed of the random phases.

    Returns
    -------
    t, F : ndarray
        The grid [s] (periodic: one sample past ``T``) and the force on it [N].
    """
    n = int(round(T / dt))
    f = np.fft.rfftfreq(n, dt)
    df = f[1] - f[0]
    sel = (f >= band[0]) & (f <= band[1])
    rng = np.random.default_rng(seed)
    X = np.zeros(f.size, complex)
    X[sel] = np.sqrt(S * df / 2) * np.exp(2j * np.pi * rng.random(sel.sum())) * n
    F = np.fft.irfft(X, n)
    return np.arange(n + 1) * dt, np.append(F, F[0])


def steady_state(linear: Plant, law: LinearLaw | None, F0: float, f: float, Ts: float, substeps: int) -> np.ndarray:
    """State at t = 0 of the unclipped sampled loop's steady response to F0 sin(2 pi f t).

    The start of the harmonic runs, so that the slow passive mode is not excited by the start.

    Parameters
    ----------
    linear : Plant
        The plant's linear part.
    law : LinearLaw or None
        The sampled law (None: the passive plant).
    F0 : float
        Force amplitude [N].
    f : float
        Forcing frequency [Hz].
    Ts : float
        Sampling period [s].
    substeps : int
        Integration steps per sample.

    Returns
    -------
    ndarray
        The state (the plant's order) at t = 0 [SI units].
    """
    law = law or LinearLaw(np.zeros((1, linear.n_states)))
    X, _ = law.harmonic(linear, [-1j * F0], 2 * np.pi * f, Ts, substeps)
    return X.real


def linear_region_amplitude(linear: Plant, law: LinearLaw, limits: dict, f: float, Ts: float,
                            substeps: int) -> dict[str, float]:
    """Force amplitude at which the unclipped sampled law's steady response first reaches each limit.

    |limit| over the phasor per newton of force (:meth:`LinearLaw.harmonic`) for the voltage,
    the current and the stroke.

    Parameters
    ----------
    linear : Plant
        The plant's linear part.
    law : LinearLaw
        The sampled law (unclipped).
    limits : dict
        ``U_max`` [V], ``I_max`` [A], ``s_max`` [m].
    f : float
        Forcing frequency [Hz].
    Ts : float
        Sampling period [s].
    substeps : int
        Integration steps per sample.

    Returns
    -------
    dict
        ``"voltage"``, ``"current"``, ``"stroke"`` and the smallest of them, ``"first"`` [N].
    """
    X, U = law.harmonic(linear, [1.0], 2 * np.pi * f, Ts, substeps)
    i, st = (abs(linear.signal(n).c @ X) for n in ("i", "stroke"))
    out = {"voltage": limits["U_max"] / abs(U[0]), "current": limits["I_max"] / i, "stroke": limits["s_max"] / st}
    out["first"] = min(out.values())
    return out


# --------------------------------------------------------------------------- study
@dataclass(kw_only=True)
class ElectroSaturation:
    """Saturation study of the electrodynamic isolator (SI units)."""

    limits: dict                                    # U_max [V], I_max [A], s_max [m]
    settings: dict
    K0: float
    K1: float
    K1_critical: float
    amplitudes: np.ndarray                          # N
    amp_rms: dict[str, np.ndarray]                  # ctrl -> transmitted force rms [N] per amplitude
    amp_decay: dict[str, np.ndarray]                # ctrl -> free-decay ratio per amplitude
    linear_decay: float                             # the same ratio of the unclipped linear loop
    decay_gap: float                                # s between the two windows of the decay ratio
    amp_i_max: dict[str, np.ndarray]                # A
    amp_stroke_max: dict[str, np.ndarray]           # m
    linear_limit_amplitude: float | None            # smallest grid amplitude where the clipped law hits a limit
    linear_region: dict                             # closed form: amplitude reaching each limit (linear loop)
    instability_amplitude: float | None             # smallest amplitude with a limit cycle / divergence
    mpc_unstable_amplitude: float | None
    freqs: np.ndarray                               # Hz
    transmissibility: dict[str, np.ndarray]         # ctrl -> rms(R)/rms(F)
    transmissibility_linear: np.ndarray             # |R/F| of the unclipped analog law
    random: dict[str, dict]                         # ctrl -> rms, x1 rms, i_max, stroke_max, violations
    random_t: np.ndarray
    random_R: dict[str, np.ndarray]
    mpc: dict                                       # the card's mpc keys (random force)
    far_error: float                                # MPC (no limit binding) against the LQR of its cost
    run_time_s: float
    controller: MPC | None = None                   # the MPC (for checks)

    def summary(self) -> dict:
        """This section's keys of summary.json.

        Returns
        -------
        dict
            ``{"mpc": ...}``: JSON-ready values in SI units.
        """
        rr, s = self.random, self.settings
        return {"mpc": {
            **self.mpc,
            "transmitted_rms_note": "random force; rms of the force into the base after 0.5 s; response: the "
                                    "machine's displacement x1",
            "constraint_violation": {c: rr[c]["violation"] for c in CONTROLLERS},
            "excitation": f"random force, flat PSD {s['S_F']:g} N^2/Hz on {F_BAND[0]:g}-{F_BAND[1]:g} Hz",
            "limits": dict(self.limits), "Ts": s["Ts"], "horizon": int(s["N_mpc"]),
            "cost": f"R^2 + {s['rho_u']:g} u^2 per sample (N^2, V^2)",
            "gains": {"K0": self.K0, "K1": self.K1, "K1_critical": self.K1_critical},
            "current_max": {c: rr[c]["i_max"] for c in CONTROLLERS},
            "stroke_max": {c: rr[c]["stroke_max"] for c in CONTROLLERS},
            "harmonic_amplitude_rms": {c: self.amp_rms[c].tolist() for c in CONTROLLERS},
            "harmonic_amplitudes_N": self.amplitudes.tolist(), "harmonic_f_Hz": s["f_harm"],
            "clipped_linear_region_end_N": self.linear_limit_amplitude,
            "linear_region_closed_form_N": self.linear_region,
            "clipped_linear_instability_N": self.instability_amplitude,
            "mpc_instability_N": self.mpc_unstable_amplitude,
            "inactive_limits_mpc_vs_lqr": self.far_error, "run_time_s": self.run_time_s}}

    def claims(self) -> list[Claim]:
        """This section's claims, verdicts computed from its numbers.

        Returns
        -------
        list of Claim
            Each with its reference (paper, target or self-check).
        """
        rr, lim, s = self.random, self.limits, self.settings
        return [
            Claim("mpc_rms_le_clipped", "MPC transmits no more force than the clipped linear law (random force)",
                  "workbench: the clipped law of this section, same force realisation", rr["clipped_linear"]["rms"],
                  rr["mpc"]["rms"], "N", "le",
                  reading="rms of the force into the base; the MPC's cost is this force and it keeps the current "
                          "and stroke limits as soft constraints; the clipped law runs into the amplifier's limits "
                          "and the end stops", reference="target"),
            Claim("mpc_equals_lqr", "while no limit binds the MPC's closed loop is the discrete LQR of its own "
                  "cost", "workbench: MPC against dlqr of the same cost", 0.0, self.far_error, "", "atol", 1e-6,
                  reading="free response from a passive steady state scaled so that voltage, current and stroke stay "
                          "below half their limits, largest difference of the base force relative to its peak", reference="self-check"),
            Claim("clipped_instability", "amplitude at which the clipped linear law loses stability",
                  "workbench: free response after the force stops", "a limit cycle or divergence",
                  self.instability_amplitude if self.instability_amplitude is not None else "none up to "
                  f"{self.amplitudes[-1]:g} N", "N", "reading",
                  reading=f"harmonic force at {s['f_harm']:g} Hz, then the free response: decay ratio over "
                          f"{self.decay_gap:g} s below {_DECAY_OK:g} = stable (linear loop: {self.linear_decay:.2f}); "
                          f"the clipped law leaves its linear region at {_fmt(self.linear_limit_amplitude)}; MPC "
                          f"unstable at {_fmt(self.mpc_unstable_amplitude)}", reference="self-check"),
            Claim("linear_region_bracket", "the clipped law leaves its linear region where the linear loop's "
                  "response reaches the first limit (closed form)", "workbench: simulation against the closed form",
                  self._bracket(), self.linear_region["first"], "N", "band",
                  reading="band: the largest grid amplitude without and the smallest with a limit reached in "
                          "simulation; value: min over (voltage, current, stroke) of limit / |H(j 2 pi f)| of the "
                          "sampled loop (" + ", ".join(f"{k} {v:.3g} N" for k, v in self.linear_region.items()
                                                       if k != "first") + ")", reference="self-check"),
            Claim("linear_thresholds_below_saturation", "the paper's linear thresholds (K1*, K_P < 1 bands) hold "
                  "under saturation", "seed 001 after eq. (33), Fig. 6", "only below saturation",
                  f"clipped law linear up to {self.linear_region['first']:.3g} N at {s['f_harm']:g} Hz "
                  f"(closed form; simulation: a limit reached from {_fmt(self.linear_limit_amplitude)})",
                  comparison="reading",
                  reading="the Hurwitz/critical-gain analysis describes the loop only while no limit is reached; "
                          f"with U_max = {lim['U_max']:g} V, I_max = {lim['I_max']:g} A, s_max = "
                          f"{lim['s_max'] * 1e3:g} mm the K0 = {self.K0:g} law first reaches the "
                          f"{_first_limit(self.linear_region)} limit; above it the transmissibility depends on the "
                          "amplitude", reference="paper"),
        ]

    def mark_map(self, ax) -> None:
        """The saturation study's operating point on the case's (K1, K0) stability map.

        Parameters
        ----------
        ax : matplotlib Axes
            The map's axes.
        """
        figures.scatter_points(ax, {f"saturation study: K1 = {self.K1:.4g}, K0 = {self.K0:g}": (self.K1, self.K0)},
                               marker="o", size=60)

    def _bracket(self) -> tuple[float, float]:
        if self.linear_limit_amplitude is None:
            return (float(self.amplitudes[-1]), float("inf"))
        j = int(np.flatnonzero(self.amplitudes == self.linear_limit_amplitude)[0])
        return (float(self.amplitudes[j - 1]) if j else 0.0, float(self.linear_limit_amplitude))

    def report(self, rep) -> None:
        """Lay out this section's block.

        Parameters
        ----------
        rep : workbench.report.Report
            The case's report.
        """
        lim, s = self.limits, self.settings
        rep.heading("Saturated amplifier, current and stroke limits: passive, clipped law and MPC")
        rep.text("The linear analysis above holds while the amplifier is linear. Here the amplifier's voltage "
                 f"(|u| <= {lim['U_max']:g} V) and current (|i| <= {lim['I_max']:g} A) limits and the "
                 f"compensator's stroke (|x3 - x2| <= {lim['s_max'] * 1e3:g} mm, then elastomer end stops) act on "
                 f"the plant (RK4 on a {s['Ts'] / s['substeps'] * 1e3:g} ms grid through the limiter and the stops). "
                 f"Operating point K0 = {self.K0:g}, K1 = {self.K1:.4g} (half of K1* = {self.K1_critical:.5g}). "
                 f"Both controllers sample at Ts = {s['Ts'] * 1e3:g} ms. The MPC minimises R² + {s['rho_u']:g} u² "
                 f"over {int(s['N_mpc'])} samples (DARE terminal cost) with the voltage bound and the current and "
                 "stroke as soft limits, on the linear plant; neither it nor the law measures the force on the "
                 "machine.")
        rep.params(SETTINGS, "Simulation and controller settings of this section (chosen); the limits U_max, I_max "
                             "and s_max are parameters of the case")
        with rep.axes("saturation_amplitude", f"Harmonic force at {s['f_harm']:g} Hz: transmitted force rms "
                      "against the force amplitude", key=True, ncols=2, size=(12, 4.4),
                      titles=["force into the base", "free-decay ratio after the forcing stops"]) as axes:
            figures.curves(axes[0], self.amplitudes, {LABELS[c]: self.amp_rms[c] for c in CONTROLLERS},
                           xlabel="force amplitude F0", xunit="N", ylabel="rms of R", yunit="N", logx=True, logy=True)
            figures.mark(axes[0], x=self.linear_region["first"], label="linear loop reaches the first limit "
                         f"({self.linear_region['first']:.3g} N, closed form)", paper=False)
            figures.curves(axes[1], self.amplitudes, {LABELS[c]: self.amp_decay[c] for c in
                                                      ("clipped_linear", "mpc")},
                           xlabel="force amplitude F0", xunit="N", ylabel=f"max|x1| ratio, {self.decay_gap:g} s apart",
                           logx=True)
            figures.mark(axes[1], y=self.linear_decay, label="unclipped linear loop", paper=False)
        rep.table(["F0 [N]"] + [f"rms R, {c} [N]" for c in CONTROLLERS] + ["i max clipped / MPC [A]",
                                                                            "stroke max clipped / MPC [mm]",
                                                                            "decay clipped / MPC"],
                  [[f"{a:g}"] + [f"{self.amp_rms[c][j]:.4g}" for c in CONTROLLERS]
                   + [f"{self.amp_i_max['clipped_linear'][j]:.3g} / {self.amp_i_max['mpc'][j]:.3g}",
                      f"{self.amp_stroke_max['clipped_linear'][j] * 1e3:.3g} / {self.amp_stroke_max['mpc'][j] * 1e3:.3g}",
                      f"{self.amp_decay['clipped_linear'][j]:.3g} / {self.amp_decay['mpc'][j]:.3g}"]
                   for j, a in enumerate(self.amplitudes)], "Amplitude sweep (steady state over the last periods)")
        lr = self.linear_region
        rep.text(f"The clipped linear law leaves its linear region at F0 = {_fmt(self.linear_limit_amplitude)} "
                 "(first amplitude of the grid at which a limit is reached; the sampled linear loop's response reaches "
                 f"the stroke limit at {lr['stroke']:.3g} N, the current limit at {lr['current']:.3g} N and the voltage "
                 f"limit at {lr['voltage']:.3g} N); a limit cycle or divergence (free-decay ratio >= {_DECAY_OK:g}) "
                 f"appears at {_fmt(self.instability_amplitude)}; for MPC at {_fmt(self.mpc_unstable_amplitude)}.")
        with rep.axes("saturation_transmissibility", f"Force transmissibility rms(R)/rms(F) at F0 = "
                      f"{s['F_sweep']:g} N (harmonic sweep) and the unclipped analog law") as ax:
            # the unclipped law thin, dashed and without markers on top: a controller's curve on it (no clipping) still shows
            ref = "linear law, no limits (|R/F|)"
            ys = {LABELS[c]: self.transmissibility[c] for c in CONTROLLERS} | {ref: self.transmissibility_linear}
            figures.curves(ax, self.freqs, ys, xlabel="f", xunit="Hz", ylabel="rms(R) / rms(F)", logx=True, logy=True,
                           styles={ref: {"color": "k", "ls": "--", "lw": 1.0, "marker": "", "zorder": 4}})
        with rep.axes("saturation_random", f"Random force (flat PSD {s['S_F']:g} N²/Hz, "
                      f"{F_BAND[0]:g}-{F_BAND[1]:g} Hz): force into the base") as ax:
            figures.curves(ax, self.random_t, {LABELS[c]: self.random_R[c] for c in CONTROLLERS},
                           xlabel="t", xunit="s", ylabel="R", yunit="N")
        rr = self.random
        rep.table(["controller", "rms R [N]", "rms x1 [mm]", "max |i| [A]", "max |x3 - x2| [mm]",
                   "max violation (i [A], stroke [mm])"],
                  [[LABELS[c], f"{rr[c]['rms']:.4g}", f"{rr[c]['x1_rms'] * 1e3:.3g}", f"{rr[c]['i_max']:.3g}",
                    f"{rr[c]['stroke_max'] * 1e3:.3g}",
                    f"{rr[c]['i_violation']:.3g}, {rr[c]['stroke_violation'] * 1e3:.3g}"]
                   for c in CONTROLLERS], "Random force: force into the base, current and stroke used")
        m = self.mpc
        rep.text(f"MPC per-step time: median {m['step_ms_median']:.3f} ms, 99th percentile {m['step_ms_p99']:.3f} ms; "
                 f"failed steps (fallback 0 V) {m['failed_steps']}. While no limit binds the MPC's closed loop equals "
                 f"the discrete LQR of its cost to {self.far_error:.2g} (relative, base force). Section run time "
                 f"{self.run_time_s:.1f} s.")


def _fmax(a: float, b: float) -> float:
    """fmax of two floats (as CasADi's and C's: a NaN argument gives the other one)."""
    return b if (a < b or a != a) else a


def _fmin(a: float, b: float) -> float:
    """fmin of two floats (as CasADi's and C's: a NaN argument gives the other one)."""
    return b if (b < a or a != a) else a


def _fmt(v) -> str:
    return "none on the grid" if v is None else f"{v:g} N"


def _first_limit(region: dict) -> str:
    return min((k for k in region if k != "first"), key=lambda k: region[k])


def _hit(run, limits: dict, until: float) -> bool:
    """A limit reached by the run before ``until`` [s] (voltage, current or stroke)."""
    return bool(run.max("u", 0.0, until) >= limits["U_max"] * (1 - 1e-9)
                or run.max("i", 0.0, until) >= limits["I_max"] * (1 - 1e-6)
                or run.max("stroke", 0.0, until) >= limits["s_max"])


def _decay(run, t0: float, window: float, gap: float) -> float:
    """max|x1| over [t0 + gap, t0 + gap + window] over max|x1| over [t0, t0 + window]: < 1 decays,
    ~1 a limit cycle, > 1 (or non-finite) diverges."""
    a0, a1 = run.max("x1", t0, t0 + window), run.max("x1", t0 + gap, t0 + gap + window)
    if not (np.isfinite(a0) and np.isfinite(a1)):
        return float("inf")
    return float(a1 / a0) if a0 > 0 else 0.0


def _start(linear, ctrls: dict, F0: float, f: float, s: dict) -> dict:
    """Each run's start: the steady state of its controller's unconstrained sampled loop (the MPC's:
    the discrete LQR of its cost, which it is while no limit binds)."""
    laws = {"passive": None, "clipped_linear": ctrls["clipped_linear"], "mpc": LinearLaw(ctrls["mpc"].lqr)}
    return {k: steady_state(linear, laws[k], F0, f, s["Ts"], int(s["substeps"])) for k in ctrls}


def _amplitude_sweep(plant, linear, ctrls, amps, lim, s, quick: bool) -> dict:
    """Harmonic force at f_harm for T_f, then free for T_free: rms of R over the last 5 periods of
    the force, the limits used and the free-decay ratio, per controller and amplitude."""
    f0 = s["f_harm"]
    T_f, T_free, win = (0.6, 1.0, 0.3) if quick else (1.0, 1.5, 0.4)
    gap = T_free - 0.25 - win
    out = {key: {c: np.zeros(amps.size) for c in ctrls} for key in ("rms", "decay", "i", "stroke")}
    lin_amp = inst = mpc_inst = None
    for j, a in enumerate(amps):
        cmp_ = compare(plant, ctrls, harmonic_force(a, f0, T_f), T_f + T_free, x0=_start(linear, ctrls, a, f0, s),
                       substeps=int(s["substeps"]), after=T_f - 5.0 / f0, until=T_f)
        for c, r in cmp_.runs.items():
            out["rms"][c][j] = r.rms("R", cmp_.after, T_f)
            out["decay"][c][j] = _decay(r, T_f + 0.25, win, gap)
            out["i"][c][j], out["stroke"][c][j] = r.max("i", 0.0, T_f), r.max("stroke", 0.0, T_f)
        if lin_amp is None and _hit(cmp_.runs["clipped_linear"], lim, T_f):
            lin_amp = float(a)
        if inst is None and out["decay"]["clipped_linear"][j] >= _DECAY_OK:
            inst = float(a)
        if mpc_inst is None and out["decay"]["mpc"][j] >= _DECAY_OK:
            mpc_inst = float(a)
    return dict(out, lin_amp=lin_amp, inst=inst, mpc_inst=mpc_inst, T_f=T_f, T_free=T_free, win=win, gap=gap)


def _random_runs(plant, ctrls, lim, s, quick: bool):
    """The three controllers under the random force: rms of R and x1 after 0.5 s, the current and
    stroke used and their violations, the mpc summary keys."""
    T_r = 0.8 if quick else 3.0
    t, F = random_force(s["S_F"], F_BAND, T_r, s["Ts"] / int(s["substeps"]), seed=1)
    cmp_ = compare(plant, ctrls, (t, F), T_r, after=0.5)
    rand, rand_R = {}, {}
    for c, r in cmp_.runs.items():
        i_m, s_m = r.max("i"), r.max("stroke")
        iv, sv = r.violation("i", (-lim["I_max"], lim["I_max"])), r.violation("stroke", (-lim["s_max"], lim["s_max"]))
        rand[c] = dict(rms=r.rms("R", 0.5), x1_rms=r.rms("x1", 0.5), i_max=i_m, stroke_max=s_m, i_violation=iv,
                       stroke_violation=sv, violation=max(iv / lim["I_max"], sv / lim["s_max"]))
        rand_R[c] = r["R"][::10]
    keys = cmp_.mpc_summary("R", "x1")
    keys["constraint_violation_max"] = rand["mpc"]["violation"]      # relative to each limit (A and m differ)
    keys["constraint_violation_note"] = "the largest excess of the current or the stroke over its limit, " \
                                        "relative to the limit"
    return rand, rand_R, cmp_.runs["mpc"].t[::10], keys


def _inactive_limits_error(linear: Plant, mpc: MPC, lim: dict, s: dict) -> float:
    """Largest base-force difference, relative to its peak, of the MPC against the discrete LQR of its
    cost while no limit binds: free response from the passive steady state of a harmonic force at
    f_harm, scaled so that the LQR stays within half of every limit."""
    sub, T = int(s["substeps"]), 0.4
    x0 = steady_state(linear, None, 1.0, s["f_harm"], s["Ts"], sub)
    lqr = LinearLaw(mpc.lqr)
    r_l = simulate(linear, lqr, None, T, Ts=s["Ts"], x0=x0, substeps=sub)
    x0 = x0 * 0.5 * min(lim["U_max"] / r_l.max("u"), lim["I_max"] / r_l.max("i"), lim["s_max"] / r_l.max("stroke"))
    r_l = simulate(linear, lqr, None, T, Ts=s["Ts"], x0=x0, substeps=sub)
    r_m = simulate(linear, mpc, None, T, x0=x0, substeps=sub)
    return float(np.max(np.abs(r_m["R"] - r_l["R"])) / np.max(np.abs(r_l["R"])))


def study(results, needs: dict, *, quick: bool = False, overrides: dict | None = None) -> ElectroSaturation:
    """Amplitude sweep, frequency sweep and random force for the three controllers.

    Parameters
    ----------
    results : cases.electrodynamic_isolator.Results
        The case's results: its model, parameter values (the limits U_max, I_max, s_max among
        them), the critical K1 at K0 = 1000 and the operating K1.
    needs : dict
        Unused (this section needs no other section).
    quick : bool, optional
        Fewer amplitudes and frequencies, shorter runs (for tests).
    overrides : dict, optional
        Unused (the model and the values carry the overrides).

    Returns
    -------
    ElectroSaturation
        The sweeps, the random-force runs and the MPC statistics.
    """
    t_start = time.perf_counter()
    model, s = results.model, dict(_S)
    lim = {k: float(results.values[k]) for k in ("U_max", "I_max", "s_max")}
    plant, linear = make_plant(model, lim, s), make_plant(model, lim, s, nonlinear=False)
    K0, K1 = K0_FIG6, results.K1_operating_K0_1000
    law = clipped_law(model, K0, K1, lim["U_max"], s["Ts"])
    mpc = make_mpc(linear, lim, s)
    ctrls = {"passive": None, "clipped_linear": law, "mpc": mpc}
    amps = np.array([1.0, 10.0]) if quick else np.array([0.3, 1.0, 3.0, 5.0, 10.0, 30.0])
    sw = _amplitude_sweep(plant, linear, ctrls, amps, lim, s, quick)
    F_lin = linear_region_amplitude(linear, law, lim, s["f_harm"], s["Ts"], int(s["substeps"]))
    # the unclipped sampled law on the linear plant, same windows: the linear loop's decay ratio
    r_lin = simulate(linear, clipped_law(model, K0, K1, None), harmonic_force(1.0, s["f_harm"], sw["T_f"]),
                     sw["T_f"] + sw["T_free"], Ts=s["Ts"], substeps=int(s["substeps"]))
    lin_decay = _decay(r_lin, sw["T_f"] + 0.25, sw["win"], sw["gap"])

    freqs = np.array([5.0]) if quick else np.geomspace(1.0, 30.0, 5)
    trans = {c: np.zeros(freqs.size) for c in CONTROLLERS}
    for j, fq in enumerate(freqs):
        T = max(0.6 if quick else 0.8, 4.0 / fq)
        cmp_ = compare(plant, ctrls, harmonic_force(s["F_sweep"], fq), T, x0=_start(linear, ctrls, s["F_sweep"], fq, s),
                       substeps=int(s["substeps"]), after=T - 2.0 / fq)
        for c, val in cmp_.rms("R").items():
            trans[c][j] = val / (s["F_sweep"] / np.sqrt(2))
    trans_lin = np.abs(force_response(model, 2 * np.pi * freqs, "R", K0=K0, K1=K1))
    mpc.reset()
    rand, rand_R, rand_t, keys = _random_runs(plant, ctrls, lim, s, quick)
    st = mpc.stats                          # every step of the section's MPC: the sweeps' too
    keys.update(step_ms_median=st.median_ms, step_ms_p99=st.p99_ms, failed_steps=int(st.n_failed))
    far_err = _inactive_limits_error(linear, mpc, lim, s)
    return ElectroSaturation(limits=lim, settings=s, K0=K0, K1=K1, K1_critical=results.critical[K0].value,
                             amplitudes=amps, amp_rms=sw["rms"], amp_decay=sw["decay"], linear_decay=lin_decay,
                             decay_gap=sw["gap"], amp_i_max=sw["i"], amp_stroke_max=sw["stroke"],
                             linear_limit_amplitude=sw["lin_amp"], linear_region=F_lin, instability_amplitude=sw["inst"],
                             mpc_unstable_amplitude=sw["mpc_inst"], freqs=freqs, transmissibility=trans,
                             transmissibility_linear=trans_lin, random=rand, random_t=rand_t, random_R=rand_R,
                             mpc=keys, far_error=far_err, run_time_s=time.perf_counter() - t_start, controller=mpc)
