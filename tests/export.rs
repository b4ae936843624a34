//! Exports: the Spine JSON read back with Spine's own formulas (bone world transforms,
//! weighted vertices, timelines with Spine's 10-piece Bezier evaluation) against
//! `Rig::skin`; the glTF's binary layout, accessor bounds, weights and bind matrices; the atlas
//! of a two-image rig, draw-order keys, hidden layers and errors. Runs natively and on wasm32.

use glam::{DAffine2, DVec2};
use serde_json::Value;
use sprite_rig::animation::{Clip, Wrap};
use sprite_rig::document::{ImageEntry, RigDocument};
use sprite_rig::export::{gltf, spine, ExportError, ExportOptions};
use sprite_rig::mesh::MeshOptions;
use sprite_rig::rig::Rig;
use sprite_rig::skin::Pose;
use sprite_rig::{both_targets, Skeleton, WeightOptions};

const T_REX: &[u8] = include_bytes!("fixtures/t-rex.png");
const T_REX_BONES: &str = include_str!("skeletons/t-rex.json");
const CAT: &[u8] = include_bytes!("fixtures/cat.png");
const FLAMINGO: &[u8] = include_bytes!("fixtures/flamingo.png");

const CLIP: &str = r#"{"name": "walk", "duration": 2, "bones": {
  "tail": {"rotate": [{"time": 0.2, "value": -20, "interpolation": {"bezier": [0.42, 0, 0.58, 1]}},
                      {"time": 0.9, "value": 170}, {"time": 1.3, "value": -170, "interpolation": "stepped"},
                      {"time": 1.7, "value": 10}]},
  "tail_tip": {"rotate": [{"time": 0, "value": 0, "interpolation": {"bezier": [0.1, 0.9, 0.2, 1]}}, {"time": 1.5, "value": 400}],
               "shortestRotation": false},
  "head": {"translate": [{"time": 0, "value": [0, 0], "interpolation": {"bezier": [0.3, -0.5, 0.7, 1.5]}},
                         {"time": 1, "value": [8, -6]}],
           "scale": [{"time": 0.5, "value": [1, 1]}, {"time": 1.5, "value": [1.3, 0.8], "interpolation": "stepped"}]},
  "body": {"rotate": [{"time": 0, "value": 0}, {"time": 1, "value": 12}]},
  "leg_l": {"translate": [{"time": 0.3, "value": [3, 2], "interpolation": "stepped"},
                          {"time": 1.2, "value": [-2, -3], "interpolation": "stepped"}]}
}}"#;

const TIMES: [f32; 9] = [0.0, 0.1, 0.35, 0.6, 0.95, 1.2, 1.31, 1.6, 1.95];

fn rigged() -> Rig {
    let mut rig = Rig::from_png(T_REX, &MeshOptions::default()).unwrap();
    rig.set_skeleton(Skeleton::from_json(T_REX_BONES).unwrap())
        .unwrap();
    rig.compute_weights(&WeightOptions::default()).unwrap();
    rig.set_clip(Clip::from_json(CLIP).unwrap()).unwrap();
    rig
}

fn num(v: &Value, field: &str, default: f64) -> f64 {
    v.get(field).and_then(Value::as_f64).unwrap_or(default)
}

/// Spine's 9 inner Bezier points by forward differences, stored as f32 as the runtimes do.
/// `time` is `[time1, cx1, cx2, time2]`, `value` is `[value1, cy1, cy2, value2]`.
fn bezier_points(time: [f64; 4], value: [f64; 4]) -> Vec<(f64, f64)> {
    let [t1, cx1, cx2, t2] = time;
    let [v1, cy1, cy2, v2] = value;
    let (tmpx, tmpy) = ((t1 - cx1 * 2.0 + cx2) * 0.03, (v1 - cy1 * 2.0 + cy2) * 0.03);
    let (dddx, dddy) = (
        ((cx1 - cx2) * 3.0 - t1 + t2) * 0.006,
        ((cy1 - cy2) * 3.0 - v1 + v2) * 0.006,
    );
    let (mut ddx, mut ddy) = (tmpx * 2.0 + dddx, tmpy * 2.0 + dddy);
    let (mut dx, mut dy) = (
        (cx1 - t1) * 0.3 + tmpx + dddx * 0.16666667,
        (cy1 - v1) * 0.3 + tmpy + dddy * 0.16666667,
    );
    let (mut x, mut y) = (t1 + dx, v1 + dy);
    let mut out = Vec::new();
    for _ in 0..9 {
        out.push((f64::from(x as f32), f64::from(y as f32)));
        dx += ddx;
        dy += ddy;
        ddx += dddx;
        ddy += dddy;
        x += dx;
        y += dy;
    }
    out
}

/// A Spine timeline's values at `t`, or `None` before its first key.
fn timeline(keys: &[Value], fields: &[&str], defaults: &[f64], t: f64) -> Option<Vec<f64>> {
    if t < num(&keys[0], "time", 0.0) {
        return None;
    }
    let mut i = 0;
    while i + 1 < keys.len() && num(&keys[i + 1], "time", 0.0) <= t {
        i += 1;
    }
    let key = &keys[i];
    let values: Vec<f64> = fields
        .iter()
        .zip(defaults)
        .map(|(f, d)| num(key, f, *d))
        .collect();
    let Some(next) = keys.get(i + 1) else {
        return Some(values);
    };
    if key.get("curve") == Some(&Value::from("stepped")) {
        return Some(values);
    }
    let (t1, t2) = (num(key, "time", 0.0), num(next, "time", 0.0));
    Some(
        fields
            .iter()
            .zip(defaults)
            .enumerate()
            .map(|(j, (f, d))| {
                let (v1, v2) = (values[j], num(next, f, *d));
                let Some(curve) = key.get("curve").and_then(Value::as_array) else {
                    return v1 + (t - t1) / (t2 - t1) * (v2 - v1);
                };
                let c: Vec<f64> = curve[4 * j..4 * j + 4]
                    .iter()
                    .map(|v| v.as_f64().unwrap())
                    .collect();
                let p = bezier_points([t1, c[0], c[2], t2], [v1, c[1], c[3], v2]);
                if p[0].0 > t {
                    return v1 + (t - t1) / (p[0].0 - t1) * (p[0].1 - v1);
                }
                for k in 1..9 {
                    if p[k].0 >= t {
                        let (x, y) = p[k - 1];
                        return y + (t - x) / (p[k].0 - x) * (p[k].1 - y);
                    }
                }
                let (x, y) = p[8];
                y + (t - x) / (t2 - x) * (v2 - y)
            })
            .collect(),
    )
}

