//! Recorded datasets and replay: the shipped datasets scored against their ground truth, an
//! MCAP bag from an independent writer (Python `mcap-ros2-support`, in `.venv` made by
//! `scripts/setup`) against the same frames as a folder, a video through OpenCV, the EuRoC
//! reader on a hand-made folder, every bad-input case, and `record` / `replay` end to end.

use crate::bags::{image_cdr, write_bag};
use crate::support::{quadboat, venv_python};
use quadboat::dataset::euroc::{EurocWriter, ImageFormat, SensorYaml};
use quadboat::dataset::replay::{replay, FrameRecord, ReplaySettings, ReplaySummary};
use quadboat::dataset::{
    open, Dataset, DatasetError, FrameItem, FrameWriter, OpenOptions, SkipReason,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/datasets")).join(name)
}

fn open_dir(path: &Path) -> Dataset {
    open(path, &OpenOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn open_topic(path: &Path, topic: &str) -> Dataset {
    open(
        path,
        &OpenOptions {
            topic: Some(topic.into()),
            tag: None,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Replays with default settings, keeping every frame record.
fn run(dataset: Dataset, settings: &ReplaySettings) -> (ReplaySummary, Vec<FrameRecord>) {
    let mut records = Vec::new();
    let summary = replay(
        dataset,
        settings,
        |r, _| {
            records.push(r.clone());
            Ok(())
        },
        |_| {},
    )
    .unwrap();
    (summary, records)
}

/// Bounds on a shipped dataset (640x480, f = 500 px, tag 0.12 m seen from z ~ 0.44 m, so
/// one pixel is 0.9 mm on the tag plane and the tag edge ~136 px):
/// - corner error: the renderer's round trip is within 0.18 px (perception tests, PNG); the
///   JPEG (quality 80) adds quantisation noise, so p95 <= 0.25 px and max <= 0.4 px. Where sun
///   glare (outdoor: +120 grey levels at its centre) pushes the tag's white border into
///   saturation, the clipped side of an edge moves the edge's mid-grey point by up to half the
///   one-pixel edge width, so `corner_max_px` is 0.4 + 0.2 there (the p95 bound is the same);
/// - lateral body error `x_e`, `y_e`: the tag centre's error is about the corner error times
///   z/f, 0.25 px * 0.9 mm/px = 0.22 mm; p95 <= 0.5 mm, max <= 1 mm;
/// - heading `psi_e`: 0.25 px of corner error across a 136 px edge is 1.8 mrad; p95 <= 3
///   mrad;
/// - translation of `T_cam_tag`: dominated by depth, z * 0.25 px / 136 px = 0.8 mm; p95 <= 1.5
///   mm;
/// - rotation of `T_cam_tag`: the tilt of a nearly fronto-parallel tag is the weak direction
///   of a single-tag pose (the two IPPE solutions lie close); p95 <= 0.1 rad;
/// - detection: every frame whose truth has the whole tag in view (the renderer draws it
///   sharp and unoccluded), allowing one miss in the ~80-90 frames: rate >= 0.98.
fn check_shipped_bounds(name: &str, s: &ReplaySummary, corner_max_px: f64) {
    assert_eq!(s.frames_read, 90, "{name}");
    assert_eq!(s.skipped.total, 0, "{name}: {:?}", s.skipped.entries);
    let t = s.truth.as_ref().expect("ground truth");
    assert_eq!(t.frames_with_truth, 90, "{name}");
    assert!(t.frames_target_in_truth >= 60, "{name}: {t:?}");
    let rate = s.detection_rate.unwrap();
    assert!(rate >= 0.98, "{name}: detection rate {rate}");
    let c = t.corner_error_px.unwrap();
    assert!(
        c.p95 <= 0.25 && c.stats.max <= corner_max_px,
        "{name}: corners {c:?}"
    );
    for (what, e) in [("x_e", t.x_e_error_m), ("y_e", t.y_e_error_m)] {
        let e = e.unwrap();
        assert!(
            e.p95 <= 0.5e-3 && e.stats.max <= 1e-3,
            "{name}: {what} {e:?}"
        );
    }
    let psi = t.psi_e_error_rad.unwrap();
    assert!(psi.p95 <= 3e-3, "{name}: psi_e {psi:?}");
    let tr = t.translation_error_m.unwrap();
    assert!(tr.p95 <= 1.5e-3, "{name}: translation {tr:?}");
    let rot = t.rotation_error_rad.unwrap();
    assert!(rot.p95 <= 0.1, "{name}: rotation {rot:?}");
    // Every measured error came with a true one to compare with.
    assert_eq!(
        t.x_e_error_m.unwrap().stats.count,
        s.frames_with_error.min(t.frames_target_detected)
    );
}

#[test]
fn shipped_indoor_dataset_within_bounds() {
    let (s, records) = run(
        open_dir(&shipped("indoor-approach")),
        &ReplaySettings::default(),
    );
    check_shipped_bounds("indoor-approach", &s, 0.4);
    // Frames in time order, all with an estimate once the filter has started.
    assert!(records
        .windows(2)
        .all(|w| w[0].timestamp_ns < w[1].timestamp_ns));
    assert!(records.iter().skip(1).all(|r| r.estimate.is_some()));
}

#[test]
fn shipped_outdoor_dataset_within_bounds() {
    let (s, _) = run(
        open_dir(&shipped("outdoor-waves")),
        &ReplaySettings {
            decimate: 1.0,
            ..ReplaySettings::default()
        },
    );
    check_shipped_bounds("outdoor-waves", &s, 0.6);
}

#[test]
fn detections_do_not_depend_on_threads_or_batches() {
    let one = run(
        open_dir(&shipped("outdoor-waves")),
        &ReplaySettings {
            threads: 1,
            batch: 7,
            ..ReplaySettings::default()
        },
    )
    .1;
    let two = run(
        open_dir(&shipped("outdoor-waves")),
        &ReplaySettings {
            threads: 2,
            ..ReplaySettings::default()
        },
    )
    .1;
    assert_eq!(corner_rows(&one), corner_rows(&two));
    // --every 3: frames 0, 3, 6, ... with the same detections as in the full run.
    let (s, third) = run(
        open_dir(&shipped("outdoor-waves")),
        &ReplaySettings {
            every: 3,
            ..ReplaySettings::default()
        },
    );
    assert_eq!((s.frames_read, s.frames_not_selected), (30, 60));
    let want: Vec<_> = two.iter().step_by(3).cloned().collect();
    assert_eq!(
        third.iter().map(|r| r.index).collect::<Vec<_>>(),
        want.iter().map(|r| r.index).collect::<Vec<_>>()
    );
    assert_eq!(corner_rows(&third), corner_rows(&want));
}

/// `(timestamp, id, corners)` of every detection.
fn corner_rows(records: &[FrameRecord]) -> Vec<(u64, u32, Vec<[f64; 2]>)> {
    records
        .iter()
        .flat_map(|r| {
            r.detections.iter().map(move |d| {
                (
                    r.timestamp_ns,
                    d.detection.id,
                    d.detection.corners_px.iter().map(|p| [p.x, p.y]).collect(),
                )
            })
        })
        .collect()
}

/// Copies the first `n` frames of a shipped dataset into `dir` as PNG (the pixels as
/// decoded, so any PNG decoder gives them back exactly), with the ground truth.
fn png_copy(name: &str, dir: &Path, n: usize) {
    let src = open_dir(&shipped(name));
    let sensor = SensorYaml::new(&src.camera, &src.mount, src.rate_hz.unwrap(), "copy");
    let mut w = EurocWriter::create(dir, &src.spec, &sensor, ImageFormat::Png).unwrap();
    for item in src.frames.take(n) {
        let FrameItem::Frame(raw) = item else {
            panic!("shipped datasets have no skips")
        };
        let f = raw.decode().unwrap();
        w.write(f.timestamp_ns, &f.image, &f.truth.unwrap_or_default())
            .unwrap();
    }
    assert_eq!(w.finish().unwrap(), n);
}

/// The first `n` frames of the indoor dataset as a PNG folder `dir/folder` and as a bag
/// `dir/frames.mcap` (with its sidecar) written by the independent Python MCAP writer.
fn bag_of_frames(dir: &Path, n: usize) -> (PathBuf, PathBuf) {
    let folder = dir.join("folder");
    png_copy("indoor-approach", &folder, n);
    let bag = dir.join("frames.mcap");
    let out = Command::new(venv_python())
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/bag_from_dataset.py"
        ))
        .arg(&folder)
        .arg(&bag)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (folder, bag)
}

#[test]
fn mcap_bag_from_an_independent_writer_replays_like_the_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let (folder, bag) = bag_of_frames(tmp.path(), 8);
    let settings = ReplaySettings::default();
    let (fs, folder_records) = run(open_dir(&folder), &settings);
    assert_eq!(fs.frames_read, 8);
    let want = corner_rows(&folder_records);
    assert_eq!(want.len(), 8, "the tag in every frame");
    for topic in [
        "/cam0/image_raw",
        "/cam0/image_bgr8",
        "/cam0/image_mono16",
        "/cam0/image_raw/compressed",
    ] {
        let d = open_topic(&bag, topic);
        // The CameraInfo gives the folder's intrinsics, the sidecar its mount.
        let f = open_dir(&folder);
        assert_eq!(d.camera, f.camera, "{topic}");
        assert!(
            (d.mount.T_body_cam.to_homogeneous() - f.mount.T_body_cam.to_homogeneous()).norm()
                < 1e-12
        );
        let (s, records) = run(d, &settings);
        assert_eq!(s.frames_read, 8, "{topic}");
        assert_eq!(s.skipped.total, 0, "{topic}: {:?}", s.skipped.entries);
        assert_eq!(corner_rows(&records), want, "{topic}");
        let errs: Vec<_> = records.iter().map(|r| r.error).collect();
        let want_errs: Vec<_> = folder_records.iter().map(|r| r.error).collect();
        assert_eq!(errs, want_errs, "{topic}");
    }
    // Several image topics and none asked: the error lists them.
    let Err(e) = open(&bag, &OpenOptions::default()) else {
        panic!("several topics need --topic")
    };
    let msg = e.to_string();
    assert!(
        msg.contains("/cam0/image_bgr8") && msg.contains("--topic"),
        "{msg}"
    );
    // An absent topic: listed too.
    let Err(e) = open(
        &bag,
        &OpenOptions {
            topic: Some("/cam1/image_raw".into()),
            tag: None,
        },
    ) else {
        panic!("absent topic")
    };
    let msg = e.to_string();
    assert!(
        msg.contains("no topic /cam1/image_raw")
            && msg.contains("/cam0/image_raw (sensor_msgs/msg/Image"),
        "{msg}"
    );
}

#[test]
fn video_through_opencv_replays_close_to_the_folder() {
    use opencv::core::{Mat, Size, CV_8UC1};
    use opencv::prelude::*;
    use opencv::videoio::VideoWriter;
    let tmp = tempfile::tempdir().unwrap();
    let folder = tmp.path().join("folder");
    png_copy("outdoor-waves", &folder, 12);
    let video = tmp.path().join("frames.avi");
    let fourcc = VideoWriter::fourcc('M', 'J', 'P', 'G').unwrap();
    let mut writer = VideoWriter::new(
        video.to_str().unwrap(),
        fourcc,
        7.5,
        Size::new(640, 480),
        false,
    )
    .unwrap();
    assert!(writer.is_opened().unwrap(), "OpenCV's MJPEG writer");
    let src = open_dir(&folder);
    let mut stamps = Vec::new();
    for item in src.frames {
        let FrameItem::Frame(raw) = item else {
            panic!()
        };
        let f = raw.decode().unwrap();
        stamps.push(f.timestamp_ns);
        let mut mat = Mat::new_rows_cols_with_default(480, 640, CV_8UC1, 0.0.into()).unwrap();
        mat.data_bytes_mut()
            .unwrap()
            .copy_from_slice(f.image.as_raw());
        writer.write(&mat).unwrap();
    }
    writer.release().unwrap();
    let f = open_dir(&folder);
    let sensor = SensorYaml::new(&f.camera, &f.mount, 7.5, "video");
    let sidecar = serde_json::json!({
        "tag_family": "tag36h11",
        "tags": [{"id": 0, "size_m": 0.12}],
        "sensor": sensor,
        "start_time_ns": stamps[0],
    });
    std::fs::write(
        tmp.path().join("frames.yaml"),
        serde_yaml::to_string(&sidecar).unwrap(),
    )
    .unwrap();
    let (fs, folder_records) = run(open_dir(&folder), &ReplaySettings::default());
    let (vs, video_records) = run(open_dir(&video), &ReplaySettings::default());
    assert_eq!(vs.frames_read, 12);
    assert_eq!(vs.frames_target_detected, fs.frames_target_detected);
    for (i, (v, f)) in video_records.iter().zip(&folder_records).enumerate() {
        // Frame i at start + round(i * 1e9 / rate).
        let want = stamps[0] + (i as f64 * 1e9 / 7.5).round() as u64;
        assert_eq!(v.timestamp_ns, want);
        assert_eq!(v.detections.len(), f.detections.len());
        for (a, b) in v.detections.iter().zip(&f.detections) {
            // MJPEG is lossy: the corners move by JPEG noise, well under a pixel.
            for (p, q) in a.detection.corners_px.iter().zip(&b.detection.corners_px) {
                assert!((p - q).norm() < 0.5, "{p} vs {q}");
            }
        }
    }
}

/// The EuRoC MH_01 cam0 calibration, as the EuRoC dataset's sensor.yaml gives it.
const EUROC_SENSOR: &str = "\
sensor_type: camera
comment: VI-Sensor cam0 (MT9M034)
T_BS:
  cols: 4
  rows: 4
  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,
        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
         0.0, 0.0, 0.0, 1.0]
rate_hz: 20
resolution: [752, 480]
camera_model: pinhole
intrinsics: [458.654, 457.296, 367.215, 248.375]
distortion_model: radial-tangential
distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
";

fn hand_made(dir: &Path, index: &str) {
    std::fs::create_dir_all(dir.join("cam0/data")).unwrap();
    std::fs::create_dir_all(dir.join("groundtruth")).unwrap();
    std::fs::write(dir.join("cam0/sensor.yaml"), EUROC_SENSOR).unwrap();
    std::fs::write(
        dir.join("dataset.yaml"),
        "tag_family: tag36h11\ntags: [{id: 4, size_m: 0.2}, {id: 9, size_m: 0.1}]\ntarget_id: 9\n",
    )
    .unwrap();
    std::fs::write(dir.join("cam0/data.csv"), index).unwrap();
    let img = image::GrayImage::from_fn(752, 480, |x, y| image::Luma([((x + y) % 256) as u8]));
    for t in [
        1403636579763555584u64,
        1403636579813555456,
        1403636579863555584,
    ] {
        img.save(dir.join(format!("cam0/data/{t}.png"))).unwrap();
    }
    std::fs::write(
        dir.join("groundtruth/data.csv"),
        "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1]\n\
         1403636579813555456, 4.688319, -1.786938, 0.783338, 0.534108, -0.153029, -0.827383, -0.082152, 0.1\n",
    )
    .unwrap();
}

#[test]
fn euroc_reader_on_a_hand_made_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    hand_made(
        dir,
        "#timestamp [ns],filename\n1403636579763555584,1403636579763555584.png\n\
         1403636579813555456,1403636579813555456.png\n1403636579863555584,1403636579863555584.png\n",
    );
    let d = open_dir(dir);
    assert_eq!((d.camera.width, d.camera.height), (752, 480));
    assert_eq!(
        [d.camera.fx, d.camera.fy, d.camera.cx, d.camera.cy],
        [458.654, 457.296, 367.215, 248.375]
    );
    assert_eq!(
        d.camera.distortion.as_array(),
        [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, 0.0]
    );
    assert_eq!(d.rate_hz, Some(20.0));
    // p_body = T_BS * p_cam: the camera's z axis is the third column of T_BS.
    let z = d.mount.T_body_cam * nalgebra::Vector3::z();
    assert!(
        (z - nalgebra::Vector3::new(0.00414029679422, 0.025715529948, 0.999660727178)).norm()
            < 1e-6
    );
    let t = d.mount.T_body_cam.translation.vector;
    assert_eq!(
        [t.x, t.y, t.z],
        [-0.0216401454975, -0.064676986768, 0.00981073058949]
    );
    assert_eq!(d.spec.target(), Some(9));
    assert_eq!(d.spec.size_m(4), Some(0.2));
    let frames: Vec<_> = d
        .frames
        .map(|i| match i {
            FrameItem::Frame(f) => f,
            FrameItem::Skip(s) => panic!("{s:?}"),
        })
        .collect();
    let stamps: Vec<_> = frames.iter().map(|f| f.timestamp_ns).collect();
    assert_eq!(
        stamps,
        [
            1403636579763555584,
            1403636579813555456,
            1403636579863555584
        ]
    );
    // Ground truth only at its own time stamp; extra columns ignored.
    assert!(frames[0].truth.is_none() && frames[2].truth.is_none());
    let body = frames[1].truth.as_ref().unwrap().T_world_body.unwrap();
    assert_eq!(body.translation.vector.x, 4.688319);
    let q = body.rotation;
    let n = (0.534108f64.powi(2) + 0.153029f64.powi(2) + 0.827383f64.powi(2) + 0.082152f64.powi(2))
        .sqrt();
    assert!((q.w - 0.534108 / n).abs() < 1e-12 && (q.j + 0.827383 / n).abs() < 1e-12);
    let img = frames[2].clone().decode().unwrap().image;
    assert_eq!(img.get_pixel(10, 3).0, [13]);

    // Without cam0/data.csv: the images in name order, their names as time stamps.
    std::fs::remove_file(dir.join("cam0/data.csv")).unwrap();
    let listed: Vec<u64> = open_dir(dir)
        .frames
        .map(|i| match i {
            FrameItem::Frame(f) => f.timestamp_ns,
            FrameItem::Skip(s) => panic!("{s:?}"),
        })
        .collect();
    assert_eq!(listed, stamps);
    std::fs::write(dir.join("cam0/sensor.yaml"), EUROC_SENSOR).unwrap();

    // A T_BS that is not a rotation: the error names the file and field.
    let bad = EUROC_SENSOR.replace("0.0148655429818, -0.999880929698", "0.5, -0.999880929698");
    std::fs::write(dir.join("cam0/sensor.yaml"), bad).unwrap();
    let Err(e) = open(dir, &OpenOptions::default()) else {
        panic!("bad T_BS")
    };
    let msg = e.to_string();
    assert!(msg.contains("sensor.yaml") && msg.contains("T_BS"), "{msg}");
    // An unknown field: file, line and column.
    std::fs::write(
        dir.join("cam0/sensor.yaml"),
        format!("{EUROC_SENSOR}rate: 3\n"),
    )
    .unwrap();
    let Err(DatasetError::Yaml { location, .. }) = open(dir, &OpenOptions::default()) else {
        panic!("unknown field")
    };
    assert_eq!(
        location.map(|l| l.0),
        Some(EUROC_SENSOR.lines().count() + 1)
    );
}

