//! The environment, all seeded: current, wind with gusts, and waves.
//!
//! Directions are the way the water or air moves *towards*, in degrees counter-clockwise from
//! the inertial x axis (east) in YAML (`*_deg`), radians inside.
//!
//! - Current: a constant vector plus an optional slow first-order Gauss-Markov wander per
//!   axis.
//! - Wind: a mean speed along its direction plus a first-order Gauss-Markov gust on the speed
//!   (`g' = -g / tau + w`, stationary standard deviation `sigma`), stepped exactly. The force
//!   on the vehicle uses the wind relative to the vehicle, with
//!   `X = 1/2 rho_a V_rw^2 C_X(gamma) A_F`, `Y = 1/2 rho_a V_rw^2 C_Y(gamma) A_L`,
//!   `N = 1/2 rho_a V_rw^2 C_N(gamma) A_L L` and `gamma = -atan2(v_rw, u_rw)` (Fossen's
//!   convention), coefficients in [`crate::model::HydroParams`].
//! - Waves: a JONSWAP spectrum of significant height `Hs` and peak period `Tp` sampled into
//!   components of random frequency within equal bins over `[0.5, 3] w_p`, random phase and a
//!   Gaussian directional spread; amplitudes are scaled so that `4 sqrt(m0) = Hs` exactly.
//!   Deep water: `k = w^2 / g`. The first-order force on the small vehicle is the water's
//!   surface acceleration times its mass plus added mass; the surface slope and elevation at
//!   the body centre give the roll, pitch and heave that shake the camera.

use crate::config::{check_non_negative, check_range, RangeError, Validate};
use crate::model::HydroParams;
use crate::sim::dynamics::RigidBodyState;
use nalgebra::{Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Standard gravity, m/s^2.
pub const GRAVITY_MPS2: f64 = 9.81;

/// The water current.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CurrentParams {
    /// Mean speed, m/s.
    pub speed_mps: f64,
    /// Direction the water flows towards, radians CCW from east (YAML: `direction_deg`).
    #[serde(rename = "direction_deg", with = "crate::config::deg")]
    pub direction_rad: f64,
    /// Standard deviation of the slow wander per axis, m/s (0: constant current).
    pub variation_sigma_mps: f64,
    /// Correlation time of the wander, s.
    pub variation_tau_s: f64,
}

/// The wind.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindParams {
    /// Mean speed, m/s.
    pub mean_speed_mps: f64,
    /// Direction the air moves towards, radians CCW from east (YAML: `direction_deg`).
    #[serde(rename = "direction_deg", with = "crate::config::deg")]
    pub direction_rad: f64,
    /// Gust standard deviation on the speed, m/s.
    pub gust_sigma_mps: f64,
    /// Gust correlation time, s.
    pub gust_tau_s: f64,
}

/// The sea state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaveParams {
    /// Significant wave height `Hs`, m (0: calm water).
    pub significant_height_m: f64,
    /// Peak period `Tp`, s.
    pub peak_period_s: f64,
    /// Mean direction the waves travel towards, radians CCW from east (YAML: `direction_deg`).
    #[serde(rename = "direction_deg", with = "crate::config::deg")]
    pub direction_rad: f64,
    /// Standard deviation of the component directions, radians (YAML: `spread_deg`).
    #[serde(rename = "spread_deg", with = "crate::config::deg")]
    pub spread_rad: f64,
    /// JONSWAP peak enhancement `gamma` (3.3 typical; 1 gives Pierson-Moskowitz).
    pub peak_enhancement: f64,
    /// Number of components.
    pub components: usize,
}

impl Default for WaveParams {
    fn default() -> Self {
        Self {
            significant_height_m: 0.0,
            peak_period_s: 2.0,
            direction_rad: 0.0,
            spread_rad: 15f64.to_radians(),
            peak_enhancement: 3.3,
            components: 40,
        }
    }
}

