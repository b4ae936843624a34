//! glTF 2.0 export: `.glb` (binary) and `.gltf` (JSON with the buffer as a `data:` URI).
//!
//! - Nodes `0..=bones`: the added root, then one node per bone parent-first, each with
//!   `translation`, `rotation` (a quaternion about +z) and `scale` of its rest pose relative
//!   to its parent. One skin has every bone node as a joint (`joints[i]` is node `i`) and
//!   their `inverseBindMatrices`.
//! - Then one node per visible layer with triangles, in draw order (back to front), with its own mesh of
//!   one primitive: `POSITION` (`(x, height - y, 0)`), `TEXCOORD_0` (the document's UVs),
//!   `JOINTS_0` / `WEIGHTS_0` (float weights, at most 4 influences: a vertex with more keeps
//!   its 4 largest, renormalized), triangle `indices`, and a material per image: the image
//!   as base colour texture, alpha blending, double-sided, unlit (`KHR_materials_unlit`).
//! - One animation per clip with `rotation`, `translation` and `scale` channels. A track whose
//!   keys are all stepped becomes a `STEP` sampler; otherwise `LINEAR`, with a stepped key
//!   held until 0.1 ms before the next one, linear rotations split into steps of at most 90
//!   degrees (glTF interpolates quaternions the short way; at most
//!   [`super::MAX_SEGMENT_PIECES`] steps between two keys), and Bezier segments baked to
//!   linear samples, bisected until the straight line between samples is within the
//!   [`ExportOptions`] tolerances of sprite-rig's curve (0.001 degree by default, well under
//!   0.1 degree) and rotation steps are at most 90 degrees. Draw-order keys have no glTF equivalent and are left out.

use super::{
    rotation_keys, scale_keys, translation_keys, Channel, ExportError, ExportKey, ExportLayer,
    ExportOptions, KeyBudget, Model, OutOfKeys, MAX_SEGMENT_PIECES,
};
use crate::animation::Interpolation;
use crate::json::{ToJson, Writer};
use base64::Engine as _;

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
/// Most halvings when baking one Bezier segment to the tolerance (up to
/// [`MAX_SEGMENT_PIECES`] pieces); a step over the largest rotation step is halved further.
const MAX_BAKE_DEPTH: u32 = MAX_SEGMENT_PIECES.trailing_zeros();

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
    root.buffers = vec![Buffer {
        byte_length: bin.len(),
        uri: Some(uri),
    }];
    crate::json::to_string_finite(&root).ok_or_else(super::past_f32)
}

/// Exports `doc` as a binary `.glb`.
///
/// # Errors
/// [`ExportError::Document`] for a document that does not validate,
/// [`ExportError::NoImage`] / [`ExportError::NotEmbedded`] for a layer without embedded
/// pixels, [`ExportError::TooLarge`] past glTF's 4 GiB, [`ExportError::RotationTooLarge`]
/// for a rotation that turns too far between two keys, [`ExportError::TooManyKeys`] past
/// [`super::MAX_EXPORT_KEYS`] samples.
pub fn to_glb(
    doc: &crate::document::RigDocument,
    options: &ExportOptions,
) -> Result<Vec<u8>, ExportError> {
    let (mut root, bin) = build(doc, options)?;
    root.buffers = vec![Buffer {
        byte_length: bin.len(),
        uri: None,
    }];
    let mut json_bytes = crate::json::to_string_finite(&root)
        .ok_or_else(super::past_f32)?
        .into_bytes();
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

// The glTF JSON, as far as the export uses it (field names as the specification spells
// them, fields in the order written).

struct Root {
    extensions_used: Vec<&'static str>,
    scenes: Vec<Scene>,
    nodes: Vec<Node>,
    skins: Vec<Skin>,
    meshes: Vec<Mesh>,
    materials: Vec<Material>,
    textures: Vec<Texture>,
    images: Vec<Image>,
    samplers: Vec<Sampler>,
    animations: Vec<Animation>,
    accessors: Vec<Accessor>,
    buffer_views: Vec<BufferView>,
    buffers: Vec<Buffer>,
}

impl ToJson for Root {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.key("asset").object(|a| {
                a.field("version", "2.0").field(
                    "generator",
                    concat!("sprite-rig ", env!("CARGO_PKG_VERSION")),
                );
            });
            o.field_unless(
                self.extensions_used.is_empty(),
                "extensionsUsed",
                &self.extensions_used,
            )
            .field("scene", &0usize)
            .field("scenes", &self.scenes)
            .field("nodes", &self.nodes)
            .field("skins", &self.skins)
            .field_unless(self.meshes.is_empty(), "meshes", &self.meshes)
            .field_unless(self.materials.is_empty(), "materials", &self.materials)
            .field_unless(self.textures.is_empty(), "textures", &self.textures)
            .field_unless(self.images.is_empty(), "images", &self.images)
            .field_unless(self.samplers.is_empty(), "samplers", &self.samplers)
            .field_unless(self.animations.is_empty(), "animations", &self.animations)
            .field("accessors", &self.accessors)
            .field("bufferViews", &self.buffer_views)
            .field("buffers", &self.buffers);
        });
    }
}

