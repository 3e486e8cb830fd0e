"""The stability layer on the OneBarTether FMU (rigid dumbbell): Floquet multipliers of the
exact periodic orbit against Peláez et al. (2000), quoted in the two-bar paper:
|λ_{1,2}| = 1 + (π/9) cos i sin²i ε³ + O(ε⁴), |λ_{3,4}| = 1 − (π/9) cos i sin²i ε³ + O(ε⁴);
and the generic functions (linearize, equilibrium, monodromy, poincare_map)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu.cosim.stability import (Flow, converged_step, equilibrium, linearize, monodromy,
                             periodic_orbit, poincare_map)
from spintether_fmu.cosim.tether_stability import (FD_STEP, ONE_BAR_ORDER, ONE_BAR_STEP, ONE_BAR_SYMMETRY,
                                    TWO_PI, sigma)


def ref8(i):
    return math.pi / 9 * math.cos(i) * math.sin(i) ** 2


def one_bar_orbit(eps, degrees, step=ONE_BAR_STEP, symmetry=ONE_BAR_SYMMETRY):
    flow = Flow("OneBarTether", {"inclination": math.radians(degrees)}, {"eps": eps},
                fixed_step=step, order=ONE_BAR_ORDER, fd_step=FD_STEP)
    guess = [-eps / 3 * math.cos(math.radians(degrees)), 0, 0, 0]   # first order: θ = −(ε/3) ci
    return periodic_orbit(flow, TWO_PI, guess, symmetry=symmetry)


@pytest.mark.parametrize("degrees", [30.0, 45.0, 60.0])
def test_sigma_tends_to_pi_over_9_cos_i_sin2_i(degrees):
    """σ = (|λ| − 1)/ε³ at ε = 0.02 is ±(π/9) cos i sin²i within 1% (Ref. 8): the
    out-of-plane pair (near +1) grows, the in-plane pair decays."""
    eps = 0.02
    orbit = one_bar_orbit(eps, degrees)
    s = sigma(orbit.multipliers, eps)
    near_one = np.abs(orbit.multipliers - 1) < 0.01
    assert np.all(np.abs(s[near_one] / ref8(math.radians(degrees)) - 1) < 0.01)
    assert np.all(np.abs(s[~near_one] / ref8(math.radians(degrees)) + 1) < 0.01)
    assert near_one.sum() == 2


def test_sigma_error_shrinks_like_eps_squared():
    """The O(ε⁴) remainder: σ − σ₀ at ε = 0.05 over σ − σ₀ at 0.025 is near (0.05/0.025)^k
    with k ≥ 1.5 (the leading correction of |λ| − 1 is O(ε⁵) here: ratio ≈ 4)."""
    i = 45.0
    errs = []
    for eps in (0.05, 0.025):
        s = sigma(one_bar_orbit(eps, i).multipliers, eps)
        errs.append(np.max(np.abs(np.abs(s) - ref8(math.radians(i)))))
    assert errs[0] / errs[1] > 2**1.5


def test_vertical_is_the_equilibrium_without_current():
    """equilibrium(): Newton from a tilted guess converges to the local vertical at ε = 0,
    whose linearization has the gravity-gradient librations ±i√3, ±2i."""
    eq = equilibrium("OneBarTether", [0.2, -0.1, 0.0, 0.0], u={"eps": 0.0},
                     parameters={"inclination": 0.7})
    assert np.max(np.abs(eq.x)) < 1e-12
    assert eq.linearization.frequencies() == pytest.approx([math.sqrt(3), 2.0], abs=1e-12)


def test_no_equilibrium_with_current_on_an_inclined_orbit():
    """With current on an inclined orbit the forcing is time dependent: the vertical is not
    an equilibrium, the linearization at ν carries the input Jacobian B = ∂ẋ/∂ε."""
    lin = linearize("OneBarTether", np.zeros(4), u={"eps": 0.1}, t=0.3,
                    parameters={"inclination": 0.7})
    # θ'' = −ε ci …, φ'' = ε si cν … at the vertical
    assert lin.B[:, 0] == pytest.approx([0, 0, -math.cos(0.7), math.sin(0.7) * math.cos(0.3)],
                                        abs=1e-12)


def test_half_period_and_full_period_shooting_agree():
    """Shooting over the half period with the mirror symmetry gives the same orbit and
    monodromy as shooting over the full period (computed here at i = 45°, ε = 0.3 where
    the full-period problem is well conditioned enough)."""
    half = one_bar_orbit(0.3, 45.0)
    full = one_bar_orbit(0.3, 45.0, symmetry=None)
    assert np.max(np.abs(half.x0 - full.x0)) < 1e-9
    assert np.max(np.abs(half.monodromy - full.monodromy)) < 1e-7


def test_monodromy_methods_agree():
    """Central differences of Co-Simulation runs and the variational equations (SciPy)
    give the same monodromy matrix; det = 1."""
    orbit = one_bar_orbit(0.3, 45.0, step=math.pi / 200)
    M = monodromy("OneBarTether", orbit.x0, TWO_PI, method="variational",
                  parameters={"inclination": math.radians(45)}, inputs={"eps": 0.3},
                  rtol=1e-12)
    assert np.max(np.abs(M - orbit.monodromy)) < 1e-8
    assert abs(np.linalg.det(M) - 1) < 1e-10


def test_stroboscopic_map_fixed_point_is_the_periodic_orbit():
    """poincare_map over one orbit: its fixed point is the periodic orbit, and iterating the
    map from it stays there."""
    pmap = poincare_map("OneBarTether", TWO_PI, parameters={"inclination": 0.6},
                        inputs={"eps": 0.2}, fixed_step=ONE_BAR_STEP,
                        order=ONE_BAR_ORDER)
    fp = pmap.fixed_point([-0.05, 0, 0, 0])
    assert np.max(np.abs(pmap(fp.x) - fp.x)) < 1e-10
    assert np.max(np.abs(pmap.iterate(fp.x, 3)[-1] - fp.x)) < 1e-9
    assert fp.classify() == "unstable"


def _without_integrator_settings(src, dst):
    """A copy of an FMU whose modelDescription.xml lacks our cs_* parameters (the
    variable indices of ``derivative`` and ModelStructure renumbered): an FMU of another
    tool, whose integrator settings the importer cannot set."""
    import xml.etree.ElementTree as ET
    import zipfile

    with zipfile.ZipFile(src) as zin:
        root = ET.fromstring(zin.read("modelDescription.xml"))
        variables = root.find("ModelVariables")
        kept, index = [], {}
        for k, sv in enumerate(list(variables), start=1):
            if sv.get("name").startswith("cs_"):
                variables.remove(sv)
            else:
                kept.append(sv)
                index[str(k)] = str(len(kept))
        for real in variables.iter("Real"):
            if real.get("derivative"):
                real.set("derivative", index[real.get("derivative")])
        for unknown in root.find("ModelStructure").iter("Unknown"):
            unknown.set("index", index[unknown.get("index")])
            if unknown.get("dependencies"):
                unknown.set("dependencies", " ".join(index[d] for d in
                                                     unknown.get("dependencies").split()))
        with zipfile.ZipFile(dst, "w") as zout:
            for item in zin.infolist():
                data = zin.read(item) if item.filename != "modelDescription.xml" else \
                    ET.tostring(root, encoding="utf-8", xml_declaration=True)
                zout.writestr(item, data)
    return dst


def test_flow_runs_an_fmu_without_our_integrator_settings(tmp_path):
    """Shooting through plain FMI calls works on an FMU that has none of our cs_*
    parameters (its own adaptive integrator as it is): the one-bar orbit's multipliers
    agree with the fixed-step defaults to 1e-6 (the adaptive runs' difference noise);
    asking such an FMU for fixed steps is refused by name."""
    import spintether_fmu

    path = _without_integrator_settings(spintether_fmu.fmu_path("OneBarTether"),
                                        tmp_path / "OneBarTether.fmu")
    i, eps = math.radians(45), 0.3
    guess = [-eps / 3 * math.cos(i), 0, 0, 0]
    with Flow(str(path), {"inclination": i}, {"eps": eps}) as foreign:
        assert foreign.settings() == {}
        orbit = periodic_orbit(foreign, TWO_PI, guess, symmetry=ONE_BAR_SYMMETRY)
    ours = one_bar_orbit(eps, 45.0)
    assert np.max(np.abs(orbit.x0 - ours.x0)) < 1e-9
    assert np.max(np.abs(orbit.multipliers - ours.multipliers)) < 1e-6
    with pytest.raises(ValueError, match="no cs_fixed_step"):
        Flow(str(path), fixed_step=0.1)


def test_converged_step_meets_its_tolerance():
    """converged_step halves the fixed step until a run and the run with half the step
    agree to ``tol`` (scaled by the nominals); the step it returns then meets ``tol``
    against a run with 16 times finer steps (Richardson, order 10: within 1.001 tol)."""
    i, eps = math.radians(45), 0.3
    x = [-eps / 3 * math.cos(i), 0.01, 0.0, 0.02]
    with Flow("OneBarTether", {"inclination": i}, {"eps": eps}, fixed_step=1.0,
              order=ONE_BAR_ORDER) as flow:
        for tol in (1e-6, 1e-10):
            h = converged_step(flow, x, 0.0, math.pi, tol=tol, h0=math.pi / 4)
            assert flow.fixed_step == 1.0            # restored
            flow.fixed_step = h
            flow.set()
            y = flow(x, 0.0, math.pi)
            flow.fixed_step = h / 16
            flow.set()
            reference = flow(x, 0.0, math.pi)
            assert np.max(np.abs(y - reference) / flow.scale) < 1.001 * tol
            flow.fixed_step = 2 * h                  # the step before it did not meet tol
            flow.set()
            coarser = flow(x, 0.0, math.pi)
            assert h == math.pi / 4 or np.max(np.abs(coarser - y) / flow.scale) >= tol
            flow.fixed_step = 1.0
            flow.set()
