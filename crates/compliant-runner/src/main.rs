//! The `compliant` command-line tool; everything is in the library (`src/lib.rs`).
//!
//! NOTE: add modules to `lib.rs`, not here.

fn main() {
    compliant_runner::main()
}
