//! Tag pose in the camera frame from a detection: OpenCV's `solvePnPGeneric` with
//! `SOLVEPNP_IPPE_SQUARE` (both candidates of the planar ambiguity with their reprojection
//! errors), AprilTag's own estimator for comparison, and the choice between the two
//! candidates.
//!
//! Frames: the camera frame `c` is OpenCV's (x right, y down, z along the optical axis); the
//! tag frame `d` is AprilTag's (origin at the tag centre, x right and y down the printed tag,
//! z into the tag, so a tag facing the camera squarely has `R_cam_tag = I`). The tag corners
//! `p0..p3` are at `(-s/2, s/2, 0), (s/2, s/2, 0), (s/2, -s/2, 0), (-s/2, -s/2, 0)`: the
//! corner order of both AprilTag and IPPE_SQUARE (see [`super::apriltag`]).
//!
//! ## The planar ambiguity
//! A small or distant square seen nearly head-on has two poses that project almost alike,
//! mirrored about the line of sight. [`choose_pose`] takes the lower-error candidate when its
//! error is clearly lower (`min_error_ratio`); otherwise the one closer to the previous pose
//! when there is one; otherwise the one whose normal is closer to vertical in the body frame
//! (a floating tag lies flat on the water), given the camera's mount `T_body_cam`.

use super::apriltag::{estimate_tag_pose_apriltag, AprilTagError, TagDetection};
use super::camera::{CameraError, CameraModel};
use crate::config::{check_positive, check_range, RangeError, Validate};
use nalgebra::{
    Isometry3, Matrix3, Point2, Rotation3, SMatrix, Translation3, UnitQuaternion, Vector3,
};
use opencv::core::{Mat, Point2d, Point3d, Vector};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

/// Errors of tag pose estimation.
#[derive(Debug, thiserror::Error)]
pub enum PoseError {
    /// The tag size is not a positive finite number.
    #[error("tag size {0} m: expected a finite number > 0")]
    BadTagSize(f64),
    /// The camera model failed (OpenCV conversion or undistortion).
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// The AprilTag estimator failed.
    #[error(transparent)]
    AprilTag(#[from] AprilTagError),
    /// The solver returned no pose (degenerate corners).
    #[error("no pose for tag {id}: {reason}")]
    NoSolution {
        /// The tag id.
        id: u32,
        /// Why.
        reason: String,
    },
}

/// One pose hypothesis of a tag.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct TagPose {
    /// `T_cam_tag`: `p_cam = T_cam_tag * p_tag`.
    pub T_cam_tag: Isometry3<f64>,
    /// RMS reprojection error of the corners, pixels.
    pub reprojection_error_px: f64,
}

impl TagPose {
    /// The tag's normal (its z axis, pointing into the tag) in the camera frame.
    pub fn normal_cam(&self) -> Vector3<f64> {
        self.T_cam_tag.rotation * Vector3::z()
    }
}

/// The IPPE candidates of one detection, lowest reprojection error first.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseCandidates {
    /// The lower-error pose.
    pub best: TagPose,
    /// The mirrored pose, when the solver returns two.
    pub alternative: Option<TagPose>,
}

/// The tag's corners in its own frame, in AprilTag (= IPPE_SQUARE) order.
pub fn tag_corners_tag(tag_size_m: f64) -> [Vector3<f64>; 4] {
    let h = tag_size_m / 2.0;
    [
        Vector3::new(-h, h, 0.0),
        Vector3::new(h, h, 0.0),
        Vector3::new(h, -h, 0.0),
        Vector3::new(-h, -h, 0.0),
    ]
}

fn check_tag_size(tag_size_m: f64) -> Result<(), PoseError> {
    if tag_size_m.is_finite() && tag_size_m > 0.0 {
        Ok(())
    } else {
        Err(PoseError::BadTagSize(tag_size_m))
    }
}

