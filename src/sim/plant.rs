//! [`SimPlant`]: the simulated vehicle, implementing [`Plant`].
//!
//! Each physics step (200 Hz by default) it advances the environment's random processes,
//! turns the thruster commands into forces (duty cycles through the regulators' PWM curve,
//! then the thrusters' lag and limits), moves the joints, rebuilds the thruster layout and the
//! collision footprint from the leg kinematics when the posture changed, integrates the rigid
//! body with RK4 under thrust, wind, waves and current, drifts the free targets, carries the
//! picked-up one, and records every new collision. A run is a pure function of the vehicle,
//! the world, the environment, the commands and the seed.

use crate::config::{check_range, RangeError, Validate};
use crate::control::allocation::{pwm::thrust_from_duty, ThrusterLayout};
use crate::control::kinematics::{hull_pose_body, posture_figures, LegId};
use crate::model::{Period, Pose2, Posture, SimTime, Twist2, VehicleParams};
use crate::plant::{Commands, Plant, PlantError, Sensors, ThrusterCommand};
use crate::sim::actuators::{JointServos, ThrusterBank};
use crate::sim::dynamics::{Dynamics, RigidBodyState};
use crate::sim::environment::{
    CurrentParams, Environment, EnvironmentParams, WaveMotion, WaveParams, WindParams,
};
use crate::sim::geometry::Obb;
use crate::sim::sensors::{body_pose_3d, PoseFixParams, PoseSensor};
use crate::sim::world::{Collision, VehicleFootprint, World, WorldParams};
use nalgebra::{Isometry3, Matrix3x4, Vector2, Vector3, Vector4};
use serde::{Deserialize, Serialize};

/// Everything that configures a simulation besides the vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// Physics rate, Hz (200 by default).
    pub physics_rate_hz: f64,
    /// The pose fix.
    pub pose_fix: PoseFixParams,
    /// Current, wind and waves.
    pub environment: EnvironmentParams,
    /// Pool or open water, shore, obstacles, targets.
    pub world: WorldParams,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            physics_rate_hz: 200.0,
            pose_fix: PoseFixParams::default(),
            environment: EnvironmentParams::default(),
            world: WorldParams::default(),
        }
    }
}

impl SimParams {
    /// Rough open water with every disturbance on: a 0.05 m/s current varying by 0.02 m/s
    /// (30 s correlation), 6 m/s wind with 1.5 m/s gusts (3 s), 0.15 m significant waves of
    /// 2 s peak period. The simulator's determinism tests and its benchmark use it.
    pub fn stormy_open_water() -> Self {
        Self {
            world: WorldParams {
                boundary: crate::sim::world::Boundary::OpenWater,
                ..WorldParams::default()
            },
            environment: EnvironmentParams {
                current: CurrentParams {
                    speed_mps: 0.05,
                    direction_rad: 1.0,
                    variation_sigma_mps: 0.02,
                    variation_tau_s: 30.0,
                },
                wind: WindParams {
                    mean_speed_mps: 6.0,
                    direction_rad: -0.5,
                    gust_sigma_mps: 1.5,
                    gust_tau_s: 3.0,
                },
                waves: WaveParams {
                    significant_height_m: 0.15,
                    peak_period_s: 2.0,
                    ..WaveParams::default()
                },
                ..EnvironmentParams::default()
            },
            ..Self::default()
        }
    }
}

impl Validate for SimParams {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("physics_rate_hz", self.physics_rate_hz, 10.0, 10_000.0)?;
        self.pose_fix.validate().map_err(|e| e.within("pose_fix"))?;
        self.environment
            .validate()
            .map_err(|e| e.within("environment"))?;
        self.world.validate().map_err(|e| e.within("world"))
    }
}

/// A collision and when it started.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CollisionEvent {
    /// When the contact began.
    pub time: SimTime,
    /// What touched what.
    pub collision: Collision,
}

/// The vehicle's collision footprint in a posture, from the leg kinematics: the body box, one
/// box per hull (its length along its heading, its beam across) and the heights.
pub fn footprint(params: &VehicleParams, posture: &Posture) -> VehicleFootprint {
    let fig = posture_figures(params, posture);
    let b = &params.body;
    let hulls = std::array::from_fn(|j| {
        let hull = hull_pose_body(params, LegId::ALL[j], &posture.legs[j]);
        Obb::new(
            hull.position_body_m.xy(),
            params.hull.length_m,
            params.hull.beam_m,
            hull.heading_rad,
        )
    });
    VehicleFootprint {
        body: Obb::new(
            Vector2::zeros(),
            2.0 * b.half_length_m,
            2.0 * b.half_width_m,
            0.0,
        ),
        hulls,
        body_top_m: fig.body_top_m,
        body_underside_m: fig.body_underside_m,
        hull_top_m: params.hull.lep_above_waterline_m,
    }
}

