"""Free oscillations of the two-bar tether about the local vertical (paper eqs. 9-10, Fig. 2):
the frequencies of the unforced linearization from the FMU's exact Jacobian, and the
critical length ratio Λ* that minimizes the lateral frequencies, found numerically (not
from eq. 10).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .progress import Progress, quiet
from .published import FIG2A_MASS_RATIOS, uniform_lateral_frequency
from .stability import linearize
from .tether_stability import PROSEDS, PROSEDS_ROUNDED, uniform_tether

__all__ = ["free_frequencies", "CriticalLengthRatio", "critical_length_ratio",
           "UniformFrequency", "FreeOscillations", "free_oscillations"]


def free_frequencies(parameters: Mapping[str, float]) -> np.ndarray:
    """Frequencies (per orbital rate) of the unforced two-bar tether at the local vertical.

    Parameters
    ----------
    parameters : mapping
        ``Lambda``, ``delta1``, ``delta2`` (and any other parameter of TwoBarTether).

    Returns
    -------
    numpy.ndarray
        The four frequencies, ascending: rigid in-plane, rigid out-of-plane, lateral
        in-plane ω2, lateral out-of-plane ω4.
    """
    return linearize("TwoBarTether", np.zeros(8), parameters=dict(parameters)).frequencies()


@dataclass(frozen=True)
class CriticalLengthRatio:
    """The length ratio ``Λ* = L1/L`` at which the lateral frequencies are least.

    Attributes
    ----------
    delta1, delta2 : float
        Mass ratios of the two bars.
    length_ratio : float
        Λ*.
    omega2, omega4 : float
        The lateral frequencies at Λ*.
    """

    delta1: float
    delta2: float
    length_ratio: float
    omega2: float
    omega4: float


def critical_length_ratio(delta1: float, delta2: float) -> CriticalLengthRatio:
    """Λ* by minimizing the FMU's ω2(Λ) (bounded scalar minimization to 1e-7).

    Parameters
    ----------
    delta1, delta2 : float
        Mass ratios ``m1/m_B``, ``m2/m_B``.

    Returns
    -------
    CriticalLengthRatio
    """
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(lambda L: free_frequencies({"Lambda": L, "delta1": delta1,
                                                      "delta2": delta2})[2],
                          bounds=(0.05, 0.95), method="bounded", options={"xatol": 1e-7})
    w = free_frequencies({"Lambda": res.x, "delta1": delta1, "delta2": delta2})
    return CriticalLengthRatio(delta1, delta2, float(res.x), float(w[2]), float(w[3]))


@dataclass(frozen=True)
class UniformFrequency:
    """ω2 of the uniform tether: the FMU's and the paper's closed form.

    Attributes
    ----------
    delta : float
        The mass ratio ``δ = m_T/m_B``.
    ours : float
        ω2 from the FMU's linearization, per orbital rate.
    paper : float
        ω2 from the paper's formula after Fig. 2
        (:func:`spintether_fmu.cosim.published.uniform_lateral_frequency`).
    """

    delta: float
    ours: float
    paper: float


@dataclass
class FreeOscillations:
    """Section 1 of the reproduction report.

    Attributes
    ----------
    proseds_frequencies : numpy.ndarray
        The four frequencies of ProSEDS with the paper's rounded mass ratios.
    proseds_critical : CriticalLengthRatio
        Λ* of ProSEDS with the unrounded mass ratios.
    fig2a_critical : CriticalLengthRatio
        Λ* of Fig. 2a's mass ratios.
    uniform : list of UniformFrequency
    fig2a_length_ratios, fig2a_lateral : numpy.ndarray
        Fig. 2a: Λ grid and (ω2, ω4) along it (rows).
    uniform_mass_ratios, uniform_lateral : numpy.ndarray
        Fig. 2b: δ grid and (ω2, ω4) of the uniform tether along it.
    """

    proseds_frequencies: np.ndarray
    proseds_critical: CriticalLengthRatio
    fig2a_critical: CriticalLengthRatio
    uniform: list[UniformFrequency]
    fig2a_length_ratios: np.ndarray
    fig2a_lateral: np.ndarray
    uniform_mass_ratios: np.ndarray
    uniform_lateral: np.ndarray


def free_oscillations(full: bool = False, progress: Progress | None = None
                      ) -> FreeOscillations:
    """The free frequencies and critical length ratios of the paper's cases, and the
    curves of its Fig. 2.

    Parameters
    ----------
    full : bool
        Fine curves (43 values of Λ, 40 of δ) instead of the reduced ones (22, 16).
    progress : callable, optional
        Called with a short description before each sub-step.

    Returns
    -------
    FreeOscillations
    """
    step = progress or quiet
    step("ProSEDS frequencies and Λ*")
    proseds = free_frequencies(PROSEDS_ROUNDED)
    proseds_critical = critical_length_ratio(PROSEDS["delta1"], PROSEDS["delta2"])
    d1, d2 = FIG2A_MASS_RATIOS.values
    step("Fig. 2a Λ*")
    fig2a_critical = critical_length_ratio(d1, d2)
    uniform = [UniformFrequency(d, float(free_frequencies(uniform_tether(d))[2]),
                                uniform_lateral_frequency(d)) for d in (0.4, 1.0, 2.5)]
    step("Fig. 2a curve")
    lengths = np.linspace(0.08, 0.92, 43 if full else 22)
    lateral = np.array([free_frequencies({"Lambda": L, "delta1": d1, "delta2": d2})[2:]
                        for L in lengths])
    step("Fig. 2b curve")
    deltas = np.geomspace(0.1, 10, 40 if full else 16)
    uniform_lateral = np.array([free_frequencies(uniform_tether(d))[2:] for d in deltas])
    return FreeOscillations(proseds, proseds_critical, fig2a_critical, uniform, lengths,
                            lateral, deltas, uniform_lateral)
