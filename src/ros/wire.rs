//! rmw_zenoh's wire format: how a ROS 2 node on the Zenoh middleware names its data, announces
//! its entities and marks every sample, so that ROS nodes and this crate's nodes read each
//! other (Jazzy 0.2.4 and later, Kilted, Lyrical).
//!
//! - A topic's data travels on the key `<domain>/<topic>/<dds type>/RIHS01_<hash>`: the topic
//!   without its leading and trailing `/`, the type in its DDS spelling
//!   (`sensor_msgs::msg::dds_::Image_`) and the type's REP-2011 hash
//!   ([`crate::ros::msgs::MsgType`]). The payload is a CDR message: the 4-byte encapsulation
//!   header `00 01 00 00`, then little-endian CDR.
//! - Every sample carries a 33-byte attachment ([`Attachment`]): the publisher's sequence
//!   number (i64 LE, from 1), the source time (i64 LE, ns since the Unix epoch), the length
//!   byte `0x10` and the 16-byte GID of the publisher. ROS subscribers drop a sample without it.
//! - Each node, publisher and subscriber declares a liveliness token ([`node_token`],
//!   [`endpoint_token`]) under `@ros2_lv/<domain>/<zid>/<nid>/<eid>/<NN|MP|MS>/`, then the
//!   enclave, namespace and node name, and for endpoints the topic, type, hash and QoS
//!   ([`Qos::encode`]). Names have each `/` replaced by `%`; an empty name is `%`. The ROS graph
//!   (`ros2 topic list`) is built from these tokens, and newer ROS releases publish images only
//!   once a subscriber's token is seen.
//! - An entity's GID is the XXH3-128 hash of its liveliness key, low 64 bits first, each half
//!   little endian ([`gid`]).

use crate::ros::msgs::MsgType;

/// The key prefix of every liveliness token.
pub const ADMIN_SPACE: &str = "@ros2_lv";

/// The length of a sample's attachment, bytes.
pub const ATTACHMENT_LEN: usize = 33;

/// The length of a GID, bytes.
pub const GID_LEN: usize = 16;

/// `name` with every `/` replaced by `%`, and `%` for an empty name (a key chunk may be
/// neither empty nor hold a `/`).
pub fn mangle(name: &str) -> String {
    if name.is_empty() {
        "%".to_string()
    } else {
        name.replace('/', "%")
    }
}

/// `name` without one leading and one trailing `/`.
fn strip_slashes(name: &str) -> &str {
    let name = name.strip_prefix('/').unwrap_or(name);
    name.strip_suffix('/').unwrap_or(name)
}

/// The key a topic's samples travel on: `<domain>/<topic>/<dds type>/RIHS01_<hash>`, with
/// `topic` fully qualified (`/quadboat/pose`).
pub fn topic_key(domain_id: u32, topic: &str, ty: &MsgType) -> String {
    format!(
        "{domain_id}/{}/{}/{}",
        strip_slashes(topic),
        ty.dds_name(),
        ty.rihs01()
    )
}

/// A ROS 2 QoS reliability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    /// Delivery is retried (rmw_zenoh's default).
    Reliable,
    /// Samples may be dropped (the sensor-data profile).
    BestEffort,
}

/// A ROS 2 QoS durability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// Late joiners get the last samples.
    TransientLocal,
    /// Only samples published after a subscriber joined reach it (rmw_zenoh's default since
    /// 0.5.0, so in every release with the 33-byte attachment).
    Volatile,
}

/// The QoS of an endpoint, as far as a token tells it: history is keep-last of `depth`;
/// deadline, lifespan and liveliness are ROS's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// Keep-last depth.
    pub depth: u32,
}

/// rmw_zenoh's default depth (a profile asking for depth 0 gets this).
pub const DEFAULT_DEPTH: u32 = 42;

impl Qos {
    /// rmw_zenoh's defaults: reliable, volatile, keep last 42.
    pub const RMW_DEFAULT: Qos = Qos {
        reliability: Reliability::Reliable,
        durability: Durability::Volatile,
        depth: DEFAULT_DEPTH,
    };

    /// ROS's default profile for topics (`rclcpp::QoS(10)`): reliable, volatile, keep last 10.
    pub const TOPIC: Qos = Qos {
        reliability: Reliability::Reliable,
        durability: Durability::Volatile,
        depth: 10,
    };