struct Scene {
    name: String,
    nodes: Vec<usize>,
}

impl ToJson for Scene {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name).field("nodes", &self.nodes);
        });
    }
}

#[derive(Default)]
struct Node {
    name: String,
    translation: Option<[f32; 3]>,
    rotation: Option<[f32; 4]>,
    scale: Option<[f32; 3]>,
    children: Vec<usize>,
    mesh: Option<usize>,
    skin: Option<usize>,
}

impl ToJson for Node {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field_opt("translation", &self.translation)
                .field_opt("rotation", &self.rotation)
                .field_opt("scale", &self.scale)
                .field_unless(self.children.is_empty(), "children", &self.children)
                .field_opt("mesh", &self.mesh)
                .field_opt("skin", &self.skin);
        });
    }
}

struct Skin {
    name: String,
    joints: Vec<usize>,
    inverse_bind_matrices: usize,
}

impl ToJson for Skin {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field("joints", &self.joints)
                .field("inverseBindMatrices", &self.inverse_bind_matrices)
                .field("skeleton", &0usize);
        });
    }
}

/// A mesh of one triangle primitive: its accessors and material.
struct Mesh {
    name: String,
    position: usize,
    texcoord: usize,
    joints: usize,
    weights: usize,
    indices: usize,
    material: usize,
}

impl ToJson for Mesh {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name);
            o.key("primitives").array_of([self], |w, m| {
                w.object(|p| {
                    p.key("attributes").object(|a| {
                        a.field("POSITION", &m.position)
                            .field("TEXCOORD_0", &m.texcoord)
                            .field("JOINTS_0", &m.joints)
                            .field("WEIGHTS_0", &m.weights);
                    });
                    p.field("indices", &m.indices)
                        .field("material", &m.material)
                        .field("mode", &4u32);
                });
            });
        });
    }
}

/// A material: texture `index` (the image of the same index), blended, double-sided, unlit.
struct Material {
    name: String,
    texture: usize,
}

impl ToJson for Material {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name);
            o.key("pbrMetallicRoughness").object(|p| {
                p.key("baseColorTexture").object(|t| {
                    t.field("index", &self.texture);
                });
                p.field("metallicFactor", &0.0f32)
                    .field("roughnessFactor", &1.0f32);
            });
            o.field("alphaMode", "BLEND").field("doubleSided", &true);
            o.key("extensions").object(|e| {
                e.key("KHR_materials_unlit").object(|_| {});
            });
        });
    }
}

struct Texture {
    source: usize,
}

impl ToJson for Texture {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("sampler", &0usize).field("source", &self.source);
        });
    }
}

struct Image {
    name: String,
    buffer_view: usize,
}

impl ToJson for Image {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field("mimeType", "image/png")
                .field("bufferView", &self.buffer_view);
        });
    }
}

/// The one sampler: linear filtering, clamped to the edges.
struct Sampler;

impl ToJson for Sampler {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("magFilter", &LINEAR_FILTER)
                .field("minFilter", &LINEAR_FILTER)
                .field("wrapS", &CLAMP_TO_EDGE)
                .field("wrapT", &CLAMP_TO_EDGE);
        });
    }
}

struct Animation {
    name: String,
    samplers: Vec<AnimationSampler>,
    channels: Vec<AnimationChannel>,
}

impl ToJson for Animation {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field("samplers", &self.samplers)
                .field("channels", &self.channels);
        });
    }
}

struct AnimationSampler {
    input: usize,
    output: usize,
    interpolation: &'static str,
}

