//! The crate's one safe wrapper over the AprilTag C library (3.4.5, through `apriltag-sys`
//! 0.4, vendored and linked statically).
//!
//! This module owns every C object of the detector and is the only place in the crate with
//! `unsafe` code: the detector ([`Detector`], which owns its tag families and frees them after
//! itself), the detections array of one frame (destroyed before [`Detector::detect`] returns),
//! the family code tables ([`TagFamily::layout`], read for the synthetic camera) and
//! AprilTag's own pose estimate ([`estimate_tag_pose_apriltag`]). No raw pointer leaves it.
//!
//! ## Corner order and pixel convention
//! Read from the C source of 3.4.5 (`apriltag.c`, `apriltag_quad_thresh.c`):
//! - **Pixel convention.** Image coordinates are continuous with `(0, 0)` at the top-left
//!   *corner* of the first pixel, so the centre of pixel `(col, row)` is at
//!   `(col + 0.5, row + 0.5)`: the line fit adds `delta = 0.5` to every boundary pixel
//!   (`compute_lfps`), bilinear sampling subtracts it (`value_for_pixel`), and decimated corners
//!   are scaled by the plain factor (`q->p *= quad_decimate`), which is exact only in this
//!   convention. OpenCV puts pixel centres at integers: subtract 0.5 from both coordinates
//!   ([`TagDetection::corners_opencv_px`]) before feeding corners to OpenCV. The testdata's
//!   reference corners (apriltag-photos, visp-realsense) agree with this convention.
//! - **Corner order.** `p0..p3` are the images of the tag-frame points `(-1, 1)`, `(1, 1)`,
//!   `(1, -1)`, `(-1, -1)` under the homography `H`, whose tag frame has x to the right and
//!   y *down* the printed tag (bit row 0 at `y = -1`). So `p0` is the bottom-left corner of the
//!   upright tag, then bottom-right, top-right, top-left: counter-clockwise as seen in the
//!   image. This is also the order of OpenCV's `SOLVEPNP_IPPE_SQUARE` object points
//!   `(-s/2, s/2, 0), (s/2, s/2, 0), (s/2, -s/2, 0), (-s/2, -s/2, 0)`.

#![allow(unsafe_code)]
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]

use crate::config::{check_non_negative, check_range, RangeError, Validate};
use apriltag_sys as sys;
use image::GrayImage;
use nalgebra::{Matrix3, Point2, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ptr::NonNull;
use std::str::FromStr;

/// Errors of the AprilTag wrapper.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AprilTagError {
    /// A family name that the library does not provide.
    #[error(
        "unknown tag family `{name}`: known families are {}",
        TagFamily::known_names()
    )]
    UnknownFamily {
        /// The name as given.
        name: String,
    },
    /// The builder was given no family to detect.
    #[error(
        "no tag family given: add at least one of {}",
        TagFamily::known_names()
    )]
    NoFamilies,
    /// The same family was added twice.
    #[error("tag family `{family}` added twice")]
    DuplicateFamily {
        /// The repeated family.
        family: TagFamily,
    },
    /// More corrected bits were asked for than the decoder supports.
    #[error("family `{family}`: max_hamming = {max_hamming}, expected 0..=3 (3 already needs hundreds of MB)")]
    MaxHammingTooLarge {
        /// The family.
        family: TagFamily,
        /// The requested number of corrected bits.
        max_hamming: u8,
    },
    /// A detector setting is out of range.
    #[error("detector settings: {0}")]
    Settings(#[from] RangeError),
    /// The C library failed to allocate an object.
    #[error("the AprilTag library could not allocate {what}")]
    Allocation {
        /// The object that could not be created.
        what: &'static str,
    },
}

/// The tag families built into AprilTag 3.4.5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum TagFamily {
    /// `tag16h5`: 30 codes, minimum Hamming distance 5.
    #[serde(rename = "tag16h5")]
    Tag16h5,
    /// `tag25h9`: 35 codes, minimum Hamming distance 9.
    #[serde(rename = "tag25h9")]
    Tag25h9,
    /// `tag36h11`: 587 codes, minimum Hamming distance 11 (the paper's family).
    #[serde(rename = "tag36h11")]
    Tag36h11,
    /// `tagCircle21h7`: circular layout, 38 codes.
    #[serde(rename = "tagCircle21h7")]
    TagCircle21h7,
    /// `tagCircle49h12`: circular layout, 65535 codes.
    #[serde(rename = "tagCircle49h12")]
    TagCircle49h12,
    /// `tagCustom48h12`: recursive layout with a hole in the middle, 42211 codes.
    #[serde(rename = "tagCustom48h12")]
    TagCustom48h12,
    /// `tagStandard41h12`: 2115 codes, reversed border.
    #[serde(rename = "tagStandard41h12")]
    TagStandard41h12,
    /// `tagStandard52h13`: 48714 codes, reversed border.
    #[serde(rename = "tagStandard52h13")]
    TagStandard52h13,
}

impl TagFamily {
    /// Every family, in the order of [`TagFamily::known_names`].
    pub const ALL: [TagFamily; 8] = [
        TagFamily::Tag16h5,
        TagFamily::Tag25h9,
        TagFamily::Tag36h11,
        TagFamily::TagCircle21h7,
        TagFamily::TagCircle49h12,
        TagFamily::TagCustom48h12,
        TagFamily::TagStandard41h12,
        TagFamily::TagStandard52h13,
    ];

