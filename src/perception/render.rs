//! The synthetic camera: renders AprilTags of any family, drawn from the family's own code
//! bits ([`FamilyLayout`], read from the C family through the wrapper), on a water-like
//! background, through a [`CameraModel`] with distortion; with anti-aliasing, sensor noise,
//! motion blur, exposure, specular sun glare and partial occlusion, each a parameter. Seeded:
//! the same settings and seed give the same frames. Every frame carries its ground truth.
//!
//! ## How a frame is made
//! Rendering works backwards from the pixels. At construction, the undistorted normalised
//! ray of every pixel *corner* is computed once (OpenCV's `undistortPoints`). Per tag, the
//! rays of the pixel corners in the tag's bounding box are intersected with the tag plane
//! (the plane-to-image homography `[r1 r2 t]` of `T_cam_tag`, inverted). A pixel whose four
//! corners fall in the same cell of the tag is that cell's colour; otherwise it is
//! supersampled on an `n x n` grid, interpolating the corners' tag coordinates bilinearly,
//! which is exact to second order for a smooth lens. Then exposure, glare, motion blur and
//! noise are applied and the result quantised to 8 bits.
//!
//! The pixel convention of the renderer is OpenCV's (pixel `(i, j)` covers
//! `[i - 0.5, i + 0.5] x [j - 0.5, j + 0.5]`); the ground-truth corners are given in
//! AprilTag's convention (`+0.5`), ready to compare with detections.

use super::apriltag::{AprilTagError, FamilyLayout, RegionOfInterest, TagFamily};
use super::camera::{CameraError, CameraModel};
use super::pose::tag_corners_tag;
use crate::config::{check_non_negative, check_positive, check_range, RangeError, Validate};
use image::GrayImage;
use nalgebra::{Isometry3, Matrix3, Point2, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Errors of the renderer.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A setting is out of range.
    #[error("render settings: {0}")]
    Settings(#[from] RangeError),
    /// The camera's undistortion failed.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// A family's layout could not be read.
    #[error(transparent)]
    AprilTag(#[from] AprilTagError),
    /// A tag id outside its family.
    #[error("tag id {id} is not in family {family} ({count} codes)")]
    UnknownId {
        /// The family.
        family: TagFamily,
        /// The id asked for.
        id: u32,
        /// Codes in the family.
        count: usize,
    },
    /// A tag's size is not positive.
    #[error("tag {id}: size {size_m} m, expected a finite number > 0")]
    BadTagSize {
        /// The tag id.
        id: u32,
        /// The size given.
        size_m: f64,
    },
}

/// Linear motion blur: the average of the image shifted along a segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionBlur {
    /// Length of the blur segment, pixels.
    pub length_px: f64,
    /// Direction of the segment from the image x axis, radians.
    pub angle_rad: f64,
}

/// A specular reflection of the sun on the water: a bright Gaussian spot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Glare {
    /// Centre, pixels (OpenCV convention).
    pub center_px: [f64; 2],
    /// Standard deviation of the spot, pixels.
    pub radius_px: f64,
    /// Grey levels added at the centre, on the 0-255 scale of the image (before clipping):
    /// 100 or more washes the tag's black cells out to mid grey.
    pub peak_grey: f64,
}

/// A disk in the tag plane hiding part of the tag (a hand, weed, a wave crest).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Occluder {
    /// Centre in the tag frame (x right, y down the tag), metres.
    pub center_tag_m: [f64; 2],
    /// Radius, metres.
    pub radius_m: f64,
    /// Reflectance of the occluder, 0..1.
    pub reflectance: f64,
}

/// Settings of the synthetic camera; every effect has its own field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSettings {
    /// Supersampling grid per side for anti-aliasing edge pixels (1 = none).
    pub supersampling: u32,
    /// Sensor noise standard deviation, grey levels.
    pub noise_sigma: f64,
    /// Exposure: grey level = 255 * exposure * reflectance (before glare and noise).
    pub exposure: f64,
    /// Reflectance of the tag's black cells.
    pub black_reflectance: f64,
    /// Reflectance of the tag's white cells.
    pub white_reflectance: f64,
    /// Mean reflectance of the water.
    pub water_reflectance: f64,
    /// Amplitude of the water's ripples, reflectance units.
    pub water_ripple: f64,
    /// Wavelength of the water's ripples, pixels.
    pub water_wavelength_px: f64,
    /// Motion blur, if any.
    pub motion_blur: Option<MotionBlur>,
    /// Sun glare, if any.
    pub glare: Option<Glare>,
    /// Seed of every random choice (ripple phases, noise).
    pub seed: u64,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            supersampling: 4,
            noise_sigma: 2.0,
            exposure: 1.0,
            black_reflectance: 0.06,
            white_reflectance: 0.9,
            water_reflectance: 0.35,
            water_ripple: 0.06,
            water_wavelength_px: 40.0,
            motion_blur: None,
            glare: None,
            seed: 1,
        }
    }
}

