//! Simulator benchmarks: physics steps with every disturbance on, against the bare rigid
//! body in the same run.
//!
//! The target: a 120 s mission's physics (24,000 steps at 200 Hz) in under 25 ms.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::{Vector2, Vector3};
use quadboat::model::{HydroParams, Pose2, Posture, SimTime, VehicleParams};
use quadboat::plant::{Commands, Plant, ThrusterCommand};
use quadboat::sim::dynamics::{Dynamics, RigidBodyState};
use quadboat::sim::plant::{SimParams, SimPlant};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim_120s_24000_steps");
    g.sample_size(20);
    g.bench_function("plant_all_disturbances", |b| {
        b.iter_batched(
            || {
                let mut sim = SimPlant::new(
                    VehicleParams::default(),
                    SimParams::stormy_open_water(),
                    Pose2::new(0.0, 0.0, 0.0),
                    Posture::fully_actuated(),
                    7,
                )
                .expect("valid parameters");
                sim.actuate(&Commands {
                    thrusters: ThrusterCommand::DutyPct([8.0, 7.2, 7.9, 7.3]),
                    ..Commands::stop()
                });
                sim
            },
            |mut sim| {
                sim.advance_to(SimTime::from_secs_f64(120.0))
                    .expect("the simulation stays finite");
                sim
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("baseline_rigid_body_rk4", |b| {
        let d = Dynamics::new(HydroParams::default(), 25.0);
        b.iter(|| {
            let mut s = RigidBodyState::default();
            for k in 0..24_000 {
                s = d.rk4_step(&s, k as f64 * 0.005, 0.005, |_, _| {
                    (Vector3::new(10.0, 2.0, 1.0), Vector2::new(0.05, 0.0))
                });
            }
            s
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
