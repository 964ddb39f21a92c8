//! The `plant.ros2` section of a mission file: which Zenoh network to join and how, the ROS
//! names the engine and the simulator server use (namespace, nodes, topics, types, frames,
//! joint names), the thruster units, the clock, and how long to wait for a silent link. Both
//! processes of a two-process run read the same section, so they agree on every name.
//!
//! Every field has a default (the README's table); the defaults join a router on
//! `tcp/127.0.0.1:7447` as a peer that listens on a free loopback port, with multicast
//! scouting off. An endpoint that would bind or reach every interface (`0.0.0.0`, `[::]`) is
//! refused unless `zenoh.allow_all_interfaces` says so.

use crate::config::{check_range, RangeError, Validate};
use crate::ros::msgs::{self, MsgType};
use crate::ros::wire::resolve_topic;
use serde::{Deserialize, Serialize};

/// The plant section of a mission: the ROS 2 plant's settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// The ROS 2 plant (`quadboat run --plant ros2`, `quadboat sim serve`).
    #[serde(default)]
    pub ros2: RosSpec,
}

/// How the session meets the Zenoh network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZenohMode {
    /// A peer that reaches a router for discovery (as ROS nodes do).
    Peer,
    /// A client of a router (all traffic through it).
    Client,
    /// The router itself (others connect to its listen endpoints).
    Router,
}

impl ZenohMode {
    /// The mode as Zenoh's configuration spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Peer => "peer",
            Self::Client => "client",
            Self::Router => "router",
        }
    }
}

/// The Zenoh session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZenohSpec {
    /// Peer (default), client or router.
    pub mode: ZenohMode,
    /// Endpoints to connect to (`tcp/<address>:<port>`; the router of rmw_zenoh by default).
    pub connect: Vec<String>,
    /// Endpoints to listen on (a free loopback port by default).
    pub listen: Vec<String>,
    /// Find peers by UDP multicast (off: these links are TCP only).
    pub multicast_scouting: bool,
    /// Accept endpoints on every interface (`0.0.0.0`, `[::]`).
    pub allow_all_interfaces: bool,
}

/// The router rmw_zenoh's nodes connect to.
pub const DEFAULT_ROUTER: &str = "tcp/127.0.0.1:7447";

impl Default for ZenohSpec {
    fn default() -> Self {
        Self {
            mode: ZenohMode::Peer,
            connect: vec![DEFAULT_ROUTER.to_string()],
            listen: vec!["tcp/127.0.0.1:0".to_string()],
            multicast_scouting: false,
            allow_all_interfaces: false,
        }
    }
}

/// Checks that `endpoint` is `tcp/<host>:<port>` and, unless `all_interfaces`, names one
/// interface.
fn check_endpoint(field: &str, endpoint: &str, all_interfaces: bool) -> Result<(), RangeError> {
    let expected = "an endpoint tcp/<address>:<port>, such as tcp/127.0.0.1:7447";
    let Some(address) = endpoint.strip_prefix("tcp/") else {
        return Err(RangeError::new(
            field,
            endpoint,
            format!("{expected} (only the TCP transport is built in)"),
        ));
    };
    let address = address.split('#').next().unwrap_or(address);
    let (host, port) = address
        .rsplit_once(':')
        .ok_or_else(|| RangeError::new(field, endpoint, expected))?;
    if port.parse::<u16>().is_err() {
        return Err(RangeError::new(field, endpoint, expected));
    }
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        return Err(RangeError::new(field, endpoint, expected));
    }
    // A name is resolved as Zenoh will resolve it (`0` is 0.0.0.0); an IPv4 address mapped
    // into IPv6 counts as the IPv4 one.
    let addresses: Vec<std::net::IpAddr> = match host.parse::<std::net::IpAddr>() {
        Ok(ip) => vec![ip],
        Err(_) => std::net::ToSocketAddrs::to_socket_addrs(&(host, 0))
            .map_err(|e| {
                RangeError::new(
                    field,
                    endpoint,
                    format!("{expected} (`{host}` does not resolve: {e})"),
                )
            })?
            .map(|a| a.ip())
            .collect(),
    };
    let every = addresses
        .iter()
        .any(|ip| ip.to_canonical().is_unspecified());
    if every && !all_interfaces {
        return Err(RangeError::new(
            field,
            endpoint,
            "an address of one interface (tcp/127.0.0.1:<port>), or \
             `zenoh.allow_all_interfaces: true` to open every interface",
        ));
    }
    Ok(())
}

