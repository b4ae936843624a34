//! The fuzz targets' bodies (`fuzz/src/lib.rs`) on mutated seeds, on the stable toolchain:
//! cargo-fuzz needs nightly, so `npm test` runs the same invariants on a few thousand
//! fixed-seed mutants of a rig document, a skeleton, and poses and clips. Mutations are
//! structural (a JSON value replaced by one of another type or an extreme number, a key or
//! element removed, a string swapped for another name from the same document, ...) and
//! textual (bytes replaced, spans deleted, duplicated or cut, JSON tokens inserted), so they
//! reach both the validation behind a well-formed document and the reader's error paths.
//! PNG files are mutated chunk by chunk with their CRCs put right (header fields, image
//! data, chunks dropped, repeated or added), so the decoder goes past its checksum checks.
//! Each case must end in a result, never a panic: a panic fails the test with the case's
//! number and input.

// Native only: a case is caught with `catch_unwind`, which wasm32 (panic = abort) lacks.
#![cfg(not(target_arch = "wasm32"))]

#[path = "../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod fuzz;

use sprite_rig::json::{self, Number, Value};
use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// splitmix64: small, fixed-seed.
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Numbers that sit on the edges validation must catch: signs, zero, huge, tiny,
/// beyond f32, integers past u16/u32 and the limits.
const NUMBERS: [f64; 16] = [
    0.0,
    -0.0,
    -1.0,
    1.0,
    0.5,
    1e-45,
    -1e-30,
    1e30,
    3.5e38,
    1e300,
    65535.0,
    65536.0,
    4294967296.0,
    1e7,
    123456789.0,
    -2147483649.0,
];

/// JSON text inserted by the textual mutations.
const TOKENS: [&str; 22] = [
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "\\",
    "-",
    "0",
    "1e999",
    "-1e999",
    "null",
    "true",
    "\"\\u0000\"",
    "\"\\ud800\"",
    "\"name\"",
    "\"parent\"",
    "[[[[[[[[",
    "1.",
    "01",
    "\u{e9}",
];

/// Every string in `v` (bone names, clip names, ...), for swaps.
fn strings(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::String(s) if s.len() < 40 => out.push(s.clone()),
        Value::Array(a) => a.iter().for_each(|x| strings(x, out)),
        Value::Object(o) => {
            out.extend(o.keys().cloned());
            o.values().for_each(|x| strings(x, out));
        }
        _ => {}
    }
}

/// The elements of `a` a mutation may pick: all of a short array, the first two and the
/// last of a long one (mesh vertices, weights), so that most mutations land on the
/// document's structure, not in its bulk numbers.
fn visited(a: &mut [Value]) -> impl Iterator<Item = &mut Value> {
    let n = a.len();
    a.iter_mut()
        .enumerate()
        .filter(move |&(i, _)| n <= 8 || i < 2 || i + 1 == n)
        .map(|(_, x)| x)
}

fn count(v: &Value) -> usize {
    1 + match v {
        Value::Array(a) if a.len() > 8 => {
            a.iter().take(2).map(count).sum::<usize>() + a.last().map_or(0, count)
        }
        Value::Array(a) => a.iter().map(count).sum(),
        Value::Object(o) => o.values().map(count).sum(),
        _ => 0,
    }
}

/// Calls `f` on the `n`-th node of `v` in pre-order; whether there was one.
fn with_node(v: &mut Value, n: &mut usize, f: &mut dyn FnMut(&mut Value)) -> bool {
    if *n == 0 {
        f(v);
        return true;
    }
    *n -= 1;
    match v {
        Value::Array(a) => visited(a).any(|x| with_node(x, n, f)),
        Value::Object(o) => o.values_mut().any(|x| with_node(x, n, f)),
        _ => false,
    }
}

fn random_scalar(g: &mut Gen, names: &[String]) -> Value {
    match g.below(6) {
        0 => Value::Null,
        1 => Value::Bool(g.below(2) == 0),
        2 => Value::Number(Number::Float(*g.pick(&NUMBERS))),
        3 => Value::Number(Number::PosInt(g.next() >> g.below(64))),
        4 => Value::String(g.pick(names).clone()),
        _ => Value::String(String::new()),
    }
}

