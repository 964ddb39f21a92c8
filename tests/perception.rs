//! Integration tests of the perception module on real images with ground truth
//! (`apriltag/` of the test data, found and checked by `support::testdata`) and on synthetic
//! frames.

use nalgebra::Point2;
use quadboat::perception::apriltag::{
    DetectorBuilder, DetectorSettings, RegionOfInterest, TagDetection, TagFamily,
};
use std::path::PathBuf;

/// The AprilTag test data file `rel` (under `apriltag/`), from the verified copy.
pub(crate) fn testdata(rel: &str) -> PathBuf {
    crate::support::testdata(&format!("apriltag/{rel}"))
}

pub(crate) fn gray(rel: &str) -> image::GrayImage {
    image::open(testdata(rel))
        .unwrap_or_else(|e| panic!("{rel}: {e}"))
        .to_luma8()
}

/// Settings of the apriltag-photos reference run (see the testdata README).
fn reference_settings() -> DetectorSettings {
    DetectorSettings {
        quad_decimate: 1.0,
        refine_edges: false,
        quad_sigma: 0.0,
        decode_sharpening: 0.25,
        border_margin_px: 0.0,
        ..Default::default()
    }
}

/// Parses `id, (x0 y0), (x1 y1), (x2 y2), (x3 y3)` lines.
fn photo_reference(rel: &str) -> Vec<(u32, [Point2<f64>; 4])> {
    let text = std::fs::read_to_string(testdata(rel)).unwrap();
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let cleaned: String = line
                .chars()
                .map(|c| if "(),".contains(c) { ' ' } else { c })
                .collect();
            let v: Vec<f64> = cleaned
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            assert_eq!(v.len(), 9, "{line}");
            let corners = [0, 1, 2, 3].map(|i| Point2::new(v[1 + 2 * i], v[2 + 2 * i]));
            (v[0] as u32, corners)
        })
        .collect()
}

fn max_corner_error(a: &[Point2<f64>; 4], b: &[Point2<f64>; 4]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p.x - q.x).abs().max((p.y - q.y).abs()))
        .fold(0.0, f64::max)
}

/// The detection of `id` closest (in corners) to `corners`, and its per-coordinate error.
fn best_match(detections: &[TagDetection], id: u32, corners: &[Point2<f64>; 4]) -> Option<f64> {
    detections
        .iter()
        .filter(|d| d.id == id)
        .map(|d| max_corner_error(&d.corners_px, corners))
        .min_by(f64::total_cmp)
}

const PHOTOS: [&str; 3] = [
    "33369213973_9d9bb4cc96_c",
    "34085369442_304b6bafd9_c",
    "34139872896_defdb2f8d9_c",
];

#[test]
fn apriltag_photos_every_reference_corner_within_a_tenth_of_a_pixel() {
    let mut detector = DetectorBuilder::new()
        .family(TagFamily::Tag36h11, 2)
        .settings(reference_settings())
        .build()
        .unwrap();
    let mut worst = 0.0f64;
    for name in PHOTOS {
        let image = gray(&format!("apriltag-photos/{name}.png"));
        let reference = photo_reference(&format!("apriltag-photos/{name}.txt"));
        let detections = detector.detect(&image);
        assert_eq!(detections.len(), reference.len(), "{name}: tag count");
        for (id, corners) in &reference {
            let err = best_match(&detections, *id, corners)
                .unwrap_or_else(|| panic!("{name}: tag {id} at {corners:?} not found"));
            assert!(err <= 0.1, "{name}: tag {id} off by {err} px");
            worst = worst.max(err);
        }
    }
    eprintln!("apriltag-photos: worst corner error {worst:.2e} px");
}

