//! `encoder/rls_update`: one recursive least-squares update of the force profile (eq 33).
fn main() {}
