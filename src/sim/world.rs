//! The world the vehicle moves in: a pool or open water with a shore zone, the paper's three
//! kinds of obstacle, and floating targets that drift.
//!
//! Collisions are decided in plan view with heights where they matter, for each part of the
//! vehicle's [`VehicleFootprint`] (the central body and the four hulls, from the leg
//! kinematics of the current posture):
//! - pool walls and passage walls stop every part;
//! - a crossbar at height `h` is hit by a part that passes under it while standing taller
//!   than `h` (the body top, or a hull top);
//! - a low floating obstacle of height `h` is hit by any hull that touches it, and by the body
//!   when its underside is lower than `h` (the vehicle may straddle it);
//! - a floating target is hit by a hull; the body passing over it is the pickup manoeuvre.
//!
//! Targets drift with the current plus a leeway fraction of the wind (a common first model
//! for small floating objects), unless carried.

use crate::config::{check_positive, check_range, RangeError, Validate};
use crate::model::Pose2;
use crate::sim::geometry::Obb;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

pub use crate::arena::{TagParams, Zone};

/// The water area.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")]
pub enum Boundary {
    /// A rectangular pool with walls at `x = 0, size_x` and `y = 0, size_y` (the paper's is
    /// 6 m x 6 m).
    Pool {
        /// Extent in x, m.
        size_x_m: f64,
        /// Extent in y, m.
        size_y_m: f64,
    },
    /// Open water without walls.
    OpenWater,
}

impl Default for Boundary {
    fn default() -> Self {
        Self::Pool {
            size_x_m: 6.0,
            size_y_m: 6.0,
        }
    }
}

impl Obstacle {
    /// The obstacle's boxes in plan view (inertial frame): a passage's two walls, a
    /// crossbar's bar, a low obstacle's block.
    pub fn plan_boxes(&self) -> Vec<Obb> {
        match self {
            Self::NarrowPassage {
                centre_m,
                yaw_rad,
                width_m,
                length_m,
                wall_thickness_m,
            } => {
                let c = Vector2::from(*centre_m);
                let across = Vector2::new(-yaw_rad.sin(), yaw_rad.cos());
                let offset = across * (width_m / 2.0 + wall_thickness_m / 2.0);
                [c + offset, c - offset]
                    .map(|w| Obb::new(w, *length_m, *wall_thickness_m, *yaw_rad))
                    .to_vec()
            }
            Self::Crossbar {
                centre_m,
                yaw_rad,
                span_m,
                thickness_m,
                ..
            } => vec![Obb::new(
                Vector2::from(*centre_m),
                *thickness_m,
                *span_m,
                *yaw_rad,
            )],
            Self::Low {
                centre_m,
                yaw_rad,
                size_m,
                ..
            } => vec![Obb::new(
                Vector2::from(*centre_m),
                size_m[0],
                size_m[1],
                *yaw_rad,
            )],
        }
    }

    /// What a plot calls the obstacle.
    pub fn label(&self) -> &'static str {
        match self {
            Self::NarrowPassage { .. } => "passage",
            Self::Crossbar { .. } => "crossbar",
            Self::Low { .. } => "low obstacle",
        }
    }
}

/// An obstacle, in the paper's three kinds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case", tag = "kind")]
pub enum Obstacle {
    /// Two parallel walls `width_m` apart (inner faces), `length_m` long, along `yaw`.
    NarrowPassage {
        /// Centre of the passage, m.
        centre_m: [f64; 2],
        /// Direction of travel through the passage, radians CCW (YAML: `yaw_deg`).
        #[serde(rename = "yaw_deg", with = "crate::config::deg", default)]
        yaw_rad: f64,
        /// Clear width between the walls, m.
        width_m: f64,
        /// Length of the walls, m.
        length_m: f64,
        /// Wall thickness, m.
        #[serde(default = "default_wall_thickness")]
        wall_thickness_m: f64,
    },
    /// A horizontal bar across the direction of travel, its underside `height_m` above the
    /// water.
    Crossbar {
        /// Centre of the bar, m.
        centre_m: [f64; 2],
        /// Direction of travel under the bar, radians CCW (YAML: `yaw_deg`).
        #[serde(rename = "yaw_deg", with = "crate::config::deg", default)]
        yaw_rad: f64,
        /// Length of the bar (across the travel direction), m.
        span_m: f64,
        /// Height of the bar's underside above the water, m.
        height_m: f64,
        /// Thickness of the bar along the travel direction, m.
        #[serde(default = "default_wall_thickness")]
        thickness_m: f64,
    },
    /// A low floating obstacle of `height_m` above the water.
    Low {
        /// Centre, m.
        centre_m: [f64; 2],
        /// Orientation, radians CCW (YAML: `yaw_deg`).
        #[serde(rename = "yaw_deg", with = "crate::config::deg", default)]
        yaw_rad: f64,
        /// Side lengths `[along, across]`, m.
        size_m: [f64; 2],
        /// Height above the water, m.
        height_m: f64,
    },
}

