//! The calibrated twin's imperfections, each against what it must do: sensor latency (stamps
//! kept, arrival late), frame drops at their rate, the plant's own speed-controller dead band
//! and PWM resolution, the exposure's smear of moving corners, and the plant's hydrodynamics
//! recalibrated to its astern thrust.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use quadboat::control::allocation::pwm::thrust_from_duty;
use quadboat::model::{Pose2, Posture, SimTime, VehicleParams};
use quadboat::perception::apriltag::TagFamily;
use quadboat::perception::pipeline::{CameraSpec, PerceptionMode, PerceptionSpec};
use quadboat::perception::render::TagInstance;
use quadboat::plant::faults::{FaultyPlant, Stream};
use quadboat::plant::{CameraObservation, Commands, Plant, ThrusterCommand};
use quadboat::sim::camera::SimCamera;
use quadboat::sim::plant::{SimParams, SimPlant};
use quadboat::sim::realism::Realism;
use quadboat::sim::world::{Boundary, WorldParams};

fn open_water(realism: Realism) -> SimParams {
    SimParams {
        world: WorldParams {
            boundary: Boundary::OpenWater,
            ..WorldParams::default()
        },
        realism,
        ..SimParams::default()
    }
}

fn plant(realism: Realism) -> SimPlant {
    SimPlant::new(
        VehicleParams::default(),
        open_water(realism),
        Pose2::default(),
        Posture::fully_actuated(),
        3,
    )
    .unwrap()
}

/// Ticks `plant` at 50 Hz for `seconds`, handing each tick's time and readings to `on`.
fn tick<P: Plant>(
    plant: &mut P,
    seconds: f64,
    mut on: impl FnMut(SimTime, quadboat::plant::Sensors),
) {
    let ticks = (seconds * 50.0).round() as u64;
    for k in 1..=ticks {
        let t = SimTime(k * 20_000_000);
        plant.advance_to(t).unwrap();
        let s = plant.sense();
        on(t, s);
    }
}

/// A pose-fix latency holds every fix back by it, stamps unchanged: with 0.1 s, nothing
/// arrives in the first 0.1 s and every fix arrives 0.1 s after its stamp (to the 20 ms tick);
/// without it, every fix arrives at its stamp.
#[test]
fn a_sensor_latency_delivers_each_fix_late_with_its_stamp() {
    for latency_s in [0.0, 0.1] {
        let mut p = FaultyPlant::new(plant(Realism::ideal()), Vec::new(), 1)
            .with_latency(Stream::PoseFix, latency_s);
        let mut lags = Vec::new();
        tick(&mut p, 2.0, |t, s| {
            if let Some(fix) = s.pose_fix {
                lags.push((t.0 - fix.time.0) as f64 * 1e-9);
            }
        });
        assert!(lags.len() > 80, "{}", lags.len());
        for lag in &lags {
            assert!(
                *lag >= latency_s - 1e-9 && *lag < latency_s + 0.02 + 1e-9,
                "latency {latency_s}: lag {lag}"
            );
        }
    }
}

/// A mission's `sim:` latencies reach the plant the run is built on: a fix arrives 0.1 s
/// after its stamp with `pose_fix_latency_s: 0.1`, at once on the ideal twin.
#[test]
fn a_missions_sim_section_sets_the_latency_of_its_plant() {
    use quadboat::sim::scenario::{build, SimMission};
    for (section, latency_s) in [
        ("{profile: ideal}", 0.0),
        ("{profile: ideal, pose_fix_latency_s: 0.1}", 0.1),
    ] {
        let text = format!(
            "name: lag\nsim: {section}\nworld: {{boundary: {{kind: open_water}}}}\n\
             steps:\n  - name: hold\n    wait: {{duration_s: 1}}\n"
        );
        let file = SimMission::from_value(&serde_yaml::from_str(&text).unwrap()).unwrap();
        let (mut plant, _) = build(&file, std::path::Path::new("."), 1).unwrap();
        let mut lags = Vec::new();
        tick(&mut plant, 1.0, |t, s| {
            if let Some(fix) = s.pose_fix {
                lags.push((t.0 - fix.time.0) as f64 * 1e-9);
            }
        });
        assert!(!lags.is_empty());
        assert!(
            lags.iter()
                .all(|l| *l >= latency_s - 1e-9 && *l < latency_s + 0.02 + 1e-9),
            "{section}: {lags:?}"
        );
    }
}