    /// ROS's sensor-data profile: best effort, volatile, keep last 5.
    pub const SENSOR_DATA: Qos = Qos {
        reliability: Reliability::BestEffort,
        durability: Durability::Volatile,
        depth: 5,
    };

    /// The token's QoS part:
    /// `<reliability>:<durability>:<history>,<depth>:<deadline s>,<ns>:<lifespan s>,<ns>:<liveliness>,<lease s>,<ns>`
    /// with every field equal to rmw_zenoh's default left empty, and the policies by their
    /// numbers in `rmw/types.h` (reliable 1, best effort 2; transient local 1, volatile 2).
    pub fn encode(&self) -> String {
        let d = Self::RMW_DEFAULT;
        let reliability = match self.reliability {
            r if r == d.reliability => "",
            Reliability::Reliable => "1",
            Reliability::BestEffort => "2",
        };
        let durability = match self.durability {
            x if x == d.durability => "",
            Durability::TransientLocal => "1",
            Durability::Volatile => "2",
        };
        let depth = if self.depth == d.depth {
            String::new()
        } else {
            self.depth.to_string()
        };
        format!("{reliability}:{durability}:,{depth}:,:,:,,")
    }
}

/// What kind of entity a token announces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntityKind {
    /// A node (`NN`).
    Node,
    /// A publisher (`MP`).
    Publisher,
    /// A subscription (`MS`).
    Subscription,
}

impl EntityKind {
    /// The token's two letters.
    pub fn code(self) -> &'static str {
        match self {
            Self::Node => "NN",
            Self::Publisher => "MP",
            Self::Subscription => "MS",
        }
    }
}

/// A node as its tokens name it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeName {
    /// The ROS domain (`ROS_DOMAIN_ID`).
    pub domain_id: u32,
    /// The Zenoh session's id, as Zenoh prints it (lowercase hex).
    pub zid: String,
    /// The node's id within its session.
    pub node_id: u32,
    /// The namespace (`/` or `/quadboat`).
    pub namespace: String,
    /// The node's name.
    pub name: String,
}

impl NodeName {
    /// `<admin>/<domain>/<zid>/<nid>/<eid>/<kind>/<enclave>/<namespace>/<name>`; the
    /// namespace `/` is written `%` like an empty one.
    fn prefix(&self, entity_id: u32, kind: EntityKind) -> String {
        let namespace = strip_slashes(&self.namespace);
        let namespace = if namespace.is_empty() {
            "%".to_string()
        } else {
            mangle(&format!("/{namespace}"))
        };
        format!(
            "{ADMIN_SPACE}/{}/{}/{}/{entity_id}/{}/%/{namespace}/{}",
            self.domain_id,
            self.zid,
            self.node_id,
            kind.code(),
            mangle(&self.name)
        )
    }
}

/// The node's own token (its entity id is its node id).
pub fn node_token(node: &NodeName) -> String {
    node.prefix(node.node_id, EntityKind::Node)
}

/// The token of a publisher or subscription `entity_id` of `node` on `topic` (fully
/// qualified).
pub fn endpoint_token(
    node: &NodeName,
    entity_id: u32,
    kind: EntityKind,
    topic: &str,
    ty: &MsgType,
    qos: &Qos,
) -> String {
    let topic = topic.strip_suffix('/').unwrap_or(topic);
    format!(
        "{}/{}/{}/{}/{}",
        node.prefix(entity_id, kind),
        mangle(topic),
        ty.dds_name(),
        ty.rihs01(),
        qos.encode()
    )
}

/// The GID of the entity whose liveliness key is `token`: XXH3-128 of the key's bytes, the
/// low 64 bits then the high 64 bits, each little endian.
pub fn gid(token: &str) -> [u8; GID_LEN] {
    xxhash_rust::xxh3::xxh3_128(token.as_bytes()).to_le_bytes()
}

/// The attachment of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// The publisher's count of samples, from 1.
    pub sequence_number: i64,
    /// When it was published, ns since the Unix epoch.
    pub source_timestamp_ns: i64,
    /// The publisher's GID.
    pub source_gid: [u8; GID_LEN],
}