/// Everything about the environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentParams {
    /// Water current.
    pub current: CurrentParams,
    /// Wind.
    pub wind: WindParams,
    /// Waves.
    pub waves: WaveParams,
    /// Air density, kg/m^3.
    pub air_density_kgpm3: f64,
}

impl Default for EnvironmentParams {
    fn default() -> Self {
        Self {
            current: CurrentParams::default(),
            wind: WindParams::default(),
            waves: WaveParams::default(),
            air_density_kgpm3: 1.225,
        }
    }
}

impl Validate for EnvironmentParams {
    fn validate(&self) -> Result<(), RangeError> {
        let c = &self.current;
        check_range("current.speed_mps", c.speed_mps, 0.0, 5.0)?;
        check_range(
            "current.direction_deg",
            c.direction_rad.to_degrees(),
            -360.0,
            360.0,
        )?;
        check_non_negative("current.variation_sigma_mps", c.variation_sigma_mps)?;
        if c.variation_sigma_mps > 0.0 {
            check_range("current.variation_tau_s", c.variation_tau_s, 0.1, 1e6)?;
        }
        let w = &self.wind;
        check_range("wind.mean_speed_mps", w.mean_speed_mps, 0.0, 40.0)?;
        check_range(
            "wind.direction_deg",
            w.direction_rad.to_degrees(),
            -360.0,
            360.0,
        )?;
        check_non_negative("wind.gust_sigma_mps", w.gust_sigma_mps)?;
        if w.gust_sigma_mps > 0.0 {
            check_range("wind.gust_tau_s", w.gust_tau_s, 0.1, 1e4)?;
        }
        let s = &self.waves;
        check_range(
            "waves.significant_height_m",
            s.significant_height_m,
            0.0,
            2.0,
        )?;
        if s.significant_height_m > 0.0 {
            check_range("waves.peak_period_s", s.peak_period_s, 0.5, 30.0)?;
            check_range("waves.peak_enhancement", s.peak_enhancement, 1.0, 10.0)?;
            check_range("waves.components", s.components as f64, 1.0, 1000.0)?;
        }
        check_range("waves.spread_deg", s.spread_rad.to_degrees(), 0.0, 90.0)?;
        check_range("air_density_kgpm3", self.air_density_kgpm3, 0.5, 2.0)
    }
}

/// One regular wave component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveComponent {
    /// Amplitude, m.
    pub amplitude_m: f64,
    /// Angular frequency, rad/s.
    pub frequency_radps: f64,
    /// Wave number, rad/m.
    pub wavenumber_radpm: f64,
    /// Direction of travel, radians CCW from east.
    pub direction_rad: f64,
    /// Phase, radians.
    pub phase_rad: f64,
}

/// A component with its trigonometry done once: the physics step evaluates every component
/// several times a step, so only the one `sin`/`cos` of the phase remains per evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
struct WaveTerm {
    omega: f64,
    phase: f64,
    /// Wave-number vector, rad/m.
    k: Vector2<f64>,
    /// Unit direction of travel.
    dir: Vector2<f64>,
    amplitude: f64,
    /// `a w^2`: surface acceleration amplitude.
    accel: f64,
    /// `a k`: slope amplitude.
    slope: f64,
}

impl WaveTerm {
    fn new(c: &WaveComponent) -> Self {
        let (s, co) = c.direction_rad.sin_cos();
        let dir = Vector2::new(co, s);
        Self {
            omega: c.frequency_radps,
            phase: c.phase_rad,
            k: dir * c.wavenumber_radpm,
            dir,
            amplitude: c.amplitude_m,
            accel: c.amplitude_m * c.frequency_radps * c.frequency_radps,
            slope: c.amplitude_m * c.wavenumber_radpm,
        }
    }

    fn argument(&self, t_s: f64, p: &Vector2<f64>) -> f64 {
        self.omega * t_s - self.k.dot(p) + self.phase
    }
}