/// The simulated vehicle in its world.
#[derive(Debug, Clone)]
pub struct SimPlant {
    vehicle: VehicleParams,
    dynamics: Dynamics,
    environment: Environment,
    world: World,
    thrusters: ThrusterBank,
    joints: JointServos,
    pose_sensor: PoseSensor,
    state: RigidBodyState,
    time: SimTime,
    period: Period,
    commands: Commands,
    layout_posture: Posture,
    mapping: Matrix3x4<f64>,
    footprint: VehicleFootprint,
    active_contacts: Vec<Collision>,
    collisions: Vec<CollisionEvent>,
    carried: Option<usize>,
    wave_wrench: Vector3<f64>,
}

/// The first-order wave force is refreshed at this period and held in between (evaluated at
/// the middle of each hold). Waves here have periods of 0.5 s and more, so 20 ms holds change
/// the force by under 1 % of its amplitude, and the sea's tens of sines leave the 200 Hz
/// physics loop.
const WAVE_FORCE_PERIOD: Period = Period(20_000_000);

/// Joint motion below which the thruster layout and the footprint are not rebuilt, rad. The
/// joint loops keep the joints creeping by tiny amounts; rebuilding the layout from the leg
/// kinematics at every physics step for them cost a third of a mission's run time, while a
/// 1e-4 rad change moves a thrust direction by 1e-4 rad and a hull by under 0.1 mm.
const LAYOUT_REBUILD_RAD: f64 = 1e-4;

fn posture_moved(a: &Posture, b: &Posture) -> bool {
    a.legs.iter().zip(&b.legs).any(|(p, q)| {
        (p.hee_rad - q.hee_rad).abs() > LAYOUT_REBUILD_RAD
            || (p.hfe_rad - q.hfe_rad).abs() > LAYOUT_REBUILD_RAD
            || (p.kfe_rad - q.kfe_rad).abs() > LAYOUT_REBUILD_RAD
            || (p.aee_rad - q.aee_rad).abs() > LAYOUT_REBUILD_RAD
    })
}

