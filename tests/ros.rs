//! The ROS 2 plant over Zenoh on loopback: every message type through a real Zenoh link, the
//! engine against an independent ROS node (eclipse-zenoh and rosbags in Python), the indoor
//! pickup as two processes (`sim serve` + `run --plant ros2`), and a watch on every socket
//! those processes open: TCP on 127.0.0.1 only, never UDP.

use crate::support::{testdata, venv_python};
use quadboat::ros::msgs::{self, JointState, MsgType, Pose3};
use quadboat::ros::node::RosNode;
use quadboat::ros::spec::{ZenohMode, ZenohSpec};
use quadboat::ros::wire::{self, Qos};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::net::Ipv4Addr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A TCP port on 127.0.0.1 that was free a moment ago.
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

fn quadboat_bin() -> &'static str {
    env!("CARGO_BIN_EXE_quadboat")
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// What one socket of a process is, from `/proc/<pid>/net/*`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct SocketUse {
    table: &'static str,
    local: String,
    remote: String,
}

/// `0100007F:1F90` (the kernel's little-endian IPv4) as `127.0.0.1`; IPv6 as hex.
fn address(hex: &str) -> String {
    let ip = hex.split(':').next().unwrap_or("");
    if ip.len() == 8 {
        let v = u32::from_str_radix(ip, 16).unwrap_or(0);
        Ipv4Addr::from(v.swap_bytes()).to_string()
    } else {
        ip.to_string()
    }
}

/// Every inet socket `pid` holds now, by the table it is in (sockets of other families, such
/// as Unix sockets, are in none of these tables).
fn inet_sockets(pid: u32) -> Vec<SocketUse> {
    let Ok(fds) = std::fs::read_dir(format!("/proc/{pid}/fd")) else {
        return Vec::new();
    };
    let inodes: Vec<String> = fds
        .filter_map(|e| std::fs::read_link(e.ok()?.path()).ok())
        .filter_map(|l| {
            let s = l.to_string_lossy().to_string();
            s.strip_prefix("socket:[")?
                .strip_suffix(']')
                .map(str::to_string)
        })
        .collect();
    let mut found = Vec::new();
    for table in ["tcp", "tcp6", "udp", "udp6", "raw", "raw6"] {
        let Ok(text) = std::fs::read_to_string(format!("/proc/{pid}/net/{table}")) else {
            continue;
        };
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split_whitespace().collect();
            if f.len() > 9 && inodes.iter().any(|i| i == f[9]) {
                found.push(SocketUse {
                    table,
                    local: address(f[1]),
                    remote: address(f[2]),
                });
            }
        }
    }
    found
}

/// Fails unless every socket seen is TCP over IPv4 loopback (or a listener's unset remote).
fn assert_loopback_tcp_only(seen: &[SocketUse], who: &str) {
    assert!(
        seen.iter().any(|s| s.table == "tcp"),
        "{who}: no TCP socket seen at all (the watch saw nothing): {seen:?}"
    );
    for s in seen {
        assert_eq!(s.table, "tcp", "{who} opened a non-TCP/IPv4 socket: {s:?}");
        assert_eq!(s.local, "127.0.0.1", "{who} bound beyond loopback: {s:?}");
        assert!(
            s.remote == "127.0.0.1" || s.remote == "0.0.0.0",
            "{who} reached beyond loopback: {s:?}"
        );
    }
}

