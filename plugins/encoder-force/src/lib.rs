//! Gaussian-basis force-profile encoder, batch and recursive least squares (paper eqs 31-33).
