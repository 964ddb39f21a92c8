//! Perception benchmarks: AprilTag detection through the wrapper against the same C library
//! called directly (wrapper overhead), full frame against a region of interest, ROI tracking
//! over a sequence, and the synthetic camera's frame time.
//!
//! Run briefly: `cargo bench --bench perception -- --warm-up-time 1 --measurement-time 3`.

use apriltag_sys as sys;
use criterion::{criterion_group, BenchmarkId, Criterion};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use quadboat::perception::apriltag::{
    Detector, DetectorBuilder, DetectorSettings, RegionOfInterest, TagFamily,
};
use quadboat::perception::camera::CameraModel;
use quadboat::perception::render::{RenderSettings, Renderer, TagInstance};
use std::hint::black_box;

fn camera(width: u32, height: u32) -> CameraModel {
    let f = 0.9 * f64::from(width);
    CameraModel::pinhole(
        width,
        height,
        f,
        f,
        f64::from(width) / 2.0 - 0.5,
        f64::from(height) / 2.0 - 0.5,
    )
}

fn tag_at(x: f64, y: f64, z: f64, yaw: f64) -> TagInstance {
    TagInstance {
        family: TagFamily::Tag36h11,
        id: 7,
        size_m: 0.16,
        T_cam_tag: Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(0.3, -0.2, yaw),
        ),
        occluder: None,
    }
}

fn frame(width: u32, height: u32) -> image::GrayImage {
    let mut renderer = Renderer::new(camera(width, height), RenderSettings::default())
        .expect("valid renderer settings");
    renderer
        .render(&[tag_at(0.1, -0.05, 1.5, 0.4)])
        .expect("renderable tag")
        .image
}

fn settings(decimate: f32) -> DetectorSettings {
    DetectorSettings {
        quad_decimate: decimate,
        ..Default::default()
    }
}

fn detector(decimate: f32) -> Detector {
    DetectorBuilder::new()
        .family(TagFamily::Tag36h11, 2)
        .settings(settings(decimate))
        .build()
        .expect("valid detector")
}

/// The C detector set up exactly as the wrapper sets it up, driven by hand.
struct RawDetector {
    td: *mut sys::apriltag_detector_t,
    family: *mut sys::apriltag_family_t,
}

impl RawDetector {
    fn new(decimate: f32) -> Self {
        let s = settings(decimate);
        // SAFETY: plain constructors; the objects live until Drop.
        unsafe {
            let td = sys::apriltag_detector_create();
            let family = sys::tag36h11_create();
            sys::apriltag_detector_add_family_bits(td, family, 2);
            (*td).quad_decimate = s.quad_decimate;
            (*td).quad_sigma = s.quad_sigma;
            (*td).nthreads = s.nthreads as i32;
            (*td).refine_edges = s.refine_edges;
            (*td).decode_sharpening = s.decode_sharpening;
            Self { td, family }
        }
    }

    fn detect(&mut self, image: &image::GrayImage) -> usize {
        let mut im = sys::image_u8_t {
            width: image.width() as i32,
            height: image.height() as i32,
            stride: image.width() as i32,
            buf: image.as_raw().as_ptr().cast_mut(),
        };
        // SAFETY: the buffer holds width * height bytes and is not written (quad_sigma = 0);
        // the detections array is destroyed right after counting.
        unsafe {
            let dets = sys::apriltag_detector_detect(self.td, &mut im);
            let n = (*dets).size as usize;
            sys::apriltag_detections_destroy(dets);
            n
        }
    }
}

impl Drop for RawDetector {
    fn drop(&mut self) {
        // SAFETY: created in new, destroyed once, detector before its family.
        unsafe {
            sys::apriltag_detector_destroy(self.td);
            sys::tag36h11_destroy(self.family);
        }
    }
}

fn detection(c: &mut Criterion) {
    let mut group = c.benchmark_group("detect");
    for (w, h) in [(640u32, 480u32), (1280, 720)] {
        let img = frame(w, h);
        for decimate in [1.0f32, 2.0] {
            let label = format!("{w}x{h}/decimate{decimate}");
            let mut wrapped = detector(decimate);
            assert_eq!(
                wrapped.detect(&img).len(),
                1,
                "{label}: the tag must be found"
            );
            group.bench_function(BenchmarkId::new("wrapper", &label), |b| {
                b.iter(|| black_box(wrapped.detect(black_box(&img))))
            });
            let mut raw = RawDetector::new(decimate);
            group.bench_function(BenchmarkId::new("raw_c", &label), |b| {
                b.iter(|| black_box(raw.detect(black_box(&img))))
            });
            let det = wrapped.detect(&img).remove(0);
            let roi = RegionOfInterest::around(det.center_px, 80.0, w, h).expect("tag in view");
            group.bench_function(BenchmarkId::new("roi", &label), |b| {
                b.iter(|| black_box(wrapped.detect_roi(black_box(&img), &roi)))
            });
        }
    }
    group.finish();
}