/// The JONSWAP spectral density shape (unscaled: `alpha = 1`), m^2 s.
pub fn jonswap_shape(omega_radps: f64, peak_radps: f64, gamma: f64) -> f64 {
    if omega_radps <= 0.0 {
        return 0.0;
    }
    let sigma = if omega_radps <= peak_radps {
        0.07
    } else {
        0.09
    };
    let r = (-(omega_radps - peak_radps).powi(2) / (2.0 * sigma * sigma * peak_radps * peak_radps))
        .exp();
    GRAVITY_MPS2
        * GRAVITY_MPS2
        * omega_radps.powi(-5)
        * (-1.25 * (peak_radps / omega_radps).powi(4)).exp()
        * gamma.powf(r)
}

/// Samples the wave components of a sea state (none for `Hs = 0`).
pub fn sample_waves(params: &WaveParams, rng: &mut ChaCha8Rng) -> Vec<WaveComponent> {
    if params.significant_height_m <= 0.0 || params.components == 0 {
        return Vec::new();
    }
    let wp = 2.0 * PI / params.peak_period_s;
    let (lo, hi) = (0.5 * wp, 3.0 * wp);
    let n = params.components;
    let dw = (hi - lo) / n as f64;
    let mut comps: Vec<WaveComponent> = (0..n)
        .map(|i| {
            let w = lo + (i as f64 + rng.gen::<f64>()) * dw;
            let spread: f64 = StandardNormal.sample(rng);
            WaveComponent {
                amplitude_m: (2.0 * jonswap_shape(w, wp, params.peak_enhancement) * dw).sqrt(),
                frequency_radps: w,
                wavenumber_radpm: w * w / GRAVITY_MPS2,
                direction_rad: params.direction_rad + params.spread_rad * spread,
                phase_rad: rng.gen::<f64>() * 2.0 * PI,
            }
        })
        .collect();
    // Scale to the requested Hs: m0 = sum a^2 / 2 and Hs = 4 sqrt(m0).
    let m0: f64 = comps
        .iter()
        .map(|c| 0.5 * c.amplitude_m * c.amplitude_m)
        .sum();
    let scale = params.significant_height_m / (4.0 * m0.sqrt());
    for c in &mut comps {
        c.amplitude_m *= scale;
    }
    comps
}

/// Roll, pitch and heave of the body following the wave surface.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WaveMotion {
    /// Surface elevation at the body centre, m (up).
    pub heave_m: f64,
    /// Roll about body X, radians (positive: left side up).
    pub roll_rad: f64,
    /// Pitch about body Y, radians (positive: nose down, right-handed about Y-left).
    pub pitch_rad: f64,
}

/// The running environment: its parameters, the seeded random processes and the waves.
#[derive(Debug, Clone)]
pub struct Environment {
    params: EnvironmentParams,
    rng: ChaCha8Rng,
    current_wander: Vector2<f64>,
    gust_mps: f64,
    current_process: GaussMarkov,
    gust_process: GaussMarkov,
    waves: Vec<WaveComponent>,
    terms: Vec<WaveTerm>,
}

/// Exact discretisation of a first-order Gauss-Markov process over a fixed step:
/// `x' = a x + sigma sqrt(1 - a^2) w` with `a = exp(-dt / tau)`, the coefficients computed
/// once per step length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GaussMarkov {
    sigma: f64,
    tau_s: f64,
    dt_s: f64,
    a: f64,
    b: f64,
}

impl GaussMarkov {
    /// A process of stationary standard deviation `sigma` and correlation time `tau_s`.
    pub(crate) fn new(sigma: f64, tau_s: f64) -> Self {
        Self {
            sigma,
            tau_s,
            dt_s: f64::NAN,
            a: 0.0,
            b: 0.0,
        }
    }