    /// The library's name of the family, for example `tag36h11`.
    pub fn name(self) -> &'static str {
        match self {
            TagFamily::Tag16h5 => "tag16h5",
            TagFamily::Tag25h9 => "tag25h9",
            TagFamily::Tag36h11 => "tag36h11",
            TagFamily::TagCircle21h7 => "tagCircle21h7",
            TagFamily::TagCircle49h12 => "tagCircle49h12",
            TagFamily::TagCustom48h12 => "tagCustom48h12",
            TagFamily::TagStandard41h12 => "tagStandard41h12",
            TagFamily::TagStandard52h13 => "tagStandard52h13",
        }
    }

    /// The known names, comma-separated, for error messages.
    pub fn known_names() -> String {
        Self::ALL.map(TagFamily::name).join(", ")
    }

    /// Copies the family's code table and bit layout out of the C family.
    ///
    /// # Errors
    /// [`AprilTagError::Allocation`] if the C library cannot create the family.
    pub fn layout(self) -> Result<FamilyLayout, AprilTagError> {
        let handle = FamilyHandle::new(self)?;
        Ok(handle.layout())
    }
}

impl fmt::Display for TagFamily {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TagFamily {
    type Err = AprilTagError;

    /// Parses a library family name (`tag36h11`, ...); case-sensitive, as the library is.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| AprilTagError::UnknownFamily {
                name: s.to_string(),
            })
    }
}

/// A family's code table and bit layout, copied from the C `apriltag_family_t`.
///
/// Bit `i` of a code (counted from the most significant of `nbits`) is the cell at
/// `(bit_x[i], bit_y[i])`, in cells from the top-left of the `width_at_border` square, which
/// starts `(total_width - width_at_border) / 2` cells inside the tag; a set bit is white.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyLayout {
    /// The family.
    pub family: TagFamily,
    /// The codes, one per tag id.
    pub codes: Vec<u64>,
    /// Number of data bits per code.
    pub nbits: u32,
    /// Cell column of each bit, relative to the top-left of the `width_at_border` square
    /// (negative for the outer data bits of the reversed-border families).
    pub bit_x: Vec<i32>,
    /// Cell row of each bit, relative as `bit_x`.
    pub bit_y: Vec<i32>,
    /// Width in cells of the square whose corners the detector reports (the outer edge of the
    /// black border for the classic families).
    pub width_at_border: u32,
    /// Width in cells of the whole tag, including the outer white frame.
    pub total_width: u32,
    /// The border is white inside a black frame (tagStandard, tagCircle families).
    pub reversed_border: bool,
    /// Minimum Hamming distance between two codes.
    pub min_hamming: u32,
}

impl FamilyLayout {
    /// The tag of `id` as a `total_width`-square grid of cells, row-major, `true` for white;
    /// `None` if `id` is not in the family.
    ///
    /// The white frame is the boundary of the square of `width_at_border + 2` cells centred in
    /// the tag (classic families: the outer ring, around the black border) or of
    /// `width_at_border` cells (reversed border: a white ring inside the black outer frame and
    /// the outer data bits). Everything else is black unless it is a set data bit.
    pub fn cells(&self, id: u32) -> Option<Vec<bool>> {
        let code = *self.codes.get(usize::try_from(id).ok()?)?;
        let tw = i64::from(self.total_width);
        let side = i64::from(self.width_at_border) + if self.reversed_border { 0 } else { 2 };
        let lo = (tw - side) / 2;
        let hi = lo + side - 1;
        if tw <= 0 || side > tw || side < 1 || i64::from(self.width_at_border) > tw {
            // Not a layout of the C library (its fields are public): nothing to draw.
            return None;
        }
        let mut cells = vec![false; (tw * tw) as usize];
        for y in lo..=hi {
            for x in lo..=hi {
                if x == lo || x == hi || y == lo || y == hi {
                    cells[(y * tw + x) as usize] = true;
                }
            }
        }
        let border_start = (tw - i64::from(self.width_at_border)) / 2;
        for (i, (&bx, &by)) in self.bit_x.iter().zip(&self.bit_y).enumerate() {
            let shift = i64::from(self.nbits) - 1 - i as i64;
            if !(0..64).contains(&shift) || code & (1u64 << shift) == 0 {
                continue;
            }
            let (x, y) = (border_start + i64::from(bx), border_start + i64::from(by));
            if (0..tw).contains(&x) && (0..tw).contains(&y) {
                cells[(y * tw + x) as usize] = true;
            }
        }
        Some(cells)
    }
}

/// One family to detect and how many bit errors to correct in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilyConfig {
    /// The family.
    pub family: TagFamily,
    /// Maximum number of corrected bits (Hamming distance to the nearest code), 0..=3.
    pub max_hamming: u8,
}

/// Every setting of the detector, with AprilTag's defaults except where noted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorSettings {
    /// Quad detection runs on the image decimated by this factor (1 = full resolution).
    pub quad_decimate: f32,
    /// Gaussian blur (positive) or sharpening (negative) sigma in pixels for quad detection.
    pub quad_sigma: f32,
    /// Worker threads of the detector.
    pub nthreads: u32,
    /// Snap quad edges to strong gradients (useful with decimation).
    pub refine_edges: bool,
    /// Sharpening of the sampled bit values before decoding.
    pub decode_sharpening: f64,
    /// Quads with fewer boundary pixels are rejected.
    pub min_cluster_pixels: u32,
    /// Corner candidates considered when segmenting a boundary into a quad.
    pub max_nmaxima: u32,
    /// Quads with an inner angle closer than this to 0 or pi are rejected, radians.
    pub critical_angle_rad: f64,
    /// Maximum mean squared error of the line fit to a quad side, pixels squared.
    pub max_line_fit_mse: f32,
    /// Minimum brightness difference between the white and black models, grey levels.
    pub min_white_black_diff: u32,
    /// Deglitch the thresholded image (only useful for very noisy images).
    pub deglitch: bool,
    /// Detections with a corner closer than this to the image border are dropped, pixels
    /// (ours, not AprilTag's: a tag cut by the border gives wrong corners). Default 2.
    pub border_margin_px: f64,
    /// Detections with a lower decision margin are dropped (ours; default 0: keep all).
    pub min_decision_margin: f32,
}

