"""Shared helpers of the spinning-tether tests: FMU runs and independent numpy references.

The references here are written from the spec's equations, not from model.c: the slides'
Euler-angle form, the regular vector form, and the spin-averaged vector form."""

from __future__ import annotations

import numpy as np

from spintether_fmu.fmi import ExtractedFMU, open_fmu

DEG = np.pi / 180.0
#: the spec's example tether: m_S = 100 kg, m_B = 20 kg, m_t = 10 kg
EXAMPLE_MASSES = dict(mass_S=100.0, mass_B=20.0, mass_tether=10.0)


def extracted(name: str) -> ExtractedFMU:
    """The model's FMU, built if stale, through the one loader (unpacked once, extracted
    again when it was rebuilt)."""
    return open_fmu(name)


def run_cs(name: str, parameters: dict, times, outputs, inputs: dict | None = None,
           tolerance: float = 1e-10) -> dict[str, np.ndarray]:
    """Co-simulate ``name`` with constant inputs and return ``outputs`` at ``times``
    (the first time is the start time)."""
    times = np.asarray(times, dtype=float)
    params = dict(parameters, cs_tolerance=tolerance)
    with extracted(name).instantiate("CoSimulation") as inst:
        inst.initialize(params, start_time=float(times[0]))
        inst.set(inputs or {})
        rows = [inst.get(list(outputs))]
        for t0, t1 in zip(times[:-1], times[1:]):
            inst.do_step(float(t0), float(t1 - t0))
            rows.append(inst.get(list(outputs)))
    data = np.array(rows)
    return {n: data[:, j] for j, n in enumerate(outputs)}


# -- geometry of the spec ----------------------------------------------------------------

def spin_normal(theta, beta):
    """kB = (sin th sin be, -cos th sin be, cos be)."""
    return np.array([np.sin(theta) * np.sin(beta), -np.cos(theta) * np.sin(beta), np.cos(beta)])


def tether_direction(theta, beta, phi):
    """iB = R e_x for R = Rz(theta) Rx(beta) Rz(phi) (3-1-3)."""
    ct, st, cb, sb, cp, sp = (np.cos(theta), np.sin(theta), np.cos(beta), np.sin(beta),
                              np.cos(phi), np.sin(phi))
    return np.array([ct * cp - st * cb * sp, st * cp + ct * cb * sp, sb * sp])


def zenith(nu, inc):
    """i_O = u_r = (cos nu, cos i sin nu, sin i sin nu)."""
    return np.array([np.cos(nu), np.cos(inc) * np.sin(nu), np.sin(inc) * np.sin(nu)])


def orbit_normal(inc):
    return np.array([0.0, -np.sin(inc), np.cos(inc)])


def field_direction(u, um=(0.0, 0.0, 1.0)):
    """b = u_m - 3 (u_m . u) u (non-tilted dipole: u_m = k_I)."""
    um = np.asarray(um, dtype=float)
    return um - 3.0 * (um @ u) * u


def kepler_true_anomaly(tau, e):
    """Accumulated true anomaly at mean anomaly tau (Newton on Kepler's equation)."""
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    turns = np.floor((tau + np.pi) / (2 * np.pi))
    M = tau - 2 * np.pi * turns
    E = np.where(e < 0.8, M, np.pi * np.sign(M))
    for _ in range(60):
        E = E - (E - e * np.sin(E) - M) / (1 - e * np.cos(E))
    nu = 2 * np.arctan2(np.sqrt(1 + e) * np.sin(E / 2), np.sqrt(1 - e) * np.cos(E / 2))
    return nu + 2 * np.pi * turns


def angle_between(a, b):
    """Angles [rad] between rows of unit vectors a and b."""
    c = np.clip(np.sum(np.atleast_2d(a) * np.atleast_2d(b), axis=1), -1.0, 1.0)
    return np.arccos(c)


# -- independent right-hand sides ----------------------------------------------------------

def full_regular_rhs(tau, y, inc, e, eps):
    """d/dtau of (iB, h, nu): iB' = h x iB, h' = M_g + M_e (spec, "Full equations")."""
    iB, h, nu = y[:3], y[3:6], y[6]
    n = iB / np.linalg.norm(iB)
    u = zenith(nu, inc)
    ar = (1 + e * np.cos(nu)) / (1 - e * e)
    b = field_direction(u)
    M = 3 * ar ** 3 * (n @ u) * np.cross(n, u) + eps * ar ** 3 * ((n @ b) * n - b)
    return np.r_[np.cross(h, iB), M, (1 + e * np.cos(nu)) ** 2 / (1 - e * e) ** 1.5]


def averaged_rhs(nu, k, inc, e, Omega):
    """dkB/dnu = -(Kt/2 Omega)(kB . i_O)(kB x i_O) (spec, "Averaged model", no current)."""
    u = zenith(nu, inc)
    Kt = 3 * (1 + e * np.cos(nu)) / (1 - e * e) ** 1.5
    return -(Kt / (2 * Omega)) * (k @ u) * np.cross(k, u)