/// An attachment that is not rmw_zenoh's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("attachment of {len} bytes is not rmw_zenoh's ({ATTACHMENT_LEN} bytes: two i64 and a 16-byte GID): {why}")]
pub struct AttachmentError {
    /// Its length.
    pub len: usize,
    /// What is wrong.
    pub why: &'static str,
}

impl Attachment {
    /// The 33 bytes: sequence number, source time, the GID's length (16) and the GID.
    pub fn encode(&self) -> [u8; ATTACHMENT_LEN] {
        let mut out = [0u8; ATTACHMENT_LEN];
        out[..8].copy_from_slice(&self.sequence_number.to_le_bytes());
        out[8..16].copy_from_slice(&self.source_timestamp_ns.to_le_bytes());
        out[16] = GID_LEN as u8;
        out[17..].copy_from_slice(&self.source_gid);
        out
    }

    /// Reads the bytes [`Attachment::encode`] writes.
    ///
    /// # Errors
    /// [`AttachmentError`] for another length or a GID length other than 16.
    pub fn decode(bytes: &[u8]) -> Result<Self, AttachmentError> {
        let len = bytes.len();
        if len != ATTACHMENT_LEN {
            return Err(AttachmentError {
                len,
                why: "wrong length",
            });
        }
        if usize::from(bytes[16]) != GID_LEN {
            return Err(AttachmentError {
                len,
                why: "the GID's length byte is not 16",
            });
        }
        let i64_at = |at: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&bytes[at..at + 8]);
            i64::from_le_bytes(b)
        };
        let mut source_gid = [0u8; GID_LEN];
        source_gid.copy_from_slice(&bytes[17..]);
        Ok(Self {
            sequence_number: i64_at(0),
            source_timestamp_ns: i64_at(8),
            source_gid,
        })
    }
}

