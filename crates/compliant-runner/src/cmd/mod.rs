//! One module per subcommand: each has an `Args` (clap) and a `run(Args)`.

pub mod check;
pub mod fit;
pub mod merge;
pub mod model;
pub mod run;
pub mod skills;
pub mod sweep;
