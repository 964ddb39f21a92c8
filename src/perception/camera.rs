//! The camera model: pinhole intrinsics with OpenCV's five-coefficient distortion
//! (`k1, k2, p1, p2, k3`, ROS's `plumb_bob`), loaded from ROS `camera_info` YAML or OpenCV
//! calibration YAML; our own projection, and undistortion through OpenCV.
//!
//! Pixel coordinates here follow OpenCV: pixel centres at integers, `(0, 0)` the centre of
//! the first pixel. AprilTag puts `(0, 0)` at the first pixel's top-left corner (see
//! [`super::apriltag`]); convert with [`super::apriltag::TagDetection::corners_opencv_px`]
//! before undistorting detected corners, and use [`CameraModel::apriltag_intrinsics`] for
//! AprilTag's own pose estimator.
//!
//! The paper maps pixels to metres by `P_r = (1/s_r) K^-1 P_c` (section "Visual Feedback"):
//! that is [`CameraModel::undistort_normalized`] (`K^-1` after removing distortion) scaled by
//! the depth, which the tag pose ([`super::pose`]) supplies.

use super::apriltag::AprilTagIntrinsics;
use crate::config::{check_positive, check_range, parse_yaml, ConfigError, RangeError, Validate};
use nalgebra::{Matrix3, Point2, Vector3};
use opencv::core::{Mat, Point2d, TermCriteria, TermCriteria_Type, Vector};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Errors of the camera model.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// The calibration file is unreadable, malformed or out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The calibration file parsed but describes no camera this model supports.
    #[error("{file}: {message}")]
    Unsupported {
        /// The file (or `<text>`).
        file: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// An OpenCV call failed.
    #[error("OpenCV {operation}: {message}")]
    OpenCv {
        /// The OpenCV function.
        operation: &'static str,
        /// OpenCV's message.
        message: String,
    },
}

impl CameraError {
    pub(crate) fn opencv(operation: &'static str) -> impl FnOnce(opencv::Error) -> Self {
        move |e| CameraError::OpenCv {
            operation,
            message: e.message,
        }
    }
}

/// OpenCV's radial-tangential distortion, five coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Distortion {
    /// Radial coefficient of r^2.
    pub k1: f64,
    /// Radial coefficient of r^4.
    pub k2: f64,
    /// Tangential coefficient p1.
    pub p1: f64,
    /// Tangential coefficient p2.
    pub p2: f64,
    /// Radial coefficient of r^6.
    pub k3: f64,
}

impl Distortion {
    /// The coefficients in OpenCV's order `[k1, k2, p1, p2, k3]`.
    pub fn as_array(&self) -> [f64; 5] {
        [self.k1, self.k2, self.p1, self.p2, self.k3]
    }

    /// Builds from OpenCV's order; 0, 4 or 5 coefficients (missing ones are zero), or more
    /// when every extra one is zero (the rational model's unused terms).
    pub fn from_coefficients(d: &[f64]) -> Result<Self, String> {
        if d.len() > 5 && d[5..].iter().any(|&v| v != 0.0) {
            return Err(format!(
                "{} distortion coefficients with non-zero terms beyond k3: only k1 k2 p1 p2 k3 \
                 (plumb_bob) is supported",
                d.len()
            ));
        }
        if !matches!(d.len(), 0 | 4 | 5) && d.len() < 8 {
            return Err(format!(
                "{} distortion coefficients: expected 0, 4 or 5 (k1 k2 p1 p2 [k3])",
                d.len()
            ));
        }
        let get = |i: usize| d.get(i).copied().unwrap_or(0.0);
        Ok(Self {
            k1: get(0),
            k2: get(1),
            p1: get(2),
            p2: get(3),
            k3: get(4),
        })
    }

    /// Applies the distortion to normalised image coordinates `(x/z, y/z)`.
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xy2 = 2.0 * x * y;
        (
            x * radial + self.p1 * xy2 + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + self.p2 * xy2,
        )
    }

    /// True when every coefficient is zero.
    pub fn is_zero(&self) -> bool {
        self.as_array().iter().all(|&v| v == 0.0)
    }
}

/// A pinhole camera with distortion, in OpenCV's pixel convention.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraModel {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (OpenCV convention).
    pub cx: f64,
    /// Principal point y, pixels (OpenCV convention).
    pub cy: f64,
    /// Lens distortion.
    #[serde(default)]
    pub distortion: Distortion,
}

/// The largest image side of any camera, px.
pub const MAX_CAMERA_SIDE_PX: u32 = 4096;

