//! The WebAssembly binding layer: thin `#[wasm_bindgen]` wrappers over the core.
//!
//! Each export validates its JS arguments, calls the core, and turns a core error into a
//! JS `Error` whose `message` is the core error's text and whose `code` property is one of
//! the stable codes below. No input reaches a Rust panic.
//!
//! | code | meaning |
//! | --- | --- |
//! | `BAD_ARGUMENT` | an argument has the wrong JS type or is not a whole number in range |
//! | `BAD_IMAGE` | image bytes or sizes are wrong (buffer length, zero size, unreadable PNG) |
//! | `BAD_OPTION` | an option is out of its documented range |
//! | `LIMIT` | a documented limit (see `limits`) was exceeded |

use crate::mask::{Mask, MaskError, PixelRect, RgbaImage, DEFAULT_THRESHOLD};
use js_sys::{Reflect, Uint8Array, Uint8ClampedArray};
use serde::Serialize;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
const TS_TYPES: &'static str = r#"
/** A rectangle of whole pixels, in image pixels (x right, y down, origin top-left). */
export interface PixelRect { x: number; y: number; width: number; height: number }
/** Summary of an alpha mask. */
export interface MaskInfo {
  /** Image width in pixels. */
  width: number;
  /** Image height in pixels. */
  height: number;
  /** Alpha threshold used: a pixel is opaque when alpha >= threshold. */
  threshold: number;
  /** Number of opaque pixels. */
  opaqueCount: number;
  /** Smallest rectangle holding every opaque pixel, or null when there is none. */
  bbox: PixelRect | null;
}
/** A decoded image: straight-alpha RGBA8, row-major from the top-left pixel. */
export interface DecodedImage { width: number; height: number; rgba: Uint8Array }
/** Stable error codes carried by the `code` property of thrown errors. */
export type ErrorCode = "BAD_ARGUMENT" | "BAD_IMAGE" | "BAD_OPTION" | "LIMIT";
"#;

/// Makes a JS `Error` with a `code` property.
fn js_error(code: &str, message: &str) -> JsValue {
    let error = js_sys::Error::new(message);
    // Setting a property on a fresh Error object cannot fail; if it somehow did, the
    // error is still thrown, only without its code.
    let _ = Reflect::set(&error, &JsValue::from_str("code"), &JsValue::from_str(code));
    error.into()
}

fn mask_error(e: &MaskError) -> JsValue {
    let code = match e {
        MaskError::Limit(_) => "LIMIT",
        MaskError::BadThreshold => "BAD_OPTION",
        _ => "BAD_IMAGE",
    };
    js_error(code, &e.to_string())
}

/// A JS number that must be a whole number in `0..=max`.
fn whole_number(name: &str, value: f64, max: f64) -> Result<f64, JsValue> {
    if !value.is_finite() || value.fract() != 0.0 || value < 0.0 || value > max {
        return Err(js_error(
            "BAD_ARGUMENT",
            &format!("{name} must be a whole number from 0 to {max}, got {value}"),
        ));
    }
    Ok(value)
}

fn dimension(name: &str, value: f64) -> Result<u32, JsValue> {
    Ok(whole_number(name, value, f64::from(u32::MAX))? as u32)
}

fn threshold(value: Option<f64>) -> Result<u8, JsValue> {
    match value {
        None => Ok(DEFAULT_THRESHOLD),
        Some(v) => {
            if !v.is_finite() || v.fract() != 0.0 || !(1.0..=255.0).contains(&v) {
                return Err(js_error(
                    "BAD_OPTION",
                    &format!("threshold must be a whole number from 1 to 255, got {v}"),
                ));
            }
            Ok(v as u8)
        }
    }
}

