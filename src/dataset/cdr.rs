//! A CDR (OMG Common Data Representation, as ROS 2 serialises messages) reader for the few
//! `sensor_msgs` messages a recording needs: `Image`, `CompressedImage` and `CameraInfo`; and
//! a writer ([`CdrWriter`], little endian) with the encoders of those and of
//! `geometry_msgs/msg/PoseStamped` that `quadboat record --bag` writes. The reader and the
//! writer are also the primitives of the ROS 2 message codecs of [`crate::ros::msgs`].
//!
//! A payload opens with a 4-byte encapsulation header: byte 1 is `0x00` for big endian and
//! `0x01` for little endian (`CDR_BE`/`CDR_LE`; bytes 2-3 are options). Every primitive is
//! aligned to its own size (8 at most) counted from the end of that header; a string is a
//! `uint32` length that includes the terminating NUL, then the bytes; a sequence is a
//! `uint32` count then its elements; a fixed array is its elements alone.

use super::SkipReason;
use image::GrayImage;

/// An error decoding a CDR payload.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CdrError {
    /// The payload ends before a field.
    #[error("payload ends at byte {at} while reading {field} ({need} more bytes needed)")]
    Truncated {
        /// The field being read.
        field: &'static str,
        /// Offset in the payload.
        at: usize,
        /// Bytes missing.
        need: usize,
    },
    /// The encapsulation header is not plain CDR.
    #[error("encapsulation {0:#06x} is not CDR_BE (0x0000) or CDR_LE (0x0001)")]
    Encapsulation(u16),
    /// A string is not NUL-terminated UTF-8.
    #[error("string field {0} is not NUL-terminated UTF-8")]
    BadString(&'static str),
    /// A time field is before the epoch where only later times are meaningful.
    #[error("time field {field} is negative ({sec} s)")]
    NegativeTime {
        /// The field read.
        field: &'static str,
        /// Its seconds.
        sec: i32,
    },
}

