//! The ROS 2 link's cost: one message from publication to its reader over a Zenoh session on
//! loopback (a router node and a peer node in this process, TCP on 127.0.0.1), for the
//! largest message of a run (a 640 x 480 `mono8` image, 307 kB) and a small one (the 16-joint
//! rate command). The engine's own frame-to-command latency across two processes is measured
//! by `quadboat run --plant ros2` itself (`ros_link.json`; BENCHMARKS.md).
//!
//! Baseline in the same run: encoding and decoding the same message without the link, the
//! work every sample costs in any case.

use criterion::{criterion_group, Criterion};
use quadboat::ros::msgs::{self, JointState};
use quadboat::ros::node::{RosNode, RosPublisher, RosSubscriber};
use quadboat::ros::spec::{ZenohMode, ZenohSpec};
use quadboat::ros::wire::Qos;
use std::time::{Duration, Instant};

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("a loopback port");
    l.local_addr().expect("its address").port()
}

fn image_payload() -> Vec<u8> {
    let image = image::GrayImage::from_fn(640, 480, |x, y| image::Luma([((x ^ y) & 0xff) as u8]));
    msgs::encode_mono8(1, "camera_optical_frame", &image)
}

fn rates_payload() -> Vec<u8> {
    msgs::encode_joint_state(&JointState {
        stamp_ns: 1,
        frame_id: "base_link".into(),
        name: quadboat::ros::spec::default_joint_names(),
        position: Vec::new(),
        velocity: (0..16).map(f64::from).collect(),
        effort: Vec::new(),
    })
}

/// Two nodes on one loopback router, and a connected publisher/subscriber pair per topic.
struct Link {
    _router: RosNode,
    _peer: RosNode,
    pairs: Vec<(RosPublisher, RosSubscriber)>,
}

fn link() -> Link {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let router = RosNode::open(
        &ZenohSpec {
            mode: ZenohMode::Router,
            connect: vec![],
            listen: vec![endpoint.clone()],
            ..ZenohSpec::default()
        },
        0,
        "/bench",
        "reader",
    )
    .expect("the router opens");
    let peer = RosNode::open(
        &ZenohSpec {
            connect: vec![endpoint],
            ..ZenohSpec::default()
        },
        0,
        "/bench",
        "writer",
    )
    .expect("the peer opens");
    let mut pairs = Vec::new();
    for (topic, ty) in [
        ("/bench/image", msgs::IMAGE),
        ("/bench/rates", msgs::JOINT_STATE),
    ] {
        let sub = router
            .subscriber(topic, ty, Qos::TOPIC)
            .expect("subscriber");
        let mut publ = peer.publisher(topic, ty, Qos::TOPIC).expect("publisher");
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            publ.put(vec![0, 1, 0, 0]).expect("put");
            if sub.recv_timeout(Duration::from_millis(50)).is_some() || Instant::now() > deadline {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(100));
        sub.drain();
        pairs.push((publ, sub));
    }
    Link {
        _router: router,
        _peer: peer,
        pairs,
    }
}

fn decode_image(payload: &[u8]) {
    msgs::decode_image(payload).expect("the image decodes");
}

fn decode_rates(payload: &[u8]) {
    msgs::decode_joint_state(payload).expect("the joint rates decode");
}

/// A message to time: how it is made and read.
type Case = (&'static str, fn() -> Vec<u8>, fn(&[u8]));

fn bench(c: &mut Criterion) {
    let mut link = link();
    let cases: [Case; 2] = [
        ("image_640x480", image_payload, decode_image),
        ("joint_rates", rates_payload, decode_rates),
    ];
    let mut g = c.benchmark_group("ros_link");
    for (i, (name, encode, decode)) in cases.into_iter().enumerate() {
        g.bench_function(format!("codec_only/{name}"), |b| {
            b.iter(|| decode(&encode()))
        });
        let (publ, sub) = &mut link.pairs[i];
        g.bench_function(format!("publish_to_reader/{name}"), |b| {
            b.iter(|| {
                publ.put(encode()).expect("put");
                let got = sub
                    .recv_timeout(Duration::from_secs(5))
                    .expect("it arrives");
                decode(&got.payload);
            });
        });
    }
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