#[test]
fn border_margin_drops_tags_near_the_edge() {
    // The second photo has a tag 7.2 px from the left edge (its reference corners).
    let name = PHOTOS[1];
    let image = gray(&format!("apriltag-photos/{name}.png"));
    let reference = photo_reference(&format!("apriltag-photos/{name}.txt"));
    let margin = 10.0;
    let (w, h) = image.dimensions();
    let inside = reference
        .iter()
        .filter(|(_, c)| {
            c.iter().all(|p| {
                p.x >= margin
                    && p.y >= margin
                    && p.x <= w as f64 - margin
                    && p.y <= h as f64 - margin
            })
        })
        .count();
    assert!(
        inside < reference.len(),
        "the photo must have a tag near the edge"
    );
    let mut detector = DetectorBuilder::new()
        .family(TagFamily::Tag36h11, 2)
        .settings(DetectorSettings {
            border_margin_px: margin,
            ..reference_settings()
        })
        .build()
        .unwrap();
    assert_eq!(detector.detect(&image).len(), inside);
}

#[test]
fn decision_margin_threshold_drops_weak_detections() {
    let name = PHOTOS[0];
    let image = gray(&format!("apriltag-photos/{name}.png"));
    let mut detector = DetectorBuilder::new()
        .family(TagFamily::Tag36h11, 2)
        .settings(reference_settings())
        .build()
        .unwrap();
    let all = detector.detect(&image);
    let mut margins: Vec<f32> = all.iter().map(|d| d.decision_margin).collect();
    margins.sort_by(f32::total_cmp);
    let threshold = margins[margins.len() / 2];
    let expected = margins.iter().filter(|&&m| m >= threshold).count();
    detector
        .set_settings(DetectorSettings {
            min_decision_margin: threshold,
            ..reference_settings()
        })
        .unwrap();
    let kept = detector.detect(&image);
    assert_eq!(kept.len(), expected);
    assert!(kept.iter().all(|d| d.decision_margin >= threshold));
}

/// Parses a visp `36h11_id:_N` file whose entries have `lines` lines of numbers each.
pub(crate) fn visp_entries(rel: &str, lines: usize) -> Vec<(u32, Vec<Vec<f64>>)> {
    let text = std::fs::read_to_string(testdata(rel)).unwrap();
    let mut it = text.lines().filter(|l| !l.trim().is_empty());
    let mut out = Vec::new();
    while let Some(header) = it.next() {
        let id: u32 = header
            .trim()
            .trim_start_matches("36h11_id:_")
            .parse()
            .unwrap();
        let rows = (0..lines)
            .map(|_| {
                it.next()
                    .unwrap()
                    .split_whitespace()
                    .map(|t| t.parse().unwrap())
                    .collect()
            })
            .collect();
        out.push((id, rows));
    }
    out
}

#[test]
fn visp_realsense_all_twelve_tags_within_half_a_pixel() {
    let image = gray("visp-realsense/AprilTag.png");
    let truth = visp_entries("visp-realsense/ground_truth_detection.txt", 4);
    assert_eq!(truth.len(), 12);
    let mut detector = DetectorBuilder::new()
        .family(TagFamily::Tag36h11, 2)
        .settings(DetectorSettings {
            quad_decimate: 1.0,
            refine_edges: true,
            ..Default::default()
        })
        .build()
        .unwrap();
    let detections = detector.detect(&image);
    let mut ids: Vec<u32> = detections.iter().map(|d| d.id).collect();
    ids.sort_unstable();
    assert_eq!(ids, (8..=19).collect::<Vec<_>>());
    let mut worst = 0.0f64;
    for (id, rows) in &truth {
        // The file holds ROW COL, that is y then x.
        let corners = [0, 1, 2, 3].map(|i| Point2::new(rows[i][1], rows[i][0]));
        let err = best_match(&detections, *id, &corners).unwrap();
        assert!(err <= 0.5, "tag {id} off by {err} px");
        worst = worst.max(err);
    }
    eprintln!("visp-realsense: worst corner error {worst:.3} px");
}