/// Watches the sockets of `children` until the first one listed ends (or `limit` passes);
/// returns what each held, deduplicated.
fn watch_sockets(children: &mut [(&str, &mut Child)], limit: Duration) -> Vec<Vec<SocketUse>> {
    let mut seen: Vec<Vec<SocketUse>> = vec![Vec::new(); children.len()];
    let start = Instant::now();
    loop {
        for (i, (_, c)) in children.iter().enumerate() {
            for s in inet_sockets(c.id()) {
                if !seen[i].contains(&s) {
                    seen[i].push(s);
                }
            }
        }
        if children[0].1.try_wait().unwrap().is_some() || start.elapsed() > limit {
            return seen;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// Starts `quadboat sim serve MISSION` as the router on `endpoint`, with `extra` arguments;
/// its output is piped (its summary) unless `quiet`.
fn spawn_server(mission: &Path, endpoint: &str, extra: &[&str], quiet: bool) -> Child {
    let pipe = || if quiet { Stdio::null() } else { Stdio::piped() };
    Command::new(quadboat_bin())
        .args(["sim", "serve"])
        .arg(mission)
        .args(["--router", "--listen", endpoint])
        .args(extra)
        .stdout(pipe())
        .stderr(pipe())
        .spawn()
        .unwrap()
}

/// Starts `quadboat run MISSION --plant ros2 --connect ENDPOINT --out OUT` with `extra`
/// arguments.
fn spawn_engine(mission: &Path, endpoint: &str, out: &Path, extra: &[&str]) -> Child {
    Command::new(quadboat_bin())
        .arg("run")
        .arg(mission)
        .args(["--plant", "ros2", "--quiet", "--connect", endpoint])
        .args(extra)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn the_indoor_pickup_succeeds_as_two_processes_over_loopback() {
    pickup_over_loopback(&repo("missions/pickup-indoor.yaml"));
}

#[test]
fn the_pickup_succeeds_over_compressed_images_odometry_and_newtons() {
    let dir = tempfile::tempdir().unwrap();
    let mission = dir.path().join("pickup-indoor.yaml");
    let text = std::fs::read_to_string(repo("missions/pickup-indoor.yaml")).unwrap()
        + "plant:\n  ros2:\n    thrust_units: newtons\n    topics:\n      \
           image_type: sensor_msgs/msg/CompressedImage\n      pose_type: nav_msgs/msg/Odometry\n";
    std::fs::write(&mission, text).unwrap();
    pickup_over_loopback(&mission);
}

/// Runs `mission` (the indoor pickup, perhaps with other plant settings) as `sim serve` +
/// `run --plant ros2` and checks that it succeeds on both sides, over loopback TCP alone.
fn pickup_over_loopback(mission: &Path) {
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let out = tempfile::tempdir().unwrap();
    let mut server = spawn_server(mission, &endpoint, &[], false);
    let mut engine = spawn_engine(
        mission,
        &endpoint,
        &out.path().join("run"),
        &["--use-sim-time"],
    );
    let seen = watch_sockets(
        &mut [("engine", &mut engine), ("sim serve", &mut server)],
        Duration::from_secs(240),
    );
    let engine_out = engine.wait_with_output().unwrap();
    let server_out = server.wait_with_output().unwrap();
    let text = |b: &[u8]| String::from_utf8_lossy(b).to_string();
    assert!(
        engine_out.status.success(),
        "engine: {}\n{}\nserver: {}",
        text(&engine_out.stdout),
        text(&engine_out.stderr),
        text(&server_out.stderr)
    );
    let summary = read_json(&out.path().join("run/summary.json"));
    assert_eq!(summary["outcome"], "success");
    let steps: Vec<&str> = summary["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["outcome"].as_str().unwrap())
        .collect();
    assert_eq!(steps, ["success"; 5]);
    // The simulator's truth, on the server's side: the buoy was captured and let go in the
    // shore zone.
    assert!(server_out.status.success(), "{}", text(&server_out.stderr));
    let served: Value = serde_json::from_str(text(&server_out.stdout).trim()).unwrap();
    assert_eq!(served["ended"], "mission_end: success", "{served}");
    assert_eq!(served["captures"], 1);
    assert_eq!(served["contacts"], 0);
    assert_eq!(served["targets"][0]["delivered"], true, "{served}");
    assert_eq!(served["targets"][0]["carried"], false, "{served}");
    let run_s = summary["duration_s"].as_f64().unwrap();
    let sim_s = served["sim_time_s"].as_f64().unwrap();
    assert!(
        (run_s - sim_s).abs() < 0.05,
        "engine {run_s} s, simulator {sim_s} s"
    );
    // Every camera frame the engine took in has a measured latency.
    let link = read_json(&out.path().join("run/ros_link.json"));
    assert!(link["frames"].as_u64().unwrap() > 300, "{}", link["frames"]);
    assert_eq!(link["dropped"].as_array().unwrap().len(), 0);
    assert_loopback_tcp_only(&seen[0], "the engine");
    assert_loopback_tcp_only(&seen[1], "sim serve");
    // The server is the router: it listens on the one endpoint it was given.
    assert!(
        seen[1]
            .iter()
            .any(|s| s.remote == "0.0.0.0" && s.local == "127.0.0.1"),
        "{:?}",
        seen[1]
    );
}

/// Starts `tests/ros_peer.py` as the router on `port`, returns it once it serves.
fn start_peer(port: u16, out: &Path) -> Child {
    let image = testdata("apriltag/visp-realsense/AprilTag.png");
    let mut peer = Command::new(venv_python())
        .arg(repo("tests/ros_peer.py"))
        .arg(port.to_string())
        .arg(image)
        .arg(out)
        .args(["--seconds", "60"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(peer.stdout.as_mut().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert_eq!(line.trim(), "ready", "the Python peer did not start");
    peer
}

#[test]
fn an_independent_ros_node_and_the_engine_understand_each_other() {
    let port = free_port();
    let dir = tempfile::tempdir().unwrap();
    let peer_json = dir.path().join("peer.json");
    let mut peer = start_peer(port, &peer_json);
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let run_dir = dir.path().join("run");
    let mission = repo("tests/data/ros/peer-mission.yaml");
    let mut engine = spawn_engine(&mission, &endpoint, &run_dir, &[]);
    let seen = watch_sockets(&mut [("engine", &mut engine)], Duration::from_secs(60));
    let engine_out = engine.wait_with_output().unwrap();
    let status = peer.wait().unwrap();
    assert!(status.success());
    let text = |b: &[u8]| String::from_utf8_lossy(b).to_string();
    // The engine consumed the peer's camera and pose: tag 8 of the real image was found
    // (the search step succeeds only on a detection) and the pose estimate is the peer's.
    assert!(
        engine_out.status.success(),
        "{}{}",
        text(&engine_out.stdout),
        text(&engine_out.stderr)
    );
    let link = read_json(&run_dir.join("ros_link.json"));
    assert!(link["frames"].as_u64().unwrap() >= 1);
    let telemetry = std::fs::read_to_string(run_dir.join("telemetry.csv")).unwrap();
    let mut rows = csv::Reader::from_reader(telemetry.as_bytes());
    let headers = rows.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let last = rows.records().last().unwrap().unwrap();
    let est = |name: &str| last[col(name)].parse::<f64>().unwrap();
    let got = read_json(&peer_json);
    let pose: Vec<f64> = got["pose"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        (est("est_x_m") - pose[0]).abs() < 1e-6,
        "{}",
        est("est_x_m")
    );
    assert!((est("est_y_m") - pose[1]).abs() < 1e-6);
    assert!((est("est_psi_rad") - pose[2]).abs() < 1e-6);
    assert_loopback_tcp_only(&seen[0], "the engine");
    check_what_the_peer_heard(&got);
}

/// The peer's record: the engine's tokens, the commands decoded by rosbags, their
/// attachments against an independent XXH3 of the tokens, and the mission's events.
fn check_what_the_peer_heard(got: &Value) {
    let tokens: Vec<&str> = got["tokens"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    let engine: Vec<&str> = tokens
        .iter()
        .copied()
        .filter(|t| t.contains("/%quadboat/engine"))
        .collect();
    let has = |kind: &str, topic: &str, ty: &MsgType| {
        engine.iter().copied().find(|t| {
            t.contains(&format!(
                "/{kind}/%/%quadboat/engine/{}/{}/{}/",
                wire::mangle(topic),
                ty.dds_name(),
                ty.rihs01()
            ))
        })
    };
    assert!(
        engine.iter().any(|t| t.ends_with("/NN/%/%quadboat/engine")),
        "{engine:?}"
    );
    for (topic, ty) in [
        ("/quadboat/camera/image_raw", msgs::IMAGE),
        ("/quadboat/camera/camera_info", msgs::CAMERA_INFO),
        ("/quadboat/pose", msgs::POSE_STAMPED),
        ("/quadboat/joint_states", msgs::JOINT_STATE),
        ("/quadboat/payload/held", msgs::BOOL),
    ] {
        assert!(
            has("MS", topic, &ty).is_some(),
            "no subscriber token for {topic}: {engine:?}"
        );
    }
    let thrusters = has(
        "MP",
        "/quadboat/thrusters/command",
        &msgs::FLOAT64_MULTI_ARRAY,
    )
    .unwrap();
    let rates = has("MP", "/quadboat/joints/rate_command", &msgs::JOINT_STATE).unwrap();
    assert!(has("MP", "/quadboat/mission/state", &msgs::STRING).is_some());
    // Commands, decoded by rosbags: four duty cycles in the regulators' band, the first the
    // neutral 7.45 % of the safe command sent on connecting; 16 named joint rates.
    let thrust = got["thrusters"].as_array().unwrap();
    assert!(thrust.len() >= 10, "{}", thrust.len());
    for t in thrust {
        let t: Vec<f64> = t
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(t.len(), 4);
        assert!(t.iter().all(|d| (6.1..=8.8).contains(d)), "{t:?}");
    }
    let rate = &got["joint_rates"][0];
    let names: Vec<&str> = rate["name"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 16);
    assert_eq!((names[0], names[15]), ("leg1_hee", "leg4_aee"));
    assert_eq!(rate["velocity"].as_array().unwrap().len(), 16);
    // Attachments: 33 bytes, sequence numbers 1, 2, 3.., the GID of the publisher's token
    // (by Python's xxhash, and by ours).
    for (topic, token) in [("thrusters", thrusters), ("joint_rates", rates)] {
        assert_eq!(
            got["gid_owner"][topic],
            serde_json::json!([token]),
            "{topic}"
        );
        let gid = wire::gid(token);
        let hex: Vec<String> = gid.iter().map(|b| format!("{b:02x}")).collect();
        for (i, a) in got["attachments"][topic]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            let a = a.as_str().unwrap();
            assert_eq!(a.len(), 66, "{a}");
            let seq = u64::from_str_radix(&a[..16], 16).unwrap().swap_bytes();
            assert_eq!(seq, i as u64 + 1, "{topic}");
            assert_eq!(&a[32..34], "10");
            assert_eq!(&a[34..], hex.concat(), "{topic}: GID");
        }
    }
    let kinds: Vec<&str> = got["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds.last(), Some(&"mission_end"), "{kinds:?}");
    assert!(kinds.contains(&"step_started"), "{kinds:?}");
    assert_eq!(got["ended_by_mission"], true);
}

/// Two nodes on one loopback router: `peer` publishes, `router` subscribes.
fn loopback_pair() -> (RosNode, RosNode) {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let router = ZenohSpec {
        mode: ZenohMode::Router,
        connect: vec![],
        listen: vec![endpoint.clone()],
        ..ZenohSpec::default()
    };
    let peer = ZenohSpec {
        connect: vec![endpoint],
        ..ZenohSpec::default()
    };
    let a = RosNode::open(&router, 0, "/t", "listener").unwrap();
    let b = RosNode::open(&peer, 0, "/t", "talker").unwrap();
    (a, b)
}

#[test]
fn every_message_type_crosses_a_zenoh_link_with_its_attachment() {
    let (listener, talker) = loopback_pair();
    let camera = quadboat::perception::camera::CameraModel::pinhole(8, 6, 10.0, 11.0, 3.5, 2.5);
    let image = image::GrayImage::from_fn(8, 6, |x, y| image::Luma([(x * 30 + y) as u8]));
    let pose = Pose3 {
        position: [1.0, -2.0, 0.5],
        orientation_xyzw: [0.0, 0.0, 0.6, 0.8],
    };
    let js = JointState {
        stamp_ns: 5_000_000_007,
        frame_id: "base_link".into(),
        name: vec!["a".into(), "bc".into()],
        position: vec![0.1, -0.2],
        velocity: vec![1.5, 2.5],
        effort: vec![],
    };
    let odom = msgs::Odometry {
        stamp_ns: 9,
        frame_id: "map".into(),
        child_frame_id: "base_link".into(),
        pose,
        pose_covariance: core::array::from_fn(|i| i as f64),
        linear_mps: [0.1, 0.2, 0.3],
        angular_radps: [0.0, 0.0, 0.4],
        twist_covariance: [0.5; 36],
    };
    let payloads: Vec<(MsgType, Vec<u8>)> = vec![
        (msgs::IMAGE, msgs::encode_mono8(1, "cam", &image)),
        (
            msgs::COMPRESSED_IMAGE,
            msgs::encode_compressed(2, "cam", "png", &[1, 2, 3]),
        ),
        (
            msgs::CAMERA_INFO,
            msgs::encode_camera_info(3, "cam", &camera),
        ),
        (
            msgs::POSE_STAMPED,
            msgs::encode_pose_stamped(4, "map", &pose),
        ),
        (msgs::ODOMETRY, msgs::encode_odometry(&odom)),
        (msgs::JOINT_STATE, msgs::encode_joint_state(&js)),
        (msgs::BOOL, msgs::encode_bool(true)),
        (
            msgs::FLOAT64_MULTI_ARRAY,
            msgs::encode_f64_multi_array("thrusters", &[6.5, 7.0, 8.0, 8.5]),
        ),
        (msgs::STRING, msgs::encode_string("hello, ROS")),
        (msgs::CLOCK, msgs::encode_clock(12_345_678_901)),
    ];
    assert_eq!(payloads.len(), msgs::ALL.len());
    let mut subs = BTreeMap::new();
    for (ty, _) in &payloads {
        let topic = format!("/t/{}", ty.name.replace('/', "_"));
        subs.insert(
            ty.name,
            listener.subscriber(&topic, *ty, Qos::TOPIC).unwrap(),
        );
    }
    let mut pubs: Vec<_> = payloads
        .iter()
        .map(|(ty, _)| {
            talker
                .publisher(
                    &format!("/t/{}", ty.name.replace('/', "_")),
                    *ty,
                    Qos::TOPIC,
                )
                .unwrap()
        })
        .collect();
    // Declarations take a moment to reach the other side; send until the first sample lands.
    let first = &subs[msgs::IMAGE.name];
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut sent_first = 0;
    loop {
        pubs[0].put(payloads[0].1.clone()).unwrap();
        sent_first += 1;
        if first.recv_timeout(Duration::from_millis(100)).is_some() || Instant::now() > deadline {
            break;
        }
    }
    std::thread::sleep(Duration::from_millis(300));
    first.drain();
    let mut received = BTreeMap::new();
    for (i, (p, (ty, payload))) in pubs.iter_mut().zip(&payloads).enumerate() {
        let sent = p.put(payload.clone()).unwrap();
        let got = subs[ty.name]
            .recv_timeout(Duration::from_secs(5))
            .unwrap_or_else(|| panic!("{} never arrived", ty.name));
        assert_eq!(&got.payload, payload, "{}", ty.name);
        let a = got
            .attachment
            .unwrap_or_else(|| panic!("{}: no attachment", ty.name));
        assert_eq!(a, sent, "{}", ty.name);
        let expected_seq = if i == 0 { sent_first + 1 } else { 1 };
        assert_eq!(a.sequence_number, expected_seq, "{}", ty.name);
        assert_eq!(a.source_gid, p.gid());
        received.insert(ty.name, got.payload);
    }
    // And what arrived decodes to what was sent.
    let back = |ty: MsgType| received[ty.name].clone();
    assert!(msgs::decode_bool(&back(msgs::BOOL)).unwrap());
    assert_eq!(
        msgs::decode_string(&back(msgs::STRING)).unwrap(),
        "hello, ROS"
    );
    assert_eq!(
        msgs::decode_f64_multi_array(&back(msgs::FLOAT64_MULTI_ARRAY)).unwrap(),
        [6.5, 7.0, 8.0, 8.5]
    );
    let (_, raw) = msgs::decode_image(&back(msgs::IMAGE)).unwrap();
    assert_eq!(raw.to_gray().unwrap(), image);
    let (_, format, data) = msgs::decode_compressed(&back(msgs::COMPRESSED_IMAGE)).unwrap();
    assert_eq!(
        (format.as_str(), data.as_slice()),
        ("png", [1u8, 2, 3].as_slice())
    );
    let info = msgs::decode_camera_info(&back(msgs::CAMERA_INFO)).unwrap();
    assert_eq!(
        quadboat::dataset::mcap::camera_of_info(&info).unwrap(),
        camera
    );
    assert_eq!(
        msgs::decode_joint_state(&back(msgs::JOINT_STATE)).unwrap(),
        js
    );
    assert_eq!(
        msgs::decode_odometry(&back(msgs::ODOMETRY)).unwrap().1,
        odom
    );
    assert_eq!(
        msgs::decode_clock(&back(msgs::CLOCK)).unwrap(),
        12_345_678_901
    );
    assert_eq!(
        msgs::decode_pose_stamped(&back(msgs::POSE_STAMPED))
            .unwrap()
            .1,
        pose
    );
}

#[test]
fn a_silent_plant_is_reported_with_its_topic_and_router() {
    let port = free_port();
    let dir = tempfile::tempdir().unwrap();
    let mission = dir.path().join("m.yaml");
    let text = std::fs::read_to_string(repo("tests/data/ros/peer-mission.yaml")).unwrap()
        + "plant: {ros2: {startup_timeout_s: 0.5}}\n";
    std::fs::write(&mission, text).unwrap();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let out = crate::support::quadboat(&[
        "run",
        mission.to_str().unwrap(),
        "--plant",
        "ros2",
        "--connect",
        &endpoint,
        "--out",
        dir.path().join("run").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("no message on /quadboat/pose (geometry_msgs/msg/PoseStamped) within 0.5 s"),
        "{err}"
    );
    assert!(err.contains(&endpoint), "{err}");
    // Nothing ran, so nothing was written.
    assert!(!dir.path().join("run").exists());
}

#[test]
fn an_endpoint_on_every_interface_is_refused_before_anything_opens() {
    let dir = tempfile::tempdir().unwrap();
    let mission = dir.path().join("m.yaml");
    let text = std::fs::read_to_string(repo("tests/data/ros/peer-mission.yaml")).unwrap()
        + "plant:\n  ros2:\n    zenoh: {listen: [\"tcp/0.0.0.0:7447\"]}\n";
    std::fs::write(&mission, text).unwrap();
    let out = crate::support::quadboat(&["check", mission.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("plant.ros2.zenoh.listen[0]"), "{err}");
    assert!(err.contains("allow_all_interfaces"), "{err}");
    let serve = crate::support::quadboat(&[
        "sim",
        "serve",
        mission.to_str().unwrap(),
        "--listen",
        "tcp/[::]:0",
    ]);
    let err = String::from_utf8_lossy(&serve.stderr);
    assert!(!serve.status.success());
    assert!(err.contains("allow_all_interfaces"), "{err}");
}

#[test]
fn a_free_running_server_paces_a_run_by_the_wall_clock() {
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let out = tempfile::tempdir().unwrap();
    let mission = repo("tests/data/ros/approach-free-run.yaml");
    let server = spawn_server(
        &mission,
        &endpoint,
        &["--free-run", "--real-time-factor", "2"],
        false,
    );
    let started = Instant::now();
    let engine = crate::support::quadboat(&[
        "run",
        mission.to_str().unwrap(),
        "--plant",
        "ros2",
        "--use-sim-time",
        "--quiet",
        "--connect",
        &endpoint,
        "--out",
        out.path().join("run").to_str().unwrap(),
    ]);
    let wall_s = started.elapsed().as_secs_f64();
    let served = server.wait_with_output().unwrap();
    assert!(
        engine.status.success(),
        "{}{}",
        String::from_utf8_lossy(&engine.stdout),
        String::from_utf8_lossy(&engine.stderr)
    );
    let summary = read_json(&out.path().join("run/summary.json"));
    let mission_s = summary["duration_s"].as_f64().unwrap();
    // Paced: the run took at least its simulated time over the real-time factor.
    assert!(mission_s > 5.0, "{mission_s}");
    assert!(
        wall_s >= mission_s / 2.0 * 0.95,
        "{wall_s} s of wall time for {mission_s} s"
    );
    let served: Value =
        serde_json::from_str(String::from_utf8_lossy(&served.stdout).trim()).unwrap();
    assert_eq!(served["ended"], "mission_end: success", "{served}");
}

#[test]
fn a_simulators_stamps_are_refused_on_the_wall_clock() {
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let out = tempfile::tempdir().unwrap();
    let mission = repo("tests/data/ros/approach-free-run.yaml");
    let mut server = spawn_server(&mission, &endpoint, &[], true);
    let engine = crate::support::quadboat(&[
        "run",
        mission.to_str().unwrap(),
        "--plant",
        "ros2",
        "--connect",
        &endpoint,
        "--out",
        out.path().join("run").to_str().unwrap(),
    ]);
    let _ = server.kill();
    let _ = server.wait();
    let err = String::from_utf8_lossy(&engine.stderr);
    assert!(!engine.status.success());
    assert!(err.contains("from the wall clock"), "{err}");
    assert!(err.contains("--use-sim-time"), "{err}");
}

/// Runs `program args` under strace, recording every socket, bind, connect and sendto of it
/// and its threads into `log`.
fn traced(log: &Path, program: &str, args: &[&str]) -> Command {
    assert!(
        Path::new("/usr/bin/strace").exists(),
        "/usr/bin/strace is missing: run scripts/setup (it installs the strace package)"
    );
    let mut c = Command::new("/usr/bin/strace");
    c.args([
        "-f",
        "--seccomp-bpf",
        "-qq",
        "-e",
        "trace=socket,bind,connect,sendto,sendmsg",
        "-o",
    ])
    .arg(log)
    .arg(program)
    .args(args);
    c
}

/// Every network call in a strace log that is not TCP over IPv4 loopback (Unix and netlink
/// sockets, which never leave the host, are allowed), and how many loopback addresses it used.
fn beyond_loopback(log: &Path) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(log).unwrap();
    let mut bad = Vec::new();
    let mut loopback = 0;
    for line in text.lines() {
        let call = line.split_once(' ').map_or(line, |(_, c)| c.trim_start());
        if call.starts_with("socket(") {
            let local = call.starts_with("socket(AF_UNIX") || call.starts_with("socket(AF_NETLINK");
            let tcp4 = call.starts_with("socket(AF_INET, SOCK_STREAM");
            if !(local || tcp4) {
                bad.push(call.to_string());
            }
        } else if call.contains("sa_family=AF_INET6") {
            bad.push(call.to_string());
        } else if let Some(rest) = call.split("sin_addr=inet_addr(\"").nth(1) {
            if rest.starts_with("127.0.0.1\"") {
                loopback += 1;
            } else {
                bad.push(call.to_string());
            }
        }
    }
    (bad, loopback)
}

#[test]
fn no_process_of_a_served_run_opens_udp_or_an_address_beyond_loopback() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let dir = tempfile::tempdir().unwrap();
    let mission = repo("tests/data/ros/approach-free-run.yaml");
    let mission = mission.to_str().unwrap();
    let (server_log, engine_log) = (
        dir.path().join("server.strace"),
        dir.path().join("engine.strace"),
    );
    let server = traced(
        &server_log,
        quadboat_bin(),
        &["sim", "serve", mission, "--router", "--listen", &endpoint],
    )
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let out = dir.path().join("run");
    let engine = traced(
        &engine_log,
        quadboat_bin(),
        &[
            "run",
            mission,
            "--plant",
            "ros2",
            "--use-sim-time",
            "--quiet",
            "--connect",
            &endpoint,
            "--out",
            out.to_str().unwrap(),
        ],
    )
    .output()
    .unwrap();
    let served = server.wait_with_output().unwrap();
    assert!(
        engine.status.success(),
        "{}{}\n{}",
        String::from_utf8_lossy(&engine.stdout),
        String::from_utf8_lossy(&engine.stderr),
        String::from_utf8_lossy(&served.stderr)
    );
    for (who, log) in [("the engine", &engine_log), ("sim serve", &server_log)] {
        let (bad, loopback) = beyond_loopback(log);
        assert!(bad.is_empty(), "{who}: {bad:#?}");
        assert!(
            loopback > 0,
            "{who}: the trace saw no loopback address at all"
        );
    }
}
