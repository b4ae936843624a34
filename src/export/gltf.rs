//! glTF 2.0 export: `.glb` (binary) and `.gltf` (JSON with the buffer as a `data:` URI).
//!
//! - Nodes `0..=bones`: the added root, then one node per bone parent-first, each with
//!   `translation`, `rotation` (a quaternion about +z) and `scale` of its rest pose relative
//!   to its parent. One skin has every bone node as a joint (`joints[i]` is node `i`) and
//!   their `inverseBindMatrices`.
//! - Then one node per visible layer, in draw order (back to front), with its own mesh of
//!   one primitive: `POSITION` (`(x, height - y, 0)`), `TEXCOORD_0` (the document's UVs),
//!   `JOINTS_0` / `WEIGHTS_0` (float weights, at most 4 influences: a vertex with more keeps
//!   its 4 largest, renormalized), triangle `indices`, and a material per image: the image
//!   as base colour texture, alpha blending, double-sided, unlit (`KHR_materials_unlit`).
//! - One animation per clip with `rotation`, `translation` and `scale` channels. A track whose
//!   keys are all stepped becomes a `STEP` sampler; otherwise `LINEAR`, with a stepped key
//!   held until 0.1 ms before the next one, linear rotations split into steps of at most 90
//!   degrees (glTF interpolates quaternions the short way), and Bezier segments baked to
//!   linear samples, bisected until the straight line between samples is within the
//!   [`ExportOptions`] tolerances of sprite-rig's curve (0.001 degree by default, well under
//!   0.1 degree). Draw-order keys have no glTF equivalent and are left out.

use super::{
    num, rotation_keys, scale_keys, translation_keys, Channel, ExportError, ExportKey,
    ExportOptions, Model,
};
use crate::animation::Interpolation;
use base64::Engine as _;
use serde_json::{json, Value};

const FLOAT: u32 = 5126;
const UNSIGNED_BYTE: u32 = 5121;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const LINEAR_FILTER: u32 = 9729;
const CLAMP_TO_EDGE: u32 = 33071;

/// Largest rotation between two linear samples, degrees (glTF slerps the short way).
const MAX_ROTATION_STEP: f64 = 90.0;
/// How long before the next key a stepped key's value is held in a linear sampler, seconds.
const STEP_HOLD: f64 = 1e-4;
/// Most halvings when baking one Bezier segment.
const MAX_BAKE_DEPTH: u32 = 14;

/// Exports `doc` as a `.gltf` JSON text with every buffer and image inside (`data:` URI).
///
/// # Errors
/// As [`to_glb`].
pub fn to_gltf(
    doc: &crate::document::RigDocument,
    options: &ExportOptions,
) -> Result<String, ExportError> {
    let (mut root, bin) = build(doc, options)?;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    );
    root["buffers"] = json!([{"byteLength": bin.len(), "uri": uri}]);
    serde_json::to_string(&root).map_err(|e| ExportError::TooLarge(e.to_string()))
}

/// Exports `doc` as a binary `.glb`.
///
/// # Errors
/// [`ExportError::Document`] for a document that does not validate,
/// [`ExportError::NoImage`] / [`ExportError::NotEmbedded`] for a layer without embedded
/// pixels, [`ExportError::TooLarge`] past glTF's 4 GiB.
pub fn to_glb(
    doc: &crate::document::RigDocument,
    options: &ExportOptions,
) -> Result<Vec<u8>, ExportError> {
    let (mut root, bin) = build(doc, options)?;
    root["buffers"] = json!([{"byteLength": bin.len()}]);
    let mut json_bytes =
        serde_json::to_vec(&root).map_err(|e| ExportError::TooLarge(e.to_string()))?;
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let too_large = || ExportError::TooLarge(format!("{total} bytes is over glTF's 4 GiB"));
    let total32 = u32::try_from(total).map_err(|_| too_large())?;
    let json_len = u32::try_from(json_bytes.len()).map_err(|_| too_large())?;
    let bin_len = u32::try_from(bin.len()).map_err(|_| too_large())?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&json_len.to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&bin_len.to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    Ok(out)
}

