"""Orbital maneuvering with a spinning electrodynamic tether: the optimal spin plane and
the performance of the three strategies of the spec (``orbital_maneuvering.md``).

For a spin-plane normal ``k`` held fixed and a first-harmonic amplitude ``|c| ≤ I1``, the
fastest rate of an element ``q`` is ``(L I1/(2m)) |P⊥(k) w|``, ``w = B × g_q``, ``P⊥ = 1 − k kᵀ``
(``|P⊥ w| = |k × w|``), reached by ``c = ±I1 P⊥w/|P⊥w|``. Its time average over one orbit
is the performance ``R_q(k)`` of that spin plane; the references are the hanging tether
(``(L I1/m)⟨|(u_r × B)·g_q|⟩``) and the spin plane in the orbit plane (``k = ĥ``).

The orbit, the field ``B`` and the Gauss vectors ``g_q`` are not written again here: they are
the outputs of ``SpinningTetherOrbit`` sampled along one orbit of the FMU (no current, so
the orbit is the Keplerian one, or its J2-perturbed version with ``j2 > 0``), uniformly in
time (the time average is then the mean of the samples: the periodic trapezoidal rule).
The quadrature over the orbit and over the sphere of normals is one array operation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from spintether_fmu.checks import choice
from spintether_fmu.spinning_orbit import normal_angles, spinning_orbit_parameters

from .stability import Flow

__all__ = ["ELEMENTS", "OrbitSamples", "SpinPlaneOptimum", "sample_orbit", "spin_plane_rates",
           "orbit_plane_rate", "hanging_rate", "optimal_spin_plane", "neutral_spin_plane",
           "performance_table", "performance_cells", "markdown_table", "format_performance", "plot_rate_map", "plot_performance"]

MODEL = "SpinningTetherOrbit"
#: the elements of the analysis: Gauss-vector output prefix, unit of a change, display
ELEMENTS = {"a": ("gauss_a", "m", "semi-major axis"), "i": ("gauss_i", "rad", "inclination"),
            "raan": ("gauss_raan", "rad", "right ascension of the node")}
_VECTORS = ("r", "v", "field", "gauss_a", "gauss_i", "gauss_raan")


def _xyz(prefix: str) -> list[str]:
    return [f"{prefix}_{ax}" for ax in "xyz"]


@dataclass
class OrbitSamples:
    """One orbit of ``SpinningTetherOrbit`` without current, sampled uniformly in time.

    Attributes
    ----------
    tau : array (N,)
        FMU times (``τ = ω_0 t``), ``τ_k = 2π k/N``.
    r, v, field, gauss_a, gauss_i, gauss_raan : arrays (N, 3)
        Position [m], velocity [m/s], geomagnetic field [T], Gauss vectors (``dq/dt =
        g_q · f`` for a force per unit mass ``f``): [s] for ``a``, [rad s/m] for ``i``
        and ``raan``.
    parameters : dict
        The FMU parameters of the run.
    mass, length, period : float
        Total mass [kg], tether length [m], initial orbital period ``2π/ω_0`` [s].
    """

    tau: np.ndarray
    r: np.ndarray
    v: np.ndarray
    field: np.ndarray
    gauss_a: np.ndarray
    gauss_i: np.ndarray
    gauss_raan: np.ndarray
    parameters: dict
    mass: float
    length: float
    period: float

    @property
    def zenith(self) -> np.ndarray:
        """Unit local vertical ``u_r = r/|r|`` at each sample, array (N, 3)."""
        return self.r / np.linalg.norm(self.r, axis=1, keepdims=True)

    @property
    def orbit_normal(self) -> np.ndarray:
        """Osculating orbit normal ``ĥ`` at each sample."""
        h = np.cross(self.r, self.v)
        return h / np.linalg.norm(h, axis=1, keepdims=True)

    def gauss(self, element: str) -> np.ndarray:
        """The Gauss vectors ``g_q`` of one element at each sample.

        Parameters
        ----------
        element : {"a", "i", "raan"}
            Semi-major axis, inclination or right ascension of the node.

        Returns
        -------
        numpy.ndarray
            Array (N, 3): ``dq/dt = g_q · f`` for a perturbing force per unit mass ``f``
            [m/s²]; in s for ``a`` (``q`` in m), in rad s/m for ``i`` and ``raan``.

        Raises
        ------
        ValueError
            ``element`` is not one of :data:`ELEMENTS`.
        """
        return getattr(self, _element(element)[0])


def _element(element: str) -> tuple[str, str, str]:
    return ELEMENTS[choice("element", element, list(ELEMENTS))]


def sample_orbit(parameters: Mapping[str, float] | None = None, samples: int = 360,
                 tolerance: float = 1e-10) -> OrbitSamples:
    """Run ``SpinningTetherOrbit`` for one initial orbit (``τ`` from 0 to 2π) without
    current and read the orbit, the field and the Gauss vectors at ``samples`` times.

    Parameters
    ----------
    parameters : dict, optional
        FMU parameters (e.g. :func:`spintether_fmu.spinning_orbit.spinning_orbit_parameters`);
        default: the FMU's (the spec's example at 700 km, 60°). The spin does not enter the
        samples; it is set to rest (``spin_rate0 = 0``) so that the run is cheap.
    samples : int
        Number of sample times (>= 16).
    tolerance : float
        ``cs_tolerance`` of the run.

    Returns
    -------
    OrbitSamples
        The ``samples`` points ``τ_k = 2π k/N`` (``τ = 2π`` left out: it repeats
        ``τ = 0`` in the periodic average), with the run's parameters, the total mass,
        the tether length and the initial orbital period.

    Raises
    ------
    ValueError
        If ``samples < 16``, a current is given in ``parameters``, or a parameter is not
        one of the FMU's.
    spintether_fmu.cosim.stability.FlowError
        The FMU refused the parameters or the run.

    Examples
    --------
    >>> from spintether_fmu.cosim.maneuvering import sample_orbit
    >>> orbit = sample_orbit(samples=32)      # the FMU's defaults: 700 km, 60°
    >>> orbit.r.shape, orbit.mass, orbit.length, round(orbit.period)
    ((32, 3), 130.0, 1000.0, 5926)
    """
    if int(samples) < 16:
        raise ValueError(f"samples = {samples}: need at least 16 over the orbit")
    values = dict(parameters or {})
    currents = [k for k in values if k.startswith("current") and k != "current_limit"
                and values[k]]
    if currents:
        raise ValueError(f"{', '.join(currents)} given: the orbit is sampled without current")
    values["spin_rate0"] = 0.0
    tau = 2.0 * math.pi * np.arange(int(samples) + 1) / int(samples)
    names = [n for p in _VECTORS for n in _xyz(p)]
    with Flow(MODEL, values, start=[], observe=["mean_motion"], tolerance=tolerance) as flow:
        y = flow.trajectory([], tau, names)[:-1]
        mean_motion, mass, length = flow.inst.get(["mean_motion", "mass_total", "length"])
    cols = {p: y[:, 3 * k:3 * k + 3] for k, p in enumerate(_VECTORS)}
    return OrbitSamples(tau[:-1], cols["r"], cols["v"], cols["field"], cols["gauss_a"],
                        cols["gauss_i"], cols["gauss_raan"], values, float(mass),
                        float(length), 2.0 * math.pi / float(mean_motion))


def spin_plane_rates(orbit: OrbitSamples, element: str, normals, current: float = 1.0
                     ) -> np.ndarray:
    """``R_q(k)`` for each normal: the orbit-averaged best rate of ``element`` with the spin
    plane held at ``k`` and the first harmonic ``|c| ≤ current`` [A].

    Parameters
    ----------
    orbit : OrbitSamples
    element : "a", "i" or "raan"
    normals : array (M, 3) or (3,)
        Unit spin-plane normals (inertial), held fixed over the orbit (for the spin plane
        in the moving orbit plane see :func:`orbit_plane_rate`).
    current : float
        First-harmonic amplitude bound ``I1`` [A].

    Returns
    -------
    array (M,)
        Rates [m/s or rad/s], ``(L I1/(2m)) ⟨|k × (B × g_q)|⟩``.
    """
    k = np.atleast_2d(np.asarray(normals, float))
    w = np.cross(orbit.field, orbit.gauss(element))          # (N, 3)
    kw = k @ w.T                                              # (M, N)
    perp = np.sqrt(np.maximum(np.sum(w * w, axis=1)[None, :] - kw * kw, 0.0))
    return 0.5 * orbit.length * current / orbit.mass * perp.mean(axis=1)


def orbit_plane_rate(orbit: OrbitSamples, element: str, current: float = 1.0) -> float:
    """``R_q`` with the spin plane in the (osculating) orbit plane at every sample.

    The normal ``k = ĥ`` follows the orbit normal (a reference strategy of the spec);
    the rate is ``(L I1/(2m)) ⟨|ĥ × (B × g_q)|⟩``.

    Parameters
    ----------
    orbit : OrbitSamples
        One sampled orbit (:func:`sample_orbit`).
    element : {"a", "i", "raan"}
        The element changed.
    current : float
        First-harmonic amplitude bound ``I1`` [A].

    Returns
    -------
    float
        Orbit-averaged best rate [m/s for ``a``, rad/s for ``i``, ``raan``] (>= 0).

    Raises
    ------
    ValueError
        ``element`` is not one of :data:`ELEMENTS`.

    Examples
    --------
    >>> from spintether_fmu.cosim.maneuvering import (hanging_rate, orbit_plane_rate,
    ...                                               sample_orbit)
    >>> orbit = sample_orbit(samples=32)
    >>> round(orbit_plane_rate(orbit, "a") * orbit.period)    # m per orbit at 1 A
    485
    >>> round(hanging_rate(orbit, "a") * orbit.period)
    970
    """
    w = np.cross(orbit.field, orbit.gauss(element))
    perp = np.linalg.norm(np.cross(orbit.orbit_normal, w), axis=1)
    return float(0.5 * orbit.length * current / orbit.mass * perp.mean())


def hanging_rate(orbit: OrbitSamples, element: str, current: float = 1.0) -> float:
    """The hanging (local-vertical) tether's best rate, ``(L I1/m)⟨|(u_r × B)·g_q|⟩``: the
    whole current along one direction, its sign chosen at each instant (analytical rate on
    the sampled orbit; the tether is assumed to hang exactly vertical).

    Parameters
    ----------
    orbit, element
        As for :func:`orbit_plane_rate`.
    current : float
        The current bound ``I1`` [A], all of it along the tether.

    Returns
    -------
    float
        Orbit-averaged best rate, in the units of :func:`orbit_plane_rate` (>= 0).

    Raises
    ------
    ValueError
        As for :func:`orbit_plane_rate`.

    Examples
    --------
    See :func:`orbit_plane_rate`.
    """
    proj = np.einsum("ij,ij->i", np.cross(orbit.zenith, orbit.field), orbit.gauss(element))
    return float(orbit.length * current / orbit.mass * np.abs(proj).mean())


def _orbit_frame(orbit: OrbitSamples) -> np.ndarray:
    """Rows: node line, 90° ahead in the plane, orbit normal (at the first sample)."""
    h = orbit.orbit_normal[0]
    node = np.array([-h[1], h[0], 0.0])
    node = node / np.linalg.norm(node) if np.linalg.norm(node) > 1e-12 else np.array([1.0, 0, 0])
    return np.array([node, np.cross(h, node), h])


def _hemisphere(frame: np.ndarray, step_deg: float):
    """A regular (azimuth, elevation) grid of normals in the orbital frame: azimuth in the
    orbit plane from the node, elevation toward ĥ, over the hemisphere (k and −k are one
    plane)."""
    az = np.radians(np.arange(0.0, 360.0, step_deg))
    el = np.radians(np.arange(0.0, 90.0 + 1e-9, step_deg))
    A, E = np.meshgrid(az, el, indexing="ij")
    local = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], axis=-1)
    return az, el, local @ frame


@dataclass
class SpinPlaneOptimum:
    """The optimal spin plane of one element on one orbit (:func:`optimal_spin_plane`).

    Rates are orbit averages [m/s for ``a``, rad/s for ``i``, ``raan``]; ``per_orbit``
    multiplies by the initial orbital period.

    Attributes
    ----------
    element : str
        ``"a"``, ``"i"`` or ``"raan"``.
    current : float
        First-harmonic amplitude bound ``I1`` [A].
    normal : numpy.ndarray
        ``k*``, the optimal spin-plane normal: inertial unit vector (3,), signed so that
        ``k* · ĥ >= 0``.
    rate : float
        ``R_q(k*)``, the optimizer's rate.
    grid_normal : numpy.ndarray
        The best normal of the hemisphere grid (3,).
    grid_rate : float
        ``R_q`` there.
    rate_orbit_plane : float
        The rate with the spin plane in the orbit plane (:func:`orbit_plane_rate`).
    rate_hanging : float
        The hanging tether's rate (:func:`hanging_rate`).
    neutral_normal : numpy.ndarray
        The best normal ``k ⊥ ĥ`` (a plane containing ĥ: no mean gravity-gradient drift,
        :func:`neutral_spin_plane`).
    rate_neutral : float
        ``R_q`` there.
    period : float
        Initial orbital period ``2π/ω_0`` [s].
    frame : numpy.ndarray
        Orbital frame (3, 3), rows: node line, 90° ahead in the orbit plane, ``ĥ``
        (at the first sample).
    azimuth, elevation : numpy.ndarray
        Grid axes [rad]: azimuth in the orbit plane from the node, elevation toward ĥ.
    grid_rates : numpy.ndarray
        ``R_q`` on the grid, shape (len(azimuth), len(elevation)).
    optimizer : dict
        L-BFGS-B's ``success`` (bool), ``iterations`` (int) and ``message`` (str).
    """

    element: str
    current: float
    normal: np.ndarray
    rate: float
    grid_normal: np.ndarray
    grid_rate: float
    rate_orbit_plane: float
    rate_hanging: float
    neutral_normal: np.ndarray
    rate_neutral: float
    period: float
    frame: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray
    grid_rates: np.ndarray
    optimizer: dict = field(default_factory=dict)

    def per_orbit(self, rate: float) -> float:
        """The change of the element in one initial orbital period at ``rate``.

        Parameters
        ----------
        rate : float
            A rate of this optimum (m/s for ``a``, rad/s for ``i``, ``raan``).

        Returns
        -------
        float
            ``rate * period``: m (``a``) or rad (``i``, ``raan``) per orbit.
        """
        return rate * self.period

    @property
    def angles(self) -> tuple[float, float]:
        """3-1-3 angles ``(θ, β)`` [rad] of ``k*`` (inertial)."""
        return normal_angles(self.normal)

    @property
    def orbital_angles(self) -> tuple[float, float]:
        """``k*`` in the orbital frame: azimuth from the node in the orbit plane and
        elevation toward ĥ [rad] (``elevation = 90°``: spin plane = orbit plane)."""
        x, y, z = self.frame @ self.normal
        return math.atan2(y, x) % (2 * math.pi), math.asin(max(-1.0, min(1.0, z)))


def optimal_spin_plane(orbit: OrbitSamples | Mapping[str, float] | None = None,
                       element: str = "a", current: float = 1.0, *, samples: int = 360,
                       grid_step_deg: float = 2.0) -> SpinPlaneOptimum:
    """The spin plane that maximizes the orbit-averaged rate ``R_q(k)`` of ``element``.

    The map ``R_q`` is evaluated on a regular grid of the hemisphere (``grid_step_deg``);
    from its best point L-BFGS-B maximizes ``R_q(x/|x|)`` over ``x ∈ R³`` with the exact
    gradient ``∇R = −(L I1/2m)⟨(k·w) P⊥w/|k × w|⟩``; the optimizer's result is kept only if it
    is at least the grid's best (it always was in our tests: the grid confirms it globally,
    the optimizer refines it locally).

    Parameters
    ----------
    orbit : OrbitSamples or dict of FMU parameters, optional
        A sampled orbit (:func:`sample_orbit`), or the parameters to sample one with
        (default: the FMU's defaults, the spec's example at 700 km, 60°).
    element : "a", "i" or "raan"
    current : float
        First-harmonic amplitude bound ``I1`` [A] (> 0).
    samples : int
        Samples over the orbit when ``orbit`` is not sampled yet.
    grid_step_deg : float
        Spacing of the global grid [deg].

    Returns
    -------
    SpinPlaneOptimum
        ``k*`` and its rate, the grid's best, the references (orbit plane, hanging,
        best plane containing ĥ) and the whole grid map.

    Raises
    ------
    ValueError
        For an unknown element or a current that is not > 0 (or, when an orbit is
        sampled, a bad parameter: :func:`sample_orbit`).
    spintether_fmu.cosim.stability.FlowError
        The orbit could not be sampled.

    Examples
    --------
    >>> from spintether_fmu.cosim.maneuvering import optimal_spin_plane, sample_orbit
    >>> import math
    >>> opt = optimal_spin_plane(sample_orbit(samples=32), "a", grid_step_deg=10.0)
    >>> round(opt.per_orbit(opt.rate)), round(opt.per_orbit(opt.rate_hanging))  # m/orbit
    (1208, 970)
    >>> [round(math.degrees(angle), 1) for angle in opt.orbital_angles]
    [270.0, 16.1]
    """
    from scipy.optimize import minimize

    _element(element)
    if not current > 0:
        raise ValueError(f"current = {current!r} A: must be > 0")
    if not isinstance(orbit, OrbitSamples):
        orbit = sample_orbit(orbit, samples)
    frame = _orbit_frame(orbit)
    az, el, normals = _hemisphere(frame, grid_step_deg)
    rates = spin_plane_rates(orbit, element, normals.reshape(-1, 3), current
                             ).reshape(normals.shape[:2])
    j = np.unravel_index(np.argmax(rates), rates.shape)
    k_grid, r_grid = normals[j], float(rates[j])
    w = np.cross(orbit.field, orbit.gauss(element))
    scale = 0.5 * orbit.length * current / orbit.mass
    typical = max(r_grid, 1e-300)

    def objective(x):
        nx = np.linalg.norm(x)
        k = x / nx
        kw = w @ k
        perp = np.sqrt(np.maximum(np.sum(w * w, axis=1) - kw * kw, 1e-300))
        value = scale * perp.mean()
        dk = -scale * np.mean((kw / perp)[:, None] * w, axis=0)
        dx = (dk - k * (k @ dk)) / nx
        return -value / typical, -dx / typical

    res = minimize(objective, k_grid, jac=True, method="L-BFGS-B",
                   options=dict(ftol=1e-14, gtol=1e-12, maxiter=200))
    k_opt = res.x / np.linalg.norm(res.x)
    r_opt = float(spin_plane_rates(orbit, element, k_opt, current)[0])
    if r_opt < r_grid:
        k_opt, r_opt = k_grid, r_grid
    if k_opt @ frame[2] < 0:
        k_opt = -k_opt
    return SpinPlaneOptimum(
        element=element, current=float(current), normal=k_opt, rate=r_opt,
        grid_normal=k_grid, grid_rate=r_grid,
        rate_orbit_plane=orbit_plane_rate(orbit, element, current),
        **dict(zip(("neutral_normal", "rate_neutral"), neutral_spin_plane(orbit, element,
                                                                          current))),
        rate_hanging=hanging_rate(orbit, element, current), period=orbit.period, frame=frame,
        azimuth=az, elevation=el, grid_rates=rates,
        optimizer=dict(success=bool(res.success), iterations=int(res.nit),
                       message=str(res.message)))


def neutral_spin_plane(orbit: OrbitSamples, element: str = "a", current: float = 1.0
                       ) -> tuple[np.ndarray, float]:
    """The best spin plane that contains the orbit normal ĥ (``k ⊥ ĥ``) and its rate.

    Why these planes (derived here; the spec does not ask for them): on a circular orbit
    the orbit-averaged gravity-gradient torque on the spin plane is
    ``−(K̃/2)⟨(k·u)(k × u)⟩ = (3/4)(k·ĥ)(k × ĥ)``, which precesses ``k`` about ``ĥ`` at a rate
    ``∝ k·ĥ``: the planes with ``k ⊥ ĥ`` are the ones that a free spinning tether keeps
    (on average), and the only ones besides the orbit plane that need no attitude current.

    Parameters
    ----------
    orbit, element, current
        As for :func:`orbit_plane_rate`.

    Returns
    -------
    (normal, rate)
        The unit normal (inertial) and ``R_q`` there [unit/s], from a 0.25° scan of the
        ring refined by a bounded scalar search.

    Raises
    ------
    ValueError
        As for :func:`orbit_plane_rate`.
    """
    from scipy.optimize import minimize_scalar

    frame = _orbit_frame(orbit)

    def ring(angle):
        return np.cos(angle) * frame[0] + np.sin(angle) * frame[1]

    angles = np.radians(np.arange(0.0, 180.0, 0.25))
    rates = spin_plane_rates(orbit, element, ring(angles[:, None]).reshape(-1, 3), current)
    j = int(np.argmax(rates))
    step = angles[1] - angles[0]
    res = minimize_scalar(lambda a: -spin_plane_rates(orbit, element, ring(a), current)[0],
                          bounds=(angles[j] - step, angles[j] + step), method="bounded",
                          options=dict(xatol=1e-10))
    if -res.fun >= rates[j]:
        return ring(res.x), float(-res.fun)
    return ring(angles[j]), float(rates[j])


def performance_table(inclinations_deg: Sequence[float] = tuple(range(0, 91, 10)),
                      elements: Sequence[str] = ("a", "i"), current: float = 1.0,
                      samples: int = 360, **orbit: float) -> list[dict]:
    """The spec's comparison: hanging EDT vs spin plane = orbit plane vs optimal spin plane.

    Parameters
    ----------
    inclinations_deg : floats
        Inclinations of the circular orbits [deg].
    elements : "a", "i", "raan"
    current : float
        Peak current ``I1`` [A], the same for the three strategies.
    samples : int
        Samples over each orbit.
    **orbit :
        Keywords of :func:`spintether_fmu.spinning_orbit.spinning_orbit_parameters`
        (default: the spec's example tether at 700 km).

    Returns
    -------
    list of dict
        One row per (element, inclination): the three changes per orbit (m or rad), the
        ratio optimal/hanging, ``k*`` (orbital azimuth and elevation, deg) and the
        optimizer/grid agreement.
    """
    rows = []
    for inc in inclinations_deg:
        sampled = sample_orbit(spinning_orbit_parameters(inclination_deg=float(inc), **orbit),
                               samples)
        for element in elements:
            opt = optimal_spin_plane(sampled, element, current)
            az, el = opt.orbital_angles
            rows.append(dict(
                element=element, inclination_deg=float(inc),
                hanging=opt.per_orbit(opt.rate_hanging),
                orbit_plane=opt.per_orbit(opt.rate_orbit_plane),
                optimal=opt.per_orbit(opt.rate), neutral=opt.per_orbit(opt.rate_neutral),
                gain_over_hanging=(opt.rate / opt.rate_hanging
                                   if opt.rate_hanging > 1e-9 * opt.rate
                                   else math.inf if opt.rate > 0 else math.nan),
                azimuth_deg=math.degrees(az), elevation_deg=math.degrees(el),
                grid_optimal=opt.per_orbit(opt.grid_rate), normal=opt.normal.tolist()))
    return rows


def _per_orbit_text(element: str, value: float) -> str:
    return f"{value / 1e3:.3f}" if element == "a" else f"{math.degrees(value):.5f}"


def performance_cells(rows: Sequence[dict]) -> tuple[list[str], list[list[str]]]:
    """Header and cells of the comparison table (``a``: km per orbit, ``i``/``raan``: deg
    per orbit).

    Parameters
    ----------
    rows : sequence of dict
        Rows of :func:`performance_table`.

    Returns
    -------
    header : list of str
        The column titles.
    cells : list of list of str
        One formatted row per row: element and unit, inclination, the hanging,
        orbit-plane and optimal changes per orbit, the gain optimal/hanging (``∞`` when
        the hanging tether cannot change the element, ``—`` when nothing can), ``k*``
        (orbital azimuth, elevation in deg; the elevation alone at 90°) and the best
        plane containing ĥ.

    Raises
    ------
    KeyError
        A row lacks a key of :func:`performance_table`'s rows.
    """
    header = ["element", "i [deg]", "hanging", "spin plane = orbit plane",
              "optimal spin plane", "optimal/hanging", "k* azimuth, elevation [deg]",
              "best plane containing ĥ"]
    cells = []
    for r in rows:
        unit = "km/orbit" if r["element"] == "a" else "deg/orbit"
        gain = r["gain_over_hanging"]
        gain_text = f"{gain:.2f}" if math.isfinite(gain) else "∞" if gain > 0 else "—"
        where = (f"{r['elevation_deg']:.1f}" if r["elevation_deg"] > 89.9
                 else f"{r['azimuth_deg']:.1f}, {r['elevation_deg']:.1f}")
        cells.append([f"{r['element']} ({unit})", f"{r['inclination_deg']:.0f}",
                      *(_per_orbit_text(r["element"], r[k])
                        for k in ("hanging", "orbit_plane", "optimal")),
                      gain_text, where, _per_orbit_text(r["element"], r["neutral"])])
    return header, cells


def markdown_table(header: Sequence[str], cells: Sequence[Sequence[str]]) -> str:
    """A Markdown table of already formatted cells.

    Parameters
    ----------
    header : sequence of str
        The column titles.
    cells : sequence of sequence of str
        The rows, each one string per column (written as given).

    Returns
    -------
    str
        The table, header and separator first, one line per row (no final newline).

    Examples
    --------
    >>> from spintether_fmu.cosim.maneuvering import markdown_table
    >>> print(markdown_table(["i [deg]", "gain"], [["60", "1.25"]]))
    | i [deg] | gain |
    |---|---|
    | 60 | 1.25 |
    """
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in cells])


def format_performance(rows: Sequence[dict]) -> str:
    """The comparison table as Markdown (:func:`performance_cells`).

    Parameters
    ----------
    rows : sequence of dict
        Rows of :func:`performance_table`.

    Returns
    -------
    str
        A Markdown table (:func:`markdown_table`).

    Raises
    ------
    KeyError
        A row lacks a key of :func:`performance_table`'s rows.

    Examples
    --------
    >>> from spintether_fmu.cosim.maneuvering import format_performance, performance_table
    >>> table = format_performance(performance_table([60], ["a"], samples=32))
    >>> table.splitlines()[2].split(" | ")[:2]
    ['| a (km/orbit)', '60']
    """
    return markdown_table(*performance_cells(rows))


def plot_rate_map(opt: SpinPlaneOptimum, ax=None):
    """``R_q`` over the hemisphere of spin-plane normals (orbital frame: azimuth from the
    node, elevation toward ĥ), per orbit, with ``k*`` and the orbit normal marked.

    Parameters
    ----------
    opt : SpinPlaneOptimum
        The optimum whose grid map is drawn (``|R_q| * period``, km per orbit for ``a``,
        deg per orbit for ``i`` and ``raan``).
    ax : matplotlib.axes.Axes, optional
        Where to draw (a colorbar is added to its figure); default a new 7.5 x 3.6 in
        figure of ``matplotlib.pyplot``.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``, or the new axes.
    """
    import matplotlib.pyplot as plt
    from matplotlib import patheffects

    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 3.6))
    scale = 1e-3 if opt.element == "a" else 180 / math.pi
    unit = "km" if opt.element == "a" else "deg"
    values = np.abs(opt.grid_rates) * opt.period * scale
    mesh = ax.pcolormesh(np.degrees(opt.azimuth), np.degrees(opt.elevation), values.T,
                         shading="nearest", cmap="viridis")
    ax.figure.colorbar(mesh, ax=ax, label=f"best |Δ{opt.element}| per orbit [{unit}]")
    az, el = opt.orbital_angles
    ax.plot(math.degrees(az), math.degrees(el), "r*", ms=12, label="optimal k*")
    # white with a black edge: seen on the map and in the legend; not clipped by the top
    ax.axhline(90.0, color="w", lw=2, clip_on=False, label="spin plane = orbit plane (k_B = ĥ)",
               path_effects=[patheffects.withStroke(linewidth=3.5, foreground="k")])
    ax.set_xlabel("azimuth of k_B from the node [deg]")
    ax.set_ylabel("elevation of k_B toward ĥ [deg]")
    inclination = math.degrees(math.acos(max(-1.0, min(1.0, float(opt.frame[2][2])))))
    ax.set_title(f"best |Δ{opt.element}| per orbit over the spin-plane normals k_B, "
                 f"i = {inclination:.0f}°, I1 = {opt.current:g} A", fontsize=10, pad=10)
    ax.legend(loc="lower right", fontsize=8)
    return ax


def plot_performance(rows: Sequence[dict], path=None):
    """The comparison table as a figure: per element, the change per orbit of the three
    strategies against the inclination.

    Parameters
    ----------
    rows : sequence of dict
        Rows of :func:`performance_table`; one panel per element, in the order first
        met (km per orbit for ``a``, deg per orbit for ``i`` and ``raan``).
    path : str or Path, optional
        Also write the figure here (at 120 dpi, format from the suffix) and close it.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (closed in ``matplotlib.pyplot`` if it was written to ``path``).

    Raises
    ------
    KeyError
        A row lacks a key of :func:`performance_table`'s rows.
    """
    import matplotlib.pyplot as plt

    elements = list(dict.fromkeys(r["element"] for r in rows))
    fig, axes = plt.subplots(1, len(elements), figsize=(5.5 * len(elements), 3.8),
                             squeeze=False)
    for ax, element in zip(axes[0], elements):
        sel = [r for r in rows if r["element"] == element]
        inc = [r["inclination_deg"] for r in sel]
        scale = 1e-3 if element == "a" else 180 / math.pi
        # distinct markers, the optimum hollow: where it is the orbit plane both show
        for key, label, style in (
                ("hanging", "hanging EDT", dict(marker="o")),
                ("orbit_plane", "spin plane = orbit plane", dict(marker="s")),
                ("optimal", "optimal spin plane k*", dict(marker="D", ls="--", mfc="none",
                                                          ms=8))):
            ax.plot(inc, [abs(r[key]) * scale for r in sel], label=label, **style)
        ax.set_title({"a": "semi-major axis", "i": "inclination",
                      "raan": "right ascension of the node"}.get(element, element))
        ax.set_xlabel("inclination [deg]")
        ax.set_ylabel(f"best |Δ{element}| per orbit [{'km' if element == 'a' else 'deg'}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