impl Default for DetectorSettings {
    fn default() -> Self {
        Self {
            quad_decimate: 2.0,
            quad_sigma: 0.0,
            nthreads: 1,
            refine_edges: true,
            decode_sharpening: 0.25,
            min_cluster_pixels: 5,
            max_nmaxima: 10,
            // AprilTag's default: cos_critical_rad = cos(10 deg).
            critical_angle_rad: 10f64.to_radians(),
            max_line_fit_mse: 10.0,
            min_white_black_diff: 5,
            deglitch: false,
            border_margin_px: 2.0,
            min_decision_margin: 0.0,
        }
    }
}

impl Validate for DetectorSettings {
    fn validate(&self) -> Result<(), RangeError> {
        check_range("quad_decimate", f64::from(self.quad_decimate), 1.0, 16.0)?;
        check_range("quad_sigma", f64::from(self.quad_sigma), -10.0, 10.0)?;
        check_range("nthreads", f64::from(self.nthreads), 1.0, 256.0)?;
        check_range("decode_sharpening", self.decode_sharpening, 0.0, 10.0)?;
        check_range("max_nmaxima", f64::from(self.max_nmaxima), 1.0, 100.0)?;
        check_range("critical_angle_rad", self.critical_angle_rad, 0.0, 1.5)?;
        check_non_negative("max_line_fit_mse", f64::from(self.max_line_fit_mse))?;
        check_range(
            "min_white_black_diff",
            f64::from(self.min_white_black_diff),
            0.0,
            255.0,
        )?;
        check_non_negative("border_margin_px", self.border_margin_px)?;
        check_non_negative("min_decision_margin", f64::from(self.min_decision_margin))?;
        check_range(
            "min_cluster_pixels",
            f64::from(self.min_cluster_pixels),
            0.0,
            1e6,
        )?;
        Ok(())
    }
}

/// One detected tag, copied out of the C detection.
///
/// Pixel coordinates are in AprilTag's convention (see the module docs: `(0, 0)` is the
/// top-left corner of the first pixel).
#[derive(Debug, Clone, PartialEq)]
pub struct TagDetection {
    /// The tag's family.
    pub family: TagFamily,
    /// The tag's id in its family.
    pub id: u32,
    /// Number of corrected bit errors.
    pub hamming: u32,
    /// Mean difference between the bit intensities and the decision threshold.
    pub decision_margin: f32,
    /// The tag centre (image of the tag-frame origin), pixels.
    pub center_px: Point2<f64>,
    /// The corners `p0..p3` in AprilTag's order, pixels.
    pub corners_px: [Point2<f64>; 4],
    /// Homography from tag coordinates (`[-1, 1]` at the corners, y down the tag) to pixels.
    pub homography: Matrix3<f64>,
}

impl TagDetection {
    /// The corners in OpenCV's pixel convention (pixel centres at integers).
    pub fn corners_opencv_px(&self) -> [Point2<f64>; 4] {
        self.corners_px.map(|p| Point2::new(p.x - 0.5, p.y - 0.5))
    }

    /// Moves the detection by `(dx, dy)` pixels, as when mapping a window back to the frame.
    fn translate(&mut self, dx: f64, dy: f64) {
        self.center_px += Vector2::new(dx, dy);
        for p in &mut self.corners_px {
            p.x += dx;
            p.y += dy;
        }
        // H_frame = T(dx, dy) * H_window.
        let shift = Matrix3::new(1.0, 0.0, dx, 0.0, 1.0, dy, 0.0, 0.0, 1.0);
        self.homography = shift * self.homography;
    }

    fn touches_border(&self, width: u32, height: u32, margin_px: f64) -> bool {
        self.corners_px.iter().any(|p| {
            p.x < margin_px
                || p.y < margin_px
                || p.x > f64::from(width) - margin_px
                || p.y > f64::from(height) - margin_px
        })
    }
}

/// A rectangular window of the image, in whole pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegionOfInterest {
    /// Column of the window's first pixel.
    pub x0: u32,
    /// Row of the window's first pixel.
    pub y0: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl RegionOfInterest {
    /// The window of half-size `half_size_px` around a predicted tag centre (AprilTag pixel
    /// convention), clipped to an image of `image_width` x `image_height`; `None` if nothing
    /// of it lies inside the image.
    pub fn around(
        center_px: Point2<f64>,
        half_size_px: f64,
        image_width: u32,
        image_height: u32,
    ) -> Option<Self> {
        if !(center_px.x.is_finite() && center_px.y.is_finite() && half_size_px.is_finite()) {
            return None;
        }
        let clip = |v: f64, hi: u32| v.floor().clamp(0.0, f64::from(hi)) as u32;
        let x0 = clip(center_px.x - half_size_px, image_width);
        let y0 = clip(center_px.y - half_size_px, image_height);
        let x1 = clip(center_px.x + half_size_px, image_width);
        let y1 = clip(center_px.y + half_size_px, image_height);
        (x1 > x0 && y1 > y0).then_some(Self {
            x0,
            y0,
            width: x1 - x0,
            height: y1 - y0,
        })
    }
}

/// Builds a [`Detector`]: families with their corrected bits, and settings.
#[derive(Debug, Clone, Default)]
pub struct DetectorBuilder {
    families: Vec<FamilyConfig>,
    settings: DetectorSettings,
}

impl DetectorBuilder {
    /// A builder with no family and default settings.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a family, correcting up to `max_hamming` bits (AprilTag's default is 2).
    pub fn family(mut self, family: TagFamily, max_hamming: u8) -> Self {
        self.families.push(FamilyConfig {
            family,
            max_hamming,
        });
        self
    }

    /// Adds a family by its library name.
    ///
    /// # Errors
    /// [`AprilTagError::UnknownFamily`] (listing the known names) for an unknown name.
    pub fn family_named(self, name: &str, max_hamming: u8) -> Result<Self, AprilTagError> {
        Ok(self.family(name.parse()?, max_hamming))
    }