/// An index entry must name a file inside `cam0/data/`: `../` or an absolute path is skipped
/// as a bad record naming its line, never read. Without an index the listing is in time
/// order, also when the time stamps have different numbers of digits (a text sort would put
/// `1000` before `999` and skip it as out of order).
#[test]
fn index_entries_stay_inside_the_dataset_and_listings_sort_by_time() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ds");
    let outside = tmp.path().join("outside.png");
    image::GrayImage::from_pixel(752, 480, image::Luma([7u8]))
        .save(&outside)
        .unwrap();
    hand_made(
        &dir,
        &format!(
            "#timestamp [ns],filename\n1403636579763555584,1403636579763555584.png\n\
             1403636579783555584,../../outside.png\n1403636579793555584,{}\n\
             1403636579813555456,1403636579813555456.png\n",
            outside.display()
        ),
    );
    let items: Vec<FrameItem> = open_dir(&dir).frames.collect();
    let read: Vec<u64> = items
        .iter()
        .filter_map(|i| match i {
            FrameItem::Frame(f) => Some(f.timestamp_ns),
            FrameItem::Skip(_) => None,
        })
        .collect();
    assert_eq!(read, [1403636579763555584, 1403636579813555456]);
    let skips: Vec<_> = items
        .iter()
        .filter_map(|i| match i {
            FrameItem::Skip(s) => Some(s),
            FrameItem::Frame(_) => None,
        })
        .collect();
    assert_eq!(skips.len(), 2, "{skips:?}");
    for (s, line) in skips.iter().zip([3, 4]) {
        assert_eq!(s.reason, SkipReason::BadRecord);
        assert_eq!(s.place, format!("cam0/data.csv:{line}"));
        assert!(s.detail.contains("leaves cam0/data/"), "{}", s.detail);
    }

    std::fs::remove_file(dir.join("cam0/data.csv")).unwrap();
    for f in std::fs::read_dir(dir.join("cam0/data")).unwrap() {
        std::fs::remove_file(f.unwrap().path()).unwrap();
    }
    let img = image::GrayImage::from_pixel(752, 480, image::Luma([9u8]));
    for t in [999u64, 1000, 20_000] {
        img.save(dir.join(format!("cam0/data/{t}.png"))).unwrap();
    }
    let listed: Vec<u64> = open_dir(&dir)
        .frames
        .map(|i| match i {
            FrameItem::Frame(f) => f.timestamp_ns,
            FrameItem::Skip(s) => panic!("{s:?}"),
        })
        .collect();
    assert_eq!(listed, [999, 1000, 20_000]);
}