/// Reads CDR primitives in order.
#[derive(Debug)]
pub struct CdrReader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> CdrReader<'a> {
    /// Starts after the encapsulation header.
    ///
    /// # Errors
    /// [`CdrError`] for a payload shorter than the header or another encapsulation.
    pub fn new(data: &'a [u8]) -> Result<Self, CdrError> {
        if data.len() < 4 {
            return Err(CdrError::Truncated {
                field: "encapsulation header",
                at: 0,
                need: 4 - data.len(),
            });
        }
        let kind = u16::from_be_bytes([data[0], data[1]]);
        let little = match kind {
            0x0000 => false,
            0x0001 => true,
            other => return Err(CdrError::Encapsulation(other)),
        };
        Ok(Self {
            data,
            pos: 4,
            little,
        })
    }

    /// The offset into the payload.
    pub fn position(&self) -> usize {
        self.pos
    }

    /// The bytes left after the current position.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// Checks, before reading a sequence of `count` elements of at least `min_size` bytes
    /// each, that the payload can hold them (so a corrupt count fails at once).
    fn check_count(
        &self,
        count: usize,
        min_size: usize,
        field: &'static str,
    ) -> Result<(), CdrError> {
        let need = count.saturating_mul(min_size);
        if need > self.remaining() {
            return Err(CdrError::Truncated {
                field,
                at: self.pos,
                need: need - self.remaining(),
            });
        }
        Ok(())
    }

    fn take(&mut self, n: usize, align: usize, field: &'static str) -> Result<&'a [u8], CdrError> {
        // Alignment counts from the end of the 4-byte header.
        let rel = self.pos - 4;
        let start = self.pos + (align - rel % align) % align;
        let end = start.checked_add(n).ok_or(CdrError::Truncated {
            field,
            at: self.pos,
            need: n,
        })?;
        if end > self.data.len() {
            return Err(CdrError::Truncated {
                field,
                at: self.pos,
                need: end - self.data.len(),
            });
        }
        self.pos = end;
        Ok(&self.data[start..end])
    }

    fn bytes<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], CdrError> {
        let s = self.take(N, N, field)?;
        let mut b = [0u8; N];
        b.copy_from_slice(s);
        if self.little {
            b.reverse();
        }
        // Now big endian.
        Ok(b)
    }

    /// A `uint8` (or `bool`, `char`).
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn u8(&mut self, field: &'static str) -> Result<u8, CdrError> {
        Ok(self.take(1, 1, field)?[0])
    }

    /// A `bool`: any non-zero byte is true.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn bool(&mut self, field: &'static str) -> Result<bool, CdrError> {
        Ok(self.u8(field)? != 0)
    }

    /// A `uint32`.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn u32(&mut self, field: &'static str) -> Result<u32, CdrError> {
        Ok(u32::from_be_bytes(self.bytes::<4>(field)?))
    }

    /// An `int32`.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn i32(&mut self, field: &'static str) -> Result<i32, CdrError> {
        Ok(i32::from_be_bytes(self.bytes::<4>(field)?))
    }

    /// A `float64`.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn f64(&mut self, field: &'static str) -> Result<f64, CdrError> {
        Ok(f64::from_be_bytes(self.bytes::<8>(field)?))
    }

    /// A `string`.
    ///
    /// # Errors
    /// [`CdrError::Truncated`] or [`CdrError::BadString`].
    pub fn string(&mut self, field: &'static str) -> Result<String, CdrError> {
        let n = self.u32(field)? as usize;
        if n == 0 {
            // Some writers send an empty string as length 0.
            return Ok(String::new());
        }
        let raw = self.take(n, 1, field)?;
        let (last, body) = raw.split_last().ok_or(CdrError::BadString(field))?;
        if *last != 0 {
            return Err(CdrError::BadString(field));
        }
        String::from_utf8(body.to_vec()).map_err(|_| CdrError::BadString(field))
    }

    /// A `uint8[]` sequence.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn byte_sequence(&mut self, field: &'static str) -> Result<&'a [u8], CdrError> {
        let n = self.u32(field)? as usize;
        self.take(n, 1, field)
    }

    /// A `float64[]` sequence.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn f64_sequence(&mut self, field: &'static str) -> Result<Vec<f64>, CdrError> {
        let n = self.u32(field)? as usize;
        self.check_count(n, 8, field)?;
        (0..n).map(|_| self.f64(field)).collect()
    }

    /// A `string[]` sequence: a `uint32` count, then the strings.
    ///
    /// # Errors
    /// [`CdrError::Truncated`] or [`CdrError::BadString`].
    pub fn string_sequence(&mut self, field: &'static str) -> Result<Vec<String>, CdrError> {
        let n = self.u32(field)? as usize;
        // Each string is at least its 4-byte length.
        self.check_count(n, 4, field)?;
        (0..n).map(|_| self.string(field)).collect()
    }

    /// A `builtin_interfaces/msg/Time` in nanoseconds since the epoch.
    ///
    /// # Errors
    /// [`CdrError::Truncated`], or [`CdrError::NegativeTime`] for a time before the epoch.
    pub fn time(&mut self, field: &'static str) -> Result<u64, CdrError> {
        let sec = self.i32(field)?;
        let nanosec = self.u32(field)?;
        let s = u64::try_from(sec).map_err(|_| CdrError::NegativeTime { field, sec })?;
        Ok(s * 1_000_000_000 + u64::from(nanosec))
    }

    /// A `float64[N]` array.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn f64_array<const N: usize>(&mut self, field: &'static str) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(field)?;
        }
        Ok(out)
    }
}

/// `std_msgs/msg/Header`: the stamp in nanoseconds and the frame id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// `stamp.sec * 1e9 + stamp.nanosec`; `None` when negative.
    pub stamp_ns: Option<u64>,
    /// `frame_id`.
    pub frame_id: String,
}

/// Reads a `std_msgs/msg/Header` (a negative stamp gives `stamp_ns: None`).
///
/// # Errors
/// [`CdrError`] for a truncated header or a frame id that is not a string.
pub fn header(r: &mut CdrReader<'_>) -> Result<Header, CdrError> {
    let sec = r.i32("header.stamp.sec")?;
    let nanosec = r.u32("header.stamp.nanosec")?;
    let frame_id = r.string("header.frame_id")?;
    let stamp_ns = u64::try_from(sec)
        .ok()
        .map(|s| s * 1_000_000_000 + u64::from(nanosec));
    Ok(Header { stamp_ns, frame_id })
}

