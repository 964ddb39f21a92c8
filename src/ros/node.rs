//! A ROS 2 node on Zenoh, as rmw_zenoh makes one: a Zenoh session opened from a
//! [`ZenohSpec`] (TCP only, endpoints pinned, multicast scouting off unless asked), the node's
//! liveliness token, and publishers and subscribers that declare their own tokens, put every
//! sample with its attachment and read the attachments of what they receive
//! ([`crate::ros::wire`]).
//!
//! The API is blocking: Zenoh runs its own threads, a subscriber keeps the latest samples in
//! a ring of its QoS depth (older ones are dropped, never the link blocked), and a publisher's
//! `put` returns once the sample is queued.

use crate::ros::msgs::MsgType;
use crate::ros::spec::{ZenohMode, ZenohSpec};
use crate::ros::wire::{self, Attachment, EntityKind, NodeName, Qos, Reliability};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use zenoh::handlers::{RingChannel, RingChannelHandler};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;
use zenoh::Wait;

/// An error of the Zenoh link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The session could not be configured or opened.
    #[error("opening the Zenoh session ({mode} connect {connect:?} listen {listen:?}): {why}")]
    Open {
        /// Its mode.
        mode: &'static str,
        /// Where it connects.
        connect: Vec<String>,
        /// Where it listens.
        listen: Vec<String>,
        /// Zenoh's reason.
        why: String,
    },
    /// An entity could not be declared or a sample not sent.
    #[error("{what} on {topic}: {why}")]
    Entity {
        /// What was being done.
        what: &'static str,
        /// The topic.
        topic: String,
        /// Zenoh's reason.
        why: String,
    },
}

/// The Zenoh configuration of `spec`: its mode and endpoints and nothing Zenoh would add on
/// its own (multicast scouting off unless asked; no default listen address on every
/// interface).
///
/// # Errors
/// [`LinkError::Open`] when Zenoh rejects a value.
pub fn zenoh_config(spec: &ZenohSpec) -> Result<zenoh::Config, LinkError> {
    let fail = |why: String| LinkError::Open {
        mode: spec.mode.as_str(),
        connect: spec.connect.clone(),
        listen: spec.listen.clone(),
        why,
    };
    let list = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
    let mut c = zenoh::Config::default();
    let settings = [
        ("mode", format!("\"{}\"", spec.mode.as_str())),
        ("connect/endpoints", list(&spec.connect)),
        ("listen/endpoints", list(&spec.listen)),
        (
            "scouting/multicast/enabled",
            spec.multicast_scouting.to_string(),
        ),
    ];
    for (key, value) in settings {
        c.insert_json5(key, &value)
            .map_err(|e| fail(format!("{key} = {value}: {e}")))?;
    }
    if spec.mode == ZenohMode::Router {
        // A router stamps samples as rmw_zenohd's does (publication caches need it).
        c.insert_json5(
            "timestamping/enabled",
            "{ router: true, peer: true, client: true }",
        )
        .map_err(|e| fail(format!("timestamping: {e}")))?;
    }
    Ok(c)
}

/// Nanoseconds since the Unix epoch now.
pub fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

/// A ROS 2 node on an open Zenoh session (module docs).
pub struct RosNode {
    session: zenoh::Session,
    name: NodeName,
    next_entity: AtomicU32,
    _token: LivelinessToken,
}

impl RosNode {
    /// Opens a session from `spec` and declares node `name` in `namespace` of `domain_id`.
    ///
    /// # Errors
    /// [`LinkError`] when the session cannot be opened or the token declared.
    pub fn open(
        spec: &ZenohSpec,
        domain_id: u32,
        namespace: &str,
        name: &str,
    ) -> Result<Self, LinkError> {
        let config = zenoh_config(spec)?;
        let session = zenoh::open(config).wait().map_err(|e| LinkError::Open {
            mode: spec.mode.as_str(),
            connect: spec.connect.clone(),
            listen: spec.listen.clone(),
            why: e.to_string(),
        })?;
        let name = NodeName {
            domain_id,
            zid: session.zid().to_string(),
            node_id: 0,
            namespace: namespace.to_string(),
            name: name.to_string(),
        };
        let token = declare_token(&session, &wire::node_token(&name), "node")?;
        Ok(Self {
            session,
            name,
            next_entity: AtomicU32::new(1),
            _token: token,
        })
    }

    /// The node's names (for tokens).
    pub fn name(&self) -> &NodeName {
        &self.name
    }

    fn entity_id(&self) -> u32 {
        self.next_entity.fetch_add(1, Ordering::Relaxed)
    }

