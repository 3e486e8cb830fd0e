"""Controllers for the tether FMUs: spin-axis LQR, current MPC and baselines.

* :mod:`spintether_fmu.cosim.controller` — the protocol the master samples (``period``, ``reset``,
  ``step``).
* :mod:`spintether_fmu.controllers.baselines` — ``ConstantCommand``, ``LinearFeedback`` and the
  energy-rate current modulation of the literature (``EnergyCurrentModulation``).
* :mod:`spintether_fmu.controllers.lqr` — ``SpinAxisLQR`` (spinning tether, designed on the averaged FMU),
  ``PeriodicOrbitLQR`` (regulation about an FMU's periodic orbit, e.g. the two-bar tether),
  and the periodic Riccati machinery.
* :mod:`spintether_fmu.controllers.mpc` — ``CurrentMPC`` (OSQP, linearized along the prediction) and its
  QP, ``LTVQP``.

The names are importable from the package too (loaded on first use, so that importing the
protocol does not load SciPy and OSQP).
"""

_WHERE = {
    "ConstantCommand": "baselines", "LinearFeedback": "baselines",
    "EnergyCurrentModulation": "baselines",
    "SpinAxisLQR": "lqr", "PeriodicOrbitLQR": "lqr", "periodic_lqr": "lqr",
    "lqr_gain": "lqr", "FMULinearization": "lqr",
    "CurrentMPC": "mpc", "LTVQP": "mpc",
}

__all__ = sorted(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
