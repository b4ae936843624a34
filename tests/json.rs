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

    fn numbers_read_to_the_nearest_float_as_the_standard_library_does() {
        // The reader must agree with `str::parse` bit for bit on every kind of input,
        // including `f32` and `f64` halfway cases (a table-free parser tried in its place
        // passed this, saved 3.5 KB gzipped and was dropped: docs/SIZE.md).
        fn check(text: &str) {
            let std64: f64 = text.parse().unwrap();
            match json::from_str::<f64>(text) {
                Ok(v) => assert_eq!(v.to_bits(), std64.to_bits(), "f64 {text}"),
                Err(e) => assert!(std64.is_infinite() && e.message() == "number out of range", "f64 {text}: {e}"),
            }
            let std32: f32 = text.parse().unwrap();
            match json::from_str::<f32>(text) {
                Ok(v) => assert_eq!(v.to_bits(), std32.to_bits(), "f32 {text}"),
                Err(e) => assert!(std32.is_infinite() && e.message() == "number out of range", "f32 {text}: {e}"),
            }
        }
        let mut bits = Bits(0x0123_4567_89ab_cdef);
        // Random digit strings, points and exponents.
        for _ in 0..20_000 {
            let x = bits.next();
            let digits = 1 + (x % 25) as usize;
            let mut text = String::new();
            if x & (1 << 40) != 0 {
                text.push('-');
            }
            let y = bits.next();
            let mut body: String = (0..digits).map(|k| char::from(b'0' + ((y >> (k % 16 * 4)) as u8 ^ k as u8) % 10)).collect();
            if body.len() > 1 && body.starts_with('0') {
                body.replace_range(0..1, "1");
            }
            text.push_str(&body);
            if x & (1 << 41) != 0 {
                text.push_str(".5");
                text.push_str(&body);
            }
            if x & (1 << 42) != 0 {
                text.push_str(&format!("e{}", (x >> 48) as i64 % 700 - 350));
            }
            check(&text);
        }
        // Every float's own shortest text and long expansions of it.
        for _ in 0..5_000 {
            let x = bits.next();
            let d = f64::from_bits(x >> 1);
            if d.is_finite() {
                check(&format!("{d:e}"));
                check(&format!("{d:.20e}"));
            }
            let f = f32::from_bits((x >> 33) as u32);
            if f.is_finite() {
                check(&format!("{f:e}"));
                check(&format!("{:.12e}", f64::from(f)));
            }
        }
        // Exact halfway points M * 2^E (M odd, one bit wider than the mantissa), and a hair
        // either side of them.
        for (width, lo_e, hi_e) in [(54u32, -20i32, 60i32), (25, -40, 90)] {
            for _ in 0..3_000 {
                let x = bits.next();
                let m = ((x % (1 << (width - 1))) | (1 << (width - 1)) | 1) as u128;
                let e = lo_e + (x >> 56) as i32 % (hi_e - lo_e);
                let text = if e >= 0 {
                    (m << e).to_string()
                } else {
                    // M * 5^-E / 10^-E.
                    let digits = (m * 5u128.pow((-e) as u32)).to_string();
                    let k = (-e) as usize;
                    let padded = format!("{digits:0>width$}", width = k + 1);
                    format!("{}.{}", &padded[..padded.len() - k], &padded[padded.len() - k..])
                };
                check(&text);
                let exponent = text.find('.').map_or(0, |p| text.len() - 1 - p) as i32;
                let mantissa = text.replace('.', "").trim_start_matches('0').to_owned();
                check(&format!("{mantissa}0000000000000000000001e{}", -exponent - 22));
                let below = (mantissa.parse::<u128>().unwrap() - 1).to_string();
                check(&format!("{below}99999999999999999999e{}", -exponent - 20));
                // The halfway point cut to 16 digits, and one unit above in the last: short
                // enough for the fast path, close enough that one f64 rounding lands on it.
                if mantissa.len() > 16 {
                    let cut: u64 = mantissa[..16].parse().unwrap();
                    let shift = mantissa.len() as i32 - 16 - exponent;
                    check(&format!("{cut}e{shift}"));
                    check(&format!("{}e{shift}", cut + 1));
                }
            }
        }
        for text in ["0", "-0", "0.0", "1e-400", "-1e-400", "1e400", "2.4703282292062327e-324", "2.4703282292062328e-324",
            "4.9406564584124654e-324", "2.2250738585072011e-308", "1.7976931348623157e308", "1.7976931348623158e308",
            "1.7976931348623159e308", "7.038531e-26", "1.00000005960464477539062499", "1.000000059604644775390625",
            "3.4028235677973366e38", "3.4028235677973367e38", "1.4012984643e-45", "7.006492321624085e-46", "0.000000000000000000000000000000000000000001"] {
            check(text);
        }
    }
}

