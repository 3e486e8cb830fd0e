"""Controllers for the tether FMUs: spin-axis LQR, current MPC and baselines."""