/// The binary buffer being filled, with its buffer views and accessors.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

/// An exact JSON number for an `f32` (accessor bounds must match the data exactly).
fn exact(x: f32) -> Value {
    serde_json::Number::from_f64(f64::from(x)).map_or(Value::Null, Into::into)
}

impl Bin {
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let mut view =
            json!({"buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.data.extend_from_slice(bytes);
        self.views.push(view);
        self.views.len() - 1
    }

    /// A float accessor of `components` per element (`kind` "SCALAR", "VEC2", ...).
    fn floats(
        &mut self,
        data: &[f32],
        components: usize,
        kind: &str,
        target: Option<u32>,
        bounds: bool,
    ) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let count = data.len() / components.max(1);
        let mut accessor =
            json!({"bufferView": view, "componentType": FLOAT, "count": count, "type": kind});
        if bounds {
            let mut min = vec![f32::INFINITY; components];
            let mut max = vec![f32::NEG_INFINITY; components];
            for chunk in data.chunks_exact(components.max(1)) {
                for ((lo, hi), &v) in min.iter_mut().zip(max.iter_mut()).zip(chunk) {
                    *lo = lo.min(v);
                    *hi = hi.max(v);
                }
            }
            accessor["min"] = Value::Array(min.into_iter().map(exact).collect());
            accessor["max"] = Value::Array(max.into_iter().map(exact).collect());
        }
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    fn integers(
        &mut self,
        bytes: &[u8],
        component_type: u32,
        count: usize,
        kind: &str,
        target: u32,
    ) -> usize {
        let view = self.view(bytes, Some(target));
        self.accessors.push(json!({"bufferView": view, "componentType": component_type, "count": count, "type": kind}));
        self.accessors.len() - 1
    }
}

fn quaternion_z(degrees: f64) -> [f64; 4] {
    let (s, c) = (degrees.to_radians() * 0.5).sin_cos();
    [0.0, 0.0, s, c]
}

/// The glTF JSON (without `buffers`) and the binary buffer.
fn build(
    doc: &crate::document::RigDocument,
    options: &ExportOptions,
) -> Result<(Value, Vec<u8>), ExportError> {
    let model = Model::new(doc)?;
    let mut bin = Bin::default();
    let joint_count = model.bones.len();
    // Bone nodes.
    let mut nodes: Vec<Value> = model
        .bones
        .iter()
        .map(|b| {
            let q = quaternion_z(b.rotation);
            json!({
                "name": b.name,
                "translation": [num(b.x), num(b.y), 0],
                "rotation": q.map(num),
                "scale": [1, 1, 1],
            })
        })
        .collect();
    for (i, b) in model.bones.iter().enumerate() {
        if let Some(children) = b
            .parent
            .and_then(|p| nodes.get_mut(p))
            .and_then(|n| n.as_object_mut())
        {
            let list = children.entry("children").or_insert_with(|| json!([]));
            if let Some(a) = list.as_array_mut() {
                a.push(json!(i));
            }
        }
    }
    // Inverse bind matrices, column-major 4x4.
    let ibm: Vec<f32> = model
        .bones
        .iter()
        .flat_map(|b| {
            let m = b.world.inverse();
            let (x, y, t) = (m.matrix2.x_axis, m.matrix2.y_axis, m.translation);
            [
                x.x, x.y, 0.0, 0.0, y.x, y.y, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, t.x, t.y, 0.0, 1.0,
            ]
            .map(|v| v as f32)
        })
        .collect();
    let ibm_accessor = bin.floats(&ibm, 16, "MAT4", None, false);
    // Images, textures, materials: one per image.
    let mut images = Vec::new();
    let mut textures = Vec::new();
    let mut materials = Vec::new();
    for (i, image) in model.images.iter().enumerate() {
        let view = bin.view(&image.png, None);
        images.push(json!({"name": image.name, "mimeType": "image/png", "bufferView": view}));
        textures.push(json!({"sampler": 0, "source": i}));
        materials.push(json!({
            "name": image.name,
            "pbrMetallicRoughness": {"baseColorTexture": {"index": i}, "metallicFactor": 0, "roughnessFactor": 1},
            "alphaMode": "BLEND",
            "doubleSided": true,
            "extensions": {"KHR_materials_unlit": {}},
        }));
    }
    // Meshes.
    let mut meshes = Vec::new();
    let mut scene_nodes = vec![json!(0)];
    for layer in model.layers.iter().filter(|l| l.visible) {
        let positions: Vec<f32> = layer
            .positions_px
            .iter()
            .flat_map(|p| {
                let e = model.to_export(*p);
                [e.x as f32, e.y as f32, 0.0]
            })
            .collect();
        let uvs: Vec<f32> = layer.uvs.iter().flatten().copied().collect();
        let mut joints: Vec<u16> = Vec::with_capacity(layer.influences.len() * 4);
        let mut weights: Vec<f32> = Vec::with_capacity(layer.influences.len() * 4);
        for influences in &layer.influences {
            let mut list = influences.clone();
            if list.len() > 4 {
                list.sort_by(|a, b| b.1.total_cmp(&a.1));
                list.truncate(4);
                let sum: f64 = list.iter().map(|(_, w)| f64::from(*w)).sum();
                for entry in &mut list {
                    entry.1 = (f64::from(entry.1) / sum) as f32;
                }
            }
            for k in 0..4 {
                let (j, w) = list.get(k).copied().unwrap_or((0, 0.0));
                joints.push(u16::try_from(j).unwrap_or(0));
                weights.push(w);
            }
        }
        let n = layer.positions_px.len();
        let position = bin.floats(&positions, 3, "VEC3", Some(ARRAY_BUFFER), true);
        let texcoord = bin.floats(&uvs, 2, "VEC2", Some(ARRAY_BUFFER), false);
        let joints_accessor = if joint_count <= 256 {
            let bytes: Vec<u8> = joints.iter().map(|&j| j as u8).collect();
            bin.integers(&bytes, UNSIGNED_BYTE, n, "VEC4", ARRAY_BUFFER)
        } else {
            let bytes: Vec<u8> = joints.iter().flat_map(|j| j.to_le_bytes()).collect();
            bin.integers(&bytes, UNSIGNED_SHORT, n, "VEC4", ARRAY_BUFFER)
        };
        let weights_accessor = bin.floats(&weights, 4, "VEC4", Some(ARRAY_BUFFER), false);
        let flat: Vec<u32> = layer.triangles.iter().flatten().copied().collect();
        let indices = if n < usize::from(u16::MAX) {
            let bytes: Vec<u8> = flat
                .iter()
                .flat_map(|&v| (v as u16).to_le_bytes())
                .collect();
            bin.integers(
                &bytes,
                UNSIGNED_SHORT,
                flat.len(),
                "SCALAR",
                ELEMENT_ARRAY_BUFFER,
            )
        } else {
            let bytes: Vec<u8> = flat.iter().flat_map(|v| v.to_le_bytes()).collect();
            bin.integers(
                &bytes,
                UNSIGNED_INT,
                flat.len(),
                "SCALAR",
                ELEMENT_ARRAY_BUFFER,
            )
        };
        meshes.push(json!({
            "name": layer.name,
            "primitives": [{
                "attributes": {"POSITION": position, "TEXCOORD_0": texcoord, "JOINTS_0": joints_accessor, "WEIGHTS_0": weights_accessor},
                "indices": indices,
                "material": layer.image,
                "mode": 4,
            }],
        }));
        scene_nodes.push(json!(nodes.len()));
        nodes.push(json!({"name": layer.name, "mesh": meshes.len() - 1, "skin": 0}));
    }
    // Animations.
    let mut animations = Vec::new();
    for clip in &doc.clips {
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        for (name, track) in &clip.bones {
            let Some(node) = model
                .doc
                .skeleton
                .index_of(name)
                .and_then(|i| model.export_index.get(i).copied())
            else {
                continue;
            };
            let Some(bone) = model.bones.get(node) else {
                continue;
            };
            let mut add = |path: &str, times: Vec<f32>, values: Vec<f32>, width: usize, mode| {
                let kind = if width == 4 { "VEC4" } else { "VEC3" };
                let input = bin.floats(&times, 1, "SCALAR", None, true);
                let output = bin.floats(&values, width, kind, None, false);
                samplers.push(json!({"input": input, "output": output, "interpolation": mode}));
                channels.push(
                    json!({"sampler": samplers.len() - 1, "target": {"node": node, "path": path}}),
                );
            };
            if !track.rotate.is_empty() {
                let keys = rotation_keys(track, clip.duration);
                let (times, values, mode) = bake(
                    &keys,
                    options.tolerance(Channel::Rotate),
                    Some(MAX_ROTATION_STEP),
                );
                let mut previous = [0.0, 0.0, 0.0, 1.0];
                let mut out = Vec::with_capacity(values.len() * 4);
                for [v] in values {
                    let mut q = quaternion_z(bone.rotation + v);
                    let dot: f64 = q.iter().zip(&previous).map(|(a, b)| a * b).sum();
                    if dot < 0.0 {
                        q = q.map(|c| -c);
                    }
                    previous = q;
                    out.extend(q.map(|c| c as f32));
                }
                add("rotation", times, out, 4, mode);
            }
            if !track.translate.is_empty() {
                let keys = translation_keys(&track.translate, clip.duration);
                let (times, values, mode) =
                    bake(&keys, options.tolerance(Channel::Translate), None);
                let out = values
                    .iter()
                    .flat_map(|[x, y]| [(bone.x + x) as f32, (bone.y + y) as f32, 0.0])
                    .collect();
                add("translation", times, out, 3, mode);
            }
            if !track.scale.is_empty() {
                let keys = scale_keys(&track.scale, clip.duration);
                let (times, values, mode) = bake(&keys, options.tolerance(Channel::Scale), None);
                let out = values
                    .iter()
                    .flat_map(|[x, y]| [*x as f32, *y as f32, 1.0])
                    .collect();
                add("scale", times, out, 3, mode);
            }
        }
        if !channels.is_empty() {
            animations.push(json!({"name": clip.name, "samplers": samplers, "channels": channels}));
        }
    }
    let joints: Vec<usize> = (0..joint_count).collect();
    let mut root = json!({
        "asset": {"version": "2.0", "generator": concat!("sprite-rig ", env!("CARGO_PKG_VERSION"))},
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{"name": options.name, "nodes": scene_nodes}],
        "nodes": nodes,
        "skins": [{"name": options.name, "joints": joints, "inverseBindMatrices": ibm_accessor, "skeleton": 0}],
        "meshes": meshes,
        "materials": materials,
        "textures": textures,
        "images": images,
        "samplers": [{"magFilter": LINEAR_FILTER, "minFilter": LINEAR_FILTER, "wrapS": CLAMP_TO_EDGE, "wrapT": CLAMP_TO_EDGE}],
        "accessors": [],
        "bufferViews": [],
    });
    if !animations.is_empty() {
        root["animations"] = Value::Array(animations);
    }
    if materials_empty(&root) {
        for key in ["materials", "textures", "images", "samplers", "meshes"] {
            if let Some(o) = root.as_object_mut() {
                o.remove(key);
            }
        }
        if let Some(o) = root.as_object_mut() {
            o.remove("extensionsUsed");
        }
    }
    let Bin {
        mut data,
        views,
        accessors,
    } = bin;
    while !data.len().is_multiple_of(4) {
        data.push(0);
    }
    root["accessors"] = Value::Array(accessors);
    root["bufferViews"] = Value::Array(views);
    Ok((root, data))
}