/// Copies a `Uint8Array` or `Uint8ClampedArray` into wasm memory.
fn bytes(name: &str, value: &JsValue) -> Result<Vec<u8>, JsValue> {
    if let Some(a) = value.dyn_ref::<Uint8Array>() {
        Ok(a.to_vec())
    } else if let Some(a) = value.dyn_ref::<Uint8ClampedArray>() {
        Ok(a.to_vec())
    } else {
        Err(js_error(
            "BAD_ARGUMENT",
            &format!("{name} must be a Uint8Array or Uint8ClampedArray"),
        ))
    }
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct MaskInfo {
    width: u32,
    height: u32,
    threshold: u8,
    opaque_count: u64,
    bbox: Option<PixelRect>,
}

fn mask_info(mask: &Mask) -> Result<JsValue, JsValue> {
    let info = MaskInfo {
        width: mask.width(),
        height: mask.height(),
        threshold: mask.threshold(),
        opaque_count: mask.opaque_count(),
        bbox: mask.bounding_box(),
    };
    serde_wasm_bindgen::to_value(&info).map_err(|e| js_error("BAD_ARGUMENT", &e.to_string()))
}

/// Summarizes the alpha mask of an RGBA8 buffer (`Uint8Array` or the `Uint8ClampedArray`
/// of `ImageData`) of `4 * width * height` bytes: a pixel is opaque when its alpha is at
/// or above `threshold` (default 128).
///
/// Throws an `Error` with `code` `BAD_ARGUMENT`, `BAD_IMAGE`, `BAD_OPTION` or `LIMIT`.
#[wasm_bindgen(js_name = maskFromRgba, unchecked_return_type = "MaskInfo")]
pub fn mask_from_rgba(
    #[wasm_bindgen(unchecked_param_type = "Uint8Array | Uint8ClampedArray")] rgba: &JsValue,
    width: f64,
    height: f64,
    threshold_value: Option<f64>,
) -> Result<JsValue, JsValue> {
    let width = dimension("width", width)?;
    let height = dimension("height", height)?;
    let threshold = threshold(threshold_value)?;
    let rgba = bytes("rgba", rgba)?;
    let mask = Mask::from_rgba(width, height, &rgba, threshold).map_err(|e| mask_error(&e))?;
    mask_info(&mask)
}

/// Decodes PNG bytes and summarizes their alpha mask; see `maskFromRgba`.
///
/// Throws an `Error` with `code` `BAD_ARGUMENT`, `BAD_IMAGE`, `BAD_OPTION` or `LIMIT`.
#[wasm_bindgen(js_name = maskFromPng, unchecked_return_type = "MaskInfo")]
pub fn mask_from_png(
    #[wasm_bindgen(unchecked_param_type = "Uint8Array")] png: &JsValue,
    threshold_value: Option<f64>,
) -> Result<JsValue, JsValue> {
    let threshold = threshold(threshold_value)?;
    let png = bytes("png", png)?;
    let mask = Mask::from_png(&png, threshold).map_err(|e| mask_error(&e))?;
    mask_info(&mask)
}

/// Decodes PNG bytes (any bit depth or colour type) into straight-alpha RGBA8.
///
/// The size is checked from the PNG header before decoding. Throws an `Error` with `code`
/// `BAD_ARGUMENT`, `BAD_IMAGE` or `LIMIT`.
#[wasm_bindgen(js_name = decodePng, unchecked_return_type = "DecodedImage")]
pub fn decode_png(
    #[wasm_bindgen(unchecked_param_type = "Uint8Array")] png: &JsValue,
) -> Result<JsValue, JsValue> {
    let png = bytes("png", png)?;
    let image = RgbaImage::from_png(&png).map_err(|e| mask_error(&e))?;
    let out = js_sys::Object::new();
    let set = |key: &str, value: &JsValue| Reflect::set(&out, &JsValue::from_str(key), value);
    set("width", &JsValue::from(image.width()))?;
    set("height", &JsValue::from(image.height()))?;
    set("rgba", &Uint8Array::from(image.as_rgba()).into())?;
    Ok(out.into())
}

/// The crate version, for checking which build is loaded.
#[wasm_bindgen]
#[must_use]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_owned()
}
