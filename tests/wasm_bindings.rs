//! The binding layer itself, on wasm32 only: JS errors carry a `code` and the core's message,
//! and argument checks run before the core.
#![cfg(target_arch = "wasm32")]

use js_sys::{Reflect, Uint8Array, Uint8ClampedArray};
use sprite_rig::wasm::{decode_png, mask_from_png, mask_from_rgba};
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::wasm_bindgen_test;

const T_REX: &[u8] = include_bytes!("fixtures/t-rex.png");

fn code_and_message(error: JsValue) -> (String, String) {
    let error: js_sys::Error = error.dyn_into().expect("thrown value is an Error");
    let code = Reflect::get(&error, &"code".into())
        .ok()
        .and_then(|c| c.as_string());
    (code.unwrap_or_default(), error.message().into())
}

fn get_f64(value: &JsValue, key: &str) -> f64 {
    Reflect::get(value, &key.into())
        .ok()
        .and_then(|v| v.as_f64())
        .expect("numeric field")
}

#[wasm_bindgen_test]
fn mask_info_has_camel_case_fields_and_matches_the_core() {
    let image = sprite_rig::RgbaImage::from_png(T_REX).unwrap();
    let core = sprite_rig::Mask::from_image(&image, 128).unwrap();
    let rgba: JsValue = Uint8ClampedArray::from(image.as_rgba()).into();
    let info = mask_from_rgba(
        &rgba,
        &JsValue::from(256.0),
        &JsValue::from(256.0),
        &JsValue::from(128.0),
    )
    .unwrap();
    assert_eq!(get_f64(&info, "opaqueCount"), core.opaque_count() as f64);
    let bbox = Reflect::get(&info, &"bbox".into()).unwrap();
    assert_eq!(
        get_f64(&bbox, "x"),
        f64::from(core.bounding_box().unwrap().x)
    );
}

#[wasm_bindgen_test]
fn errors_carry_codes_and_messages() {
    let rgba: JsValue = Uint8Array::from(&[0u8; 16][..]).into();
    let cases = [
        (
            mask_from_rgba(
                &rgba,
                &JsValue::from(2.0),
                &JsValue::from(3.0),
                &JsValue::UNDEFINED,
            ),
            "BAD_IMAGE",
            "buffer length 16 does not match the image size: expected 24 bytes",
        ),
        (
            mask_from_rgba(
                &rgba,
                &JsValue::from(0.0),
                &JsValue::from(3.0),
                &JsValue::UNDEFINED,
            ),
            "BAD_IMAGE",
            "image size 0x3 is empty: width and height must be at least 1",
        ),
        (
            mask_from_rgba(
                &rgba,
                &JsValue::from(1e5),
                &JsValue::from(1e5),
                &JsValue::UNDEFINED,
            ),
            "LIMIT",
            "image too large: image side limit exceeded: 100000 is over the maximum of 16384",
        ),
        (
            mask_from_rgba(
                &rgba,
                &JsValue::from(2.0),
                &JsValue::from(2.0),
                &JsValue::from(0.0),
            ),
            "BAD_OPTION",
            "threshold must be a whole number from 1 to 255, got 0",
        ),
        (
            mask_from_rgba(
                &JsValue::from_str("x"),
                &JsValue::from(2.0),
                &JsValue::from(2.0),
                &JsValue::UNDEFINED,
            ),
            "BAD_ARGUMENT",
            "rgba must be a Uint8Array or Uint8ClampedArray",
        ),
        (
            mask_from_rgba(
                &rgba,
                &JsValue::from(f64::NAN),
                &JsValue::from(2.0),
                &JsValue::UNDEFINED,
            ),
            "BAD_ARGUMENT",
            "width must be a whole number from 0 to 4294967295, got NaN",
        ),
        (
            mask_from_png(&Uint8Array::from(&T_REX[..20]).into(), &JsValue::UNDEFINED),
            "BAD_IMAGE",
            "not a readable PNG: file ends inside the IHDR header",
        ),
        (
            decode_png(&Uint8Array::from(&b"nope"[..]).into()),
            "BAD_IMAGE",
            "not a readable PNG: missing PNG signature",
        ),
    ];
    for (result, code, message) in cases {
        let (got_code, got_message) = code_and_message(result.unwrap_err());
        assert_eq!((got_code.as_str(), got_message.as_str()), (code, message));
    }
}

#[wasm_bindgen_test]
fn nan_in_an_object_argument_is_refused_without_the_entries_replacer_too() {
    // The raw bindings (no js/guard.js, so no JS replacer registered) check with a Rust
    // closure: JSON would write the NaN as null, read as the default threshold.
    let png: JsValue = Uint8Array::from(T_REX).into();
    let options = js_sys::Object::new();
    Reflect::set(&options, &"threshold".into(), &JsValue::from_f64(f64::NAN)).unwrap();
    let (code, message) = code_and_message(
        sprite_rig::wasm::Rig::from_png(&png, &options.into())
            .err()
            .expect("refused"),
    );
    assert_eq!(code, "BAD_OPTION");
    assert_eq!(
        message,
        "meshOptions has NaN at `threshold`: numbers must be finite"
    );
    let fine = js_sys::Object::new();
    Reflect::set(&fine, &"threshold".into(), &JsValue::from_f64(100.0)).unwrap();
    assert!(sprite_rig::wasm::Rig::from_png(&png, &fine.into()).is_ok());
}
