//! Stage: export a rig to other tools' formats — Spine JSON ([`spine`]) and glTF 2.0
//! ([`gltf`]).
//!
//! Both exporters read a validated [`RigDocument`] and write the same model:
//!
//! - **Axes and units.** 1 unit = 1 image pixel; x to the right, **y up**. A point at image
//!   pixel `(x, y)` is exported at `(x, height - y)` (glTF: z = 0), so the image's
//!   **bottom-left corner sits at the origin** and its top-left corner at `(0, height)`.
//!   Angles are degrees (Spine) or quaternions about +z (glTF), **counter-clockwise**
//!   positive, the mirror of sprite-rig's clockwise-on-screen angles.
//! - **Bones.** One extra root bone (named `root`, or `root_1`, `root_2`, ... when a bone
//!   already has that name) sits at the origin with no rotation; every sprite-rig root bone
//!   hangs from it at its head. Then every sprite-rig bone follows in parent-first order
//!   ([`crate::skeleton::Skeleton::order`]), with its rest transform relative to its parent:
//!   translation to its head, rotation of its head-to-tail direction, scale 1.
//! - **Poses.** A sprite-rig bone transform (`rotate`, `translate`, `scale` relative to rest)
//!   becomes the local transform `T(rest + translate') · R(rest + rotate') · S(scale)` with
//!   `translate' = (tx, -ty)` and `rotate' = -rotate`, which is exactly the same motion.
//! - **Clips.** Keys are rewritten so the runtimes' own interpolation reproduces
//!   [`crate::animation::Clip::sample`]: short-way rotation is unwrapped into explicit
//!   values, a track starting after 0 gets a hold key at 0, every track is held to the
//!   clip's duration (so the runtimes' clip length is the clip's), and Bezier segments are
//!   split (Spine) or baked (glTF) until the runtime's result is within
//!   [`ExportOptions`]' tolerances of sprite-rig's.
//! - **Limits.** An export writes at most [`MAX_EXPORT_KEYS`] animation keys over all its
//!   clips ([`ExportError::TooManyKeys`] past that), and glTF cuts a rotation between two
//!   keys into at most [`MAX_SEGMENT_PIECES`] steps of 90 degrees
//!   ([`ExportError::RotationTooLarge`] for one that turns further).
//! - **Skinning** is linear blending in both formats; a rig set to dual-complex skinning is
//!   exported with the same weights but moves as linear blending there.
//!
//! ```
//! use sprite_rig::document::RigDocument;
//! use sprite_rig::export::{gltf, spine, ExportOptions};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let png = sprite_rig::render::encode_png(&sprite_rig::RgbaImage::from_rgba(4, 4, vec![255; 64])?)?;
//! let mut doc = RigDocument::from_json(r#"{"format": "sprite-rig", "version": 1, "width": 4, "height": 4,
//!   "skeleton": {"bones": [{"name": "a", "head": [0, 2], "tail": [4, 2]}]},
//!   "layers": [{"name": "body", "image": "sprite", "mesh": {"vertices": [0, 0, 0, 4, 4, 0],
//!     "uvs": [0, 0, 0, 1, 1, 0], "triangles": [0, 1, 2]},
//!     "weights": {"influences": 1, "bones": [0, 0, 0], "values": [1, 1, 1]}}],
//!   "images": [{"name": "sprite", "width": 4, "height": 4, "uri": "sprite.png"}]}"#)?;
//! doc.images[0] = sprite_rig::document::ImageEntry::embed("sprite", &png)?;
//! let options = ExportOptions::default().with_name("body");
//! let exported = spine::to_spine(&doc, &options)?;
//! assert!(exported.atlas.starts_with("body.png\n"));
//! let glb = gltf::to_glb(&doc, &options)?;
//! assert_eq!(&glb[..4], b"glTF");
//! # Ok(())
//! # }
//! ```

pub mod gltf;
pub mod spine;

use crate::animation::{BoneTrack, Interpolation, Key};
use crate::document::{DocumentError, Layer, RigDocument};
use crate::mask::RgbaImage;
use glam::{DAffine2, DVec2};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt;