fn default_wall_thickness() -> f64 {
    0.05
}

/// A floating target to be rescued.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetParams {
    /// Name, used in reports.
    pub name: String,
    /// Initial position `[x, y]`, m.
    pub position_m: [f64; 2],
    /// Initial heading, radians (YAML: `yaw_deg`).
    #[serde(rename = "yaw_deg", with = "crate::config::deg", default)]
    pub yaw_rad: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Diameter of the floating body, m.
    pub diameter_m: f64,
    /// Tags on it.
    #[serde(default)]
    pub tags: Vec<TagParams>,
    /// Drift speed as a fraction of the wind speed (leeway), 0..0.2.
    #[serde(default = "default_leeway")]
    pub leeway_fraction: f64,
}

fn default_leeway() -> f64 {
    0.03
}

/// Everything static about the world plus the targets' initial states.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldParams {
    /// Pool or open water.
    pub boundary: Boundary,
    /// The shore zone, if any.
    pub shore: Option<Zone>,
    /// Obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Floating targets.
    pub targets: Vec<TargetParams>,
}

impl Validate for WorldParams {
    fn validate(&self) -> Result<(), RangeError> {
        if let Boundary::Pool { size_x_m, size_y_m } = self.boundary {
            check_range("boundary.size_x_m", size_x_m, 1.0, 1000.0)?;
            check_range("boundary.size_y_m", size_y_m, 1.0, 1000.0)?;
        }
        if let Some(z) = &self.shore {
            check_positive("shore.size_m[0]", z.size_m[0])?;
            check_positive("shore.size_m[1]", z.size_m[1])?;
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let at = |e: RangeError| e.within(&format!("obstacles[{i}]"));
            match o {
                Obstacle::NarrowPassage {
                    width_m,
                    length_m,
                    wall_thickness_m,
                    ..
                } => {
                    check_range("width_m", *width_m, 0.1, 100.0).map_err(at)?;
                    check_positive("length_m", *length_m).map_err(at)?;
                    check_positive("wall_thickness_m", *wall_thickness_m).map_err(at)?;
                }
                Obstacle::Crossbar {
                    span_m,
                    height_m,
                    thickness_m,
                    ..
                } => {
                    check_positive("span_m", *span_m).map_err(at)?;
                    check_range("height_m", *height_m, 0.0, 10.0).map_err(at)?;
                    check_positive("thickness_m", *thickness_m).map_err(at)?;
                }
                Obstacle::Low {
                    size_m, height_m, ..
                } => {
                    check_positive("size_m[0]", size_m[0]).map_err(at)?;
                    check_positive("size_m[1]", size_m[1]).map_err(at)?;
                    check_range("height_m", *height_m, 0.0, 10.0).map_err(at)?;
                }
            }
        }
        for (i, t) in self.targets.iter().enumerate() {
            let at = |e: RangeError| e.within(&format!("targets[{i}]"));
            check_range("mass_kg", t.mass_kg, 0.0, 1000.0).map_err(at)?;
            check_range("diameter_m", t.diameter_m, 0.01, 10.0).map_err(at)?;
            check_range("leeway_fraction", t.leeway_fraction, 0.0, 0.2).map_err(at)?;
            for (k, tag) in t.tags.iter().enumerate() {
                check_range("size_m", tag.size_m, 0.005, 5.0)
                    .map_err(|e| at(e.within(&format!("tags[{k}]"))))?;
            }
        }
        Ok(())
    }
}

