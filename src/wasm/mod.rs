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

/// A number argument read without coercion (`None` when `undefined` or `null`); anything
/// else, a numeric string or an object with `valueOf` included, is `BAD_ARGUMENT`. No user
/// code runs, so nothing can free or re-enter the object the call is on.
pub(crate) fn number_arg(name: &str, value: &JsValue) -> Result<Option<f64>, JsValue> {
    if value.is_undefined() || value.is_null() {
        return Ok(None);
    }
    value
        .as_f64()
        .map(Some)
        .ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{name} must be a number")))
}

/// A JS number that must be a whole number in `min..=max`.
pub(crate) fn whole_number(name: &str, value: f64, min: f64, max: f64) -> Result<f64, JsValue> {
    if !value.is_finite() || value.fract() != 0.0 || value < min || value > max {
        return Err(js_error(
            "BAD_ARGUMENT",
            &format!(
                "{name} must be a whole number from {min} to {max}, got {}",
                js_number(value)
            ),
        ));
    }
    Ok(value)
}

/// A number as JavaScript prints it where Rust's formatting differs (`Infinity`, not
/// `inf`), for messages.
pub(crate) fn js_number(value: f64) -> String {
    if value.is_infinite() {
        if value > 0.0 { "Infinity" } else { "-Infinity" }.to_owned()
    } else {
        value.to_string()
    }
}

/// An image dimension: a JS number (never coerced: a string, an array or an object with
/// `valueOf` is `BAD_ARGUMENT`, as for every number argument) that is a whole number.
pub(crate) fn dimension(name: &str, value: &JsValue) -> Result<u32, JsValue> {
    let n = value
        .as_f64()
        .ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{name} must be a number")))?;
    Ok(whole_number(name, n, 0.0, f64::from(u32::MAX))? as u32)
}