    /// The process `dt_s` after the value `x` (zero, and no draw, when `sigma` is zero).
    pub(crate) fn step(&mut self, x: f64, dt_s: f64, rng: &mut ChaCha8Rng) -> f64 {
        if self.sigma <= 0.0 {
            return 0.0;
        }
        if dt_s != self.dt_s {
            self.dt_s = dt_s;
            self.a = (-dt_s / self.tau_s).exp();
            self.b = self.sigma * (1.0 - self.a * self.a).sqrt();
        }
        let w: f64 = StandardNormal.sample(rng);
        self.a * x + self.b * w
    }
}

impl Environment {
    /// The environment of `params`, its random processes seeded by `seed`. Gusts and the
    /// current's wander start from a draw of their stationary distributions.
    pub fn new(params: EnvironmentParams, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let waves = sample_waves(&params.waves, &mut rng);
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let current_wander = Vector2::new(normal(), normal()) * params.current.variation_sigma_mps;
        let gust_mps = normal() * params.wind.gust_sigma_mps;
        let terms = waves.iter().map(WaveTerm::new).collect();
        let current_process = GaussMarkov::new(
            params.current.variation_sigma_mps,
            params.current.variation_tau_s,
        );
        let gust_process = GaussMarkov::new(params.wind.gust_sigma_mps, params.wind.gust_tau_s);
        Self {
            params,
            rng,
            current_wander,
            gust_mps,
            current_process,
            gust_process,
            waves,
            terms,
        }
    }

    /// Replaces the sea by these components (for a recorded or hand-made sea).
    pub fn set_waves(&mut self, waves: Vec<WaveComponent>) {
        self.terms = waves.iter().map(WaveTerm::new).collect();
        self.waves = waves;
    }

    /// The parameters.
    pub fn params(&self) -> &EnvironmentParams {
        &self.params
    }

    /// The wave components.
    pub fn waves(&self) -> &[WaveComponent] {
        &self.waves
    }

    /// Advances the random processes (gusts, current wander) by `dt_s`. Call once per physics
    /// step; forces within the step hold them.
    pub fn advance(&mut self, dt_s: f64) {
        for i in 0..2 {
            self.current_wander[i] =
                self.current_process
                    .step(self.current_wander[i], dt_s, &mut self.rng);
        }
        self.gust_mps = self.gust_process.step(self.gust_mps, dt_s, &mut self.rng);
    }

    /// The current's velocity in the inertial frame, m/s.
    pub fn current_inertial(&self) -> Vector2<f64> {
        let c = &self.params.current;
        let (s, co) = c.direction_rad.sin_cos();
        Vector2::new(co, s) * c.speed_mps + self.current_wander
    }

    /// The wind velocity in the inertial frame, m/s (speed never negative).
    pub fn wind_inertial(&self) -> Vector2<f64> {
        let w = &self.params.wind;
        let (s, c) = w.direction_rad.sin_cos();
        Vector2::new(c, s) * (w.mean_speed_mps + self.gust_mps).max(0.0)
    }

    /// The wind's body-frame wrench `[X, Y, N]` on a vehicle in `state`.
    pub fn wind_wrench_body(&self, state: &RigidBodyState, hydro: &HydroParams) -> Vector3<f64> {
        wind_wrench(
            &self.wind_inertial(),
            state,
            hydro,
            self.params.air_density_kgpm3,
        )
    }

    /// Surface elevation at `p` (inertial), m.
    pub fn wave_elevation(&self, t_s: f64, p: &Vector2<f64>) -> f64 {
        self.terms
            .iter()
            .map(|c| c.amplitude * c.argument(t_s, p).cos())
            .sum()
    }