/// Frames are lost at their rate: 20 % of 1800 frames (2 min at 15 Hz) within four binomial
/// standard deviations (0.038); none with the ideal twin.
#[test]
fn camera_frames_are_lost_at_their_rate() {
    for p_drop in [0.0, 0.2] {
        let realism = Realism {
            camera_frame_drop_probability: p_drop,
            ..Realism::ideal()
        };
        let mut sim = plant(realism);
        sim.stream_camera(true);
        let mut frames = 0usize;
        tick(&mut sim, 120.0, |_, s| {
            if s.camera.is_some() {
                frames += 1;
            }
        });
        let expected = 1800.0;
        let lost = 1.0 - frames as f64 / expected;
        let sd = (p_drop * (1.0 - p_drop) / expected).sqrt();
        assert!(
            (lost - p_drop).abs() <= 4.0 * sd + 1.0 / expected,
            "drop {p_drop}: lost {lost} of {expected} frames"
        );
    }
}

/// The plant's speed controllers: a duty just past the vehicle file's dead band gives thrust
/// on the ideal twin and none with 0.1 % more dead band; a duty between two PWM steps gives
/// the thrust of the nearest step.
#[test]
fn the_plant_duty_map_has_its_own_dead_band_and_resolution() {
    let vehicle = VehicleParams::default();
    let pwm = &vehicle.thruster.pwm;
    let just_past = pwm.duty_neutral_pct + pwm.deadband_pct + 0.05;
    let thrust_after = |realism: Realism, duty: f64| {
        let mut sim = plant(realism);
        sim.actuate(&Commands {
            thrusters: ThrusterCommand::DutyPct([duty; 4]),
            ..Commands::stop()
        });
        // 4 s are 27 time constants of the thrusters' lag: settled to 1e-11.
        sim.advance_to(SimTime::from_secs_f64(4.0)).unwrap();
        sim.thrust_n()[0]
    };
    let model = thrust_from_duty(&vehicle.thruster, just_past);
    assert!(model > 0.1, "{model}");
    assert!((thrust_after(Realism::ideal(), just_past) - model).abs() < 1e-6);
    let wider = Realism {
        thruster_extra_deadband_pct: 0.1,
        ..Realism::ideal()
    };
    assert_eq!(thrust_after(wider, just_past), 0.0);
    let step = 100.0 / 4096.0;
    let stepped = Realism {
        pwm_duty_step_pct: step,
        ..Realism::ideal()
    };
    let duty = 8.0 + 0.4 * step;
    let nearest = (duty / step).round() * step;
    let got = thrust_after(stepped, duty);
    assert!(
        (got - thrust_from_duty(&vehicle.thruster, nearest)).abs() < 1e-6,
        "{got}"
    );
    assert!((got - thrust_from_duty(&vehicle.thruster, duty)).abs() > 1e-4);
}

fn tag_at(x_m: f64) -> TagInstance {
    TagInstance {
        family: TagFamily::Tag36h11,
        id: 0,
        size_m: 0.12,
        T_cam_tag: Isometry3::from_parts(
            Translation3::new(x_m, 0.0, 0.5),
            UnitQuaternion::identity(),
        ),
        occluder: None,
    }
}

fn corners(obs: Option<CameraObservation>) -> [nalgebra::Point2<f64>; 4] {
    match obs {
        Some(CameraObservation::Tags(t)) => t.detections[0].corners_px,
        _ => panic!("no corners"),
    }
}

