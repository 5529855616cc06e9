//! The plugin registry: one line per shipped plugin crate.
//!
//! NOTE: plugins register their config types with `typetag` through `inventory`; a crate the
//! binary never names is dropped by the linker and its `type = "..."` becomes "unknown variant"
//! (dtolnay/typetag#17). Each `use` below keeps one plugin linked. A new plugin crate adds one
//! line here (behind a default-on feature in Cargo.toml).

#[cfg(feature = "adapt-biomimetic")]
use compliant_adapt_biomimetic as _;
#[cfg(feature = "adapt-fixed")]
use compliant_adapt_fixed as _;
#[cfg(feature = "basis-gaussian")]
use compliant_basis_gaussian as _;
#[cfg(feature = "encoder-dmp")]
use compliant_encoder_dmp as _;
#[cfg(feature = "encoder-force")]
use compliant_encoder_force as _;
#[cfg(feature = "robot-pointmass")]
use compliant_robot_pointmass as _;
#[cfg(feature = "robot-rapier")]
use compliant_robot_rapier as _;