/// One structural change to `doc`.
fn mutate_value(g: &mut Gen, doc: &mut Value, names: &[String]) {
    let mut n = g.below(count(doc));
    with_node(doc, &mut n, &mut |node| mutate_node(g, node, names));
}

fn mutate_node(g: &mut Gen, node: &mut Value, names: &[String]) {
    match g.below(8) {
        0 | 1 => *node = random_scalar(g, names),
        2 => match node {
            Value::Array(a) if !a.is_empty() => {
                let i = g.below(a.len());
                a.remove(i);
            }
            Value::Object(o) if !o.is_empty() => {
                let key = o.keys().nth(g.below(o.len())).cloned().unwrap_or_default();
                o.remove(&key);
            }
            _ => *node = Value::Array(Vec::new()),
        },
        3 => match node {
            Value::Array(a) if !a.is_empty() => {
                let x = a[g.below(a.len())].clone();
                let at = g.below(a.len() + 1);
                for _ in 0..=g.below(3) {
                    a.insert(at, x.clone());
                }
            }
            Value::Object(o) => {
                o.insert(g.pick(names).clone(), random_scalar(g, names));
            }
            _ => *node = Value::Object(BTreeMap::new()),
        },
        4 => *node = Value::Array(vec![node.clone()]),
        5 => {
            if let Value::Number(x) = node {
                let f = x.as_f64();
                *node = Value::Number(Number::Float(match g.below(4) {
                    0 => -f,
                    1 => f * 1e6,
                    2 => f + 0.5,
                    _ => f * 1e-6,
                }));
            } else {
                *node = random_scalar(g, names);
            }
        }
        6 => {
            if let Value::Object(o) = node {
                // Rename a key: the value stays, under another name from the document.
                if let Some(key) = o.keys().nth(g.below(o.len().max(1))).cloned() {
                    if let Some(v) = o.remove(&key) {
                        o.insert(g.pick(names).clone(), v);
                    }
                }
            }
        }
        _ => *node = Value::Object(BTreeMap::new()),
    }
}

/// One to three textual changes to `text`.
fn mutate_bytes(g: &mut Gen, text: &[u8]) -> Vec<u8> {
    let mut b = text.to_vec();
    for _ in 0..=g.below(3) {
        let at = g.below(b.len() + 1);
        let len = 1 + g.below(16);
        let end = (at + len).min(b.len());
        match g.below(5) {
            0 => {
                if at < b.len() {
                    b[at] = *g.pick(b"{}[],:\"\\-+.eE0123456789ntfu \x00\xff");
                }
            }
            1 => {
                b.drain(at..end);
            }
            2 => {
                let span = b[at..end].to_vec();
                b.splice(at..at, span);
            }
            3 => {
                let t = g.pick(&TOKENS).as_bytes().to_vec();
                b.splice(at..at, t);
            }
            _ => b.truncate(at),
        }
    }
    b
}