impl Validate for ZenohSpec {
    fn validate(&self) -> Result<(), RangeError> {
        for (name, list) in [("connect", &self.connect), ("listen", &self.listen)] {
            for (i, e) in list.iter().enumerate() {
                check_endpoint(&format!("{name}[{i}]"), e, self.allow_all_interfaces)?;
            }
        }
        if self.mode == ZenohMode::Router && self.listen.is_empty() {
            return Err(RangeError::new(
                "listen",
                "[]",
                "at least one endpoint for a router to listen on",
            ));
        }
        Ok(())
    }
}

/// Where the engine's time comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockSource {
    /// The wall clock: a live vehicle (message stamps are wall-clock times).
    Wall,
    /// The ROS clock topic (`use_sim_time`): a simulator sets the pace.
    Ros,
}

/// What the thruster command's four numbers are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThrustUnits {
    /// PWM duty cycles, percent (the boat's regulators).
    DutyPct,
    /// Forces, newtons (a plant that maps them itself, as a Gazebo thruster plugin does).
    Newtons,
}

/// The topics, relative to the namespace unless they start with `/`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Topics {
    /// Camera images.
    pub image: String,
    /// Their type: `sensor_msgs/msg/Image` or `sensor_msgs/msg/CompressedImage`.
    pub image_type: String,
    /// The camera's calibration (`sensor_msgs/msg/CameraInfo`).
    pub camera_info: String,
    /// The pose fix.
    pub pose: String,
    /// Its type: `geometry_msgs/msg/PoseStamped` or `nav_msgs/msg/Odometry`.
    pub pose_type: String,
    /// The joint encoders (`sensor_msgs/msg/JointState`, positions).
    pub joint_states: String,
    /// The payload switch (`std_msgs/msg/Bool`, true while a target is held).
    pub payload_held: String,
    /// The thruster command (`std_msgs/msg/Float64MultiArray`, four numbers).
    pub thrusters: String,
    /// The joint rate command (`sensor_msgs/msg/JointState`, velocities).
    pub joint_rates: String,
    /// Let go of the payload (`std_msgs/msg/Bool`, true once).
    pub release: String,
    /// The mission's state: its events as JSON (`std_msgs/msg/String`).
    pub mission_state: String,
    /// The ROS clock (`rosgraph_msgs/msg/Clock`).
    pub clock: String,
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            image: "camera/image_raw".into(),
            image_type: msgs::IMAGE.name.into(),
            camera_info: "camera/camera_info".into(),
            pose: "pose".into(),
            pose_type: msgs::POSE_STAMPED.name.into(),
            joint_states: "joint_states".into(),
            payload_held: "payload/held".into(),
            thrusters: "thrusters/command".into(),
            joint_rates: "joints/rate_command".into(),
            release: "payload/release".into(),
            mission_state: "mission/state".into(),
            clock: "/clock".into(),
        }
    }
}

/// Frame ids written into the headers of what the processes publish.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Frames {
    /// The inertial frame of pose fixes (x east, y north, z up).
    pub world: String,
    /// The body frame (x forward, y left, z up).
    pub body: String,
    /// The camera's optical frame (x right, y down, z along the axis).
    pub camera: String,
}

impl Default for Frames {
    fn default() -> Self {
        Self {
            world: "map".into(),
            body: "base_link".into(),
            camera: "camera_optical_frame".into(),
        }
    }
}