impl ToJson for AnimationSampler {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("input", &self.input)
                .field("output", &self.output)
                .field("interpolation", self.interpolation);
        });
    }
}

/// A channel: sampler `sampler` drives `path` of node `node`.
struct AnimationChannel {
    sampler: usize,
    node: usize,
    path: &'static str,
}

impl ToJson for AnimationChannel {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("sampler", &self.sampler);
            o.key("target").object(|t| {
                t.field("node", &self.node).field("path", self.path);
            });
        });
    }
}

struct Accessor {
    buffer_view: usize,
    component_type: u32,
    count: usize,
    kind: &'static str,
    /// Exact `f32` bounds, written as the `f64` of the `f32` so they match the data.
    min: Option<Vec<f64>>,
    max: Option<Vec<f64>>,
}

impl ToJson for Accessor {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("bufferView", &self.buffer_view)
                .field("componentType", &self.component_type)
                .field("count", &self.count)
                .field("type", self.kind)
                .field_opt("min", &self.min)
                .field_opt("max", &self.max);
        });
    }
}

struct BufferView {
    byte_offset: usize,
    byte_length: usize,
    target: Option<u32>,
}

impl ToJson for BufferView {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("buffer", &0usize)
                .field("byteOffset", &self.byte_offset)
                .field("byteLength", &self.byte_length)
                .field_opt("target", &self.target);
        });
    }
}

struct Buffer {
    byte_length: usize,
    uri: Option<String>,
}

impl ToJson for Buffer {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("byteLength", &self.byte_length)
                .field_opt("uri", &self.uri);
        });
    }
}

/// The binary buffer being filled, with its buffer views and accessors.
#[derive(Default)]
struct Bin {
    data: Vec<u8>,
    views: Vec<BufferView>,
    accessors: Vec<Accessor>,
    /// Whether a float written was not finite (glTF forbids them in accessors).
    non_finite: bool,
}

impl Bin {
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        self.views.push(BufferView {
            byte_offset: self.data.len(),
            byte_length: bytes.len(),
            target,
        });
        self.data.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// A float accessor of `components` per element (`kind` "SCALAR", "VEC2", ...).
    fn floats(
        &mut self,
        data: &[f32],
        components: usize,
        kind: &'static str,
        target: Option<u32>,
        bounds: bool,
    ) -> usize {
        self.non_finite |= !data.iter().all(|v| v.is_finite());
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let components = components.max(1);
        let (mut min, mut max) = (None, None);
        if bounds {
            let mut lo = vec![f32::INFINITY; components];
            let mut hi = vec![f32::NEG_INFINITY; components];
            for chunk in data.chunks_exact(components) {
                for ((l, h), &v) in lo.iter_mut().zip(hi.iter_mut()).zip(chunk) {
                    *l = l.min(v);
                    *h = h.max(v);
                }
            }
            min = Some(lo.into_iter().map(f64::from).collect());
            max = Some(hi.into_iter().map(f64::from).collect());
        }
        self.accessors.push(Accessor {
            buffer_view: view,
            component_type: FLOAT,
            count: data.len() / components,
            kind,
            min,
            max,
        });
        self.accessors.len() - 1
    }

    fn integers(
        &mut self,
        bytes: &[u8],
        component_type: u32,
        count: usize,
        kind: &'static str,
        target: u32,
    ) -> usize {
        let view = self.view(bytes, Some(target));
        self.accessors.push(Accessor {
            buffer_view: view,
            component_type,
            count,
            kind,
            min: None,
            max: None,
        });
        self.accessors.len() - 1
    }
}

fn quaternion_z(degrees: f64) -> [f64; 4] {
    let (s, c) = (degrees.to_radians() * 0.5).sin_cos();
    [0.0, 0.0, s, c]
}

/// Rounds to the `f32` whose shortest decimal is written.
fn f32s<const N: usize>(v: [f64; N]) -> [f32; N] {
    v.map(|x| x as f32)
}

