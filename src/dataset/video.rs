//! Video files read through OpenCV's `videoio`, with a sidecar YAML
//! ([`super::SidecarYaml`]) giving the tags, the camera (`sensor`: intrinsics, `T_BS`, rate)
//! and the time of the first frame (`start_time_ns`).
//!
//! A frame is stamped `start_time_ns` plus its presentation time in the container (so
//! `start_time_ns` is the time of presentation time zero, the first frame's in almost every
//! file); a frame without one is stamped a period after the previous frame. Every frame the
//! container holds is accounted for: a frame OpenCV cannot decode is passed over by the
//! decoder, and the next frame's presentation time shows the gap, which becomes one
//! [`Skip`] per frame missing; a video that stops decoding before the frame count its
//! container lists gives a skip for each frame not read. Colour frames become grey with the
//! Rec. 709 weights, as PNG and JPEG frames do.

use super::{
    Dataset, DatasetError, FrameItem, OpenOptions, Payload, RawFrame, SidecarYaml, Skip,
    SkipReason, TimeOrder,
};
use image::GrayImage;
use opencv::core::{Mat, MatTraitConst, MatTraitConstManual};
use opencv::videoio::{VideoCapture, VideoCaptureTrait, VideoCaptureTraitConst, CAP_ANY};
use std::collections::VecDeque;
use std::path::Path;