/// Runs `target` on `cases` mutants of `seed` (times `SPRITE_RIG_MUTATIONS`, default 1, for
/// a longer hunt: `SPRITE_RIG_MUTATIONS=100 cargo test --release --test mutations`), half
/// structural, half textual; `seed` itself first.
fn run(name: &str, seed: &str, cases: usize, rng: u64, target: fn(&[u8])) {
    let scale: usize = std::env::var("SPRITE_RIG_MUTATIONS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let cases = cases.saturating_mul(scale);
    let value: Value = json::from_str(seed).expect("the seed parses");
    let mut names = Vec::new();
    strings(&value, &mut names);
    names.extend(["".to_string(), "x".repeat(300), "a\u{0}b".to_string()]);
    let mut g = Gen(rng);
    let only: Option<usize> = std::env::var("SPRITE_RIG_MUTATION_CASE")
        .ok()
        .and_then(|s| s.parse().ok());
    for case in 0..=cases {
        let input: Vec<u8> = if case == 0 {
            seed.as_bytes().to_vec()
        } else if case % 2 == 0 {
            let mut v = value.clone();
            for _ in 0..=g.below(2) {
                mutate_value(&mut g, &mut v, &names);
            }
            json::to_string(&v).into_bytes()
        } else {
            mutate_bytes(&mut g, seed.as_bytes())
        };
        if only.is_some_and(|c| c != case) {
            continue;
        }
        if catch_unwind(AssertUnwindSafe(|| target(&input))).is_err() {
            // The whole input, for a regression test; the message shows its start.
            let path = std::env::temp_dir().join(format!("sprite-rig-mutation-{name}-{case}.json"));
            let _ = std::fs::write(&path, &input);
            let shown = String::from_utf8_lossy(&input);
            let cut: String = shown.chars().take(300).collect();
            panic!(
                "{name}: case {case} panicked; input in {}:\n{cut}",
                path.display()
            );
        }
    }
}

#[test]
fn mutated_rig_documents_load_or_fail_cleanly() {
    let seed = fuzz::small_cat_rigged().to_json().unwrap();
    run("document", &seed, 6000, 0x00d0_c001, fuzz::document);
}

#[test]
fn mutated_skeletons_weight_or_fail_cleanly() {
    let seed = fuzz::small_cat_skeleton().to_json();
    run(
        "skeleton_weights",
        &seed,
        1000,
        0x05ce_1e70,
        fuzz::skeleton_weights,
    );
}

#[test]
fn mutated_poses_and_clips_sample_or_fail_cleanly() {
    // The target reads a pose, a NUL byte, then a clip: mutate each half on its own.
    let pose = r#"{"bones": {"body": {"translate": [4, -3], "scale": [1.5, 0.5]}, "tail": {"rotate": -45}}}"#;
    let clip = r#"{"name": "step", "duration": 2, "bones": {"tail": {"rotate": [{"time": 0, "value": -20}, {"time": 0.5, "value": 20, "interpolation": {"bezier": [0.25, 0.1, 0.25, 1]}}], "translate": [{"time": 0, "value": [0, 0], "interpolation": "stepped"}, {"time": 1, "value": [3, -2]}], "scale": [{"time": 0.5, "value": [1.2, 0.8]}]}}, "drawOrder": [{"time": 0, "order": ["sprite"]}]}"#;
    run("pose", pose, 1000, 0x905e, |data| {
        let mut input = data.to_vec();
        input.push(0);
        fuzz::pose_clip(&input);
    });
    run("clip", clip, 4000, 0xc119, |data| {
        let mut input = vec![0u8];
        input.extend_from_slice(data);
        fuzz::pose_clip(&input);
    });
}

/// CRC-32 of PNG chunks (ISO 3309, bit by bit: the test does not trust the crate's).
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// The chunks of a PNG after its signature: (type, data).
fn chunks(png: &[u8]) -> Vec<([u8; 4], Vec<u8>)> {
    let mut out = Vec::new();
    let mut i = 8;
    while i + 12 <= png.len() {
        let len = u32::from_be_bytes(png[i..i + 4].try_into().unwrap()) as usize;
        let kind: [u8; 4] = png[i + 4..i + 8].try_into().unwrap();
        let data = png[i + 8..(i + 8 + len).min(png.len())].to_vec();
        i += 12 + len;
        out.push((kind, data));
    }
    out
}

fn write_png(chunks: &[([u8; 4], Vec<u8>)]) -> Vec<u8> {
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    for (kind, data) in chunks {
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let start = png.len();
        png.extend_from_slice(kind);
        png.extend_from_slice(data);
        let crc = crc32(&png[start..]);
        png.extend_from_slice(&crc.to_be_bytes());
    }
    png
}

/// One to three chunk-level changes, CRCs recomputed.
fn mutate_png(g: &mut Gen, seed: &[([u8; 4], Vec<u8>)]) -> Vec<u8> {
    let mut c = seed.to_vec();
    for _ in 0..=g.below(3) {
        let i = g.below(c.len());
        match g.below(8) {
            0 | 1 => {
                // A header field: width, height, bit depth, colour type, interlace.
                if let Some((_, ihdr)) = c.iter_mut().find(|(k, d)| k == b"IHDR" && d.len() >= 13) {
                    match g.below(5) {
                        0 => ihdr[0..4].copy_from_slice(&[0, 0, 0, *g.pick(&[0, 1, 64, 255])]),
                        1 => ihdr[4..8].copy_from_slice(
                            &(*g.pick(&[0u32, 1, 63, 65, 1 << 20, u32::MAX])).to_be_bytes(),
                        ),
                        2 => ihdr[8] = *g.pick(&[1, 2, 4, 8, 16, 3, 0]),
                        3 => ihdr[9] = *g.pick(&[0, 2, 3, 4, 6, 1, 7]),
                        _ => ihdr[12] = *g.pick(&[0, 1, 2]),
                    }
                }
            }
            2 | 3 => {
                // Bytes of a chunk's data (mostly the compressed image).
                let data = &mut c[i].1;
                if !data.is_empty() {
                    for _ in 0..=g.below(4) {
                        let j = g.below(data.len());
                        data[j] = g.next() as u8;
                    }
                }
            }
            4 => {
                c.remove(i);
            }
            5 => {
                let chunk = c[i].clone();
                c.insert(g.below(c.len() + 1), chunk);
            }
            6 => {
                let data = c[i].1.clone();
                let cut = g.below(data.len() + 1);
                c[i].1.truncate(cut);
            }
            _ => {
                // A chunk the seed does not have, somewhere.
                let (kind, data): ([u8; 4], Vec<u8>) = match g.below(5) {
                    0 => (
                        *b"PLTE",
                        (0..3 * (1 + g.below(300)))
                            .map(|_| g.next() as u8)
                            .collect(),
                    ),
                    1 => (
                        *b"tRNS",
                        (0..g.below(300)).map(|_| g.next() as u8).collect(),
                    ),
                    2 => (*b"gAMA", 45455u32.to_be_bytes().to_vec()),
                    3 => (*b"acTL", [0, 0, 0, 2, 0, 0, 0, 0].to_vec()),
                    _ => (*b"IDAT", (0..g.below(64)).map(|_| g.next() as u8).collect()),
                };
                c.insert(g.below(c.len() + 1), (kind, data));
            }
        }
    }
    write_png(&c)
}

#[test]
fn mutated_pngs_decode_and_mesh_or_fail_cleanly() {
    let doc = fuzz::small_cat().document();
    let seed = doc.images[0].png_bytes().unwrap().unwrap();
    let parsed = chunks(&seed);
    assert_eq!(
        write_png(&parsed),
        seed,
        "the chunk writer reproduces the seed"
    );
    let scale: usize = std::env::var("SPRITE_RIG_MUTATIONS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let mut g = Gen(0x0009_0e57);
    for case in 0..=1500usize.saturating_mul(scale) {
        let input = if case == 0 {
            seed.clone()
        } else if case % 4 == 0 {
            mutate_bytes(&mut g, &seed)
        } else {
            mutate_png(&mut g, &parsed)
        };
        if catch_unwind(AssertUnwindSafe(|| fuzz::png_mesh(&input))).is_err() {
            let path = std::env::temp_dir().join(format!("sprite-rig-mutation-png-{case}.png"));
            let _ = std::fs::write(&path, &input);
            panic!("png: case {case} panicked; input in {}", path.display());
        }
    }
}

#[test]
fn random_images_options_and_bones_mesh_and_weight_or_fail_cleanly() {
    // The `rgba_mesh_weights` target reads its size, mesh options, bones, weight options and
    // pixels from the bytes: random bytes, some runs of a repeated byte (flat images).
    let scale: usize = std::env::var("SPRITE_RIG_MUTATIONS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let mut g = Gen(0x0a55_e55e);
    for case in 0..600usize.saturating_mul(scale) {
        let len = g.below(6000);
        let input: Vec<u8> = if case % 5 == 0 {
            let b = g.next() as u8;
            (0..len)
                .map(|i| if i < 64 { g.next() as u8 } else { b })
                .collect()
        } else {
            (0..len).map(|_| g.next() as u8).collect()
        };
        if catch_unwind(AssertUnwindSafe(|| fuzz::rgba_mesh_weights(&input))).is_err() {
            let path = std::env::temp_dir().join(format!("sprite-rig-mutation-rgba-{case}.bin"));
            let _ = std::fs::write(&path, &input);
            panic!(
                "rgba_mesh_weights: case {case} panicked; input in {}",
                path.display()
            );
        }
    }
}