/// The pixels of a `sensor_msgs/msg/Image`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `mono8`, `mono16`, `rgb8`, `bgr8` (others are reported as unknown).
    pub encoding: String,
    /// Multi-byte pixels are big endian.
    pub is_bigendian: bool,
    /// Bytes per row.
    pub step: u32,
    /// Row-major pixel bytes.
    pub data: Vec<u8>,
}

impl RawImage {
    /// Converts to 8-bit grey: `mono8` as is, `mono16` by its high byte, `rgb8`/`bgr8` with
    /// the Rec. 709 luma weights the `image` crate uses for PNG and JPEG frames, so every
    /// source of the same picture gives the same grey image.
    ///
    /// # Errors
    /// `(UnknownEncoding, ..)` for another encoding, `(CorruptImage, ..)` when the data is
    /// shorter than `height * step` or the step shorter than a row.
    pub fn to_gray(&self) -> Result<GrayImage, (SkipReason, String)> {
        let bpp = match self.encoding.as_str() {
            "mono8" | "8UC1" => 1,
            "mono16" | "16UC1" => 2,
            "rgb8" | "bgr8" => 3,
            other => {
                return Err((
                    SkipReason::UnknownEncoding,
                    format!(
                        "image encoding `{other}` is not supported (mono8, mono16, rgb8, bgr8)"
                    ),
                ))
            }
        };
        let (w, h, step) = (
            self.width as usize,
            self.height as usize,
            self.step as usize,
        );
        if w == 0 || h == 0 {
            return Err((SkipReason::CorruptImage, "the image has zero size".into()));
        }
        if step < w * bpp || self.data.len() < step * h {
            return Err((
                SkipReason::CorruptImage,
                format!(
                    "{} data bytes for {w}x{h} {} with step {step}: expected at least {} \
                     (truncated message?)",
                    self.data.len(),
                    self.encoding,
                    step * h
                ),
            ));
        }
        let mut out = Vec::with_capacity(w * h);
        for row in self.data.chunks_exact(step).take(h) {
            let row = &row[..w * bpp];
            match self.encoding.as_str() {
                "mono8" | "8UC1" => out.extend_from_slice(row),
                "mono16" | "16UC1" => {
                    out.extend(row.chunks_exact(2).map(
                        |p| {
                            if self.is_bigendian {
                                p[0]
                            } else {
                                p[1]
                            }
                        },
                    ))
                }
                enc => {
                    let bgr = enc == "bgr8";
                    out.extend(row.chunks_exact(3).map(|p| {
                        let (r, g, b) = if bgr {
                            (p[2], p[1], p[0])
                        } else {
                            (p[0], p[1], p[2])
                        };
                        luma709(r, g, b)
                    }));
                }
            }
        }
        GrayImage::from_raw(self.width, self.height, out).ok_or((
            SkipReason::CorruptImage,
            "pixel buffer size mismatch".into(),
        ))
    }
}

/// Rec. 709 luma, rounded as the `image` crate rounds it.
fn luma709(r: u8, g: u8, b: u8) -> u8 {
    let l = (2126 * u32::from(r) + 7152 * u32::from(g) + 722 * u32::from(b)) / 10_000;
    l.min(255) as u8
}

/// Decodes a `sensor_msgs/msg/Image`.
///
/// # Errors
/// [`CdrError`] for a truncated or malformed payload.
pub fn decode_image(payload: &[u8]) -> Result<(Header, RawImage), CdrError> {
    let mut r = CdrReader::new(payload)?;
    let h = header(&mut r)?;
    let height = r.u32("height")?;
    let width = r.u32("width")?;
    let encoding = r.string("encoding")?;
    let is_bigendian = r.u8("is_bigendian")? != 0;
    let step = r.u32("step")?;
    let data = r.byte_sequence("data")?.to_vec();
    Ok((
        h,
        RawImage {
            width,
            height,
            encoding,
            is_bigendian,
            step,
            data,
        },
    ))
}

