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
//! | `BAD_SKELETON`, `BAD_POSE`, `BAD_DOCUMENT` | skeleton, pose, clip or rig document JSON is invalid (the message says where) |
//! | `NOT_FOUND` | a layer, bone or clip named does not exist |
//! | `INTERNAL` | a bug: a Rust panic, reported with its message by the JS entries (`js/guard.js`); reload the module after it |

use crate::mask::{MaskError, DEFAULT_THRESHOLD};
use js_sys::{Reflect, Uint8Array, Uint8ClampedArray};
use wasm_bindgen::prelude::*;

mod image;
mod rig;
mod skin;

pub use image::decode_png;
#[cfg(feature = "authoring")]
pub use image::{mask_from_png, mask_from_rgba};
pub use rig::Rig;
pub use skin::Skinner;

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
export type ErrorCode = "BAD_ARGUMENT" | "BAD_IMAGE" | "BAD_OPTION" | "BAD_SKELETON" | "BAD_POSE" | "BAD_DOCUMENT" | "NOT_FOUND" | "LIMIT" | "FREED" | "INTERNAL";
"#;

/// Makes a JS `Error` with a `code` property.
pub(crate) fn js_error(code: &str, message: &str) -> JsValue {
    let error = js_sys::Error::new(message);
    // Setting a property on a fresh Error object cannot fail; if it somehow did, the
    // error is still thrown, only without its code.
    let _ = Reflect::set(&error, &JsValue::from_str("code"), &JsValue::from_str(code));
    error.into()
}

pub(crate) fn mask_error(e: &MaskError) -> JsValue {
    let code = match e {
        MaskError::Limit(_) => "LIMIT",
        MaskError::BadThreshold => "BAD_OPTION",
        _ => "BAD_IMAGE",
    };
    js_error(code, &e.to_string())
}

/// A JS number that must be a whole number in `0..=max`.
pub(crate) fn whole_number(name: &str, value: f64, max: f64) -> Result<f64, JsValue> {
    if !value.is_finite() || value.fract() != 0.0 || value < 0.0 || value > max {
        return Err(js_error(
            "BAD_ARGUMENT",
            &format!("{name} must be a whole number from 0 to {max}, got {value}"),
        ));
    }
    Ok(value)
}

pub(crate) fn dimension(name: &str, value: f64) -> Result<u32, JsValue> {
    Ok(whole_number(name, value, f64::from(u32::MAX))? as u32)
}

