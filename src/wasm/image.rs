//! Image and mask exports.

// Without the `authoring` feature (the playback runtime) the authoring methods are not
// compiled, and the helpers and imports only they use are unused.
#![cfg_attr(not(feature = "authoring"), allow(unused_imports, dead_code))]

use super::{bytes, dimension, mask_error, threshold};
use crate::mask::{Mask, PixelRect, RgbaImage};
use js_sys::{Reflect, Uint8Array};
use wasm_bindgen::prelude::*;

/// `{width, height, threshold, opaqueCount, bbox}`, `bbox` `null` for an empty mask.
fn mask_info(mask: &Mask) -> Result<JsValue, JsValue> {
    let out = js_sys::Object::new();
    let set = |key: &str, value: JsValue| Reflect::set(&out, &JsValue::from_str(key), &value);
    set("width", mask.width().into())?;
    set("height", mask.height().into())?;
    set("threshold", mask.threshold().into())?;
    set("opaqueCount", JsValue::from(mask.opaque_count() as f64))?;
    let bbox = match mask.bounding_box() {
        Some(PixelRect {
            x,
            y,
            width,
            height,
        }) => {
            let b = js_sys::Object::new();
            for (key, v) in [("x", x), ("y", y), ("width", width), ("height", height)] {
                Reflect::set(&b, &JsValue::from_str(key), &v.into())?;
            }
            b.into()
        }
        None => JsValue::NULL,
    };
    set("bbox", bbox)?;
    Ok(out.into())
}

/// Summarizes the alpha mask of an RGBA8 buffer (`Uint8Array` or the `Uint8ClampedArray`
/// of `ImageData`) of `4 * width * height` bytes: a pixel is opaque when its alpha is at
/// or above `threshold` (default 128).
///
/// Throws an `Error` with `code` `BAD_ARGUMENT`, `BAD_IMAGE`, `BAD_OPTION` or `LIMIT`.
#[cfg(feature = "authoring")]
#[wasm_bindgen(js_name = maskFromRgba, unchecked_return_type = "MaskInfo")]
pub fn mask_from_rgba(
    #[wasm_bindgen(unchecked_param_type = "Uint8Array | Uint8ClampedArray")] rgba: &JsValue,
    #[wasm_bindgen(unchecked_param_type = "number")] width: &JsValue,
    #[wasm_bindgen(unchecked_param_type = "number")] height: &JsValue,
    #[wasm_bindgen(js_name = threshold, unchecked_optional_param_type = "number")]
    threshold_value: &JsValue,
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
#[cfg(feature = "authoring")]
#[wasm_bindgen(js_name = maskFromPng, unchecked_return_type = "MaskInfo")]
pub fn mask_from_png(
    #[wasm_bindgen(unchecked_param_type = "Uint8Array")] png: &JsValue,
    #[wasm_bindgen(js_name = threshold, unchecked_optional_param_type = "number")]
    threshold_value: &JsValue,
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
