//! The readers under fuzzing, each with its seeds and how an input is tried: mission,
//! campaign (with its draws), vehicle, dataset folder (its YAML and CSV files), bag sidecar,
//! camera file, CDR messages, MCAP bags and images. An input is tried as a user's file
//! would be: written where the reader expects it, read, and, when accepted, used (a mission's
//! plant built and a second of it run, a campaign's trials drawn, a bag's frames decoded).

use crate::bags::{camera_info_cdr, compressed_cdr, image_cdr, write_bag};
use crate::mutate::{mutate_binary, mutate_png, mutate_yaml};
use quadboat::dataset::cdr::{decode_camera_info, decode_compressed, decode_image};
use quadboat::dataset::{open, FrameItem, OpenOptions, Payload, RawFrame};
use quadboat::eval::runner::trial_mission;
use quadboat::eval::spec::{mission_from_value, Campaign};
use quadboat::model::VehicleParams;
use quadboat::perception::camera::CameraModel;
use quadboat::sim::scenario::{run_mission, SimMission};
use quadboat::telemetry::sink::Discard;
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// How an input was taken: accepted, or refused with a message.
pub type Outcome = Result<(), String>;

/// One reader under fuzzing.
pub struct Target {
    /// Its name: the folder of its regression inputs under `tests/data/fuzz/`.
    pub name: &'static str,
    /// The inputs mutations start from.
    pub seeds: Vec<Vec<u8>>,
    /// Makes an input from a seed.
    pub mutate: fn(&[u8], &mut ChaCha8Rng) -> Vec<u8>,
    /// Tries an input in `dir` (a folder of the target's own, prepared by `prepare`).
    pub run: fn(&[u8], &Path) -> Outcome,
    /// Fills a fresh folder with what the reader needs beside the input.
    pub prepare: fn(&Path),
    /// A refusal's message must hold this (the file it names), when set.
    pub names: Option<&'static str>,
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The files of `dir` whose names end with `ext`, sorted, as bytes.
fn files(dir: &Path, ext: &str) -> Vec<Vec<u8>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    paths.retain(|p| p.to_string_lossy().ends_with(ext));
    paths.sort();
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

/// The `.yaml` files of the repository's folders `dirs`, in order.
fn yaml_seeds(dirs: &[&str]) -> Vec<Vec<u8>> {
    dirs.iter()
        .flat_map(|d| files(&repo().join(d), ".yaml"))
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

fn yaml_mutation(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    mutate_yaml(&String::from_utf8_lossy(seed), rng)
}

/// A 64 x 48 grey PNG of one level.
pub fn grey_png(level: u8) -> Vec<u8> {
    let img = image::GrayImage::from_pixel(64, 48, image::Luma([level]));
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .unwrap();
    out
}

fn shipped_jpeg() -> Vec<u8> {
    let dir = repo().join("datasets/indoor-approach/cam0/data");
    std::fs::read(dir.join("20000000.jpg")).unwrap()
}

// --- missions ---

fn prepare_missions(dir: &Path) {
    copy_dir(&repo().join("vehicles"), &dir.join("vehicles"));
    std::fs::create_dir_all(dir.join("missions")).unwrap();
}

/// Loads the mission; when accepted, builds its plant and runs one simulated second.
fn run_mission_input(input: &[u8], dir: &Path) -> Outcome {
    let path = dir.join("missions/fuzz.yaml");
    std::fs::write(&path, input).unwrap();
    let mut file = SimMission::load(&path).map_err(|e| e.to_string())?;
    let limits = &mut file.mission.limits;
    limits.max_duration_s = limits.max_duration_s.min(1.0);
    run_mission(&file, &dir.join("missions"), None, &mut Discard, |_| {})
        .map(|_| ())
        .map_err(|e| format!("missions/fuzz.yaml: {e}"))
}

fn mission_target() -> Target {
    Target {
        name: "mission",
        seeds: yaml_seeds(&["missions", "tests/data/missions"]),
        mutate: yaml_mutation,
        run: run_mission_input,
        prepare: prepare_missions,
        names: Some("fuzz.yaml"),
    }
}

// --- campaigns ---

fn prepare_campaigns(dir: &Path) {
    prepare_missions(dir);
    copy_dir(&repo().join("missions"), &dir.join("missions"));
    let campaigns = dir.join("campaigns");
    std::fs::create_dir_all(&campaigns).unwrap();
    let short = repo().join("tests/data/campaigns/short-approach.yaml");
    std::fs::copy(short, campaigns.join("short-approach.yaml")).unwrap();
}

/// Loads the campaign and draws the missions of its first trials at every sweep point.
fn run_campaign_input(input: &[u8], dir: &Path) -> Outcome {
    let path = dir.join("campaigns/fuzz.yaml");
    std::fs::write(&path, input).unwrap();
    let campaign = Campaign::load(&path).map_err(|e| e.to_string())?;
    for point in campaign.sweep_points().iter().take(4) {
        for seed in 0..3 {
            let (tree, _) = trial_mission(&campaign, point, seed)?;
            mission_from_value(&tree)?;
        }
    }
    Ok(())
}

fn campaign_target() -> Target {
    Target {
        name: "campaign",
        seeds: yaml_seeds(&["campaigns", "tests/data/campaigns"]),
        mutate: yaml_mutation,
        run: run_campaign_input,
        prepare: prepare_campaigns,
        names: None,
    }
}

// --- vehicles ---

fn run_vehicle_input(input: &[u8], dir: &Path) -> Outcome {
    let path = dir.join("vehicle.yaml");
    std::fs::write(&path, input).unwrap();
    let params = VehicleParams::load(&path).map_err(|e| e.to_string())?;
    quadboat::control::figures::VehicleFigures::compute(&params)
        .map(|_| ())
        .map_err(|e| format!("vehicle.yaml: {e}"))
}

fn vehicle_target() -> Target {
    Target {
        name: "vehicle",
        seeds: yaml_seeds(&["vehicles"]),
        mutate: yaml_mutation,
        run: run_vehicle_input,
        prepare: |_| {},
        names: Some("vehicle.yaml"),
    }
}

// --- dataset folders: dataset.yaml, cam0/sensor.yaml, cam0/data.csv ---

/// The files of a dataset folder an input may stand for, by the input's first byte.
const DATASET_FILES: [&str; 3] = ["dataset.yaml", "cam0/sensor.yaml", "cam0/data.csv"];

fn tiny_sensor_yaml() -> String {
    std::fs::read_to_string(
        repo().join("tests/data/bad/frames-listing-in-time-order/ds/cam0/sensor.yaml"),
    )
    .unwrap()
}

fn prepare_dataset(dir: &Path) {
    let ds = dir.join("ds");
    std::fs::create_dir_all(ds.join("cam0/data")).unwrap();
    for (i, level) in [(1u64, 10u8), (2, 200)] {
        std::fs::write(
            ds.join(format!("cam0/data/{}.png", i * 100_000_000)),
            grey_png(level),
        )
        .unwrap();
    }
}

/// Writes the seed files, then the input over the one it stands for, and replays the
/// folder's frames.
fn run_dataset_input(input: &[u8], dir: &Path) -> Outcome {
    let ds = dir.join("ds");
    let seeds = dataset_files();
    for (name, text) in DATASET_FILES.iter().zip(&seeds) {
        std::fs::write(ds.join(name), &text[1..]).unwrap();
    }
    let which = usize::from(input.first().copied().unwrap_or(0)) % DATASET_FILES.len();
    std::fs::write(
        ds.join(DATASET_FILES[which]),
        input.get(1..).unwrap_or_default(),
    )
    .unwrap();
    drain(&ds, &OpenOptions::default())
}

/// The dataset folder's three files, each prefixed by the byte that selects it.
fn dataset_files() -> Vec<Vec<u8>> {
    let dataset = "name: tiny\ndescription: two grey frames\ntag_family: tag36h11\ntags:\n- id: 0\n  size_m: 0.12\ntarget_id: 0\n";
    let index = "#timestamp [ns],filename\n100000000,100000000.png\n200000000,200000000.png\n";
    [dataset.to_string(), tiny_sensor_yaml(), index.to_string()]
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut b = vec![i as u8];
            b.extend(t.as_bytes());
            b
        })
        .collect()
}