fn materials_empty(root: &Value) -> bool {
    root["meshes"].as_array().is_none_or(Vec::is_empty)
}

/// Rounds a time to `f32`.
fn time32(t: f64) -> f64 {
    f64::from(t as f32)
}

/// Samples for one track: times, values and the glTF interpolation.
fn bake<const N: usize>(
    keys: &[ExportKey<N>],
    tolerance: f64,
    max_step: Option<f64>,
) -> (Vec<f32>, Vec<[f64; N]>, &'static str) {
    let all_stepped = keys
        .iter()
        .take(keys.len().saturating_sub(1))
        .all(|k| k.interpolation == Interpolation::Stepped);
    if all_stepped {
        return (
            keys.iter().map(|k| k.time).collect(),
            keys.iter().map(|k| k.value).collect(),
            "STEP",
        );
    }
    let mut times: Vec<f64> = Vec::new();
    let mut values: Vec<[f64; N]> = Vec::new();
    for pair in keys.windows(2) {
        let [a, b] = pair else { continue };
        let (ta, tb) = (f64::from(a.time), f64::from(b.time));
        times.push(ta);
        values.push(a.value);
        match a.interpolation {
            Interpolation::Stepped => {
                let hold = time32(tb - STEP_HOLD.min((tb - ta) * 0.5));
                if hold > ta && hold < tb {
                    times.push(hold);
                    values.push(a.value);
                }
            }
            Interpolation::Linear => {
                if let Some(step) = max_step {
                    let delta = a
                        .value
                        .iter()
                        .zip(&b.value)
                        .map(|(x, y)| (y - x).abs())
                        .fold(0.0, f64::max);
                    let pieces = (delta / step).ceil().max(1.0) as u32;
                    for k in 1..pieces {
                        let t = time32(ta + (tb - ta) * f64::from(k) / f64::from(pieces));
                        if t > ta && t < tb {
                            times.push(t);
                            values.push(a.exact(b, t));
                        }
                    }
                }
            }
            Interpolation::Bezier(_) => {
                bake_bezier(
                    a,
                    b,
                    ta,
                    tb,
                    tolerance,
                    max_step,
                    0,
                    &mut times,
                    &mut values,
                );
            }
        }
    }
    if let Some(last) = keys.last() {
        times.push(f64::from(last.time));
        values.push(last.value);
    }
    (times.iter().map(|&t| t as f32).collect(), values, "LINEAR")
}