/// The ROS 2 plant's settings (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RosSpec {
    /// The ROS domain (`ROS_DOMAIN_ID`).
    pub domain_id: u32,
    /// The nodes' namespace.
    pub namespace: String,
    /// The engine's node name.
    pub engine_node: String,
    /// The simulator server's node name.
    pub sim_node: String,
    /// The Zenoh session.
    pub zenoh: ZenohSpec,
    /// The engine's clock: `wall` for a live vehicle, `ros` to follow the clock topic.
    pub clock: ClockSource,
    /// The topics.
    pub topics: Topics,
    /// The frame ids.
    pub frames: Frames,
    /// What the thruster command's numbers are.
    pub thrust_units: ThrustUnits,
    /// The 16 joint names, leg 1 to 4, each HEE, HFE, KFE, AEE.
    pub joint_names: Vec<String>,
    /// How long the engine waits for the first message of every sensor stream, s.
    pub startup_timeout_s: f64,
    /// How long the engine waits for the clock to reach the next tick before it gives up, s.
    pub clock_timeout_s: f64,
}

/// The default joint names: `leg1_hee` .. `leg4_aee`.
pub fn default_joint_names() -> Vec<String> {
    (1..=4)
        .flat_map(|leg| ["hee", "hfe", "kfe", "aee"].map(|j| format!("leg{leg}_{j}")))
        .collect()
}

impl Default for RosSpec {
    fn default() -> Self {
        Self {
            domain_id: 0,
            namespace: "/quadboat".into(),
            engine_node: "engine".into(),
            sim_node: "sim".into(),
            zenoh: ZenohSpec::default(),
            clock: ClockSource::Wall,
            topics: Topics::default(),
            frames: Frames::default(),
            thrust_units: ThrustUnits::DutyPct,
            joint_names: default_joint_names(),
            startup_timeout_s: 10.0,
            clock_timeout_s: 5.0,
        }
    }
}

/// Checks a ROS name: not empty, only letters, digits, `_` and `/` (and a leading `~`).
fn check_name(field: &str, name: &str) -> Result<(), RangeError> {
    let body = name.strip_prefix("~/").unwrap_or(name);
    let ok = !body.is_empty()
        && !body.contains("//")
        && body
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/');
    if ok {
        Ok(())
    } else {
        Err(RangeError::new(
            field,
            format!("{name:?}"),
            "a ROS name: letters, digits, `_` and `/` (a relative name goes under the namespace)",
        ))
    }
}

impl Validate for RosSpec {
    fn validate(&self) -> Result<(), RangeError> {
        self.zenoh.validate().map_err(|e| e.within("zenoh"))?;
        check_range("domain_id", f64::from(self.domain_id), 0.0, 232.0)?;
        if self.namespace != "/" {
            check_name("namespace", &self.namespace)?;
        }
        check_name("engine_node", &self.engine_node)?;
        check_name("sim_node", &self.sim_node)?;
        if self.engine_node == self.sim_node {
            return Err(RangeError::new(
                "sim_node",
                format!("{:?}", self.sim_node),
                "a name other than engine_node's",
            ));
        }
        let t = &self.topics;
        for (field, name) in t.names() {
            check_name(&format!("topics.{field}"), name)?;
        }
        if ![msgs::IMAGE.name, msgs::COMPRESSED_IMAGE.name].contains(&t.image_type.as_str()) {
            return Err(RangeError::new(
                "topics.image_type",
                &t.image_type,
                "sensor_msgs/msg/Image or sensor_msgs/msg/CompressedImage",
            ));
        }
        if ![msgs::POSE_STAMPED.name, msgs::ODOMETRY.name].contains(&t.pose_type.as_str()) {
            return Err(RangeError::new(
                "topics.pose_type",
                &t.pose_type,
                "geometry_msgs/msg/PoseStamped or nav_msgs/msg/Odometry",
            ));
        }
        if self.joint_names.len() != 16 {
            return Err(RangeError::new(
                "joint_names",
                format!("{} names", self.joint_names.len()),
                "16 names: legs 1 to 4, each HEE, HFE, KFE, AEE",
            ));
        }
        for (i, a) in self.joint_names.iter().enumerate() {
            if self.joint_names[..i].contains(a) {
                return Err(RangeError::new(
                    format!("joint_names[{i}]"),
                    a,
                    "a name no other joint has",
                ));
            }
        }
        check_range("startup_timeout_s", self.startup_timeout_s, 0.1, 3600.0)?;
        check_range("clock_timeout_s", self.clock_timeout_s, 0.1, 3600.0)
    }
}