    /// Declares a publisher of `ty` on `topic` (fully qualified) with `qos`.
    ///
    /// # Errors
    /// [`LinkError::Entity`] when Zenoh refuses it.
    pub fn publisher(&self, topic: &str, ty: MsgType, qos: Qos) -> Result<RosPublisher, LinkError> {
        let token = wire::endpoint_token(
            &self.name,
            self.entity_id(),
            EntityKind::Publisher,
            topic,
            &ty,
            &qos,
        );
        let key = wire::topic_key(self.name.domain_id, topic, &ty);
        // A best-effort sample (sensor data: images) is dropped when the link is congested,
        // as rmw_zenoh drops any keep-last sample; a reliable one (commands, the clock) waits
        // for room, since a lockstep simulator needs every one.
        let congestion = match qos.reliability {
            Reliability::Reliable => CongestionControl::Block,
            Reliability::BestEffort => CongestionControl::Drop,
        };
        let publisher = self
            .session
            .declare_publisher(key)
            .congestion_control(congestion)
            .express(true)
            .wait()
            .map_err(|e| entity_error("declaring a publisher", topic, e))?;
        let live = declare_token(&self.session, &token, topic)?;
        Ok(RosPublisher {
            publisher,
            gid: wire::gid(&token),
            sequence: 0,
            topic: topic.to_string(),
            _token: live,
        })
    }

    /// Declares a subscriber of `ty` on `topic` (fully qualified) keeping the latest
    /// `qos.depth` samples.
    ///
    /// # Errors
    /// [`LinkError::Entity`] when Zenoh refuses it.
    pub fn subscriber(
        &self,
        topic: &str,
        ty: MsgType,
        qos: Qos,
    ) -> Result<RosSubscriber, LinkError> {
        let token = wire::endpoint_token(
            &self.name,
            self.entity_id(),
            EntityKind::Subscription,
            topic,
            &ty,
            &qos,
        );
        let key = wire::topic_key(self.name.domain_id, topic, &ty);
        let depth = usize::try_from(qos.depth.max(1)).unwrap_or(1);
        let subscriber = self
            .session
            .declare_subscriber(key)
            .with(RingChannel::new(depth))
            .wait()
            .map_err(|e| entity_error("declaring a subscriber", topic, e))?;
        let live = declare_token(&self.session, &token, topic)?;
        Ok(RosSubscriber {
            subscriber,
            topic: topic.to_string(),
            _token: live,
        })
    }
}

fn entity_error(what: &'static str, topic: &str, e: impl std::fmt::Display) -> LinkError {
    LinkError::Entity {
        what,
        topic: topic.to_string(),
        why: e.to_string(),
    }
}

fn declare_token(
    session: &zenoh::Session,
    key: &str,
    topic: &str,
) -> Result<LivelinessToken, LinkError> {
    session
        .liveliness()
        .declare_token(key.to_string())
        .wait()
        .map_err(|e| entity_error("declaring a liveliness token", topic, e))
}

/// A publisher (module docs).
pub struct RosPublisher {
    publisher: Publisher<'static>,
    gid: [u8; wire::GID_LEN],
    sequence: i64,
    topic: String,
    _token: LivelinessToken,
}

impl RosPublisher {
    /// Puts one CDR payload with its attachment (the next sequence number, the wall-clock
    /// time now, this publisher's GID); returns the attachment.
    ///
    /// # Errors
    /// [`LinkError::Entity`] when Zenoh cannot send it.
    pub fn put(
        &mut self,
        payload: impl Into<zenoh::bytes::ZBytes>,
    ) -> Result<Attachment, LinkError> {
        self.sequence += 1;
        let attachment = Attachment {
            sequence_number: self.sequence,
            source_timestamp_ns: wall_ns(),
            source_gid: self.gid,
        };
        self.publisher
            .put(payload)
            .attachment(attachment.encode().to_vec())
            .wait()
            .map_err(|e| entity_error("publishing", &self.topic, e))?;
        Ok(attachment)
    }

    /// The topic.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The publisher's GID.
    pub fn gid(&self) -> [u8; wire::GID_LEN] {
        self.gid
    }
}

/// A sample received.
#[derive(Debug, Clone)]
pub struct Received {
    /// The CDR payload.
    pub payload: Vec<u8>,
    /// Its attachment, when it carried rmw_zenoh's.
    pub attachment: Option<Attachment>,
}

/// A subscriber (module docs).
pub struct RosSubscriber {
    subscriber: Subscriber<RingChannelHandler<Sample>>,
    topic: String,
    _token: LivelinessToken,
}

impl RosSubscriber {
    fn received(sample: &Sample) -> Received {
        Received {
            payload: sample.payload().to_bytes().into_owned(),
            attachment: sample
                .attachment()
                .and_then(|a| Attachment::decode(&a.to_bytes()).ok()),
        }
    }

    /// Every sample waiting, oldest first.
    pub fn drain(&self) -> Vec<Received> {
        let mut out = Vec::new();
        while let Ok(Some(s)) = self.subscriber.try_recv() {
            out.push(Self::received(&s));
        }
        out
    }

    /// The next sample, waiting up to `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<Received> {
        match self.subscriber.recv_timeout(timeout) {
            Ok(Some(s)) => Some(Self::received(&s)),
            _ => None,
        }
    }

    /// The topic.
    pub fn topic(&self) -> &str {
        &self.topic
    }
}