impl Validate for RenderSettings {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("supersampling", f64::from(self.supersampling), 1.0, 16.0)?;
        check_non_negative("noise_sigma", self.noise_sigma)?;
        check_positive("exposure", self.exposure)?;
        check_range("black_reflectance", self.black_reflectance, 0.0, 1.0)?;
        check_range("white_reflectance", self.white_reflectance, 0.0, 1.0)?;
        check_range("water_reflectance", self.water_reflectance, 0.0, 1.0)?;
        check_range("water_ripple", self.water_ripple, 0.0, 1.0)?;
        check_positive("water_wavelength_px", self.water_wavelength_px)?;
        if let Some(b) = &self.motion_blur {
            check_range("length_px", b.length_px, 0.0, 200.0)
                .map_err(|e| e.within("motion_blur"))?;
        }
        if let Some(g) = &self.glare {
            check_positive("radius_px", g.radius_px).map_err(|e| e.within("glare"))?;
            check_non_negative("peak_grey", g.peak_grey).map_err(|e| e.within("glare"))?;
        }
        Ok(())
    }
}

/// One tag to draw.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct TagInstance {
    /// The family.
    pub family: TagFamily,
    /// The id.
    pub id: u32,
    /// Edge of the square whose corners the detector reports (outer edge of the black border
    /// for the classic families), metres.
    pub size_m: f64,
    /// `T_cam_tag`, AprilTag's tag frame.
    pub T_cam_tag: Isometry3<f64>,
    /// A disk hiding part of the tag, if any.
    pub occluder: Option<Occluder>,
}

/// The ground truth of one rendered tag.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct TagTruth {
    /// The family.
    pub family: TagFamily,
    /// The id.
    pub id: u32,
    /// Corners `p0..p3` in AprilTag's order and pixel convention.
    pub corners_px: [Point2<f64>; 4],
    /// Centre in AprilTag's pixel convention.
    pub center_px: Point2<f64>,
    /// `T_cam_tag`.
    pub T_cam_tag: Isometry3<f64>,
    /// All four corners are in front of the camera and inside the image.
    pub in_view: bool,
}

/// A rendered frame with its ground truth.
#[derive(Debug, Clone)]
pub struct RenderedFrame {
    /// The image.
    pub image: GrayImage,
    /// One entry per tag, in the order given.
    pub truth: Vec<TagTruth>,
}

/// A saved position of a [`Renderer`]'s noise stream ([`Renderer::checkpoint`]).
#[derive(Clone)]
pub struct NoiseCheckpoint(ChaCha8Rng);

impl std::fmt::Debug for NoiseCheckpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("NoiseCheckpoint")
    }
}

