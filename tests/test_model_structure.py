"""The ModelStructure dependencies of every FMU are exact (issue: Structure, "exact
ModelStructure dependencies").

The build traces them through model.c compiled as C++ with a value-and-dependency-set
scalar, at the start point and the declaration's [[dependency_point]]s. Independently of
that, here: the exact Jacobian of the FMU (complex-step directional derivatives) at points
chosen to expose every entry (every branch region, perturbed parameters, nonzero inputs,
a time where no trigonometric factor vanishes). Every nonzero entry at those points must be
declared (nothing missing), and every declared dependency must be nonzero at one of them
(nothing declared that the points cannot show; a structurally present but always-zero
entry would have to be listed and justified in ALWAYS_ZERO)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field

import numpy as np
import pytest

from spintether_fmu.fmi import ExtractedFMU

from fmu_cases import ALL_FMUS, declaration, fmu_file


@dataclass(frozen=True)
class JacobianPoint:
    why: str
    parameters: dict = field(default_factory=dict)
    random_parameters: bool = False     # perturb every parameter within its range
    keep: frozenset = frozenset()       # states left unperturbed (to stay in a region)
    size: float = 1e-2                  # state perturbation, in nominals


#: Points of branch regions that generic perturbations cannot reach, per model.
REGION_POINTS = {
    "SpinningTether": [
        JacobianPoint("at rest (h = 0): kB from kref", {"spin_rate0": 0.0},
                  keep=frozenset({"h_x", "h_y", "h_z"})),
        JacobianPoint("nearly at rest (|h_perp| ~ 1e-13 < 1e-12): spin_rate = h_perp . kB",
                  {"spin_rate0": 1e-13}, keep=frozenset({"h_x", "h_y", "h_z"})),
    ],
    "SpinningTetherOrbit": [
        JacobianPoint("at rest (h = 0): kB from kref", {"spin_rate0": 0.0},
                  keep=frozenset({"h_x", "h_y", "h_z"})),
        JacobianPoint("nearly at rest (|h_perp| ~ 1e-13 < 1e-12): spin_rate = h_perp . kB",
                  {"spin_rate0": 1e-13}, keep=frozenset({"h_x", "h_y", "h_z"})),
    ],
    "TetheredFormation": [
        JacobianPoint("every tether taut, damped", {"pretension_fraction": 1.0, "damping": 50.0},
                  size=1e-9),
        JacobianPoint("every tether taut, damped, other spin",
                  {"pretension_fraction": 1.0, "damping": 5.0, "spin_ratio": -2.5},
                  size=1e-9),
    ],
}

#: (unknown, known) pairs declared although zero at every test point, with the reason.
#: None today: the trace is exact for these models at the points above.
ALWAYS_ZERO: dict[str, dict[tuple[str, str], str]] = {}


def _points(case: str) -> list[JacobianPoint]:
    decl = declaration(case)
    points = [JacobianPoint("the start point")]
    points += [JacobianPoint(p.why, dict(p.parameters)) for p in decl.dependency_points]
    points += [JacobianPoint(f"random parameters #{k}", random_parameters=True) for k in range(4)]
    return points + REGION_POINTS.get(decl.name, [])


def declared_dependencies(case: str) -> dict[str, set[str]]:
    """Output/derivative name -> the names of its declared dependencies."""
    with zipfile.ZipFile(fmu_file(case)) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    names = {str(k + 1): sv.get("name") for k, sv in enumerate(root.find("ModelVariables"))}
    out = {}
    for section in ("Outputs", "Derivatives"):
        for unknown in root.find("ModelStructure").findall(f"{section}/Unknown"):
            text = unknown.get("dependencies")
            assert text is not None, names[unknown.get("index")]
            out[names[unknown.get("index")]] = {names[i] for i in text.split()}
    return out


def _perturbed_parameters(decl, rng) -> dict[str, float]:
    values = {}
    for p in decl.by_kind("parameter"):
        if p.name.startswith("cs_"):
            continue
        for _ in range(50):
            y = p.start * (1 + 0.05 * rng.standard_normal()) + 0.05 * rng.standard_normal()
            if (p.min is None or y > p.min or (not p.min_exclusive and y == p.min)) and \
                    (p.max is None or y < p.max or (not p.max_exclusive and y == p.max)):
                values[p.name] = y
                break
    return values


def nonzero_jacobian_entries(case: str) -> tuple[dict[str, set[str]], list[str]]:
    """Unknown -> the knowns with a nonzero exact Jacobian entry at some test point; and
    the points evaluated."""
    decl = declaration(case)
    knowns = [v.name for v in decl.by_kind("state", "input")]
    unknowns = [v.name for v in decl.by_kind("derivative", "output") if v.type == "Real"]
    inputs = [v.name for v in decl.by_kind("input")]
    nominal = np.array([s.nominal for s in decl.states])
    stop = decl.default_experiment.get("stop", 1.0)
    rng = np.random.default_rng(20261217)
    seen: dict[str, set[str]] = {u: set() for u in unknowns}
    done = []
    fmu = ExtractedFMU(fmu_file(case))
    for point in _points(case):
        parameters = dict(point.parameters)
        if point.random_parameters:
            parameters.update(_perturbed_parameters(decl, rng))
        with fmu.instantiate("ModelExchange") as inst:
            inst.initialize(parameters)
            if inputs:
                inst.set({n: 0.1 + 0.5 * rng.standard_normal() for n in inputs})
            dx = point.size * nominal * rng.standard_normal(len(nominal))
            dx[[k for k, s in enumerate(decl.states) if s.name in point.keep]] = 0.0
            inst.set_states(inst.states() + dx)
            inst.setTime(0.05 * stop + 0.3 * stop * rng.random())
            jac = inst.jacobian(unknowns, knowns)
        for i, j in zip(*np.nonzero(jac)):
            seen[unknowns[i]].add(knowns[j])
        done.append(point.why)
    return seen, done


@pytest.mark.parametrize("case", ALL_FMUS)
def test_declared_dependencies_equal_the_nonzero_jacobian_entries(case):
    """No nonzero Jacobian entry at any test point is missing from the declared
    dependencies, and every declared dependency (of a Real unknown) is nonzero at some
    test point, but for the justified ALWAYS_ZERO entries."""
    declared = declared_dependencies(case)
    seen, points = nonzero_jacobian_entries(case)
    missing = sorted((u, k) for u, ks in seen.items() for k in ks - declared[u])
    assert missing == [], f"nonzero but not declared at {points}: {missing[:10]}"
    zero = {(u, k) for u, ks in seen.items() for k in declared[u] - ks}
    assert zero == set(ALWAYS_ZERO.get(declaration(case).name, {})), sorted(zero)[:10]


def test_integer_output_depends_on_what_its_comparisons_see():
    """TetheredFormation's n_slack (Integer: the count of tethers with l <= l0) is declared
    dependent on every position; moving one body across a tether's rest length changes
    it."""
    declared = declared_dependencies("TetheredFormation")["n_slack"]
    decl = declaration("TetheredFormation")
    positions = {s.name for s in decl.states if s.name.startswith("r_")}
    assert positions <= declared
    with ExtractedFMU(fmu_file("TetheredFormation")).instantiate("ModelExchange") as inst:
        inst.initialize({"pretension_fraction": 1.0})
        taut = inst.getInteger(inst.vr("n_slack"))[0]
        x = inst.states()
        k = [s.name for s in decl.states].index("r_e2_2")
        x[k] -= 10.0                     # e2 toward the triangle: its tethers go slack
        inst.set_states(x)
        assert taut == 0 and inst.getInteger(inst.vr("n_slack"))[0] > 0