/// Why a rig could not be exported. Nothing was written.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum ExportError {
    /// The document does not validate.
    Document(DocumentError),
    /// A layer has no image to draw.
    NoImage {
        /// The layer's name.
        layer: String,
    },
    /// An image is only referenced by `uri`, not embedded, so its pixels are not at hand.
    NotEmbedded {
        /// The image's name.
        image: String,
    },
    /// An embedded image could not be decoded, or the atlas page could not be encoded.
    Image(String),
    /// The export would not fit its format (e.g. a glTF buffer over 4 GiB).
    TooLarge(String),
    /// A rotation turns so far between two keys that glTF, which slerps the short way,
    /// would need more than [`MAX_SEGMENT_PIECES`] linear samples of at most 90 degrees to
    /// follow it (more than 1,474,560 degrees, 4096 turns, between the keys).
    RotationTooLarge {
        /// The clip's name.
        clip: String,
        /// The segment's first key in the clip, e.g. `bones.arm.rotate[2]`.
        path: String,
    },
    /// The export would write more than [`MAX_EXPORT_KEYS`] animation keys (glTF samples or
    /// Spine timeline keys, over all clips), as many Bezier segments split or baked into
    /// many pieces can ask for.
    TooManyKeys {
        /// The clip being written when the limit was reached.
        clip: String,
    },
}

/// Most linear samples one rotation segment (two neighbouring keys) is cut into for glTF,
/// and the most a Bezier segment is halved into for the tolerances: 2^14 (where a Bezier
/// rotation turns faster, its pieces are halved further, each to at most 90 degrees, within
/// the export's [`MAX_EXPORT_KEYS`]). A piece turns at most 90 degrees, so
/// a segment may turn at most 1,474,560 degrees; past that the export is refused
/// ([`ExportError::RotationTooLarge`]) rather than writing megabytes of samples for it.
pub const MAX_SEGMENT_PIECES: usize = 1 << 14;

/// Most animation keys one export writes over all its clips: glTF samples (about 20 bytes
/// each) or Spine timeline keys (about 100 bytes of JSON each). Past that the export is
/// refused ([`ExportError::TooManyKeys`]). A clip holds at most
/// [`crate::limits::MAX_CLIP_KEYS`] keys of its own, and one key becomes a few when its
/// segment is converted, so only extreme curves or rotations come near it.
pub const MAX_EXPORT_KEYS: usize = 2_000_000;

impl fmt::Display for ExportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExportError::Document(e) => write!(f, "{e}"),
            ExportError::NoImage { layer } => {
                write!(f, "layer \"{layer}\" has no image, so it cannot be exported")
            }
            ExportError::NotEmbedded { image } => write!(
                f,
                "image \"{image}\" is not embedded in the rig (only a uri), so it cannot be exported"
            ),
            ExportError::Image(e) => write!(f, "export image: {e}"),
            ExportError::TooLarge(e) => write!(f, "export too large: {e}"),
            ExportError::RotationTooLarge { clip, path } => write!(
                f,
                "clip \"{clip}\": {path}: the rotation to the next key turns more than {} \
                 degrees, more than an export cuts into {MAX_SEGMENT_PIECES} steps of at most \
                 90 degrees",
                MAX_SEGMENT_PIECES * 90
            ),
            ExportError::TooManyKeys { clip } => write!(
                f,
                "export too large: more than {MAX_EXPORT_KEYS} animation keys (reached in clip \
                 \"{clip}\")"
            ),
        }
    }
}

impl std::error::Error for ExportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ExportError::Document(e) => Some(e),
            _ => None,
        }
    }
}

impl From<DocumentError> for ExportError {
    fn from(e: DocumentError) -> Self {
        ExportError::Document(e)
    }
}

