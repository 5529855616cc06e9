//! DMP benchmarks (filled in below).
fn main() {}