/// Both IPPE_SQUARE poses of a detection (OpenCV `solvePnPGeneric`), with distortion.
///
/// `tag_size_m` is the edge of the square whose corners the detector reports (the outer edge
/// of the black border for tag36h11).
///
/// # Errors
/// [`PoseError::BadTagSize`], [`PoseError::Camera`] if OpenCV fails,
/// [`PoseError::NoSolution`] if it returns no pose.
pub fn estimate_tag_pose(
    detection: &TagDetection,
    camera: &CameraModel,
    tag_size_m: f64,
) -> Result<PoseCandidates, PoseError> {
    check_tag_size(tag_size_m)?;
    let object: Vector<Point3d> = tag_corners_tag(tag_size_m)
        .iter()
        .map(|p| Point3d::new(p.x, p.y, p.z))
        .collect();
    // OpenCV wants its own pixel convention: centres at integers (module apriltag docs).
    let image: Vector<Point2d> = detection
        .corners_opencv_px()
        .iter()
        .map(|p| Point2d::new(p.x, p.y))
        .collect();
    let mut rvecs: Vector<Mat> = Vector::new();
    let mut tvecs: Vector<Mat> = Vector::new();
    let mut errors = Mat::default();
    let no_guess = Mat::default();
    let count = opencv::calib3d::solve_pnp_generic(
        &object,
        &image,
        &camera.k_mat()?,
        &camera.dist_mat()?,
        &mut rvecs,
        &mut tvecs,
        false,
        opencv::calib3d::SolvePnPMethod::SOLVEPNP_IPPE_SQUARE,
        &no_guess,
        &no_guess,
        &mut errors,
    )
    .map_err(CameraError::opencv("solvePnPGeneric"))?;
    let mut poses = Vec::new();
    for i in 0..usize::try_from(count).unwrap_or(0).min(rvecs.len()) {
        let r = mat_vec3(&rvecs.get(i).map_err(CameraError::opencv("rvecs"))?)?;
        let t = mat_vec3(&tvecs.get(i).map_err(CameraError::opencv("tvecs"))?)?;
        // OpenCV reports the RMS over the 8 coordinates; ours is the RMS over the 4 corner
        // distances ([`reprojection_rms_px`]), sqrt(2) times larger.
        let err = errors
            .at::<f64>(i as i32)
            .copied()
            .or_else(|_| errors.at::<f32>(i as i32).map(|&e| f64::from(e)))
            .unwrap_or(f64::NAN)
            * std::f64::consts::SQRT_2;
        let rotation = UnitQuaternion::from_scaled_axis(r);
        poses.push(TagPose {
            T_cam_tag: Isometry3::from_parts(Translation3::from(t), rotation),
            reprojection_error_px: err,
        });
    }
    poses.sort_by(|a, b| a.reprojection_error_px.total_cmp(&b.reprojection_error_px));
    let mut it = poses.into_iter();
    let best = it.next().ok_or_else(|| PoseError::NoSolution {
        id: detection.id,
        reason: "solvePnPGeneric returned no pose".into(),
    })?;
    Ok(PoseCandidates {
        best,
        alternative: it.next(),
    })
}

/// Refines a pose by Levenberg-Marquardt on the corner reprojection error (OpenCV
/// `solvePnPRefineLM`), starting from `pose`. IPPE's poses are exact for a noiseless
/// homography but not least-squares optimal in the corners; near a frontal view, where the
/// two candidates are close, the refinement moves each to its local minimum of the error.
///
/// # Errors
/// [`PoseError::BadTagSize`] or [`PoseError::Camera`] if OpenCV fails.
pub fn refine_pose_lm(
    detection: &TagDetection,
    camera: &CameraModel,
    tag_size_m: f64,
    pose: &TagPose,
) -> Result<TagPose, PoseError> {
    check_tag_size(tag_size_m)?;
    let object: Vector<Point3d> = tag_corners_tag(tag_size_m)
        .iter()
        .map(|p| Point3d::new(p.x, p.y, p.z))
        .collect();
    let image: Vector<Point2d> = detection
        .corners_opencv_px()
        .iter()
        .map(|p| Point2d::new(p.x, p.y))
        .collect();
    let r = pose.T_cam_tag.rotation.scaled_axis();
    let t = pose.T_cam_tag.translation.vector;
    let to_mat = |v: Vector3<f64>| {
        Mat::from_slice_2d(&[[v.x], [v.y], [v.z]])
            .map_err(CameraError::opencv("Mat::from_slice_2d"))
    };
    let mut rvec = to_mat(r)?;
    let mut tvec = to_mat(t)?;
    opencv::calib3d::solve_pnp_refine_lm_def(
        &object,
        &image,
        &camera.k_mat()?,
        &camera.dist_mat()?,
        &mut rvec,
        &mut tvec,
    )
    .map_err(CameraError::opencv("solvePnPRefineLM"))?;
    let rotation = UnitQuaternion::from_scaled_axis(mat_vec3(&rvec)?);
    let t_cam_tag = Isometry3::from_parts(Translation3::from(mat_vec3(&tvec)?), rotation);
    Ok(TagPose {
        T_cam_tag: t_cam_tag,
        reprojection_error_px: reprojection_rms_px(detection, camera, tag_size_m, &t_cam_tag),
    })
}