/// Opens a dataset and decodes every frame; an unreadable dataset is a refusal.
fn drain(path: &Path, options: &OpenOptions) -> Outcome {
    let dataset = open(path, options).map_err(|e| e.to_string())?;
    for item in dataset.frames {
        if let FrameItem::Frame(raw) = item {
            let _ = raw.decode();
        }
    }
    Ok(())
}

fn prefixed_yaml_mutation(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut out = vec![seed.first().copied().unwrap_or(0)];
    out.extend(mutate_yaml(
        &String::from_utf8_lossy(seed.get(1..).unwrap_or_default()),
        rng,
    ));
    out
}

fn dataset_target() -> Target {
    Target {
        name: "dataset",
        seeds: dataset_files(),
        mutate: prefixed_yaml_mutation,
        run: run_dataset_input,
        prepare: prepare_dataset,
        names: Some("ds"),
    }
}

// --- bags: the sidecar and the MCAP container ---

/// A bag of a 64 x 48 camera's CameraInfo, two raw 2 x 2 frames (a size the camera does not
/// have) and a 64 x 48 PNG frame.
fn seed_bag() -> Vec<u8> {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("seed.mcap");
    write_bag(
        &path,
        &[
            ("/cam/camera_info", "sensor_msgs/msg/CameraInfo"),
            ("/cam/image_raw", "sensor_msgs/msg/Image"),
            ("/cam/compressed", "sensor_msgs/msg/CompressedImage"),
        ],
        &[
            (0, 1, camera_info_cdr(64, 48, 50.0)),
            (1, 2, image_cdr("mono8", 1)),
            (1, 3, image_cdr("mono8", 2)),
            (2, 4, compressed_cdr("png", &grey_png(30), 3)),
        ],
    );
    std::fs::read(path).unwrap()
}

