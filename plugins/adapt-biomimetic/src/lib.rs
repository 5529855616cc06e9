//! The paper's biomimetic adaptation law, trajectory-level and parametric (eqs 11-19, 34-40).
