//! The camera in the loop: each frame, where the tags are seen from the (wave-shaken) camera,
//! turned into a detection, a tag pose, the body-frame error and a filtered target estimate.
//!
//! Two perception modes (`perception.mode`):
//! - `rendered`: the synthetic camera draws the frame (tags from their code bits on water,
//!   noise, exposure, glare) and the real AprilTag detector and pose estimator run on it;
//! - `model`: the tag corners are projected through the camera model, perturbed by Gaussian
//!   pixel noise and kept with a detection probability, then go through the same pose
//!   estimator. Defaults: 0.15 px corner noise (the renderer round trip gives errors up to
//!   0.18 px at 0.5-3 m), detection probability 0.98. It is much faster, for campaigns.
//!
//! Both see only what lies in the image (a tag wholly inside it, facing the camera).

use crate::config::{check_positive, check_range, RangeError, Validate};
use crate::control::kinematics::posture_figures;
use crate::model::{Pose2, SimTime, VehicleParams};
use crate::perception::apriltag::{
    Detector, DetectorBuilder, DetectorSettings, RegionOfInterest, TagDetection, TagFamily,
};
use crate::perception::camera::CameraModel;
use crate::perception::error::{target_error, CameraMount, TargetError};
use crate::perception::estimator::{EstimatorSettings, TargetEstimate, TargetEstimator};
use crate::perception::pose::{
    choose_pose, estimate_tag_pose, homography_from_corners, tag_corners_tag, AmbiguitySettings,
};
use crate::perception::render::{Glare, RenderSettings, RenderedFrame, Renderer, TagInstance};
use crate::plant::Plant;
use crate::sim::plant::SimPlant;
use crate::sim::world::TagParams;
use nalgebra::{
    Isometry3, Matrix3, Point2, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::str::FromStr;
use std::time::Duration;

/// The camera: intrinsics, mount, rate and image effects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSpec {
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Image width, px.
    pub width_px: u32,
    /// Image height, px.
    pub height_px: u32,
    /// Focal length, px.
    pub focal_px: f64,
    /// Mount: distance ahead of the body centre, m (the paper's `l_cb` = 0.42 m).
    pub forward_m: f64,
    /// Mount: height above the body origin, m.
    pub height_m: f64,
    /// Sensor noise, grey levels (rendered mode).
    pub noise_sigma: f64,
    /// Exposure factor (rendered mode).
    pub exposure: f64,
    /// Specular sun glare `{center_px, radius_px, peak_grey}` (rendered mode).
    pub glare: Option<Glare>,
}

impl Default for CameraSpec {
    fn default() -> Self {
        Self {
            rate_hz: 15.0,
            width_px: 640,
            height_px: 480,
            focal_px: 500.0,
            forward_m: crate::perception::error::L_CB_M,
            height_m: 0.0,
            noise_sigma: 2.0,
            exposure: 1.0,
            glare: None,
        }
    }
}

/// How frames are made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerceptionMode {
    /// Rendered frames through the real detector.
    Rendered,
    /// Projected corners with a noise and detection model.
    #[default]
    Model,
}

/// Perception settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerceptionSpec {
    /// `rendered` or `model`.
    pub mode: PerceptionMode,
    /// Detector decimation (rendered mode).
    pub decimate: f32,
    /// Corner noise, px (model mode).
    pub model_corner_noise_px: f64,
    /// Probability that a visible tag is detected (model mode).
    pub model_detection_probability: f64,
    /// The target estimator.
    pub estimator: EstimatorSettings,
    /// Rendered mode: search a window around the tag of the previous frame first (its
    /// corners' extent plus `roi_margin_px` on each side), and the full frame only when the
    /// window misses it or there was no tag in the previous frame.
    pub roi_tracking: bool,
    /// Margin of the tracking window around the previous frame's tag, px.
    pub roi_margin_px: f64,
    /// Rendered mode: while the tag is not being tracked (not seen in the previous frame),
    /// draw and search only every this many frames (1: every frame). A full-frame search of
    /// empty water costs several times a tracked frame; at 15 Hz and 3, a tag coming into view
    /// is found at most two frames (0.13 s) later.
    pub search_every_frames: u32,
}