/// The glTF JSON (without `buffers`) and the binary buffer.
fn build(
    doc: &crate::document::RigDocument,
    options: &ExportOptions,
) -> Result<(Root, Vec<u8>), ExportError> {
    let model = Model::new(doc)?;
    let mut bin = Bin::default();
    let joint_count = model.bones.len();
    // Bone nodes.
    let mut nodes: Vec<Node> = model
        .bones
        .iter()
        .map(|b| Node {
            name: b.name.clone(),
            translation: Some(f32s([b.x, b.y, 0.0])),
            rotation: Some(f32s(quaternion_z(b.rotation))),
            scale: Some([1.0; 3]),
            ..Node::default()
        })
        .collect();
    for (i, b) in model.bones.iter().enumerate() {
        if let Some(parent) = b.parent.and_then(|p| nodes.get_mut(p)) {
            parent.children.push(i);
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
    // A layer without triangles draws nothing, and glTF has no empty accessor (`count` and
    // a buffer view's `byteLength` must be at least 1, and `min`/`max` of no vertex are
    // not numbers): it is left out, as a hidden one is.
    let written = |l: &&ExportLayer| l.visible && !l.triangles.is_empty();
    // Images, textures, materials: one per image a written layer uses, in the images'
    // order (an image only hidden layers use would be dead bytes in the file).
    let mut material_of = vec![None; model.images.len()];
    for layer in model.layers.iter().filter(written) {
        if let Some(slot) = material_of.get_mut(layer.image) {
            *slot = Some(0);
        }
    }
    let mut images = Vec::new();
    let mut textures = Vec::new();
    let mut materials = Vec::new();
    for (image, slot) in model.images.iter().zip(material_of.iter_mut()) {
        if slot.is_none() {
            continue;
        }
        let i = images.len();
        *slot = Some(i);
        let view = bin.view(&image.png, None);
        images.push(Image {
            name: image.name.clone(),
            buffer_view: view,
        });
        textures.push(Texture { source: i });
        materials.push(Material {
            name: image.name.clone(),
            texture: i,
        });
    }
    // Meshes.
    let mut meshes = Vec::new();
    let mut scene_nodes = vec![0];
    for layer in model.layers.iter().filter(written) {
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
                crate::sort::sort_by_u32_key(&mut list, |e| !crate::sort::f32_key(e.1));
                list.truncate(4);
                super::normalize_influences(&mut list);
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
        meshes.push(Mesh {
            name: layer.name.clone(),
            position,
            texcoord,
            joints: joints_accessor,
            weights: weights_accessor,
            indices,
            material: material_of.get(layer.image).copied().flatten().unwrap_or(0),
        });
        scene_nodes.push(nodes.len());
        nodes.push(Node {
            name: layer.name.clone(),
            mesh: Some(meshes.len() - 1),
            skin: Some(0),
            ..Node::default()
        });
    }
    // Animations.
    let mut animations = Vec::new();
    let mut budget = KeyBudget::new();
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
            let refused = |e: BakeError| match e {
                BakeError::OutOfKeys => ExportError::TooManyKeys {
                    clip: clip.name.clone(),
                },
                BakeError::Rotation { time } => ExportError::RotationTooLarge {
                    clip: clip.name.clone(),
                    path: format!(
                        "bones.{name}.rotate[{}]",
                        track
                            .rotate
                            .iter()
                            .position(|k| k.time == time)
                            .unwrap_or(0)
                    ),
                },
            };
            let mut add = |path, times: Vec<f32>, values: Vec<f32>, width: usize, mode| {
                let kind = if width == 4 { "VEC4" } else { "VEC3" };
                let input = bin.floats(&times, 1, "SCALAR", None, true);
                let output = bin.floats(&values, width, kind, None, false);
                samplers.push(AnimationSampler {
                    input,
                    output,
                    interpolation: mode,
                });
                channels.push(AnimationChannel {
                    sampler: samplers.len() - 1,
                    node,
                    path,
                });
            };
            if !track.rotate.is_empty() {
                let keys = rotation_keys(track, clip.duration);
                let (times, values, mode) = bake(
                    &keys,
                    options.tolerance(Channel::Rotate),
                    Some(MAX_ROTATION_STEP),
                    &mut budget,
                )
                .map_err(refused)?;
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
                let (times, values, mode) = bake(
                    &keys,
                    options.tolerance(Channel::Translate),
                    None,
                    &mut budget,
                )
                .map_err(refused)?;
                let out = values
                    .iter()
                    .flat_map(|[x, y]| [(bone.x + x) as f32, (bone.y + y) as f32, 0.0])
                    .collect();
                add("translation", times, out, 3, mode);
            }
            if !track.scale.is_empty() {
                let keys = scale_keys(&track.scale, clip.duration);
                let (times, values, mode) =
                    bake(&keys, options.tolerance(Channel::Scale), None, &mut budget)
                        .map_err(refused)?;
                let out = values
                    .iter()
                    .flat_map(|[x, y]| [*x as f32, *y as f32, 1.0])
                    .collect();
                add("scale", times, out, 3, mode);
            }
        }
        if !channels.is_empty() {
            animations.push(Animation {
                name: clip.name.clone(),
                samplers,
                channels,
            });
        }
    }
    let has_meshes = !meshes.is_empty();
    let Bin {
        mut data,
        views,
        accessors,
        non_finite,
    } = bin;
    if non_finite {
        return Err(super::past_f32());
    }
    while !data.len().is_multiple_of(4) {
        data.push(0);
    }
    let root = Root {
        extensions_used: if has_meshes {
            vec!["KHR_materials_unlit"]
        } else {
            Vec::new()
        },
        scenes: vec![Scene {
            name: options.name.clone(),
            nodes: scene_nodes,
        }],
        nodes,
        skins: vec![Skin {
            name: options.name.clone(),
            joints: (0..joint_count).collect(),
            inverse_bind_matrices: ibm_accessor,
        }],
        meshes,
        materials: if has_meshes { materials } else { Vec::new() },
        textures: if has_meshes { textures } else { Vec::new() },
        images: if has_meshes { images } else { Vec::new() },
        samplers: if has_meshes {
            vec![Sampler]
        } else {
            Vec::new()
        },
        animations,
        accessors,
        buffer_views: views,
        buffers: Vec::new(),
    };
    Ok((root, data))
}