/// Opens a video.
///
/// # Errors
/// [`DatasetError`] for a missing or bad sidecar (it must have `sensor`), or a file OpenCV
/// cannot open as a video.
pub fn open(path: &Path, options: &OpenOptions) -> Result<Dataset, DatasetError> {
    let side = SidecarYaml::load_or(path, options.tag.as_ref())?;
    let side_path = SidecarYaml::path_for(path);
    let sensor = side.sensor.clone().ok_or_else(|| DatasetError::Invalid {
        file: side_path.clone(),
        field: "sensor".into(),
        message: "a video needs the camera: add `sensor` with the fields of cam0/sensor.yaml"
            .into(),
    })?;
    let (camera, mount) = sensor
        .to_camera(&side_path)
        .map_err(DatasetError::located)?;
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
    // The container's rate sets the period presentation times are counted in; the
    // sidecar's rate stands in when the container gives none.
    let container_fps = capture
        .get(opencv::videoio::CAP_PROP_FPS)
        .ok()
        .filter(|f| f.is_finite() && *f > 0.0 && *f < 1e4);
    let frames = VideoFrames {
        capture,
        count,
        next_index: 0,
        last_pts_s: None,
        start_ns: side.start_time_ns,
        period_s: 1.0 / container_fps.unwrap_or(sensor.rate_hz),
        pending: VecDeque::new(),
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

/// The time stamp of presentation time `pts_s` after `start_ns`.
fn stamp(start_ns: u64, pts_s: f64) -> u64 {
    start_ns.saturating_add((pts_s * 1e9).round().clamp(0.0, u64::MAX as f64) as u64)
}

/// How many reads in a row may fail before the video is taken to have ended early.
const MAX_FAILED_READS: usize = 64;

/// The most frames of one gap listed as a skip each; a longer gap is one skip naming its
/// range (a container that lists a billion frames cannot make a billion skips).
const MAX_LISTED_GAP: usize = 1000;

struct VideoFrames {
    capture: VideoCapture,
    /// The container's frame count, when it gives one.
    count: Option<usize>,
    /// The next frame's index in the container.
    next_index: usize,
    /// The last frame's presentation time, s.
    last_pts_s: Option<f64>,
    start_ns: u64,
    /// The frame period: the container's, else the sidecar's rate, s.
    period_s: f64,
    /// Skips waiting to be returned before the next frame.
    pending: VecDeque<FrameItem>,
    done: bool,
}

impl VideoFrames {
    /// Queues a skip for each frame from `self.next_index` up to (not including) `end`.
    fn queue_missing(&mut self, end: usize, detail: &str) {
        let first = self.next_index;
        if end <= first {
            return;
        }
        let (start_ns, period_s) = (self.start_ns, self.period_s);
        // Counted on from the last frame read, or from presentation time zero before any.
        let last_pts_s = self.last_pts_s.unwrap_or((first as f64 - 1.0) * period_s);
        let at = |index: usize| stamp(start_ns, last_pts_s + (index + 1 - first) as f64 * period_s);
        if end - first > MAX_LISTED_GAP {
            self.pending.push_back(FrameItem::Skip(Skip {
                index: Some(first),
                timestamp_ns: Some(at(first)),
                place: format!("video frames {first} to {}", end - 1),
                reason: SkipReason::CorruptImage,
                detail: format!("{} frames: {detail}", end - first),
            }));
        } else {
            for index in first..end {
                self.pending.push_back(FrameItem::Skip(Skip {
                    index: Some(index),
                    timestamp_ns: Some(at(index)),
                    place: format!("video frame {index}"),
                    reason: SkipReason::CorruptImage,
                    detail: detail.to_string(),
                }));
            }
        }
        self.next_index = end;
    }

    /// The next decoded frame and its presentation time, or `None` at the end: a read that
    /// fails before the container's frame count is retried (OpenCV moves past a frame it
    /// cannot decode), up to [`MAX_FAILED_READS`] in a row.
    fn read_next(&mut self) -> Option<(Mat, Option<f64>)> {
        let mut failed = 0;
        loop {
            let mut mat = Mat::default();
            let read = self.capture.read(&mut mat);
            if matches!(read, Ok(true)) && !mat.empty() {
                let pts_s = self
                    .capture
                    .get(opencv::videoio::CAP_PROP_POS_MSEC)
                    .ok()
                    .filter(|ms| ms.is_finite() && *ms >= 0.0)
                    .map(|ms| ms / 1e3);
                return Some((mat, pts_s));
            }
            failed += 1;
            let more_listed = self.count.is_some_and(|c| self.next_index < c);
            if !more_listed || failed >= MAX_FAILED_READS {
                return None;
            }
        }
    }

    /// The index of a frame at presentation time `pts_s`: the next one, or later by the
    /// frames its time skips over (frames OpenCV could not decode).
    fn index_at(&self, pts_s: Option<f64>) -> usize {
        match (pts_s, self.last_pts_s) {
            (Some(now), Some(last)) => {
                let periods = ((now - last) / self.period_s).round();
                if periods >= 2.0 {
                    self.next_index + (periods as usize - 1)
                } else {
                    self.next_index
                }
            }
            // The first frame read: its index from its time (frames before it did not decode).
            (Some(now), None) => self.next_index.max((now / self.period_s).round() as usize),
            _ => self.next_index,
        }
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
        if let Some(item) = self.pending.pop_front() {
            return Some(item);
        }
        if self.done {
            return None;
        }
        let Some((mat, pts_s)) = self.read_next() else {
            self.done = true;
            if let Some(count) = self.count {
                let detail = format!(
                    "not decoded: the video stops decoding at frame {}, and its container \
                     lists {count} frames",
                    self.next_index
                );
                self.queue_missing(count, &detail);
            }
            return self.pending.pop_front();
        };
        let index = self.index_at(pts_s);
        self.queue_missing(
            index,
            "not decoded: the frame's data is corrupt (the next frame's presentation time \
             skips over it)",
        );
        let timestamp_ns = match pts_s {
            Some(p) if self.last_pts_s.is_none_or(|last| p > last) => stamp(self.start_ns, p),
            // No presentation time: one period after the last frame's.
            _ => stamp(
                self.start_ns,
                self.last_pts_s.map_or(0.0, |l| l + self.period_s),
            ),
        };
        self.last_pts_s = Some((timestamp_ns - self.start_ns) as f64 / 1e9);
        self.next_index = index + 1;
        let place = format!("video frame {index}");
        let item = match mat_to_gray(&mat) {
            Ok(image) => FrameItem::Frame(RawFrame {
                index,
                timestamp_ns,
                place,
                payload: Payload::Decoded(image),
                truth: None,
            }),
            Err(detail) => FrameItem::Skip(Skip {
                index: Some(index),
                timestamp_ns: Some(timestamp_ns),
                place,
                reason: SkipReason::UnknownEncoding,
                detail,
            }),
        };
        self.pending.push_back(item);
        self.pending.pop_front()
    }
}