/// Options of both exporters.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ExportOptions {
    /// Base name of the files: the Spine atlas names its page `NAME.png` (with `:` and
    /// control characters made `_`, see [`spine::SpineExport::page`]), glTF names its scene
    /// `NAME`. Default `"skeleton"`.
    pub name: String,
    /// Largest rotation error, in degrees, a converted Bezier curve may have against
    /// sprite-rig's sampling. Default 0.001.
    pub rotation_tolerance_deg: f32,
    /// Largest translation error, in pixels, of a converted Bezier curve. Default 0.001.
    pub translation_tolerance_px: f32,
    /// Largest scale error (a factor) of a converted Bezier curve. Default 0.00001.
    pub scale_tolerance: f32,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            name: "skeleton".into(),
            rotation_tolerance_deg: 0.001,
            translation_tolerance_px: 0.001,
            scale_tolerance: 0.000_01,
        }
    }
}

impl ExportOptions {
    /// Sets the base file name (default `"skeleton"`).
    #[must_use]
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// Sets the rotation tolerance of converted curves in degrees (default 0.001).
    #[must_use]
    pub fn with_rotation_tolerance_deg(mut self, degrees: f32) -> Self {
        self.rotation_tolerance_deg = degrees;
        self
    }

    /// Sets the translation tolerance of converted curves in pixels (default 0.001).
    #[must_use]
    pub fn with_translation_tolerance_px(mut self, pixels: f32) -> Self {
        self.translation_tolerance_px = pixels;
        self
    }

    /// Sets the scale tolerance of converted curves (default 0.00001).
    #[must_use]
    pub fn with_scale_tolerance(mut self, tolerance: f32) -> Self {
        self.scale_tolerance = tolerance;
        self
    }

    /// The tolerance of a channel, floored so a bad value cannot make conversion run away.
    fn tolerance(&self, channel: Channel) -> f64 {
        let t = match channel {
            Channel::Rotate => self.rotation_tolerance_deg,
            Channel::Translate => self.translation_tolerance_px,
            Channel::Scale => self.scale_tolerance,
        };
        if t.is_finite() && t > 0.0 {
            f64::from(t).max(1e-7)
        } else {
            1e-3
        }
    }
}

/// What is left of [`MAX_EXPORT_KEYS`] while an export writes its clips.
#[derive(Debug)]
pub(crate) struct KeyBudget {
    left: usize,
}

/// The export ran out of [`KeyBudget`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct OutOfKeys;

impl KeyBudget {
    pub(crate) fn new() -> Self {
        Self {
            left: MAX_EXPORT_KEYS,
        }
    }

    /// A budget of `left` keys instead of [`MAX_EXPORT_KEYS`].
    #[cfg(test)]
    pub(crate) fn with_limit(left: usize) -> Self {
        Self { left }
    }

    /// Takes `n` keys, or fails (taking nothing) when fewer are left.
    pub(crate) fn take(&mut self, n: usize) -> Result<(), OutOfKeys> {
        self.left = self.left.checked_sub(n).ok_or(OutOfKeys)?;
        Ok(())
    }
}

/// Which transform a track animates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Channel {
    Rotate,
    Translate,
    Scale,
}

/// A bone as exported: index 0 is the added root.
#[derive(Debug, Clone)]
pub(crate) struct ExportBone {
    pub name: String,
    /// Export index of the parent (`None` only for the added root).
    pub parent: Option<usize>,
    /// Rest translation in the parent's frame, export units (y up).
    pub x: f64,
    pub y: f64,
    /// Rest rotation relative to the parent, degrees counter-clockwise.
    pub rotation: f64,
    /// Head to tail, pixels.
    pub length: f64,
    /// Rest frame in export space (bone to world).
    pub world: DAffine2,
}

/// One influence of a vertex: export bone index and weight.
pub(crate) type Influence = (usize, f32);

/// The error for an export holding a number past the `f32` range (an overshooting Bezier
/// curve's control value, a translation at the limit): Spine JSON has no number for it,
/// and glTF forbids infinities.
#[cold]
pub(crate) fn past_f32() -> ExportError {
    ExportError::TooLarge(
        "a bone position or animation value is past the f32 range (an overshooting curve?), \
         which the format cannot hold"
            .into(),
    )
}

