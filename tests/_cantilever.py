"""The clamped-free reference beam of the MSTMM tests and its natural frequencies in closed form.

Bending (both planes): 1 + cos(bL) cosh(bL) = 0, f = b^2 sqrt(EI / m) / (2 pi L^2); tension
and torsion: f = (2k - 1) c / (4 L), c = sqrt(EA / m), sqrt(GJ / rho J) (e.g. Blevins,
Formulas for Natural Frequency and Mode Shape, tables 8-1 and 8-16).
"""
import math

import numpy as np
from scipy import optimize

#: length [m], EA [N], EIy, EIz [N m^2], GJ [N m^2], mass [kg/m], polar inertia [kg m]
L, EA, EIY, EIZ, GJ, M, RJ = 1.0, 2e8, 3e5, 1.5e5, 1e5, 10.0, 0.02


def cantilever_roots(n: int) -> np.ndarray:
    """The first ``n`` roots bL of 1 + cos(bL) cosh(bL) = 0 (solved here, not tabulated)."""
    g = lambda b: 1 + np.cos(b) * np.cosh(b)          # noqa: E731
    return np.array([optimize.brentq(g, (k - 0.5) * np.pi - 0.6, (k - 0.5) * np.pi + 0.6, xtol=1e-15)
                     for k in range(1, n + 1)])


def analytic_cantilever(f_hi: float, EIy: float = EIY, EIz: float = EIZ, rj: float = RJ,
                        gj: float = GJ) -> np.ndarray:
    """Sorted natural frequencies [Hz] up to ``f_hi`` of the clamped-free reference beam: both
    bending planes, tension, and torsion (none with ``rj`` = 0: quasi-static). Enough terms of
    each family are taken to pass ``f_hi``."""
    out = []
    for EI in (EIy, EIz):
        n = 1
        while (n - 0.5) ** 2 * np.pi ** 2 * math.sqrt(EI / M) / (2 * np.pi * L ** 2) <= f_hi * 1.1:
            n += 1
        out += [b ** 2 / L ** 2 * math.sqrt(EI / M) / (2 * np.pi) for b in cantilever_roots(n)]
    for c in [math.sqrt(EA / M)] + ([math.sqrt(gj / rj)] if rj > 0 else []):
        k = 1
        while (2 * k - 1) * c / (4 * L) <= f_hi:
            out.append((2 * k - 1) * c / (4 * L))
            k += 1
    out = np.sort(out)
    return out[out <= f_hi]