/// The synthetic camera (module docs).
#[derive(Clone)]
pub struct Renderer {
    camera: CameraModel,
    settings: RenderSettings,
    /// Undistorted normalised rays of the pixel corners, `(width + 1) x (height + 1)`.
    corner_rays: Vec<[f64; 2]>,
    water: Vec<f32>,
    noise_table: Vec<f32>,
    layouts: BTreeMap<TagFamily, FamilyLayout>,
    rng: ChaCha8Rng,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("camera", &self.camera)
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

const NOISE_TABLE_LEN: usize = 1 << 16;

impl Renderer {
    /// Builds the renderer: the pixel-corner rays, the water texture and the noise table.
    ///
    /// # Errors
    /// [`RenderError::Settings`] or [`RenderError::Camera`] if undistortion fails.
    pub fn new(camera: CameraModel, settings: RenderSettings) -> Result<Self, RenderError> {
        settings.validate()?;
        camera.validate()?;
        let (w, h) = (camera.width as usize, camera.height as usize);
        let corners: Vec<Point2<f64>> = (0..=h)
            .flat_map(|j| (0..=w).map(move |i| Point2::new(i as f64 - 0.5, j as f64 - 0.5)))
            .collect();
        let corner_rays: Vec<[f64; 2]> = camera
            .undistort_normalized(&corners)?
            .into_iter()
            .map(|p| [p.x, p.y])
            .collect();
        if corner_rays.len() != corners.len() {
            return Err(RenderError::Camera(CameraError::OpenCv {
                operation: "undistortPoints",
                message: format!("{} points in, {} out", corners.len(), corner_rays.len()),
            }));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let water = water_texture(w, h, &settings, &mut rng);
        let noise_table = (0..NOISE_TABLE_LEN + w)
            .map(|_| {
                let v: f64 = StandardNormal.sample(&mut rng);
                v as f32
            })
            .collect();
        Ok(Self {
            camera,
            settings,
            corner_rays,
            water,
            noise_table,
            layouts: BTreeMap::new(),
            rng,
        })
    }

    /// The camera.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The settings.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Replaces the settings that act per frame (exposure, noise, blur, glare, occlusion,
    /// reflectances, supersampling); the water texture and seed stay.
    ///
    /// # Errors
    /// [`RenderError::Settings`] if a setting is out of range.
    pub fn set_settings(&mut self, settings: RenderSettings) -> Result<(), RenderError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    fn layout(&mut self, family: TagFamily) -> Result<&FamilyLayout, RenderError> {
        match self.layouts.entry(family) {
            std::collections::btree_map::Entry::Occupied(e) => Ok(e.into_mut()),
            std::collections::btree_map::Entry::Vacant(e) => Ok(e.insert(family.layout()?)),
        }
    }

    /// Renders one frame of the given tags (later tags drawn over earlier ones).
    ///
    /// # Errors
    /// [`RenderError::UnknownId`], [`RenderError::BadTagSize`] or [`RenderError::AprilTag`].
    pub fn render(&mut self, tags: &[TagInstance]) -> Result<RenderedFrame, RenderError> {
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        self.render_region(tags, (0, 0, w, h))
    }

    /// Like [`Renderer::render`], but draws only the pixels inside `window` (clipped to the
    /// image); the rest of the image is black. For a detector that looks only there: inside
    /// the window the pixels are exactly those `render` gives for the same frame, and the
    /// noise stream advances as for a whole frame, so later frames are unchanged too. With
    /// motion blur, which reaches across the window's edge, it draws the whole frame.
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn render_window(
        &mut self,
        tags: &[TagInstance],
        window: &RegionOfInterest,
    ) -> Result<RenderedFrame, RenderError> {
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        if self.settings.motion_blur.is_some() {
            return self.render_region(tags, (0, 0, w, h));
        }
        let x0 = (window.x0 as usize).min(w);
        let y0 = (window.y0 as usize).min(h);
        let x1 = x0.saturating_add(window.width as usize).min(w);
        let y1 = y0.saturating_add(window.height as usize).min(h);
        self.render_region(tags, (x0, y0, x1, y1))
    }

    /// The position of the noise stream, to draw one frame twice (a window, then whole).
    pub fn checkpoint(&self) -> NoiseCheckpoint {
        NoiseCheckpoint(self.rng.clone())
    }

    /// Puts the noise stream back to `checkpoint`: the next frame is drawn with the noise the
    /// frame after the checkpoint had.
    pub fn restore(&mut self, checkpoint: NoiseCheckpoint) {
        self.rng = checkpoint.0;
    }

    /// Renders the pixels in `region = (x0, y0, x1, y1)` (the rest black).
    fn render_region(
        &mut self,
        tags: &[TagInstance],
        region: (usize, usize, usize, usize),
    ) -> Result<RenderedFrame, RenderError> {
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        let (rx0, ry0, rx1, ry1) = region;
        let whole = region == (0, 0, w, h);
        let s = self.settings.clone();
        // Radiance image, reflectance units, starting from the water (in the region).
        let mut radiance = if whole {
            self.water.clone()
        } else {
            let mut r = vec![0.0f32; w * h];
            for y in ry0..ry1 {
                r[y * w + rx0..y * w + rx1].copy_from_slice(&self.water[y * w + rx0..y * w + rx1]);
            }
            r
        };
        let mut truth = Vec::with_capacity(tags.len());
        let mut dirty: Option<(usize, usize, usize, usize)> = None;
        for tag in tags {
            if !(tag.size_m.is_finite() && tag.size_m > 0.0) {
                return Err(RenderError::BadTagSize {
                    id: tag.id,
                    size_m: tag.size_m,
                });
            }
            let layout = self.layout(tag.family)?.clone();
            let cells = layout.cells(tag.id).ok_or(RenderError::UnknownId {
                family: tag.family,
                id: tag.id,
                count: layout.codes.len(),
            })?;
            truth.push(self.truth(tag));
            if let Some(bbox) = self.draw_tag(&mut radiance, tag, &layout, &cells, &s) {
                dirty = Some(match dirty {
                    None => bbox,
                    Some(d) => (
                        d.0.min(bbox.0),
                        d.1.min(bbox.1),
                        d.2.max(bbox.2),
                        d.3.max(bbox.3),
                    ),
                });
            }
        }
        // Exposure to grey levels.
        let gain = (255.0 * s.exposure) as f32;
        if whole {
            for v in &mut radiance {
                *v *= gain;
            }
        } else {
            for y in ry0..ry1 {
                for v in &mut radiance[y * w + rx0..y * w + rx1] {
                    *v *= gain;
                }
            }
        }
        if let Some(g) = &s.glare {
            add_glare(&mut radiance, w, h, g);
        }
        if let (Some(blur), Some(d)) = (&s.motion_blur, dirty) {
            // The water is smooth, so blurring where tags are (plus the blur length) is
            // indistinguishable from blurring everything, and much cheaper.
            let pad = blur.length_px.ceil() as usize + 2;
            let region = (
                d.0.saturating_sub(pad),
                d.1.saturating_sub(pad),
                (d.2 + pad).min(w),
                (d.3 + pad).min(h),
            );
            apply_motion_blur(&mut radiance, w, h, blur, region);
        }
        let mut image = GrayImage::new(w as u32, h as u32);
        let sigma = s.noise_sigma as f32;
        let table = &self.noise_table;
        for (y, (out, src)) in image
            .as_mut()
            .chunks_exact_mut(w)
            .zip(radiance.chunks_exact(w))
            .enumerate()
        {
            // One random offset per row into the noise table: white noise across a row,
            // independent rows, at a tiny fraction of the cost of a normal draw per pixel.
            // The table is padded by a row, so the slice never wraps. Every row draws its
            // offset, drawn or not, so that a window has the whole frame's noise.
            let offset = self.rng.gen_range(0..NOISE_TABLE_LEN);
            if y < ry0 || y >= ry1 {
                continue;
            }
            let noise = &table[offset + rx0..offset + rx1];
            for ((o, &v), &n) in out[rx0..rx1].iter_mut().zip(&src[rx0..rx1]).zip(noise) {
                // Round half up; the clamp keeps the cast exact (and maps NaN to 0).
                *o = (v + sigma * n + 0.5).clamp(0.0, 255.0) as u8;
            }
        }
        Ok(RenderedFrame { image, truth })
    }

    #[allow(non_snake_case)]
    fn truth(&self, tag: &TagInstance) -> TagTruth {
        let T = &tag.T_cam_tag;
        let project = |p: Vector3<f64>| {
            let q = T * Point3::from(p);
            self.camera
                .project(&q.coords)
                .map(|px| Point2::new(px.x + 0.5, px.y + 0.5))
        };
        let corners = tag_corners_tag(tag.size_m).map(project);
        let center = project(Vector3::zeros());
        let (w, h) = (f64::from(self.camera.width), f64::from(self.camera.height));
        let in_view = corners
            .iter()
            .all(|c| c.is_some_and(|p| p.x >= 0.0 && p.y >= 0.0 && p.x <= w && p.y <= h));
        let nan = Point2::new(f64::NAN, f64::NAN);
        TagTruth {
            family: tag.family,
            id: tag.id,
            corners_px: corners.map(|c| c.unwrap_or(nan)),
            center_px: center.unwrap_or(nan),
            T_cam_tag: *T,
            in_view,
        }
    }

    /// Draws one tag into the radiance image; returns the pixel box touched
    /// `(x0, y0, x1, y1)` (exclusive ends), or `None` if the tag is not in view.
    fn draw_tag(
        &self,
        radiance: &mut [f32],
        tag: &TagInstance,
        layout: &FamilyLayout,
        cells: &[bool],
        s: &RenderSettings,
    ) -> Option<(usize, usize, usize, usize)> {
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        let tw = layout.total_width as f64;
        let cell_m = tag.size_m / f64::from(layout.width_at_border);
        let half_total_m = tw * cell_m / 2.0;
        // Bounding box: project the outline of the whole tag (sampled, since distortion
        // bends straight edges), padded by two pixels.
        let r = tag.T_cam_tag.rotation.to_rotation_matrix();
        let t = tag.T_cam_tag.translation.vector;
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        let steps = 16;
        for k in 0..=steps {
            let a = -half_total_m + 2.0 * half_total_m * k as f64 / steps as f64;
            for (px, py) in [
                (a, -half_total_m),
                (a, half_total_m),
                (-half_total_m, a),
                (half_total_m, a),
            ] {
                let q = r * Vector3::new(px, py, 0.0) + t;
                let p = self.camera.project(&q)?;
                x0 = x0.min(p.x);
                y0 = y0.min(p.y);
                x1 = x1.max(p.x);
                y1 = y1.max(p.y);
            }
        }
        let clip = |v: f64, hi: usize| (v.max(0.0) as usize).min(hi);
        let bx0 = clip((x0 - 2.0).floor(), w);
        let by0 = clip((y0 - 2.0).floor(), h);
        let bx1 = clip((x1 + 3.0).ceil(), w);
        let by1 = clip((y1 + 3.0).ceil(), h);
        if bx1 <= bx0 || by1 <= by0 {
            return None;
        }
        // Normalised image point -> tag plane: inverse of H = [r1 r2 t].
        let hom = Matrix3::from_columns(&[
            r.matrix().column(0).into_owned(),
            r.matrix().column(1).into_owned(),
            t,
        ]);
        let hinv = hom.try_inverse()?;
        // Tag-plane coordinates, in cells from the tag's top-left, of the pixel corners of
        // the box; NaN where the ray misses the plane's front.
        let cw = bx1 - bx0 + 1;
        let ch = by1 - by0 + 1;
        let mut grid = vec![[f64::NAN; 2]; cw * ch];
        for j in 0..ch {
            for i in 0..cw {
                let ray = self.corner_rays[(by0 + j) * (w + 1) + bx0 + i];
                let v = hinv * Vector3::new(ray[0], ray[1], 1.0);
                // The ray (x, y, 1) meets the plane at depth 1 / v.z along it: v.z > 0 means
                // in front of the camera.
                if v.z > 0.0 {
                    grid[j * cw + i] = [
                        (v.x / v.z + half_total_m) / cell_m,
                        (v.y / v.z + half_total_m) / cell_m,
                    ];
                }
            }
        }
        let black = s.black_reflectance as f32;
        let white = s.white_reflectance as f32;
        let n = s.supersampling as usize;
        let occ = tag.occluder.map(|o| {
            (
                (o.center_tag_m[0] + half_total_m) / cell_m,
                (o.center_tag_m[1] + half_total_m) / cell_m,
                o.radius_m / cell_m,
                o.reflectance as f32,
            )
        });
        let tw_i = layout.total_width as i64;
        // The reflectance at tag-plane point (u, v) in cells, or None off the tag.
        let sample = |u: f64, v: f64| -> Option<f32> {
            if let Some((ox, oy, orad, orefl)) = occ {
                if (u - ox).powi(2) + (v - oy).powi(2) <= orad * orad
                    && u >= 0.0
                    && v >= 0.0
                    && u < tw
                    && v < tw
                {
                    return Some(orefl);
                }
            }
            let (cu, cv) = (floor_i64(u), floor_i64(v));
            if cu < 0 || cv < 0 || cu >= tw_i || cv >= tw_i {
                return None;
            }
            Some(if cells[(cv * tw_i + cu) as usize] {
                white
            } else {
                black
            })
        };
        let cell_of = |g: [f64; 2]| -> Option<(i64, i64)> {
            if g[0].is_nan() {
                return None;
            }
            let (cu, cv) = (floor_i64(g[0]), floor_i64(g[1]));
            Some((cu.clamp(-1, tw_i), cv.clamp(-1, tw_i)))
        };
        let inv_n2 = 1.0 / (n * n) as f32;
        // The cell of each pixel corner, once (each corner is shared by four pixels).
        let corner_cells: Vec<Option<(i64, i64)>> = grid.iter().map(|g| cell_of(*g)).collect();
        for j in 0..(by1 - by0) {
            for i in 0..(bx1 - bx0) {
                let g00 = grid[j * cw + i];
                let g10 = grid[j * cw + i + 1];
                let g01 = grid[(j + 1) * cw + i];
                let g11 = grid[(j + 1) * cw + i + 1];
                let pix = (by0 + j) * w + bx0 + i;
                let c = [
                    corner_cells[j * cw + i],
                    corner_cells[j * cw + i + 1],
                    corner_cells[(j + 1) * cw + i],
                    corner_cells[(j + 1) * cw + i + 1],
                ];
                if c.iter().any(Option::is_none) {
                    continue;
                }
                let uniform = occ.is_none() && c.iter().all(|x| *x == c[0]);
                if uniform {
                    let u = 0.25 * (g00[0] + g10[0] + g01[0] + g11[0]);
                    let v = 0.25 * (g00[1] + g10[1] + g01[1] + g11[1]);
                    if let Some(val) = sample(u, v) {
                        radiance[pix] = val;
                    }
                    continue;
                }
                let background = radiance[pix];
                let mut acc = 0.0f32;
                for b in 0..n {
                    let fy = (b as f64 + 0.5) / n as f64;
                    for a in 0..n {
                        let fx = (a as f64 + 0.5) / n as f64;
                        let u = (1.0 - fy) * ((1.0 - fx) * g00[0] + fx * g10[0])
                            + fy * ((1.0 - fx) * g01[0] + fx * g11[0]);
                        let v = (1.0 - fy) * ((1.0 - fx) * g00[1] + fx * g10[1])
                            + fy * ((1.0 - fx) * g01[1] + fx * g11[1]);
                        acc += sample(u, v).unwrap_or(background);
                    }
                }
                radiance[pix] = acc * inv_n2;
            }
        }
        Some((bx0, by0, bx1, by1))
    }
}

/// Ripples: a few plane waves of random direction and phase around the given wavelength,
/// plus a slow brightness gradient, in reflectance units.
fn water_texture(w: usize, h: usize, s: &RenderSettings, rng: &mut ChaCha8Rng) -> Vec<f32> {
    let waves: Vec<(f64, f64, f64, f64)> = (0..4)
        .map(|_| {
            let angle: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            let lambda = s.water_wavelength_px * rng.gen_range(0.6..1.6);
            let k = std::f64::consts::TAU / lambda;
            (
                k * angle.cos(),
                k * angle.sin(),
                rng.gen_range(0.0..std::f64::consts::TAU),
                rng.gen_range(0.5..1.0),
            )
        })
        .collect();
    let norm: f64 = waves.iter().map(|w| w.3).sum();
    let gx: f64 = rng.gen_range(-0.05..0.05);
    let mut out = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut r = 0.0;
            for &(kx, ky, ph, amp) in &waves {
                r += amp * (kx * x as f64 + ky * y as f64 + ph).sin();
            }
            let v = s.water_reflectance
                + s.water_ripple * r / norm
                + gx * (x as f64 / w.max(1) as f64 - 0.5);
            out[y * w + x] = v.clamp(0.0, 1.0) as f32;
        }
    }
    out
}