    /// Replaces the settings.
    pub fn settings(mut self, settings: DetectorSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Creates the detector and its families.
    ///
    /// # Errors
    /// [`AprilTagError::NoFamilies`], [`AprilTagError::DuplicateFamily`],
    /// [`AprilTagError::MaxHammingTooLarge`], [`AprilTagError::Settings`] or
    /// [`AprilTagError::Allocation`].
    pub fn build(self) -> Result<Detector, AprilTagError> {
        if self.families.is_empty() {
            return Err(AprilTagError::NoFamilies);
        }
        self.settings.validate()?;
        for (i, config) in self.families.iter().enumerate() {
            if config.max_hamming > 3 {
                return Err(AprilTagError::MaxHammingTooLarge {
                    family: config.family,
                    max_hamming: config.max_hamming,
                });
            }
            if self.families[..i].iter().any(|c| c.family == config.family) {
                return Err(AprilTagError::DuplicateFamily {
                    family: config.family,
                });
            }
        }
        let raw = RawDetector::new()?;
        let mut detector = Detector {
            raw,
            families: Vec::with_capacity(self.families.len()),
            settings: self.settings,
        };
        for config in &self.families {
            let handle = FamilyHandle::new(config.family)?;
            // SAFETY: both pointers are valid (created above and owned by `detector`); the
            // family is registered with this one detector only and outlives it, because
            // `Detector::raw` is declared (and so dropped) before `Detector::families`.
            unsafe {
                sys::apriltag_detector_add_family_bits(
                    detector.raw.ptr.as_ptr(),
                    handle.ptr.as_ptr(),
                    i32::from(config.max_hamming),
                );
            }
            detector.families.push(handle);
        }
        detector.apply_settings();
        Ok(detector)
    }
}

/// Owns a C `apriltag_detector_t`.
struct RawDetector {
    ptr: NonNull<sys::apriltag_detector_t>,
}

impl RawDetector {
    fn new() -> Result<Self, AprilTagError> {
        // SAFETY: apriltag_detector_create takes no input and returns a new heap object or
        // null (checked below).
        let ptr = unsafe { sys::apriltag_detector_create() };
        NonNull::new(ptr)
            .map(|ptr| Self { ptr })
            .ok_or(AprilTagError::Allocation {
                what: "the detector",
            })
    }
}

impl Drop for RawDetector {
    fn drop(&mut self) {
        // SAFETY: the pointer came from apriltag_detector_create and is destroyed once, here.
        // It unregisters (but does not free) the families, which are still alive: they are
        // dropped after this field.
        unsafe { sys::apriltag_detector_destroy(self.ptr.as_ptr()) }
    }
}

/// Owns a C `apriltag_family_t`.
struct FamilyHandle {
    family: TagFamily,
    ptr: NonNull<sys::apriltag_family_t>,
}

impl FamilyHandle {
    fn new(family: TagFamily) -> Result<Self, AprilTagError> {
        // SAFETY: the create functions take no input and return a new heap object or null
        // (checked below).
        let ptr = unsafe {
            match family {
                TagFamily::Tag16h5 => sys::tag16h5_create(),
                TagFamily::Tag25h9 => sys::tag25h9_create(),
                TagFamily::Tag36h11 => sys::tag36h11_create(),
                TagFamily::TagCircle21h7 => sys::tagCircle21h7_create(),
                TagFamily::TagCircle49h12 => sys::tagCircle49h12_create(),
                TagFamily::TagCustom48h12 => sys::tagCustom48h12_create(),
                TagFamily::TagStandard41h12 => sys::tagStandard41h12_create(),
                TagFamily::TagStandard52h13 => sys::tagStandard52h13_create(),
            }
        };
        NonNull::new(ptr)
            .map(|ptr| Self { family, ptr })
            .ok_or(AprilTagError::Allocation {
                what: "a tag family",
            })
    }

    fn layout(&self) -> FamilyLayout {
        // SAFETY: the family is alive (owned by self) and the create function filled
        // `codes` with `ncodes` entries and `bit_x`/`bit_y` with `nbits` entries each; the
        // slices are copied before self can be dropped.
        unsafe {
            let fam = self.ptr.as_ref();
            // The C code stores negative bit positions (outer bits of the reversed-border
            // families) in uint32_t and relies on unsigned wrap-around when it adds the border
            // offset; reinterpreting the bits as i32 recovers the signed position.
            let copy_i32 = |p: *const u32, n: u32| -> Vec<i32> {
                if p.is_null() {
                    Vec::new()
                } else {
                    std::slice::from_raw_parts(p, n as usize)
                        .iter()
                        .map(|&v| v as i32)
                        .collect()
                }
            };
            let codes = if fam.codes.is_null() {
                Vec::new()
            } else {
                std::slice::from_raw_parts(fam.codes, fam.ncodes as usize).to_vec()
            };
            FamilyLayout {
                family: self.family,
                codes,
                nbits: fam.nbits,
                bit_x: copy_i32(fam.bit_x, fam.nbits),
                bit_y: copy_i32(fam.bit_y, fam.nbits),
                width_at_border: u32::try_from(fam.width_at_border).unwrap_or(0),
                total_width: u32::try_from(fam.total_width).unwrap_or(0),
                reversed_border: fam.reversed_border,
                min_hamming: fam.h,
            }
        }
    }
}

impl Drop for FamilyHandle {
    fn drop(&mut self) {
        let ptr = self.ptr.as_ptr();
        // SAFETY: the pointer came from the matching create function, no detector refers to
        // it any more (the owning detector is destroyed first), and it is destroyed once.
        unsafe {
            match self.family {
                TagFamily::Tag16h5 => sys::tag16h5_destroy(ptr),
                TagFamily::Tag25h9 => sys::tag25h9_destroy(ptr),
                TagFamily::Tag36h11 => sys::tag36h11_destroy(ptr),
                TagFamily::TagCircle21h7 => sys::tagCircle21h7_destroy(ptr),
                TagFamily::TagCircle49h12 => sys::tagCircle49h12_destroy(ptr),
                TagFamily::TagCustom48h12 => sys::tagCustom48h12_destroy(ptr),
                TagFamily::TagStandard41h12 => sys::tagStandard41h12_destroy(ptr),
                TagFamily::TagStandard52h13 => sys::tagStandard52h13_destroy(ptr),
            }
        }
    }
}

/// Owns the C array of one frame's detections; destroys the array and its detections.
struct DetectionArray {
    ptr: NonNull<sys::zarray_t>,
}

impl Drop for DetectionArray {
    fn drop(&mut self) {
        // SAFETY: the array came from apriltag_detector_detect and is destroyed once, here,
        // together with the detections it holds; nothing refers to them any more (their
        // fields were copied out).
        unsafe { sys::apriltag_detections_destroy(self.ptr.as_ptr()) }
    }
}

/// An AprilTag detector with its own tag families.
///
/// Field order matters: `raw` is dropped before `families`, so the C detector is destroyed
/// while the families it refers to are still alive, and the families are freed after it.
pub struct Detector {
    raw: RawDetector,
    families: Vec<FamilyHandle>,
    settings: DetectorSettings,
}

// SAFETY: the detector exclusively owns its C objects (detector, families, worker pool); the
// C library keeps no thread-local state, so moving the whole detector to another thread is
// sound. It is not Sync: `detect` needs `&mut self`.
unsafe impl Send for Detector {}

impl fmt::Debug for Detector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Detector")
            .field("families", &self.families())
            .field("settings", &self.settings)
            .finish()
    }
}