/// Scales one vertex's influences to sum to 1 as closely as `f32` can: in `f64`, then what
/// rounding leaves over goes to the largest. A document may hold sums within 0.001 of 1
/// (the loader scales back only those off by more than 1e-6), and the Khronos validator
/// refuses weights a few `f32` steps off (`ACCESSOR_WEIGHTS_NON_NORMALIZED`).
pub(crate) fn normalize_influences(list: &mut [Influence]) {
    let sum: f64 = list.iter().map(|e| f64::from(e.1)).sum();
    if !(sum > 0.0 && sum.is_finite()) || sum == 1.0 {
        return;
    }
    for e in list.iter_mut() {
        e.1 = (f64::from(e.1) / sum) as f32;
    }
    let rest = 1.0 - list.iter().map(|e| f64::from(e.1)).sum::<f64>();
    if let Some(largest) = list.iter_mut().max_by(|a, b| a.1.total_cmp(&b.1)) {
        largest.1 = (f64::from(largest.1) + rest) as f32;
    }
}

/// A layer as exported: vertices reordered with the outer boundary first.
#[derive(Debug, Clone)]
pub(crate) struct ExportLayer {
    pub name: String,
    /// Index into [`Model::images`].
    pub image: usize,
    pub visible: bool,
    /// Rest positions in image pixels, new order.
    pub positions_px: Vec<DVec2>,
    /// UVs in 0..1 of the image, new order.
    pub uvs: Vec<[f32; 2]>,
    /// Triangles in new vertex indices.
    pub triangles: Vec<[u32; 3]>,
    /// Number of outer-boundary vertices, which come first.
    pub hull: usize,
    /// Boundary edges (outer loops and holes) in new vertex indices.
    pub edges: Vec<[u32; 2]>,
    /// Non-zero influences per vertex (a vertex without weights is bound to the root).
    pub influences: Vec<Vec<Influence>>,
}

/// An image the layers use.
#[derive(Debug, Clone)]
pub(crate) struct ExportImage {
    pub name: String,
    pub png: Vec<u8>,
    pub pixels: RgbaImage,
}

/// What both exporters write, derived once from the document.
pub(crate) struct Model<'a> {
    pub doc: &'a RigDocument,
    pub height: f64,
    pub bones: Vec<ExportBone>,
    /// Sprite-rig bone index to export index.
    pub export_index: Vec<usize>,
    /// Layers in drawing order (back to front).
    pub layers: Vec<ExportLayer>,
    pub images: Vec<ExportImage>,
}

/// Degrees wrapped into (-180, 180], as sprite-rig's short-way rule.
pub(crate) fn short_angle(degrees: f64) -> f64 {
    let r = (degrees + 180.0).rem_euclid(360.0) - 180.0;
    if r <= -180.0 {
        r + 360.0
    } else {
        r
    }
}