/// The largest focal length, px (a 4096 px sensor behind a 0.2 degree field of view).
pub const MAX_FOCAL_PX: f64 = 1e6;

/// The largest distortion coefficient magnitude.
pub const MAX_DISTORTION: f64 = 1e3;

impl Validate for CameraModel {
    fn validate(&self) -> Result<(), RangeError> {
        let side = f64::from(MAX_CAMERA_SIDE_PX);
        check_range("width", f64::from(self.width), 1.0, side)?;
        check_range("height", f64::from(self.height), 1.0, side)?;
        check_range("fx", self.fx, f64::MIN_POSITIVE, MAX_FOCAL_PX)?;
        check_range("fy", self.fy, f64::MIN_POSITIVE, MAX_FOCAL_PX)?;
        // The principal point lies in the image.
        check_range("cx", self.cx, 0.0, f64::from(self.width))?;
        check_range("cy", self.cy, 0.0, f64::from(self.height))?;
        for (name, v) in ["k1", "k2", "p1", "p2", "k3"]
            .into_iter()
            .zip(self.distortion.as_array())
        {
            check_range(name, v, -MAX_DISTORTION, MAX_DISTORTION)
                .map_err(|e| e.within("distortion"))?;
        }
        Ok(())
    }
}

/// A `rows x cols` matrix as ROS and OpenCV write it.
#[derive(Debug, Clone, Deserialize)]
struct YamlMatrix {
    rows: usize,
    cols: usize,
    /// OpenCV's element type (`d`, `f`); absent in ROS files.
    #[serde(default)]
    dt: Option<String>,
    data: Vec<f64>,
}

impl YamlMatrix {
    fn check(&self, field: &str, rows: usize, cols: usize) -> Result<(), RangeError> {
        if self.rows * self.cols != self.data.len() {
            return Err(RangeError::new(
                format!("{field}.data"),
                format!("{} values", self.data.len()),
                format!("rows * cols = {} values", self.rows * self.cols),
            ));
        }
        if rows != 0 && (self.rows != rows || self.cols != cols) {
            return Err(RangeError::new(
                format!("{field}.rows"),
                format!("{}x{}", self.rows, self.cols),
                format!("a {rows}x{cols} matrix"),
            ));
        }
        if let Some(dt) = &self.dt {
            if dt != "d" && dt != "f" {
                return Err(RangeError::new(
                    format!("{field}.dt"),
                    dt,
                    "`d` or `f` (floating point)",
                ));
            }
        }
        Ok(())
    }

    fn check_camera_matrix(&self, field: &str) -> Result<(), RangeError> {
        self.check(field, 3, 3)?;
        let k = &self.data;
        check_positive(&format!("{field}.data[0]"), k[0])?;
        check_positive(&format!("{field}.data[4]"), k[4])?;
        let zero_ok = k[1] == 0.0 && k[3] == 0.0 && k[6] == 0.0 && k[7] == 0.0 && k[8] == 1.0;
        if !zero_ok {
            return Err(RangeError::new(
                format!("{field}.data"),
                format!("{k:?}"),
                "[fx, 0, cx, 0, fy, cy, 0, 0, 1] (no skew)",
            ));
        }
        Ok(())
    }
}

/// ROS `sensor_msgs/CameraInfo` calibration YAML (camera_calibration_parsers).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RosCameraInfo {
    image_width: u32,
    image_height: u32,
    #[serde(default)]
    #[allow(dead_code)] // Read to accept the field; the model has no name.
    camera_name: Option<String>,
    camera_matrix: YamlMatrix,
    #[serde(default)]
    distortion_model: Option<String>,
    distortion_coefficients: YamlMatrix,
    #[serde(default)]
    rectification_matrix: Option<YamlMatrix>,
    #[serde(default)]
    projection_matrix: Option<YamlMatrix>,
}

impl Validate for RosCameraInfo {
    fn validate(&self) -> Result<(), RangeError> {
        check_positive("image_width", f64::from(self.image_width))?;
        check_positive("image_height", f64::from(self.image_height))?;
        self.camera_matrix.check_camera_matrix("camera_matrix")?;
        self.distortion_coefficients
            .check("distortion_coefficients", 0, 0)?;
        if let Some(model) = &self.distortion_model {
            if model != "plumb_bob" && model != "rational_polynomial" {
                return Err(RangeError::new(
                    "distortion_model",
                    model,
                    "`plumb_bob` (or `rational_polynomial` with only k1 k2 p1 p2 k3 set)",
                ));
            }
        }
        if let Some(r) = &self.rectification_matrix {
            r.check("rectification_matrix", 3, 3)?;
        }
        if let Some(p) = &self.projection_matrix {
            p.check("projection_matrix", 3, 4)?;
        }
        Ok(())
    }
}