/// Bone world transforms `[a, b, c, d, x, y]` at `t` of `animation` (Spine's
/// `Bone.updateWorldTransform` without shear, skeleton at the origin).
fn spine_world(skeleton: &Value, animation: Option<&Value>, t: f64) -> Vec<[f64; 6]> {
    let bones = skeleton["bones"].as_array().unwrap();
    let mut world: Vec<[f64; 6]> = Vec::new();
    for bone in bones {
        let name = bone["name"].as_str().unwrap();
        let (mut x, mut y, mut r) = (
            num(bone, "x", 0.0),
            num(bone, "y", 0.0),
            num(bone, "rotation", 0.0),
        );
        let (mut sx, mut sy) = (num(bone, "scaleX", 1.0), num(bone, "scaleY", 1.0));
        if let Some(tl) = animation
            .and_then(|a| a.get("bones"))
            .and_then(|b| b.get(name))
        {
            if let Some(v) = tl
                .get("rotate")
                .and_then(|k| timeline(k.as_array().unwrap(), &["value"], &[0.0], t))
            {
                r += v[0];
            }
            if let Some(v) = tl
                .get("translate")
                .and_then(|k| timeline(k.as_array().unwrap(), &["x", "y"], &[0.0, 0.0], t))
            {
                x += v[0];
                y += v[1];
            }
            if let Some(v) = tl
                .get("scale")
                .and_then(|k| timeline(k.as_array().unwrap(), &["x", "y"], &[1.0, 1.0], t))
            {
                sx *= v[0];
                sy *= v[1];
            }
        }
        let (la, lb) = (
            r.to_radians().cos() * sx,
            (r + 90.0).to_radians().cos() * sy,
        );
        let (lc, ld) = (
            r.to_radians().sin() * sx,
            (r + 90.0).to_radians().sin() * sy,
        );
        let w = match bone.get("parent").and_then(Value::as_str) {
            None => [la, lb, lc, ld, x, y],
            Some(p) => {
                let pi = bones.iter().position(|b| b["name"] == p).unwrap();
                assert!(pi < world.len(), "parent {p} comes before {name}");
                let [pa, pb, pc, pd, px, py] = world[pi];
                [
                    pa * la + pb * lc,
                    pa * lb + pb * ld,
                    pc * la + pd * lc,
                    pc * lb + pd * ld,
                    pa * x + pb * y + px,
                    pc * x + pd * y + py,
                ]
            }
        };
        world.push(w);
    }
    world
}

/// The mesh's vertices in image pixels, in the export's vertex order.
fn spine_vertices(mesh: &Value, world: &[[f64; 6]], height: f64) -> Vec<DVec2> {
    let v: Vec<f64> = mesh["vertices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let count = v[i] as usize;
        i += 1;
        let (mut x, mut y, mut sum) = (0.0, 0.0, 0.0);
        for _ in 0..count {
            let [a, b, c, d, wx, wy] = world[v[i] as usize];
            let (bx, by, w) = (v[i + 1], v[i + 2], v[i + 3]);
            x += (bx * a + by * b + wx) * w;
            y += (bx * c + by * d + wy) * w;
            sum += w;
            i += 4;
        }
        assert!((sum - 1.0).abs() < 1e-5, "weights sum to {sum}");
        out.push(DVec2::new(x, height - y));
    }
    out
}

/// Outer-loop vertices first, then the rest: the exports' vertex order.
fn export_order(rig: &Rig, layer: usize) -> (Vec<usize>, usize) {
    let mesh = &rig.document().layers[layer].mesh;
    let mut order: Vec<usize> = Vec::new();
    for l in mesh.loops.iter().filter(|l| !l.hole) {
        for &v in &l.vertices {
            if !order.contains(&(v as usize)) {
                order.push(v as usize);
            }
        }
    }
    let hull = order.len();
    for v in 0..mesh.vertex_count() {
        if !order.contains(&v) {
            order.push(v);
        }
    }
    (order, hull)
}

/// Largest distance between the Spine read-back and `Rig::skin`, at rest and along the clip.
fn spine_deviation(rig: &Rig, options: &ExportOptions) -> f64 {
    let exported = spine::to_spine(rig.document(), options).unwrap();
    let skeleton: Value = serde_json::from_str(&exported.json).unwrap();
    let height = f64::from(rig.document().height);
    let mut worst = 0.0f64;
    let cases = std::iter::once(None).chain(TIMES.iter().map(|&t| Some(t)));
    for time in cases {
        let pose = time.map_or_else(Pose::default, |t| {
            rig.sample_clip("walk", t, Wrap::Loop).unwrap()
        });
        let animation = time.map(|_| &skeleton["animations"]["walk"]);
        let world = spine_world(&skeleton, animation, f64::from(time.unwrap_or(0.0)));
        for (li, layer) in rig.document().layers.iter().enumerate() {
            let mesh = &skeleton["skins"][0]["attachments"][&layer.name][&layer.name];
            let got = spine_vertices(mesh, &world, height);
            let expected = rig.skin_layer(&pose, li).unwrap();
            let (order, _) = export_order(rig, li);
            for (i, &source) in order.iter().enumerate() {
                let e = DVec2::new(
                    f64::from(expected[2 * source]),
                    f64::from(expected[2 * source + 1]),
                );
                worst = worst.max(got[i].distance(e));
            }
        }
    }
    worst
}

/// The JSON chunk and binary chunk of a `.glb`, checking the container.
fn glb_parts(glb: &[u8]) -> (Value, Vec<u8>) {
    let u32_at = |i: usize| u32::from_le_bytes(glb[i..i + 4].try_into().unwrap()) as usize;
    assert_eq!(&glb[..4], b"glTF");
    assert_eq!(u32_at(4), 2);
    assert_eq!(u32_at(8), glb.len());
    let json_len = u32_at(12);
    assert_eq!(&glb[16..20], b"JSON");
    assert_eq!(json_len % 4, 0);
    let json: Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin_len = u32_at(bin_at);
    assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
    assert_eq!(bin_at + 8 + bin_len, glb.len());
    (json, glb[bin_at + 8..].to_vec())
}

/// An accessor's elements as f64 (float, unsigned byte, short or int components).
fn accessor(json: &Value, bin: &[u8], index: usize) -> (Vec<f64>, usize) {
    let a = &json["accessors"][index];
    let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let components = match a["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT4" => 16,
        other => panic!("type {other}"),
    };
    let count = a["count"].as_u64().unwrap() as usize * components;
    let bytes = &bin[start..start + view["byteLength"].as_u64().unwrap() as usize];
    let values = match a["componentType"].as_u64().unwrap() {
        5126 => bytes
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes(c.try_into().unwrap())))
            .collect::<Vec<_>>(),
        5121 => bytes.iter().map(|&b| f64::from(b)).collect(),
        5123 => bytes
            .chunks_exact(2)
            .map(|c| f64::from(u16::from_le_bytes(c.try_into().unwrap())))
            .collect(),
        5125 => bytes
            .chunks_exact(4)
            .map(|c| f64::from(u32::from_le_bytes(c.try_into().unwrap())))
            .collect(),
        other => panic!("component type {other}"),
    };
    assert_eq!(values.len(), count, "view holds exactly the accessor");
    (values, components)
}

fn node_local(node: &Value) -> DAffine2 {
    let t = &node["translation"];
    let q = &node["rotation"];
    assert_eq!(q[0].as_f64(), Some(0.0));
    assert_eq!(q[1].as_f64(), Some(0.0));
    let angle = 2.0 * q[2].as_f64().unwrap().atan2(q[3].as_f64().unwrap());
    DAffine2::from_angle_translation(
        angle,
        DVec2::new(t[0].as_f64().unwrap(), t[1].as_f64().unwrap()),
    )
}

/// A one-bone rig (bone `arm`) of a small opaque square with `clip` set.
fn square_rig(clip: &str) -> Rig {
    let pixels = sprite_rig::RgbaImage::from_rgba(8, 8, vec![255; 8 * 8 * 4]).unwrap();
    let png = sprite_rig::render::encode_png(&pixels).unwrap();
    let mut rig = Rig::from_png(&png, &MeshOptions::default()).unwrap();
    let bones = r#"{"bones": [{"name": "arm", "head": [0, 4], "tail": [8, 4]}]}"#;
    rig.set_skeleton(Skeleton::from_json(bones).unwrap())
        .unwrap();
    rig.compute_weights(&WeightOptions::default()).unwrap();
    rig.set_clip(Clip::from_json(clip).unwrap()).unwrap();
    rig
}