/// Rounds a time to `f32`.
fn time32(t: f64) -> f64 {
    f64::from(t as f32)
}

/// Why a track could not be baked.
#[derive(Debug, Clone, Copy, PartialEq)]
enum BakeError {
    /// The export's [`KeyBudget`] ran out.
    OutOfKeys,
    /// The rotation segment from the key at `time` needs more than [`MAX_SEGMENT_PIECES`]
    /// steps of at most the largest step.
    Rotation { time: f32 },
}

impl From<OutOfKeys> for BakeError {
    fn from(_: OutOfKeys) -> Self {
        BakeError::OutOfKeys
    }
}

/// A baked track: sample times, values and the glTF interpolation.
type Baked<const N: usize> = (Vec<f32>, Vec<[f64; N]>, &'static str);

/// Baked samples of one track: times and values.
struct Samples<const N: usize> {
    times: Vec<f64>,
    values: Vec<[f64; N]>,
}

impl<const N: usize> Samples<N> {
    /// Adds a sample after the last one, taking it from `budget`.
    fn push(&mut self, t: f64, value: [f64; N], budget: &mut KeyBudget) -> Result<(), OutOfKeys> {
        budget.take(1)?;
        self.times.push(t);
        self.values.push(value);
        Ok(())
    }

    /// The time of the last sample.
    fn last_time(&self) -> f64 {
        self.times.last().copied().unwrap_or(f64::NEG_INFINITY)
    }
}

/// Samples for one track: times, values and the glTF interpolation, every sample taken
/// from `budget`. With `max_step`, a linear segment is cut so neighbouring samples differ by
/// at most that much in every value; one that would need more than [`MAX_SEGMENT_PIECES`]
/// pieces for it is refused.
///
/// The times increase strictly, as glTF requires of a sampler's input: every key is a
/// sample, and a split or hold time that rounds (to `f32`) onto a time already written, or
/// onto the next key's, is left out. Where keys are closer than `f32` can split often enough,
/// a step can then be over `max_step`: the poses at the keys stay exact, the motion between
/// them (a few hundred nanoseconds) may take the short way.
fn bake<const N: usize>(
    keys: &[ExportKey<N>],
    tolerance: f64,
    max_step: Option<f64>,
    budget: &mut KeyBudget,
) -> Result<Baked<N>, BakeError> {
    let all_stepped = keys
        .iter()
        .take(keys.len().saturating_sub(1))
        .all(|k| k.interpolation == Interpolation::Stepped);
    if all_stepped {
        budget.take(keys.len())?;
        return Ok((
            keys.iter().map(|k| k.time).collect(),
            keys.iter().map(|k| k.value).collect(),
            "STEP",
        ));
    }
    let mut out = Samples {
        times: Vec::new(),
        values: Vec::new(),
    };
    for pair in keys.windows(2) {
        let [a, b] = pair else { continue };
        let (ta, tb) = (f64::from(a.time), f64::from(b.time));
        out.push(ta, a.value, budget)?;
        match a.interpolation {
            Interpolation::Stepped => {
                let hold = time32(tb - STEP_HOLD.min((tb - ta) * 0.5));
                if hold > ta && hold < tb {
                    out.push(hold, a.value, budget)?;
                }
            }
            Interpolation::Linear => {
                if let Some(step) = max_step {
                    let pieces = segment_pieces(a, b, step)?;
                    for k in 1..pieces {
                        let t = time32(ta + (tb - ta) * f64::from(k) / f64::from(pieces));
                        // Neighbouring split times can round to the same f32.
                        if t > out.last_time() && t < tb {
                            out.push(t, a.exact(b, t), budget)?;
                        }
                    }
                }
            }
            Interpolation::Bezier(_) => {
                // The same limit as a linear turn: the curve goes at least from `a` to `b`.
                if let Some(step) = max_step {
                    segment_pieces(a, b, step)?;
                }
                bake_bezier(a, b, ta, tb, tolerance, max_step, 0, &mut out, budget)?;
            }
        }
    }
    if let Some(last) = keys.last() {
        out.push(f64::from(last.time), last.value, budget)?;
    }
    Ok((
        out.times.iter().map(|&t| t as f32).collect(),
        out.values,
        "LINEAR",
    ))
}

/// How many steps of at most `step` the values of `a` and `b` are apart (at least 1), or
/// [`BakeError::Rotation`] past [`MAX_SEGMENT_PIECES`].
fn segment_pieces<const N: usize>(
    a: &ExportKey<N>,
    b: &ExportKey<N>,
    step: f64,
) -> Result<u32, BakeError> {
    let delta = a
        .value
        .iter()
        .zip(&b.value)
        .map(|(x, y)| (y - x).abs())
        .fold(0.0, f64::max);
    // Checked as a float: the count of a huge turn does not fit an integer.
    let pieces = (delta / step).ceil().max(1.0);
    if pieces > MAX_SEGMENT_PIECES as f64 {
        return Err(BakeError::Rotation { time: a.time });
    }
    Ok(pieces as u32)
}

/// Pushes the interior samples of `a`..`b` between times `t0` and `t1` (exclusive) so the
/// straight lines between samples stay within `tolerance` (halving at most
/// [`MAX_BAKE_DEPTH`] times for it) and neighbouring samples differ by at most `max_step`
/// (halving as long as `f32` time can split).
#[allow(clippy::too_many_arguments)]
fn bake_bezier<const N: usize>(
    a: &ExportKey<N>,
    b: &ExportKey<N>,
    t0: f64,
    t1: f64,
    tolerance: f64,
    max_step: Option<f64>,
    depth: u32,
    out: &mut Samples<N>,
    budget: &mut KeyBudget,
) -> Result<(), OutOfKeys> {
    let v0 = a.exact(b, t0);
    let v1 = a.exact(b, t1);
    let short = max_step.is_none_or(|step| v0.iter().zip(&v1).all(|(x, y)| (y - x).abs() <= step));
    let mid = time32(0.5 * (t0 + t1));
    // Past the depth limit only a step over `max_step` is still halved: where the curve is
    // steep (a vertical tangent), 1/16384 of a segment can turn by more than a half circle,
    // which glTF would interpolate the short way. That stops where `f32` time cannot split.
    if mid <= t0 || mid >= t1 || (short && depth >= MAX_BAKE_DEPTH) {
        return Ok(());
    }
    let checks = 8;
    let within = short
        && (1..checks).all(|k| {
            let u = f64::from(k) / f64::from(checks);
            let t = t0 + (t1 - t0) * u;
            let e = a.exact(b, t);
            e.iter()
                .zip(v0.iter().zip(&v1))
                .all(|(e, (x, y))| (x + (y - x) * u - e).abs() <= tolerance)
        });
    if within {
        return Ok(());
    }
    bake_bezier(a, b, t0, mid, tolerance, max_step, depth + 1, out, budget)?;
    out.push(mid, a.exact(b, mid), budget)?;
    bake_bezier(a, b, mid, t1, tolerance, max_step, depth + 1, out, budget)
}
