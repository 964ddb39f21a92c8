//! Planar collision geometry: oriented boxes and discs, with exact overlap tests
//! (separating axes for box pairs, closest point for box-disc).

use crate::arena::Zone;
use nalgebra::Vector2;

/// An oriented rectangle in the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obb {
    /// Centre, m.
    pub centre: Vector2<f64>,
    /// Half the side lengths along the box's own x and y axes, m.
    pub half_extents_m: Vector2<f64>,
    /// Orientation of the box's x axis, radians CCW.
    pub yaw_rad: f64,
}

impl Obb {
    /// A box from centre, full side lengths and orientation.
    pub fn new(centre: Vector2<f64>, length_m: f64, width_m: f64, yaw_rad: f64) -> Self {
        Self {
            centre,
            half_extents_m: Vector2::new(length_m / 2.0, width_m / 2.0),
            yaw_rad,
        }
    }

    /// The zone as a box.
    pub fn of_zone(zone: &Zone) -> Self {
        Self::new(
            Vector2::from(zone.centre_m),
            zone.size_m[0],
            zone.size_m[1],
            zone.yaw_rad,
        )
    }

    fn axes(&self) -> [Vector2<f64>; 2] {
        let (s, c) = self.yaw_rad.sin_cos();
        [Vector2::new(c, s), Vector2::new(-s, c)]
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [Vector2<f64>; 4] {
        let [ax, ay] = self.axes();
        let (hx, hy) = (self.half_extents_m.x, self.half_extents_m.y);
        [
            self.centre + ax * hx + ay * hy,
            self.centre - ax * hx + ay * hy,
            self.centre - ax * hx - ay * hy,
            self.centre + ax * hx - ay * hy,
        ]
    }

    /// The box moved by a planar pose: `p_world = R(yaw) p + t` for a box given in a body
    /// frame.
    pub fn transformed(&self, translation: Vector2<f64>, yaw_rad: f64) -> Self {
        let (s, c) = yaw_rad.sin_cos();
        let p = self.centre;
        Self {
            centre: translation + Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y),
            half_extents_m: self.half_extents_m,
            yaw_rad: self.yaw_rad + yaw_rad,
        }
    }

    /// True when `p` lies inside or on the box.
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        let d = p - self.centre;
        let [ax, ay] = self.axes();
        d.dot(&ax).abs() <= self.half_extents_m.x && d.dot(&ay).abs() <= self.half_extents_m.y
    }

    fn projection_radius(&self, axis: &Vector2<f64>) -> f64 {
        let [ax, ay] = self.axes();
        self.half_extents_m.x * ax.dot(axis).abs() + self.half_extents_m.y * ay.dot(axis).abs()
    }

    /// True when the two boxes overlap (touching counts).
    pub fn overlaps(&self, other: &Obb) -> bool {
        let d = other.centre - self.centre;
        self.axes().iter().chain(other.axes().iter()).all(|axis| {
            d.dot(axis).abs() <= self.projection_radius(axis) + other.projection_radius(axis)
        })
    }

    /// True when the box overlaps the disc of `radius_m` at `centre`.
    pub fn overlaps_disc(&self, centre: &Vector2<f64>, radius_m: f64) -> bool {
        let d = centre - self.centre;
        let [ax, ay] = self.axes();
        let local = Vector2::new(d.dot(&ax), d.dot(&ay));
        let closest = Vector2::new(
            local.x.clamp(-self.half_extents_m.x, self.half_extents_m.x),
            local.y.clamp(-self.half_extents_m.y, self.half_extents_m.y),
        );
        (local - closest).norm() <= radius_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_box(rng: &mut ChaCha8Rng) -> Obb {
        Obb::new(
            Vector2::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)),
            rng.gen_range(0.1..1.5),
            rng.gen_range(0.05..0.8),
            rng.gen_range(-3.2..3.2),
        )
    }

    /// Brute force: sample points on a fine grid of one box and test containment in the
    /// other (plus corners both ways). Misses only slivers thinner than the grid.
    fn overlap_by_sampling(a: &Obb, b: &Obb) -> bool {
        let n = 60;
        let [ax, ay] = a.axes();
        for i in 0..=n {
            for j in 0..=n {
                let u = (i as f64 / n as f64 * 2.0 - 1.0) * a.half_extents_m.x;
                let v = (j as f64 / n as f64 * 2.0 - 1.0) * a.half_extents_m.y;
                if b.contains(&(a.centre + ax * u + ay * v)) {
                    return true;
                }
            }
        }
        b.corners().iter().any(|c| a.contains(c))
    }

    #[test]
    fn separating_axes_agree_with_sampling() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut disagreements = 0;
        let mut overlaps = 0;
        for _ in 0..2000 {
            let (a, b) = (random_box(&mut rng), random_box(&mut rng));
            let sat = a.overlaps(&b);
            overlaps += sat as usize;
            if sat != overlap_by_sampling(&a, &b) {
                // Only grazing contacts may differ: shrink b slightly and SAT must say no
                // overlap, or grow it and sampling must find one.
                let mut grown = b;
                grown.half_extents_m *= 1.02;
                let mut shrunk = b;
                shrunk.half_extents_m *= 0.98;
                assert!(
                    overlap_by_sampling(&a, &grown) && !a.overlaps(&shrunk),
                    "{a:?} {b:?}"
                );
                disagreements += 1;
            }
        }
        assert!(
            overlaps > 300 && overlaps < 1700,
            "a balanced sample: {overlaps}"
        );
        assert!(disagreements < 20, "{disagreements} grazing cases");
    }

    #[test]
    fn disc_overlap_matches_distance_to_the_box() {
        let b = Obb::new(
            Vector2::new(1.0, 0.0),
            2.0,
            1.0,
            std::f64::consts::FRAC_PI_2,
        );
        // The box spans x in [0.5, 1.5], y in [-1, 1] once turned.
        assert!(b.overlaps_disc(&Vector2::new(1.8, 0.0), 0.31));
        assert!(!b.overlaps_disc(&Vector2::new(1.8, 0.0), 0.29));
        assert!(b.overlaps_disc(&Vector2::new(1.0, 1.4), 0.41));
        assert!(!b.overlaps_disc(&Vector2::new(1.0, 1.4), 0.39));
        let corner_dist = (0.3f64 * 0.3 + 0.3 * 0.3).sqrt();
        assert!(!b.overlaps_disc(&Vector2::new(1.8, 1.3), corner_dist - 1e-6));
        assert!(b.overlaps_disc(&Vector2::new(1.8, 1.3), corner_dist + 1e-6));
    }

    #[test]
    fn transform_moves_corners_rigidly() {
        let b = Obb::new(Vector2::new(0.5, 0.0), 0.4, 0.2, 0.0);
        let t = b.transformed(Vector2::new(2.0, 1.0), std::f64::consts::FRAC_PI_2);
        assert!((t.centre - Vector2::new(2.0, 1.5)).norm() < 1e-12);
        for (c0, c1) in b.corners().iter().zip(t.corners()) {
            let rotated = Vector2::new(-c0.y, c0.x) + Vector2::new(2.0, 1.0);
            assert!((rotated - c1).norm() < 1e-12);
        }
    }
}
