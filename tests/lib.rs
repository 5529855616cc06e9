//! Workspace-level tests of `compliant` live in `tests.rs` (this library is empty; a package
//! needs one target besides its tests).