impl Default for PerceptionSpec {
    fn default() -> Self {
        Self {
            mode: PerceptionMode::Model,
            decimate: 2.0,
            model_corner_noise_px: 0.15,
            model_detection_probability: 0.98,
            estimator: EstimatorSettings::default(),
            roi_tracking: true,
            roi_margin_px: 48.0,
            search_every_frames: 3,
        }
    }
}

impl Validate for CameraSpec {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("rate_hz", self.rate_hz, 0.5, 120.0)?;
        check_range("width_px", f64::from(self.width_px), 64.0, 4096.0)?;
        check_range("height_px", f64::from(self.height_px), 64.0, 4096.0)?;
        check_range("focal_px", self.focal_px, 50.0, 10_000.0)?;
        check_range("forward_m", self.forward_m, -2.0, 2.0)?;
        check_range("height_m", self.height_m, -1.0, 2.0)?;
        check_range("noise_sigma", self.noise_sigma, 0.0, 100.0)?;
        check_positive("exposure", self.exposure)
    }
}

impl Validate for PerceptionSpec {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("decimate", f64::from(self.decimate), 1.0, 8.0)?;
        check_range(
            "model_corner_noise_px",
            self.model_corner_noise_px,
            0.0,
            20.0,
        )?;
        check_range(
            "model_detection_probability",
            self.model_detection_probability,
            0.0,
            1.0,
        )?;
        check_range("roi_margin_px", self.roi_margin_px, 8.0, 4096.0)?;
        check_range(
            "search_every_frames",
            f64::from(self.search_every_frames),
            1.0,
            1000.0,
        )
    }
}

