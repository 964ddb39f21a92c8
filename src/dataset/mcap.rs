//! ROS 2 bags in MCAP: the frames of one `sensor_msgs/msg/Image` or
//! `sensor_msgs/msg/CompressedImage` topic, with the camera from a `CameraInfo` topic.
//!
//! The bag (at most [`MAX_BAG_FILE_BYTES`]) is read into memory whole and scanned once to
//! list its channels and find the first `CameraInfo`; the frames are then streamed from a
//! reader thread (a bounded channel keeps few messages in flight). Records are read with their
//! length bounded ([`MIN_RECORD_LIMIT_BYTES`]). A frame's time is its header stamp, or the
//! message's log time when the stamp is zero. The tags and the camera mount come from the
//! sidecar `NAME.yaml` ([`super::SidecarYaml`]); without a `sensor` there the mount is the
//! default looking-down one. A bag that breaks off part way gives the frames before the break
//! and one [`Skip`] for the break.

use super::cdr::{decode_camera_info, decode_compressed, decode_image, CameraInfo};
use super::{
    Dataset, DatasetError, FrameItem, OpenOptions, Payload, RawFrame, SidecarYaml, Skip,
    SkipReason, TimeOrder,
};
use crate::config::{byte_size, read_capped, CappedReadError};
use crate::perception::camera::{CameraModel, Distortion};
use std::collections::BTreeMap;
use std::path::Path;

const IMAGE: &str = "sensor_msgs/msg/Image";
const COMPRESSED: &str = "sensor_msgs/msg/CompressedImage";
const CAMERA_INFO: &str = "sensor_msgs/msg/CameraInfo";

/// One channel of a bag, for listing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Topic name.
    pub topic: String,
    /// Schema (message type) name, empty when none.
    pub schema: String,
    /// Messages seen.
    pub messages: u64,
}

fn list(topics: &BTreeMap<String, TopicInfo>) -> String {
    if topics.is_empty() {
        return "the bag has no channels".into();
    }
    topics
        .values()
        .map(|t| format!("{} ({}, {} messages)", t.topic, t.schema, t.messages))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The largest bag read: 4 GiB (the bag is held in memory while its frames stream).
pub const MAX_BAG_FILE_BYTES: u64 = 4 << 30;

/// The largest record (or decompressed chunk) a bag may hold, beyond its own length: a
/// damaged length field cannot make the reader reserve gigabytes.
pub const MIN_RECORD_LIMIT_BYTES: usize = 64 << 20;

/// The messages of an MCAP file in memory, in file order, read with every record bounded:
/// by the file's length, or [`MIN_RECORD_LIMIT_BYTES`] for a decompressed chunk of a small
/// file. (The crate's `MessageStream` sets no bound, so a damaged length reserves what it
/// says.)
struct Messages<'a> {
    reader: mcap::sans_io::MessageReader,
    bytes: &'a [u8],
    position: usize,
}

impl<'a> Messages<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        let options = mcap::sans_io::LinearReaderOptions::default()
            .with_record_length_limit(bytes.len().max(MIN_RECORD_LIMIT_BYTES));
        Self {
            reader: mcap::sans_io::MessageReader::new_with_options(options),
            bytes,
            position: 0,
        }
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<mcap::Message<'static>, mcap::McapError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            match self.reader.next_event()? {
                Ok(mcap::sans_io::MessageReadEvent::ReadRequest(wanted)) => {
                    // Never more than the file has left: the buffer grows with what is read.
                    let n = wanted.min(self.bytes.len() - self.position);
                    self.reader
                        .insert(n)
                        .copy_from_slice(&self.bytes[self.position..self.position + n]);
                    self.reader.notify_read(n);
                    self.position += n;
                }
                Ok(mcap::sans_io::MessageReadEvent::Message(m)) => return Some(Ok(m)),
                Err(e) => return Some(Err(e)),
            }
        }
    }
}