pub(crate) fn threshold(value: Option<f64>) -> Result<u8, JsValue> {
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

/// A string argument; `BAD_ARGUMENT` for anything else. Every string parameter of the
/// bindings is taken as a `JsValue` and read here, never as `&str` or `String`: the glue
/// wasm-bindgen generates for those copies the argument without checking it is a string,
/// and a number or an object there (no `length`) reallocates a block never allocated and
/// corrupts wasm memory (`memory access out of bounds` from then on; wasm-bindgen 0.2.130).
pub(crate) fn string_arg(name: &str, value: &JsValue) -> Result<String, JsValue> {
    value
        .as_string()
        .ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{name} must be a string")))
}

/// As [`string_arg`], with `undefined` and `null` read as none.
pub(crate) fn optional_string_arg(name: &str, value: &JsValue) -> Result<Option<String>, JsValue> {
    if value.is_undefined() || value.is_null() {
        Ok(None)
    } else {
        string_arg(name, value).map(Some)
    }
}

/// The typed-array kinds the bindings take.
#[derive(Clone, Copy)]
pub(crate) enum TypedKind {
    /// `Float32Array`.
    F32,
    /// `Uint16Array`.
    U16,
    /// `Uint8Array`.
    U8,
    /// `Uint8ClampedArray`.
    U8Clamped,
}

thread_local! {
    /// The intrinsic prototype of each [`TypedKind`], taken from a fresh array once.
    static PROTOTYPES: [JsValue; 4] = [
        js_sys::Object::get_prototype_of(&js_sys::Float32Array::new_with_length(0)).into(),
        js_sys::Object::get_prototype_of(&js_sys::Uint16Array::new_with_length(0)).into(),
        js_sys::Object::get_prototype_of(&Uint8Array::new_with_length(0)).into(),
        js_sys::Object::get_prototype_of(&Uint8ClampedArray::new_with_length(0)).into(),
    ];
}

/// The members the glue and `js_sys` look up on a typed array the caller passes: `length`
/// (every copy in or out reads it) and `set` (a copy into an `out` array); a copy in calls
/// `set` on a view of wasm memory of its own, which reads the source's internal slots only.
const TYPED_MEMBERS: [&str; 2] = ["length", "set"];

/// Whether `value` is a genuine typed array of `kind` or of a subclass of it (node's `Buffer`
/// is one of `Uint8Array`): a view (not a proxy of one) whose prototype chain reaches the
/// intrinsic prototype, with neither the value nor a prototype before that one defining a
/// member the glue calls ([`TYPED_MEMBERS`]). wasm-bindgen passes an imported type such as
/// `Float32Array` unchecked, and its members are looked up on the object: were one to throw
/// (a proxy's trap, an own throwing `length` getter, a prototype of the caller's), the
/// exception would skip the end of the Rust call that holds the rig or skinner borrowed, and
/// every later call on it would fail with "recursive use of an object". Every step here goes
/// through `Reflect`, whose bindings catch what a trap throws.
pub(crate) fn is_typed_array(value: &JsValue, kind: TypedKind) -> bool {
    if !js_sys::ArrayBuffer::is_view(value) {
        return false;
    }
    let intrinsic = PROTOTYPES.with(|p| p[kind as usize].clone());
    let shadows = |object: &JsValue| {
        TYPED_MEMBERS.iter().any(|name| {
            js_sys::Reflect::get_own_property_descriptor(
                object.unchecked_ref::<js_sys::Object>(),
                &JsValue::from_str(name),
            )
            .map_or(true, |d| !d.is_undefined())
        })
    };
    let mut object = value.clone();
    // A subclass of a subclass is as deep as anyone goes; a longer chain is refused.
    for _ in 0..8 {
        if object == intrinsic {
            return true;
        }
        if !object.is_object() || shadows(&object) {
            return false;
        }
        match js_sys::Reflect::get_prototype_of(&object) {
            Ok(prototype) => object = prototype.into(),
            Err(_) => return false,
        }
    }
    false
}

/// `BAD_ARGUMENT` unless `out` is a genuine `Float32Array` ([`is_typed_array`]).
pub(crate) fn check_float32_array(out: &JsValue) -> Result<(), JsValue> {
    if is_typed_array(out, TypedKind::F32) {
        Ok(())
    } else {
        Err(js_error("BAD_ARGUMENT", "out must be a Float32Array"))
    }
}

/// Copies a genuine `Float32Array` ([`is_typed_array`]) into wasm memory; `BAD_ARGUMENT`
/// naming `name` for anything else.
pub(crate) fn floats(name: &str, value: &JsValue) -> Result<Vec<f32>, JsValue> {
    if is_typed_array(value, TypedKind::F32) {
        Ok(value.unchecked_ref::<js_sys::Float32Array>().to_vec())
    } else {
        Err(js_error(
            "BAD_ARGUMENT",
            &format!("{name} must be a Float32Array"),
        ))
    }
}

/// Copies a genuine `Uint16Array` ([`is_typed_array`]) into wasm memory; `BAD_ARGUMENT`
/// naming `name` for anything else.
pub(crate) fn u16s(name: &str, value: &JsValue) -> Result<Vec<u16>, JsValue> {
    if is_typed_array(value, TypedKind::U16) {
        Ok(value.unchecked_ref::<js_sys::Uint16Array>().to_vec())
    } else {
        Err(js_error(
            "BAD_ARGUMENT",
            &format!("{name} must be a Uint16Array"),
        ))
    }
}

/// Copies a genuine `Uint8Array` or `Uint8ClampedArray` ([`is_typed_array`]) into wasm memory.
pub(crate) fn bytes(name: &str, value: &JsValue) -> Result<Vec<u8>, JsValue> {
    if is_typed_array(value, TypedKind::U8) {
        Ok(value.unchecked_ref::<Uint8Array>().to_vec())
    } else if is_typed_array(value, TypedKind::U8Clamped) {
        Ok(value.unchecked_ref::<Uint8ClampedArray>().to_vec())
    } else {
        Err(js_error(
            "BAD_ARGUMENT",
            &format!("{name} must be a Uint8Array or Uint8ClampedArray"),
        ))
    }
}

thread_local! {
    static LAST_PANIC: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Runs when the module is instantiated: keeps the message of any panic, so the JS entry can
/// report it as an `Error` with code `INTERNAL` instead of a bare `RuntimeError: unreachable`.
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        let message = info.to_string();
        LAST_PANIC.with(|p| *p.borrow_mut() = Some(message));
    }));
}

/// The message of the last panic, once (then `undefined`). Used by the JS entries.
#[wasm_bindgen(js_name = takePanicMessage)]
#[must_use]
pub fn take_panic_message() -> Option<String> {
    LAST_PANIC.with(|p| p.borrow_mut().take())
}

/// Panics on purpose, so tests can check that a panic reaches JS as an `INTERNAL` error.
#[doc(hidden)]
#[wasm_bindgen(js_name = __panicForTests)]
pub fn panic_for_tests(#[wasm_bindgen(unchecked_param_type = "string")] message: JsValue) {
    let message = message.as_string().unwrap_or_default();
    // A deliberate panic: the only one in the crate, reachable only from this test hook.
    std::panic::panic_any(message);
}

/// The crate version, for checking which build is loaded.
#[wasm_bindgen]
#[must_use]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_owned()
}