/// OpenCV calibration YAML as written by `cv::FileStorage` (the calibration sample's output).
/// Fields of the calibration run other than the camera are accepted and ignored; any other
/// field is an error.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // The run's bookkeeping fields are parsed only to be accepted.
struct OpenCvCalibration {
    image_width: u32,
    image_height: u32,
    camera_matrix: YamlMatrix,
    distortion_coefficients: YamlMatrix,
    #[serde(default)]
    calibration_time: Option<serde_yaml::Value>,
    #[serde(default)]
    nr_of_frames: Option<serde_yaml::Value>,
    #[serde(default)]
    board_width: Option<serde_yaml::Value>,
    #[serde(default)]
    board_height: Option<serde_yaml::Value>,
    #[serde(default)]
    square_size: Option<serde_yaml::Value>,
    #[serde(default)]
    aspect_ratio: Option<serde_yaml::Value>,
    #[serde(default)]
    flags: Option<serde_yaml::Value>,
    #[serde(default)]
    fisheye_model: Option<serde_yaml::Value>,
    #[serde(default)]
    avg_reprojection_error: Option<serde_yaml::Value>,
    #[serde(default)]
    per_view_reprojection_errors: Option<serde_yaml::Value>,
    #[serde(default)]
    extrinsic_parameters: Option<serde_yaml::Value>,
    #[serde(default)]
    image_points: Option<serde_yaml::Value>,
    #[serde(default)]
    grid_points: Option<serde_yaml::Value>,
}

impl Validate for OpenCvCalibration {
    fn validate(&self) -> Result<(), RangeError> {
        check_positive("image_width", f64::from(self.image_width))?;
        check_positive("image_height", f64::from(self.image_height))?;
        self.camera_matrix.check_camera_matrix("camera_matrix")?;
        self.distortion_coefficients
            .check("distortion_coefficients", 0, 0)?;
        if let Some(v) = &self.fisheye_model {
            if v.as_i64().unwrap_or(0) != 0 {
                return Err(RangeError::new(
                    "fisheye_model",
                    format!("{v:?}"),
                    "0 (the fisheye model is not supported)",
                ));
            }
        }
        Ok(())
    }
}