#[test]
fn roi_detection_equals_full_frame_detection() {
    let image = gray("visp-realsense/AprilTag.png");
    let mut detector = DetectorBuilder::new()
        .family(TagFamily::Tag36h11, 2)
        .settings(DetectorSettings {
            quad_decimate: 1.0,
            ..Default::default()
        })
        .build()
        .unwrap();
    let full = detector.detect(&image);
    let (w, h) = image.dimensions();
    for tag in &full {
        let half = tag
            .corners_px
            .iter()
            .map(|p| (p - tag.center_px).norm())
            .fold(0.0, f64::max)
            + 12.0;
        let roi = RegionOfInterest::around(tag.center_px, half, w, h).unwrap();
        let found = detector.detect_roi(&image, &roi);
        let same = found
            .iter()
            .find(|d| d.id == tag.id)
            .unwrap_or_else(|| panic!("tag {} lost in its window {roi:?}", tag.id));
        // Same pixels, same tiles, same detector: only the window offset differs, and it is
        // mapped back. The C quad keeps its corners as f32, so coordinates relative to another
        // origin round differently: allow two f32 ulps at 640 px (2 * 6.1e-5).
        let err = max_corner_error(&same.corners_px, &tag.corners_px);
        assert!(err < 1.3e-4, "tag {}: ROI corners off by {err}", tag.id);
        let c = same.homography * nalgebra::Vector3::new(0.0, 0.0, 1.0);
        assert!((c.x / c.z - tag.center_px.x).abs() < 1.3e-4);
        assert!((c.y / c.z - tag.center_px.y).abs() < 1.3e-4);
    }
}

#[test]
fn blurring_settings_leave_the_callers_image_untouched() {
    let image = gray("visp-realsense/AprilTag.png");
    let before = image.clone();
    let mut detector = DetectorBuilder::new()
        .family(TagFamily::Tag36h11, 2)
        .settings(DetectorSettings {
            quad_decimate: 1.0,
            quad_sigma: 0.8,
            ..Default::default()
        })
        .build()
        .unwrap();
    assert_eq!(detector.detect(&image).len(), 12);
    assert_eq!(image, before);
}

mod camera {
    use nalgebra::{Point2, Vector3};
    use opencv::core::{Mat, Point2d, Point3d, Vector};
    use quadboat::perception::camera::{CameraModel, Distortion};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn opencv_project(cam: &CameraModel, points: &[Vector3<f64>]) -> Vec<Point2<f64>> {
        let object: Vector<Point3d> = points.iter().map(|p| Point3d::new(p.x, p.y, p.z)).collect();
        let zero = Mat::from_slice_2d(&[[0.0f64], [0.0], [0.0]]).unwrap();
        let k = Mat::from_slice_2d(&[
            [cam.fx, 0.0, cam.cx],
            [0.0, cam.fy, cam.cy],
            [0.0, 0.0, 1.0],
        ])
        .unwrap();
        let d = Mat::from_exact_iter(cam.distortion.as_array().into_iter()).unwrap();
        let mut out: Vector<Point2d> = Vector::new();
        opencv::calib3d::project_points_def(&object, &zero, &zero, &k, &d, &mut out).unwrap();
        out.iter().map(|p| Point2::new(p.x, p.y)).collect()
    }

