//! Rigid-body, added-mass, damping and windage parameters of the 3-DOF manoeuvring model
//! used by the simulator ([`crate::sim::dynamics`]).
//!
//! The paper gives the mass (25 kg) and the performance (0.8 m/s, pi/3 rad/s) but no
//! hydrodynamic coefficients, so the damping is calibrated: with the thrust envelope of the
//! fully-actuated mode, `X_max = 4 f_max cos(pi/4) = 28.28 N` and
//! `N_max = 4 f_max r_hull = 22.58 N m` (10 N thrusters at the hull moment arm
//! `r_hull = 0.5646 m` that the leg kinematics give at zero joints; the paper's 0.637 m would
//! give 25.48 N m; see [`crate::control::allocation`] and [`crate::control::kinematics`]), the
//! steady state `d_lin U + d_quad U^2 = X_max` at
//! `U = 0.8 m/s` and `d_lin R + d_quad R^2 = N_max` at `R = pi/3 rad/s` fixes one combination of
//! each pair. We give the linear term a share `s = 0.2` of the drag at top speed (Otter-like
//! small craft are dominated by quadratic drag at cruise):
//!
//! | coefficient | formula | value |
//! |---|---|---|
//! | `d_u`, `d_v` | `s X_max / U` | 7.071 N s/m |
//! | `d_uu`, `d_vv` | `(1 - s) X_max / U^2` | 35.355 N s^2/m^2 |
//! | `d_r` | `s N_max / R` | 4.313 N m s |
//! | `d_rr` | `(1 - s) N_max / R^2` | 16.474 N m s^2 |
//!
//! Surge and sway share values because the X layout is symmetric about the body diagonals
//! (its sway envelope equals its surge envelope). Added masses are taken as 20 % of the rigid
//! body in surge and sway and 10 % in yaw, typical of slender catamaran-like hulls; they change
//! transients, not the calibrated top speeds.

use crate::config::{check_non_negative, check_positive, check_range, RangeError, Validate};
use serde::{Deserialize, Serialize};

/// Manoeuvring-model parameters (body frame: X forward, Y left, N about Z up).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HydroParams {
    /// Yaw moment of inertia about the body centre, kg m^2 (no value in the paper; 4 kg m^2 for
    /// 25 kg spread over a 1.2-1.8 m frame).
    pub yaw_inertia_kgm2: f64,
    /// Surge added mass `-X_udot`, kg.
    pub added_mass_surge_kg: f64,
    /// Sway added mass `-Y_vdot`, kg.
    pub added_mass_sway_kg: f64,
    /// Yaw added inertia `-N_rdot`, kg m^2.
    pub added_inertia_yaw_kgm2: f64,
    /// Linear surge damping `d_u`, N s/m.
    pub damping_surge_lin: f64,
    /// Quadratic surge damping `d_uu`, N s^2/m^2.
    pub damping_surge_quad: f64,
    /// Linear sway damping `d_v`, N s/m.
    pub damping_sway_lin: f64,
    /// Quadratic sway damping `d_vv`, N s^2/m^2.
    pub damping_sway_quad: f64,
    /// Linear yaw damping `d_r`, N m s.
    pub damping_yaw_lin: f64,
    /// Quadratic yaw damping `d_rr`, N m s^2.
    pub damping_yaw_quad: f64,
    /// Wind-exposed frontal area (seen from ahead), m^2.
    pub frontal_area_m2: f64,
    /// Wind-exposed lateral area (seen from the side), m^2.
    pub lateral_area_m2: f64,
    /// Length used for the wind yaw moment, m.
    pub wind_length_m: f64,
    /// Wind coefficients: `C_X = -cx cos(gamma)`, `C_Y = cy sin(gamma)`,
    /// `C_N = cn sin(2 gamma)` with `gamma` the relative wind's angle of attack (Blendermann's
    /// small-craft values are near these).
    pub wind_cx: f64,
    /// See `wind_cx`.
    pub wind_cy: f64,
    /// See `wind_cx`.
    pub wind_cn: f64,
}

impl Default for HydroParams {
    fn default() -> Self {
        let share = 0.2;
        let x_max = 40.0 * std::f64::consts::FRAC_1_SQRT_2;
        // Fully-actuated hull moment arm from the leg forward kinematics at zero joints.
        let n_max = 40.0 * 0.564553;
        let (u, r) = (0.8, std::f64::consts::PI / 3.0);
        Self {
            yaw_inertia_kgm2: 4.0,
            added_mass_surge_kg: 5.0,
            added_mass_sway_kg: 5.0,
            added_inertia_yaw_kgm2: 0.4,
            damping_surge_lin: share * x_max / u,
            damping_surge_quad: (1.0 - share) * x_max / (u * u),
            damping_sway_lin: share * x_max / u,
            damping_sway_quad: (1.0 - share) * x_max / (u * u),
            damping_yaw_lin: share * n_max / r,
            damping_yaw_quad: (1.0 - share) * n_max / (r * r),
            frontal_area_m2: 0.35,
            lateral_area_m2: 0.35,
            wind_length_m: 1.2,
            wind_cx: 0.6,
            wind_cy: 0.8,
            wind_cn: 0.08,
        }
    }
}

impl Validate for HydroParams {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("yaw_inertia_kgm2", self.yaw_inertia_kgm2, 0.01, 1000.0)?;
        for (name, v) in [
            ("added_mass_surge_kg", self.added_mass_surge_kg),
            ("added_mass_sway_kg", self.added_mass_sway_kg),
            ("added_inertia_yaw_kgm2", self.added_inertia_yaw_kgm2),
            ("damping_surge_lin", self.damping_surge_lin),
            ("damping_surge_quad", self.damping_surge_quad),
            ("damping_sway_lin", self.damping_sway_lin),
            ("damping_sway_quad", self.damping_sway_quad),
            ("damping_yaw_lin", self.damping_yaw_lin),
            ("damping_yaw_quad", self.damping_yaw_quad),
            ("frontal_area_m2", self.frontal_area_m2),
            ("lateral_area_m2", self.lateral_area_m2),
            ("wind_cx", self.wind_cx),
            ("wind_cy", self.wind_cy),
            ("wind_cn", self.wind_cn),
        ] {
            check_non_negative(name, v)?;
        }
        // Without damping on an axis nothing stops the vehicle there: a thrust would
        // accelerate it for ever.
        for (name, lin, quad) in [
            ("surge", self.damping_surge_lin, self.damping_surge_quad),
            ("sway", self.damping_sway_lin, self.damping_sway_quad),
            ("yaw", self.damping_yaw_lin, self.damping_yaw_quad),
        ] {
            if lin + quad <= 0.0 {
                return Err(RangeError::new(
                    format!("damping_{name}_lin"),
                    lin,
                    format!("some {name} damping (linear or quadratic > 0)"),
                ));
            }
        }
        check_positive("wind_length_m", self.wind_length_m)
    }
}
