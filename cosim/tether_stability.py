"""The stability analyses of our tether models, built on :mod:`spintether_fmu.cosim.stability`: the
parameter sets of the sources, symmetries, mode labels and the quantities the papers plot.

Two-bar and one-bar tethers (Peláez et al.; spec ``two_bar.md``): the periodic orbit that
replaces the local vertical when a current flows, by half-period shooting with the mirror
symmetry ``(θ, φ)(ν + π) = (θ, −φ)(ν)``, its monodromy matrix and multipliers, and
``σ = (|λ| − 1)/ε³``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from .published import PROSEDS_MASS_RATIOS
from .stability import FixedPoint, Flow, linearize, periodic_orbit, state_names
from .sweep import PeriodicOrbitProblem

__all__ = [
    "TWO_PI", "TWO_BAR_SYMMETRY", "ONE_BAR_SYMMETRY", "PROSEDS", "PROSEDS_ROUNDED",
    "uniform_tether", "two_bar_modes", "one_bar_modes", "two_bar_problem",
    "one_bar_problem", "sigma", "inclination_parts", "TWO_BAR_STEP", "TWO_BAR_ORDER",
    "ONE_BAR_STEP", "ONE_BAR_ORDER", "FD_STEP", "orbit_fourier",
    "orbit_expansion", "orbit_normal", "euler_of_normal", "normal_of_euler", "SpinPlaneMap",
]

#: The period of the tether models' forcing, 2π (rad of argument of latitude: one orbit)
TWO_PI = 2 * math.pi

#: x(ν + π) = P x(ν): θ's and their rates keep their sign, φ's and their rates flip
TWO_BAR_SYMMETRY = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0)
#: The same mirror symmetry of the one-bar tether, diagonal of ``P`` over
#: ``(θ, φ, θ', φ')``
ONE_BAR_SYMMETRY = (1.0, -1.0, 1.0, -1.0)

#: The fixed-step shooting runs (``cs_fixed_step``): the two-bar and one-bar FMUs
#: integrate by Gragg-Bulirsch-Stoer extrapolation of a fixed order in equal steps, and the
#: monodromy is differenced with relative step FD_STEP (times the states' nominals; about
#: the cube root of the runs' rounding noise, ~1e-14 of the nominals, where the
#: differences' truncation and rounding errors balance).
#: Two-bar (lateral frequencies ω ≈ 9): order 12 in steps of π/40 (1480 right-hand sides
#: per half orbit); multipliers within 1.7e-9 (relative) of the variational equations and
#: |det M − 1| ≤ 3.4e-9 at seven points of the Fig. 5 range (three of them in
#: tests/test_stability_two_bar.py). One-bar (ω ≤ 2): order 10 in steps of π/20,
#: multipliers within 1.1e-10.
TWO_BAR_STEP = math.pi / 40
#: The GBS extrapolation order of the two-bar shooting runs (with TWO_BAR_STEP)
TWO_BAR_ORDER = 12
#: The fixed step of the one-bar shooting runs, π/20 (rad of argument of latitude)
ONE_BAR_STEP = math.pi / 20
#: The GBS extrapolation order of the one-bar shooting runs (with ONE_BAR_STEP)
ONE_BAR_ORDER = 10
#: The relative finite-difference step of the monodromy matrices (times the states'
#: nominals; see TWO_BAR_STEP)
FD_STEP = 3e-5
#: ProSEDS (paper, Fig. 3): L1 = 5 km conductive (10 kg), L2 = 10 km inert (2 kg),
#: m_B = 20.4 kg; ε2 = 0. The unrounded mass ratios give the paper's ω* values and the
#: digits of its periodic solution (eqs. 12-15; reproduction report, section 2).
PROSEDS = {"Lambda": 1 / 3, "delta1": 10 / 20.4, "delta2": 2 / 20.4}
#: the mass ratios as the paper prints them, δ1 ≃ 0.49, δ2 ≃ 0.098 (its ω2, ω4 example)
PROSEDS_ROUNDED = {"Lambda": 1 / 3, "delta1": PROSEDS_MASS_RATIOS.values[0],
                   "delta2": PROSEDS_MASS_RATIOS.values[1]}


def uniform_tether(delta: float) -> dict[str, float]:
    """The two-bar parameters of a tether conductive over its whole length (paper, eqs.
    16-19): Λ = 1/2, δ1 = δ2 = δ/2, f_e = 1/2; the current is ε1 = ε2 = ε.

    Parameters
    ----------
    delta : float
        The mass ratio ``δ = m_T/m_B`` of tether to end mass (dimensionless).

    Returns
    -------
    dict of str to float
        ``Lambda``, ``delta1``, ``delta2``, ``fe2``: parameters of ``TwoBarTether``.

    Examples
    --------
    >>> from spintether_fmu.cosim.tether_stability import uniform_tether
    >>> uniform_tether(0.5)
    {'Lambda': 0.5, 'delta1': 0.25, 'delta2': 0.25, 'fe2': 0.5}
    """
    return {"Lambda": 0.5, "delta1": delta / 2, "delta2": delta / 2, "fe2": 0.5}


def _modal_basis(model: str, parameters: Mapping[str, float], names_by_frequency):
    """Normal modes of the unforced linearization at the local vertical: eigenvectors as
    columns, each named after its frequency (``names_by_frequency``: list of
    (frequency, name) sorted by frequency)."""
    lin = linearize(model, np.zeros(len(state_names(model))), parameters=dict(parameters))
    lam, vec = np.linalg.eig(lin.A)
    freqs = np.abs(lam.imag)
    ranks = np.argsort(np.argsort(freqs, kind="stable"), kind="stable") // 2
    names = [names_by_frequency[r] for r in ranks]
    return vec, names


def two_bar_modes(parameters: Mapping[str, float]) -> tuple[np.ndarray, list[str]]:
    """The normal modes of the unforced two-bar tether at the local vertical, named.

    The four pairs by increasing frequency: √3 (rigid in-plane), 2 (rigid out-of-plane),
    ω2 (lateral in-plane), ω4 (lateral out-of-plane).

    Parameters
    ----------
    parameters : dict
        Parameters of ``TwoBarTether`` (mass ratios ``Lambda``, ``delta1``, ``delta2``,
        ...), e.g. :data:`PROSEDS`.

    Returns
    -------
    basis : numpy.ndarray
        The eigenvectors of the linearization (8 × 8, complex), as columns.
    names : list of str
        The name of each column's mode, for
        :func:`spintether_fmu.cosim.stability.label_modes`.

    Raises
    ------
    ValueError
        An unknown parameter.

    Examples
    --------
    >>> from spintether_fmu.cosim.tether_stability import PROSEDS, two_bar_modes
    >>> basis, names = two_bar_modes(PROSEDS)
    >>> sorted(set(names))
    ['lateral in-plane', 'lateral out-of-plane', 'rigid in-plane', 'rigid out-of-plane']
    """
    return _modal_basis("TwoBarTether", parameters, ["rigid in-plane", "rigid out-of-plane",
                                                     "lateral in-plane",
                                                     "lateral out-of-plane"])


def one_bar_modes() -> tuple[np.ndarray, list[str]]:
    """The normal modes of the unforced rigid tether (``OneBarTether``) at the local
    vertical: in-plane (frequency √3) and out-of-plane (2).

    Returns
    -------
    basis : numpy.ndarray
        The eigenvectors of the linearization (4 × 4, complex), as columns.
    names : list of str
        "in-plane" or "out-of-plane" for each column.

    Examples
    --------
    >>> from spintether_fmu.cosim.tether_stability import one_bar_modes
    >>> basis, names = one_bar_modes()
    >>> basis.shape, sorted(names)
    ((4, 4), ['in-plane', 'in-plane', 'out-of-plane', 'out-of-plane'])
    """
    return _modal_basis("OneBarTether", {}, ["in-plane", "out-of-plane"])


def two_bar_problem(parameters: Mapping[str, float], *, step: float = TWO_BAR_STEP,
                    scheme: str = "central", labels: bool = True) -> PeriodicOrbitProblem:
    """The sweep problem of the two-bar tether's periodic orbit and multipliers.

    Half-period shooting with :data:`TWO_BAR_SYMMETRY` in fixed GBS steps
    (:data:`TWO_BAR_ORDER`, :data:`FD_STEP`); grid points give ``inclination`` [rad],
    ``eps1``, ``eps2`` (dimensionless currents) and any other parameter.

    Parameters
    ----------
    parameters : dict
        Parameters of ``TwoBarTether`` common to all points (e.g. :data:`PROSEDS`).
    step : float
        The fixed integration step (rad of argument of latitude).
    scheme : {"central", "forward"}
        Finite differences of the monodromy.
    labels : bool
        Label each multiplier by the normal mode it continues (:func:`two_bar_modes`).

    Returns
    -------
    spintether_fmu.cosim.sweep.PeriodicOrbitProblem
        For :func:`spintether_fmu.cosim.sweep.sweep`.

    Raises
    ------
    ValueError
        With ``labels``: an unknown parameter.

    Examples
    --------
    >>> from spintether_fmu.cosim.tether_stability import PROSEDS, two_bar_problem
    >>> problem = two_bar_problem(PROSEDS, labels=False)
    >>> problem.model, problem.symmetry
    ('TwoBarTether', (1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0))
    """
    modes = two_bar_modes(parameters) if labels else None
    return PeriodicOrbitProblem("TwoBarTether", TWO_PI, dict(parameters),
                                symmetry=TWO_BAR_SYMMETRY, fixed_step=step,
                                order=TWO_BAR_ORDER, fd_step=FD_STEP, scheme=scheme,
                                modes=modes)


def one_bar_problem(*, step: float = ONE_BAR_STEP, scheme: str = "central"
                    ) -> PeriodicOrbitProblem:
    """The sweep problem of the rigid tether's periodic orbit and multipliers
    (``OneBarTether``, half-period shooting with :data:`ONE_BAR_SYMMETRY`, modes labelled
    by :func:`one_bar_modes`); grid points give ``inclination`` [rad] and ``eps``.

    Parameters
    ----------
    step : float
        The fixed integration step (rad of argument of latitude).
    scheme : {"central", "forward"}
        Finite differences of the monodromy.

    Returns
    -------
    spintether_fmu.cosim.sweep.PeriodicOrbitProblem
        For :func:`spintether_fmu.cosim.sweep.sweep`.

    Examples
    --------
    >>> from spintether_fmu.cosim.tether_stability import one_bar_problem
    >>> problem = one_bar_problem()
    >>> record, seed = problem({"inclination": 0.785, "eps": 0.02}, None)   # one point
    >>> sorted(set(record["labels"])), record["iterations"] > 0
    (['in-plane', 'out-of-plane'], True)
    >>> problem.close()
    """
    return PeriodicOrbitProblem("OneBarTether", TWO_PI, {}, symmetry=ONE_BAR_SYMMETRY,
                                fixed_step=step, order=ONE_BAR_ORDER, fd_step=FD_STEP,
                                scheme=scheme, modes=one_bar_modes())


def sigma(multipliers: Sequence[complex] | np.ndarray, eps: float) -> np.ndarray:
    """The paper's third-order coefficient ``σ = (|λ| − 1)/ε³`` of the multipliers' moduli.

    Parameters
    ----------
    multipliers : sequence of complex
        Floquet multipliers ``λ``.
    eps : float
        The dimensionless current ``ε`` of the orbit (nonzero).

    Returns
    -------
    numpy.ndarray
        ``σ`` of each multiplier (> 0: growing).

    Examples
    --------
    >>> from spintether_fmu.cosim.tether_stability import sigma
    >>> sigma([1.001, 0.999], 0.1).round(9)
    array([ 1., -1.])
    """
    return (np.abs(np.asarray(multipliers)) - 1.0) / eps**3


def orbit_fourier(flow: Flow, x0: Sequence[float], names: Sequence[str],
                  harmonics: int = 5, samples: int = 64, period: float = TWO_PI
                  ) -> dict[tuple[str, int, str], float]:
    """The Fourier coefficients of variables along a periodic orbit.

    Parameters
    ----------
    flow : spintether_fmu.cosim.stability.Flow
        The model's flow.
    x0 : sequence of float
        The orbit's start state at ``t = 0``.
    names : sequence of str
        The variables expanded (states or outputs).
    harmonics : int
        Harmonics ``n = 1 … harmonics`` kept (at most ``samples/2``).
    samples : int
        Equispaced samples over one period (FFT).
    period : float
        The period (FMU time units); the harmonics are of ``2π t/period``.

    Returns
    -------
    dict
        ``{(name, n, "cos"|"sin"): value}`` with ``u(ν) = c_0 + Σ (a_n cos nν + b_n sin
        nν)`` (``(name, 0, "cos")`` is ``c_0``), in the variables' units.

    Raises
    ------
    spintether_fmu.cosim.stability.FlowError
        The trajectory failed.

    Examples
    --------
    Without current the local vertical is the orbit; all its coefficients vanish:

    >>> from spintether_fmu.cosim.stability import Flow
    >>> from spintether_fmu.cosim.tether_stability import orbit_fourier
    >>> with Flow("OneBarTether") as flow:
    ...     c = orbit_fourier(flow, [0.0] * 4, ["theta"], harmonics=2)
    >>> sorted(c), float(max(abs(v) for v in c.values()))
    ([('theta', 0, 'cos'), ('theta', 1, 'cos'), ('theta', 1, 'sin'), ('theta', 2, 'cos'), ('theta', 2, 'sin')], 0.0)
    """
    times = np.linspace(0.0, period, samples + 1)
    values = flow.trajectory(x0, times, names)[:-1]
    spectrum = np.fft.rfft(values, axis=0) / samples
    out = {}
    for j, name in enumerate(names):
        out[(name, 0, "cos")] = spectrum[0, j].real
        for n in range(1, harmonics + 1):
            out[(name, n, "cos")] = 2 * spectrum[n, j].real
            out[(name, n, "sin")] = -2 * spectrum[n, j].imag
    return out


def orbit_expansion(model: str, parameters: Mapping[str, float],
                    current: Callable[[float], Mapping[str, float]], *,
                    symmetry: Sequence[float] = TWO_BAR_SYMMETRY,
                    names: Sequence[str] = ("theta1", "phi1", "theta2", "phi2"),
                    order: int = 5, harmonics: int = 5, eps_max: float = 0.2,
                    nodes: int = 14, step: float = math.pi / 80
                    ) -> dict[tuple[str, int, str], np.ndarray]:
    """The ε-expansion of the exact periodic orbit: ``{(name, n, cos|sin): [a_0, …,
    a_order]}`` with each Fourier coefficient ``= Σ_k a_k ε^k``.

    ``current(ε)`` gives the inputs (e.g. ``{"eps1": ε}``). The orbit is computed exactly
    (shooting) at ``nodes`` Chebyshev points of ``[−eps_max, eps_max]``, by continuation
    from ε = 0, and each Fourier coefficient is fitted by a polynomial of degree
    ``nodes − 1`` (exact interpolation: the error is that of the orbits, ~1e-12, divided by
    ``eps_max^k``, plus the series' tail beyond degree ``nodes − 1``).

    Parameters
    ----------
    model : str
        The model identifier (``TwoBarTether``, or ``OneBarTether`` with
        :data:`ONE_BAR_SYMMETRY` and its names).
    parameters : dict
        The model's parameters (e.g. :data:`PROSEDS` and ``inclination`` [rad]).
    current : callable
        ``current(ε)`` gives the inputs at ``ε``, e.g. ``lambda e: {"eps1": e}``.
    symmetry : sequence of float
        The diagonal of the half-period symmetry ``P``.
    names : sequence of str
        The variables expanded.
    order : int
        The highest power of ``ε`` returned.
    harmonics : int
        Fourier harmonics kept (see :func:`orbit_fourier`).
    eps_max : float
        Half-width of the interval of ``ε`` fitted.
    nodes : int
        Chebyshev nodes (orbits computed); the fit has degree ``nodes − 1 >= order``.
    step : float
        The fixed integration step (rad), with order :data:`TWO_BAR_ORDER`.

    Returns
    -------
    dict
        ``{(name, n, "cos"|"sin"): array of the coefficients a_0 … a_order}``.

    Raises
    ------
    spintether_fmu.cosim.stability.ConvergenceError
        Shooting fails at a node (e.g. ``eps_max`` too large).
    spintether_fmu.cosim.stability.FlowError
        A trajectory fails.

    Examples
    --------
    >>> ex = orbit_expansion("TwoBarTether", {**PROSEDS, "inclination": 0.5},
    ...                      lambda e: {"eps1": e})   # 14 orbits, seconds  # doctest: +SKIP
    """
    flow = Flow(model, parameters, current(0.0), fixed_step=step, order=TWO_BAR_ORDER)
    try:
        eps = eps_max * np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)
        coeffs = []
        for branch in (eps[eps > 0][::-1], eps[eps < 0]):     # continuation out from 0
            x, jac = np.zeros(flow.n), None
            for e in branch:
                flow.set(inputs=current(e))
                orbit = periodic_orbit(flow, TWO_PI, x, symmetry=symmetry, jacobian=jac,
                                       tol=1e-13)
                x, jac = orbit.x0, orbit.half_map
                coeffs.append((e, orbit_fourier(flow, x, list(names), harmonics)))
        coeffs.sort(key=lambda c: c[0])
        e = np.array([c[0] for c in coeffs])
        V = np.vander(e, nodes, increasing=True)
        return {key: np.linalg.solve(V, np.array([c[1][key] for c in coeffs]))[: order + 1]
                for key in coeffs[0][1]}
    finally:
        flow.close()


# ---- spinning tether: the averaged model's one-orbit map on the sphere ---------------------

def inclination_parts(expansions: Mapping[float, Mapping], comp: str, n: int, kind: str,
                      power: int, factors: Sequence[tuple[int, int]], scale: float
                      ) -> list[float]:
    """Split an ε-expansion coefficient into the paper's inclination terms.

    The coefficient of ``ε^power`` in harmonic ``n`` of ``comp`` is written as
    ``scale · Σ_k c_k cos^p_k i sin^q_k i`` and the ``c_k`` are solved for (one equation
    per inclination).

    Parameters
    ----------
    expansions : dict
        Inclinations [deg] to :func:`orbit_expansion` results (at least
        ``len(factors)`` of them).
    comp : str
        The variable (e.g. ``"theta1"``).
    n : int
        The harmonic.
    kind : {"cos", "sin"}
        Which coefficient of the harmonic.
    power : int
        The power of ``ε``.
    factors : sequence of (int, int)
        The exponents ``(p_k, q_k)`` of ``cos i`` and ``sin i`` of each term.
    scale : float
        The common factor of the printed form (e.g. 1/3).

    Returns
    -------
    list of float
        The ``c_k`` (from the first ``len(factors)`` inclinations); with a single factor,
        its value from each inclination separately (they agree if the form is right).

    Raises
    ------
    KeyError
        ``(comp, n, kind)`` is not in an expansion.
    numpy.linalg.LinAlgError
        The inclinations do not separate the terms.

    Examples
    --------
    A coefficient ``0.3 cos i`` recovered from two inclinations:

    >>> import math
    >>> from spintether_fmu.cosim.tether_stability import inclination_parts
    >>> ex = {d: {("theta1", 0, "cos"): [0.0, 0.3 * math.cos(math.radians(d))]}
    ...       for d in (30.0, 60.0)}
    >>> [round(c, 12) for c in inclination_parts(ex, "theta1", 0, "cos", 1, [(1, 0)], 1.0)]
    [0.3, 0.3]
    """
    rows, rhs = [], []
    for deg, ex in expansions.items():
        ci, si = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        rows.append([ci**p * si**q for p, q in factors])
        rhs.append(ex[(comp, n, kind)][power] / scale)
    if len(factors) == 1:
        return [b / row[0] for b, row in zip(rhs, rows)]
    k = len(factors)
    return list(np.linalg.solve(np.array(rows[:k]), np.array(rhs[:k])))


def orbit_normal(inclination: float) -> np.ndarray:
    """The unit normal of the orbit plane, ``k_O = (0, −sin i, cos i)`` in the inertial
    frame (RAAN = 0, spec).

    Parameters
    ----------
    inclination : float
        The orbit's inclination ``i`` [rad].

    Returns
    -------
    numpy.ndarray
        ``k_O`` (3 components).

    Examples
    --------
    >>> import math
    >>> from spintether_fmu.cosim.tether_stability import orbit_normal
    >>> orbit_normal(math.radians(30)).round(6)
    array([ 0.      , -0.5     ,  0.866025])
    """
    return np.array([0.0, -math.sin(inclination), math.cos(inclination)])


def euler_of_normal(k: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """The 3-1-3 angles ``(θ, β)`` of a spin-plane normal,
    ``k_B = (sin θ sin β, −cos θ sin β, cos β)`` (inverse of :func:`normal_of_euler`).

    Parameters
    ----------
    k : sequence of float
        A nonzero vector (normalized here), inertial components.

    Returns
    -------
    theta : float
        The node angle ``θ`` [rad], in ``(−π, π]``.
    beta : float
        The tilt ``β`` from the inertial ``z`` axis [rad], in ``[0, π]``.

    Examples
    --------
    >>> from spintether_fmu.cosim.tether_stability import euler_of_normal
    >>> theta, beta = euler_of_normal([0.0, -1.0, 1.0])
    >>> round(theta, 6), round(beta, 6)
    (0.0, 0.785398)
    """
    k = np.asarray(k, float) / np.linalg.norm(k)
    return math.atan2(k[0], -k[1]), math.acos(max(-1.0, min(1.0, k[2])))


def normal_of_euler(theta: float, beta: float) -> np.ndarray:
    """The spin-plane normal ``k_B = (sin θ sin β, −cos θ sin β, cos β)`` of the 3-1-3
    angles (the ``theta0, beta0`` parameters of ``SpinPlaneAveraged``).

    Parameters
    ----------
    theta : float
        The node angle ``θ`` [rad].
    beta : float
        The tilt ``β`` from the inertial ``z`` axis [rad].

    Returns
    -------
    numpy.ndarray
        The unit vector ``k_B``, inertial components.

    Examples
    --------
    >>> from spintether_fmu.cosim.tether_stability import normal_of_euler
    >>> normal_of_euler(0.0, 0.0)
    array([ 0., -0.,  1.])
    """
    return np.array([math.sin(theta) * math.sin(beta), -math.cos(theta) * math.sin(beta),
                     math.cos(beta)])


class SpinPlaneMap:
    """The one-orbit map ``k_B(ν = 0) ↦ k_B(ν = 2π)`` (``orbits = n``: its n-th iterate) of
    the averaged model
    (``SpinPlaneAveraged``, started at perigee) on the unit sphere, at fixed spin rate
    ``Ω`` (constant without current). The map is area preserving (spec); its fixed points
    are the spin plane's equilibria and one-orbit periodic motions, classified by the
    multipliers of its 2×2 Jacobian in a tangent-plane (gnomonic) chart.

    The FMU is started through its parameters ``theta0, beta0`` (its states have calculated
    initial values) and read through its unit-vector outputs ``kB_x, kB_y, kB_z``, so the
    map is regular at the poles too.

    Parameters
    ----------
    inclination : float
        The orbit's inclination [rad].
    eccentricity : float
        The orbit's eccentricity (0 <= e < 1).
    spin_rate : float
        The spin rate ``Ω`` (``spin_rate0``, per unit mean anomaly; nonzero).
    parameters : dict, optional
        Further parameters of ``SpinPlaneAveraged``.
    current : float
        The constant tether current ``I0`` [A] (0: ``Ω`` constant).
    step : float
        The fixed integration step (rad of true anomaly).
    fd_step : float
        The chart step of the finite-difference Jacobians (tangent-plane units).
    orbits : int
        Orbits per application of the map.

    Raises
    ------
    ValueError
        An unknown parameter or a bad step.

    Examples
    --------
    On a circular orbit without current the orbit normal is a fixed point (the spin
    plane stays in the orbit plane):

    >>> import math
    >>> from spintether_fmu.cosim.tether_stability import SpinPlaneMap, orbit_normal
    >>> spin_map = SpinPlaneMap(math.radians(30), 0.0, 8.0)
    >>> fp = spin_map.fixed_point(orbit_normal(math.radians(30)))
    >>> fp.x.round(6), fp.classify()
    (array([ 0.      , -0.5     ,  0.866025]), 'elliptic')
    >>> spin_map.close()
    """

    def __init__(self, inclination: float, eccentricity: float, spin_rate: float,
                 parameters: Mapping[str, float] | None = None, current: float = 0.0,
                 step: float = TWO_PI / 500, fd_step: float = 1e-5, orbits: int = 1):
        self.orbits = int(orbits)
        self.inclination, self.eccentricity, self.spin_rate = inclination, eccentricity, \
            spin_rate
        self.flow = Flow("SpinPlaneAveraged", {"inclination": inclination,
                                               "eccentricity": eccentricity,
                                               "spin_rate0": spin_rate, **(parameters or {})},
                         {"current": current}, start=("theta0", "beta0"),
                         observe=("kB_x", "kB_y", "kB_z"), fixed_step=step)
        self.h = fd_step

    def __call__(self, k: Sequence[float] | np.ndarray) -> np.ndarray:
        """The image of a spin-plane normal after ``orbits`` orbits.

        Parameters
        ----------
        k : sequence of float
            The normal ``k_B`` at perigee (nonzero; its direction is used).

        Returns
        -------
        numpy.ndarray
            ``k_B`` (unit vector) ``orbits`` orbits later.

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            The run failed.
        """
        return self.flow(euler_of_normal(k), 0.0, TWO_PI * self.orbits)

    @staticmethod
    def tangent_basis(k: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """An orthonormal basis ``(e1, e2)`` of the plane tangent to the sphere at ``k``,
        with ``k × e1 = e2`` for a unit ``k``.

        Parameters
        ----------
        k : sequence of float
            A unit vector.

        Returns
        -------
        e1, e2 : numpy.ndarray
            Unit vectors normal to ``k`` and to each other.

        Examples
        --------
        >>> from spintether_fmu.cosim.tether_stability import SpinPlaneMap
        >>> SpinPlaneMap.tangent_basis([0.0, 0.0, 1.0])
        (array([0., 1., 0.]), array([-1.,  0.,  0.]))
        """
        k = np.asarray(k, float)
        a = np.eye(3)[np.argmin(np.abs(k))]
        e1 = np.cross(k, a)
        e1 /= np.linalg.norm(e1)
        return e1, np.cross(k, e1)

    def chart(self, k: Sequence[float] | np.ndarray
              ) -> tuple[Callable[[np.ndarray], np.ndarray],
                         tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The map in the gnomonic chart centred on ``k``.

        Parameters
        ----------
        k : sequence of float
            The chart's centre on the sphere (nonzero; normalized here).

        Returns
        -------
        g : callable
            ``u ↦ g(u)``, tangent-plane coordinates (2 components) to those of the image
            (a fixed point of the map is ``g(u) = u``).
        frame : tuple of numpy.ndarray
            ``(k, e1, e2)``: the unit centre and the tangent basis of the chart.
        """
        k = np.asarray(k, float) / np.linalg.norm(k)
        e1, e2 = self.tangent_basis(k)

        def g(u):
            y = self(k + u[0] * e1 + u[1] * e2)
            return np.array([e1 @ y, e2 @ y]) / (k @ y)

        return g, (k, e1, e2)

    def jacobian(self, k: Sequence[float] | np.ndarray) -> np.ndarray:
        """The map's Jacobian at a fixed point, in its tangent chart (central
        differences of step ``fd_step``).

        Parameters
        ----------
        k : sequence of float
            A fixed point of the map (the chart's centre).

        Returns
        -------
        numpy.ndarray
            2 × 2 (determinant 1: the map preserves area).

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            A run failed.
        """
        g, _ = self.chart(k)
        J = np.empty((2, 2))
        for j in range(2):
            du = np.zeros(2)
            du[j] = self.h
            J[:, j] = (g(du) - g(-du)) / (2 * self.h)
        return J

    def fixed_point(self, guess: Sequence[float] | np.ndarray, tol: float = 1e-11,
                    max_iter: int = 30, max_step: float = 0.3) -> FixedPoint | None:
        """A fixed point of the map by Newton's method in tangent charts re-centred at
        every iterate.

        Parameters
        ----------
        guess : sequence of float
            The start on the sphere (nonzero; normalized here).
        tol : float
            Convergence: ``max |g(0)|`` in the chart below ``tol``.
        max_iter : int
            Newton steps at most.
        max_step : float
            The longest Newton step in the chart (steps are shortened to it).

        Returns
        -------
        spintether_fmu.cosim.stability.FixedPoint or None
            ``x`` = the unit vector ``k_B``, with the chart Jacobian and its multipliers;
            None if Newton does not converge from ``guess`` or its matrix is singular.

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            A run failed.
        """
        k = np.asarray(guess, float) / np.linalg.norm(guess)
        for it in range(max_iter):
            g, (k, e1, e2) = self.chart(k)
            r = g(np.zeros(2))
            if np.max(np.abs(r)) < tol:
                J = self.jacobian(k)
                return FixedPoint(k, J, np.linalg.eigvals(J), float(np.max(np.abs(r))), it)
            J = np.empty((2, 2))
            for j in range(2):
                du = np.zeros(2)
                du[j] = self.h
                J[:, j] = (g(du) - g(-du)) / (2 * self.h)
            try:
                du = np.linalg.solve(J - np.eye(2), -r)
            except np.linalg.LinAlgError:
                return None
            norm = np.linalg.norm(du)
            if norm > max_step:
                du *= max_step / norm
            k = k + du[0] * e1 + du[1] * e2
            k /= np.linalg.norm(k)
        return None

    def fixed_points(self, starts: int = 120, tol: float = 1e-11) -> list[FixedPoint]:
        """The fixed points Newton finds from points spread evenly on the sphere.

        Parameters
        ----------
        starts : int
            Start points on a Fibonacci lattice (plus ``±k_O``).
        tol : float
            Convergence of each Newton run (see :meth:`fixed_point`).

        Returns
        -------
        list of spintether_fmu.cosim.stability.FixedPoint
            Distinct fixed points (duplicates within 1e-6 merged), in order of discovery.

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            A run failed.
        """
        golden = math.pi * (3 - math.sqrt(5))
        seeds = [orbit_normal(self.inclination), -orbit_normal(self.inclination)]
        for j in range(starts):
            z = 1 - 2 * (j + 0.5) / starts
            r = math.sqrt(1 - z * z)
            seeds.append(np.array([r * math.cos(golden * j), r * math.sin(golden * j), z]))
        found = []
        for s in seeds:
            fp = self.fixed_point(s, tol=tol)
            if fp is not None and all(np.linalg.norm(fp.x - f.x) > 1e-6 for f in found):
                found.append(fp)
        return found

    def close(self) -> None:
        """Free the map's FMU instance."""
        self.flow.close()
