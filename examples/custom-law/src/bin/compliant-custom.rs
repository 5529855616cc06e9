//! The whole `compliant` command line with the example law linked in: naming the crate keeps
//! its typetag registration (`type = "error_scheduled"`) in the binary.

use compliant_example_custom_law as _;

fn main() {
    compliant_runner::main()
}