    #[test]
    fn our_projection_equals_opencv_project_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let lenses = [
            Distortion::default(),
            Distortion {
                k1: -0.28,
                k2: 0.07,
                p1: 0.001,
                p2: -0.0005,
                k3: 0.0,
            },
            Distortion {
                k1: 0.12,
                k2: -0.25,
                p1: -0.002,
                p2: 0.003,
                k3: 0.08,
            },
        ];
        for distortion in lenses {
            let cam = CameraModel {
                distortion,
                ..CameraModel::pinhole(1280, 720, 910.0, 905.0, 641.3, 358.9)
            };
            let points: Vec<Vector3<f64>> = (0..200)
                .map(|_| {
                    let z = rng.gen_range(0.3..5.0);
                    Vector3::new(
                        rng.gen_range(-0.7..0.7) * z,
                        rng.gen_range(-0.4..0.4) * z,
                        z,
                    )
                })
                .collect();
            let theirs = opencv_project(&cam, &points);
            for (p, q) in points.iter().zip(&theirs) {
                let ours = cam.project(p).unwrap();
                assert!((ours - q).norm() < 1e-9, "{distortion:?}: {ours} vs {q}");
            }
            // And OpenCV's undistortion takes the projections back to the rays.
            let back = cam.undistort_normalized(&theirs).unwrap();
            for (p, b) in points.iter().zip(&back) {
                let n = Point2::new(p.x / p.z, p.y / p.z);
                assert!((n - b).norm() < 1e-8, "{distortion:?}: {n} vs {b}");
            }
        }
        assert!(CameraModel::pinhole(640, 480, 500.0, 500.0, 320.0, 240.0)
            .project(&Vector3::new(0.0, 0.0, -1.0))
            .is_none());
    }
}

mod pose {
    use super::{gray, testdata, visp_entries};
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
    use quadboat::perception::apriltag::{DetectorBuilder, DetectorSettings, TagFamily};
    use quadboat::perception::camera::CameraModel;
    use quadboat::perception::pose::{
        estimate_tag_pose, estimate_tag_pose_refined, estimate_tag_pose_with_apriltag, TagPose,
    };