fn tracking(c: &mut Criterion) {
    // A tag drifting across a 1280x720 frame over 30 frames.
    let (w, h) = (1280u32, 720u32);
    let mut renderer =
        Renderer::new(camera(w, h), RenderSettings::default()).expect("valid renderer");
    let frames: Vec<image::GrayImage> = (0..30)
        .map(|k| {
            let s = f64::from(k) / 29.0;
            renderer
                .render(&[tag_at(
                    -0.3 + 0.6 * s,
                    0.1 - 0.2 * s,
                    1.5,
                    0.02 * f64::from(k),
                )])
                .expect("renderable")
                .image
        })
        .collect();
    let mut group = c.benchmark_group("track_sequence_1280x720_decimate2");
    let mut full = detector(2.0);
    group.bench_function("full_frame", |b| {
        b.iter(|| {
            let mut found = 0;
            for img in &frames {
                found += full.detect(img).len();
            }
            assert_eq!(found, frames.len());
            found
        })
    });
    let mut tracker = detector(2.0);
    group.bench_function("roi_tracking", |b| {
        b.iter(|| {
            let mut found = 0;
            // The window: the last detection's centre, 1.5 times its half-diagonal plus 16 px
            // of slack for the motion between frames.
            let mut predicted: Option<(nalgebra::Point2<f64>, f64)> = None;
            for img in &frames {
                let dets = match predicted.and_then(|(c, r)| RegionOfInterest::around(c, r, w, h)) {
                    Some(roi) => {
                        let d = tracker.detect_roi(img, &roi);
                        if d.is_empty() {
                            tracker.detect(img)
                        } else {
                            d
                        }
                    }
                    None => tracker.detect(img),
                };
                predicted = dets.first().map(|d| {
                    let r = d
                        .corners_px
                        .iter()
                        .map(|p| (p - d.center_px).norm())
                        .fold(0.0, f64::max);
                    (d.center_px, 1.5 * r + 16.0)
                });
                found += dets.len();
            }
            assert_eq!(found, frames.len());
            found
        })
    });
    group.finish();
}

fn rendering(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    for (w, h) in [(640u32, 480u32), (1280, 720)] {
        let mut renderer =
            Renderer::new(camera(w, h), RenderSettings::default()).expect("valid renderer");
        let tags = [tag_at(0.1, -0.05, 1.0, 0.4)];
        group.bench_function(format!("{w}x{h}"), |b| {
            b.iter(|| black_box(renderer.render(black_box(&tags)).expect("renderable")))
        });
    }
    group.finish();
}

/// Wrapper against raw C, interleaved run by run so that load from other processes hits
/// both alike: prints the ratio of the median times.
fn interleaved_overhead() {
    for (w, h) in [(640u32, 480u32), (1280, 720)] {
        let img = frame(w, h);
        for decimate in [1.0f32, 2.0] {
            let mut wrapped = detector(decimate);
            let mut raw = RawDetector::new(decimate);
            let (mut tw, mut tr) = (Vec::new(), Vec::new());
            for _ in 0..40 {
                let t = std::time::Instant::now();
                black_box(wrapped.detect(&img));
                tw.push(t.elapsed().as_secs_f64());
                let t = std::time::Instant::now();
                black_box(raw.detect(&img));
                tr.push(t.elapsed().as_secs_f64());
            }
            tw.sort_by(f64::total_cmp);
            tr.sort_by(f64::total_cmp);
            let (mw, mr) = (tw[tw.len() / 2], tr[tr.len() / 2]);
            println!(
                "wrapper overhead {w}x{h} decimate {decimate}: wrapper {:.3} ms, raw C {:.3} ms, {:+.2} %",
                1e3 * mw,
                1e3 * mr,
                100.0 * (mw / mr - 1.0)
            );
        }
    }
}

criterion_group!(benches, detection, tracking, rendering);

fn main() {
    interleaved_overhead();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