/// An error setting up the camera pipeline.
#[derive(Debug, thiserror::Error)]
pub enum VisionError {
    /// The detector or a family could not be built.
    #[error("detector: {0}")]
    Detector(#[from] crate::perception::apriltag::AprilTagError),
    /// The renderer could not be built.
    #[error("renderer: {0}")]
    Render(#[from] crate::perception::render::RenderError),
    /// The estimator could not be built.
    #[error("estimator: {0}")]
    Estimator(#[from] crate::perception::estimator::EstimatorError),
    /// The tracked target has no tag.
    #[error("target `{0}` has no tag to track")]
    NoTag(String),
}

/// What one frame gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameResult {
    /// The tracked tag was detected.
    pub detected: bool,
    /// Its body-frame error, when detected and its pose resolved.
    pub error: Option<TargetError>,
}

/// Frame counts of a camera pipeline.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct VisionStats {
    /// Camera frames due.
    pub frames: u64,
    /// Frames drawn and searched (the rest skipped by `search_every_frames`).
    pub drawn: u64,
    /// Frames in which the tag was detected.
    pub detections: u64,
    /// Rendered frames whose tag was found in the tracking window, without a full-frame
    /// search.
    pub roi_hits: u64,
}

/// The camera pipeline for one tracked tag.
pub struct Vision {
    mode: PerceptionMode,
    spec: PerceptionSpec,
    camera: CameraModel,
    mount: CameraMount,
    renderer: Option<Renderer>,
    detector: Detector,
    estimator: TargetEstimator,
    rng: ChaCha8Rng,
    target_index: usize,
    tag: TagParams,
    family: TagFamily,
    previous: Option<Isometry3<f64>>,
    /// The tag's detection in the previous frame (rendered mode's tracking window).
    last_detection: Option<TagDetection>,
    frames: u64,
    detections: u64,
    /// Frames where the tracking window found the tag (no full-frame search).
    roi_hits: u64,
    /// Frames since the last full-frame search while not tracking.
    since_search: u32,
    /// Frames drawn (rendered mode) or projected (model mode).
    drawn: u64,
    /// The last whole frame drawn (rendered mode), for recording datasets.
    last_render: Option<RenderedFrame>,
}

/// A rendered camera frame with the simulator's truth, for recording datasets.
#[derive(Debug, Clone)]
#[allow(non_snake_case)]
pub struct RecordedFrame {
    /// Simulated time of the frame.
    pub time: SimTime,
    /// The body pose in the world (body origin at the body centre).
    pub T_world_body: Isometry3<f64>,
    /// The image and the tag's truth.
    pub frame: RenderedFrame,
}

/// `T_target_tag` of a tag lying face up on its target: the AprilTag frame has `z` into the
/// tag (down into the water) and `-y` along the tag's printed "up" (the target's heading
/// turned by the tag's yaw).
#[allow(non_snake_case)]
fn T_target_tag(tag: &TagParams) -> Isometry3<f64> {
    let (s, c) = tag.yaw_rad.sin_cos();
    let y = Vector3::new(-c, -s, 0.0);
    let z = Vector3::new(0.0, 0.0, -1.0);
    let x = y.cross(&z);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(Vector3::from(tag.offset_m)),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

impl Vision {
    /// The pipeline for the first tag of target `target_index`.
    ///
    /// # Errors
    /// [`VisionError`] when the detector, renderer or estimator cannot be built, or the
    /// target has no tag.
    pub fn new(
        camera: &CameraSpec,
        perception: &PerceptionSpec,
        plant: &SimPlant,
        target_index: usize,
        seed: u64,
    ) -> Result<Self, VisionError> {
        let target = &plant.world().params().targets[target_index];
        let tag = target
            .tags
            .first()
            .cloned()
            .ok_or_else(|| VisionError::NoTag(target.name.clone()))?;
        let family = TagFamily::from_str(&tag.family)?;
        let model = CameraModel::pinhole(
            camera.width_px,
            camera.height_px,
            camera.focal_px,
            camera.focal_px,
            f64::from(camera.width_px) / 2.0 - 0.5,
            f64::from(camera.height_px) / 2.0 - 0.5,
        );
        let renderer = match perception.mode {
            PerceptionMode::Rendered => Some(Renderer::new(
                model.clone(),
                RenderSettings {
                    noise_sigma: camera.noise_sigma,
                    exposure: camera.exposure,
                    glare: camera.glare,
                    seed,
                    ..RenderSettings::default()
                },
            )?),
            PerceptionMode::Model => None,
        };
        let detector = DetectorBuilder::new()
            .family(family, 1)
            .settings(DetectorSettings {
                quad_decimate: perception.decimate,
                nthreads: 1,
                ..DetectorSettings::default()
            })
            .build()?;
        Ok(Self {
            mode: perception.mode,
            spec: perception.clone(),
            camera: model,
            mount: CameraMount::looking_down(camera.forward_m, camera.height_m),
            renderer,
            detector,
            estimator: TargetEstimator::new(perception.estimator.clone())?,
            rng: ChaCha8Rng::seed_from_u64(seed),
            target_index,
            tag,
            family,
            previous: None,
            last_detection: None,
            frames: 0,
            detections: 0,
            roi_hits: 0,
            since_search: 0,
            drawn: 0,
            last_render: None,
        })
    }

    /// Frames processed and tag detections so far.
    pub fn counts(&self) -> (u64, u64) {
        (self.frames, self.detections)
    }

    /// What the camera pipeline did so far.
    pub fn stats(&self) -> VisionStats {
        VisionStats {
            frames: self.frames,
            drawn: self.drawn,
            detections: self.detections,
            roi_hits: self.roi_hits,
        }
    }

    /// The last rendered frame (rendered mode), taken out; `None` when it was taken or the
    /// mode renders none.
    pub fn take_rendered(&mut self) -> Option<RenderedFrame> {
        self.last_render.take()
    }

    /// `T_world_body` now, from the simulator's truth (the body raised by its posture).
    #[allow(non_snake_case)]
    pub fn true_T_world_body(plant: &SimPlant, vehicle: &VehicleParams) -> Isometry3<f64> {
        let fig = posture_figures(vehicle, plant.posture());
        let base_height = fig.body_top_m - vehicle.body.top_above_base_m;
        let mut T_world_body = plant.body_pose_3d();
        T_world_body.translation.vector.z += base_height;
        T_world_body
    }

    /// `T_cam_tag` of the tracked tag now, from the simulator's truth.
    #[allow(non_snake_case)]
    fn true_T_cam_tag(&self, plant: &SimPlant, vehicle: &VehicleParams) -> Isometry3<f64> {
        let T_world_cam = Self::true_T_world_body(plant, vehicle) * self.mount.T_body_cam;
        let target = plant.world().targets()[self.target_index].pose;
        let t = plant.time().as_secs_f64();
        let z = plant
            .environment()
            .wave_elevation(t, &Vector2::new(target.x_m, target.y_m));
        let T_world_target = Isometry3::from_parts(
            Translation3::new(target.x_m, target.y_m, z),
            UnitQuaternion::from_euler_angles(0.0, 0.0, target.yaw_rad),
        );
        T_world_cam.inverse() * T_world_target * T_target_tag(&self.tag)
    }

    /// Detections in one frame, in the AprilTag convention.
    #[allow(non_snake_case)]
    fn detect(&mut self, T_cam_tag: &Isometry3<f64>) -> Option<TagDetection> {
        match self.mode {
            PerceptionMode::Rendered => {
                if self.last_detection.is_none() {
                    // Not tracking: search only every `search_every_frames` frames.
                    let due = self.since_search == 0;
                    self.since_search =
                        (self.since_search + 1) % self.spec.search_every_frames.max(1);
                    if !due {
                        return None;
                    }
                } else {
                    self.since_search = 0;
                }
                self.drawn += 1;
                let id = self.tag.id;
                let (width, height) = (self.camera.width, self.camera.height);
                let tags = [TagInstance {
                    family: self.family,
                    id,
                    size_m: self.tag.size_m,
                    T_cam_tag: *T_cam_tag,
                    occluder: None,
                }];
                // The tracking window around the previous frame's tag, its origin aligned to
                // the detector's threshold tiles as `detect_roi` would align it.
                let align = self.detector.roi_alignment_px();
                let margin_px = self.spec.roi_margin_px;
                let window = self
                    .last_detection
                    .take()
                    .filter(|_| self.spec.roi_tracking)
                    .and_then(|last| {
                        let half_px = last
                            .corners_px
                            .iter()
                            .map(|c| {
                                (c.x - last.center_px.x)
                                    .abs()
                                    .max((c.y - last.center_px.y).abs())
                            })
                            .fold(0.0, f64::max)
                            + margin_px;
                        RegionOfInterest::around(last.center_px, half_px, width, height)
                    })
                    .map(|roi| {
                        let (x0, y0) = (roi.x0 - roi.x0 % align, roi.y0 - roi.y0 % align);
                        RegionOfInterest {
                            x0,
                            y0,
                            width: roi.width + (roi.x0 - x0),
                            height: roi.height + (roi.y0 - y0),
                        }
                    });
                let renderer = self.renderer.as_mut()?;
                if let Some(roi) = window {
                    // Draw only the window; on a miss, draw the same frame whole.
                    let checkpoint = renderer.checkpoint();
                    let frame = renderer.render_window(&tags, &roi).ok()?;
                    let in_window = self
                        .detector
                        .detect_roi(&frame.image, &roi)
                        .into_iter()
                        .find(|d| d.id == id);
                    if in_window.is_some() {
                        self.roi_hits += 1;
                        self.last_detection = in_window.clone();
                        return in_window;
                    }
                    renderer.restore(checkpoint);
                }
                let frame = renderer.render(&tags).ok()?;
                let found = self
                    .detector
                    .detect(&frame.image)
                    .into_iter()
                    .find(|d| d.id == id);
                self.last_detection = found.clone();
                self.last_render = Some(frame);
                found
            }
            PerceptionMode::Model => {
                self.drawn += 1;
                let corners_tag = tag_corners_tag(self.tag.size_m);
                let (w, h) = (f64::from(self.camera.width), f64::from(self.camera.height));
                let noise = Normal::new(0.0, self.spec.model_corner_noise_px.max(1e-12)).ok()?;
                let mut corners = [Point2::origin(); 4];
                for (c, p_tag) in corners.iter_mut().zip(&corners_tag) {
                    let p_cam = T_cam_tag * nalgebra::Point3::from(*p_tag);
                    let px = self.camera.project(&p_cam.coords)?;
                    // AprilTag's pixel convention: OpenCV's plus half a pixel.
                    let x = px.x + 0.5 + noise.sample(&mut self.rng);
                    let y = px.y + 0.5 + noise.sample(&mut self.rng);
                    if !(2.0..w - 2.0).contains(&x) || !(2.0..h - 2.0).contains(&y) {
                        return None;
                    }
                    *c = Point2::new(x, y);
                }
                // Facing the camera: the corners run counter-clockwise in the image.
                let a = corners[1] - corners[0];
                let b = corners[2] - corners[1];
                if a.x * b.y - a.y * b.x >= 0.0 {
                    return None;
                }
                if self.rng.gen::<f64>() >= self.spec.model_detection_probability {
                    return None;
                }
                let homography = homography_from_corners(&corners)?;
                let center = corners.iter().fold(Vector2::zeros(), |s, p| s + p.coords) / 4.0;
                Some(TagDetection {
                    family: self.family,
                    id: self.tag.id,
                    hamming: 0,
                    decision_margin: 100.0,
                    center_px: Point2::from(center),
                    corners_px: corners,
                    homography,
                })
            }
        }
    }

    /// Processes one camera frame at the plant's current time. The measured body-frame error
    /// is placed in the inertial frame with the vehicle's estimated pose `pose` and filtered
    /// there: a floating target barely moves in the water, while in the body frame it moves
    /// with every manoeuvre of the vehicle, which a constant-velocity filter would lag.
    pub fn frame(
        &mut self,
        plant: &SimPlant,
        vehicle: &VehicleParams,
        pose: &Pose2,
    ) -> FrameResult {
        self.frames += 1;
        let truth = self.true_T_cam_tag(plant, vehicle);
        let Some(det) = self.detect(&truth) else {
            return FrameResult {
                detected: false,
                error: None,
            };
        };
        self.detections += 1;
        let error = estimate_tag_pose(&det, &self.camera, self.tag.size_m)
            .ok()
            .map(|c| {
                choose_pose(
                    &c,
                    self.previous.as_ref(),
                    &self.mount.T_body_cam,
                    &AmbiguitySettings::default(),
                )
            })
            .and_then(|choice| {
                self.previous = Some(choice.pose.T_cam_tag);
                target_error(&self.mount, &choice.pose.T_cam_tag).ok()
            });
        if let Some(e) = &error {
            let (s, c) = pose.yaw_rad.sin_cos();
            let world = TargetError {
                x_e_m: pose.x_m + c * e.x_e_m - s * e.y_e_m,
                y_e_m: pose.y_m + s * e.x_e_m + c * e.y_e_m,
                z_m: e.z_m,
                psi_e_rad: crate::model::wrap_angle(pose.yaw_rad + e.psi_e_rad),
            };
            let _ = self
                .estimator
                .update(Duration::from_nanos(plant.time().0), &world);
        }
        FrameResult {
            detected: true,
            error,
        }
    }

    /// The filtered estimate of the target's inertial pose `[x, y, psi]` at `now` (in the
    /// estimate's `error` field), if the filter has started.
    pub fn estimate(&self, now: SimTime) -> Option<TargetEstimate> {
        self.estimator.estimate(Duration::from_nanos(now.0))
    }

    /// The vehicle pose that puts the target (inertial pose `[x, y, psi]`) at `offset_body`
    /// (m) in the body frame, with the tag's heading along body X.
    pub fn goal_pose(target: &Vector3<f64>, offset_body: [f64; 2]) -> Pose2 {
        let (s, c) = target.z.sin_cos();
        Pose2::new(
            target.x - c * offset_body[0] + s * offset_body[1],
            target.y - s * offset_body[0] - c * offset_body[1],
            target.z,
        )
    }

    /// The body-frame error `[x_e, y_e, psi_e]` of a target (inertial `[x, y, psi]`) seen
    /// from `pose`.
    pub fn body_error(target: &Vector3<f64>, pose: &Pose2) -> Vector3<f64> {
        let (s, c) = pose.yaw_rad.sin_cos();
        let dx = target.x - pose.x_m;
        let dy = target.y - pose.y_m;
        Vector3::new(
            c * dx + s * dy,
            -s * dx + c * dy,
            crate::model::wrap_angle(target.z - pose.yaw_rad),
        )
    }
}