    /// ViSP's tag frame is AprilTag's rotated by pi about x: R_visp = R_apriltag * diag(1,-1,-1).
    fn visp_theta_u(rotation: &UnitQuaternion<f64>) -> Vector3<f64> {
        let flip = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
        let r = rotation.to_rotation_matrix().into_inner() * flip;
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)).scaled_axis()
    }

    fn visp_camera() -> CameraModel {
        CameraModel::pinhole(640, 480, 615.1674805, 615.1675415, 312.1889954, 243.4373779)
    }

    fn visp_components(pose: &TagPose) -> [f64; 6] {
        let t = pose.T_cam_tag.translation.vector;
        let tu = visp_theta_u(&pose.T_cam_tag.rotation);
        [t.x, t.y, t.z, tu.x, tu.y, tu.z]
    }

    #[test]
    fn visp_realsense_poses_from_reference_corners_within_five_thousandths() {
        // The pose stage alone: the file's own corners (ROW COL), our conventions and IPPE.
        let image = gray("visp-realsense/AprilTag.png");
        let corners = visp_entries("visp-realsense/ground_truth_detection.txt", 4);
        let truth = visp_entries("visp-realsense/ground_truth_pose.txt", 1);
        let camera = visp_camera();
        let mut detector = DetectorBuilder::new()
            .family(TagFamily::Tag36h11, 2)
            .settings(DetectorSettings {
                quad_decimate: 1.0,
                ..Default::default()
            })
            .build()
            .unwrap();
        let detections = detector.detect(&image);
        let mut worst = 0.0f64;
        for (id, expected) in &truth {
            let mut det = detections.iter().find(|d| d.id == *id).unwrap().clone();
            let rows = &corners.iter().find(|(i, _)| i == id).unwrap().1;
            for (k, p) in det.corners_px.iter_mut().enumerate() {
                *p = nalgebra::Point2::new(rows[k][1], rows[k][0]);
            }
            for (name, pose) in [
                (
                    "ippe",
                    estimate_tag_pose(&det, &camera, 0.053).unwrap().best,
                ),
                (
                    "apriltag",
                    estimate_tag_pose_with_apriltag(&det, &camera, 0.053).unwrap()[0].clone(),
                ),
            ] {
                for (k, (a, b)) in visp_components(&pose).iter().zip(&expected[0]).enumerate() {
                    assert!(
                        (a - b).abs() <= 0.005,
                        "{name} tag {id} component {k}: {a} vs {b}"
                    );
                    worst = worst.max((a - b).abs());
                }
            }
        }
        eprintln!("visp poses from reference corners: worst component error {worst:.4}");
    }

    #[test]
    fn visp_realsense_detected_poses_within_five_thousandths() {
        // End to end: our detection (AprilTag 3.4.5) then the pose. The reference was
        // recorded with an older AprilTag build whose corners differ from 3.4.5's by up to
        // 0.15 px. On tag 18 (largest corner difference, largest reprojection error) that
        // moves the z component of theta-u by 0.0064 for every estimator, while the pose
        // from the file's own corners is within 0.0024 (test above). Tag 18's three rotation
        // components are therefore held to 0.01; every other component of every tag to 0.005.
        let image = gray("visp-realsense/AprilTag.png");
        let truth = visp_entries("visp-realsense/ground_truth_pose.txt", 1);
        let camera = visp_camera();
        let mut detector = DetectorBuilder::new()
            .family(TagFamily::Tag36h11, 2)
            .settings(DetectorSettings {
                quad_decimate: 1.0,
                ..Default::default()
            })
            .build()
            .unwrap();
        let detections = detector.detect(&image);
        let mut worst = 0.0f64;
        for (id, expected) in &truth {
            let det = detections.iter().find(|d| d.id == *id).unwrap();
            for (name, pose) in [
                ("ippe", estimate_tag_pose(det, &camera, 0.053).unwrap().best),
                (
                    "ippe+lm",
                    estimate_tag_pose_refined(det, &camera, 0.053).unwrap().best,
                ),
                (
                    "apriltag",
                    estimate_tag_pose_with_apriltag(det, &camera, 0.053).unwrap()[0].clone(),
                ),
            ] {
                for (k, (a, b)) in visp_components(&pose).iter().zip(&expected[0]).enumerate() {
                    let tol = if *id == 18 && k >= 3 { 0.01 } else { 0.005 };
                    assert!(
                        (a - b).abs() <= tol,
                        "{name} tag {id} component {k}: {a} vs {b}"
                    );
                    if !(*id == 18 && k >= 3) {
                        worst = worst.max((a - b).abs());
                    }
                }
            }
        }
        eprintln!("visp detected poses: worst component error (tag 18 rotation aside) {worst:.4}");
    }

    #[test]
    fn duckietown_yaw_within_five_degrees_of_the_file_name() {
        // Intrinsics from test_info.yaml, rotation_test (row-major K, no distortion).
        let camera = CameraModel::pinhole(
            1056,
            792,
            329.8729619143081,
            332.94611303946357,
            528.0,
            396.0,
        );
        let mut detector = DetectorBuilder::new()
            .family(TagFamily::Tag36h11, 2)
            .settings(DetectorSettings {
                quad_decimate: 1.0,
                ..Default::default()
            })
            .build()
            .unwrap();
        let mut worst = 0.0f64;
        let mut checked = 0;
        for deg in (-70..=70).step_by(10) {
            let rel = format!("duckietown-rotation/test_image_rotation_{deg}.png");
            assert!(testdata(&rel).exists(), "{rel}");
            let image = gray(&rel);
            let detections = detector.detect(&image);
            let det = detections
                .iter()
                .find(|d| d.id == 76)
                .unwrap_or_else(|| panic!("{rel}: tag 76 not found"));
            let pose = estimate_tag_pose_refined(det, &camera, 0.065).unwrap().best;
            // The rig turns the upright tag about its own vertical axis (the tag's y axis,
            // down the printed tag): the yaw is the angle from the line of sight to the tag's
            // normal about that axis, which does not depend on how the camera is tilted. The
            // README: its sign is opposite in the AprilTag camera frame, so the file's angle
            // is minus ours.
            let r = pose.T_cam_tag.rotation.to_rotation_matrix();
            let vertical = r.matrix().column(1).into_owned();
            let normal = r.matrix().column(2).into_owned();
            let sight = pose.T_cam_tag.translation.vector.normalize();
            let sight = (sight - vertical * sight.dot(&vertical)).normalize();
            let yaw_deg = sight
                .cross(&normal)
                .dot(&vertical)
                .atan2(sight.dot(&normal))
                .to_degrees();
            let err = (-yaw_deg - f64::from(deg)).abs();
            assert!(err <= 5.0, "{rel}: yaw {yaw_deg:.2} deg");
            worst = worst.max(err);
            checked += 1;
        }
        assert_eq!(checked, 15);
        eprintln!("duckietown: worst yaw error {worst:.2} deg");
    }
}

