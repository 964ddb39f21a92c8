//! allocation benchmarks (criterion).

fn main() {}