impl<'a> Model<'a> {
    pub(crate) fn new(doc: &'a RigDocument) -> Result<Self, ExportError> {
        doc.validate()?;
        let height = f64::from(doc.height);
        let skeleton = &doc.skeleton;
        let names: HashSet<&str> = skeleton.bones().iter().map(|b| b.name.as_str()).collect();
        let mut root_name = "root".to_owned();
        let mut n = 1;
        while names.contains(root_name.as_str()) {
            root_name = format!("root_{n}");
            n += 1;
        }
        let mut bones = vec![ExportBone {
            name: root_name,
            parent: None,
            x: 0.0,
            y: 0.0,
            rotation: 0.0,
            length: 0.0,
            world: DAffine2::IDENTITY,
        }];
        let mut export_index = vec![0usize; skeleton.len()];
        // Image rest angle (radians, clockwise on screen) and head of every bone.
        let rest: Vec<(f64, DVec2)> = skeleton
            .bones()
            .iter()
            .map(|b| {
                let d = b.tail - b.head;
                let angle = if d.length_squared() > 0.0 {
                    f64::from(d.y).atan2(f64::from(d.x))
                } else {
                    0.0
                };
                (angle, b.head.as_dvec2())
            })
            .collect();
        for &i in skeleton.order() {
            let (Some(bone), Some(&(angle, head))) = (skeleton.bone(i), rest.get(i)) else {
                continue;
            };
            let parent_source = skeleton.parent_of(i);
            let (x, y, rotation) = match parent_source.and_then(|p| rest.get(p)) {
                Some(&(parent_angle, parent_head)) => {
                    let t = DVec2::from_angle(-parent_angle).rotate(head - parent_head);
                    (t.x, -t.y, -(angle - parent_angle).to_degrees())
                }
                None => (head.x, height - head.y, -angle.to_degrees()),
            };
            let parent = parent_source
                .and_then(|p| export_index.get(p).copied())
                .unwrap_or(0);
            if let Some(slot) = export_index.get_mut(i) {
                *slot = bones.len();
            }
            bones.push(ExportBone {
                name: bone.name.clone(),
                parent: Some(parent),
                x,
                y,
                rotation: short_angle(rotation),
                length: f64::from((bone.tail - bone.head).length()),
                world: DAffine2::from_angle_translation(
                    -angle,
                    DVec2::new(head.x, height - head.y),
                ),
            });
        }
        let mut images: Vec<ExportImage> = Vec::new();
        let mut layers = Vec::new();
        let mut order: Vec<usize> = (0..doc.layers.len()).collect();
        crate::sort::sort_by_u32_key(&mut order, |&i| {
            crate::sort::i32_key(doc.layers.get(i).map_or(0, |l| l.draw_order))
        });
        for &li in &order {
            let Some(layer) = doc.layers.get(li) else {
                continue;
            };
            let image_name = layer.image.as_deref().ok_or_else(|| ExportError::NoImage {
                layer: layer.name.clone(),
            })?;
            let image = match images.iter().position(|i| i.name == image_name) {
                Some(i) => i,
                None => {
                    images.push(load_image(doc, image_name)?);
                    images.len() - 1
                }
            };
            layers.push(export_layer(layer, image, &export_index));
        }
        Ok(Self {
            doc,
            height,
            bones,
            export_index,
            layers,
            images,
        })
    }

    /// Export position of an image point.
    pub(crate) fn to_export(&self, p: DVec2) -> DVec2 {
        DVec2::new(p.x, self.height - p.y)
    }
}

fn load_image(doc: &RigDocument, name: &str) -> Result<ExportImage, ExportError> {
    let entry = doc
        .images
        .iter()
        .find(|i| i.name == name)
        .ok_or_else(|| ExportError::NotEmbedded { image: name.into() })?;
    let png = entry
        .png_bytes()?
        .ok_or_else(|| ExportError::NotEmbedded { image: name.into() })?;
    let pixels = RgbaImage::from_png(&png).map_err(|e| ExportError::Image(e.to_string()))?;
    Ok(ExportImage {
        name: name.into(),
        png,
        pixels,
    })
}

/// Boundary loops of a mesh from its triangles (edges used once, chained), split into outer
/// loops and holes by their turning direction: used when a document has no `loops`.
/// Triangles are counter-clockwise on screen, so an outer loop (walked along its triangles)
/// has a negative shoelace area in image pixels and a hole a positive one.
fn boundary_from_triangles(
    triangles: &[[u32; 3]],
    vertices: &[f32],
) -> (Vec<Vec<u32>>, Vec<Vec<u32>>) {
    let point = |v: u32| {
        let i = v as usize * 2;
        (
            f64::from(vertices.get(i).copied().unwrap_or(0.0)),
            f64::from(vertices.get(i + 1).copied().unwrap_or(0.0)),
        )
    };
    let area = |ring: &[u32]| -> f64 {
        ring.iter()
            .zip(ring.iter().cycle().skip(1))
            .map(|(&a, &b)| {
                let ((ax, ay), (bx, by)) = (point(a), point(b));
                ax * by - bx * ay
            })
            .sum()
    };
    boundary_rings(triangles)
        .into_iter()
        .partition(|ring| area(ring) < 0.0)
}

fn boundary_rings(triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut count: HashMap<(u32, u32), u32> = HashMap::new();
    for t in triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut next: BTreeMap<u32, u32> = BTreeMap::new();
    for t in triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            if count.get(&(a.min(b), a.max(b))) == Some(&1) {
                next.insert(a, b);
            }
        }
    }
    let mut loops = Vec::new();
    let mut seen = HashSet::new();
    for &start in next.keys() {
        if seen.contains(&start) {
            continue;
        }
        let mut ring = Vec::new();
        let mut v = start;
        while seen.insert(v) {
            ring.push(v);
            match next.get(&v) {
                Some(&n) => v = n,
                None => break,
            }
        }
        loops.push(ring);
    }
    loops
}