mod render {
    use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
    use quadboat::perception::apriltag::{DetectorBuilder, DetectorSettings, TagFamily};
    use quadboat::perception::camera::{CameraModel, Distortion};
    use quadboat::perception::pose::estimate_tag_pose_refined;
    use quadboat::perception::render::{RenderSettings, Renderer, TagInstance};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn pinhole() -> CameraModel {
        CameraModel::pinhole(1280, 720, 900.0, 900.0, 641.2, 358.7)
    }

    fn distorted() -> CameraModel {
        CameraModel {
            distortion: Distortion {
                k1: -0.12,
                k2: 0.03,
                p1: 0.0005,
                p2: -0.0003,
                k3: 0.0,
            },
            ..pinhole()
        }
    }

    /// A tag at `range_m` along a ray near the optical axis, tilted by `tilt_rad` about a
    /// random in-plane axis and turned by a random angle about its normal.
    fn pose(rng: &mut ChaCha8Rng, range_m: f64, tilt_rad: f64) -> Isometry3<f64> {
        let dir =
            Vector3::new(rng.gen_range(-0.25..0.25), rng.gen_range(-0.15..0.15), 1.0).normalize();
        let spin = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rng.gen_range(-3.1..3.1));
        let a: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let axis = Unit::new_normalize(Vector3::new(a.cos(), a.sin(), 0.0));
        let tilt = UnitQuaternion::from_axis_angle(&axis, tilt_rad);
        Isometry3::from_parts(Translation3::from(dir * range_m), tilt * spin)
    }

    /// Renders 64 tags (4 families, 0.5-3 m, tilts 0-60 deg), detects them and returns the
    /// worst corner error (px) and worst position error (fraction of range), asserting the
    /// position bound and, when given, the corner bound.
    fn round_trip(cam: CameraModel, max_corner_px: Option<f64>) -> (f64, f64) {
        let mut renderer = Renderer::new(cam.clone(), RenderSettings::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        let families = [
            TagFamily::Tag36h11,
            TagFamily::Tag25h9,
            TagFamily::Tag16h5,
            TagFamily::TagStandard41h12,
        ];
        let size_m = 0.16;
        let (mut worst_px, mut worst_rel, mut count) = (0.0f64, 0.0f64, 0);
        for family in families {
            let mut detector = DetectorBuilder::new()
                .family(family, 1)
                .settings(DetectorSettings {
                    quad_decimate: 1.0,
                    ..Default::default()
                })
                .build()
                .unwrap();
            for range in [0.5, 1.0, 2.0, 3.0] {
                for tilt_deg in [0.0, 30.0, 45.0, 60.0] {
                    let id = rng.gen_range(0..20);
                    let tag = TagInstance {
                        family,
                        id,
                        size_m,
                        T_cam_tag: pose(&mut rng, range, f64::to_radians(tilt_deg)),
                        occluder: None,
                    };
                    let frame = renderer.render(std::slice::from_ref(&tag)).unwrap();
                    let truth = &frame.truth[0];
                    assert!(truth.in_view);
                    let detections = detector.detect(&frame.image);
                    let det = detections.iter().find(|d| d.id == id).unwrap_or_else(|| {
                        panic!("{family} id {id} at {range} m, tilt {tilt_deg}: not found")
                    });
                    let err = det
                        .corners_px
                        .iter()
                        .zip(&truth.corners_px)
                        .map(|(a, b)| (a - b).norm())
                        .fold(0.0, f64::max);
                    if let Some(max) = max_corner_px {
                        assert!(
                            err <= max,
                            "{family} {range} m tilt {tilt_deg}: corners off by {err:.3} px"
                        );
                    }
                    let pose = estimate_tag_pose_refined(det, &cam, size_m).unwrap().best;
                    let dt = (pose.T_cam_tag.translation.vector
                        - truth.T_cam_tag.translation.vector)
                        .norm();
                    let rel = dt / range;
                    assert!(
                        rel <= 0.01,
                        "{family} {range} m tilt {tilt_deg}: position off by {:.2} %",
                        100.0 * rel
                    );
                    worst_px = worst_px.max(err);
                    worst_rel = worst_rel.max(rel);
                    count += 1;
                }
            }
        }
        assert_eq!(count, 64);
        (worst_px, worst_rel)
    }

    #[test]
    fn rendered_tags_are_detected_at_their_true_corners_and_pose() {
        let (px, rel) = round_trip(pinhole(), Some(0.3));
        eprintln!(
            "render round trip, pinhole: worst corner {px:.3} px, worst position {:.3} % of range",
            100.0 * rel
        );
    }

    #[test]
    fn rendered_tags_through_a_distorting_lens_give_the_true_pose() {
        // AprilTag fits straight lines to edges that the lens bends, so on a distorted image
        // its corners are biased (up to about a pixel for a 300 px tag at k1 = -0.12): the
        // corners are not held to 0.3 px here, but undistorting them before PnP still gives
        // the position within 1 % of the range.
        let (px, rel) = round_trip(distorted(), None);
        eprintln!("render round trip, distorted: worst corner {px:.3} px, worst position {:.3} % of range", 100.0 * rel);
    }
}

