//! Video files read through OpenCV's `videoio`, with a sidecar YAML
//! ([`super::SidecarYaml`]) giving the tags, the camera (`sensor`: intrinsics, `T_BS`, rate)
//! and the time of the first frame (`start_time_ns`).
//!
//! Frame `i` is stamped `start_time_ns + round(i * 1e9 / rate_hz)` with the sidecar's rate
//! (a container's own rate is often rounded, and the recording's rate is what the camera
//! ran at). Colour frames become grey with the Rec. 709 weights, as PNG and JPEG frames do. A
//! frame that fails to decode mid-file ends the stream with one [`Skip`].

use super::{
    Dataset, DatasetError, FrameItem, Payload, RawFrame, SidecarYaml, Skip, SkipReason, TimeOrder,
};
use image::GrayImage;
use opencv::core::{Mat, MatTraitConst, MatTraitConstManual};
use opencv::videoio::{VideoCapture, VideoCaptureTrait, VideoCaptureTraitConst, CAP_ANY};
use std::path::Path;

/// Opens a video.
///
/// # Errors
/// [`DatasetError`] for a missing or bad sidecar (it must have `sensor`), or a file OpenCV
/// cannot open as a video.
pub fn open(path: &Path) -> Result<Dataset, DatasetError> {
    let side = SidecarYaml::load_for(path)?;
    let side_path = SidecarYaml::path_for(path);
    let sensor = side.sensor.clone().ok_or_else(|| DatasetError::Invalid {
        file: side_path.clone(),
        field: "sensor".into(),
        message: "a video needs the camera: add `sensor` with the fields of cam0/sensor.yaml"
            .into(),
    })?;
    let (camera, mount) = sensor.to_camera(&side_path)?;
    let name = path.to_string_lossy().into_owned();
    let cannot_open = |detail: String| DatasetError::Io {
        file: path.to_path_buf(),
        message: format!("OpenCV cannot open it as a video ({detail}); is it a video file?"),
    };
    let capture = VideoCapture::from_file(&name, CAP_ANY).map_err(|e| cannot_open(e.message))?;
    if !capture.is_opened().unwrap_or(false) {
        return Err(cannot_open("no backend reads it".into()));
    }
    let count = capture
        .get(opencv::videoio::CAP_PROP_FRAME_COUNT)
        .ok()
        .filter(|c| c.is_finite() && *c >= 1.0)
        .map(|c| c as usize);
    let frames = VideoFrames {
        capture,
        index: 0,
        start_ns: side.start_time_ns,
        period_ns: 1e9 / sensor.rate_hz,
        done: false,
    };
    Ok(Dataset {
        path: path.to_path_buf(),
        kind: "video",
        camera,
        mount,
        rate_hz: Some(sensor.rate_hz),
        spec: side.spec(),
        expected_entries: count,
        frames: Box::new(TimeOrder::new(frames)),
    })
}

struct VideoFrames {
    capture: VideoCapture,
    index: usize,
    start_ns: u64,
    period_ns: f64,
    done: bool,
}

impl VideoFrames {
    fn skip(&mut self, detail: String) -> FrameItem {
        self.done = true;
        FrameItem::Skip(Skip {
            index: Some(self.index),
            timestamp_ns: None,
            place: format!("video frame {}", self.index),
            reason: SkipReason::CorruptImage,
            detail,
        })
    }
}

/// A `Mat` of 8-bit pixels (1, 3 or 4 channels, BGR order) as grey.
fn mat_to_gray(mat: &Mat) -> Result<GrayImage, String> {
    let (w, h) = (mat.cols(), mat.rows());
    let channels = mat.channels() as usize;
    if mat.depth() != opencv::core::CV_8U || !matches!(channels, 1 | 3 | 4) {
        return Err(format!(
            "unsupported pixel type {} with {channels} channels",
            mat.typ()
        ));
    }
    let data = mat.data_bytes().map_err(|e| e.message)?;
    let gray: Vec<u8> = if channels == 1 {
        data.to_vec()
    } else {
        data.chunks_exact(channels)
            .map(|p| {
                let l = (2126 * u32::from(p[2]) + 7152 * u32::from(p[1]) + 722 * u32::from(p[0]))
                    / 10_000;
                l.min(255) as u8
            })
            .collect()
    };
    let (w, h) = (u32::try_from(w).unwrap_or(0), u32::try_from(h).unwrap_or(0));
    GrayImage::from_raw(w, h, gray).ok_or_else(|| "frame buffer size mismatch".into())
}

impl Iterator for VideoFrames {
    type Item = FrameItem;

    fn next(&mut self) -> Option<FrameItem> {
        if self.done {
            return None;
        }
        let mut mat = Mat::default();
        match self.capture.read(&mut mat) {
            Ok(true) if !mat.empty() => {}
            Ok(_) => {
                self.done = true;
                return None;
            }
            Err(e) => {
                return Some(self.skip(format!("cannot decode the frame: {}", e.message)));
            }
        }
        let item = match mat_to_gray(&mat) {
            Ok(image) => {
                let t = self.start_ns + (self.index as f64 * self.period_ns).round() as u64;
                FrameItem::Frame(RawFrame {
                    index: self.index,
                    timestamp_ns: t,
                    place: format!("video frame {}", self.index),
                    payload: Payload::Decoded(image),
                    truth: None,
                })
            }
            Err(detail) => return Some(self.skip(detail)),
        };
        self.index += 1;
        Some(item)
    }
}
