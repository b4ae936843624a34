//! The crate's JSON reader and writer against `serde_json` (the library it replaced, a
//! dev-dependency here only): the same text for numbers and strings, the same messages
//! and positions for bad input, and exact round trips. Runs natively and on wasm32.

use sprite_rig::both_targets;
use sprite_rig::json::{self, FromJson, JsonError, Reader, Value};
use std::collections::BTreeMap;

/// xorshift64: a fixed-seed stream of bits.
struct Bits(u64);

impl Bits {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

/// Both libraries' error texts for `text` read as `T`.
fn errors<T, S>(text: &str) -> (Option<String>, Option<String>)
where
    T: FromJson,
    S: serde::de::DeserializeOwned,
{
    (
        json::from_str::<T>(text).err().map(|e| e.to_string()),
        serde_json::from_str::<S>(text).err().map(|e| e.to_string()),
    )
}

/// A struct read both ways: two fields, one optional, unknown fields refused.
#[derive(Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Probe {
    a: f32,
    b: Option<u32>,
}

impl FromJson for Probe {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        let (mut a, mut b) = (None, None);
        r.object("struct Probe", |r, key| match key {
            "a" => r.field(&mut a, key),
            "b" => r.field(&mut b, key),
            _ => Err(r.unknown_field(key, &["a", "b"])),
        })?;
        Ok(Probe {
            a: r.required(a, "a")?,
            b: b.flatten(),
        })
    }
}

both_targets! {
    fn floats_integers_and_strings_are_written_as_serde_json_wrote_them() {
        let mut bits = Bits(0x9e37_79b9_7f4a_7c15);
        for _ in 0..20_000 {
            let x = bits.next();
            let f = f32::from_bits(x as u32);
            if f.is_finite() {
                let ours = json::to_string(&f);
                assert_eq!(ours, serde_json::to_string(&f).unwrap());
                assert_eq!(json::from_str::<f32>(&ours).unwrap().to_bits(), f.to_bits(), "{ours}");
            }
            let d = f64::from_bits(x);
            if d.is_finite() {
                let ours = json::to_string(&d);
                assert_eq!(ours, serde_json::to_string(&d).unwrap());
                assert_eq!(json::from_str::<f64>(&ours).unwrap().to_bits(), d.to_bits(), "{ours}");
            }
            assert_eq!(json::to_string(&(x as i64)), serde_json::to_string(&(x as i64)).unwrap());
            let s: String = (0..6).filter_map(|k| char::from_u32(((x >> (k * 10)) & 0x3ff) as u32)).collect();
            let written = json::to_string(&s);
            assert_eq!(written, serde_json::to_string(&s).unwrap());
            assert_eq!(json::from_str::<String>(&written).unwrap(), s);
        }
        // Decimal text to f32 rounds once, as serde_json's exact parser does.
        for _ in 0..5_000 {
            let x = bits.next();
            let text = format!("{}e{}", (x % 100_000_000) as f64 / 1000.0, (x >> 40) % 60);
            let ours = json::from_str::<f32>(&text).map(f32::to_bits).ok();
            let theirs = serde_json::from_str::<f32>(&text).map(f32::to_bits).ok();
            assert_eq!(ours, theirs, "{text}");
        }
    }

    fn any_value_round_trips_with_sorted_keys() {
        let text = r#"{"z": -0, "a": [1, 1.0, -5, 1e20, 12345678901234567890123, 0.1, 1.5e-7, true, null],
            "s": "\u0001\"\\\/é\ud83d\ude00", "o": {}}"#;
        let ours = json::to_string(&json::from_str::<Value>(text).unwrap());
        let theirs = serde_json::to_string(&serde_json::from_str::<serde_json::Value>(text).unwrap()).unwrap();
        assert_eq!(ours, theirs);
        assert_eq!(json::to_string(&json::from_str::<Value>(&ours).unwrap()), ours);
    }

    fn bad_input_gets_serde_json_s_message_and_position() {
        let cases = [
            "[1, \"x\"]", "[1, 2", "[1,]", "[1 2]", "[01]", "[1.]", "[1e]", "[-]", "[tru]", "[1e39]",
            "[1e400]", "{", "[\"a\\q\"]", "[\"\\ud800\"]", "[null]", "[true]", "[{}]", "[[]]",
            "  [1]  x", "", "[1.5]", "[-1]", "[\n1,\n \"x\"]", "[4294967296]", "[\"\u{1}\"]",
        ];
        for text in cases {
            let (ours, theirs) = errors::<Vec<f32>, Vec<f32>>(text);
            assert_eq!(ours, theirs, "f32 {text:?}");
            let (ours, theirs) = errors::<Vec<u32>, Vec<u32>>(text);
            assert_eq!(ours, theirs, "u32 {text:?}");
            let (ours, theirs) = errors::<Vec<String>, Vec<String>>(text);
            assert_eq!(ours, theirs, "string {text:?}");
            let (ours, theirs) = errors::<[f32; 2], [f32; 2]>(text);
            assert_eq!(ours, theirs, "pair {text:?}");
        }
        let objects = [
            r#"{"a":1,"c":2}"#, r#"{"b":1}"#, r#"{"a":1,"a":2}"#, r#"{"a":"x"}"#, r#"{"a":1,"b":null}"#,
            r#"{"a":1,"b":-1}"#, r#"{"a":1,}"#, r#"{"a" 1}"#, r#"{1:2}"#, r#"{"a":1"#,
        ];
        for text in objects {
            let (ours, theirs) = errors::<Probe, Probe>(text);
            assert_eq!(ours, theirs, "{text:?}");
        }
        assert_eq!(json::from_str::<Probe>(r#"{"b": null, "a": 2}"#).unwrap(), Probe { a: 2.0, b: None });
    }

    fn nesting_is_bounded() {
        let deep = "[".repeat(200) + &"]".repeat(200);
        let err = json::from_str::<Value>(&deep).unwrap_err();
        assert_eq!(err.message(), "recursion limit exceeded");
        let fine = "[".repeat(100) + &"]".repeat(100);
        assert!(json::from_str::<Value>(&fine).is_ok());
        let map: BTreeMap<String, Vec<u8>> = json::from_str(r#"{"b": [1], "a": []}"#).unwrap();
        assert_eq!(json::to_string(&map), r#"{"a":[],"b":[1]}"#);
    }
}