    /// The first-order wave force on the vehicle, body frame `[X, Y, 0]`:
    /// `(m + a) * (surface water acceleration)` per axis. For each component of elevation
    /// `a cos(theta)`, `theta = w t - k.p + phi`, the surface particle velocity along the
    /// direction of travel is `a w cos(theta)` (in phase with the elevation: forward under a
    /// crest), so its acceleration is `-a w^2 sin(theta)`.
    pub fn wave_wrench_body(
        &self,
        t_s: f64,
        state: &RigidBodyState,
        mass_kg: f64,
        hydro: &HydroParams,
    ) -> Vector3<f64> {
        let p = state.pose.position();
        let mut acc = Vector2::zeros();
        for c in &self.terms {
            acc -= c.dir * (c.accel * c.argument(t_s, &p).sin());
        }
        let (s, c) = state.pose.yaw_rad.sin_cos();
        let acc_body = Vector2::new(c * acc.x + s * acc.y, -s * acc.x + c * acc.y);
        Vector3::new(
            (mass_kg + hydro.added_mass_surge_kg) * acc_body.x,
            (mass_kg + hydro.added_mass_sway_kg) * acc_body.y,
            0.0,
        )
    }

    /// Heave, roll and pitch of a body at `state` following the surface.
    pub fn wave_motion(&self, t_s: f64, state: &RigidBodyState) -> WaveMotion {
        let p = state.pose.position();
        let mut slope = Vector2::zeros();
        for c in &self.terms {
            // d/dx of a cos(w t - k (x cos b + y sin b) + phi) = a k sin(...) cos b.
            slope += c.dir * (c.slope * c.argument(t_s, &p).sin());
        }
        let (s, c) = state.pose.yaw_rad.sin_cos();
        let slope_x_body = c * slope.x + s * slope.y;
        let slope_y_body = -s * slope.x + c * slope.y;
        WaveMotion {
            heave_m: self.wave_elevation(t_s, &p),
            roll_rad: slope_y_body.atan(),
            pitch_rad: -slope_x_body.atan(),
        }
    }
}