/// Pushes the interior samples of `a`..`b` between times `t0` and `t1` (exclusive) so the
/// straight lines between samples stay within `tolerance`.
#[allow(clippy::too_many_arguments)]
fn bake_bezier<const N: usize>(
    a: &ExportKey<N>,
    b: &ExportKey<N>,
    t0: f64,
    t1: f64,
    tolerance: f64,
    max_step: Option<f64>,
    depth: u32,
    times: &mut Vec<f64>,
    values: &mut Vec<[f64; N]>,
) {
    let v0 = a.exact(b, t0);
    let v1 = a.exact(b, t1);
    let checks = 8;
    let within = (1..checks).all(|k| {
        let u = f64::from(k) / f64::from(checks);
        let t = t0 + (t1 - t0) * u;
        let e = a.exact(b, t);
        e.iter()
            .zip(v0.iter().zip(&v1))
            .all(|(e, (x, y))| (x + (y - x) * u - e).abs() <= tolerance)
    }) && max_step
        .is_none_or(|step| v0.iter().zip(&v1).all(|(x, y)| (y - x).abs() <= step));
    let mid = time32(0.5 * (t0 + t1));
    if within || depth >= MAX_BAKE_DEPTH || mid <= t0 || mid >= t1 {
        return;
    }
    bake_bezier(a, b, t0, mid, tolerance, max_step, depth + 1, times, values);
    times.push(mid);
    values.push(a.exact(b, mid));
    bake_bezier(a, b, mid, t1, tolerance, max_step, depth + 1, times, values);
}
