//! Bags and CDR messages built for tests: the replay tests' fixtures and the fuzzer's seeds.
#![allow(dead_code)] // shared by two test binaries, each using a part

use std::path::Path;

/// CDR bytes of a 2x2 `sensor_msgs/msg/Image` (little endian) with `encoding`.
pub fn image_cdr(encoding: &str, stamp_s: i32) -> Vec<u8> {
    let mut b = vec![0x00, 0x01, 0x00, 0x00];
    b.extend(stamp_s.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.extend(1u32.to_le_bytes());
    b.extend([0u8, 0, 0, 0]); // "" and padding to 4
    b.extend(2u32.to_le_bytes());
    b.extend(2u32.to_le_bytes());
    let s = format!("{encoding}\0");
    b.extend((s.len() as u32).to_le_bytes());
    b.extend(s.as_bytes());
    b.push(0); // is_bigendian
    while (b.len() - 4) % 4 != 0 {
        b.push(0);
    }
    b.extend(2u32.to_le_bytes()); // step
    b.extend(4u32.to_le_bytes());
    b.extend([1u8, 2, 3, 4]);
    b
}

pub fn write_bag(path: &Path, channels: &[(&str, &str)], messages: &[(usize, u64, Vec<u8>)]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    // Unchunked, uncompressed: each message is its own record, so a cut file keeps the
    // messages before the cut.
    let options = mcap::WriteOptions::new()
        .compression(None)
        .use_chunks(false);
    let mut w = mcap::Writer::with_options(file, options).unwrap();
    let ids: Vec<u16> = channels
        .iter()
        .map(|(topic, schema)| {
            let s = w.add_schema(schema, "ros2msg", b"").unwrap();
            w.add_channel(s, topic, "cdr", &Default::default()).unwrap()
        })
        .collect();
    for (i, (ch, t, data)) in messages.iter().enumerate() {
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ids[*ch],
                sequence: i as u32,
                log_time: *t,
                publish_time: *t,
            },
            data,
        )
        .unwrap();
    }
    w.finish().unwrap();
}

/// CDR bytes (little endian) of a `sensor_msgs/msg/CompressedImage` holding `data` as
/// `format` (`png`, `jpeg`), stamped `stamp_s`.
pub fn compressed_cdr(format: &str, data: &[u8], stamp_s: i32) -> Vec<u8> {
    let mut b = vec![0x00, 0x01, 0x00, 0x00];
    b.extend(stamp_s.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.extend(1u32.to_le_bytes());
    b.extend([0u8, 0, 0, 0]); // "" and padding to 4
    let s = format!("{format}\0");
    b.extend((s.len() as u32).to_le_bytes());
    b.extend(s.as_bytes());
    while (b.len() - 4) % 4 != 0 {
        b.push(0);
    }
    b.extend((data.len() as u32).to_le_bytes());
    b.extend(data);
    b
}

/// CDR bytes (little endian) of a `sensor_msgs/msg/CameraInfo` of a `width` x `height`
/// camera with focal length `f_px`, centred, `plumb_bob` with no distortion.
pub fn camera_info_cdr(width: u32, height: u32, f_px: f64) -> Vec<u8> {
    let mut b = vec![0x00, 0x01, 0x00, 0x00];
    let pad = |b: &mut Vec<u8>, to: usize| {
        while !(b.len() - 4).is_multiple_of(to) {
            b.push(0);
        }
    };
    b.extend(0i32.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.extend(1u32.to_le_bytes());
    b.extend([0u8, 0, 0, 0]); // "" and padding to 4
    b.extend(height.to_le_bytes());
    b.extend(width.to_le_bytes());
    let model = "plumb_bob\0";
    b.extend((model.len() as u32).to_le_bytes());
    b.extend(model.as_bytes());
    pad(&mut b, 4);
    b.extend(5u32.to_le_bytes());
    pad(&mut b, 8);
    b.extend([0.0f64; 5].iter().flat_map(|x| x.to_le_bytes()));
    let (cx, cy) = (f64::from(width - 1) / 2.0, f64::from(height - 1) / 2.0);
    let k = [f_px, 0.0, cx, 0.0, f_px, cy, 0.0, 0.0, 1.0];
    let r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let p = [f_px, 0.0, cx, 0.0, 0.0, f_px, cy, 0.0, 0.0, 0.0, 1.0, 0.0];
    for x in k.iter().chain(&r).chain(&p) {
        b.extend(x.to_le_bytes());
    }
    // binning_x, binning_y, roi (x_offset, y_offset, height, width, do_rectify).
    b.extend([0u8; 4 * 6 + 1]);
    b
}