impl Topics {
    /// Every topic's name with its field's.
    pub fn names(&self) -> [(&'static str, &String); 10] {
        [
            ("image", &self.image),
            ("camera_info", &self.camera_info),
            ("pose", &self.pose),
            ("joint_states", &self.joint_states),
            ("payload_held", &self.payload_held),
            ("thrusters", &self.thrusters),
            ("joint_rates", &self.joint_rates),
            ("release", &self.release),
            ("mission_state", &self.mission_state),
            ("clock", &self.clock),
        ]
    }
}

impl RosSpec {
    /// `name` resolved under the namespace for `node` (module docs of [`resolve_topic`]).
    pub fn topic(&self, node: &str, name: &str) -> String {
        resolve_topic(&self.namespace, node, name)
    }

    /// The image topic's type.
    pub fn image_type(&self) -> MsgType {
        MsgType::by_name(&self.topics.image_type).unwrap_or(msgs::IMAGE)
    }

    /// The pose topic's type.
    pub fn pose_type(&self) -> MsgType {
        MsgType::by_name(&self.topics.pose_type).unwrap_or(msgs::POSE_STAMPED)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_loopback_only() {
        let s = RosSpec::default();
        s.validate().unwrap();
        assert_eq!(s.zenoh.connect, ["tcp/127.0.0.1:7447"]);
        assert_eq!(s.zenoh.listen, ["tcp/127.0.0.1:0"]);
        assert!(!s.zenoh.multicast_scouting);
        assert_eq!(s.joint_names.len(), 16);
        assert_eq!(
            (s.joint_names[0].as_str(), s.joint_names[15].as_str()),
            ("leg1_hee", "leg4_aee")
        );
        assert_eq!(
            s.topic(&s.engine_node, &s.topics.image),
            "/quadboat/camera/image_raw"
        );
        assert_eq!(s.topic(&s.engine_node, &s.topics.clock), "/clock");
    }

    #[test]
    fn endpoints_on_every_interface_need_consent() {
        let mut z = ZenohSpec {
            listen: vec!["tcp/0.0.0.0:7447".into()],
            ..ZenohSpec::default()
        };
        let e = z.validate().unwrap_err();
        assert_eq!(e.field, "listen[0]");
        assert!(e.expected.contains("allow_all_interfaces"), "{e}");
        for every in ["tcp/[::]:0", "tcp/0:7447", "tcp/[::ffff:0.0.0.0]:7447"] {
            z.listen = vec![every.into()];
            assert!(z.validate().is_err(), "{every}");
        }
        z.listen = vec!["tcp/localhost:7447".into()];
        z.validate().unwrap();
        z.listen = vec!["tcp/[::ffff:0.0.0.0]:7447".into()];
        z.allow_all_interfaces = true;
        z.validate().unwrap();
        let udp = ZenohSpec {
            connect: vec!["udp/127.0.0.1:7447".into()],
            ..ZenohSpec::default()
        };
        assert!(udp
            .validate()
            .unwrap_err()
            .expected
            .contains("only the TCP"));
        for bad in ["tcp/127.0.0.1", "tcp/127.0.0.1:99999", "tcp/:7447"] {
            let z = ZenohSpec {
                connect: vec![bad.into()],
                ..ZenohSpec::default()
            };
            assert_eq!(z.validate().unwrap_err().field, "connect[0]", "{bad}");
        }
    }

    #[test]
    fn bad_names_types_and_joints_are_named() {
        let mut s = RosSpec::default();
        s.topics.pose_type = "geometry_msgs/msg/Pose".into();
        assert_eq!(s.validate().unwrap_err().field, "topics.pose_type");
        let mut s = RosSpec::default();
        s.topics.image = "camera image".into();
        assert_eq!(s.validate().unwrap_err().field, "topics.image");
        let mut s = RosSpec::default();
        s.joint_names[3] = "leg1_hee".into();
        assert_eq!(s.validate().unwrap_err().field, "joint_names[3]");
        let mut s = RosSpec::default();
        s.joint_names.pop();
        assert_eq!(s.validate().unwrap_err().field, "joint_names");
        let mut s = RosSpec::default();
        s.sim_node = s.engine_node.clone();
        assert_eq!(s.validate().unwrap_err().field, "sim_node");
    }
}
