//! Normalized Gaussian radial basis over the DMP phase (paper eqs 28, 29, 32).