/// Decodes a `sensor_msgs/msg/CompressedImage`: header, format (`jpeg`, `png`, or ROS's
/// `"mono8; jpeg compressed mono8"` forms) and the compressed bytes.
///
/// # Errors
/// [`CdrError`] for a truncated or malformed payload.
pub fn decode_compressed(payload: &[u8]) -> Result<(Header, String, Vec<u8>), CdrError> {
    let mut r = CdrReader::new(payload)?;
    let h = header(&mut r)?;
    let format = r.string("format")?;
    let data = r.byte_sequence("data")?.to_vec();
    Ok((h, format, data))
}

/// The fields of a `sensor_msgs/msg/CameraInfo` a replay needs.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfo {
    /// Header.
    pub header: Header,
    /// Height, px.
    pub height: u32,
    /// Width, px.
    pub width: u32,
    /// `plumb_bob`, `rational_polynomial`, ...
    pub distortion_model: String,
    /// Distortion coefficients.
    pub d: Vec<f64>,
    /// Row-major intrinsic matrix.
    pub k: [f64; 9],
}

/// Decodes a `sensor_msgs/msg/CameraInfo` (the fields after `k` are read to check the
/// payload but not kept).
///
/// # Errors
/// [`CdrError`] for a truncated or malformed payload.
pub fn decode_camera_info(payload: &[u8]) -> Result<CameraInfo, CdrError> {
    let mut r = CdrReader::new(payload)?;
    let header = header(&mut r)?;
    let height = r.u32("height")?;
    let width = r.u32("width")?;
    let distortion_model = r.string("distortion_model")?;
    let d = r.f64_sequence("d")?;
    let k = r.f64_array::<9>("k")?;
    let _r = r.f64_array::<9>("r")?;
    let _p = r.f64_array::<12>("p")?;
    r.u32("binning_x")?;
    r.u32("binning_y")?;
    for field in ["roi.x_offset", "roi.y_offset", "roi.height", "roi.width"] {
        r.u32(field)?;
    }
    r.u8("roi.do_rectify")?;
    Ok(CameraInfo {
        header,
        height,
        width,
        distortion_model,
        d,
        k,
    })
}

/// Writes CDR primitives in order, little endian (`CDR_LE`).
#[derive(Debug, Clone)]
pub struct CdrWriter {
    data: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// Starts a payload with the `CDR_LE` encapsulation header.
    pub fn new() -> Self {
        Self {
            data: vec![0x00, 0x01, 0x00, 0x00],
        }
    }

    /// Pads with zeros to a multiple of `align` counted from the end of the header.
    fn align(&mut self, align: usize) {
        while !(self.data.len() - 4).is_multiple_of(align) {
            self.data.push(0);
        }
    }

    /// A `uint8` (or `bool`).
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.data.push(v);
        self
    }

    /// A `bool`: 1 or 0.
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.u8(u8::from(v))
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4);
        self.data.extend(v.to_le_bytes());
        self
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.align(4);
        self.data.extend(v.to_le_bytes());
        self
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8);
        self.data.extend(v.to_le_bytes());
        self
    }

    /// A `string`: its length with the terminating NUL, the bytes, the NUL.
    pub fn string(&mut self, v: &str) -> &mut Self {
        self.u32(v.len() as u32 + 1);
        self.data.extend(v.as_bytes());
        self.data.push(0);
        self
    }

    /// A `uint8[]`.
    pub fn byte_sequence(&mut self, v: &[u8]) -> &mut Self {
        self.u32(v.len() as u32);
        self.data.extend(v);
        self
    }

    /// A `float64[]`.
    pub fn f64_sequence(&mut self, v: &[f64]) -> &mut Self {
        self.u32(v.len() as u32);
        self.f64_array(v)
    }

    /// A `string[]`: the count, then each string.
    pub fn string_sequence<S: AsRef<str>>(&mut self, v: &[S]) -> &mut Self {
        self.u32(v.len() as u32);
        for s in v {
            self.string(s.as_ref());
        }
        self
    }

    /// A `builtin_interfaces/msg/Time` of `stamp_ns` since the epoch (seconds saturate at
    /// `i32::MAX`, in 2038).
    pub fn time(&mut self, stamp_ns: u64) -> &mut Self {
        let sec = i32::try_from(stamp_ns / 1_000_000_000).unwrap_or(i32::MAX);
        self.i32(sec).u32((stamp_ns % 1_000_000_000) as u32)
    }

    /// A `float64[N]`: the elements alone.
    pub fn f64_array(&mut self, v: &[f64]) -> &mut Self {
        for x in v {
            self.f64(*x);
        }
        self
    }

    /// A `std_msgs/msg/Header` stamped `stamp_ns`.
    pub fn header(&mut self, stamp_ns: u64, frame_id: &str) -> &mut Self {
        self.time(stamp_ns).string(frame_id)
    }

    /// The payload.
    pub fn finish(self) -> Vec<u8> {
        self.data
    }
}

