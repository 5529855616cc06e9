//! Point-mass robot backend in a known environment (paper eq 7).