/// A topic name resolved as ROS resolves it: an absolute name (`/clock`) stays, a relative
/// one (`camera/image_raw`) goes under `namespace` (`/quadboat/camera/image_raw`), and a
/// `~/` name under the node (`/quadboat/engine/state`).
pub fn resolve_topic(namespace: &str, node: &str, name: &str) -> String {
    let ns = strip_slashes(namespace);
    let join = |base: &str, rest: &str| {
        if base.is_empty() {
            format!("/{rest}")
        } else {
            format!("/{base}/{rest}")
        }
    };
    if name.starts_with('/') {
        name.to_string()
    } else if let Some(rest) = name.strip_prefix("~/") {
        join(&join(ns, node)[1..], rest)
    } else {
        join(ns, name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::msgs;

    fn talker() -> NodeName {
        NodeName {
            domain_id: 0,
            zid: "8b4fe4b9a8f4a43ed8f1f7b2c1d2e3f4".into(),
            node_id: 0,
            namespace: "/".into(),
            name: "talker".into(),
        }
    }

    #[test]
    fn a_data_key_names_domain_topic_type_and_hash() {
        assert_eq!(
            topic_key(0, "/chatter", &msgs::STRING),
            "0/chatter/std_msgs::msg::dds_::String_/\
             RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
        assert_eq!(
            topic_key(7, "/quadboat/camera/image_raw/", &msgs::IMAGE),
            "7/quadboat/camera/image_raw/sensor_msgs::msg::dds_::Image_/\
             RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
        );
    }

    #[test]
    fn tokens_of_a_node_and_its_endpoints() {
        let node = talker();
        assert_eq!(
            node_token(&node),
            "@ros2_lv/0/8b4fe4b9a8f4a43ed8f1f7b2c1d2e3f4/0/0/NN/%/%/talker"
        );
        // ROS's default topic profile differs from rmw_zenoh's in its depth alone.
        assert_eq!(
            endpoint_token(
                &node,
                10,
                EntityKind::Publisher,
                "/chatter",
                &msgs::STRING,
                &Qos::TOPIC
            ),
            "@ros2_lv/0/8b4fe4b9a8f4a43ed8f1f7b2c1d2e3f4/0/10/MP/%/%/talker/%chatter/\
             std_msgs::msg::dds_::String_/\
             RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18/::,10:,:,:,,"
        );
        let boat = NodeName {
            namespace: "/quadboat".into(),
            name: "engine".into(),
            ..talker()
        };
        let sub = endpoint_token(
            &boat,
            3,
            EntityKind::Subscription,
            "/quadboat/camera/image_raw",
            &msgs::IMAGE,
            &Qos::SENSOR_DATA,
        );
        assert!(
            sub.starts_with("@ros2_lv/0/8b4fe4b9a8f4a43ed8f1f7b2c1d2e3f4/0/3/MS/%/%quadboat/engine/%quadboat%camera%image_raw/sensor_msgs::msg::dds_::Image_/RIHS01_d31d41a9"),
            "{sub}"
        );
        assert!(sub.ends_with("/2::,5:,:,:,,"), "{sub}");
    }

    #[test]
    fn the_qos_part_lists_only_what_differs_from_rmw_zenohs_defaults() {
        assert_eq!(Qos::RMW_DEFAULT.encode(), "::,:,:,:,,");
        let keep_7 = Qos {
            depth: 7,
            ..Qos::RMW_DEFAULT
        };
        assert_eq!(keep_7.encode(), "::,7:,:,:,,");
        let best_effort = Qos {
            reliability: Reliability::BestEffort,
            ..Qos::RMW_DEFAULT
        };
        assert_eq!(best_effort.encode(), "2::,:,:,:,,");
        let latched = Qos {
            durability: Durability::TransientLocal,
            ..Qos::RMW_DEFAULT
        };
        assert_eq!(latched.encode(), ":1:,:,:,:,,");
    }

    #[test]
    fn the_attachment_is_33_bytes_laid_out_by_hand() {
        let a = Attachment {
            sequence_number: 1,
            source_timestamp_ns: 0x0102_0304_0506_0708,
            source_gid: core::array::from_fn(|i| 0xA0 + i as u8),
        };
        let bytes = a.encode();
        let mut expected = vec![1, 0, 0, 0, 0, 0, 0, 0];
        expected.extend([8, 7, 6, 5, 4, 3, 2, 1]);
        expected.push(16);
        expected.extend(0xA0..=0xAF);
        assert_eq!(bytes.to_vec(), expected);
        assert_eq!(Attachment::decode(&bytes), Ok(a));
        assert_eq!(Attachment::decode(&bytes[..32]).unwrap_err().len, 32);
        let mut bad = bytes;
        bad[16] = 15;
        assert!(Attachment::decode(&bad).is_err());
    }

    #[test]
    fn the_attachment_is_what_zenoh_exts_serializer_writes() {
        let a = Attachment {
            sequence_number: 42,
            source_timestamp_ns: 1_765_000_000_123_456_789,
            source_gid: gid("@ros2_lv/0/1/0/1/MP/%/%/n/%t/x/y/z"),
        };
        let mut s = zenoh_ext::ZSerializer::new();
        s.serialize(a.sequence_number);
        s.serialize(a.source_timestamp_ns);
        s.serialize(a.source_gid.as_slice());
        assert_eq!(s.finish().to_bytes().as_ref(), a.encode().as_slice());
    }

    #[test]
    fn the_gid_is_the_xxh3_128_of_the_token_low_half_first() {
        // XXH3-128 of the empty input is 99aa06d3014798d86001c324468d497f (canonical,
        // high half first); its GID stores the low half first, little endian.
        assert_eq!(
            gid(""),
            [
                0x7f, 0x49, 0x8d, 0x46, 0x24, 0xc3, 0x01, 0x60, 0xd8, 0x98, 0x47, 0x01, 0xd3, 0x06,
                0xaa, 0x99
            ]
        );
        assert_ne!(gid("a"), gid("b"));
    }

    #[test]
    fn topic_names_resolve_as_in_ros() {
        assert_eq!(
            resolve_topic("/quadboat", "engine", "pose"),
            "/quadboat/pose"
        );
        assert_eq!(resolve_topic("/quadboat/", "engine", "/clock"), "/clock");
        assert_eq!(resolve_topic("/", "engine", "pose"), "/pose");
        assert_eq!(resolve_topic("", "engine", "a/b"), "/a/b");
        assert_eq!(
            resolve_topic("/quadboat", "engine", "~/state"),
            "/quadboat/engine/state"
        );
        assert_eq!(mangle(""), "%");
        assert_eq!(mangle("/a/b"), "%a%b");
    }
}