/// A tag moving across the image at 150 px/s seen with a 20 ms exposure: its corners are
/// reported about where they were mid-exposure (1.5 px behind), give or take a jitter along
/// the motion of the 3 px smear's SD (0.87 px); nothing moves across the motion. Without an
/// exposure the corners are where the tag is.
#[test]
fn an_exposure_smears_moving_corners_back_along_their_motion() {
    let perception = PerceptionSpec {
        mode: PerceptionMode::Model,
        model_corner_noise_px: 0.0,
        model_detection_probability: 1.0,
        ..PerceptionSpec::default()
    };
    let spec = CameraSpec::default();
    // 0.5 m away at 500 px focal length: 1 px per mm; 10 mm per frame at 15 Hz = 150 px/s.
    let dt = SimTime::from_secs_f64(1.0 / 15.0);
    let shots = |exposure_s: f64, seed: u64| {
        let mut cam = SimCamera::new(&spec, &perception, 1).with_exposure_smear(exposure_s, seed);
        cam.set_streaming(true).unwrap();
        let body = Isometry3::identity();
        let first = corners(cam.capture(SimTime::ZERO, vec![tag_at(0.0)], body));
        let second = corners(cam.capture(dt, vec![tag_at(0.01)], body));
        (first, second)
    };
    let (a0, b0) = shots(0.0, 1);
    for k in 0..4 {
        assert!((b0[k].x - a0[k].x - 10.0).abs() < 1e-6 && (b0[k].y - a0[k].y).abs() < 1e-9);
    }
    let mut along = Vec::new();
    for seed in 0..50 {
        let (_, b) = shots(0.02, seed);
        for k in 0..4 {
            assert!((b[k].y - b0[k].y).abs() < 1e-9, "across the motion");
            along.push(b[k].x - b0[k].x);
        }
    }
    let mean = along.iter().sum::<f64>() / along.len() as f64;
    let sd = (along.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / along.len() as f64).sqrt();
    let smear_sd = 150.0 * 0.02 / 12f64.sqrt();
    // 50 draws per corner: the mean within 4 standard errors of -1.5 px, the SD within 25 %.
    assert!(
        (mean + 1.5).abs() < 4.0 * smear_sd / 50f64.sqrt(),
        "mean {mean}"
    );
    assert!((sd - smear_sd).abs() < 0.25 * smear_sd, "sd {sd}");
}

/// The plant's yaw damping is recalibrated to its weaker astern thrust (so that the paper's
/// pi/3 rad/s is the twin's top yaw rate), the rest of the hydrodynamics kept, before the
/// per-run uncertainty.
#[test]
fn the_plant_yaw_damping_follows_its_astern_thrust() {
    use rand::SeedableRng;
    let nominal = VehicleParams::default().hydro;
    let realism = Realism {
        thruster_reverse_efficiency: 0.77,
        ..Realism::ideal()
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let h = realism.plant_hydro(&nominal, &mut rng);
    assert!((h.damping_yaw_lin - 0.77 * nominal.damping_yaw_lin).abs() < 1e-12);
    assert!((h.damping_yaw_quad - 0.77 * nominal.damping_yaw_quad).abs() < 1e-12);
    assert_eq!(h.damping_surge_quad, nominal.damping_surge_quad);
    assert_eq!(h.yaw_inertia_kgm2, nominal.yaw_inertia_kgm2);
}

/// The unmodelled disturbance reaches the hull as an inertial force at the body centre and a
/// yaw moment: with the force alone a boat at rest with its thrusters off drifts without
/// turning (the hulls' added masses are the same in surge and sway, so no Munk moment turns
/// it, and the windage's yaw coefficient is zeroed: the air's drag on a boat drifting at an
/// angle would); with the
/// moment alone it turns on the spot; the same seed gives the same motion and the ideal twin
/// none at all.
#[test]
fn the_unmodelled_disturbance_pushes_and_turns_a_boat_at_rest() {
    let drift = |realism: Realism, seed: u64| {
        let mut vehicle = VehicleParams::default();
        vehicle.hydro.wind_cn = 0.0;
        let mut p = SimPlant::new(
            vehicle,
            open_water(realism),
            Pose2::default(),
            Posture::fully_actuated(),
            seed,
        )
        .unwrap();
        p.actuate(&Commands::stop());
        tick(&mut p, 30.0, |_, _| {});
        p.truth().unwrap().pose
    };
    let force = Realism {
        disturbance_force_n: 2.0,
        disturbance_tau_s: 3.0,
        ..Realism::ideal()
    };
    let moment = Realism {
        disturbance_moment_nm: 0.3,
        disturbance_tau_s: 3.0,
        ..Realism::ideal()
    };
    let pushed = drift(force, 1);
    assert!(pushed.x_m.hypot(pushed.y_m) > 0.05, "{pushed:?}");
    assert!(pushed.yaw_rad.abs() < 1e-9, "{pushed:?}");
    assert_eq!(pushed, drift(force, 1));
    assert_ne!(pushed, drift(force, 2));
    let turned = drift(moment, 1);
    assert!(turned.yaw_rad.abs() > 0.02, "{turned:?}");
    assert!(turned.x_m.hypot(turned.y_m) < 1e-9, "{turned:?}");
    assert_eq!(drift(Realism::ideal(), 1), Pose2::default());
}
