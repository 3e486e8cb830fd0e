"""Controllers for the tether FMUs: spin-axis LQR, current MPC and baselines.

The protocol these controllers follow (``period``, ``reset``, ``step``) is the master's:
:mod:`spintether_fmu.cosim.controller`.

* :mod:`spintether_fmu.controllers.baselines` — ``ConstantCommand``, ``LinearFeedback`` and the
  energy-rate current modulation of the literature (``EnergyCurrentModulation``).
* :mod:`spintether_fmu.controllers.riccati` — LQR gains, zero-order-hold discretization,
  the sampled affine model of an FMU, the periodic discrete Riccati recursion.
* :mod:`spintether_fmu.controllers.spin` — what the spin-axis controllers share: current
  harmonics, peak-current and slew bounds, the plant interface (``SpinController``).
* :mod:`spintether_fmu.controllers.lqr` — ``SpinAxisLQR`` (spinning tether, designed on the
  averaged FMU) and ``PeriodicOrbitLQR`` (regulation about an FMU's periodic orbit, e.g.
  the two-bar tether).
* :mod:`spintether_fmu.controllers.mpc` — ``CurrentMPC`` (DAQP or OSQP, linearized along the prediction)
  and its QP, ``LTVQP``.
* :mod:`spintether_fmu.controllers.maneuver` — ``SpinningManeuver`` (orbital maneuvers of
  ``SpinningTetherOrbit``: the optimal first-harmonic law, the spin plane free or held) and
  ``ManeuverMPC`` (the MPC that allocates the peak current between thrust and attitude).

The names are importable from the package too (loaded on first use, so that importing the
package does not load SciPy and the QP solvers).
"""

_WHERE = {
    "ConstantCommand": "baselines", "LinearFeedback": "baselines",
    "EnergyCurrentModulation": "baselines",
    "SpinAxisLQR": "lqr", "PeriodicOrbitLQR": "lqr",
    "periodic_lqr": "riccati", "lqr_gain": "riccati", "discretize": "riccati",
    "sampled_model": "riccati", "PeriodicGain": "riccati",
    "SpinController": "spin", "spin_plane_normal": "spin", "SPIN_INPUTS": "spin",
    "CurrentMPC": "mpc", "LTVQP": "mpc",
    "SpinningManeuver": "maneuver", "ManeuverMPC": "maneuver",
}

__all__ = sorted(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
