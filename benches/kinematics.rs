//! kinematics benchmarks (criterion).

fn main() {}