/// `x.floor() as i64` (saturating, NaN to 0) without the out-of-line `floor` call that
/// baseline x86-64 makes: truncate, then step down for negative non-integers.
#[inline]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t.saturating_sub(i64::from(x < t as f64))
}

fn add_glare(img: &mut [f32], w: usize, h: usize, g: &Glare) {
    let reach = 3.0 * g.radius_px;
    let x0 = (g.center_px[0] - reach).floor().max(0.0) as usize;
    let y0 = (g.center_px[1] - reach).floor().max(0.0) as usize;
    let x1 = ((g.center_px[0] + reach).ceil().max(0.0) as usize).min(w);
    let y1 = ((g.center_px[1] + reach).ceil().max(0.0) as usize).min(h);
    let inv = 1.0 / (2.0 * g.radius_px * g.radius_px);
    for y in y0..y1 {
        let dy = y as f64 - g.center_px[1];
        for x in x0..x1 {
            let dx = x as f64 - g.center_px[0];
            img[y * w + x] += (g.peak_grey * (-(dx * dx + dy * dy) * inv).exp()) as f32;
        }
    }
}

/// Averages the image along a centred segment (bilinear taps, one per pixel of length),
/// inside `region = (x0, y0, x1, y1)`.
fn apply_motion_blur(
    img: &mut [f32],
    w: usize,
    h: usize,
    blur: &MotionBlur,
    region: (usize, usize, usize, usize),
) {
    if blur.length_px < 0.5 {
        return;
    }
    let taps = blur.length_px.ceil() as usize + 1;
    let (dx, dy) = (blur.angle_rad.cos(), blur.angle_rad.sin());
    let src = img.to_vec();
    let at = |x: f64, y: f64| -> f32 {
        let xc = x.clamp(0.0, (w - 1) as f64);
        let yc = y.clamp(0.0, (h - 1) as f64);
        let (xi, yi) = (xc.floor() as usize, yc.floor() as usize);
        let (fx, fy) = ((xc - xi as f64) as f32, (yc - yi as f64) as f32);
        let x2 = (xi + 1).min(w - 1);
        let y2 = (yi + 1).min(h - 1);
        let a = src[yi * w + xi] * (1.0 - fx) + src[yi * w + x2] * fx;
        let b = src[y2 * w + xi] * (1.0 - fx) + src[y2 * w + x2] * fx;
        a * (1.0 - fy) + b * fy
    };
    for y in region.1..region.3 {
        for x in region.0..region.2 {
            let mut acc = 0.0;
            for k in 0..taps {
                let s = (k as f64 / (taps - 1) as f64 - 0.5) * blur.length_px;
                acc += at(x as f64 + s * dx, y as f64 + s * dy);
            }
            img[y * w + x] = acc / taps as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn camera() -> CameraModel {
        CameraModel::pinhole(320, 240, 300.0, 300.0, 159.5, 119.5)
    }

    fn facing(z: f64) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::new(0.0, 0.0, z), UnitQuaternion::identity())
    }

    #[test]
    fn same_seed_same_frames() {
        let tags = [TagInstance {
            family: TagFamily::Tag36h11,
            id: 5,
            size_m: 0.1,
            T_cam_tag: facing(0.5),
            occluder: None,
        }];
        let mut a = Renderer::new(camera(), RenderSettings::default()).unwrap();
        let mut b = Renderer::new(camera(), RenderSettings::default()).unwrap();
        for _ in 0..3 {
            assert_eq!(
                a.render(&tags).unwrap().image,
                b.render(&tags).unwrap().image
            );
        }
        let mut c = Renderer::new(
            camera(),
            RenderSettings {
                seed: 2,
                ..Default::default()
            },
        )
        .unwrap();
        assert_ne!(
            a.render(&tags).unwrap().image,
            c.render(&tags).unwrap().image
        );
    }

    #[test]
    fn a_window_has_the_whole_frames_pixels_and_noise() {
        let tags = [TagInstance {
            family: TagFamily::Tag36h11,
            id: 5,
            size_m: 0.1,
            T_cam_tag: facing(0.5),
            occluder: None,
        }];
        let settings = RenderSettings {
            glare: Some(Glare {
                center_px: [150.0, 100.0],
                radius_px: 30.0,
                peak_grey: 60.0,
            }),
            ..RenderSettings::default()
        };
        let mut whole = Renderer::new(camera(), settings.clone()).unwrap();
        let mut windowed = Renderer::new(camera(), settings).unwrap();
        // A window cutting through the tag's edge and the glare, then one past the image.
        for roi in [
            RegionOfInterest {
                x0: 100,
                y0: 60,
                width: 50,
                height: 90,
            },
            RegionOfInterest {
                x0: 300,
                y0: 200,
                width: 100,
                height: 100,
            },
        ] {
            let a = whole.render(&tags).unwrap().image;
            let b = windowed.render_window(&tags, &roi).unwrap().image;
            for (x, y, p) in b.enumerate_pixels() {
                let inside =
                    x >= roi.x0 && x < roi.x0 + roi.width && y >= roi.y0 && y < roi.y0 + roi.height;
                let expected = if inside { a.get_pixel(x, y)[0] } else { 0 };
                assert_eq!(p[0], expected, "pixel ({x}, {y})");
            }
        }
        // The noise stream moved on as for whole frames: the next frames agree.
        assert_eq!(
            whole.render(&tags).unwrap().image,
            windowed.render(&tags).unwrap().image
        );
        // A checkpoint draws the same frame twice: a window, then whole.
        let at = windowed.checkpoint();
        let roi = RegionOfInterest {
            x0: 0,
            y0: 0,
            width: 10,
            height: 10,
        };
        windowed.render_window(&tags, &roi).unwrap();
        windowed.restore(at);
        assert_eq!(
            whole.render(&tags).unwrap().image,
            windowed.render(&tags).unwrap().image
        );
    }

    #[test]
    fn a_frontal_tag_reproduces_the_family_bitmap() {
        // Noise-free, one pixel per cell exactly: each cell centre pixel has the cell colour.
        let settings = RenderSettings {
            noise_sigma: 0.0,
            water_ripple: 0.0,
            ..Default::default()
        };
        let cam = camera();
        let layout = TagFamily::Tag25h9.layout().unwrap();
        // 10 px per cell: size = width_at_border cells * 10 px at depth z = f * size / px.
        let px_per_cell = 10.0;
        let z = 1.0;
        let size = f64::from(layout.width_at_border) * px_per_cell * z / cam.fx;
        let mut r = Renderer::new(cam.clone(), settings.clone()).unwrap();
        let frame = r
            .render(&[TagInstance {
                family: TagFamily::Tag25h9,
                id: 7,
                size_m: size,
                T_cam_tag: facing(z),
                occluder: None,
            }])
            .unwrap();
        let cells = layout.cells(7).unwrap();
        let tw = layout.total_width as usize;
        let white = (255.0 * settings.white_reflectance).round() as u8;
        let black = (255.0 * settings.black_reflectance).round() as u8;
        for cy in 0..tw {
            for cx in 0..tw {
                // Cell centre in OpenCV pixels: principal point + offset.
                let u = cam.cx + (cx as f64 + 0.5 - tw as f64 / 2.0) * px_per_cell;
                let v = cam.cy + (cy as f64 + 0.5 - tw as f64 / 2.0) * px_per_cell;
                let got = frame.image.get_pixel(u.round() as u32, v.round() as u32)[0];
                let want = if cells[cy * tw + cx] { white } else { black };
                assert_eq!(got, want, "cell ({cx}, {cy})");
            }
        }
        // The truth corners are the projected border square, AprilTag convention.
        let half = f64::from(layout.width_at_border) * px_per_cell / 2.0;
        let p0 = frame.truth[0].corners_px[0];
        assert!(
            (p0.x - (cam.cx + 0.5 - half)).abs() < 1e-9
                && (p0.y - (cam.cy + 0.5 + half)).abs() < 1e-9
        );
    }

    #[test]
    fn effects_change_the_image_where_expected() {
        let base = RenderSettings {
            noise_sigma: 0.0,
            ..Default::default()
        };
        let tag = TagInstance {
            family: TagFamily::Tag36h11,
            id: 1,
            size_m: 0.1,
            T_cam_tag: facing(0.5),
            occluder: None,
        };
        let mut r = Renderer::new(camera(), base.clone()).unwrap();
        let plain = r.render(std::slice::from_ref(&tag)).unwrap().image;
        // Exposure scales the grey levels.
        r.set_settings(RenderSettings {
            exposure: 0.5,
            ..base.clone()
        })
        .unwrap();
        let dim = r.render(std::slice::from_ref(&tag)).unwrap().image;
        let (a, b) = (
            plain.get_pixel(10, 10)[0] as f64,
            dim.get_pixel(10, 10)[0] as f64,
        );
        assert!((b - a / 2.0).abs() <= 1.0, "{a} {b}");
        // Glare brightens around its centre only.
        r.set_settings(RenderSettings {
            glare: Some(Glare {
                center_px: [40.0, 40.0],
                radius_px: 5.0,
                peak_grey: 100.0,
            }),
            ..base.clone()
        })
        .unwrap();
        let glared = r.render(std::slice::from_ref(&tag)).unwrap().image;
        assert!(glared.get_pixel(40, 40)[0] as i32 - plain.get_pixel(40, 40)[0] as i32 >= 99);
        assert_eq!(glared.get_pixel(300, 200), plain.get_pixel(300, 200));
        // An occluder over the tag centre hides it.
        r.set_settings(base.clone()).unwrap();
        let occluded = TagInstance {
            occluder: Some(Occluder {
                center_tag_m: [0.0, 0.0],
                radius_m: 0.02,
                reflectance: 0.5,
            }),
            ..tag.clone()
        };
        let hid = r.render(&[occluded]).unwrap().image;
        assert_eq!(hid.get_pixel(160, 120)[0], (0.5f64 * 255.0).round() as u8);
        // Motion blur smooths edges: the steepest step along a row through the tag shrinks
        // (a box blur of length L spreads a step over L pixels).
        r.set_settings(RenderSettings {
            motion_blur: Some(MotionBlur {
                length_px: 6.0,
                angle_rad: 0.3,
            }),
            ..base
        })
        .unwrap();
        let blurred = r.render(std::slice::from_ref(&tag)).unwrap().image;
        let steepest = |img: &GrayImage| -> i32 {
            (100..220)
                .map(|x| {
                    (img.get_pixel(x, 120)[0] as i32 - img.get_pixel(x - 1, 120)[0] as i32).abs()
                })
                .max()
                .unwrap_or(0)
        };
        assert!(
            steepest(&blurred) * 2 < steepest(&plain),
            "{} vs {}",
            steepest(&blurred),
            steepest(&plain)
        );
        assert!(matches!(
            r.render(&[TagInstance { id: 100_000, ..tag }]),
            Err(RenderError::UnknownId { .. })
        ));
    }

    #[test]
    fn floor_i64_matches_the_library_floor() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1e-300,
            2.999_999_999_999_999_6,
            -7.000_000_000_000_001,
            1e300,
            -1e300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            9.3e18,
            -9.3e18,
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        xs.extend((0..10_000).map(|_| rng.gen_range(-300.0..300.0)));
        for x in xs {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
        }
    }
}
