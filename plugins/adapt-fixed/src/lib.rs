//! Fixed impedance baseline (constant K_S, K_D, F).
