//! mpc benchmarks (criterion).

fn main() {}