mod cli {
    use super::testdata;
    use std::process::{Command, Output};

    fn quadboat(args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_quadboat"))
            .args(args)
            .output()
            .expect("the quadboat binary runs")
    }

    fn json(out: &Output) -> serde_json::Value {
        serde_json::from_slice(&out.stdout)
            .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
    }

    /// A PNG whose header says 0 x 0 pixels (CRC computed here, so only the size is wrong).
    fn zero_size_png() -> Vec<u8> {
        fn crc32(bytes: &[u8]) -> u32 {
            let mut crc = 0xFFFF_FFFFu32;
            for &b in bytes {
                crc ^= u32::from(b);
                for _ in 0..8 {
                    crc = if crc & 1 != 0 {
                        (crc >> 1) ^ 0xEDB8_8320
                    } else {
                        crc >> 1
                    };
                }
            }
            !crc
        }
        let mut png = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
        let mut chunk = |kind: &[u8; 4], data: &[u8]| {
            png.extend_from_slice(&(data.len() as u32).to_be_bytes());
            let mut body = kind.to_vec();
            body.extend_from_slice(data);
            png.extend_from_slice(&body);
            png.extend_from_slice(&crc32(&body).to_be_bytes());
        };
        // width 0, height 0, 8-bit grey, no interlace.
        chunk(b"IHDR", &[0, 0, 0, 0, 0, 0, 0, 0, 8, 0, 0, 0, 0]);
        chunk(b"IEND", &[]);
        png
    }