impl Detector {
    /// The settings in use.
    pub fn settings(&self) -> &DetectorSettings {
        &self.settings
    }

    /// The families detected.
    pub fn families(&self) -> Vec<TagFamily> {
        self.families.iter().map(|h| h.family).collect()
    }

    /// Replaces the settings (families stay).
    ///
    /// # Errors
    /// [`AprilTagError::Settings`] if a setting is out of range; the old settings then stay.
    pub fn set_settings(&mut self, settings: DetectorSettings) -> Result<(), AprilTagError> {
        settings.validate()?;
        self.settings = settings;
        self.apply_settings();
        Ok(())
    }

    fn apply_settings(&mut self) {
        let s = &self.settings;
        // SAFETY: the detector is alive and exclusively borrowed; these are its plain
        // user-configurable fields, read by the C code only inside apriltag_detector_detect.
        let td = unsafe { self.raw.ptr.as_mut() };
        td.quad_decimate = s.quad_decimate;
        td.quad_sigma = s.quad_sigma;
        td.nthreads = i32::try_from(s.nthreads).unwrap_or(1);
        td.refine_edges = s.refine_edges;
        td.decode_sharpening = s.decode_sharpening;
        td.qtp.min_cluster_pixels = i32::try_from(s.min_cluster_pixels).unwrap_or(i32::MAX);
        td.qtp.max_nmaxima = i32::try_from(s.max_nmaxima).unwrap_or(10);
        td.qtp.critical_rad = s.critical_angle_rad as f32;
        td.qtp.cos_critical_rad = s.critical_angle_rad.cos() as f32;
        td.qtp.max_line_fit_mse = s.max_line_fit_mse;
        td.qtp.min_white_black_diff = i32::try_from(s.min_white_black_diff).unwrap_or(5);
        td.qtp.deglitch = i32::from(s.deglitch);
    }

    /// Detects tags in a grey image. The image buffer is lent to the C detector without a
    /// copy, except when the settings make the C code blur or sharpen the input in place
    /// (`quad_sigma != 0` at `quad_decimate = 1`): it then works on a private copy.
    ///
    /// Detections with a corner within `border_margin_px` of the image border, or with a
    /// decision margin below `min_decision_margin`, are dropped. Images too small to hold a
    /// tag (under 8 pixels per side after decimation) give no detections.
    pub fn detect(&mut self, image: &GrayImage) -> Vec<TagDetection> {
        let (width, height) = image.dimensions();
        let mut detections = self.detect_raw(image.as_raw(), width, height);
        let s = &self.settings;
        detections.retain(|d| {
            d.decision_margin >= s.min_decision_margin
                && !d.touches_border(width, height, s.border_margin_px)
        });
        detections
    }

    /// Detects tags only inside `roi` (clipped to the image) and maps the results back to
    /// frame pixels. The border margin applies to the window's border, since a tag cut by the
    /// window is as incomplete as one cut by the frame.
    ///
    /// The window's origin is moved up and left to a multiple of the detector's threshold
    /// tile (4 pixels of the decimated image: [`Detector::roi_alignment_px`]), so the local
    /// thresholds are computed on the same tiles as in the full frame: a tag well inside the
    /// window (more than about 12 tiles' pixels from its edges) then gets exactly the
    /// full-frame corners.
    pub fn detect_roi(&mut self, image: &GrayImage, roi: &RegionOfInterest) -> Vec<TagDetection> {
        let (width, height) = image.dimensions();
        if roi.x0 >= width || roi.y0 >= height {
            return Vec::new();
        }
        let align = self.roi_alignment_px();
        let x0 = roi.x0 - roi.x0 % align;
        let y0 = roi.y0 - roi.y0 % align;
        let w = roi.width.saturating_add(roi.x0 - x0).min(width - x0);
        let h = roi.height.saturating_add(roi.y0 - y0).min(height - y0);
        let window = crop(image, x0, y0, w, h);
        let mut detections = self.detect(&window);
        for d in &mut detections {
            d.translate(f64::from(x0), f64::from(y0));
        }
        detections
    }