/// The optional alpha threshold (a JS number, not coerced; default 128): `BAD_OPTION`
/// unless a whole number from 1 to 255.
pub(crate) fn threshold(value: &JsValue) -> Result<u8, JsValue> {
    match number_arg("threshold", value)? {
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

impl TypedKind {
    /// The name the intrinsic `Symbol.toStringTag` getter gives an array of this kind.
    fn name(self) -> &'static str {
        match self {
            Self::F32 => "Float32Array",
            Self::U16 => "Uint16Array",
            Self::U8 => "Uint8Array",
            Self::U8Clamped => "Uint8ClampedArray",
        }
    }
}

/// The getters of `%TypedArray%.prototype` that read a typed array's internal slots:
/// `Symbol.toStringTag` (its kind, `undefined` for anything that is not a typed array),
/// `buffer`, `byteOffset` and `length`. Taken once, when the module is first used.
struct Intrinsics {
    /// An empty argument list for `Reflect.apply`.
    no_arguments: js_sys::Array,
    tag: js_sys::Function,
    buffer: js_sys::Function,
    byte_offset: js_sys::Function,
    length: js_sys::Function,
    /// `Array.isArray`, called through `Reflect.apply`: on a revoked proxy it throws, and
    /// js-sys's own binding of it does not catch.
    is_array: js_sys::Function,
}

impl Intrinsics {
    fn new() -> Option<Self> {
        let uint8 = js_sys::Object::get_prototype_of(&Uint8Array::new_with_length(0));
        let typed = js_sys::Object::get_prototype_of(&uint8);
        let getter = |key: &JsValue| -> Option<js_sys::Function> {
            let d = js_sys::Reflect::get_own_property_descriptor(&typed, key).ok()?;
            js_sys::Reflect::get(&d, &JsValue::from_str("get"))
                .ok()?
                .dyn_into()
                .ok()
        };
        Some(Self {
            no_arguments: js_sys::Array::new(),
            tag: getter(&js_sys::Symbol::to_string_tag().into())?,
            buffer: getter(&JsValue::from_str("buffer"))?,
            byte_offset: getter(&JsValue::from_str("byteOffset"))?,
            length: getter(&JsValue::from_str("length"))?,
            is_array: js_sys::Reflect::get(
                &js_sys::Array::new().constructor(),
                &JsValue::from_str("isArray"),
            )
            .ok()?
            .dyn_into()
            .ok()?,
        })
    }
}

/// Whether `value` is a JS array (`Array.isArray`), through a call that catches: a revoked
/// proxy makes `Array.isArray` throw, and an exception escaping a method would leave its rig
/// or skinner borrowed for good ([`float32_view`]). `BAD_ARGUMENT` naming `name` then.
pub(crate) fn is_array(name: &str, value: &JsValue) -> Result<bool, JsValue> {
    if !value.is_object() {
        return Ok(false);
    }
    INTRINSICS.with(|intrinsics| {
        let i = intrinsics
            .as_ref()
            .ok_or_else(|| js_error("INTERNAL", "typed array intrinsics not found"))?;
        js_sys::Reflect::apply(&i.is_array, &JsValue::UNDEFINED, &js_sys::Array::of1(value))
            .map(|v| v.is_truthy())
            .map_err(|_| {
                js_error(
                    "BAD_ARGUMENT",
                    &format!("{name} cannot be read (a revoked proxy?)"),
                )
            })
    })
}

thread_local! {
    static INTRINSICS: Option<Intrinsics> = Intrinsics::new();
}

/// A fresh `Float32Array` view of the memory of `value` when it is a `Float32Array` (or of a
/// subclass), else `None`. Nothing is looked up on `value` itself: its kind, buffer, offset
/// and length come from the intrinsic getters, which read internal slots and refuse
/// (through `Reflect.apply`, whose binding catches) anything without them, a proxy
/// included. The bindings then only use the view. wasm-bindgen passes an imported type such
/// as `Float32Array` unchecked and looks its members up on the object: were one to throw (a
/// proxy's trap, an own throwing `length`, a prototype of the caller's), the exception would
/// skip the end of the Rust call that holds the rig or skinner borrowed, and every later call
/// on it would fail with "recursive use of an object".
fn float32_view(value: &JsValue) -> Option<js_sys::Float32Array> {
    INTRINSICS.with(|intrinsics| {
        let i = intrinsics.as_ref()?;
        let read =
            |getter: &js_sys::Function| js_sys::Reflect::apply(getter, value, &i.no_arguments).ok();
        if !is_kind(i, value, TypedKind::F32) {
            return None;
        }
        let length = u32::try_from(read(&i.length)?.as_f64()? as u64).ok()?;
        if length == 0 {
            // Also what a detached array reports; a view of a detached buffer cannot be made.
            return Some(js_sys::Float32Array::new_with_length(0));
        }
        let buffer = read(&i.buffer)?;
        let offset = u32::try_from(read(&i.byte_offset)?.as_f64()? as u64).ok()?;
        Some(js_sys::Float32Array::new_with_byte_offset_and_length(
            &buffer, offset, length,
        ))
    })
}

/// Whether the intrinsic `Symbol.toStringTag` getter names `value` a typed array of `kind`.
fn is_kind(i: &Intrinsics, value: &JsValue, kind: TypedKind) -> bool {
    js_sys::Reflect::apply(&i.tag, value, &i.no_arguments)
        .ok()
        .and_then(|tag| tag.as_string())
        .is_some_and(|tag| tag == kind.name())
}

/// A copy of `value`'s elements, made by the intrinsic constructor of `kind` (which reads a
/// typed array's internal slots only), when `value` is a typed array of `kind`: for inputs,
/// which are copied into wasm memory anyway; two calls into JS where a view ([`float32_view`]) takes five.
fn typed_copy(value: &JsValue, kind: TypedKind) -> Option<JsValue> {
    INTRINSICS.with(|intrinsics| {
        let i = intrinsics.as_ref()?;
        if !is_kind(i, value, kind) {
            return None;
        }
        // The constructor below is no catching binding, and it throws on a detached array or
        // a view out of its shrunk resizable buffer: both read as length 0 through the
        // intrinsic getter, so they are copied as the empty array they now are.
        let length = js_sys::Reflect::apply(&i.length, value, &i.no_arguments).ok()?;
        if length.as_f64() == Some(0.0) {
            return Some(match kind {
                TypedKind::F32 => js_sys::Float32Array::new_with_length(0).into(),
                TypedKind::U16 => js_sys::Uint16Array::new_with_length(0).into(),
                TypedKind::U8 => Uint8Array::new_with_length(0).into(),
                TypedKind::U8Clamped => Uint8ClampedArray::new_with_length(0).into(),
            });
        }
        let source = value.unchecked_ref::<js_sys::Object>();
        Some(match kind {
            TypedKind::F32 => js_sys::Float32Array::new(source).into(),
            TypedKind::U16 => js_sys::Uint16Array::new(source).into(),
            TypedKind::U8 => Uint8Array::new(source).into(),
            TypedKind::U8Clamped => Uint8ClampedArray::new(source).into(),
        })
    })
}

/// A fresh `Float32Array` view of `out`'s memory ([`float32_view`]), for reading its length
/// and writing into it; `BAD_ARGUMENT` unless `out` is a `Float32Array`.
pub(crate) fn float32_out(out: &JsValue) -> Result<js_sys::Float32Array, JsValue> {
    float32_view(out).ok_or_else(|| js_error("BAD_ARGUMENT", "out must be a Float32Array"))
}

/// Copies a `Float32Array` ([`typed_copy`]) into wasm memory; `BAD_ARGUMENT` naming `name`
/// for anything else.
pub(crate) fn floats(name: &str, value: &JsValue) -> Result<Vec<f32>, JsValue> {
    typed_copy(value, TypedKind::F32)
        .map(|v| v.unchecked_into::<js_sys::Float32Array>().to_vec())
        .ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{name} must be a Float32Array")))
}

/// Copies a `Uint16Array` ([`typed_copy`]) into wasm memory; `BAD_ARGUMENT` naming `name`
/// for anything else.
pub(crate) fn u16s(name: &str, value: &JsValue) -> Result<Vec<u16>, JsValue> {
    typed_copy(value, TypedKind::U16)
        .map(|v| v.unchecked_into::<js_sys::Uint16Array>().to_vec())
        .ok_or_else(|| js_error("BAD_ARGUMENT", &format!("{name} must be a Uint16Array")))
}

/// Copies a `Uint8Array` or `Uint8ClampedArray` ([`typed_copy`]) into wasm memory.
pub(crate) fn bytes(name: &str, value: &JsValue) -> Result<Vec<u8>, JsValue> {
    if let Some(v) = typed_copy(value, TypedKind::U8) {
        Ok(v.unchecked_into::<Uint8Array>().to_vec())
    } else if let Some(v) = typed_copy(value, TypedKind::U8Clamped) {
        Ok(v.unchecked_into::<Uint8ClampedArray>().to_vec())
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

thread_local! {
    /// The replacer object arguments are turned into JSON with, once the entries register
    /// it ([`set_json_replacer`]).
    pub(crate) static JSON_REPLACER: std::cell::RefCell<Option<js_sys::Function>> =
        const { std::cell::RefCell::new(None) };
}

/// Registers the `JSON.stringify` replacer for object arguments: a JS function that throws
/// `{ nonFiniteKey, nonFiniteValue }` at the first NaN or ±Infinity (js/guard.js passes one
/// at start). Anything but a function is ignored.
#[doc(hidden)]
#[wasm_bindgen(js_name = __setJsonReplacer)]
pub fn set_json_replacer(replacer: JsValue) {
    if let Some(f) = replacer.dyn_ref::<js_sys::Function>() {
        JSON_REPLACER.with(|r| *r.borrow_mut() = Some(f.clone()));
    }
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