both_targets! {
    fn an_error_at_a_multi_byte_character_counts_it_as_one_column() {
        // Before: the position fell inside the character, and the column counted the whole
        // text (a document's error named its end and the wrong JSON path).
        let ascii = json::from_str::<Value>("{\"width\":x, \"height\": 2}").unwrap_err();
        assert_eq!((ascii.line(), ascii.column()), (1, 10));
        for text in ["{\"width\":é, \"height\": 2}", "{\"width\":😀, \"height\": 2}"] {
            let e = json::from_str::<Value>(text).unwrap_err();
            assert_eq!((e.line(), e.column()), (1, 10), "{text}: {e}");
        }
        let bom = json::from_str::<Value>("\u{feff}{}").unwrap_err();
        assert_eq!((bom.line(), bom.column()), (1, 1), "{bom}");
        let doc = sprite_rig::document::RigDocument::from_json("{\"format\":\"sprite-rig\",\"version\":1,\"width\":é}").unwrap_err();
        assert!(doc.to_string().contains("at width") && doc.to_string().contains("column 44"), "{doc}");
    }

    fn a_key_given_twice_in_a_nested_object_is_refused() {
        // Before: only typed maps refused it; inside a free-form value (a document's
        // `options.mesh` or `options.editor`) the last value silently won.
        let e = json::from_str::<Value>(r#"{"mesh": {"tolerance": 1, "tolerance": 7.5}}"#).unwrap_err();
        assert!(e.message().contains("duplicate key `tolerance`"), "{e}");
        assert!(json::from_str::<Value>(r#"{"a": {"b": 1}, "c": {"b": 2}}"#).is_ok());
        let doc = r#"{"format":"sprite-rig","version":1,"width":4,"height":4,"skeleton":{"bones":[]},"options":{"editor":{"zoom":1,"zoom":2}}}"#;
        let e = sprite_rig::document::RigDocument::from_json(doc).unwrap_err();
        assert!(e.to_string().contains("duplicate key `zoom`"), "{e}");
    }

    fn a_document_skeleton_over_the_bone_limit_is_a_limit_error() {
        // Before: a malformed-JSON error (`BAD_DOCUMENT` in JS), where every other limit of a
        // document is `DocumentError::Limit` (`LIMIT`).
        let bones: Vec<String> = (0..1025)
            .map(|i| format!(r#"{{"name":"b{i}","head":[0,0],"tail":[1,1]}}"#))
            .collect();
        let doc = format!(
            r#"{{"format":"sprite-rig","version":1,"width":4,"height":4,"skeleton":{{"bones":[{}]}}}}"#,
            bones.join(",")
        );
        match sprite_rig::document::RigDocument::from_json(&doc) {
            Err(sprite_rig::document::DocumentError::Limit(e)) => {
                assert_eq!((e.value, e.max), (1025, 1024));
            }
            other => panic!("{other:?}"),
        }
        let fits = doc.replacen(r#"{"name":"b1024","head":[0,0],"tail":[1,1]},"#, "", 1);
        let fits = fits.replacen(r#",{"name":"b1024","head":[0,0],"tail":[1,1]}"#, "", 1);
        assert!(sprite_rig::document::RigDocument::from_json(&fits).is_ok());
    }
}