    /// The pixel multiple that [`Detector::detect_roi`] aligns windows to: four decimated
    /// pixels (the C threshold's tile size), where a decimated pixel is `floor(quad_decimate)`
    /// pixels, or 1.5 pixels for AprilTag's special 1.5 factor (blocks of 3 into 2).
    pub fn roi_alignment_px(&self) -> u32 {
        let d = self.settings.quad_decimate;
        if d == 1.5 {
            6
        } else {
            4 * (d.floor().max(1.0) as u32)
        }
    }

    fn detect_raw(&mut self, pixels: &[u8], width: u32, height: u32) -> Vec<TagDetection> {
        let decimate = f64::from(self.settings.quad_decimate.max(1.0));
        if f64::from(width) / decimate < 8.0 || f64::from(height) / decimate < 8.0 {
            return Vec::new();
        }
        let (Ok(w), Ok(h)) = (i32::try_from(width), i32::try_from(height)) else {
            return Vec::new();
        };
        if pixels.len() != width as usize * height as usize {
            // A GrayImage always holds exactly width * height bytes; anything else is not a
            // buffer the C code may read.
            return Vec::new();
        }
        // The C detector blurs its input in place when quad_sigma != 0 and it does not
        // decimate first (apriltag_detector_detect, "Step 1"): give it a private copy then,
        // since the caller's image is only borrowed immutably.
        let in_place_filter = self.settings.quad_decimate <= 1.0 && self.settings.quad_sigma != 0.0;
        let mut private;
        let buf: *mut u8 = if in_place_filter {
            private = pixels.to_vec();
            private.as_mut_ptr()
        } else {
            // Not written through: without the in-place filter the C code only reads the
            // input image (decimation and sampling read it; every other buffer is its own).
            pixels.as_ptr().cast_mut()
        };
        let mut im = sys::image_u8_t {
            width: w,
            height: h,
            stride: w,
            buf,
        };
        // SAFETY: the detector and its families are alive; `im` describes a buffer of
        // exactly width * height bytes with stride = width (checked above) that outlives the
        // call; the C code writes to it only in the case where it is our private copy.
        let array = unsafe { sys::apriltag_detector_detect(self.raw.ptr.as_ptr(), &mut im) };
        let Some(ptr) = NonNull::new(array) else {
            return Vec::new();
        };
        let array = DetectionArray { ptr };
        // SAFETY: the array is alive until `array` drops at the end of this function.
        let zarray = unsafe { array.ptr.as_ref() };
        let count = usize::try_from(zarray.size).unwrap_or(0);
        if zarray.data.is_null()
            || count == 0
            || zarray.el_sz != std::mem::size_of::<*mut sys::apriltag_detection_t>()
        {
            return Vec::new();
        }
        // SAFETY: a detections zarray holds `size` elements of type apriltag_detection_t*
        // (element size checked above), contiguous at `data`.
        let elements = unsafe {
            std::slice::from_raw_parts(
                zarray.data.cast::<*const sys::apriltag_detection_t>(),
                count,
            )
        };
        let mut out = Vec::with_capacity(count);
        for &det_ptr in elements {
            // SAFETY: every element is a valid detection owned by the array, alive until
            // `array` drops; it is only read here.
            let Some(det) = (unsafe { det_ptr.as_ref() }) else {
                continue;
            };
            let Some(family) = self
                .families
                .iter()
                .find(|h| std::ptr::eq(h.ptr.as_ptr(), det.family))
                .map(|h| h.family)
            else {
                continue;
            };
            // SAFETY: det.H is null or a valid matrix owned by the detection.
            let Some(homography) = (unsafe { matd_to_matrix3(det.H) }) else {
                continue;
            };
            out.push(TagDetection {
                family,
                id: u32::try_from(det.id).unwrap_or(u32::MAX),
                hamming: u32::try_from(det.hamming).unwrap_or(u32::MAX),
                decision_margin: det.decision_margin,
                center_px: Point2::new(det.c[0], det.c[1]),
                corners_px: det.p.map(|p| Point2::new(p[0], p[1])),
                homography,
            });
        }
        drop(array);
        out
    }
}

/// Copies a 3x3 `matd_t` into a nalgebra matrix.
///
/// # Safety
/// `m` is null or points to a valid `matd_t` whose `data` holds `nrows * ncols` doubles.
unsafe fn matd_to_matrix3(m: *const sys::matd_t) -> Option<Matrix3<f64>> {
    // SAFETY: guaranteed by the caller.
    let m = unsafe { m.as_ref() }?;
    if m.nrows != 3 || m.ncols != 3 || m.data.is_null() {
        return None;
    }
    // SAFETY: a 3x3 matd holds 9 doubles, row-major (matd.h, MATD_EL).
    let data = unsafe { std::slice::from_raw_parts(m.data, 9) };
    Some(Matrix3::from_row_slice(data))
}

/// Copies a `rows` x 1 or 3x3 `matd_t` (row-major) into a vector of its entries.
///
/// # Safety
/// `m` is null or points to a valid `matd_t` whose `data` holds `nrows * ncols` doubles.
unsafe fn matd_entries(m: *const sys::matd_t) -> Option<Vec<f64>> {
    // SAFETY: guaranteed by the caller.
    let m = unsafe { m.as_ref() }?;
    if m.data.is_null() {
        return None;
    }
    let n = m.nrows as usize * m.ncols as usize;
    // SAFETY: the matrix holds nrows * ncols doubles.
    Some(unsafe { std::slice::from_raw_parts(m.data, n) }.to_vec())
}

/// Owns a `matd_t` created by the C library.
struct Matd {
    ptr: NonNull<sys::matd_t>,
}

impl Matd {
    /// Takes ownership of `ptr` if non-null.
    fn from_raw(ptr: *mut sys::matd_t) -> Option<Self> {
        NonNull::new(ptr).map(|ptr| Self { ptr })
    }
}