fn export_layer(layer: &Layer, image: usize, export_index: &[usize]) -> ExportLayer {
    let mesh = &layer.mesh;
    let n = mesh.vertex_count();
    let triangles_old: Vec<[u32; 3]> = mesh
        .triangles
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    // Outer loops first (in loop order), holes after, as edges only.
    let (outer, holes): (Vec<Vec<u32>>, Vec<Vec<u32>>) = if mesh.loops.is_empty() {
        boundary_from_triangles(&triangles_old, &mesh.vertices)
    } else {
        let outer = mesh
            .loops
            .iter()
            .filter(|l| !l.hole)
            .map(|l| l.vertices.clone())
            .collect();
        let holes = mesh
            .loops
            .iter()
            .filter(|l| l.hole)
            .map(|l| l.vertices.clone())
            .collect();
        (outer, holes)
    };
    let mut new_of_old = vec![u32::MAX; n];
    let mut old_of_new: Vec<usize> = Vec::with_capacity(n);
    for &v in outer.iter().flatten() {
        if let Some(slot) = new_of_old.get_mut(v as usize) {
            if *slot == u32::MAX {
                *slot = old_of_new.len() as u32;
                old_of_new.push(v as usize);
            }
        }
    }
    let hull = old_of_new.len();
    for (v, slot) in new_of_old.iter_mut().enumerate() {
        if *slot == u32::MAX {
            *slot = old_of_new.len() as u32;
            old_of_new.push(v);
        }
    }
    let map = |v: u32| new_of_old.get(v as usize).copied().unwrap_or(0);
    let mut edges = Vec::new();
    for ring in outer.iter().chain(&holes) {
        for (k, &a) in ring.iter().enumerate() {
            let b = ring.get((k + 1) % ring.len()).copied().unwrap_or(a);
            if a != b {
                edges.push([map(a), map(b)]);
            }
        }
    }
    let point = |v: usize| {
        let x = mesh.vertices.get(2 * v).copied().unwrap_or(0.0);
        let y = mesh.vertices.get(2 * v + 1).copied().unwrap_or(0.0);
        DVec2::new(f64::from(x), f64::from(y))
    };
    let uv = |v: usize| {
        [
            mesh.uvs.get(2 * v).copied().unwrap_or(0.0),
            mesh.uvs.get(2 * v + 1).copied().unwrap_or(0.0),
        ]
    };
    let influences = old_of_new
        .iter()
        .map(|&v| {
            let mut list: Vec<Influence> = Vec::new();
            if let Some(w) = &layer.weights {
                let k = w.influences as usize;
                for j in 0..k {
                    let (Some(&bone), Some(&value)) =
                        (w.bones.get(v * k + j), w.values.get(v * k + j))
                    else {
                        continue;
                    };
                    if value > 0.0 {
                        let e = export_index.get(usize::from(bone)).copied().unwrap_or(0);
                        match list.iter_mut().find(|(b, _)| *b == e) {
                            Some(existing) => existing.1 += value,
                            None => list.push((e, value)),
                        }
                    }
                }
            }
            if list.is_empty() {
                list.push((0, 1.0));
            }
            normalize_influences(&mut list);
            list
        })
        .collect();
    ExportLayer {
        name: layer.name.clone(),
        image,
        visible: layer.visible,
        positions_px: old_of_new.iter().map(|&v| point(v)).collect(),
        uvs: old_of_new.iter().map(|&v| uv(v)).collect(),
        triangles: triangles_old
            .iter()
            .map(|t| [map(t[0]), map(t[1]), map(t[2])])
            .collect(),
        hull,
        edges,
        influences,
    }
}

