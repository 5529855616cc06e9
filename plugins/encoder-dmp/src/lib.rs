//! Discrete DMP trajectory encoder (paper eqs 24-30).
