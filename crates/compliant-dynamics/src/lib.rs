//! Rigid-body dynamics from URDF: Model/Data, FK, Jacobians, RNEA, CRBA, ABA.
