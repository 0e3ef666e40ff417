"""Dynamic absorber of variable mass held by a servo constraint (seed 001, eqs 18-28).

A load m on a spring C1 is forced by Q0 sin pt; an absorber of variable mass m_G
(rate dm/dt) is attached by a spring C_G and a damper b_G, and a servo force R acts on
the absorber so that the constraint x = 0 on the load (eq. 18) is stable. The paper
forms R = m_G x_G'' - Q - k1 xi' - k2 xi (eq. 25) and claims the disturbed motion obeys
the quadratic (27), m_G l^2 + (k1 + dm/dt) l + (C1 + k2) = 0, hence the conditions (28).

Readings chosen (the derivation (22)-(26) is garbled: (26) has C1 - C_G + k2 and m_G
where (27) has C1 + k2):
* the absorber's momentum equation of variable mass with particles joining at rest,
  d/dt(m_G x_G') = m_G x_G'' + dm/dt x_G' (Meshchersky, absolute velocity of the joining
  particles zero), so dm/dt enters as a damping on the absorber;
* the servo law cancels a fraction g of the absorber's inertia (g = 1 is eq. 25, a
  singular limit: the absorber's mass disappears from the closed loop and one root goes
  to infinity), cancels the measured load (q_ff = 1) and adds -k1 xi' - k2 xi;
* the load's own mass is m (the paper writes m_G in (26)-(27)).
The closed loop is then cubic at g = 1 (quartic for g < 1); at dm/dt = 0 it factors
into (m l^2 + k1 l + C1 + k2)(b_G l + C_G), which is (27)-(28) with m in place of m_G.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from workbench import (CriticalValue, Model, Param, StabilityMap, critical_values, hurwitz_minors,
                       lienard_chipart, stability_map)
from workbench.report import figures
from workbench.report.claims import Claim
from workbench.symbolic.charpoly import polymul
from workbench.symbolic.latex import sx_to_poly

from .model import den_hartog

TITLE = "Dynamic absorber of variable mass with a servo constraint (seed 001, eqs 18-28)"
EXPECTED_SECONDS = 9   # run time hint (s): `workbench run all -j` starts the longest cases first

# The paper gives no numbers for this system: a load of 100 kg on 1e5 N/m with an absorber of
# a tenth of its mass, tuned and damped as Den Hartog's (model.den_hartog).
_DH = den_hartog(100.0, 1e5, 10.0)
PARAMS = [
    Param("m", 100.0, "kg", "chosen (paper gives none)", description="load mass"),
    Param("C1", 1e5, "N/m", "chosen (paper gives none)", latex="C_{1}", description="load spring"),
    Param("m_G", 10.0, "kg", "chosen (paper gives none)", latex="m_{\\Gamma}", description="absorber mass"),
    Param("C_G", round(_DH["C_G"], 1), "N/m", "chosen: Den Hartog's tuning at the nominal m, C1, m_G",
          latex="C_{\\Gamma}", description="absorber spring"),
    Param("b_G", round(_DH["b_G"], 2), "N s/m", "chosen: Den Hartog's damping at the nominal m, C1, m_G",
          latex="b_{\\Gamma}", description="absorber damper"),
    Param("dm", 0.5, "kg/s", "chosen: slow mass accretion", latex="\\dot m_{\\Gamma}",
          description="absorber mass rate dm_G/dt (eq. 27)"),
    Param("k1", 500.0, "N s/m", "servo gain (eq. 25)", latex="k_{1}", description="velocity gain"),
    Param("k2", 0.0, "N/m", "servo gain (eq. 25)", latex="k_{2}", description="displacement gain"),
    Param("g", 0.95, "", "reading: fraction of m_G x_G'' fed back (1 = eq. 25)",
          description="inertia compensation"),
    Param("q_ff", 1.0, "", "eq. 25: R contains -Q", latex="q_{ff}", description="load feed-forward (1 on, 0 off)"),
    Param("R_max", 50.0, "N", "chosen: a small electrodynamic shaker class (50 N peak)", positive=True,
          description="servo force limit (saturation section)"),
]

K1_RANGE, K2_RANGE = (-300.0, 700.0), (-1.5e5, 1e5)   # N s/m, N/m: the gain-plane maps
K1_CRITICAL_RANGE = (-1000.0, 1000.0)                  # N s/m: where the critical k1 is sought
MAP_DM = (50.0, -50.0)                                 # kg/s: accreting / ablating, exaggerated to be visible
CRITICAL_DM = (0.0, 0.5, -0.5, 50.0, -50.0)            # kg/s: where the critical k1 is tabled
RESPONSE_CASES = {"passive absorber (R = 0)": dict(g=0.0, k1=0.0, k2=0.0, q_ff=0.0),
                  "feedback only (q_ff = 0)": dict(g=1.0, q_ff=0.0),
                  "eq. (25), g = 0.95": dict(g=0.95),
                  "eq. (25), g = 1": dict(g=1.0)}


def build(**overrides: float) -> Model:
    """The closed loop of eqs (20) + (25) with coordinates (xi, x_G) and input Q [N].

    Parameters
    ----------
    **overrides : float
        Parameter values (SI units) replacing those of ``PARAMS``.

    Returns
    -------
    Model
        The loop; at g = 1 (eq. 25 exactly) the absorber's mass vanishes and the model is a
        descriptor system (``Model.descriptor``, ``charpoly`` and ``poles`` serve it).

    Raises
    ------
    ParameterError
        For an unknown parameter or a bad value.
    ModelError
        For g > 1 (a negative absorber mass).
    """
    mdl = Model("dynamic_absorber", TITLE)
    s = mdl.declare(PARAMS, **overrides)
    m, C1, mG, CG, bG, dm = (s[k] for k in ("m", "C1", "m_G", "C_G", "b_G", "dm"))
    k1, k2, g, qff = s["k1"], s["k2"], s["g"], s["q_ff"]
    mdl.input("Q")
    mdl.coordinates("xi x_G")
    # load:      m xi'' + b_G (xi' - x_G') + C1 xi + C_G (xi - x_G) = Q
    # absorber:  m_G x_G'' + dm x_G' + b_G (x_G' - xi') + C_G (x_G - xi) = R,
    #            R = g m_G x_G'' - q_ff Q - k1 xi' - k2 xi            (eq. 25 at g = q_ff = 1)
    M = ca.diag(ca.vertcat(m, (1 - g) * mG))
    C = ca.vertcat(ca.horzcat(bG, -bG), ca.horzcat(k1 - bG, bG + dm))
    K = ca.vertcat(ca.horzcat(C1 + CG, -CG), ca.horzcat(k2 - CG, CG))
    B = ca.vertcat(1, -qff)
    mdl.second_order(M, C, K, B, singular_limit=True)   # g = 1: the absorber's mass vanishes (eq. 25)
    return mdl


def limit_charpoly(mdl: Model) -> ca.SX:
    """Characteristic coefficients at g = 1 (eq. 25 exactly): the leading one vanishes.

    Parameters
    ----------
    mdl : Model
        The case's model (:func:`build`).

    Returns
    -------
    casadi.SX
        The coefficients in the parameters, highest power first, structural leading zeros
        dropped.
    """
    a = ca.substitute(mdl.charpoly(), mdl.symbol("g"), ca.SX(1.0))
    while a.shape[0] > 1 and a[0].is_zero():
        a = a[1:]
    return a


def paper_conditions(k1, k2, dm, C1) -> np.ndarray:
    """Eq. (28) as printed (m_G > 0 holds): k1 + dm > 0 and C1 + k2 > 0.

    Parameters
    ----------
    k1, k2 : array_like
        The feedback gains [N s/m, N/m].
    dm : float
        The damping [N s/m].
    C1 : float
        The stiffness [N/m].

    Returns
    -------
    ndarray of bool
        True where both printed conditions hold (broadcast over k1, k2).
    """
    return (np.asarray(k1) + dm > 0) & (C1 + np.asarray(k2) > 0)


def pencil_unstable(mdl: Model, **values: float) -> int:
    """Roots with Re >= 0 from the generalized eigenvalues of (F, E).

    An independent route that also works at g = 1, where E is singular (its infinite
    eigenvalue is not a root).

    Parameters
    ----------
    mdl : Model
        The case's model (:func:`build`).
    **values : float
        Parameter values by name overriding the nominal ones [SI units].

    Returns
    -------
    int
        The number of finite eigenvalues with Re >= 0 (to 1e-9 relative).
    """
    E, F, _ = mdl.descriptor(**values)
    ev = scipy.linalg.eig(F, E, right=False)
    ev = ev[np.isfinite(ev)]
    return int(np.sum(ev.real >= -1e-9 * np.maximum(1.0, np.abs(ev))))


def load_response(mdl: Model, w: np.ndarray, **values: float) -> np.ndarray:
    """|xi / Q| at the frequencies ``w``, from the descriptor pencil.

    Parameters
    ----------
    mdl : Model
        The case's model (:func:`build`).
    w : ndarray
        Frequencies [rad/s].
    **values : float
        Parameter values by name overriding the nominal ones [SI units].

    Returns
    -------
    ndarray
        The receptance magnitude [m/N].
    """
    E, F, G = mdl.descriptor(**values)
    out = np.empty(len(w))
    for i, wi in enumerate(w):
        x = np.linalg.solve(1j * wi * E - F, G[:, 0])
        out[i] = abs(x[0])
    return out


# --------------------------------------------------------------------------- analysis
@dataclass(kw_only=True)
class Results:
    """Numbers of the variable-mass absorber at one parameter point (SI units)."""

    model: Model
    values: dict[str, float]
    charpoly: list[str]                  # LaTeX of a_0..a_4 (general g)
    cubic: list[str]                     # LaTeX of a_0..a_3 at g = 1
    minors: list[str]                    # LaTeX of the cubic's Hurwitz minors
    conditions: list[str]                # Lienard-Chipart labels
    leading_g1: float                    # a_0 at g = 1: m (b_G + dm/dt)
    factorises_at_dm0: bool
    maps: dict[float, StabilityMap]      # dm/dt -> (k1, k2) map at g = 1
    agreement: dict[float, dict]         # dm/dt -> eq. (28) / Hurwitz vs eigenvalues on random gains
    critical_k1: dict[float, list[CriticalValue]]
    critical_k1_range: tuple[float, float]   # N s/m: the k1 interval searched
    map_g_k1: StabilityMap
    critical_g: list[CriticalValue]
    omega: np.ndarray                    # rad/s
    responses: dict[str, np.ndarray]     # |xi / Q| [m/N] per case
    nominal_stable: bool

    def summary(self) -> dict:
        """The case's keys of summary.json.

        Returns
        -------
        dict
            JSON-ready values in SI units, merged into ``summary.json``.
        """
        return {"charpoly_g1": self.cubic, "hurwitz_minors_g1": self.minors,
                "factorises_at_dm0": self.factorises_at_dm0,
                "critical_k1": {str(k): [c.value for c in v] for k, v in self.critical_k1.items()},
                "critical_g": [c.value for c in self.critical_g],
                "paper_28_agreement": {f"{k:g}": v["paper"] for k, v in self.agreement.items()},
                "nominal_stable": self.nominal_stable,
                "peak_response_m_per_N": {k: float(v.max()) for k, v in self.responses.items()},
                "reading": "Meshchersky momentum with particles joining at rest; eq. (25) as the g = 1 limit of "
                           "inertia compensation; load mass m in (27)"}


def analyse(quick: bool = False, **overrides: float) -> Results:
    """The closed loop's polynomials, the (k1, k2) maps against (28), critical gains, forced response.

    Parameters
    ----------
    quick : bool, optional
        Accepted for the case contract; the case's own analysis has no coarser variant (its
        sections have).
    **overrides : float
        Parameter values (SI units) replacing those of ``PARAMS``.

    Returns
    -------
    Results
        The case's own numbers (its sections, design and saturation, run after it).
    """
    mdl = build(**overrides)
    vals = mdl.values()
    syms = list(mdl.symbols.values())
    a4 = mdl.charpoly()
    a3 = limit_charpoly(mdl)
    minors = hurwitz_minors(a3)
    a3_dm0 = ca.substitute(a3, mdl.symbol("dm"), ca.SX(0))
    m_, C1, CG, bG, k1, k2 = (mdl.symbol(n) for n in ("m", "C1", "C_G", "b_G", "k1", "k2"))
    factored = ca.vertcat(*[ca.SX(c) for c in polymul([m_, k1, C1 + k2], [bG, CG])])
    factor_ok = all(sx_to_poly(a3_dm0[k], syms).equals(sx_to_poly(factored[k], syms)) for k in range(4))
    lead = float(mdl.function(a3[0], [])()["out"])

    maps, agreement = {}, {}
    rng = np.random.default_rng(1)
    a3_fn = mdl.function(a3, ["k1", "k2", "dm"], g=1.0)
    for dmv in MAP_DM:
        maps[dmv] = stability_map(mdl, ("k1", *K1_RANGE, 241), ("k2", *K2_RANGE, 201), g=1.0, dm=dmv)
        K1, K2 = rng.uniform(*K1_RANGE, 400), rng.uniform(*K2_RANGE, 400)
        eig = np.array([pencil_unstable(mdl, k1=a, k2=b, g=1.0, dm=dmv) == 0 for a, b in zip(K1, K2)])
        paper = paper_conditions(K1, K2, dmv, vals["C1"])
        ours = np.array([_hurwitz_ok(a3_fn, a, b, dmv) for a, b in zip(K1, K2)])
        agreement[dmv] = dict(paper=float(np.mean(paper == eig)), ours=float(np.mean(ours == eig)),
                              false_stable=int(np.sum(paper & ~eig)), false_unstable=int(np.sum(~paper & eig)))
    crit = {dmv: critical_values(mdl, "k1", *K1_CRITICAL_RANGE, g=1.0, dm=dmv) for dmv in CRITICAL_DM}
    gmap = stability_map(mdl, ("g", 0.5, 1.5, 201), ("k1", -200.0, 800.0, 201))
    g_crit = critical_values(mdl, "g", 0.5, 1.5)
    w = np.linspace(5.0, 60.0, 600)
    responses = {lab: load_response(mdl, w, **ov) for lab, ov in RESPONSE_CASES.items()}
    responses[f"this design (g = {vals['g']:g}, q_ff = {vals['q_ff']:g})"] = load_response(mdl, w)
    return Results(model=mdl, values=vals, charpoly=[mdl.latex(a4[k]) for k in range(a4.shape[0])],
                   cubic=[mdl.latex(a3[k]) for k in range(a3.shape[0])],
                   minors=[mdl.latex(minors[k]) for k in range(minors.shape[0])],
                   conditions=[c.label for c in lienard_chipart(a3)], leading_g1=lead, factorises_at_dm0=factor_ok,
                   maps=maps, agreement=agreement, critical_k1=crit, critical_k1_range=K1_CRITICAL_RANGE,
                   map_g_k1=gmap, critical_g=g_crit, omega=w,
                   responses=responses, nominal_stable=pencil_unstable(mdl) == 0)


# --------------------------------------------------------------------------- claims
def claims(r: Results) -> list[Claim]:
    """Eqs (25)-(28) against the closed loop.

    Parameters
    ----------
    r : Results
        The case's results (:func:`analyse`).

    Returns
    -------
    list of Claim
        The case's own claims, all the paper's (its sections add theirs).
    """
    dm = r.values["dm"]
    worst = min(a["paper"] for a in r.agreement.values())
    out = [
        Claim("eq27_degree", "the disturbed motion obeys the quadratic (27), m_G λ² + (k1 + dm/dt) λ + C1 + k2 = 0",
              "seed 001 eq. (27)", 2, len(r.cubic) - 1, "", "identity",
              reading="with the absorber's own dynamics kept, the loop at g = 1 is cubic; the load's mass is m, "
                      "not m_G; dm/dt enters through the absorber's momentum d/dt(m_G x_G') and couples the load "
                      "to the absorber factor b_G s + C_G", reference="paper"),
        Claim("eq27_factor", "(27) is a factor of the characteristic equation (at dm/dt = 0)", "seed 001 eqs (26)-(27)",
              True, r.factorises_at_dm0, comparison="identity",
              reading="at dm/dt = 0 the cubic is (m s² + k1 s + C1 + k2)(b_G s + C_G): (27) with m in place of m_G; "
                      "eq. (26) (with C1 - C_G + k2) and (27) (with C1 + k2) disagree, (27) is the consistent one",
                      reference="paper"),
        Claim("eq28_exact", "(28) are the stability conditions: share of random gains (dm/dt = ±50 kg/s) where they "
              "agree with the eigenvalues", "seed 001 eq. (28)", 1.0, worst, "", "ge",
              reading="(28) is exact only at dm/dt = 0 (and then with m); with dm/dt ≠ 0 the boundary moves",
              reference="paper"),
    ]
    for key, dmv in (("k1_critical_nominal", dm), ("k1_critical_fast", MAP_DM[0])):
        cv = r.critical_k1.get(dmv) or critical_values(r.model, "k1", *K1_CRITICAL_RANGE, g=1.0, dm=dmv)
        out.append(Claim(key, f"critical velocity gain k1* = -dm/dt along k2 = 0 (dm/dt = {dmv:g} kg/s)",
                         "seed 001 eq. (28)", -dmv, cv[0].value if len(cv) == 1 else None, "N s/m", "atol",
                         1e-9 * max(1.0, abs(dmv)),
                         reading="along k2 = 0, Δ₂ has the factor (k1 + dm/dt), so (28)'s velocity condition is "
                                 "exact there (crossing at the load's ω = sqrt(C1/m)); away from k2 = 0 it is not",
                         reference="paper"))
    out.append(Claim("eq25_realisable", "the law R = m_G x_G'' - Q - k1 ξ' - k2 ξ (25) is realisable",
                     "seed 001 eq. (25)", "realisable", "singular limit g = 1", comparison="reading",
                     reading="exact inertia cancellation is the singular limit g = 1 of a compensation fraction g; "
                             "g > 1 is unstable (critical g: " + ", ".join(f"{c.value:.9g} ({c.kind})"
                                                                          for c in r.critical_g)
                             + f"); the case's g = {r.values['g']:g} loop is "
                             + ("stable" if r.nominal_stable else "unstable"), reference="paper"))
    return out


# --------------------------------------------------------------------------- report
def report(r: Results, rep, sections) -> None:
    """Layout: parameters, the closed loop and its polynomials, maps, critical gains, forced response.

    Parameters
    ----------
    r : Results
        The case's results.
    rep : workbench.report.Report
        The report being written.
    sections : workbench.report.sections.SectionBlocks
        The sections' blocks (they follow this layout).
    """
    rep.heading("Parameters")
    rep.params(r.model)
    rep.text(_tuning_text(r.values))
    rep.heading("Closed loop and characteristic polynomial")
    rep.model_equations(r.model, "The closed loop of the load (ξ) and the absorber (x_Γ) with the servo force R of "
                                 "eq. (25) substituted, rendered from the model:")
    rep.text("Characteristic polynomial det(M s² + C s + K) of the closed loop, coefficients a_0 ... a_4 of "
             "s^4 ... s^0 (expanded by the workbench from the CasADi model):")
    rep.table(["coefficient", "formula"], [[f"a_{k}", f"${t}$"] for k, t in enumerate(r.charpoly)])
    rep.text("At g = 1 (the paper's law) a_0 = (1 - g) m m_Γ vanishes, one root leaves through infinity and "
             "the loop is cubic:")
    rep.table(["coefficient (g = 1)", "formula"], [[f"a_{k}", f"${t}$"] for k, t in enumerate(r.cubic)])
    rep.text("Hurwitz determinants of the cubic (with a_0 > 0 the loop is stable iff all are positive); "
             "Δ₂ = a₁a₂ − a₀a₃ and Δ₃ = a₃Δ₂:")
    rep.table(["minor", "formula"], [[f"Δ_{k + 1}", f"${t}$"] for k, t in enumerate(r.minors)])
    rep.text("Liénard–Chipart conditions used for the maps: " + ", ".join(f"{c} > 0" for c in r.conditions) + ".")
    rep.text("Check: at dm/dt = 0 the cubic equals (m s² + k₁ s + C₁ + k₂)(b_Γ s + C_Γ) term by term: "
             f"**{'yes' if r.factorises_at_dm0 else 'no'}**. So eq. (27) holds with m (not m_Γ) and without "
             "dm/dt, times the absorber factor b_Γ s + C_Γ; dm/dt couples the two factors.")

    rep.heading("Stability region in the gain plane (k1, k2)")
    with rep.axes("stability_k1_k2", "Roots with Re ≥ 0 over (k1, k2) at g = 1 for accreting (left) and ablating "
                  "(right) absorber mass; black: exact complex boundary, blue: real boundary, orange: the "
                  "paper's conditions (28)", key=True, ncols=2, size=(12, 4.6), sharey=True,
                  titles=[f"g = 1, dm/dt = {d:g} kg/s" for d in r.maps]) as axes:
        for ax, (dmv, smap) in zip(axes, r.maps.items()):
            smap.plot(ax=ax)
            figures.mark(ax, x=-dmv, label="eq. (28) as printed")
            figures.mark(ax, y=-r.values["C1"])
    rep.text("The dm/dt values in the maps are exaggerated (±50 kg/s) so that the effect is visible at this "
             f"scale; the case's {r.values['dm']:g} kg/s shifts the boundary by the same mechanism.")
    rep.table(["dm/dt [kg/s]", "eq. (28) agrees with eigenvalues", "Hurwitz (ours) agrees",
               "(28) stable, truly unstable", "(28) unstable, truly stable"],
              [[f"{k:g}", f"{a['paper']:.3f}", f"{a['ours']:.3f}", a["false_stable"], a["false_unstable"]]
               for k, a in r.agreement.items()],
              "400 random gain pairs per case, classified by eq. (28), by our Hurwitz conditions and by the "
              "generalized eigenvalues of the pencil (F, E)")

    rep.heading("Critical gains and the infinite-root boundary")
    rep.table(["dm/dt [kg/s]", "critical k1 [N s/m]", "kind", "ω [rad/s]", "unstable below", "unstable above"],
              [[f"{d:g}", f"{c.value:.9g}", c.kind, f"{c.omega:.6g}", c.unstable_below, c.unstable_above]
               for d, cv in r.critical_k1.items() for c in cv],
              "critical_values(k1) at k2 = 0, g = 1 (paper (28): k1 = -dm/dt)")
    with rep.axes("stability_g_k1", "Overcompensating the absorber's inertia (g > 1) makes its effective mass "
                  "negative: a root arrives from infinity (boundary a₀ = 0 at g = 1)",
                  titles=["inertia compensation g against k1 (k2 = 0)"]) as ax:
        r.map_g_k1.plot(ax=ax)

    rep.heading("Forced response of the load")
    with rep.axes("load_response", "Load displacement per unit force: the servo constraint cancels the load "
                  "(down to the dm/dt coupling) once the law feeds the load forward") as ax:
        figures.curves(ax, r.omega, {k: np.maximum(v, 1e-14) for k, v in r.responses.items()},
                       xlabel="forcing frequency p", xunit="rad/s", ylabel="|ξ / Q|", yunit="m/N", logy=True)


def _tuning_text(v: dict) -> str:
    """What the parameters used make of the load and the absorber (mass ratio, frequencies, tuning)."""
    dh = den_hartog(v["m"], v["C1"], v["m_G"])
    tuned = bool(np.isclose(v["C_G"], dh["C_G"], rtol=1e-3) and np.isclose(v["b_G"], dh["b_G"], rtol=1e-3))
    return (f"With these values the load is at sqrt(C1/m)/2π = {np.sqrt(v['C1'] / v['m']) / (2 * np.pi):.4g} Hz, the "
            f"mass ratio is μ = m_Γ/m = {v['m_G'] / v['m']:.4g} and the absorber is tuned to "
            f"sqrt(C_Γ/m_Γ)/2π = {np.sqrt(v['C_G'] / v['m_G']) / (2 * np.pi):.4g} Hz with damping ratio "
            f"b_Γ/(2 sqrt(C_Γ m_Γ)) = {v['b_G'] / (2 * np.sqrt(v['C_G'] * v['m_G'])):.4g}. Den Hartog's tuning for "
            f"this μ would be C_Γ = {dh['C_G']:.6g} N/m, b_Γ = {dh['b_G']:.5g} N s/m: (C_Γ, b_Γ) "
            + ("are his tuning." if tuned else "are not his tuning for these masses."))


def _hurwitz_ok(f: ca.Function, k1: float, k2: float, dm: float) -> bool:
    """Hurwitz conditions of the cubic (limit) polynomial; ``f(k1, k2, dm)`` its coefficients at g = 1."""
    a = np.array(f(k1, k2, dm), dtype=float).ravel()
    a = a * np.sign(a[0])
    return bool(np.all(a > 0) and a[1] * a[2] - a[0] * a[3] > 0)
