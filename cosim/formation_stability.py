"""Stability of the tethered formation (TetheredFormation FMU, spec ``formation.md``,
thesis on the Likins-Pringle formation): the Floquet multipliers of the five-body model
about the Likins-Pringle motion, beside the rigid-body stability polynomial
``(s/ω_c)^4 + b1 (s/ω_c)^2 + b2 = 0``.

In the orbit frame the Likins-Pringle motion is periodic with the spin period
``T = 2π/|ν_s|``. The FMU computes its own consistent initial state (its states have
calculated start values), so the reference motion is its Co-Simulation run started at the
equilibrium with pretensioned tethers, and the monodromy matrix is the exponential
midpoint product of the FMU's exact Jacobians along it (``exponential_monodromy``): the
axial tether modes (20-60 rad/s, 1e4-1e5 times faster than ω_c) need not be resolved.
A rigid-body mode of frequency ``ω_k ω_c`` appears as the multipliers
``exp(±i ω_k ω_c T) = exp(±2πi ω_k/|ν̂_s|)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .stability import ModelView, Flow, exponential_monodromy, state_names

__all__ = ["FormationFloquet", "formation_floquet", "rigid_body_multipliers"]

MODEL = "TetheredFormation"


class FormationFloquet:
    """Monodromy matrix and multipliers of the five-body model over one spin period."""

    def __init__(self, parameters: Mapping[str, float], monodromy: np.ndarray,
                 period: float, calculated: dict, steps: int):
        self.parameters, self.monodromy, self.period = dict(parameters), monodromy, period
        self.calculated, self.steps = calculated, steps
        self.multipliers = np.linalg.eigvals(monodromy)

    def predicted(self) -> np.ndarray:
        """The rigid-body multipliers exp(±2πi ω_k/|ν̂_s|) from the FMU's modal
        frequencies (its calculated parameters, from the thesis's polynomial)."""
        return rigid_body_multipliers(self.calculated["axis_mode_freq_low"],
                                      self.calculated["axis_mode_freq_high"],
                                      self.calculated["spin_ratio"])

    def match(self) -> np.ndarray:
        """Distance from each predicted rigid-body multiplier to the nearest computed one."""
        lam = self.multipliers
        return np.array([np.min(np.abs(lam - p)) for p in self.predicted()])

    @property
    def max_modulus(self) -> float:
        return float(np.max(np.abs(self.multipliers)))


def rigid_body_multipliers(w_low: float, w_high: float, spin_ratio: float) -> np.ndarray:
    phase = 2 * np.pi / abs(spin_ratio)
    return np.array([np.exp(s * 1j * phase * w) for w in (w_low, w_high) for s in (1, -1)])


def formation_floquet(parameters: Mapping[str, float] | None = None, steps: int = 720,
                      tolerance: float = 1e-10) -> FormationFloquet:
    """Floquet analysis of the five-body model about the Likins-Pringle motion
    (``pretension_fraction = 1``: the tethers start stretched as the rigid motion needs, so
    the axial modes are not excited)."""
    params = {"pretension_fraction": 1.0, "tilt0": 0.0, **(parameters or {})}
    names = state_names(MODEL)
    flow = Flow(MODEL, params, start=[], observe=names, tolerance=tolerance)
    try:
        flow([], 0.0, 0.0)
        calc = dict(zip(["omega_c", "spin_rate", "axis_mode_freq_low", "axis_mode_freq_high",
                         "half_cone_angle", "k_t", "stability_b1", "stability_b2"],
                        flow.inst.get(["omega_c", "spin_rate", "axis_mode_freq_low",
                                       "axis_mode_freq_high", "half_cone_angle", "k_t",
                                       "stability_b1", "stability_b2"])))
        calc["spin_ratio"] = calc["spin_rate"] / calc["omega_c"]
        period = 2 * math.pi / abs(calc["spin_rate"])
        edges = np.linspace(0.0, period, steps + 1)
        mids = 0.5 * (edges[:-1] + edges[1:])
        traj = flow.trajectory([], np.concatenate([[0.0], mids]), names)[1:]
    finally:
        flow.close()
    view = ModelView(MODEL, params)
    try:
        M = exponential_monodromy(view, edges, traj)
    finally:
        view.close()
    return FormationFloquet(params, M, period, calc, steps)