/// A key in export units (y up, counter-clockwise degrees), values relative to rest as in
/// sprite-rig; `interpolation` runs to the next key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ExportKey<const N: usize> {
    pub time: f32,
    pub value: [f64; N],
    pub interpolation: Interpolation,
}

impl<const N: usize> ExportKey<N> {
    /// The value sprite-rig samples at `t` between this key and `next` (its own f32 easing).
    pub(crate) fn exact(&self, next: &Self, t: f64) -> [f64; N] {
        let (a, b) = (self.time, next.time);
        let u = if b > a { (t as f32 - a) / (b - a) } else { 0.0 };
        let f = f64::from(self.interpolation.ease(u));
        let mut out = self.value;
        for (o, (&va, &vb)) in out.iter_mut().zip(self.value.iter().zip(&next.value)) {
            *o = va + (vb - va) * f;
        }
        out
    }
}

/// Adds a hold key at 0 when the first key is later, and one at `duration` when the last
/// key is earlier, so the runtimes hold exactly as sprite-rig does.
fn pad<const N: usize>(mut keys: Vec<ExportKey<N>>, duration: f32) -> Vec<ExportKey<N>> {
    if let Some(first) = keys.first().copied() {
        if first.time > 0.0 {
            keys.insert(
                0,
                ExportKey {
                    time: 0.0,
                    interpolation: Interpolation::Stepped,
                    ..first
                },
            );
        }
    }
    if let Some(last) = keys.last_mut() {
        if last.time < duration {
            // The same value either way; stepped keeps an all-stepped track all stepped.
            last.interpolation = Interpolation::Stepped;
            let hold = ExportKey {
                time: duration,
                ..*last
            };
            keys.push(hold);
        }
    }
    keys
}

/// Rotation keys in export units (counter-clockwise), unwrapped when the track takes the
/// short way so plain interpolation of the numbers gives sprite-rig's result.
pub(crate) fn rotation_keys(track: &BoneTrack, duration: f32) -> Vec<ExportKey<1>> {
    let mut out: Vec<ExportKey<1>> = Vec::with_capacity(track.rotate.len() + 2);
    let mut previous: Option<(f64, f64)> = None; // (raw, unwrapped)
    for key in &track.rotate {
        let raw = f64::from(key.value);
        let unwrapped = match previous {
            Some((prev_raw, prev_unwrapped)) if track.shortest_rotation => {
                // sprite-rig computes the delta in f32; keep its rounding (and its
                // remainders where the difference overflows: keys near ±f32::MAX).
                prev_unwrapped
                    + f64::from(crate::animation::short_delta(prev_raw as f32, key.value))
            }
            Some((prev_raw, prev_unwrapped)) => prev_unwrapped + (raw - prev_raw),
            None => raw,
        };
        previous = Some((raw, unwrapped));
        out.push(ExportKey {
            time: key.time,
            value: [-unwrapped],
            interpolation: key.interpolation,
        });
    }
    pad(out, duration)
}

/// Translation keys in export units (y up).
pub(crate) fn translation_keys(keys: &[Key<[f32; 2]>], duration: f32) -> Vec<ExportKey<2>> {
    pad(
        keys.iter()
            .map(|k| ExportKey {
                time: k.time,
                value: [f64::from(k.value[0]), -f64::from(k.value[1])],
                interpolation: k.interpolation,
            })
            .collect(),
        duration,
    )
}

/// Scale keys (the same in both axes conventions).
pub(crate) fn scale_keys(keys: &[Key<[f32; 2]>], duration: f32) -> Vec<ExportKey<2>> {
    pad(
        keys.iter()
            .map(|k| ExportKey {
                time: k.time,
                value: [f64::from(k.value[0]), f64::from(k.value[1])],
                interpolation: k.interpolation,
            })
            .collect(),
        duration,
    )
}

/// The draw order of a draw-order key as layer indices into [`Model::layers`] (back to
/// front), as [`crate::animation::keyed_order`] gives it.
pub(crate) fn keyed_draw_order(layers: &[ExportLayer], names: &[String]) -> Vec<usize> {
    let in_order: Vec<&str> = layers.iter().map(|l| l.name.as_str()).collect();
    crate::animation::keyed_order(&in_order, names)
}
