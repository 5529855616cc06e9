//! The biomimetic impedance controller (paper eqs 2-6) and the control tick.