/// The vehicle's shape for collision checks, in the body frame, for its current posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleFootprint {
    /// The central body in plan view (body frame).
    pub body: Obb,
    /// The four hulls in plan view (body frame).
    pub hulls: [Obb; 4],
    /// Height of the body's top above the water, m.
    pub body_top_m: f64,
    /// Height of the body's underside above the water, m.
    pub body_underside_m: f64,
    /// Height of the hulls' tops above the water, m.
    pub hull_top_m: f64,
}

/// Which part of the vehicle touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehiclePart {
    /// The central body.
    Body,
    /// Hull `j` (index 0..3 for the paper's legs 1..4).
    Hull(usize),
}

/// What was hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Contact {
    /// A pool wall.
    PoolWall,
    /// Obstacle `i` of the world's list.
    Obstacle(usize),
    /// Target `i`.
    Target(usize),
}

/// One collision: what was hit by which part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Collision {
    /// What was hit.
    pub contact: Contact,
    /// Which part of the vehicle.
    pub part: VehiclePart,
}

/// A target's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetState {
    /// Pose in the inertial frame.
    pub pose: Pose2,
    /// Carried by the vehicle (then it moves with it and does not drift).
    pub carried: bool,
    /// Released in the shore zone.
    pub delivered: bool,
}

/// The running world.
#[derive(Debug, Clone)]
pub struct World {
    params: WorldParams,
    targets: Vec<TargetState>,
}

impl World {
    /// The world at its initial state.
    pub fn new(params: WorldParams) -> Self {
        let targets = params
            .targets
            .iter()
            .map(|t| TargetState {
                pose: Pose2::new(t.position_m[0], t.position_m[1], t.yaw_rad),
                carried: false,
                delivered: false,
            })
            .collect();
        Self { params, targets }
    }

    /// The parameters.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }

    /// The targets' states, in the order of the parameters.
    pub fn targets(&self) -> &[TargetState] {
        &self.targets
    }

    /// Mutable access to target `i`'s state (for pickup and release), if it exists.
    pub fn target_mut(&mut self, i: usize) -> Option<&mut TargetState> {
        self.targets.get_mut(i)
    }

    /// Moves free targets by `dt_s` with the current and their leeway in the wind.
    pub fn drift_targets(&mut self, dt_s: f64, current: &Vector2<f64>, wind: &Vector2<f64>) {
        for (state, p) in self.targets.iter_mut().zip(&self.params.targets) {
            if state.carried {
                continue;
            }
            let v = current + wind * p.leeway_fraction;
            state.pose.x_m += v.x * dt_s;
            state.pose.y_m += v.y * dt_s;
        }
    }

    /// True when `p` is inside the shore zone.
    pub fn in_shore(&self, p: &Vector2<f64>) -> bool {
        self.params
            .shore
            .as_ref()
            .is_some_and(|z| Obb::of_zone(z).contains(p))
    }