/// Makes OpenCV's `FileStorage` YAML readable by a YAML 1.2 parser without moving any line or
/// column: the `%YAML:1.0` directive (invalid in YAML 1.2) becomes a comment and the
/// `!!opencv-matrix` tags become spaces.
fn opencv_yaml_to_plain(text: &str) -> String {
    text.lines()
        .map(|line| {
            if line.trim_start().starts_with("%YAML") {
                // Same byte length: '%' and '#' are both one byte.
                line.replacen('%', "#", 1)
            } else {
                line.replace("!!opencv-matrix", "               ")
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn is_opencv_yaml(text: &str) -> bool {
    text.trim_start().starts_with("%YAML") || text.contains("!!opencv-matrix")
}

impl CameraModel {
    /// A camera without distortion.
    pub fn pinhole(width: u32, height: u32, fx: f64, fy: f64, cx: f64, cy: f64) -> Self {
        Self {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
            distortion: Distortion::default(),
        }
    }

    /// Loads a ROS `camera_info` or OpenCV calibration YAML file (told apart by OpenCV's
    /// `%YAML:1.0` header or `!!opencv-matrix` tags).
    ///
    /// # Errors
    /// [`CameraError::Config`] naming the file, line and column, or
    /// [`CameraError::Unsupported`] for a distortion model other than OpenCV's five
    /// coefficients.
    pub fn load(path: &Path) -> Result<Self, CameraError> {
        let text = crate::config::read_text(path)?;
        Self::parse(&text, path)
    }

    /// Parses calibration YAML text; `origin` names it in errors.
    ///
    /// # Errors
    /// As [`CameraModel::load`].
    pub fn parse(text: &str, origin: &Path) -> Result<Self, CameraError> {
        let (width, height, k, d) = if is_opencv_yaml(text) {
            let cal: OpenCvCalibration = parse_yaml(&opencv_yaml_to_plain(text), origin)?;
            (
                cal.image_width,
                cal.image_height,
                cal.camera_matrix.data,
                cal.distortion_coefficients.data,
            )
        } else {
            let info: RosCameraInfo = parse_yaml(text, origin)?;
            (
                info.image_width,
                info.image_height,
                info.camera_matrix.data,
                info.distortion_coefficients.data,
            )
        };
        let distortion =
            Distortion::from_coefficients(&d).map_err(|message| CameraError::Unsupported {
                file: origin.display().to_string(),
                message,
            })?;
        let model = Self {
            width,
            height,
            fx: k[0],
            fy: k[4],
            cx: k[2],
            cy: k[5],
            distortion,
        };
        model.validate().map_err(|e| ConfigError::Range {
            file: origin.to_path_buf(),
            line: None,
            column: None,
            error: Box::new(e),
        })?;
        Ok(model)
    }

    /// The intrinsic matrix `K`.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// The intrinsics in AprilTag's pixel convention (principal point + 0.5).
    pub fn apriltag_intrinsics(&self) -> AprilTagIntrinsics {
        AprilTagIntrinsics {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx + 0.5,
            cy: self.cy + 0.5,
        }
    }

    /// Projects a point of the camera frame (x right, y down, z forward) to pixels, with
    /// distortion; `None` behind or on the camera plane.
    pub fn project(&self, p_cam: &Vector3<f64>) -> Option<Point2<f64>> {
        if p_cam.z.is_nan() || p_cam.z <= 0.0 {
            return None;
        }
        let (xd, yd) = self
            .distortion
            .distort(p_cam.x / p_cam.z, p_cam.y / p_cam.z);
        Some(Point2::new(self.fx * xd + self.cx, self.fy * yd + self.cy))
    }

    /// Projects normalised undistorted coordinates (`x/z`, `y/z`) to pixels.
    pub fn pixel_from_normalized(&self, n: &Point2<f64>) -> Point2<f64> {
        let (xd, yd) = self.distortion.distort(n.x, n.y);
        Point2::new(self.fx * xd + self.cx, self.fy * yd + self.cy)
    }

    pub(crate) fn k_mat(&self) -> Result<Mat, CameraError> {
        Mat::from_slice_2d(&[
            [self.fx, 0.0, self.cx],
            [0.0, self.fy, self.cy],
            [0.0, 0.0, 1.0],
        ])
        .map_err(CameraError::opencv("Mat::from_slice_2d"))
    }

    pub(crate) fn dist_mat(&self) -> Result<Mat, CameraError> {
        Mat::from_exact_iter(self.distortion.as_array().into_iter())
            .map_err(CameraError::opencv("Mat::from_exact_iter"))
    }

    /// Removes the distortion from pixels (OpenCV convention) with OpenCV's
    /// `undistortPoints` and returns normalised coordinates `K^-1 p` of the ideal pinhole
    /// camera. The iteration runs to convergence (up to 100 steps) rather than OpenCV's
    /// default 5, which leaves visible error at the image corners of wide lenses.
    ///
    /// # Errors
    /// [`CameraError::OpenCv`] if OpenCV fails.
    pub fn undistort_normalized(
        &self,
        pixels: &[Point2<f64>],
    ) -> Result<Vec<Point2<f64>>, CameraError> {
        if pixels.is_empty() {
            return Ok(Vec::new());
        }
        if self.distortion.is_zero() {
            // Exact, and OpenCV would only divide by the focal lengths.
            return Ok(pixels
                .iter()
                .map(|p| Point2::new((p.x - self.cx) / self.fx, (p.y - self.cy) / self.fy))
                .collect());
        }
        let src: Vector<Point2d> = pixels.iter().map(|p| Point2d::new(p.x, p.y)).collect();
        let mut dst: Vector<Point2d> = Vector::new();
        let criteria = TermCriteria::new(
            TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32,
            100,
            1e-14,
        )
        .map_err(CameraError::opencv("TermCriteria"))?;
        opencv::calib3d::undistort_points_iter(
            &src,
            &mut dst,
            &self.k_mat()?,
            &self.dist_mat()?,
            &opencv::core::no_array(),
            &opencv::core::no_array(),
            criteria,
        )
        .map_err(CameraError::opencv("undistortPoints"))?;
        Ok(dst.iter().map(|p| Point2::new(p.x, p.y)).collect())
    }

    /// Removes the distortion from pixels: the pixels the same camera without distortion
    /// would see (OpenCV convention).
    ///
    /// # Errors
    /// [`CameraError::OpenCv`] if OpenCV fails.
    pub fn undistort_px(&self, pixels: &[Point2<f64>]) -> Result<Vec<Point2<f64>>, CameraError> {
        Ok(self
            .undistort_normalized(pixels)?
            .into_iter()
            .map(|n| Point2::new(self.fx * n.x + self.cx, self.fy * n.y + self.cy))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROS: &str = "image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [615.1, 0, 312.2, 0, 615.2, 243.4, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.28, 0.07, 0.001, -0.0005, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [615.1, 0, 312.2, 0, 0, 615.2, 243.4, 0, 0, 0, 1, 0]
";

    const OPENCV: &str = "%YAML:1.0
---
calibration_time: \"Mon Jan  1 00:00:00 2024\"
nr_of_frames: 20
image_width: 1280
image_height: 720
board_width: 9
board_height: 6
square_size: 2.5e-02
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 9.1e+02, 0., 6.4e+02, 0., 9.2e+02, 3.6e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ 1.e-01, -2.e-01, 1.e-03, 2.e-03, 5.e-02 ]
avg_reprojection_error: 0.31
";

    #[test]
    fn loads_ros_camera_info() {
        let cam = CameraModel::parse(ROS, Path::new("ros.yaml")).unwrap();
        assert_eq!((cam.width, cam.height), (640, 480));
        assert_eq!(
            (cam.fx, cam.fy, cam.cx, cam.cy),
            (615.1, 615.2, 312.2, 243.4)
        );
        assert_eq!(
            cam.distortion.as_array(),
            [-0.28, 0.07, 0.001, -0.0005, 0.0]
        );
    }

    #[test]
    fn loads_opencv_calibration_with_its_header_and_tags() {
        let cam = CameraModel::parse(OPENCV, Path::new("cv.yml")).unwrap();
        assert_eq!((cam.width, cam.height), (1280, 720));
        assert_eq!(
            (cam.fx, cam.fy, cam.cx, cam.cy),
            (910.0, 920.0, 640.0, 360.0)
        );
        assert_eq!(cam.distortion.as_array(), [0.1, -0.2, 0.001, 0.002, 0.05]);
    }

    #[test]
    fn bad_files_name_the_place() {
        let unknown = ROS.replace("camera_name:", "camera_nme:");
        let err = CameraModel::parse(&unknown, Path::new("ros.yaml")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("ros.yaml:3:"), "{msg}");
        assert!(msg.contains("camera_nme"), "{msg}");

        let skew = OPENCV.replace("9.1e+02, 0., 6.4e+02", "9.1e+02, 3., 6.4e+02");
        let msg = CameraModel::parse(&skew, Path::new("cv.yml"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("camera_matrix.data") && msg.contains("no skew"),
            "{msg}"
        );

        let short = ROS.replace(
            "data: [615.1, 0, 312.2, 0, 615.2, 243.4, 0, 0, 1]",
            "data: [615.1, 0]",
        );
        let msg = CameraModel::parse(&short, Path::new("ros.yaml"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("ros.yaml:") && msg.contains("camera_matrix.data"),
            "{msg}"
        );

        let rational = ROS
            .replace(
                "rows: 1\n  cols: 5\n  data: [-0.28, 0.07, 0.001, -0.0005, 0]",
                "rows: 1\n  cols: 8\n  data: [-0.28, 0.07, 0.001, -0.0005, 0, 0.1, 0, 0]",
            )
            .replace("plumb_bob", "rational_polynomial");
        let msg = CameraModel::parse(&rational, Path::new("ros.yaml"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("beyond k3"), "{msg}");
    }

    #[test]
    fn header_rewrite_keeps_lines_and_columns() {
        let plain = opencv_yaml_to_plain(OPENCV);
        assert_eq!(plain.lines().count(), OPENCV.lines().count());
        for (a, b) in plain.lines().zip(OPENCV.lines()) {
            assert_eq!(a.len(), b.len());
        }
        // A directive after a multi-byte space is rewritten, not sliced mid-character.
        assert_eq!(
            opencv_yaml_to_plain("\u{3000}%YAML:1.0"),
            "\u{3000}#YAML:1.0"
        );
    }

    #[test]
    fn undistortion_inverts_our_distortion() {
        let cam = CameraModel::parse(ROS, Path::new("ros.yaml")).unwrap();
        let mut normalized = Vec::new();
        for i in 0..9 {
            for j in 0..7 {
                normalized.push(Point2::new(
                    -0.45 + 0.1125 * i as f64,
                    -0.35 + 0.1167 * j as f64,
                ));
            }
        }
        let pixels: Vec<_> = normalized
            .iter()
            .map(|n| cam.pixel_from_normalized(n))
            .collect();
        let back = cam.undistort_normalized(&pixels).unwrap();
        for (n, b) in normalized.iter().zip(&back) {
            assert!((n - b).norm() < 1e-9, "{n} -> {b}");
        }
    }
}