/// The wind wrench for a given wind velocity (inertial, m/s).
pub fn wind_wrench(
    wind_inertial: &Vector2<f64>,
    state: &RigidBodyState,
    hydro: &HydroParams,
    air_density_kgpm3: f64,
) -> Vector3<f64> {
    let (s, c) = state.pose.yaw_rad.sin_cos();
    let uw = c * wind_inertial.x + s * wind_inertial.y;
    let vw = -s * wind_inertial.x + c * wind_inertial.y;
    let u_rw = state.twist.u_mps - uw;
    let v_rw = state.twist.v_mps - vw;
    let v2 = u_rw * u_rw + v_rw * v_rw;
    if v2 == 0.0 {
        return Vector3::zeros();
    }
    // gamma = -atan2(v_rw, u_rw), so cos(gamma) = u_rw / V and sin(gamma) = -v_rw / V: no
    // trigonometry needed in the physics loop.
    let speed = v2.sqrt();
    let (cos_g, sin_g) = (u_rw / speed, -v_rw / speed);
    let q = 0.5 * air_density_kgpm3 * v2;
    Vector3::new(
        -q * hydro.wind_cx * cos_g * hydro.frontal_area_m2,
        q * hydro.wind_cy * sin_g * hydro.lateral_area_m2,
        q * hydro.wind_cn * 2.0 * sin_g * cos_g * hydro.lateral_area_m2 * hydro.wind_length_m,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Pose2, Twist2};

    fn still() -> RigidBodyState {
        RigidBodyState::default()
    }

    #[test]
    fn calm_water_gives_no_wave_force_or_motion() {
        let env = Environment::new(EnvironmentParams::default(), 7);
        assert!(env.waves().is_empty());
        let s = RigidBodyState {
            pose: Pose2::new(1.0, 2.0, 0.3),
            twist: Twist2::new(0.4, 0.1, 0.2),
        };
        for k in 0..50 {
            let t = k as f64 * 0.37;
            assert_eq!(
                env.wave_wrench_body(t, &s, 25.0, &HydroParams::default()),
                Vector3::zeros()
            );
            assert_eq!(env.wave_motion(t, &s), WaveMotion::default());
        }
    }

    #[test]
    fn wind_force_scales_with_relative_speed_squared_and_pushes_downwind() {
        let h = HydroParams::default();
        let f1 = wind_wrench(&Vector2::new(2.0, 0.0), &still(), &h, 1.225);
        let f2 = wind_wrench(&Vector2::new(4.0, 0.0), &still(), &h, 1.225);
        assert!(f1.x > 0.0, "a tail wind pushes forward");
        assert!((f2.x / f1.x - 4.0).abs() < 1e-12);
        // Relative speed is what counts: moving at the wind's speed cancels it.
        let moving = RigidBodyState {
            pose: Pose2::default(),
            twist: Twist2::new(2.0, 0.0, 0.0),
        };
        assert_eq!(
            wind_wrench(&Vector2::new(2.0, 0.0), &moving, &h, 1.225),
            Vector3::zeros()
        );
        // A beam wind from the right (towards +y, body left) pushes left, with the analytic
        // magnitude 1/2 rho V^2 cy A_L.
        let side = wind_wrench(&Vector2::new(0.0, 3.0), &still(), &h, 1.225);
        let expected = 0.5 * 1.225 * 9.0 * h.wind_cy * h.lateral_area_m2;
        assert!((side.y - expected).abs() < 1e-12 && side.x.abs() < 1e-12);
        // Oblique: still quadratic in speed.
        let o1 = wind_wrench(&Vector2::new(1.0, 1.0), &still(), &h, 1.225);
        let o3 = wind_wrench(&Vector2::new(3.0, 3.0), &still(), &h, 1.225);
        assert!((o3 - o1 * 9.0).norm() < 1e-9);
    }

    #[test]
    fn sampled_sea_has_the_requested_significant_height() {
        let params = EnvironmentParams {
            waves: WaveParams {
                significant_height_m: 0.2,
                peak_period_s: 2.5,
                components: 60,
                ..WaveParams::default()
            },
            ..EnvironmentParams::default()
        };
        let env = Environment::new(params, 42);
        // Hs from the elevation record at one point (independent of the construction):
        // 4 * standard deviation over a long record.
        let n = 200_000;
        let dt = 0.05;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for k in 0..n {
            let z = env.wave_elevation(k as f64 * dt, &Vector2::new(0.5, -0.3));
            sum += z;
            sum2 += z * z;
        }
        let mean = sum / n as f64;
        let hs = 4.0 * (sum2 / n as f64 - mean * mean).sqrt();
        assert!((hs - 0.2).abs() < 0.01, "Hs from record {hs}");
        // The most energetic component sits at the spectral peak.
        let top = env
            .waves()
            .iter()
            .max_by(|a, b| a.amplitude_m.total_cmp(&b.amplitude_m))
            .map(|c| c.frequency_radps)
            .unwrap_or(0.0);
        let wp = 2.0 * PI / 2.5;
        assert!(
            (top - wp).abs() < 2.5 * wp / 60.0 * 1.01,
            "peak at {top}, expected {wp}"
        );
    }

    #[test]
    fn wave_force_and_motion_match_a_single_regular_wave() {
        // A regular wave travelling east: a = 0.05 m, T = 2 s.
        let w = 2.0 * PI / 2.0;
        let comp = WaveComponent {
            amplitude_m: 0.05,
            frequency_radps: w,
            wavenumber_radpm: w * w / GRAVITY_MPS2,
            direction_rad: 0.0,
            phase_rad: 0.0,
        };
        let mut env = Environment::new(EnvironmentParams::default(), 1);
        env.set_waves(vec![comp]);
        let h = HydroParams::default();
        // Linear deep-water theory: the surface particle velocity along the direction of
        // travel is w times the elevation (forward under a crest, back under a trough), so
        // the water's acceleration is w times the elevation's rate, here by central
        // differences of the elevation alone.
        let water_accel = |t: f64| {
            let dt = 1e-5;
            let origin = Vector2::zeros();
            w * (env.wave_elevation(t + dt, &origin) - env.wave_elevation(t - dt, &origin))
                / (2.0 * dt)
        };
        for t in [0.3, 0.8, 1.4] {
            let f = env.wave_wrench_body(t, &still(), 25.0, &h);
            let expected = (25.0 + h.added_mass_surge_kg) * water_accel(t);
            assert!(
                (f.x - expected).abs() < 1e-6 * expected.abs().max(1.0) && f.y.abs() < 1e-12,
                "t = {t}: {} vs {expected}",
                f.x
            );
        }
        // A quarter period before a crest (w t = 3 pi / 2: the elevation rising through zero)
        // the water accelerates with the wave, at its full a w^2.
        let f = env.wave_wrench_body(1.5, &still(), 25.0, &h);
        let full = (25.0 + h.added_mass_surge_kg) * 0.05 * w * w;
        assert!((f.x - full).abs() < 1e-9, "{} vs {full}", f.x);
        let t = 0.3;
        let f = env.wave_wrench_body(t, &still(), 25.0, &h);
        // Facing north, the same force is a sway force to the right (negative Y).
        let north = RigidBodyState {
            pose: Pose2::new(0.0, 0.0, PI / 2.0),
            twist: Twist2::default(),
        };
        let fy = env.wave_wrench_body(t, &north, 25.0, &h).y;
        let ratio = (25.0 + h.added_mass_sway_kg) / (25.0 + h.added_mass_surge_kg);
        assert!((fy + f.x * ratio).abs() < 1e-12, "{fy} vs {}", f.x);
        // Heave is the elevation; the slope ahead pitches the nose up (negative pitch).
        let m = env.wave_motion(t, &still());
        assert!((m.heave_m - 0.05 * (w * t).cos()).abs() < 1e-12);
        let slope = 0.05 * comp.wavenumber_radpm * (w * t).sin();
        assert!((m.pitch_rad + slope.atan()).abs() < 1e-12 && m.roll_rad.abs() < 1e-12);
    }

    #[test]
    fn gusts_have_the_stated_statistics_and_are_seeded() {
        let params = EnvironmentParams {
            wind: WindParams {
                mean_speed_mps: 5.0,
                direction_rad: 0.0,
                gust_sigma_mps: 1.0,
                gust_tau_s: 2.0,
            },
            ..EnvironmentParams::default()
        };
        let record = |seed: u64| {
            let mut env = Environment::new(params.clone(), seed);
            (0..200_000)
                .map(|_| {
                    env.advance(0.05);
                    env.wind_inertial().x - 5.0
                })
                .collect::<Vec<f64>>()
        };
        let g = record(3);
        assert_eq!(g, record(3), "same seed, same gusts");
        assert_ne!(g[..10], record(4)[..10]);
        let n = g.len() as f64;
        let var = g.iter().map(|x| x * x).sum::<f64>() / n;
        assert!((var.sqrt() - 1.0).abs() < 0.05, "sigma {}", var.sqrt());
        // Autocorrelation at one correlation time is 1/e.
        let lag = 40; // 2 s / 0.05 s
        let c: f64 = g.windows(lag + 1).map(|w| w[0] * w[lag]).sum::<f64>() / (n - lag as f64);
        assert!(
            (c / var - (-1.0f64).exp()).abs() < 0.05,
            "rho(tau) = {}",
            c / var
        );
    }

    #[test]
    fn validation_names_the_field() {
        let mut p = EnvironmentParams::default();
        p.waves.significant_height_m = 3.0;
        assert_eq!(
            p.validate().unwrap_err().field,
            "waves.significant_height_m"
        );
        let p = EnvironmentParams {
            wind: WindParams {
                gust_sigma_mps: 1.0,
                gust_tau_s: 0.0,
                ..WindParams::default()
            },
            ..EnvironmentParams::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "wind.gust_tau_s");
    }
}