    /// Every collision of the vehicle at `pose` with `footprint`.
    pub fn collisions(&self, pose: &Pose2, footprint: &VehicleFootprint) -> Vec<Collision> {
        let t = pose.position();
        let body = footprint.body.transformed(t, pose.yaw_rad);
        let hulls = footprint.hulls.map(|h| h.transformed(t, pose.yaw_rad));
        let parts: Vec<(VehiclePart, Obb, f64)> =
            std::iter::once((VehiclePart::Body, body, footprint.body_top_m))
                .chain(
                    hulls
                        .iter()
                        .enumerate()
                        .map(|(j, h)| (VehiclePart::Hull(j), *h, footprint.hull_top_m)),
                )
                .collect();
        let mut out = Vec::new();
        if let Boundary::Pool { size_x_m, size_y_m } = self.params.boundary {
            for (part, obb, _) in &parts {
                let outside = obb
                    .corners()
                    .iter()
                    .any(|c| c.x < 0.0 || c.y < 0.0 || c.x > size_x_m || c.y > size_y_m);
                if outside {
                    out.push(Collision {
                        contact: Contact::PoolWall,
                        part: *part,
                    });
                }
            }
        }
        for (i, obstacle) in self.params.obstacles.iter().enumerate() {
            let contact = Contact::Obstacle(i);
            let boxes = obstacle.plan_boxes();
            for (part, obb, top) in &parts {
                // A crossbar is hit by what reaches above it; a low obstacle by the hulls, and
                // by the body when its underside is lower than the obstacle; passage walls by
                // anything.
                let reaches = match obstacle {
                    Obstacle::NarrowPassage { .. } => true,
                    Obstacle::Crossbar { height_m, .. } => *top > *height_m,
                    Obstacle::Low { height_m, .. } => match part {
                        VehiclePart::Body => footprint.body_underside_m < *height_m,
                        VehiclePart::Hull(_) => true,
                    },
                };
                if reaches && boxes.iter().any(|b| b.overlaps(obb)) {
                    out.push(Collision {
                        contact,
                        part: *part,
                    });
                }
            }
        }
        for (i, (state, p)) in self.targets.iter().zip(&self.params.targets).enumerate() {
            if state.carried {
                continue;
            }
            for (j, h) in hulls.iter().enumerate() {
                if h.overlaps_disc(&state.pose.position(), p.diameter_m / 2.0) {
                    out.push(Collision {
                        contact: Contact::Target(i),
                        part: VehiclePart::Hull(j),
                    });
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    /// A footprint like the fully-actuated QuadBoat's: body 0.5 m square, hulls 0.4 m x
    /// 0.12 m along the diagonals at `hull_radius` from the centre.
    fn footprint(hull_radius: f64, top: f64, underside: f64) -> VehicleFootprint {
        let dirs = [-FRAC_PI_4, FRAC_PI_4, 3.0 * FRAC_PI_4, -3.0 * FRAC_PI_4];
        let zeta = [FRAC_PI_4, -FRAC_PI_4, FRAC_PI_4, -FRAC_PI_4];
        VehicleFootprint {
            body: Obb::new(Vector2::zeros(), 0.5, 0.5, 0.0),
            hulls: std::array::from_fn(|j| {
                let p = Vector2::new(dirs[j].cos(), dirs[j].sin()) * hull_radius;
                Obb::new(p, 0.4, 0.12, zeta[j])
            }),
            body_top_m: top,
            body_underside_m: underside,
            hull_top_m: 0.12,
        }
    }

    fn world_with(obstacle: Obstacle) -> World {
        World::new(WorldParams {
            boundary: Boundary::OpenWater,
            obstacles: vec![obstacle],
            ..WorldParams::default()
        })
    }

    fn half_width(f: &VehicleFootprint) -> f64 {
        f.hulls
            .iter()
            .flat_map(|h| h.corners())
            .map(|c| c.y.abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn passage_stops_a_vehicle_wider_than_its_gap() {
        let passage = Obstacle::NarrowPassage {
            centre_m: [0.0, 0.0],
            yaw_rad: 0.0,
            width_m: 1.1,
            length_m: 1.0,
            wall_thickness_m: 0.05,
        };
        let w = world_with(passage);
        let wide = footprint(0.637, 0.45, 0.16);
        let narrow = footprint(0.4, 0.45, 0.16);
        assert!(2.0 * half_width(&wide) > 1.1 && 2.0 * half_width(&narrow) < 1.1);
        let at = Pose2::new(0.0, 0.0, 0.0);
        let hits = w.collisions(&at, &wide);
        assert!(!hits.is_empty() && hits.iter().all(|c| c.contact == Contact::Obstacle(0)));
        assert!(w.collisions(&at, &narrow).is_empty());
        // Turned 90 degrees, the vehicle (square X layout) is as wide: still a hit.
        assert!(!w
            .collisions(&Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2), &wide)
            .is_empty());
    }

    #[test]
    fn crossbar_is_hit_only_by_what_stands_taller() {
        let bar = Obstacle::Crossbar {
            centre_m: [1.0, 0.0],
            yaw_rad: 0.0,
            span_m: 3.0,
            height_m: 0.40,
            thickness_m: 0.05,
        };
        let w = world_with(bar);
        let under = Pose2::new(1.0, 0.0, 0.0);
        // The paper: body top 0.45 m hits a 0.4 m bar; lowered to 0.37 m it passes.
        let hits = w.collisions(&under, &footprint(0.637, 0.45, 0.16));
        assert_eq!(
            hits,
            vec![Collision {
                contact: Contact::Obstacle(0),
                part: VehiclePart::Body
            }]
        );
        assert!(w
            .collisions(&under, &footprint(0.637, 0.37, 0.10))
            .is_empty());
        // Far from the bar nothing is hit, however tall.
        assert!(w
            .collisions(&Pose2::new(-1.0, 0.0, 0.0), &footprint(0.637, 0.9, 0.5))
            .is_empty());
    }

    #[test]
    fn low_obstacle_is_cleared_by_straddling_it_high_enough() {
        let block = Obstacle::Low {
            centre_m: [0.0, 0.0],
            yaw_rad: 0.0,
            size_m: [0.3, 0.3],
            height_m: 0.2,
        };
        let w = world_with(block);
        let over = Pose2::new(0.0, 0.0, 0.0);
        // Underside 0.16 m (the paper's failing posture) hits, 0.25 m clears.
        let low = w.collisions(&over, &footprint(0.637, 0.45, 0.16));
        assert_eq!(low.len(), 1);
        assert_eq!(low[0].part, VehiclePart::Body);
        assert!(w
            .collisions(&over, &footprint(0.637, 0.53, 0.25))
            .is_empty());
        // Driving a hull into it is a hit whatever the body height.
        let hull_on_it = Pose2::new(-0.45, 0.45, 0.0);
        let hits = w.collisions(&hull_on_it, &footprint(0.637, 0.53, 0.25));
        assert!(hits.iter().any(|c| matches!(c.part, VehiclePart::Hull(_))));
    }

    #[test]
    fn pool_walls_and_targets_are_detected_and_targets_drift() {
        let mut w = World::new(WorldParams {
            boundary: Boundary::default(),
            shore: Some(Zone {
                centre_m: [5.5, 3.0],
                size_m: [1.0, 6.0],
                yaw_rad: 0.0,
            }),
            obstacles: vec![],
            targets: vec![TargetParams {
                name: "buoy".into(),
                position_m: [3.0, 3.0],
                yaw_rad: 0.0,
                mass_kg: 2.0,
                diameter_m: 0.3,
                tags: vec![],
                leeway_fraction: 0.05,
            }],
        });
        let f = footprint(0.637, 0.45, 0.16);
        assert!(w.collisions(&Pose2::new(1.5, 1.5, 0.0), &f).is_empty());
        let near_wall = w.collisions(&Pose2::new(0.5, 3.0, 0.0), &f);
        assert!(near_wall.iter().any(|c| c.contact == Contact::PoolWall));
        // Centred on the target the body is over it (pickup), no hull touches it.
        assert!(w.collisions(&Pose2::new(3.0, 3.0, 0.0), &f).is_empty());
        // Offset so that hull 1 (front right, at 45 deg below the x axis) sits on it.
        let hull1 = Pose2::new(3.0 - 0.45, 3.0 + 0.45, 0.0);
        let hits = w.collisions(&hull1, &f);
        assert!(hits.contains(&Collision {
            contact: Contact::Target(0),
            part: VehiclePart::Hull(0)
        }));
        w.drift_targets(10.0, &Vector2::new(0.01, 0.0), &Vector2::new(0.0, 2.0));
        let p = w.targets()[0].pose.position();
        assert!((p - Vector2::new(3.1, 4.0)).norm() < 1e-12);
        assert!(w.in_shore(&Vector2::new(5.5, 0.5)) && !w.in_shore(&Vector2::new(4.9, 3.0)));
    }

    #[test]
    fn validation_names_the_obstacle() {
        let p = WorldParams {
            obstacles: vec![Obstacle::Crossbar {
                centre_m: [0.0, 0.0],
                yaw_rad: 0.0,
                span_m: 2.0,
                height_m: -1.0,
                thickness_m: 0.05,
            }],
            ..WorldParams::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "obstacles[0].height_m");
    }
}
