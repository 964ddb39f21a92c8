//! Decodes a JPEG with AprilTag's own baseline decoder (pjpeg) and writes it as a grayscale
//! PNG: how `scripts/fetch-testdata` makes the lossless copies of the AprilTag test photos,
//! whose reference corners were computed from exactly these pixels.
//!
//! `cargo run --release --example pjpeg_to_png -- IN.jpg OUT.png [SHA256]`
//!
//! With `SHA256` (the manifest's checksum of the grayscale pixels, row by row), pixels that
//! differ are refused and nothing is written.

use apriltag_sys::{image_u8, image_u8_destroy};
use sha2::{Digest, Sha256};
use std::ffi::CString;
use std::os::raw::{c_char, c_int};

/// AprilTag's opaque decoder state (`pjpeg_t`).
#[repr(C)]
struct Pjpeg {
    _private: [u8; 0],
}

// Part of the vendored AprilTag C library that apriltag-sys links, but not in its bindings.
extern "C" {
    fn pjpeg_create_from_file(path: *const c_char, flags: u32, error: *mut c_int) -> *mut Pjpeg;
    fn pjpeg_to_u8_baseline(pj: *mut Pjpeg) -> *mut image_u8;
    fn pjpeg_destroy(pj: *mut Pjpeg);
}

/// The JPEG at `path` as AprilTag decodes it.
fn decode(path: &str) -> Result<image::GrayImage, String> {
    let c_path = CString::new(path).map_err(|e| e.to_string())?;
    let mut error: c_int = 0;
    // SAFETY: a NUL-terminated path and a valid error slot; every pointer the library returns
    // is checked for null, read within its width x height (rows `stride` apart), and freed
    // exactly once.
    unsafe {
        let pj = pjpeg_create_from_file(c_path.as_ptr(), 0, &mut error);
        if pj.is_null() || error != 0 {
            if !pj.is_null() {
                pjpeg_destroy(pj);
            }
            return Err(format!("{path}: pjpeg error {error}"));
        }
        let im = pjpeg_to_u8_baseline(pj);
        pjpeg_destroy(pj);
        if im.is_null() {
            return Err(format!("{path}: pjpeg could not convert to grayscale"));
        }
        let (w, h, stride) = (
            (*im).width as usize,
            (*im).height as usize,
            (*im).stride as usize,
        );
        let rows = std::slice::from_raw_parts((*im).buf, stride * h);
        let pixels = rows.chunks(stride).flat_map(|r| &r[..w]).copied().collect();
        image_u8_destroy(im);
        image::GrayImage::from_raw(w as u32, h as u32, pixels).ok_or_else(|| "size".to_string())
    }
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (input, output, expected) = match args.as_slice() {
        [i, o] => (i, o, None),
        [i, o, sha] => (i, o, Some(sha.to_ascii_lowercase())),
        _ => return Err("usage: pjpeg_to_png IN.jpg OUT.png [SHA256]".to_string()),
    };
    let gray = decode(input)?;
    let actual: String = Sha256::digest(gray.as_raw())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    if expected.is_some_and(|e| e != actual) {
        return Err(format!(
            "{input}: decoded pixels have SHA-256 {actual}, not the expected"
        ));
    }
    gray.save(output).map_err(|e| format!("{output}: {e}"))
}