/// Derives independent stream seeds from one run seed (SplitMix64 finaliser), so that adding
/// a random source never shifts another's stream.
fn stream_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SimPlant {
    /// A simulation of `vehicle` in `sim`, starting at `start` in `posture`, seeded by `seed`.
    ///
    /// # Errors
    /// [`RangeError`] for invalid parameters (the physics rate among them).
    pub fn new(
        vehicle: VehicleParams,
        sim: SimParams,
        start: Pose2,
        posture: Posture,
        seed: u64,
    ) -> Result<Self, RangeError> {
        vehicle.validate()?;
        sim.validate()?;
        let period = Period::from_hz(sim.physics_rate_hz)
            .ok_or_else(|| RangeError::new("physics_rate_hz", sim.physics_rate_hz, "> 0"))?;
        let joints = JointServos::new(&vehicle.joint_limits, &vehicle.actuators, &posture);
        let posture = *joints.posture();
        Ok(Self {
            dynamics: Dynamics::new(vehicle.hydro.clone(), vehicle.mass_kg),
            environment: Environment::new(sim.environment, stream_seed(seed, 1)),
            world: World::new(sim.world),
            thrusters: ThrusterBank::new(&vehicle.thruster, &vehicle.actuators),
            pose_sensor: PoseSensor::new(sim.pose_fix, stream_seed(seed, 2)),
            joints,
            state: RigidBodyState {
                pose: start,
                twist: Twist2::default(),
            },
            time: SimTime::ZERO,
            period,
            commands: Commands::stop(),
            layout_posture: posture,
            mapping: ThrusterLayout::from_kinematics(&vehicle, &posture).mapping_matrix(),
            footprint: footprint(&vehicle, &posture),
            active_contacts: Vec::new(),
            collisions: Vec::new(),
            carried: None,
            wave_wrench: Vector3::zeros(),
            vehicle,
        })
    }

    /// The true rigid-body state.
    pub fn state(&self) -> &RigidBodyState {
        &self.state
    }

    /// The true posture (joint angles).
    pub fn posture(&self) -> &Posture {
        self.joints.posture()
    }

    /// The forces the thrusters produce now, N.
    pub fn thrust_n(&self) -> [f64; 4] {
        self.thrusters.thrust_n()
    }

    /// The body-frame wrench the thrusters apply now, `[X, Y, N]`.
    pub fn thruster_wrench(&self) -> Vector3<f64> {
        self.mapping * Vector4::from(self.thrusters.thrust_n())
    }

    /// The world (targets, obstacles).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The environment.
    pub fn environment(&self) -> &Environment {
        &self.environment
    }

    /// The collision footprint of the current posture.
    pub fn footprint(&self) -> &VehicleFootprint {
        &self.footprint
    }

    /// Every collision that has begun so far, in order.
    pub fn collisions(&self) -> &[CollisionEvent] {
        &self.collisions
    }

    /// The physics period.
    pub fn period(&self) -> Period {
        self.period
    }

    /// The wave motion of the body now.
    pub fn wave_motion(&self) -> WaveMotion {
        self.environment
            .wave_motion(self.time.as_secs_f64(), &self.state)
    }

    /// The body's 3-D pose in the inertial frame now (`T_world_body`), waves included.
    pub fn body_pose_3d(&self) -> Isometry3<f64> {
        body_pose_3d(&self.state.pose, &self.wave_motion())
    }

    /// Lifts target `i` onto the vehicle: it moves with the body and its mass is added to
    /// the vehicle's (a disc of its diameter about the centre for the yaw inertia). Returns
    /// false if there is no such target or one is already carried.
    pub fn attach_target(&mut self, i: usize) -> bool {
        if self.carried.is_some() {
            return false;
        }
        let Some(p) = self.world.params().targets.get(i).cloned() else {
            return false;
        };
        if let Some(t) = self.world.target_mut(i) {
            t.carried = true;
        }
        let r = p.diameter_m / 2.0;
        self.dynamics
            .set_payload(p.mass_kg, 0.5 * p.mass_kg * r * r);
        self.carried = Some(i);
        true
    }

    /// Puts the carried target down at the vehicle's position; it counts as delivered when
    /// that is inside the shore zone. Returns the target's index, if one was carried.
    pub fn release_target(&mut self) -> Option<usize> {
        let i = self.carried.take()?;
        let in_shore = self.world.in_shore(&self.state.pose.position());
        if let Some(t) = self.world.target_mut(i) {
            t.carried = false;
            t.delivered = in_shore;
        }
        self.dynamics.set_payload(0.0, 0.0);
        Some(i)
    }

    /// What the joint encoders read now (no pose fix is drawn).
    pub fn encoder_posture(&self) -> Posture {
        self.joints.encoders()
    }

    /// The index of the carried target, if any.
    pub fn carried_target(&self) -> Option<usize> {
        self.carried
    }

    fn step_physics(&mut self) -> Result<(), PlantError> {
        let dt = self.period.as_secs_f64();
        let t = self.time.as_secs_f64();
        self.environment.advance(dt);
        let thrust_cmd = match self.commands.thrusters {
            ThrusterCommand::ThrustN(f) => f,
            ThrusterCommand::DutyPct(d) => {
                d.map(|duty| thrust_from_duty(&self.vehicle.thruster, duty))
            }
        };
        self.thrusters.step(&thrust_cmd, dt);
        self.joints.step(&self.commands.joint_rates, dt);
        if posture_moved(self.joints.posture(), &self.layout_posture) {
            self.layout_posture = *self.joints.posture();
            self.mapping = ThrusterLayout::from_kinematics(&self.vehicle, &self.layout_posture)
                .mapping_matrix();
            self.footprint = footprint(&self.vehicle, &self.layout_posture);
        }
        let tau_thrusters = self.mapping * Vector4::from(self.thrusters.thrust_n());
        if self.time.0 % WAVE_FORCE_PERIOD.0 < self.period.0 {
            self.wave_wrench = self.environment.wave_wrench_body(
                t + 0.5 * WAVE_FORCE_PERIOD.as_secs_f64(),
                &self.state,
                self.dynamics.mass_kg(),
                &self.vehicle.hydro,
            );
        }
        let tau_waves = self.wave_wrench;
        let current = self.environment.current_inertial();
        let env = &self.environment;
        let hydro = &self.vehicle.hydro;
        self.state = self.dynamics.rk4_step(&self.state, t, dt, |_, s| {
            (
                tau_thrusters + tau_waves + env.wind_wrench_body(s, hydro),
                current,
            )
        });
        let s = &self.state;
        let finite = [
            s.pose.x_m,
            s.pose.y_m,
            s.pose.yaw_rad,
            s.twist.u_mps,
            s.twist.v_mps,
            s.twist.r_radps,
        ]
        .iter()
        .all(|v| v.is_finite());
        self.time = self.time.after(self.period);
        if !finite {
            return Err(PlantError::NonFinite {
                time: self.time,
                what: format!("{:?}", self.state),
            });
        }
        let wind = self.environment.wind_inertial();
        self.world.drift_targets(dt, &current, &wind);
        if let Some(i) = self.carried {
            let pose = self.state.pose;
            if let Some(target) = self.world.target_mut(i) {
                target.pose = pose;
            }
        }
        let contacts = self.world.collisions(&self.state.pose, &self.footprint);
        for c in &contacts {
            if !self.active_contacts.contains(c) {
                self.collisions.push(CollisionEvent {
                    time: self.time,
                    collision: *c,
                });
            }
        }
        self.active_contacts = contacts;
        Ok(())
    }
}

impl Plant for SimPlant {
    fn time(&self) -> SimTime {
        self.time
    }

    fn sense(&mut self) -> Sensors {
        Sensors {
            time: self.time,
            pose_fix: self.pose_sensor.measure(&self.state.pose),
            joints: self.joints.encoders(),
        }
    }

    fn actuate(&mut self, commands: &Commands) {
        self.commands = *commands;
    }

    fn advance_to(&mut self, t: SimTime) -> Result<(), PlantError> {
        if t < self.time {
            return Err(PlantError::TimeBackwards {
                now: self.time,
                requested: t,
            });
        }
        while self.time.after(self.period) <= t {
            self.step_physics()?;
        }
        Ok(())
    }
}