/// A `sensor_msgs/msg/Image` of 8-bit grey pixels (`mono8`).
pub fn encode_mono8(stamp_ns: u64, frame_id: &str, image: &GrayImage) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.header(stamp_ns, frame_id)
        .u32(image.height())
        .u32(image.width())
        .string("mono8")
        .u8(0)
        .u32(image.width())
        .byte_sequence(image.as_raw());
    w.finish()
}

/// A `sensor_msgs/msg/CompressedImage` holding `data` encoded as `format` (`jpeg`, `png`).
pub fn encode_compressed(stamp_ns: u64, frame_id: &str, format: &str, data: &[u8]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.header(stamp_ns, frame_id)
        .string(format)
        .byte_sequence(data);
    w.finish()
}

/// A `sensor_msgs/msg/CameraInfo` of a pinhole camera with OpenCV's `plumb_bob` distortion
/// (no binning, no region of interest).
pub fn encode_camera_info(
    stamp_ns: u64,
    frame_id: &str,
    camera: &crate::perception::camera::CameraModel,
) -> Vec<u8> {
    let c = camera;
    let k = [c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0];
    let r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let p = [
        c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
    ];
    let mut w = CdrWriter::new();
    w.header(stamp_ns, frame_id)
        .u32(c.height)
        .u32(c.width)
        .string("plumb_bob")
        .f64_sequence(&c.distortion.as_array())
        .f64_array(&k)
        .f64_array(&r)
        .f64_array(&p)
        .u32(0)
        .u32(0);
    // roi: x_offset, y_offset, height, width, do_rectify.
    w.u32(0).u32(0).u32(0).u32(0).u8(0);
    w.finish()
}

