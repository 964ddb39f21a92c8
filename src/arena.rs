//! What a mission and a plant both know of the arena: rectangular zones (the shore where a
//! rescued target is released, the geofence) and the AprilTags on a target.
//!
//! The mission names targets by their tags and last known positions, and the arena by its
//! zones; how the world around them behaves (walls, obstacles, drift, the targets' masses)
//! belongs to whichever plant simulates it ([`crate::sim::scenario`] for the built-in one).

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// A rectangular zone in the inertial frame (the shore, a geofence).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// Centre `[x, y]`, m.
    pub centre_m: [f64; 2],
    /// Side lengths `[along, across]`, m.
    pub size_m: [f64; 2],
    /// Orientation of the first side, radians CCW (YAML: `yaw_deg`).
    #[serde(rename = "yaw_deg", with = "crate::config::deg", default)]
    pub yaw_rad: f64,
}

impl Zone {
    /// The zone's two side directions (unit vectors, inertial frame): along, then across.
    pub fn axes(&self) -> [Vector2<f64>; 2] {
        let (s, c) = self.yaw_rad.sin_cos();
        [Vector2::new(c, s), Vector2::new(-s, c)]
    }

    /// Whether `p` (inertial, m) lies inside the zone or on its border.
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        let d = p - Vector2::from(self.centre_m);
        let [along, across] = self.axes();
        d.dot(&along).abs() <= self.size_m[0] / 2.0 && d.dot(&across).abs() <= self.size_m[1] / 2.0
    }
}

/// An AprilTag on a target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TagParams {
    /// Tag family name, e.g. `tag36h11`.
    pub family: String,
    /// Tag id.
    pub id: u32,
    /// Tag size (outer black border edge), m.
    pub size_m: f64,
    /// Position of the tag centre on the target `[x, y, z]` in the target frame, m.
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// Yaw of the tag on the target, radians (YAML: `yaw_deg`).
    #[serde(rename = "yaw_deg", with = "crate::config::deg", default)]
    pub yaw_rad: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turned_zone_contains_what_lies_inside_its_turned_sides() {
        // 4 m along x' by 1 m across, turned 90 deg: it spans 1 m in x and 4 m in y.
        let z = Zone {
            centre_m: [10.0, 5.0],
            size_m: [4.0, 1.0],
            yaw_rad: std::f64::consts::FRAC_PI_2,
        };
        assert!(z.contains(&Vector2::new(10.0, 6.9)));
        assert!(z.contains(&Vector2::new(10.4, 3.1)));
        assert!(!z.contains(&Vector2::new(11.0, 5.0)));
        assert!(!z.contains(&Vector2::new(10.0, 7.1)));
    }
}