/// [`estimate_tag_pose`] with both candidates refined by [`refine_pose_lm`] and sorted again.
/// When both converge to the same minimum (near-frontal views, where IPPE's two poses are
/// close), only one is kept, and the ambiguity is gone.
///
/// # Errors
/// As [`estimate_tag_pose`].
pub fn estimate_tag_pose_refined(
    detection: &TagDetection,
    camera: &CameraModel,
    tag_size_m: f64,
) -> Result<PoseCandidates, PoseError> {
    let raw = estimate_tag_pose(detection, camera, tag_size_m)?;
    let mut best = refine_pose_lm(detection, camera, tag_size_m, &raw.best)?;
    let mut alternative = match &raw.alternative {
        Some(alt) => Some(refine_pose_lm(detection, camera, tag_size_m, alt)?),
        None => None,
    };
    if let Some(alt) = &mut alternative {
        if alt.reprojection_error_px < best.reprojection_error_px {
            std::mem::swap(alt, &mut best);
        }
    }
    let same = alternative.as_ref().is_some_and(|alt| {
        alt.T_cam_tag.rotation.angle_to(&best.T_cam_tag.rotation) < 1e-4
            && (alt.T_cam_tag.translation.vector - best.T_cam_tag.translation.vector).norm()
                < 1e-6 * best.T_cam_tag.translation.vector.norm().max(1.0)
    });
    Ok(PoseCandidates {
        best,
        alternative: if same { None } else { alternative },
    })
}

fn mat_vec3(m: &Mat) -> Result<Vector3<f64>, PoseError> {
    let get = |i: i32| {
        m.at::<f64>(i).copied().map_err(|e| CameraError::OpenCv {
            operation: "Mat::at",
            message: e.message,
        })
    };
    Ok(Vector3::new(get(0)?, get(1)?, get(2)?))
}

/// AprilTag's own pose of a detection (`estimate_tag_pose_orthogonal_iteration`), for
/// comparison with IPPE: the candidates, lowest object-space error first, with their
/// reprojection errors computed here.
///
/// AprilTag's estimator knows no lens distortion, so the corners are undistorted first and the
/// homography is refitted to them (four-point DLT); intrinsics go in AprilTag's pixel
/// convention ([`CameraModel::apriltag_intrinsics`]).
///
/// # Errors
/// [`PoseError::BadTagSize`], [`PoseError::Camera`] (undistortion), [`PoseError::AprilTag`]
/// or [`PoseError::NoSolution`] (no pose, or degenerate corners).
pub fn estimate_tag_pose_with_apriltag(
    detection: &TagDetection,
    camera: &CameraModel,
    tag_size_m: f64,
) -> Result<Vec<TagPose>, PoseError> {
    check_tag_size(tag_size_m)?;
    let mut ideal = detection.clone();
    if !camera.distortion.is_zero() {
        let undistorted = camera.undistort_px(&detection.corners_opencv_px())?;
        for (p, u) in ideal.corners_px.iter_mut().zip(&undistorted) {
            *p = Point2::new(u.x + 0.5, u.y + 0.5);
        }
        ideal.homography =
            homography_from_corners(&ideal.corners_px).ok_or_else(|| PoseError::NoSolution {
                id: detection.id,
                reason: "degenerate corners".into(),
            })?;
    }
    let poses = estimate_tag_pose_apriltag(&ideal, tag_size_m, &camera.apriltag_intrinsics(), 50)?;
    if poses.is_empty() {
        return Err(PoseError::NoSolution {
            id: detection.id,
            reason: "AprilTag's estimator returned no pose".into(),
        });
    }
    Ok(poses
        .into_iter()
        .map(|p| {
            let rotation =
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(p.rotation));
            let pose = Isometry3::from_parts(Translation3::from(p.translation_m), rotation);
            TagPose {
                T_cam_tag: pose,
                reprojection_error_px: reprojection_rms_px(detection, camera, tag_size_m, &pose),
            }
        })
        .collect())
}