impl Drop for Matd {
    fn drop(&mut self) {
        // SAFETY: the matrix was created by the C library, is owned by self, freed once.
        unsafe { sys::matd_destroy(self.ptr.as_ptr()) }
    }
}

/// A pose from AprilTag's own estimator: `p_cam = rotation * p_tag + translation_m`, with the
/// AprilTag tag frame (x right, y down the tag, z into it) and camera frame (x right, y down,
/// z forward).
#[derive(Debug, Clone, PartialEq)]
pub struct AprilTagPose {
    /// `R_cam_tag`.
    pub rotation: Matrix3<f64>,
    /// Tag centre in the camera frame, metres.
    pub translation_m: Vector3<f64>,
    /// AprilTag's object-space error of the pose.
    pub object_space_error: f64,
}

/// Camera intrinsics in AprilTag's pixel convention, as `estimate_tag_pose` expects them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AprilTagIntrinsics {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x in AprilTag's convention (OpenCV's cx + 0.5), pixels.
    pub cx: f64,
    /// Principal point y in AprilTag's convention (OpenCV's cy + 0.5), pixels.
    pub cy: f64,
}

/// AprilTag's own pose estimate of a detection (homography initialisation, orthogonal
/// iteration, second local minimum): both candidate poses, best (lowest object-space error)
/// first; the second is absent when the C code finds none.
///
/// The corners must be undistorted already (AprilTag's estimator knows no distortion).
///
/// # Errors
/// [`AprilTagError::Allocation`] if the C library cannot allocate the homography.
pub fn estimate_tag_pose_apriltag(
    detection: &TagDetection,
    tag_size_m: f64,
    intrinsics: &AprilTagIntrinsics,
    iterations: u32,
) -> Result<Vec<AprilTagPose>, AprilTagError> {
    // SAFETY: matd_create allocates a zeroed 3x3 matrix or returns null (checked).
    let h = Matd::from_raw(unsafe { sys::matd_create(3, 3) })
        .ok_or(AprilTagError::Allocation { what: "a matrix" })?;
    // SAFETY: `h` is a valid 3x3 matrix with 9 doubles, row-major, owned here.
    unsafe {
        let data = std::slice::from_raw_parts_mut(h.ptr.as_ref().data, 9);
        for r in 0..3 {
            for c in 0..3 {
                data[r * 3 + c] = detection.homography[(r, c)];
            }
        }
    }
    let mut det = sys::apriltag_detection_t {
        family: std::ptr::null_mut(),
        id: i32::try_from(detection.id).unwrap_or(0),
        hamming: i32::try_from(detection.hamming).unwrap_or(0),
        decision_margin: detection.decision_margin,
        H: h.ptr.as_ptr(),
        c: [detection.center_px.x, detection.center_px.y],
        p: detection.corners_px.map(|p| [p.x, p.y]),
    };
    let mut info = sys::apriltag_detection_info_t {
        det: &mut det,
        tagsize: tag_size_m,
        fx: intrinsics.fx,
        fy: intrinsics.fy,
        cx: intrinsics.cx,
        cy: intrinsics.cy,
    };
    let mut err1 = f64::NAN;
    let mut err2 = f64::NAN;
    let mut pose1 = sys::apriltag_pose_t {
        R: std::ptr::null_mut(),
        t: std::ptr::null_mut(),
    };
    let mut pose2 = pose1;
    let n_iters = i32::try_from(iterations.max(1)).unwrap_or(50);
    // SAFETY: `info` points at a detection whose H (owned by `h`) and corners are valid for
    // the call; the estimator reads only det->H and det->p and writes newly allocated
    // matrices (or leaves null) into the pose structs, which are taken over right after.
    unsafe {
        sys::estimate_tag_pose_orthogonal_iteration(
            &mut info, &mut err1, &mut pose1, &mut err2, &mut pose2, n_iters,
        );
    }
    let mut poses = Vec::with_capacity(2);
    for (pose, err) in [(pose1, err1), (pose2, err2)] {
        let r = Matd::from_raw(pose.R);
        let t = Matd::from_raw(pose.t);
        let (Some(r), Some(t)) = (r, t) else {
            continue;
        };
        // SAFETY: both matrices were just allocated by the estimator and are owned here.
        let (rot, trans) = unsafe {
            (
                matd_to_matrix3(r.ptr.as_ptr()),
                matd_entries(t.ptr.as_ptr()),
            )
        };
        if let (Some(rotation), Some(trans)) = (rot, trans) {
            if trans.len() == 3 && err.is_finite() {
                poses.push(AprilTagPose {
                    rotation,
                    translation_m: Vector3::new(trans[0], trans[1], trans[2]),
                    object_space_error: err,
                });
            }
        }
    }
    poses.sort_by(|a, b| a.object_space_error.total_cmp(&b.object_space_error));
    Ok(poses)
}

/// The `w` x `h` window of `image` at `(x0, y0)` (inside the image), copied a row at a time.
fn crop(image: &GrayImage, x0: u32, y0: u32, w: u32, h: u32) -> GrayImage {
    let stride = image.width() as usize;
    let (x0, y0, w) = (x0 as usize, y0 as usize, w as usize);
    let mut pixels = Vec::with_capacity(w * h as usize);
    for row in image
        .as_raw()
        .chunks_exact(stride)
        .skip(y0)
        .take(h as usize)
    {
        pixels.extend_from_slice(&row[x0..x0 + w]);
    }
    GrayImage::from_raw(w as u32, h, pixels).unwrap_or_default()
}

