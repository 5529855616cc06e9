//! The `compliant` command line, built inside the workspace-tests package so that its
//! integration tests (the bad-input suite) can run it (`CARGO_BIN_EXE_compliant-under-test`).

fn main() {
    compliant_runner::main()
}