/// RMS distance in pixels between the detected corners and the corners of the tag at `pose`
/// projected through the camera (with distortion).
#[allow(non_snake_case)]
pub fn reprojection_rms_px(
    detection: &TagDetection,
    camera: &CameraModel,
    tag_size_m: f64,
    T_cam_tag: &Isometry3<f64>,
) -> f64 {
    let observed = detection.corners_opencv_px();
    let sum: f64 = tag_corners_tag(tag_size_m)
        .iter()
        .zip(&observed)
        .map(|(p, o)| {
            camera
                .project(&(T_cam_tag * nalgebra::Point3::from(*p)).coords)
                .map_or(f64::INFINITY, |q| (q - o).norm_squared())
        })
        .sum();
    (sum / 4.0).sqrt()
}

/// The homography from tag coordinates (corners at `(-1, 1), (1, 1), (1, -1), (-1, -1)`) to
/// the four given pixels: the null vector of the 8x9 DLT system.
pub fn homography_from_corners(corners_px: &[Point2<f64>; 4]) -> Option<Matrix3<f64>> {
    let tag = [(-1.0, 1.0), (1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)];
    let mut a = SMatrix::<f64, 9, 9>::zeros();
    for (i, ((x, y), p)) in tag.iter().zip(corners_px).enumerate() {
        let (u, v) = (p.x, p.y);
        let r1 = [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u];
        let r2 = [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v];
        for j in 0..9 {
            a[(2 * i, j)] = r1[j];
            a[(2 * i + 1, j)] = r2[j];
        }
    }
    // Row 8 stays zero: the 9x9 square system has the same null space as the 8x9 one.
    let svd = a.svd(false, true);
    let v_t = svd.v_t?;
    let (imin, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let h = v_t.row(imin);
    let m = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    (m[(2, 2)].abs() > 1e-12).then(|| m / m[(2, 2)])
}

/// How [`choose_pose`] resolves the planar ambiguity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AmbiguitySettings {
    /// The lower-error candidate wins outright when the other's reprojection error is at
    /// least this many times larger.
    pub min_error_ratio: f64,
    /// A previous pose decides only if one candidate is this much closer to it in rotation
    /// than the other, radians.
    pub min_previous_margin_rad: f64,
}

impl Default for AmbiguitySettings {
    fn default() -> Self {
        Self {
            min_error_ratio: 4.0,
            min_previous_margin_rad: 0.05,
        }
    }
}

impl Validate for AmbiguitySettings {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("min_error_ratio", self.min_error_ratio, 1.0, 1e6)?;
        check_positive("min_previous_margin_rad", self.min_previous_margin_rad)
    }
}

/// Which rule picked the pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PoseChoiceReason {
    /// Only one candidate was returned.
    Single,
    /// The other candidate's reprojection error was at least `min_error_ratio` times larger.
    ErrorRatio,
    /// The candidate closer to the previous pose in rotation.
    PreviousPose,
    /// The candidate whose normal is closer to the body's vertical.
    VerticalPrior,
}

/// The chosen pose and why.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseChoice {
    /// The chosen pose.
    pub pose: TagPose,
    /// The rule that chose it.
    pub reason: PoseChoiceReason,
}