/// Clip `spin`: bone `arm` rotates linearly the long way through `keys` (time, degrees).
fn spin_clip(duration: f32, keys: &[(f32, f64)]) -> String {
    let keys: Vec<String> = keys
        .iter()
        .map(|(t, v)| format!(r#"{{"time": {t}, "value": {v:e}}}"#))
        .collect();
    format!(
        r#"{{"name": "spin", "duration": {duration}, "bones": {{"arm": {{"rotate": [{}], "shortestRotation": false}}}}}}"#,
        keys.join(", ")
    )
}

/// The input times and rotation angles (degrees) of bone `name`'s rotation channel.
fn gltf_rotation(glb: &[u8], name: &str) -> (Vec<f64>, Vec<f64>) {
    let (json, bin) = glb_parts(glb);
    let node = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .position(|n| n["name"] == name)
        .unwrap() as u64;
    let animation = &json["animations"][0];
    let channel = animation["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["target"]["node"].as_u64() == Some(node) && c["target"]["path"] == "rotation")
        .unwrap();
    let sampler = &animation["samplers"][channel["sampler"].as_u64().unwrap() as usize];
    let (times, _) = accessor(&json, &bin, sampler["input"].as_u64().unwrap() as usize);
    let (quats, _) = accessor(&json, &bin, sampler["output"].as_u64().unwrap() as usize);
    (
        times,
        quats
            .chunks_exact(4)
            .map(|q| 2.0 * q[2].atan2(q[3]).to_degrees())
            .collect(),
    )
}

/// Every animation sampler's input times, per sampler.
fn gltf_sampler_inputs(glb: &[u8]) -> Vec<Vec<f64>> {
    let (json, bin) = glb_parts(glb);
    let mut inputs = Vec::new();
    for animation in json["animations"].as_array().into_iter().flatten() {
        for sampler in animation["samplers"].as_array().unwrap() {
            let (times, _) = accessor(&json, &bin, sampler["input"].as_u64().unwrap() as usize);
            inputs.push(times);
        }
    }
    inputs
}

/// Every Spine timeline's key times (`drawOrder` too), named by clip, bone and timeline.
fn spine_timeline_times(json: &str) -> Vec<(String, Vec<f64>)> {
    let s: Value = serde_json::from_str(json).unwrap();
    let mut out = Vec::new();
    for (clip, animation) in s["animations"].as_object().unwrap() {
        for (bone, timelines) in animation["bones"].as_object().into_iter().flatten() {
            for (kind, keys) in timelines.as_object().unwrap() {
                let times = keys
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|k| num(k, "time", 0.0))
                    .collect();
                out.push((format!("{clip}.{bone}.{kind}"), times));
            }
        }
        if let Some(keys) = animation["drawOrder"].as_array() {
            out.push((
                format!("{clip}.drawOrder"),
                keys.iter().map(|k| num(k, "time", 0.0)).collect(),
            ));
        }
    }
    out
}

/// A PNG of `width` x `height` opaque pixels.
fn opaque_png(width: u32, height: u32) -> Vec<u8> {
    let pixels = vec![255; (width * height * 4) as usize];
    sprite_rig::render::encode_png(
        &sprite_rig::RgbaImage::from_rgba(width, height, pixels).unwrap(),
    )
    .unwrap()
}

/// An atlas as Spine 4.x reads it.
#[derive(Debug, Default)]
struct SpineAtlas {
    /// Name and size of every page.
    pages: Vec<(String, [u32; 2])>,
    /// Name, page and bounds of every region.
    regions: Vec<(String, usize, [u32; 4])>,
}

/// What JavaScript's `String.prototype.trim` removes: white space, line terminators and
/// the byte order mark.
fn js_space(c: char) -> bool {
    c.is_whitespace() || c == '\u{feff}'
}

/// spine-ts `TextureAtlasReader.readEntry`: a `key: v1, v2, ...` line (up to 4 values), or
/// `None` for a line without `:` (or none at all).
fn atlas_entry(line: Option<&str>) -> Option<(String, Vec<String>)> {
    let line = line?.trim_matches(js_space);
    let colon = line.find(':')?;
    let mut values = Vec::new();
    let mut rest = &line[colon + 1..];
    while let Some(comma) = rest.find(',') {
        values.push(rest[..comma].trim_matches(js_space).to_owned());
        rest = &rest[comma + 1..];
        if values.len() == 4 {
            return Some((line[..colon].trim_matches(js_space).to_owned(), values));
        }
    }
    values.push(rest.trim_matches(js_space).to_owned());
    Some((line[..colon].trim_matches(js_space).to_owned(), values))
}

/// spine-ts `TextureAtlas`'s reading of an atlas: header fields up to the first blank line;
/// then after a blank line (or the header) the next line names a page, trimmed, and the
/// entries after it are its fields; every other non-entry line names a region (untrimmed) of
/// the current page, with the entries after it as its fields.
fn read_spine_atlas(text: &str) -> SpineAtlas {
    let text = text.replace("\r\n", "\n").replace('\r', "\n");
    let mut lines = text.split('\n');
    let mut atlas = SpineAtlas::default();
    let int = |v: &[String], i: usize| v.get(i).and_then(|s| s.parse().ok()).unwrap_or(0);
    let mut line = lines.next();
    while line.is_some_and(|l| l.trim_matches(js_space).is_empty()) {
        line = lines.next();
    }
    while line
        .is_some_and(|l| !l.trim_matches(js_space).is_empty() && atlas_entry(Some(l)).is_some())
    {
        line = lines.next();
    }
    let mut page: Option<usize> = None;
    while let Some(l) = line {
        if l.trim_matches(js_space).is_empty() {
            page = None;
            line = lines.next();
            continue;
        }
        let mut fields = Vec::new();
        loop {
            line = lines.next();
            match atlas_entry(line) {
                Some(entry) => fields.push(entry),
                None => break,
            }
        }
        let field = |key: &str| {
            fields
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.clone())
                .unwrap_or_default()
        };
        match page {
            None => {
                let size = field("size");
                atlas.pages.push((
                    l.trim_matches(js_space).to_owned(),
                    [int(&size, 0), int(&size, 1)],
                ));
                page = Some(atlas.pages.len() - 1);
            }
            Some(p) => {
                let b = field("bounds");
                atlas.regions.push((
                    l.to_owned(),
                    p,
                    [int(&b, 0), int(&b, 1), int(&b, 2), int(&b, 3)],
                ));
            }
        }
    }
    atlas
}

both_targets! {
    fn a_rotation_too_far_for_90_degree_glb_steps_is_refused_not_a_panic_or_megabytes() {
        // 1e12 degrees asked for 1.1e10 pieces (a failed allocation); 1e8 wrote a 22 MB GLB.
        for turn in [1e12, 1e8, 1_474_561.0] {
            let rig = square_rig(&spin_clip(1.0, &[(0.0, 0.0), (1.0, turn)]));
            let expected = ExportError::RotationTooLarge { clip: "spin".into(), path: "bones.arm.rotate[0]".into() };
            assert_eq!(gltf::to_glb(rig.document(), &ExportOptions::default()), Err(expected.clone()), "{turn}");
            assert_eq!(gltf::to_gltf(rig.document(), &ExportOptions::default()), Err(expected.clone()), "{turn}");
            assert_eq!(expected.to_string(), "clip \"spin\": bones.arm.rotate[0]: the rotation to the next key turns more than 1474560 degrees, more than an export cuts into 16384 steps of at most 90 degrees");
            // Spine interpolates the numbers themselves: nothing to cut.
            let s: Value = serde_json::from_str(&spine::to_spine(rig.document(), &ExportOptions::default()).unwrap().json).unwrap();
            assert_eq!(s["animations"]["spin"]["bones"]["arm"]["rotate"].as_array().unwrap().len(), 2);
        }
        assert_eq!(sprite_rig::export::MAX_SEGMENT_PIECES * 90, 1_474_560);
        // At the limit: exactly 16384 steps of 90 degrees.
        let rig = square_rig(&spin_clip(1.0, &[(0.0, 0.0), (1.0, 1_474_560.0)]));
        let (times, angles) = gltf_rotation(&gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap(), "arm");
        assert_eq!(times.len(), sprite_rig::export::MAX_SEGMENT_PIECES + 1);
        for w in angles.windows(2) {
            let step = ((w[1] - w[0] + 540.0).rem_euclid(360.0) - 180.0).abs();
            assert!((step - 90.0).abs() < 1e-3, "{step}");
        }
    }

    fn a_steep_bezier_turn_is_cut_into_steps_of_at_most_90_degrees_where_it_is_steepest() {
        // A vertical tangent at the start: the curve turns about 1350 degrees in its first
        // 1/16384 of the time, where the bisection stopped at its depth limit, so glTF took
        // the short way there (the wrong direction, or a turn of a full circle lost).
        let clip = r#"{"name": "spin", "duration": 1, "bones": {"arm": {"rotate": [
            {"time": 0, "value": 0, "interpolation": {"bezier": [0, 1, 1, 1]}},
            {"time": 1, "value": 100000}], "shortestRotation": false}}}"#;
        let rig = square_rig(clip);
        let (times, angles) = gltf_rotation(&gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap(), "arm");
        let parsed = Clip::from_json(clip).unwrap();
        let exact = |t: f64| f64::from(parsed.sample(t as f32, Wrap::Clamp).bones["arm"].rotate);
        assert!(times.windows(2).all(|w| w[0] < w[1]), "times increase strictly");
        for w in times.windows(2) {
            let step = (exact(w[1]) - exact(w[0])).abs();
            assert!(step <= 90.0 + 1e-2, "{step} degrees from {} s to {} s", w[0], w[1]);
        }
        // Each sample is the curve's orientation there (negated: y up).
        for (&t, &angle) in times.iter().zip(&angles) {
            let off = (angle + exact(t) + 540.0).rem_euclid(360.0) - 180.0;
            assert!(off.abs() < 0.05, "{off} degrees off at {t} s");
        }
        // The tolerance's pieces (at most 16384) and, past them, at most one more a 90 degrees.
        assert!(times.len() <= sprite_rig::export::MAX_SEGMENT_PIECES + 1 + 100_000 / 90, "{} samples", times.len());
    }

    fn an_export_of_more_than_max_export_keys_is_refused() {
        // 130 segments of 16378 glTF samples each: 2.1 million, over the 2 million.
        let keys: Vec<(f32, f64)> = (0..=130).map(|i| (i as f32 * 0.01, f64::from(i) * 1_474_000.0)).collect();
        let rig = square_rig(&spin_clip(2.0, &keys));
        let err = gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap_err();
        assert_eq!(err, ExportError::TooManyKeys { clip: "spin".into() });
        assert_eq!(err.to_string(), "export too large: more than 2000000 animation keys (reached in clip \"spin\")");
        assert_eq!(sprite_rig::export::MAX_EXPORT_KEYS, 2_000_000);
        // Spine needs a key per key (and the hold at the duration).
        let s: Value = serde_json::from_str(&spine::to_spine(rig.document(), &ExportOptions::default()).unwrap().json).unwrap();
        assert_eq!(s["animations"]["spin"]["bones"]["arm"]["rotate"].as_array().unwrap().len(), 132);
    }

    fn gltf_sampler_inputs_increase_strictly_where_split_times_round_together() {
        // 350 degrees the long way in 3 ulps of time: 4 pieces, but only 2 f32 times between
        // the keys, and two split times rounded to the same 1.00000024.
        let end = f32::from_bits(1f32.to_bits() + 3);
        let rig = square_rig(&spin_clip(2.0, &[(1.0, 0.0), (end, 350.0)]));
        let glb = gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap();
        let (times, angles) = gltf_rotation(&glb, "arm");
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
        // The keys are still samples, with their poses (the values are negated: y up).
        let at = |t: f32| angles[times.iter().position(|&x| x == f64::from(t)).unwrap()];
        let turned = (at(end) - at(1.0) + 720.0).rem_euclid(360.0);
        assert!((turned - 10.0).abs() < 1e-3, "-350 degrees is +10 as an orientation, got {turned}");
        assert_eq!((times[0], *times.last().unwrap()), (0.0, 2.0));
        // The same in every sampler of the big clip.
        let glb = gltf::to_glb(rigged().document(), &ExportOptions::default()).unwrap();
        for times in gltf_sampler_inputs(&glb) {
            assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
        }
    }

    fn spine_key_times_increase_strictly_where_bezier_pieces_get_shorter_than_an_f32_step() {
        // Past 128 s an f32 step (1.5e-5 s) is over the 1e-5 s a piece must have to be split:
        // halving a one-step piece gave a piece of no time, two keys at the same time.
        let clip = r#"{"name": "late", "duration": 201, "bones": {"arm": {
          "rotate": [{"time": 200, "value": 0, "interpolation": {"bezier": [0.9, 0, 0.1, 1]}},
                     {"time": 200.001, "value": 100000}],
          "translate": [{"time": 200, "value": [0, 0], "interpolation": {"bezier": [1, 0, 0, 1]}},
                        {"time": 200.001, "value": [50000, 0]}]}}}"#;
        let rig = square_rig(clip);
        let exported = spine::to_spine(rig.document(), &ExportOptions::default()).unwrap();
        let timelines = spine_timeline_times(&exported.json);
        assert_eq!(timelines.len(), 2);
        for (name, times) in timelines {
            assert!(times.len() > 4, "{name}: the curves are split");
            assert!(times.windows(2).all(|w| w[0] < w[1]), "{name}: {times:?}");
        }
        // glTF's bake of the same curves.
        for times in gltf_sampler_inputs(&gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap()) {
            assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
        }
    }

    fn every_spine_attachment_finds_its_region_and_page_whatever_the_names() {
        // Spine takes a line with ':' for a `key: value` field: "hero:v2.png" was read as a
        // header field (and the first region as the page), "arm: left" as a field of the page.
        let mut rig = square_rig(&spin_clip(1.0, &[(0.0, 0.0), (1.0, 90.0)]));
        let names = ["arm: left", "arm_ left", " tail ", "leg\nright", "   ", "\u{feff}hand\u{a0}"];
        for (i, name) in names.iter().enumerate() {
            rig.add_layer_png(name, &opaque_png(4 + i as u32, 3)).unwrap();
        }
        let exported = spine::to_spine(rig.document(), &ExportOptions::default().with_name("hero:v2")).unwrap();
        let atlas = read_spine_atlas(&exported.atlas);
        let page = sprite_rig::RgbaImage::from_png(&exported.png).unwrap();
        assert_eq!(exported.page, "hero_v2.png");
        assert_eq!(atlas.pages, [(exported.page.clone(), [page.width(), page.height()])]);
        assert_eq!(atlas.regions.len(), names.len() + 1, "{:?}", atlas.regions);
        let s: Value = serde_json::from_str(&exported.json).unwrap();
        for layer in &rig.document().layers {
            let mesh = &s["skins"][0]["attachments"][&layer.name][&layer.name];
            let region = mesh["path"].as_str().unwrap_or(&layer.name);
            let found: Vec<_> = atlas.regions.iter().filter(|r| r.0 == region).collect();
            let [(_, 0, [x, y, w, h])] = found.as_slice() else {
                panic!("layer {:?}: region {region:?} in {:?}", layer.name, atlas.regions);
            };
            assert_eq!([*w, *h], [num(mesh, "width", 0.0) as u32, num(mesh, "height", 0.0) as u32], "{region:?}");
            assert!(x + w <= page.width() && y + h <= page.height());
        }
        let regions: Vec<&str> = atlas.regions.iter().map(|r| r.0.as_str()).collect();
        assert_eq!(regions, ["sprite", "arm_ left", "arm_ left_2", "tail", "leg_right", "image", "hand"]);
        assert_eq!(s["skins"][0]["attachments"]["sprite"]["sprite"].get("path"), None);
        // Plain names are written as they were.
        let plain = spine::to_spine(rig.document(), &ExportOptions::default().with_name("hero")).unwrap();
        assert_eq!((plain.page.as_str(), plain.atlas.lines().next()), ("hero.png", Some("hero.png")));
    }

    fn the_spine_page_is_a_plain_file_name_on_every_system() {
        // `page` is the file name to write beside the atlas: no path out of that folder, no
        // character or name Windows refuses, never a bare extension.
        let rig = square_rig(&spin_clip(1.0, &[(0.0, 0.0), (1.0, 90.0)]));
        let cases = [
            ("../up", "_up.png"),
            (".hidden", "hidden.png"),
            ("a/b\\c", "a_b_c.png"),
            ("a?b*c<d>e|f\"g", "a_b_c_d_e_f_g.png"),
            ("   ", "skeleton.png"),
            ("x. ", "x.png"),
            ("...", "skeleton.png"),
            ("CON", "_CON.png"),
            ("nul.txt", "_nul.txt.png"),
            ("Com1", "_Com1.png"),
            ("lpt9.a.b", "_lpt9.a.b.png"),
            ("console", "console.png"),
            ("com10", "com10.png"),
            ("hero v2", "hero v2.png"),
        ];
        for (name, page) in cases {
            let exported = spine::to_spine(rig.document(), &ExportOptions::default().with_name(name)).unwrap();
            assert_eq!(exported.page, page, "{name:?}");
            let atlas = read_spine_atlas(&exported.atlas);
            assert_eq!(atlas.pages.len(), 1);
            assert_eq!(atlas.pages[0].0, page, "{name:?}: the atlas names the page it is written as");
        }
    }

    fn spine_read_back_matches_skinning_at_rest_and_along_the_clip() {
        let rig = rigged();
        let worst = spine_deviation(&rig, &ExportOptions::default());
        assert!(worst < 0.01, "{worst} px");
        // The Bezier conversion is what keeps it there: one Spine curve per segment is off.
        let loose = ExportOptions::default().with_rotation_tolerance_deg(30.0).with_translation_tolerance_px(30.0).with_scale_tolerance(1.0);
        let loose_worst = spine_deviation(&rig, &loose);
        assert!(loose_worst > 0.05, "without splitting Bezier segments: {loose_worst} px");
    }

    fn spine_structure_bones_parent_first_hull_indices_and_timelines() {
        let rig = rigged();
        let exported = spine::to_spine(rig.document(), &ExportOptions::default().with_name("t-rex")).unwrap();
        let s: Value = serde_json::from_str(&exported.json).unwrap();
        let bones = s["bones"].as_array().unwrap();
        assert_eq!(bones.len(), rig.skeleton().len() + 1);
        assert_eq!(bones[0]["name"], "root");
        assert!(bones[0].get("parent").is_none());
        for (i, b) in bones.iter().enumerate().skip(1) {
            let p = b["parent"].as_str().unwrap();
            assert!(bones[..i].iter().any(|q| q["name"] == p), "{} after its parent", b["name"]);
            for field in ["x", "y", "rotation", "length", "scaleX", "scaleY"] {
                assert!(b[field].is_number(), "{field}");
            }
        }
        // The body bone (a root in sprite-rig) sits at its head with y up; it points up-left
        // on screen, which is 135 degrees counter-clockwise from +x with y up.
        let body = bones.iter().find(|b| b["name"] == "body").unwrap();
        assert_eq!(body["parent"], "root");
        assert_eq!((num(body, "x", -1.0), num(body, "y", -1.0), num(body, "rotation", -1.0)), (150.0, 256.0 - 165.0, 135.0));
        // The tail's rotation is relative to the body, counter-clockwise, and its position is
        // in the body's frame (y up).
        let tail = bones.iter().find(|b| b["name"] == "tail").unwrap();
        let (a_tail, a_body) = ((-60f64).atan2(38.0), (-55f64).atan2(-55.0));
        assert!((num(tail, "rotation", 0.0) - -(a_tail - a_body).to_degrees()).abs() < 1e-3);
        let offset = DVec2::from_angle(-a_body).rotate(DVec2::new(40.0, -5.0));
        assert!((num(tail, "x", 0.0) - offset.x).abs() < 1e-3 && (num(tail, "y", 0.0) + offset.y).abs() < 1e-3);
        let mesh = &s["skins"][0]["attachments"]["sprite"]["sprite"];
        let n = mesh["uvs"].as_array().unwrap().len() / 2;
        assert_eq!(n, rig.document().layers[0].mesh.vertex_count());
        let (_, hull) = export_order(&rig, 0);
        assert_eq!(mesh["hull"].as_u64().unwrap() as usize, hull);
        assert!(mesh["triangles"].as_array().unwrap().iter().all(|v| (v.as_u64().unwrap() as usize) < n));
        let edges = mesh["edges"].as_array().unwrap();
        assert!(edges.len() >= 2 * hull);
        assert!(edges.iter().all(|e| e.as_u64().unwrap() % 2 == 0 && (e.as_u64().unwrap() as usize) / 2 < n));
        // Timelines: the stepped key stays stepped; the Bezier segments became several curves.
        let tail_rotate = s["animations"]["walk"]["bones"]["tail"]["rotate"].as_array().unwrap();
        assert_eq!(tail_rotate[0]["time"], 0.0, "a hold key at 0 is added");
        assert!(tail_rotate.iter().any(|k| k["curve"] == "stepped"));
        let curves = tail_rotate.iter().filter(|k| k["curve"].is_array()).count();
        assert!(curves > 1, "{curves} Bezier pieces");
        assert!(tail_rotate.iter().all(|k| k["curve"].as_array().is_none_or(|c| c.len() == 4)));
        let last = tail_rotate.last().unwrap();
        assert_eq!(last["time"], 2.0, "held to the clip's duration");
        // 170 -> -170 goes the short way: the exported numbers differ by 20 (after the sign flip).
        let at = |t: f64| tail_rotate.iter().find(|k| (num(k, "time", -1.0) - t).abs() < 1e-6).map(|k| num(k, "value", 0.0)).unwrap();
        assert!(((at(1.3) - at(0.9)) - -20.0).abs() < 1e-3, "{} {}", at(0.9), at(1.3));
        let translate = s["animations"]["walk"]["bones"]["head"]["translate"].as_array().unwrap();
        assert!(translate.iter().filter_map(|k| k["curve"].as_array()).all(|c| c.len() == 8));
        // The atlas names the page and a region of the whole image.
        assert_eq!(exported.atlas.lines().next(), Some("t-rex.png"));
        assert!(exported.atlas.contains("size: 256,256"));
        assert!(exported.atlas.contains("sprite\nbounds: 0,0,256,256"));
        assert_eq!(exported.png, T_REX, "one image: the page is the image itself");
    }

    fn gltf_layout_bounds_weights_and_bind_matrices() {
        let rig = rigged();
        let glb = gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap();
        let (json, bin) = glb_parts(&glb);
        assert_eq!(json["buffers"][0]["byteLength"].as_u64().unwrap() as usize, bin.len());
        let joints: Vec<usize> = json["skins"][0]["joints"].as_array().unwrap().iter().map(|j| j.as_u64().unwrap() as usize).collect();
        assert_eq!(joints.len(), rig.skeleton().len() + 1);
        let prim = &json["meshes"][0]["primitives"][0];
        let attr = |name: &str| prim["attributes"][name].as_u64().unwrap() as usize;
        let (positions, _) = accessor(&json, &bin, attr("POSITION"));
        let n = positions.len() / 3;
        assert_eq!(n, rig.document().layers[0].mesh.vertex_count());
        // Bounds are exact and z is 0.
        let pa = &json["accessors"][attr("POSITION")];
        for c in 0..3 {
            let values: Vec<f64> = positions.iter().skip(c).step_by(3).copied().collect();
            assert_eq!(pa["min"][c].as_f64().unwrap(), values.iter().copied().fold(f64::INFINITY, f64::min));
            assert_eq!(pa["max"][c].as_f64().unwrap(), values.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        }
        assert!(positions.iter().skip(2).step_by(3).all(|&z| z == 0.0));
        let (indices, _) = accessor(&json, &bin, prim["indices"].as_u64().unwrap() as usize);
        assert!(indices.iter().all(|&i| (i as usize) < n));
        let (weights, _) = accessor(&json, &bin, attr("WEIGHTS_0"));
        let (joint_ids, _) = accessor(&json, &bin, attr("JOINTS_0"));
        for (w, j) in weights.chunks_exact(4).zip(joint_ids.chunks_exact(4)) {
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-5);
            assert!(j.iter().all(|&j| (j as usize) < joints.len()));
        }
        // Each inverse bind matrix undoes its joint's rest world transform.
        let (ibm, _) = accessor(&json, &bin, json["skins"][0]["inverseBindMatrices"].as_u64().unwrap() as usize);
        let nodes = json["nodes"].as_array().unwrap();
        let mut world = vec![DAffine2::IDENTITY; joints.len()];
        let parent_of = |i: usize| nodes.iter().position(|n| n["children"].as_array().is_some_and(|c| c.iter().any(|c| c.as_u64() == Some(i as u64))));
        for i in 0..joints.len() {
            let local = node_local(&nodes[i]);
            world[i] = match parent_of(i) {
                Some(p) => {
                    assert!(p < i, "parents first");
                    world[p] * local
                }
                None => local,
            };
            let m = &ibm[16 * i..16 * i + 16];
            let inverse = DAffine2::from_cols_array(&[m[0], m[1], m[4], m[5], m[12], m[13]]);
            let product = world[i] * inverse;
            assert!(product.abs_diff_eq(DAffine2::IDENTITY, 1e-4), "joint {i}: {product:?}");
        }
        // Bone heads are where the image says, y up.
        let body = rig.skeleton().index_of("body").unwrap();
        let node = nodes.iter().position(|n| n["name"] == "body").unwrap();
        let head = rig.skeleton().bones()[body].head;
        assert!(world[node].translation.abs_diff_eq(DVec2::new(f64::from(head.x), 256.0 - f64::from(head.y)), 1e-4));
        // The clip's Bezier rotation is baked to linear samples; the stepped-only scale is STEP.
        let animation = &json["animations"][0];
        assert_eq!(animation["name"], "walk");
        let samplers = animation["samplers"].as_array().unwrap();
        let channel = |bone: &str, path: &str| {
            let node = nodes.iter().position(|n| n["name"] == bone).unwrap() as u64;
            let c = animation["channels"].as_array().unwrap().iter().find(|c| c["target"]["node"].as_u64() == Some(node) && c["target"]["path"] == path).unwrap();
            &samplers[c["sampler"].as_u64().unwrap() as usize]
        };
        let tip = channel("tail_tip", "rotation");
        assert_eq!(tip["interpolation"], "LINEAR");
        let (times, _) = accessor(&json, &bin, tip["input"].as_u64().unwrap() as usize);
        assert!(times.len() > 10, "{} samples", times.len());
        assert!(times.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(*times.last().unwrap(), 2.0);
        let (quats, _) = accessor(&json, &bin, tip["output"].as_u64().unwrap() as usize);
        let angles: Vec<f64> = quats.chunks_exact(4).map(|q| 2.0 * q[2].atan2(q[3]).to_degrees()).collect();
        for w in angles.windows(2) {
            let step = ((w[1] - w[0] + 540.0).rem_euclid(360.0) - 180.0).abs();
            assert!(step <= 90.0 + 1e-3, "a 400 degree turn is cut into short steps, got {step}");
        }
        assert_eq!(channel("head", "scale")["interpolation"], "LINEAR");
        let leg = channel("leg_l", "translation");
        assert_eq!(leg["interpolation"], "STEP", "only stepped keys");
        let (times, _) = accessor(&json, &bin, leg["input"].as_u64().unwrap() as usize);
        assert_eq!(times, [0.0, f64::from(0.3f32), f64::from(1.2f32), 2.0]);
        // The .gltf holds the same content with the buffer as a data: URI.
        let text = gltf::to_gltf(rig.document(), &ExportOptions::default()).unwrap();
        let g: Value = serde_json::from_str(&text).unwrap();
        assert!(g["buffers"][0]["uri"].as_str().unwrap().starts_with("data:application/octet-stream;base64,"));
        assert_eq!(g["nodes"], json["nodes"]);
    }

    fn two_images_pack_one_page_and_draw_order_keys_become_offsets() {
        let mut rig = rigged();
        assert_eq!(rig.add_layer_png("cat", CAT).unwrap(), 1);
        rig.compute_weights(&WeightOptions::default()).unwrap();
        rig.set_layer_display(0, 0, true).unwrap();
        rig.set_clip(Clip::from_json(r#"{"name": "swap", "duration": 1, "drawOrder": [{"time": 0.5, "order": ["cat", "sprite"]}]}"#).unwrap()).unwrap();
        let exported = spine::to_spine(rig.document(), &ExportOptions::default()).unwrap();
        let s: Value = serde_json::from_str(&exported.json).unwrap();
        assert_eq!(s["slots"][0]["name"], "sprite");
        assert_eq!(s["slots"][1]["name"], "cat");
        // Spine's reading of offsets (SkeletonJson): the key puts cat behind the sprite.
        let key = &s["animations"]["swap"]["drawOrder"][0];
        assert_eq!(key["time"], 0.5);
        let mut order = [usize::MAX; 2];
        for (slot, o) in key["offsets"].as_array().unwrap().iter().enumerate() {
            order[(slot as i64 + o["offset"].as_i64().unwrap()) as usize] = slot;
        }
        assert_eq!(order, [1, 0]);
        // One page: the two images stacked, each a region.
        let page = sprite_rig::RgbaImage::from_png(&exported.png).unwrap();
        assert_eq!((page.width(), page.height()), (256, 256 + 2 + 256));
        assert!(exported.atlas.contains("sprite\nbounds: 0,0,256,256\n"));
        assert!(exported.atlas.contains("cat\nbounds: 0,258,256,256\n"));
        let cat = sprite_rig::RgbaImage::from_png(CAT).unwrap();
        assert_eq!(&page.as_rgba()[258 * 256 * 4..], cat.as_rgba());
        assert_eq!(s["skins"][0]["attachments"]["cat"]["cat"].get("path"), None, "region named as the attachment");
        // Both layers read back correctly.
        assert!(spine_deviation(&rig, &ExportOptions::default()) < 0.01);
        // glTF: two materials and two meshes, in draw order.
        let (json, _) = glb_parts(&gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap());
        assert_eq!(json["materials"].as_array().unwrap().len(), 2);
        let names: Vec<&str> = json["meshes"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
        assert_eq!(names, ["sprite", "cat"]);
        // A hidden layer: a Spine slot without attachment, no glTF mesh.
        rig.set_layer_display(1, 1, false).unwrap();
        let s: Value = serde_json::from_str(&spine::to_spine(rig.document(), &ExportOptions::default()).unwrap().json).unwrap();
        assert!(s["slots"][1].get("attachment").is_none());
        let (json, _) = glb_parts(&gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap());
        assert_eq!(json["meshes"].as_array().unwrap().len(), 1);
        // Only the image a written layer uses: the hidden cat's is not in the file.
        for part in ["images", "textures", "materials"] {
            assert_eq!(json[part].as_array().unwrap().len(), 1, "{part}");
        }
        assert_eq!(json["images"][0]["name"], "sprite");
        assert_eq!(json["meshes"][0]["primitives"][0]["material"], 0);
        // Hiding the front layer instead: the cat's image is the one kept, renumbered 0.
        rig.set_layer_display(1, 1, true).unwrap();
        rig.set_layer_display(0, 0, false).unwrap();
        let (json, _) = glb_parts(&gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap());
        assert_eq!(json["images"].as_array().unwrap().len(), 1);
        assert_eq!(json["images"][0]["name"], "cat");
        assert_eq!(json["meshes"][0]["name"], "cat");
        assert_eq!(json["meshes"][0]["primitives"][0]["material"], 0);
        assert_eq!(json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"], 0);
        assert_eq!(json["textures"][0]["source"], 0);
    }

    fn a_spine_clip_that_keys_nothing_still_lasts_its_duration() {
        // Spine takes an animation's length from its last key: a clip without keys was 0 s
        // long, so a looping one completed every frame and queued animations started at once.
        for clip in [r#"{"name": "c", "duration": 1.5, "bones": {"arm": {}}}"#, r#"{"name": "c", "duration": 1.5}"#] {
            let rig = square_rig(clip);
            let s: Value = serde_json::from_str(&spine::to_spine(rig.document(), &ExportOptions::default()).unwrap().json).unwrap();
            let keys = s["animations"]["c"]["drawOrder"].as_array().unwrap();
            assert_eq!(keys.len(), 1, "{keys:?}");
            assert_eq!(keys[0]["time"], 1.5);
            // No offsets: the setup order.
            assert!(keys[0].get("offsets").is_none_or(|o| o.as_array().is_some_and(Vec::is_empty)), "{keys:?}");
        }
    }

    fn values_past_the_f32_range_are_refused_not_written_as_null_or_infinity() {
        // A Bezier whose control value overshoots past f32 (sprite-rig samples it, saturated)
        // made Spine JSON with `null` numbers (read as 0, or refused) and glTF samples of
        // Infinity, which glTF forbids.
        let rotate = r#"{"name": "c", "duration": 1, "bones": {"arm": {"rotate": [{"time": 0, "value": 0, "interpolation": {"bezier": [0.5, 5e36, 0.5, 1]}}, {"time": 1, "value": 90}]}}}"#;
        let translate = r#"{"name": "c", "duration": 1, "bones": {"arm": {"translate": [{"time": 0, "value": [0, 0], "interpolation": {"bezier": [0.5, 1e38, 0.5, 1]}}, {"time": 1, "value": [10, 0]}]}}}"#;
        for clip in [rotate, translate] {
            let rig = square_rig(clip);
            match spine::to_spine(rig.document(), &ExportOptions::default()) {
                Err(e) => assert!(matches!(e, ExportError::TooLarge(_)), "{e}"),
                Ok(out) => assert!(!out.json.contains("null"), "Spine JSON with null numbers"),
            }
            match gltf::to_glb(rig.document(), &ExportOptions::default()) {
                // (A turn of 1e38 degrees is also more samples than an export writes.)
                Err(e) => assert!(matches!(e, ExportError::TooLarge(_) | ExportError::TooManyKeys { .. } | ExportError::RotationTooLarge { .. }), "{e}"),
                Ok(glb) => {
                    let (json, bin) = glb_parts(&glb);
                    for i in 0..json["accessors"].as_array().unwrap().len() {
                        if json["accessors"][i]["componentType"] == 5126 {
                            let (values, _) = accessor(&json, &bin, i);
                            assert!(values.iter().all(|v| v.is_finite()), "accessor {i} holds a non-finite float");
                        }
                    }
                }
            }
        }
        // The same clips within range export.
        let fine = rotate.replace("5e36", "3");
        assert!(spine::to_spine(square_rig(&fine).document(), &ExportOptions::default()).is_ok());
        assert!(gltf::to_glb(square_rig(&fine).document(), &ExportOptions::default()).is_ok());
    }

    fn exported_weights_sum_to_one_as_closely_as_f32_can() {
        // A document may hold sums within 0.001 of 1, and the loader scales back only those
        // off by more than 1e-6: 0.9999992 was written as it was, and the Khronos validator
        // refuses it (ACCESSOR_WEIGHTS_NON_NORMALIZED).
        let rig = rigged();
        let mut doc: Value = serde_json::from_str(&rig.to_json().unwrap()).unwrap();
        let k = doc["layers"][0]["weights"]["influences"].as_u64().unwrap() as usize;
        let values = doc["layers"][0]["weights"]["values"].as_array_mut().unwrap();
        for chunk in values.chunks_mut(k) {
            let w = chunk[0].as_f64().unwrap() as f32;
            chunk[0] = serde_json::json!(w * (1.0 - 8e-7));
        }
        let rig = Rig::from_json(&doc.to_string()).unwrap();
        let (json, bin) = glb_parts(&gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap());
        let prim = &json["meshes"][0]["primitives"][0];
        let (weights, _) = accessor(&json, &bin, prim["attributes"]["WEIGHTS_0"].as_u64().unwrap() as usize);
        let worst = weights.chunks(4).map(|w| (w.iter().sum::<f64>() - 1.0).abs()).fold(0.0, f64::max);
        assert!(worst < 1.2e-7, "a vertex's weights sum to 1 +- {worst}");
        let s: Value = serde_json::from_str(&spine::to_spine(rig.document(), &ExportOptions::default()).unwrap().json).unwrap();
        let mesh = &s["skins"][0]["attachments"]["sprite"]["sprite"];
        let vertices: Vec<f64> = mesh["vertices"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        // Spine's weighted layout: per vertex a count, then (bone, x, y, weight) per bone.
        let (mut at, mut worst) = (0, 0.0f64);
        while at < vertices.len() {
            let n = vertices[at] as usize;
            let sum: f64 = (0..n).map(|j| vertices[at + 1 + 4 * j + 3]).sum();
            worst = worst.max((sum - 1.0).abs());
            at += 1 + 4 * n;
        }
        assert!(worst < 1.2e-7, "a Spine vertex's weights sum to 1 +- {worst}");
    }

    fn gltf_keeps_the_four_largest_of_more_influences_renormalized() {
        let mut rig = Rig::from_png(T_REX, &MeshOptions::default()).unwrap();
        rig.set_skeleton(Skeleton::from_json(T_REX_BONES).unwrap()).unwrap();
        rig.compute_weights(&WeightOptions::default().with_max_influences(6).with_smoothness(40.0)).unwrap();
        let layer = &rig.document().layers[0];
        let w = layer.weights.as_ref().unwrap();
        assert_eq!(w.influences, 6);
        let (json, bin) = glb_parts(&gltf::to_glb(rig.document(), &ExportOptions::default()).unwrap());
        let prim = &json["meshes"][0]["primitives"][0];
        let (weights, _) = accessor(&json, &bin, prim["attributes"]["WEIGHTS_0"].as_u64().unwrap() as usize);
        let (order, _) = export_order(&rig, 0);
        let mut truncated = 0;
        for (i, &v) in order.iter().enumerate() {
            let mut source: Vec<f64> = w.values[6 * v..6 * v + 6].iter().map(|&x| f64::from(x)).filter(|&x| x > 0.0).collect();
            source.sort_by(|a, b| b.total_cmp(a));
            let got = &weights[4 * i..4 * i + 4];
            assert!((got.iter().sum::<f64>() - 1.0).abs() < 1e-5);
            if source.len() > 4 {
                truncated += 1;
                let kept: f64 = source[..4].iter().sum();
                for (g, s) in got.iter().zip(&source) {
                    assert!((g - s / kept).abs() < 1e-5, "{g} vs {}", s / kept);
                }
            }
        }
        assert!(truncated > 0, "some vertex had more than 4 influences");
    }

    fn without_loops_the_hull_is_found_from_the_triangles() {
        // The flamingo has a hole; its layer has no weights (bound to the root).
        let rig = Rig::from_png(FLAMINGO, &MeshOptions::default()).unwrap();
        let (order, hull) = export_order(&rig, 0);
        let holes = rig.document().layers[0].mesh.loops.iter().filter(|l| l.hole).count();
        assert_eq!(holes, 1);
        let mut doc = rig.document().clone();
        doc.layers[0].mesh.loops.clear();
        let s: Value = serde_json::from_str(&spine::to_spine(&doc, &ExportOptions::default()).unwrap().json).unwrap();
        let mesh = &s["skins"][0]["attachments"]["sprite"]["sprite"];
        assert_eq!(mesh["hull"].as_u64().unwrap() as usize, hull, "{holes} holes stay out of the hull");
        // The same outer vertices come first (the loop may start elsewhere).
        let uv = |i: usize| (mesh["uvs"][2 * i].as_f64().unwrap() as f32, mesh["uvs"][2 * i + 1].as_f64().unwrap() as f32);
        let uvs = &rig.document().layers[0].mesh.uvs;
        let mut expected: Vec<(u32, u32)> = order[..hull].iter().map(|&v| (uvs[2 * v].to_bits(), uvs[2 * v + 1].to_bits())).collect();
        let mut got: Vec<(u32, u32)> = (0..hull).map(|i| { let (u, v) = uv(i); (u.to_bits(), v.to_bits()) }).collect();
        expected.sort_unstable();
        got.sort_unstable();
        assert_eq!(got, expected);
        // Hole edges are still edges; unweighted vertices are bound to the root with weight 1.
        let edges = mesh["edges"].as_array().unwrap().len() / 2;
        let loops: usize = rig.document().layers[0].mesh.loops.iter().map(|l| l.vertices.len()).sum();
        assert_eq!(edges, loops);
        let v = mesh["vertices"].as_array().unwrap();
        assert_eq!((v[0].as_u64(), v[1].as_u64(), v[4].as_f64()), (Some(1), Some(0), Some(1.0)));
        // The root is the identity at the origin: bind positions are the y-up positions.
        let first = order[0];
        let p = &rig.document().layers[0].mesh.vertices;
        let height = f64::from(rig.document().height);
        assert_eq!(v[2].as_f64().unwrap() as f32, p[2 * first]);
        assert_eq!(v[3].as_f64().unwrap() as f32, (height - f64::from(p[2 * first + 1])) as f32);
    }

    fn layers_without_embedded_pixels_are_refused() {
        let rig = rigged();
        let mut doc: RigDocument = rig.document().clone();
        doc.images[0].png = None;
        doc.images[0].uri = Some("t-rex.png".into());
        let err = spine::to_spine(&doc, &ExportOptions::default()).unwrap_err();
        assert_eq!(err, ExportError::NotEmbedded { image: "sprite".into() });
        assert_eq!(err.to_string(), "image \"sprite\" is not embedded in the rig (only a uri), so it cannot be exported");
        doc.layers[0].image = None;
        assert!(matches!(gltf::to_glb(&doc, &ExportOptions::default()), Err(ExportError::NoImage { .. })));
        doc.width = 0;
        assert!(matches!(gltf::to_gltf(&doc, &ExportOptions::default()), Err(ExportError::Document(_))));
    }
}

/// A 4x4 document with bone `a`, `layers` and `clips` (JSON), its image embedded.
fn small_doc(layers: &str, clips: &str) -> RigDocument {
    let json = format!(
        r#"{{"format": "sprite-rig", "version": 1, "width": 4, "height": 4,
  "skeleton": {{"bones": [{{"name": "a", "head": [0, 2], "tail": [4, 2]}}]}},
  "layers": {layers}, "clips": {clips},
  "images": [{{"name": "sprite", "width": 4, "height": 4, "uri": "sprite.png"}}]}}"#
    );
    let mut doc = RigDocument::from_json(&json).unwrap();
    doc.images[0] = ImageEntry::embed("sprite", &opaque_png(4, 4)).unwrap();
    doc
}

const TRIANGLE: &str = r#"{"name": "body", "image": "sprite", "mesh": {"vertices": [0, 0, 0, 4, 4, 0],
     "uvs": [0, 0, 0, 1, 1, 0], "triangles": [0, 1, 2]},
     "weights": {"influences": 1, "bones": [0, 0, 0], "values": [1, 1, 1]}}"#;

both_targets! {
    fn rotation_keys_near_the_f32_limit_export_finite_values() {
        // The short-way unwrap took `b - a` in f32, infinite here, and wrote NaN: Spine's
        // value null, glTF's quaternion NaN.
        let clip = r#"[{"name": "c", "duration": 1, "bones": {"a": {"rotate": [{"time": 0, "value": -3e38}, {"time": 1, "value": 3e38}]}}}]"#;
        let doc = small_doc(&format!("[{TRIANGLE}]"), clip);
        let s: Value = serde_json::from_str(&spine::to_spine(&doc, &ExportOptions::default()).unwrap().json).unwrap();
        let keys = s["animations"]["c"]["bones"]["a"]["rotate"].as_array().unwrap();
        assert!(keys.iter().all(|k| k["value"].as_f64().is_some_and(f64::is_finite)), "{keys:?}");
        let glb = gltf::to_glb(&doc, &ExportOptions::default()).unwrap();
        let (_, angles) = gltf_rotation(&glb, "a");
        assert!(angles.iter().all(|a| a.is_finite()), "{angles:?}");
    }

    fn a_layer_without_triangles_is_left_out_of_gltf() {
        // Its accessors had count 0 and min/max null, and its buffer views byteLength 0,
        // none of which glTF allows.
        let empty = r#"{"name": "empty", "image": "sprite", "mesh": {"vertices": [], "uvs": [], "triangles": []}}"#;
        let doc = small_doc(&format!("[{TRIANGLE}, {empty}]"), "[]");
        let (json, _) = glb_parts(&gltf::to_glb(&doc, &ExportOptions::default()).unwrap());
        for a in json["accessors"].as_array().unwrap() {
            assert!(a["count"].as_u64().unwrap() >= 1, "{a}");
            for m in ["min", "max"] {
                if let Some(v) = a.get(m) {
                    assert!(v.as_array().unwrap().iter().all(Value::is_number), "{a}");
                }
            }
        }
        assert!(json["bufferViews"].as_array().unwrap().iter().all(|v| v["byteLength"].as_u64().unwrap() >= 1));
        assert_eq!(json["meshes"].as_array().unwrap().len(), 1, "the layer with triangles only");
        assert!(json["nodes"].as_array().unwrap().iter().all(|n| n["name"] != "empty"));
    }

    fn a_spine_clip_of_draw_order_keys_only_lasts_its_duration() {
        // Spine takes the last key of any timeline as the length: the clip looped at 0.5 s.
        let second = TRIANGLE.replace("\"body\"", "\"front\"");
        let clip = r#"[{"name": "swap", "duration": 2, "drawOrder": [
            {"time": 0, "order": ["body", "front"]}, {"time": 0.5, "order": ["front", "body"]}]}]"#;
        let doc = small_doc(&format!("[{TRIANGLE}, {second}]"), clip);
        let s: Value = serde_json::from_str(&spine::to_spine(&doc, &ExportOptions::default()).unwrap().json).unwrap();
        let keys = s["animations"]["swap"]["drawOrder"].as_array().unwrap();
        let times: Vec<f64> = keys.iter().map(|k| k["time"].as_f64().unwrap()).collect();
        assert_eq!(times, [0.0, 0.5, 2.0]);
        assert_eq!(keys[2]["offsets"], keys[1]["offsets"], "the last order held");
    }
}