    #[test]
    fn bad_images_are_reported_and_the_others_still_run() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.path().join(name);
            std::fs::write(&p, bytes).unwrap();
            p.display().to_string()
        };
        let png = std::fs::read(testdata("visp-realsense/AprilTag.png")).unwrap();
        let jpg = std::fs::read(testdata("apriltag-photos/33369213973_9d9bb4cc96_c.jpg")).unwrap();
        let bad = [
            write("empty.png", &[]),
            write("corrupt.png", &[&png[..16], &[0xAB; 300][..]].concat()),
            write("truncated.png", &png[..png.len() * 2 / 5]),
            write(
                "corrupt.jpg",
                &[&[0xFF, 0xD8, 0xFF, 0xE0][..], &[0x5A; 500][..]].concat(),
            ),
            write("truncated.jpg", &jpg[..200]),
            write("zero.png", &zero_size_png()),
            dir.path().join("missing.png").display().to_string(),
        ];
        let good = testdata("visp-realsense/AprilTag.png")
            .display()
            .to_string();
        let mut args: Vec<&str> = vec!["detect", "--json", "--decimate", "1"];
        args.extend(bad.iter().map(String::as_str));
        args.push(&good);
        let out = quadboat(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v = json(&out);
        let entries = v.as_array().unwrap();
        assert_eq!(entries.len(), bad.len() + 1);
        for (entry, name) in entries.iter().zip(&bad) {
            assert_eq!(entry["image"], name.as_str());
            let err = entry["error"]
                .as_str()
                .unwrap_or_else(|| panic!("{name}: no error"));
            assert!(err.contains(name.as_str()), "{err}");
            assert_eq!(entry["detections"].as_array().unwrap().len(), 0);
        }
        let last = entries.last().unwrap();
        assert!(last.get("error").is_none());
        let mut ids: Vec<u64> = last["detections"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d["id"].as_u64().unwrap())
            .collect();
        ids.sort_unstable();
        assert_eq!(ids, (8..=19).collect::<Vec<u64>>());
        // Every field of the schema, once.
        let d = &last["detections"][0];
        for key in [
            "id",
            "family",
            "hamming",
            "decision_margin",
            "center",
            "corners",
            "pose",
        ] {
            assert!(d.get(key).is_some(), "missing {key}");
        }
        assert_eq!(d["family"], "tag36h11");
        assert_eq!(d["corners"].as_array().unwrap().len(), 4);
        assert!(d["pose"].is_null());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("zero.png"), "{stderr}");
    }

    #[test]
    fn wrong_family_names_the_known_ones() {
        let good = testdata("visp-realsense/AprilTag.png")
            .display()
            .to_string();
        let out = quadboat(&["detect", "--family", "tag36h12", &good]);
        assert_eq!(out.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("tag36h12") && stderr.contains("tagStandard41h12"),
            "{stderr}"
        );
        // --camera without --tag-size is refused by the argument parser.
        let out = quadboat(&["detect", "--camera", "cam.yaml", &good]);
        assert_ne!(out.status.code(), Some(0));
    }

    #[test]
    fn poses_with_a_camera_file_match_the_visp_reference() {
        let dir = tempfile::tempdir().unwrap();
        let cam = dir.path().join("realsense.yaml");
        std::fs::write(
            &cam,
            "image_width: 640\nimage_height: 480\ncamera_name: realsense\n\
             camera_matrix:\n  rows: 3\n  cols: 3\n  data: [615.1674805, 0, 312.1889954, 0, 615.1675415, 243.4373779, 0, 0, 1]\n\
             distortion_model: plumb_bob\n\
             distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n",
        )
        .unwrap();
        let good = testdata("visp-realsense/AprilTag.png")
            .display()
            .to_string();
        let out = quadboat(&[
            "detect",
            "--json",
            "--decimate",
            "1",
            "--camera",
            cam.to_str().unwrap(),
            "--tag-size",
            "0.053",
            &good,
        ]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v = json(&out);
        let dets = v[0]["detections"].as_array().unwrap();
        let tag8 = dets.iter().find(|d| d["id"] == 8).unwrap();
        let t: Vec<f64> = tag8["pose"]["t"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let q: Vec<f64> = tag8["pose"]["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        // ground_truth_pose.txt, tag 8.
        let truth = [-0.02337223475, -0.1727708343, 0.5605219405];
        for (a, b) in t.iter().zip(truth) {
            assert!((a - b).abs() < 0.005, "{t:?}");
        }
        assert!((q.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9);
        // The table form names each image and its tags.
        let out = quadboat(&["detect", "--decimate", "1", &good]);
        let table = String::from_utf8_lossy(&out.stdout);
        assert!(
            table.contains("12 tag(s)") && table.contains("tag36h11"),
            "{table}"
        );
    }
}