/// An image file larger than any frame of any camera is skipped unread, as `too_large`.
#[test]
fn an_oversized_image_file_is_skipped_unread() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    hand_made(
        dir,
        "1403636579763555584,1403636579763555584.png\n1403636579813555456,1403636579813555456.png\n",
    );
    let big = std::fs::OpenOptions::new()
        .write(true)
        .open(dir.join("cam0/data/1403636579813555456.png"))
        .unwrap();
    big.set_len(quadboat::dataset::MAX_IMAGE_FILE_BYTES + 1)
        .unwrap();
    drop(big);
    let skips: Vec<_> = open_dir(dir)
        .frames
        .filter_map(|i| match i {
            FrameItem::Frame(f) => f.decode().err(),
            FrameItem::Skip(s) => Some(s),
        })
        .collect();
    assert_eq!(skips.len(), 1, "{skips:?}");
    assert_eq!(skips[0].reason, SkipReason::TooLarge);
    assert!(skips[0].detail.contains("not read"), "{}", skips[0].detail);
}

#[test]
fn bad_frames_are_counted_with_reasons_and_replay_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    png_copy("indoor-approach", &dir, 10);
    let data = dir.join("cam0/data");
    let mut index: Vec<String> = std::fs::read_to_string(dir.join("cam0/data.csv"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    let names: Vec<String> = index[1..]
        .iter()
        .map(|l| l.split(',').nth(1).unwrap().to_string())
        .collect();
    let name = |i: usize| names[i].clone();
    // Frame 1 truncated, frame 2 missing, frame 3 not an image format we read.
    let f1 = data.join(name(1));
    let bytes = std::fs::read(&f1).unwrap();
    std::fs::write(&f1, &bytes[..bytes.len() / 3]).unwrap();
    std::fs::remove_file(data.join(name(2))).unwrap();
    std::fs::write(data.join(name(3)), b"GIF89a\x01\x00\x01\x00\x00\x00\x00;").unwrap();
    // Frame 5 listed again (duplicate), frame 4 listed after 6 (unsorted), a bad line.
    let line4 = index[5].clone();
    let line5 = index[6].clone();
    index.insert(7, line5);
    index.remove(5);
    index.insert(7, line4);
    index.push("12x,foo.png".into());
    std::fs::write(dir.join("cam0/data.csv"), index.join("\n")).unwrap();
    let (s, records) = run(open_dir(&dir), &ReplaySettings::default());
    let count = |r: SkipReason| s.skipped.by_reason.get(r.name()).copied().unwrap_or(0);
    assert_eq!(count(SkipReason::CorruptImage), 1, "{:?}", s.skipped);
    assert_eq!(count(SkipReason::MissingFile), 1);
    assert_eq!(count(SkipReason::UnknownEncoding), 1);
    assert_eq!(count(SkipReason::DuplicateTimestamp), 1);
    assert_eq!(count(SkipReason::UnsortedTimestamp), 1);
    assert_eq!(count(SkipReason::BadRecord), 1);
    assert_eq!(s.skipped.total, 6);
    // Frames 0, 5, 6, 7, 8, 9 remain (4 came after 5), in time order.
    assert_eq!(s.frames_read, 6);
    assert!(records
        .windows(2)
        .all(|w| w[0].timestamp_ns < w[1].timestamp_ns));
    let missing = s
        .skipped
        .entries
        .iter()
        .find(|e| e.reason == SkipReason::MissingFile)
        .unwrap();
    assert!(missing.place.contains(&name(2)), "{missing:?}");
    let bad = s
        .skipped
        .entries
        .iter()
        .find(|e| e.reason == SkipReason::BadRecord)
        .unwrap();
    assert_eq!(bad.place, "cam0/data.csv:13 column 1");
    assert!(bad.detail.contains("`12x`"));
}

#[test]
fn nothing_readable_exits_non_zero_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    png_copy("indoor-approach", &dir, 3);
    for e in std::fs::read_dir(dir.join("cam0/data")).unwrap() {
        std::fs::remove_file(e.unwrap().path()).unwrap();
    }
    let out_dir = tmp.path().join("out");
    let (out, s) = replay_cli(&dir, &out_dir, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("missing_file") && err.contains("no frame"),
        "{err}"
    );
    assert_eq!(s["skipped"]["by_reason"]["missing_file"], 3);

    // A video that will not open: exit 2, the reason in the summary.
    let video = tmp.path().join("broken.mp4");
    std::fs::write(&video, b"not a video at all").unwrap();
    let f = open_dir(&shipped("outdoor-waves"));
    let sidecar = serde_json::json!({
        "tag_family": "tag36h11",
        "tags": [{"id": 0, "size_m": 0.12}],
        "sensor": SensorYaml::new(&f.camera, &f.mount, 7.5, "video"),
    });
    std::fs::write(
        tmp.path().join("broken.yaml"),
        serde_yaml::to_string(&sidecar).unwrap(),
    )
    .unwrap();
    let (out, s) = replay_cli(&video, &out_dir, &["--force"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("broken.mp4") && err.contains("cannot open"),
        "{err}"
    );
    assert!(s["error"].as_str().unwrap().contains("cannot open"));
}

/// Runs `quadboat replay INPUT --out OUT --quiet EXTRA...`; returns the process output and the
/// `summary.json` it wrote.
fn replay_cli(input: &Path, out_dir: &Path, extra: &[&str]) -> (Output, serde_json::Value) {
    let mut args = vec![
        "replay",
        input.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let out = quadboat(&args);
    let summary = std::fs::read(out_dir.join("summary.json"))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or(serde_json::Value::Null);
    (out, summary)
}

/// A bag over the size cap (sparse: nothing on disk) is refused from its size, unread.
#[test]
fn a_bag_over_the_size_cap_is_refused_unread() {
    let tmp = tempfile::tempdir().unwrap();
    let huge = tmp.path().join("huge.mcap");
    std::fs::write(
        tmp.path().join("huge.yaml"),
        "tag_family: tag36h11\ntags: [{id: 0, size_m: 0.12}]\n",
    )
    .unwrap();
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(quadboat::dataset::mcap::MAX_BAG_FILE_BYTES + 1)
        .unwrap();
    let Err(e) = open(&huge, &OpenOptions::default()) else {
        panic!("a bag over the cap opened")
    };
    let msg = e.to_string();
    assert!(
        msg.contains("huge.mcap") && msg.contains("larger than the 4 GiB a bag may be"),
        "{msg}"
    );
}

#[test]
fn bad_bags_are_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let f = open_dir(&shipped("indoor-approach"));
    let mut sensor = SensorYaml::new(&f.camera, &f.mount, 15.0, "bag");
    sensor.resolution = [2, 2];
    sensor.intrinsics = [500.0, 500.0, 0.5, 0.5];
    let sidecar = serde_yaml::to_string(&serde_json::json!({
        "tag_family": "tag36h11",
        "tags": [{"id": 0, "size_m": 0.12}],
        "sensor": sensor,
    }))
    .unwrap();

    // A text file named .mcap: not an MCAP file, said as such.
    let text = tmp.path().join("notes.mcap");
    std::fs::write(tmp.path().join("notes.yaml"), &sidecar).unwrap();
    std::fs::write(&text, "these are my notes, not a bag\n").unwrap();
    let Err(e) = open(&text, &OpenOptions::default()) else {
        panic!("a text file opened as a bag")
    };
    let msg = e.to_string();
    assert!(
        msg.contains("notes.mcap") && msg.contains("not an MCAP file"),
        "{msg}"
    );

    // No image topic at all: an error listing what there is.
    let bag = tmp.path().join("imu.mcap");
    std::fs::write(tmp.path().join("imu.yaml"), &sidecar).unwrap();
    write_bag(
        &bag,
        &[("/imu", "sensor_msgs/msg/Imu")],
        &[(0, 1, vec![0, 1, 0, 0])],
    );
    let Err(e) = open(&bag, &OpenOptions::default()) else {
        panic!("no image topic")
    };
    let msg = e.to_string();
    assert!(
        msg.contains("imu.mcap")
            && msg.contains("no sensor_msgs/msg/Image")
            && msg.contains("/imu (sensor_msgs/msg/Imu, 1 messages)"),
        "{msg}"
    );

    // Unknown encoding, a truncated payload, and a good frame after them; the camera from
    // the sidecar (no CameraInfo).
    let bag = tmp.path().join("mixed.mcap");
    std::fs::write(tmp.path().join("mixed.yaml"), &sidecar).unwrap();
    let good = image_cdr("mono8", 3);
    write_bag(
        &bag,
        &[("/cam/image", "sensor_msgs/msg/Image")],
        &[
            (0, 1_000_000_000, image_cdr("yuv422", 1)),
            (0, 2_000_000_000, good[..good.len() - 3].to_vec()),
            (0, 3_000_000_000, good.clone()),
        ],
    );
    let (s, records) = run(open_dir(&bag), &ReplaySettings::default());
    assert_eq!(s.frames_read, 1);
    assert_eq!(records[0].timestamp_ns, 3_000_000_000);
    assert_eq!(s.skipped.by_reason.get("unknown_encoding"), Some(&1));
    assert_eq!(s.skipped.by_reason.get("bad_message"), Some(&1));
    let enc = &s.skipped.entries[0];
    assert!(
        enc.detail.contains("yuv422") && enc.place == "/cam/image message 0",
        "{enc:?}"
    );

    // A bag cut short: the frames before the cut, and the cut reported.
    let bytes = std::fs::read(&bag).unwrap();
    let cut = tmp.path().join("cut.mcap");
    std::fs::write(tmp.path().join("cut.yaml"), &sidecar).unwrap();
    let end = bytes
        .windows(good.len())
        .position(|w| w == good.as_slice())
        .unwrap()
        + 5;
    std::fs::write(&cut, &bytes[..end]).unwrap();
    let (s, _) = run(open_dir(&cut), &ReplaySettings::default());
    assert_eq!(s.frames_read, 0);
    assert_eq!(s.skipped.total, 3, "{:?}", s.skipped);
    let last = s.skipped.entries.last().unwrap();
    assert_eq!(last.reason, SkipReason::BadMessage);
    assert!(last.detail.contains("cannot be read further"), "{last:?}");
}

/// The shipped indoor approach cut to 2 s on the ideal twin, written into `dir`: 30 frames
/// at 15 Hz, every one recorded (the calibrated twin loses 2 % of them).
fn short_mission(dir: &Path) -> PathBuf {
    let mission = dir.join("m.yaml");
    let text = std::fs::read_to_string(shipped("missions/indoor-approach.yaml"))
        .unwrap()
        .replace("max_duration_s: 12", "max_duration_s: 2")
        + "\nsim: {profile: ideal}\n";
    std::fs::write(&mission, text).unwrap();
    mission
}

#[test]
fn record_then_replay_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let mission = short_mission(tmp.path());
    let ds = [tmp.path().join("a"), tmp.path().join("b")];
    for d in &ds {
        let out = quadboat(&[
            "record",
            mission.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
            "--every",
            "3",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // Deterministic: the same frames and truth, byte for byte.
    for rel in [
        "cam0/data.csv",
        "groundtruth/tags.csv",
        "groundtruth/data.csv",
    ] {
        let a = std::fs::read(ds[0].join(rel)).unwrap();
        assert_eq!(a, std::fs::read(ds[1].join(rel)).unwrap(), "{rel}");
    }
    let index = std::fs::read_to_string(ds[0].join("cam0/data.csv")).unwrap();
    // 2 s at 15 Hz, every 3rd frame.
    assert_eq!(index.lines().count() - 1, 10, "{index}");
    // Recording again into the same folder is refused, not overwritten, unless forced: then
    // the old dataset is replaced whole (a stray frame of it does not survive).
    let record_again = |extra: &[&str]| {
        let mut args = vec![
            "record",
            mission.to_str().unwrap(),
            "--out",
            ds[0].to_str().unwrap(),
            "--every",
            "3",
        ];
        args.extend_from_slice(extra);
        quadboat(&args)
    };
    let again = record_again(&[]);
    assert_eq!(again.status.code(), Some(2));
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("already holds files; pass --force"), "{err}");
    let stray = ds[0].join("cam0/data/1.jpg");
    std::fs::write(&stray, b"stale").unwrap();
    let again = record_again(&["--force"]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(!stray.exists(), "the old dataset's frames are removed");
    assert_eq!(
        std::fs::read_to_string(ds[0].join("cam0/data.csv")).unwrap(),
        index,
        "the same recording again"
    );

    let out_dir = tmp.path().join("r");
    let (out, s) = replay_cli(&ds[0], &out_dir, &["--annotate"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(s["frames_read"], 10);
    assert_eq!(s["detection_rate"], 1.0);
    let det = std::fs::read_to_string(out_dir.join("detections.csv")).unwrap();
    assert!(det.starts_with("frame,timestamp_ns,id,hamming,decision_margin,p0_x_px"));
    assert_eq!(det.lines().count(), 11);
    let err = std::fs::read_to_string(out_dir.join("errors.csv")).unwrap();
    assert_eq!(err.lines().count(), 11);
    // Measured and true x_e agree to the bounds of the shipped datasets.
    for line in err.lines().skip(1) {
        let v: Vec<&str> = line.split(',').collect();
        let (m, t): (f64, f64) = (v[3].parse().unwrap(), v[13].parse().unwrap());
        assert!((m - t).abs() < 1e-3, "{line}");
    }
    assert_eq!(
        std::fs::read_dir(out_dir.join("annotated"))
            .unwrap()
            .count(),
        10
    );
    // The outline is drawn through the detected corners: green there, on a grey frame.
    let first = det.lines().nth(1).unwrap();
    let v: Vec<&str> = first.split(',').collect();
    let (x, y): (f64, f64) = (v[5].parse().unwrap(), v[6].parse().unwrap());
    // Named by zero-padded time stamp: a text sort is a time sort.
    let mut names: Vec<String> = std::fs::read_dir(out_dir.join("annotated"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let stamps: Vec<u64> = names
        .iter()
        .map(|n| n.trim_end_matches(".png").parse().unwrap())
        .collect();
    assert!(stamps.windows(2).all(|w| w[0] < w[1]), "{names:?}");
    assert!(names.iter().all(|n| n.len() == 24), "{names:?}");
    let png = image::open(
        out_dir
            .join("annotated")
            .join(format!("{:020}.png", v[1].parse::<u64>().unwrap())),
    )
    .unwrap()
    .to_rgb8();
    let [r, g, b] = png.get_pixel(x.floor() as u32, y.floor() as u32).0;
    assert!(g > 200 && r < 60 && b < 60, "{r} {g} {b} at {x} {y}");
}

#[test]
fn mission_settle_decision_open_loop_matches_a_brute_force_scan() {
    let tmp = tempfile::tempdir().unwrap();
    let mission = tmp.path().join("m.yaml");
    std::fs::write(
        &mission,
        "name: open-loop\nworld:\n  targets:\n    - name: tag\n      position_m: [3.0, 3.0]\n      \
         mass_kg: 1.0\n      diameter_m: 0.14\n      tags: [{family: tag36h11, id: 0, size_m: 0.12}]\n\
         steps:\n  - name: servo\n    settle: {target: tag, tolerance_m: 0.05, tolerance_deg: 6, dwell_s: 3}\n    \
         timeout_s: 20\n  - name: grab\n    pickup: {target: tag}\n",
    )
    .unwrap();
    let out_dir = tmp.path().join("r");
    let (out, s) = replay_cli(
        &shipped("indoor-approach"),
        &out_dir,
        &["--mission", mission.to_str().unwrap()],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let d = &s["mission"][0];
    // Brute force from errors.csv: the first frame at which every estimate since some frame
    // >= 3 s earlier (and up to now) lies within 0.05 m of [0.42, 0] and 6 deg, with no gap.
    let rows: Vec<(f64, Option<[f64; 3]>)> = std::fs::read_to_string(out_dir.join("errors.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let t = v[1].parse::<f64>().unwrap() / 1e9;
            let est = (!v[7].is_empty()).then(|| {
                [
                    v[7].parse().unwrap(),
                    v[8].parse().unwrap(),
                    v[9].parse().unwrap(),
                ]
            });
            (t, est)
        })
        .collect();
    let inside = |e: &Option<[f64; 3]>| {
        e.is_some_and(|[x, y, psi]: [f64; 3]| {
            (x - 0.42).abs() <= 0.05 && y.abs() <= 0.05 && psi.abs() <= 6f64.to_radians()
        })
    };
    let t0 = rows[0].0;
    let mut want = None;
    'scan: for j in 0..rows.len() {
        for i in 0..=j {
            if rows[i..=j].iter().all(|r| inside(&r.1)) && rows[j].0 - rows[i].0 >= 3.0 - 1e-9 {
                want = Some(rows[j].0 - t0);
                break 'scan;
            }
        }
    }
    let want = want.expect("the indoor approach settles within 0.05 m for 3 s");
    let got = d["settled_after_s"].as_f64().unwrap();
    assert!((got - want).abs() < 1e-6, "{got} vs {want}");
    assert_eq!(d["pickup_step"], "grab");
    assert_eq!(d["pickup_attempt_after_s"].as_f64(), Some(got));
}

/// Writes a 12-frame MJPEG AVI at 7.5 Hz, frame i of grey level 20 i, with its sidecar;
/// returns the file and the byte offsets of the frames' data chunks.
fn grey_ramp_video(dir: &Path) -> (std::path::PathBuf, Vec<usize>) {
    use opencv::core::{Mat, Size, CV_8UC1};
    use opencv::prelude::*;
    use opencv::videoio::VideoWriter;
    let video = dir.join("ramp.avi");
    let fourcc = VideoWriter::fourcc('M', 'J', 'P', 'G').unwrap();
    let mut writer = VideoWriter::new(
        video.to_str().unwrap(),
        fourcc,
        7.5,
        Size::new(64, 48),
        false,
    )
    .unwrap();
    for i in 0..12 {
        let mat =
            Mat::new_rows_cols_with_default(48, 64, CV_8UC1, (i as f64 * 20.0).into()).unwrap();
        writer.write(&mat).unwrap();
    }
    writer.release().unwrap();
    let f = open_dir(&shipped("indoor-approach"));
    let mut sensor = SensorYaml::new(&f.camera, &f.mount, 7.5, "video");
    sensor.resolution = [64, 48];
    sensor.intrinsics = [50.0, 50.0, 31.5, 23.5];
    let sidecar = serde_json::json!({
        "tag_family": "tag36h11",
        "tags": [{"id": 0, "size_m": 0.12}],
        "sensor": sensor,
        "start_time_ns": 1_000_000_000u64,
    });
    std::fs::write(
        dir.join("ramp.yaml"),
        serde_yaml::to_string(&sidecar).unwrap(),
    )
    .unwrap();
    // The frames' `00dc` chunks, in file order; the index at the end repeats the tag.
    let bytes = std::fs::read(&video).unwrap();
    let movi = bytes.windows(4).position(|w| w == b"movi").unwrap();
    let chunks: Vec<usize> = (movi..bytes.len() - 4)
        .filter(|&i| &bytes[i..i + 4] == b"00dc")
        .take(12)
        .collect();
    (video, chunks)
}

/// Frames and skips of a video, as (index, time stamp, grey level or skip reason).
fn video_items(video: &Path) -> Vec<(usize, Option<u64>, String)> {
    open_dir(video)
        .frames
        .map(|item| match item {
            FrameItem::Frame(raw) => {
                let f = raw.decode().unwrap();
                // MJPEG is lossy: the level to the nearest ten.
                let level = (f64::from(f.image.as_raw()[0]) / 10.0).round() * 10.0;
                (f.index, Some(f.timestamp_ns), format!("{level}"))
            }
            FrameItem::Skip(s) => (s.index.unwrap(), s.timestamp_ns, s.reason.name().into()),
        })
        .collect()
}

/// Frame i's time: 1 s plus its presentation time, i / 7.5 s.
fn ramp_stamp(i: usize) -> u64 {
    1_000_000_000 + (i as f64 * 1e9 / 7.5).round() as u64
}

/// A frame whose data is garbage is passed over by the decoder; the next frame's
/// presentation time shows the gap, so the lost frame is a skip at its place and time, and
/// every later frame keeps its own time (it was stamped one period early before).
#[test]
fn a_corrupt_video_frame_is_counted_and_later_frames_keep_their_times() {
    let tmp = tempfile::tempdir().unwrap();
    let (video, chunks) = grey_ramp_video(tmp.path());
    let mut bytes = std::fs::read(&video).unwrap();
    for b in &mut bytes[chunks[4] + 8..chunks[5]] {
        *b = 0x55;
    }
    std::fs::write(&video, &bytes).unwrap();
    let items = video_items(&video);
    let want: Vec<(usize, Option<u64>, String)> = (0..12)
        .map(|i| {
            let what = if i == 4 {
                "corrupt_image".to_string()
            } else {
                format!("{}", i * 20)
            };
            (i, Some(ramp_stamp(i)), what)
        })
        .collect();
    assert_eq!(items, want);
}

/// A video cut short (its last frames' data gone) accounts for the frames its container
/// lists but that never decode.
#[test]
fn a_video_cut_short_accounts_for_the_frames_its_container_lists() {
    let tmp = tempfile::tempdir().unwrap();
    let (video, chunks) = grey_ramp_video(tmp.path());
    let mut bytes = std::fs::read(&video).unwrap();
    for b in &mut bytes[chunks[9] + 8..chunks[11] + 200] {
        *b = 0x55;
    }
    std::fs::write(&video, &bytes).unwrap();
    let items = video_items(&video);
    let read: Vec<usize> = items
        .iter()
        .filter(|(_, _, what)| what != "corrupt_image")
        .map(|(i, _, _)| *i)
        .collect();
    assert_eq!(read, (0..9).collect::<Vec<_>>(), "{items:?}");
    let skipped: Vec<usize> = items
        .iter()
        .filter(|(_, _, what)| what == "corrupt_image")
        .map(|(i, _, _)| *i)
        .collect();
    assert_eq!(skipped, vec![9, 10, 11], "{items:?}");
}

/// A camera mount that is a half turn give or take 1e-12 (a sensor.yaml written with fewer
/// digits) is read as the nearest rotation; the iterative conversion used before never
/// returned for it (a fuzzing find, `tests/data/fuzz/dataset/`).
#[test]
fn a_mount_a_hair_off_a_half_turn_is_read_as_the_nearest_rotation() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/bad/frames-listing-in-time-order/ds/cam0/sensor.yaml");
    let exact: SensorYaml = serde_yaml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mut off = exact.clone();
    assert_eq!(off.T_BS.data[4], -1.0);
    off.T_BS.data[4] = -1.000_000_000_001;
    let (_, a) = exact.to_camera(&path).unwrap();
    let (_, b) = off.to_camera(&path).unwrap();
    let angle = a.T_body_cam.rotation.angle_to(&b.T_body_cam.rotation);
    assert!(angle < 1e-9, "{angle} rad apart");
}

/// Annotated frames say `no tag` when nothing was detected, and only then (the outdoor
/// dataset loses the tag in 11 frames).
#[test]
fn annotated_frames_without_a_detection_say_no_tag() {
    use quadboat::dataset::annotate::status_line;
    let (_, records) = run(
        open_dir(&shipped("outdoor-waves")),
        &ReplaySettings::default(),
    );
    let without: Vec<&FrameRecord> = records.iter().filter(|r| r.detections.is_empty()).collect();
    assert_eq!(without.len(), 11);
    for r in &records {
        assert_eq!(
            status_line(r).contains("no tag"),
            r.detections.is_empty(),
            "{}",
            status_line(r)
        );
    }
}

/// A bag without its sidecar YAML replays with `--family` and `--tag-size` standing in for
/// it: the same detections as with the sidecar (the camera from the bag's CameraInfo); with
/// neither, the error names what may stand in.
#[test]
fn a_bag_without_a_sidecar_takes_the_tag_from_the_options() {
    use quadboat::dataset::TagOption;
    use quadboat::perception::apriltag::TagFamily;
    let tmp = tempfile::tempdir().unwrap();
    let (_, bag) = bag_of_frames(tmp.path(), 4);
    let settings = ReplaySettings::default();
    let (_, with_sidecar) = run(open_topic(&bag, "/cam0/image_raw"), &settings);
    std::fs::remove_file(tmp.path().join("frames.yaml")).unwrap();
    let mut options = OpenOptions {
        topic: Some("/cam0/image_raw".into()),
        tag: None,
    };
    let Err(e) = open(&bag, &options) else {
        panic!("a bag without a sidecar or a tag opened")
    };
    assert!(e.to_string().contains("`--family` and `--tag-size`"), "{e}");
    options.tag = Some(TagOption {
        family: TagFamily::Tag36h11,
        id: 0,
        size_m: 0.12,
    });
    let (s, without) = run(open(&bag, &options).unwrap(), &settings);
    assert_eq!(s.frames_read, 4);
    assert_eq!(corner_rows(&without), corner_rows(&with_sidecar));
    assert_eq!(corner_rows(&without).len(), 4);
}

/// What the Python `mcap-ros2-support` decoder makes of a bag: per topic its schema and the
/// decoded messages' fields the test compares.
const READ_ROS2_BAG: &str = r#"
import json, sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
out = {}
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for schema, channel, message, m in reader.iter_decoded_messages():
        t = out.setdefault(channel.topic, {"schema": schema.name, "messages": []})
        stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        if schema.name == "sensor_msgs/msg/CameraInfo":
            t["messages"].append([stamp, m.width, m.height, list(m.k), list(m.d)])
        elif schema.name == "geometry_msgs/msg/PoseStamped":
            p, q = m.pose.position, m.pose.orientation
            t["messages"].append([stamp, p.x, p.y, p.z, q.w, q.x, q.y, q.z])
        elif schema.name == "sensor_msgs/msg/Image":
            t["messages"].append([stamp, m.width, m.height, m.encoding, len(m.data)])
        else:
            t["messages"].append([stamp, m.format, len(m.data)])
json.dump(out, sys.stdout)
"#;

#[test]
fn a_recording_as_a_bag_replays_like_the_folder_and_decodes_in_python() {
    let tmp = tempfile::tempdir().unwrap();
    let mission = short_mission(tmp.path());
    let record = |out: &Path, extra: &[&str]| {
        let mut args = vec!["record", mission.to_str().unwrap(), "--out"];
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        let o = quadboat(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    for (format, topic, schema) in [
        (
            "jpg",
            "/cam0/image_raw/compressed",
            "sensor_msgs/msg/CompressedImage",
        ),
        ("png", "/cam0/image_raw", "sensor_msgs/msg/Image"),
    ] {
        let folder = tmp.path().join(format!("folder-{format}"));
        let bag = tmp.path().join(format!("rec-{format}.mcap"));
        record(&folder, &["--format", format, "--every", "3"]);
        record(&bag, &["--format", format, "--every", "3", "--bag"]);
        let (fs, f_records) = run(open_dir(&folder), &ReplaySettings::default());
        let (bs, b_records) = run(open_dir(&bag), &ReplaySettings::default());
        assert_eq!(fs.frames_read, 10, "{format}");
        assert_eq!(bs.frames_read, fs.frames_read, "{format}");
        assert_eq!(bs.detections, fs.detections, "{format}");
        assert_eq!(bs.skipped.total, 0, "{format}: {:?}", bs.skipped.entries);
        assert_eq!(corner_rows(&b_records), corner_rows(&f_records), "{format}");
        // Equal exactly, no tolerance: the bag holds the folder's pixels (the same JPEG
        // encoder at the same quality on the same frame, or PNG and mono8 both lossless),
        // its CameraInfo the f64 intrinsics bit for bit, and its sidecar the same T_BS as
        // sensor.yaml; the same inputs to the same deterministic detector, pose and filter.
        let errs = |r: &[FrameRecord]| r.iter().map(|r| r.error).collect::<Vec<_>>();
        assert_eq!(errs(&b_records), errs(&f_records), "{format}");
        assert!(f_records.iter().all(|r| r.error.is_some()), "{format}");

        // An independent reader decodes every message under the written definitions.
        let o = Command::new(venv_python())
            .args(["-c", READ_ROS2_BAG])
            .arg(&bag)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let topics = m.as_object().unwrap();
        assert_eq!(topics.len(), 3, "{format}: {:?}", topics.keys());
        assert_eq!(topics[topic]["schema"], schema);
        let index = std::fs::read_to_string(folder.join("cam0/data.csv")).unwrap();
        let stamps: Vec<u64> = index
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        let images = topics[topic]["messages"].as_array().unwrap();
        let image_stamps: Vec<u64> = images.iter().map(|i| i[0].as_u64().unwrap()).collect();
        assert_eq!(image_stamps, stamps, "{format}");
        let sensor = SensorYaml::load(&folder.join("cam0/sensor.yaml")).unwrap();
        let info = &topics["/cam0/camera_info"]["messages"];
        assert_eq!(info.as_array().unwrap().len(), 1);
        let k: Vec<f64> = serde_json::from_value(info[0][3].clone()).unwrap();
        let [fu, fv, cu, cv] = sensor.intrinsics;
        assert_eq!(k, [fu, 0.0, cu, 0.0, fv, cv, 0.0, 0.0, 1.0]);
        assert_eq!(info[0][1], sensor.resolution[0]);
        // The body pose ground truth: groundtruth/data.csv's rows, as the folder writes them.
        let truth = std::fs::read_to_string(folder.join("groundtruth/data.csv")).unwrap();
        let poses = topics["/ground_truth/body_pose"]["messages"]
            .as_array()
            .unwrap();
        assert_eq!(poses.len(), truth.lines().count() - 1);
        for (line, p) in truth.lines().skip(1).zip(poses) {
            let want: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
            let got: Vec<f64> = serde_json::from_value(p.clone()).unwrap();
            assert_eq!(got, want, "{format}");
        }
    }
    // A bag's name must end in .mcap.
    let o = quadboat(&[
        "record",
        mission.to_str().unwrap(),
        "--bag",
        "--out",
        tmp.path().join("rec.bag").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains(".mcap"));
}