const SIDECAR: &str = "tag_family: tag36h11\ntags:\n- id: 0\n  size_m: 0.12\n";

fn prepare_bag(dir: &Path) {
    std::fs::write(dir.join("bag.mcap"), seed_bag()).unwrap();
}

fn run_sidecar_input(input: &[u8], dir: &Path) -> Outcome {
    std::fs::write(dir.join("bag.yaml"), input).unwrap();
    let options = OpenOptions {
        topic: Some("/cam/image_raw".into()),
        tag: None,
    };
    drain(&dir.join("bag.mcap"), &options)
}

fn sidecar_target() -> Target {
    let mut with_sensor = SIDECAR.to_string();
    with_sensor.push_str("sensor:\n");
    for line in tiny_sensor_yaml().lines() {
        with_sensor.push_str(&format!("  {line}\n"));
    }
    Target {
        name: "sidecar",
        seeds: vec![SIDECAR.as_bytes().to_vec(), with_sensor.into_bytes()],
        mutate: yaml_mutation,
        run: run_sidecar_input,
        prepare: prepare_bag,
        names: Some("bag"),
    }
}

fn run_mcap_input(input: &[u8], dir: &Path) -> Outcome {
    std::fs::write(dir.join("in.yaml"), SIDECAR).unwrap();
    std::fs::write(dir.join("in.mcap"), input).unwrap();
    for topic in ["/cam/image_raw", "/cam/compressed"] {
        let options = OpenOptions {
            topic: Some(topic.into()),
            tag: None,
        };
        drain(&dir.join("in.mcap"), &options)?;
    }
    Ok(())
}

fn mcap_target() -> Target {
    Target {
        name: "mcap",
        seeds: vec![seed_bag()],
        mutate: mutate_binary,
        run: run_mcap_input,
        prepare: |_| {},
        // The bag or its sidecar.
        names: Some("/in."),
    }
}

