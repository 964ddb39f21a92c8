//! Annotated replay frames: the grey frame in colour with each detection's outline and id,
//! the tag axes of its pose (x red, y green, z blue, half a tag long), the true corners when
//! known (small white squares), and a text line with the measured body-frame error and the
//! estimate (or `no tag`). Files are named by zero-padded time stamp ([`annotated_name`]). Drawn with plotters on the frame's pixels, text in the embedded DejaVu font.

use super::replay::FrameRecord;
use super::{DatasetSpec, Frame};
use crate::perception::camera::CameraModel;
use crate::telemetry::plot::{ensure_font, FONT};
use plotters::prelude::*;
use std::path::Path;

/// Draws the annotations of `record` on `frame` and writes a PNG to `path`.
///
/// # Errors
/// A message naming the file when the font cannot be registered, drawing fails, or the PNG
/// cannot be written.
pub fn write_annotated(
    path: &Path,
    frame: &Frame,
    record: &FrameRecord,
    camera: &CameraModel,
    spec: &DatasetSpec,
) -> Result<(), String> {
    let (w, h) = frame.image.dimensions();
    let mut buf: Vec<u8> = frame
        .image
        .as_raw()
        .iter()
        .flat_map(|&g| [g, g, g])
        .collect();
    ensure_font().map_err(|e| format!("{}: {e}", path.display()))?;
    draw(&mut buf, (w, h), record, camera, spec).map_err(|e| format!("{}: {e}", path.display()))?;
    let img = image::RgbImage::from_raw(w, h, buf)
        .ok_or_else(|| format!("{}: buffer size mismatch", path.display()))?;
    img.save(path)
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// The file name of a frame's annotated image: its time stamp zero-padded to 20 digits, so
/// names sort as text in time order (`ffmpeg -pattern_type glob -i '*.png'`).
pub fn annotated_name(timestamp_ns: u64) -> String {
    format!("{timestamp_ns:020}.png")
}

/// The text line over an annotated frame: its time, the measured body-frame error and its
/// difference from the truth when known, or `no tag` when nothing was detected.
pub fn status_line(record: &FrameRecord) -> String {
    let mut line = format!("t {:.3} s", record.timestamp_ns as f64 / 1e9);
    if record.detections.is_empty() {
        line += "  no tag";
    }
    if let Some(e) = &record.error {
        line += &format!(
            "  x_e {:+.3} m  y_e {:+.3} m  psi_e {:+.1} deg",
            e.x_e_m,
            e.y_e_m,
            e.psi_e_rad.to_degrees()
        );
    }
    if let (Some(m), Some(t)) = (&record.error, &record.true_error) {
        line += &format!(
            "  (err {:.1} mm, {:.1} mm)",
            (m.x_e_m - t.x_e_m) * 1e3,
            (m.y_e_m - t.y_e_m) * 1e3
        );
    }
    line
}

fn px(p: &nalgebra::Point2<f64>) -> (i32, i32) {
    // AprilTag's pixel convention: pixel centres at +0.5.
    (p.x.floor() as i32, p.y.floor() as i32)
}

fn draw(
    buf: &mut [u8],
    size: (u32, u32),
    record: &FrameRecord,
    camera: &CameraModel,
    spec: &DatasetSpec,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
    if let Some(truth) = &record.truth {
        for t in &truth.tags {
            for c in &t.corners_px {
                let (x, y) = px(c);
                root.draw(&Rectangle::new(
                    [(x - 2, y - 2), (x + 2, y + 2)],
                    WHITE.stroke_width(1),
                ))?;
            }
        }
    }
    for r in &record.detections {
        let d = &r.detection;
        let mut outline: Vec<(i32, i32)> = d.corners_px.iter().map(px).collect();
        outline.push(outline[0]);
        root.draw(&PathElement::new(outline, GREEN.stroke_width(2)))?;
        if let Some(p) = &r.pose {
            let s = spec.size_m(d.id).unwrap_or(0.0) / 2.0;
            let o = p.T_cam_tag * nalgebra::Point3::origin();
            if let Some(o_px) = camera.project(&o.coords) {
                for (axis, color) in [
                    (nalgebra::Vector3::x(), RED),
                    (nalgebra::Vector3::y(), GREEN),
                    (nalgebra::Vector3::z(), BLUE),
                ] {
                    let e = p.T_cam_tag * nalgebra::Point3::from(axis * s);
                    if let Some(e_px) = camera.project(&e.coords) {
                        let a = (o_px.x.round() as i32, o_px.y.round() as i32);
                        let b = (e_px.x.round() as i32, e_px.y.round() as i32);
                        root.draw(&PathElement::new(vec![a, b], color.stroke_width(2)))?;
                    }
                }
            }
        }
        let (x, y) = px(&d.center_px);
        root.draw(&Text::new(
            format!("id {}", d.id),
            (x + 6, y + 6),
            (FONT, 14).into_font().color(&YELLOW),
        ))?;
    }
    let line = status_line(record);
    root.draw(&Rectangle::new(
        [(0, 0), (size.0 as i32, 20)],
        BLACK.mix(0.6).filled(),
    ))?;
    root.draw(&Text::new(
        line,
        (4, 3),
        (FONT, 14).into_font().color(&WHITE),
    ))?;
    root.present()?;
    Ok(())
}