/// Resolves the planar ambiguity (module docs): error ratio, then the previous pose
/// `previous_T_cam_tag` if given, then the prior that the tag's normal is vertical in the body
/// frame given the camera mount `T_body_cam`.
#[allow(non_snake_case)]
pub fn choose_pose(
    candidates: &PoseCandidates,
    previous_T_cam_tag: Option<&Isometry3<f64>>,
    T_body_cam: &Isometry3<f64>,
    settings: &AmbiguitySettings,
) -> PoseChoice {
    let best = &candidates.best;
    let Some(alt) = &candidates.alternative else {
        return PoseChoice {
            pose: best.clone(),
            reason: PoseChoiceReason::Single,
        };
    };
    // A perfect fit (error 0) with a non-zero alternative is an infinite ratio.
    if alt.reprojection_error_px >= settings.min_error_ratio * best.reprojection_error_px
        && alt.reprojection_error_px > 0.0
    {
        return PoseChoice {
            pose: best.clone(),
            reason: PoseChoiceReason::ErrorRatio,
        };
    }
    if let Some(prev) = previous_T_cam_tag {
        let d_best = best.T_cam_tag.rotation.angle_to(&prev.rotation);
        let d_alt = alt.T_cam_tag.rotation.angle_to(&prev.rotation);
        if (d_best - d_alt).abs() >= settings.min_previous_margin_rad {
            let pose = if d_best <= d_alt { best } else { alt };
            return PoseChoice {
                pose: pose.clone(),
                reason: PoseChoiceReason::PreviousPose,
            };
        }
    }
    // Vertical prior: the normal (either sense: a tag may be seen from above or below the
    // plane only from its printed side, but stay agnostic) closest to the body's Z axis.
    let tilt = |p: &TagPose| {
        let n_body = T_body_cam.rotation * p.normal_cam();
        n_body.z.abs().clamp(0.0, 1.0).acos()
    };
    let pose = if tilt(best) <= tilt(alt) { best } else { alt };
    PoseChoice {
        pose: pose.clone(),
        reason: PoseChoiceReason::VerticalPrior,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::apriltag::TagFamily;

    /// A detection of a tag at `T_cam_tag` seen by a pinhole camera, built by projection.
    #[allow(non_snake_case)]
    fn synthetic_detection(
        camera: &CameraModel,
        T_cam_tag: &Isometry3<f64>,
        s: f64,
    ) -> TagDetection {
        let corners = tag_corners_tag(s).map(|p| {
            let q = camera
                .project(&(T_cam_tag * nalgebra::Point3::from(p)).coords)
                .unwrap();
            Point2::new(q.x + 0.5, q.y + 0.5)
        });
        let homography = homography_from_corners(&corners).unwrap();
        let c = homography * Vector3::new(0.0, 0.0, 1.0);
        TagDetection {
            family: TagFamily::Tag36h11,
            id: 3,
            hamming: 0,
            decision_margin: 50.0,
            center_px: Point2::new(c.x / c.z, c.y / c.z),
            corners_px: corners,
            homography,
        }
    }

    fn camera() -> CameraModel {
        CameraModel {
            distortion: super::super::camera::Distortion {
                k1: -0.2,
                k2: 0.05,
                p1: 0.001,
                p2: -0.001,
                k3: 0.0,
            },
            ..CameraModel::pinhole(640, 480, 600.0, 600.0, 320.0, 240.0)
        }
    }

    #[test]
    fn homography_maps_the_tag_corners() {
        let corners = [
            Point2::new(100.0, 200.0),
            Point2::new(180.0, 210.0),
            Point2::new(170.0, 120.0),
            Point2::new(95.0, 130.0),
        ];
        let h = homography_from_corners(&corners).unwrap();
        for ((x, y), p) in [(-1.0, 1.0), (1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)]
            .iter()
            .zip(&corners)
        {
            let q = h * Vector3::new(*x, *y, 1.0);
            assert!((q.x / q.z - p.x).abs() < 1e-9 && (q.y / q.z - p.y).abs() < 1e-9);
        }
    }

    #[test]
    fn ippe_and_apriltag_recover_an_exact_pose_through_distortion() {
        let cam = camera();
        let truth = Isometry3::from_parts(
            Translation3::new(0.12, -0.05, 0.9),
            UnitQuaternion::from_euler_angles(0.5, -0.3, 1.1),
        );
        let det = synthetic_detection(&cam, &truth, 0.1);
        let ippe = estimate_tag_pose(&det, &cam, 0.1).unwrap();
        let at = estimate_tag_pose_with_apriltag(&det, &cam, 0.1).unwrap();
        for (name, pose) in [("ippe", &ippe.best), ("apriltag", &at[0])] {
            let dt = (pose.T_cam_tag.translation.vector - truth.translation.vector).norm();
            let dr = pose.T_cam_tag.rotation.angle_to(&truth.rotation);
            assert!(dt < 1e-6 && dr < 1e-6, "{name}: dt {dt} dr {dr}");
            assert!(pose.reprojection_error_px < 1e-6, "{name}");
        }
        // A perturbed detection: OpenCV's error, rescaled, is our per-corner RMS.
        let mut noisy = det.clone();
        noisy.corners_px[0].x += 0.7;
        noisy.corners_px[2].y -= 0.4;
        let c = estimate_tag_pose(&noisy, &cam, 0.1).unwrap();
        for p in std::iter::once(&c.best).chain(c.alternative.iter()) {
            let ours = reprojection_rms_px(&noisy, &cam, 0.1, &p.T_cam_tag);
            assert!(
                (ours - p.reprojection_error_px).abs() < 1e-6 * ours.max(1.0),
                "{ours} vs {}",
                p.reprojection_error_px
            );
        }
        // Refinement never increases the error.
        let r = estimate_tag_pose_refined(&noisy, &cam, 0.1).unwrap();
        assert!(r.best.reprojection_error_px <= c.best.reprojection_error_px + 1e-12);
        assert!(matches!(
            estimate_tag_pose(&det, &cam, -1.0),
            Err(PoseError::BadTagSize(_))
        ));
    }

    #[test]
    #[allow(non_snake_case)]
    fn ambiguity_rules_in_order() {
        let pose = |roll: f64, err: f64| TagPose {
            T_cam_tag: Isometry3::from_parts(
                Translation3::new(0.0, 0.0, 1.0),
                UnitQuaternion::from_euler_angles(roll, 0.0, 0.0),
            ),
            reprojection_error_px: err,
        };
        // Camera looking straight down from the body: x_cam = -Y_body... any mount with
        // z_cam = -Z_body works here: rotate pi about the body X axis.
        let T_body_cam = Isometry3::from_parts(
            Translation3::new(0.42, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
        );
        let s = AmbiguitySettings::default();
        let flat = pose(0.0, 0.5);
        let tilted = pose(0.6, 0.6);
        let clear = PoseCandidates {
            best: tilted.clone(),
            alternative: Some(pose(0.0, 5.0)),
        };
        assert_eq!(
            choose_pose(&clear, None, &T_body_cam, &s).reason,
            PoseChoiceReason::ErrorRatio
        );
        let ambiguous = PoseCandidates {
            best: flat.clone(),
            alternative: Some(tilted.clone()),
        };
        let by_prior = choose_pose(&ambiguous, None, &T_body_cam, &s);
        assert_eq!(by_prior.reason, PoseChoiceReason::VerticalPrior);
        assert_eq!(by_prior.pose, flat);
        let prev = pose(0.55, 0.0).T_cam_tag;
        let by_prev = choose_pose(&ambiguous, Some(&prev), &T_body_cam, &s);
        assert_eq!(by_prev.reason, PoseChoiceReason::PreviousPose);
        assert_eq!(by_prev.pose, tilted);
        let single = PoseCandidates {
            best: flat.clone(),
            alternative: None,
        };
        assert_eq!(
            choose_pose(&single, Some(&prev), &T_body_cam, &s).reason,
            PoseChoiceReason::Single
        );
    }
}