/// A `geometry_msgs/msg/PoseStamped` of `pose` (the child's pose in `frame_id`).
pub fn encode_pose_stamped(
    stamp_ns: u64,
    frame_id: &str,
    pose: &nalgebra::Isometry3<f64>,
) -> Vec<u8> {
    let (t, q) = (pose.translation.vector, pose.rotation);
    let mut w = CdrWriter::new();
    w.header(stamp_ns, frame_id)
        .f64_array(&[t.x, t.y, t.z])
        .f64_array(&[q.i, q.j, q.k, q.w]);
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_messages_read_back() {
        let mut img = GrayImage::new(3, 2);
        img.as_mut().copy_from_slice(&[1, 2, 3, 4, 5, 6]);
        let (h, raw) = decode_image(&encode_mono8(5_000_000_007, "cam0", &img)).unwrap();
        assert_eq!(
            (h.stamp_ns, h.frame_id.as_str()),
            (Some(5_000_000_007), "cam0")
        );
        assert_eq!(raw.to_gray().unwrap(), img);
        let (h, format, data) =
            decode_compressed(&encode_compressed(9, "cam0", "jpeg", &[7, 8])).unwrap();
        assert_eq!(
            (h.stamp_ns, format.as_str(), data),
            (Some(9), "jpeg", vec![7, 8])
        );
        let mut camera =
            crate::perception::camera::CameraModel::pinhole(640, 480, 500.0, 501.0, 319.5, 239.5);
        camera.distortion.k1 = -0.1;
        let info = decode_camera_info(&encode_camera_info(0, "cam0", &camera)).unwrap();
        assert_eq!((info.width, info.height), (640, 480));
        assert_eq!(
            info.k,
            [500.0, 0.0, 319.5, 0.0, 501.0, 239.5, 0.0, 0.0, 1.0]
        );
        assert_eq!(info.d, camera.distortion.as_array().to_vec());
        assert_eq!(info.distortion_model, "plumb_bob");
    }

    #[test]
    fn a_pose_stamped_by_hand() {
        let pose = nalgebra::Isometry3::translation(1.0, 2.0, 3.0);
        let b = encode_pose_stamped(1_000_000_002, "world", &pose);
        // header 4, sec @4, nanosec @8, "world\0" len @12 = 6, @16..22, then padding to a
        // multiple of 8 from the header's end (22 - 4 = 18 -> 24, i.e. @28), and seven
        // float64 (x, y, z, qx, qy, qz, qw) @28..84.
        assert_eq!(b.len(), 84);
        assert_eq!(&b[4..8], &1i32.to_le_bytes());
        assert_eq!(&b[8..12], &2u32.to_le_bytes());
        assert_eq!(&b[12..16], &6u32.to_le_bytes());
        assert_eq!(&b[16..22], b"world\0");
        assert!(b[22..28].iter().all(|&x| x == 0));
        assert_eq!(&b[28..36], &1.0f64.to_le_bytes());
        assert_eq!(&b[44..52], &3.0f64.to_le_bytes());
        assert_eq!(&b[76..84], &1.0f64.to_le_bytes());
    }

    /// `sensor_msgs/msg/Image` 2x1 mono8, stamp 5 s + 7 ns, frame "cam", little endian,
    /// laid out by hand: header (4), sec @4, nanosec @8, frame_id len @12 = 4, "cam\0" @16,
    /// height @20, width @24, encoding len @28 = 6, "mono8\0" @32..38, is_bigendian @38,
    /// pad 39 (step aligns to 4 from the header's end: rel 35 -> 36, i.e. @40), step @40,
    /// data len @44, data @48..50.
    fn image_le() -> Vec<u8> {
        let mut b = vec![0x00, 0x01, 0x00, 0x00];
        b.extend(5i32.to_le_bytes());
        b.extend(7u32.to_le_bytes());
        b.extend(4u32.to_le_bytes());
        b.extend(b"cam\0");
        b.extend(1u32.to_le_bytes()); // height
        b.extend(2u32.to_le_bytes()); // width
        b.extend(6u32.to_le_bytes());
        b.extend(b"mono8\0");
        b.push(0); // is_bigendian
        b.extend([0u8; 1]); // padding: offset 39 -> 40
        b.extend(2u32.to_le_bytes()); // step
        b.extend(2u32.to_le_bytes()); // data length
        b.extend([10u8, 200]);
        b
    }

    #[test]
    fn image_little_endian_by_hand() {
        let bytes = image_le();
        assert_eq!(bytes.len(), 50);
        let (h, img) = decode_image(&bytes).unwrap();
        assert_eq!(h.stamp_ns, Some(5_000_000_007));
        assert_eq!(h.frame_id, "cam");
        assert_eq!((img.width, img.height, img.step), (2, 1, 2));
        assert_eq!(img.encoding, "mono8");
        assert_eq!(img.to_gray().unwrap().into_raw(), vec![10, 200]);
    }

    #[test]
    fn big_endian_and_alignment_of_f64() {
        // CameraInfo prefix, big endian: header (stamp 1 s + 2 ns, frame_id ""), height 3,
        // width 4, distortion_model "pb" (len 3) ending at rel 23, d = [0.5] (count at rel
        // 24, f64 aligned to 8 -> rel 32), k = 1..9, r, p zeros.
        let mut b = vec![0x00, 0x00, 0x00, 0x00];
        b.extend(1i32.to_be_bytes()); // rel 0
        b.extend(2u32.to_be_bytes()); // rel 4
        b.extend(1u32.to_be_bytes()); // rel 8: frame_id length 1
        b.push(0); // rel 12: ""
        b.extend([0u8; 3]); // pad to rel 16
        b.extend(3u32.to_be_bytes()); // rel 16 height
        b.extend(4u32.to_be_bytes()); // rel 20 width
        b.extend(3u32.to_be_bytes()); // rel 24 string length
        b.extend(b"pb\0"); // rel 28..31
        b.push(0); // pad to rel 32
        b.extend(1u32.to_be_bytes()); // rel 32 d count
        b.extend([0u8; 4]); // pad to rel 40
        b.extend(0.5f64.to_be_bytes()); // rel 40
        for i in 1..=9 {
            b.extend(f64::from(i).to_be_bytes());
        }
        b.extend([0u8; 8 * 21]); // r, p
        b.extend([0u8; 4 * 6 + 1]); // binning_x, binning_y, roi
        let info = decode_camera_info(&b).unwrap();
        assert_eq!(info.header.stamp_ns, Some(1_000_000_002));
        assert_eq!((info.height, info.width), (3, 4));
        assert_eq!(info.distortion_model, "pb");
        assert_eq!(info.d, vec![0.5]);
        assert_eq!(info.k, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        // One byte short: truncated, not a panic.
        assert!(matches!(
            decode_camera_info(&b[..b.len() - 1]),
            Err(CdrError::Truncated { .. })
        ));
    }

    #[test]
    fn truncation_and_encapsulation_errors() {
        let bytes = image_le();
        for cut in [0, 3, 10, 30, 45, 49] {
            assert!(decode_image(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut other = bytes.clone();
        other[1] = 0x02; // PL_CDR_BE
        assert_eq!(decode_image(&other), Err(CdrError::Encapsulation(0x0002)));
    }

    #[test]
    fn compressed_image() {
        let mut b = vec![0x00, 0x01, 0x00, 0x00];
        b.extend(0i32.to_le_bytes());
        b.extend(0u32.to_le_bytes());
        b.extend(1u32.to_le_bytes());
        b.push(0); // frame_id ""
        b.extend([0u8; 3]);
        b.extend(4u32.to_le_bytes());
        b.extend(b"png\0");
        b.extend(3u32.to_le_bytes());
        b.extend([1u8, 2, 3]);
        let (h, format, data) = decode_compressed(&b).unwrap();
        assert_eq!(h.stamp_ns, Some(0));
        assert_eq!(format, "png");
        assert_eq!(data, vec![1, 2, 3]);
    }

    #[test]
    fn raw_encodings() {
        let mk = |enc: &str, step: u32, data: Vec<u8>, be: bool| RawImage {
            width: 2,
            height: 1,
            encoding: enc.into(),
            is_bigendian: be,
            step,
            data,
        };
        // mono16: the high byte, in either byte order.
        let le = mk("mono16", 4, vec![0x34, 0x12, 0xff, 0xab], false);
        assert_eq!(le.to_gray().unwrap().into_raw(), vec![0x12, 0xab]);
        let be = mk("mono16", 4, vec![0x12, 0x34, 0xab, 0xff], true);
        assert_eq!(be.to_gray().unwrap().into_raw(), vec![0x12, 0xab]);
        // rgb8 and bgr8 of the same pixels agree, and match the image crate's conversion.
        let rgb = mk("rgb8", 6, vec![255, 0, 0, 10, 200, 30], false);
        let bgr = mk("bgr8", 6, vec![0, 0, 255, 30, 200, 10], false);
        let want = image::DynamicImage::ImageRgb8(
            image::RgbImage::from_raw(2, 1, vec![255, 0, 0, 10, 200, 30]).unwrap(),
        )
        .to_luma8()
        .into_raw();
        assert_eq!(rgb.to_gray().unwrap().into_raw(), want);
        assert_eq!(bgr.to_gray().unwrap().into_raw(), want);
        // Padding at the row end is ignored.
        let padded = mk("mono8", 4, vec![1, 2, 99, 99], false);
        assert_eq!(padded.to_gray().unwrap().into_raw(), vec![1, 2]);
        assert_eq!(
            mk("yuv422", 4, vec![0; 4], false).to_gray().unwrap_err().0,
            SkipReason::UnknownEncoding
        );
        assert_eq!(
            mk("mono8", 2, vec![1], false).to_gray().unwrap_err().0,
            SkipReason::CorruptImage
        );
    }
}