// --- camera files ---

const ROS_CAMERA: &str = "image_width: 640\nimage_height: 480\ncamera_name: cam\n\
camera_matrix:\n  rows: 3\n  cols: 3\n  data: [615.17, 0, 312.19, 0, 615.17, 243.44, 0, 0, 1]\n\
distortion_model: plumb_bob\n\
distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, -0.2, 0.001, 0.002, 0]\n";

const OPENCV_CAMERA: &str = "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n\
camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 319.5, 0., 500., 239.5, 0., 0., 1. ]\n\
distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n";

fn run_camera_input(input: &[u8], dir: &Path) -> Outcome {
    let path = dir.join("camera.yaml");
    std::fs::write(&path, input).unwrap();
    let camera = CameraModel::load(&path).map_err(|e| e.to_string())?;
    // Used: a point projected and back.
    let _ = camera.project(&nalgebra::Vector3::new(0.1, -0.2, 1.0));
    Ok(())
}

fn camera_target() -> Target {
    Target {
        name: "camera",
        seeds: vec![ROS_CAMERA.into(), OPENCV_CAMERA.into()],
        mutate: yaml_mutation,
        run: run_camera_input,
        prepare: |_| {},
        names: Some("camera.yaml"),
    }
}

// --- CDR messages ---

/// Decodes the input as each of the three message types; a decoded image is converted.
fn run_cdr_input(input: &[u8], _dir: &Path) -> Outcome {
    let mut refusals = Vec::new();
    match decode_image(input) {
        Ok((_, raw)) => {
            let _ = raw.to_gray();
        }
        Err(e) => refusals.push(e.to_string()),
    }
    match decode_compressed(input) {
        Ok((_, _, data)) => {
            let _ = encoded_frame(data).decode();
        }
        Err(e) => refusals.push(e.to_string()),
    }
    if let Err(e) = decode_camera_info(input) {
        refusals.push(e.to_string());
    }
    match refusals.len() {
        3 => Err(refusals.join("; ")),
        _ if refusals.iter().any(String::is_empty) => Err(String::new()),
        _ => Ok(()),
    }
}

fn cdr_target() -> Target {
    Target {
        name: "cdr",
        seeds: vec![
            image_cdr("mono8", 1),
            image_cdr("rgb8", 2),
            image_cdr("bgra8", 3),
            compressed_cdr("png", &grey_png(40), 4),
            camera_info_cdr(64, 48, 50.0),
        ],
        mutate: mutate_binary,
        run: run_cdr_input,
        prepare: |_| {},
        names: None,
    }
}

// --- images ---

fn encoded_frame(bytes: Vec<u8>) -> RawFrame {
    RawFrame {
        index: 0,
        timestamp_ns: 0,
        place: "fuzz image".into(),
        payload: Payload::Encoded(bytes),
        truth: None,
    }
}

fn run_image_input(input: &[u8], _dir: &Path) -> Outcome {
    encoded_frame(input.to_vec())
        .decode()
        .map(|_| ())
        .map_err(|s| format!("{}: {}", s.place, s.detail))
}

fn image_mutation(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    if seed.starts_with(b"\x89PNG") && rand::Rng::gen_ratio(rng, 1, 2) {
        mutate_png(seed, rng)
    } else {
        mutate_binary(seed, rng)
    }
}

fn image_target() -> Target {
    let rgb = {
        let img = image::RgbImage::from_pixel(64, 48, image::Rgb([10, 200, 30]));
        let mut out = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    };
    Target {
        name: "image",
        seeds: vec![grey_png(0), rgb, shipped_jpeg()],
        mutate: image_mutation,
        run: run_image_input,
        prepare: |_| {},
        names: Some("fuzz image"),
    }
}

/// Every target, in the order they run.
pub fn all() -> Vec<Target> {
    vec![
        mission_target(),
        campaign_target(),
        vehicle_target(),
        dataset_target(),
        sidecar_target(),
        camera_target(),
        cdr_target(),
        mcap_target(),
        image_target(),
    ]
}