/// The first bytes of every MCAP file (the MCAP specification's magic, version 0).
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// The bytes of a bag: at most [`MAX_BAG_FILE_BYTES`], starting with the MCAP magic.
///
/// # Errors
/// [`DatasetError::Io`] for an unreadable, too large or non-MCAP file.
fn read_bag(path: &Path) -> Result<Vec<u8>, DatasetError> {
    let io = |message: String| DatasetError::Io {
        file: path.to_path_buf(),
        message,
    };
    let bytes = read_capped(path, MAX_BAG_FILE_BYTES).map_err(|e| {
        io(match e {
            CappedReadError::Io(e) => format!("cannot read: {e}"),
            CappedReadError::TooLarge { limit } => format!(
                "larger than the {} a bag may be (it is read into memory whole); split it \
                 with `ros2 bag convert` or replay its image topic from a shorter bag",
                byte_size(limit)
            ),
        })
    })?;
    if !bytes.starts_with(MCAP_MAGIC) {
        return Err(io(
            "not an MCAP file: it does not start with the MCAP magic bytes \
                       (\\x89MCAP0\\r\\n); record ROS 2 bags with the MCAP storage \
                       (`ros2 bag record -s mcap`), or give a dataset folder or a video"
                .into(),
        ));
    }
    Ok(bytes)
}

fn is_image(schema: &str) -> bool {
    schema == IMAGE || schema == COMPRESSED
}

/// Opens the frames of a bag.
///
/// # Errors
/// [`DatasetError`] for an unreadable file or sidecar, a bag that is not MCAP, no image
/// topic (or several and no `--topic`), an absent `--topic` (the error lists the topics), or
/// no camera intrinsics.
pub fn open(path: &Path, options: &OpenOptions) -> Result<Dataset, DatasetError> {
    let side = SidecarYaml::load_or(path, options.tag.as_ref())?;
    let bytes = read_bag(path)?;
    // First pass: channels, counts, the first CameraInfo of each topic.
    let mut topics: BTreeMap<String, TopicInfo> = BTreeMap::new();
    let mut infos: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    for m in Messages::new(&bytes) {
        let Ok(m) = m else { break };
        let schema = m
            .channel
            .schema
            .as_ref()
            .map_or(String::new(), |s| s.name.clone());
        let entry = topics
            .entry(m.channel.topic.clone())
            .or_insert_with(|| TopicInfo {
                topic: m.channel.topic.clone(),
                schema: schema.clone(),
                messages: 0,
            });
        entry.messages += 1;
        if schema == CAMERA_INFO && !infos.contains_key(&m.channel.topic) {
            infos.insert(m.channel.topic.clone(), m.data.into_owned());
        }
    }
    let topic = match &options.topic {
        Some(t) => match topics.get(t) {
            Some(info) if is_image(&info.schema) => t.clone(),
            Some(info) => {
                return Err(DatasetError::NoImages {
                    file: path.to_path_buf(),
                    message: format!(
                        "topic {t} holds {}, not images; the topics are: {}",
                        info.schema,
                        list(&topics)
                    ),
                })
            }
            None => {
                return Err(DatasetError::NoImages {
                    file: path.to_path_buf(),
                    message: format!(
                        "no topic {t}; the topics are: {}. Choose one with --topic",
                        list(&topics)
                    ),
                })
            }
        },
        None => {
            let images: Vec<&TopicInfo> = topics.values().filter(|t| is_image(&t.schema)).collect();
            match images.as_slice() {
                [one] => one.topic.clone(),
                [] => {
                    return Err(DatasetError::NoImages {
                        file: path.to_path_buf(),
                        message: format!(
                            "no {IMAGE} or {COMPRESSED} topic; the topics are: {}",
                            list(&topics)
                        ),
                    })
                }
                _ => {
                    return Err(DatasetError::NoImages {
                        file: path.to_path_buf(),
                        message: format!(
                            "several image topics; choose one with --topic: {}",
                            list(&topics)
                        ),
                    })
                }
            }
        }
    };
    let camera = camera_of(path, &topic, &infos, &side)?;
    let mount = side
        .sensor
        .as_ref()
        .map(|s| s.to_camera(&SidecarYaml::path_for(path)).map(|(_, m)| m))
        .transpose()?
        .unwrap_or_default();
    let (tx, rx) = std::sync::mpsc::sync_channel::<FrameItem>(32);
    let wanted = topic.clone();
    std::thread::spawn(move || stream_frames(&bytes, &wanted, &tx));
    Ok(Dataset {
        path: path.to_path_buf(),
        kind: "mcap",
        camera,
        mount,
        rate_hz: side.sensor.as_ref().map(|s| s.rate_hz),
        spec: side.spec(),
        expected_entries: topics.get(&topic).map(|t| t.messages as usize),
        frames: Box::new(TimeOrder::new(rx.into_iter())),
    })
}