/// The tag image drawn by the C library's own `apriltag_to_image`, one byte per cell (0 or
/// 255): the independent reference for [`FamilyLayout::cells`].
#[cfg(test)]
fn reference_tag_image(family: TagFamily, id: u32) -> Option<Vec<u8>> {
    let handle = FamilyHandle::new(family).ok()?;
    // SAFETY: the family is alive; ncodes is a plain field.
    let ncodes = unsafe { handle.ptr.as_ref().ncodes };
    if id >= ncodes {
        return None;
    }
    // SAFETY: the family is valid and id < ncodes (its assertion holds); the returned image
    // is copied and destroyed below.
    let im = unsafe { sys::apriltag_to_image(handle.ptr.as_ptr(), id) };
    // SAFETY: `im` is null or a valid image with height rows of stride bytes.
    unsafe {
        let img = im.as_ref()?;
        let mut out = Vec::with_capacity((img.width * img.height) as usize);
        for y in 0..img.height {
            let row = std::slice::from_raw_parts(
                img.buf.add((y * img.stride) as usize),
                img.width as usize,
            );
            out.extend_from_slice(row);
        }
        sys::image_u8_destroy(im);
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crop_copies_the_window_the_image_crate_cuts() {
        let image = GrayImage::from_fn(37, 23, |x, y| image::Luma([(x * 7 + y * 13) as u8]));
        for (x0, y0, w, h) in [
            (0, 0, 37, 23),
            (5, 3, 12, 9),
            (36, 22, 1, 1),
            (10, 0, 27, 23),
        ] {
            let expected = image::imageops::crop_imm(&image, x0, y0, w, h).to_image();
            assert_eq!(crop(&image, x0, y0, w, h), expected, "({x0}, {y0}) {w}x{h}");
        }
    }

    #[test]
    fn cells_match_the_c_library_drawing_for_every_family() {
        for family in TagFamily::ALL {
            let layout = family.layout().unwrap();
            let n = layout.codes.len() as u32;
            for id in [0, 1, n / 2, n - 1] {
                let ours: Vec<u8> = layout
                    .cells(id)
                    .unwrap()
                    .iter()
                    .map(|&w| if w { 255 } else { 0 })
                    .collect();
                let theirs = reference_tag_image(family, id).unwrap();
                assert_eq!(ours, theirs, "{family} id {id}");
            }
            assert!(layout.cells(n).is_none());
        }
    }

    #[test]
    fn family_names_round_trip_and_unknown_lists_known() {
        for f in TagFamily::ALL {
            assert_eq!(f.name().parse::<TagFamily>(), Ok(f));
        }
        let err = "tag36h12".parse::<TagFamily>().unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("tag36h12"), "{msg}");
        for f in TagFamily::ALL {
            assert!(msg.contains(f.name()), "{msg} lacks {f}");
        }
    }

    #[test]
    fn builder_rejects_empty_duplicate_and_too_many_bits() {
        assert_eq!(
            DetectorBuilder::new().build().unwrap_err(),
            AprilTagError::NoFamilies
        );
        let dup = DetectorBuilder::new()
            .family(TagFamily::Tag36h11, 2)
            .family(TagFamily::Tag36h11, 1)
            .build()
            .unwrap_err();
        assert_eq!(
            dup,
            AprilTagError::DuplicateFamily {
                family: TagFamily::Tag36h11
            }
        );
        let bits = DetectorBuilder::new()
            .family(TagFamily::Tag16h5, 4)
            .build()
            .unwrap_err();
        assert!(matches!(
            bits,
            AprilTagError::MaxHammingTooLarge { max_hamming: 4, .. }
        ));
        let unknown = DetectorBuilder::new()
            .family_named("tag99h1", 2)
            .unwrap_err();
        assert!(unknown.to_string().contains("tagStandard41h12"));
    }

    #[test]
    fn settings_out_of_range_name_the_field() {
        let settings = DetectorSettings {
            quad_decimate: 0.5,
            ..Default::default()
        };
        let err = DetectorBuilder::new()
            .family(TagFamily::Tag36h11, 2)
            .settings(settings)
            .build()
            .unwrap_err();
        match err {
            AprilTagError::Settings(e) => assert_eq!(e.field, "quad_decimate"),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn layouts_match_the_published_family_sizes() {
        // (family, ncodes, nbits, min Hamming, total width) from the AprilTag 3 family table.
        let expected = [
            (TagFamily::Tag16h5, 30, 16, 5, 8),
            (TagFamily::Tag25h9, 35, 25, 9, 9),
            (TagFamily::Tag36h11, 587, 36, 11, 10),
            (TagFamily::TagStandard41h12, 2115, 41, 12, 9),
        ];
        for (family, ncodes, nbits, h, total) in expected {
            let layout = family.layout().unwrap();
            assert_eq!(layout.codes.len(), ncodes, "{family}");
            assert_eq!(layout.nbits, nbits, "{family}");
            assert_eq!(layout.min_hamming, h, "{family}");
            assert_eq!(layout.total_width, total, "{family}");
            assert_eq!(layout.bit_x.len(), nbits as usize);
        }
    }

    #[test]
    fn tiny_and_blank_images_give_no_detections() {
        let mut detector = DetectorBuilder::new()
            .family(TagFamily::Tag36h11, 2)
            .build()
            .unwrap();
        for (w, h) in [(0, 0), (1, 1), (0, 100), (15, 400), (64, 64)] {
            let img = GrayImage::new(w, h);
            assert!(detector.detect(&img).is_empty(), "{w}x{h}");
        }
    }

    #[test]
    fn roi_is_clipped_to_the_image() {
        let roi = RegionOfInterest::around(Point2::new(5.0, 95.0), 20.0, 100, 100).unwrap();
        assert_eq!(
            roi,
            RegionOfInterest {
                x0: 0,
                y0: 75,
                width: 25,
                height: 25
            }
        );
        assert!(RegionOfInterest::around(Point2::new(-50.0, 10.0), 20.0, 100, 100).is_none());
        assert!(RegionOfInterest::around(Point2::new(f64::NAN, 10.0), 20.0, 100, 100).is_none());
    }
}