/// The pinhole camera with its distortion that a `CameraInfo` describes.
///
/// # Errors
/// What is wrong, for distortion coefficients of no known model or an invalid camera.
pub fn camera_of_info(info: &CameraInfo) -> Result<CameraModel, String> {
    let distortion = Distortion::from_coefficients(&info.d)?;
    let k = info.k;
    let mut camera = CameraModel::pinhole(info.width, info.height, k[0], k[4], k[2], k[5]);
    camera.distortion = distortion;
    crate::config::Validate::validate(&camera).map_err(|e| e.to_string())?;
    Ok(camera)
}

/// The camera: the `CameraInfo` beside the image topic (same namespace), else the only one,
/// else the sidecar's `sensor`.
fn camera_of(
    path: &Path,
    topic: &str,
    infos: &BTreeMap<String, Vec<u8>>,
    side: &SidecarYaml,
) -> Result<CameraModel, DatasetError> {
    let ns = topic.rsplit_once('/').map_or("", |(a, _)| a);
    let chosen = infos
        .iter()
        .find(|(t, _)| t.rsplit_once('/').map_or("", |(a, _)| a) == ns)
        .or_else(|| (infos.len() == 1).then(|| infos.iter().next()).flatten());
    if let Some((info_topic, payload)) = chosen {
        let invalid = |message: String| DatasetError::Invalid {
            file: path.to_path_buf(),
            field: format!("{info_topic} (CameraInfo)"),
            message,
        };
        let info = decode_camera_info(payload).map_err(|e| invalid(e.to_string()))?;
        return camera_of_info(&info).map_err(invalid);
    }
    match &side.sensor {
        Some(s) => Ok(s
            .to_camera(&SidecarYaml::path_for(path))
            .map_err(DatasetError::located)?
            .0),
        None => Err(DatasetError::Invalid {
            file: SidecarYaml::path_for(path),
            field: "sensor".into(),
            message: format!(
                "the bag has no {CAMERA_INFO} topic: give the camera as `sensor` (the fields \
                 of cam0/sensor.yaml)"
            ),
        }),
    }
}

/// Sends the frames of `topic`; stops when the receiver is gone.
fn stream_frames(bytes: &[u8], topic: &str, tx: &std::sync::mpsc::SyncSender<FrameItem>) {
    let mut n = 0usize;
    for m in Messages::new(bytes) {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                let _ = tx.send(FrameItem::Skip(Skip {
                    index: Some(n),
                    timestamp_ns: None,
                    place: format!("{topic} after message {n}"),
                    reason: SkipReason::BadMessage,
                    detail: format!("the bag cannot be read further: {e} (truncated file?)"),
                }));
                return;
            }
        };
        if m.channel.topic != topic {
            continue;
        }
        let index = n;
        n += 1;
        let place = format!("{topic} message {index}");
        let schema = m.channel.schema.as_ref().map_or("", |s| s.name.as_str());
        let decoded = if schema == IMAGE {
            decode_image(&m.data).map(|(h, raw)| (h, Ok(Payload::Raw(raw))))
        } else {
            decode_compressed(&m.data).map(|(h, format, data)| {
                let f = format.to_ascii_lowercase();
                let payload = if f.contains("jpeg") || f.contains("jpg") || f.contains("png") {
                    Ok(Payload::Encoded(data))
                } else {
                    Err(format!(
                        "compressed format `{format}` is not supported (jpeg, png)"
                    ))
                };
                (h, payload)
            })
        };
        let item = match decoded {
            Ok((h, Ok(payload))) => FrameItem::Frame(RawFrame {
                index,
                timestamp_ns: h.stamp_ns.filter(|&t| t > 0).unwrap_or(m.log_time),
                place,
                payload,
                truth: None,
            }),
            Ok((h, Err(detail))) => FrameItem::Skip(Skip {
                index: Some(index),
                timestamp_ns: h.stamp_ns,
                place,
                reason: SkipReason::UnknownEncoding,
                detail,
            }),
            Err(e) => FrameItem::Skip(Skip {
                index: Some(index),
                timestamp_ns: Some(m.log_time),
                place,
                reason: SkipReason::BadMessage,
                detail: format!("cannot decode the CDR payload: {e}"),
            }),
        };
        if tx.send(item).is_err() {
            return;
        }
    }
}
