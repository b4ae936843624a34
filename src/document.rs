//! Stage: the rig document — everything a rig is, as one versioned JSON file.
//!
//! A [`RigDocument`] holds the images (embedded PNG, base64, or referenced by name), the
//! skeleton (the skeleton JSON of [`crate::skeleton`]), the layers with their meshes and
//! weights, the animation clips, the skinning mode and the options used. `docs/FORMAT.md`
//! documents every field and `docs/rig.schema.json` is its JSON Schema.
//!
//! Saving is deterministic: [`RigDocument::to_json`] of a loaded document gives back the
//! same bytes (save, load, save is byte-identical), because every map is ordered and every
//! number is written in the shortest form that reads back to the same `f32`.
//!
//! Loading ([`RigDocument::from_json`]) validates everything — version, names, index ranges,
//! array lengths, finite numbers, weight sums, clip keys — and reports the first problem
//! with its JSON path (`layers[0].mesh.triangles[7]: ...`). A bad document never yields a
//! half-built rig.
//!
//! ```
//! use sprite_rig::document::RigDocument;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let json = r#"{"format": "sprite-rig", "version": 1, "width": 4, "height": 4,
//!   "skeleton": {"bones": [{"name": "root", "head": [0, 0], "tail": [4, 0]}]},
//!   "layers": [{"name": "body", "mesh": {"vertices": [0, 0, 4, 0, 0, 4], "uvs": [0, 0, 1, 0, 0, 1],
//!     "triangles": [0, 2, 1]}, "weights": {"influences": 1, "bones": [0, 0, 0], "values": [1, 1, 1]}}]}"#;
//! let doc = RigDocument::from_json(json)?;
//! assert_eq!(doc.layers[0].mesh.vertex_count(), 3);
//! let saved = doc.to_json()?;
//! assert_eq!(RigDocument::from_json(&saved)?.to_json()?, saved);
//! # Ok(())
//! # }
//! ```

use crate::animation::Clip;
use crate::json::{self, read_fields, FromJson, JsonError, Reader, ToJson, Writer};
use crate::limits::{Limit, LimitError, MAX_DOCUMENT_BYTES, MAX_TRIANGLES, MAX_VERTICES};
use crate::mask::{PixelRect, RgbaImage};
use crate::mesh::{MeshOptions, MeshQuality};
use crate::outline::RegionKind;
use crate::skeleton::Skeleton;
use crate::skin::SkinMode;
use crate::weights::WeightOptions;
use base64::Engine as _;
use std::collections::{BTreeMap, HashSet};
use std::fmt;

/// The value of the document's `format` field.
pub const FORMAT: &str = "sprite-rig";
/// The document version this build reads and writes.
pub const VERSION: u32 = 1;

/// Why a document could not be loaded or saved. Nothing was built.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum DocumentError {
    /// The text is not JSON of the document's shape; `path` is where it went wrong.
    Json {
        /// JSON path of the problem (`.` for the top level).
        path: String,
        /// What the JSON reader said, with line and column.
        message: String,
    },
    /// A value is wrong; `path` names it.
    Invalid {
        /// JSON path of the problem.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A documented limit was exceeded.
    Limit(LimitError),
}

impl fmt::Display for DocumentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DocumentError::Json { path, message } => {
                write!(f, "malformed rig document at {path}: {message}")
            }
            DocumentError::Invalid { path, message } => {
                write!(f, "invalid rig document at {path}: {message}")
            }
            DocumentError::Limit(e) => write!(f, "rig document too large: {e}"),
        }
    }
}

impl std::error::Error for DocumentError {}

fn invalid(path: impl Into<String>, message: impl Into<String>) -> DocumentError {
    DocumentError::Invalid {
        path: path.into(),
        message: message.into(),
    }
}

/// An image the layers draw from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageEntry {
    /// Unique name that layers refer to.
    pub name: String,
    /// The PNG file, base64 (standard alphabet, padded). Absent when the image is only
    /// referenced by name (`uri`).
    pub png: Option<String>,
    /// Where the image lives when not embedded (a file name or URL, resolved by the loader).
    pub uri: Option<String>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl ImageEntry {
    /// Embeds PNG bytes, reading the size from them.
    ///
    /// # Errors
    /// [`DocumentError::Invalid`] when the bytes are not a readable PNG.
    pub fn embed(name: impl Into<String>, png: &[u8]) -> Result<Self, DocumentError> {
        let name = name.into();
        let image = RgbaImage::from_png(png)
            .map_err(|e| invalid(format!("images[{name}]"), e.to_string()))?;
        Ok(Self {
            name,
            png: Some(base64::engine::general_purpose::STANDARD.encode(png)),
            uri: None,
            width: image.width(),
            height: image.height(),
        })
    }

    /// The embedded PNG bytes, if any.
    ///
    /// # Errors
    /// [`DocumentError::Invalid`] when `png` is not valid base64.
    pub fn png_bytes(&self) -> Result<Option<Vec<u8>>, DocumentError> {
        self.png
            .as_deref()
            .map(|b64| {
                base64::engine::general_purpose::STANDARD
                    .decode(b64)
                    .map_err(|e| invalid("png", format!("not base64: {e}")))
            })
            .transpose()
    }
}

/// A boundary loop of a layer's mesh.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshLoop {
    /// Index of the island (connected part) the loop bounds.
    pub island: u32,
    /// `true` for a hole, `false` for an island's outer boundary.
    pub hole: bool,
    /// Vertex indices in order around the loop.
    pub vertices: Vec<u32>,
}

/// A layer's triangle mesh, flat arrays as the JS API and exporters use them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshData {
    /// `[x0, y0, x1, y1, ...]` in image pixels (x right, y down, origin top-left).
    pub vertices: Vec<f32>,
    /// `[u0, v0, ...]` texture coordinates in 0..1 of the layer's image.
    pub uvs: Vec<f32>,
    /// Vertex indices, three per triangle, counter-clockwise on screen.
    pub triangles: Vec<u32>,
    /// Boundary loops, each island's outer loop first, then its holes.
    pub loops: Vec<MeshLoop>,
}

impl MeshData {
    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.vertices.len() / 2
    }
}

/// A layer's bone weights: `influences` (K) entries per vertex in `bones` and `values`.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightData {
    /// Entries per vertex, 1..=8.
    pub influences: u32,
    /// Bone indices into the skeleton's `bones`; unused entries are 0 with value 0.
    pub bones: Vec<u16>,
    /// Weights, each vertex's summing to 1.
    pub values: Vec<f32>,
}

/// How a layer's [`Layer::island`] tells islands apart where two opaque pixels touch only
/// at a corner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum IslandRule {
    /// `"joined"`: every corner contact joins (8-connected opaque pixels). How islands were
    /// counted before the corner rule; documents without `islandRule` are read so.
    #[default]
    Joined,
    /// `"solidCorners"`: [`crate::mask`]'s corner rule, two solid corners stay apart; what
    /// the mesh, the weights and auto-bones use. [`crate::rig::Rig::split_islands`] writes it.
    SolidCorners,
}

/// JSON names of [`IslandRule`]'s variants, in order.
const ISLAND_RULES: &[&str] = &["joined", "solidCorners"];

impl FromJson for IslandRule {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        Ok(match r.variant("enum IslandRule", ISLAND_RULES)? {
            0 => IslandRule::Joined,
            _ => IslandRule::SolidCorners,
        })
    }
}

impl ToJson for IslandRule {
    fn to_json(&self, w: &mut Writer) {
        w.string(match self {
            IslandRule::Joined => "joined",
            IslandRule::SolidCorners => "solidCorners",
        });
    }
}

/// One drawable part of the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// Unique name (draw-order keys refer to it).
    pub name: String,
    /// Name of the image in `images` it draws from; absent for a layer with no image yet.
    pub image: Option<String>,
    /// The part of the image the layer uses; absent for the whole image.
    pub region: Option<PixelRect>,
    /// Only this island of the image (after the region): islands are the connected opaque
    /// parts at the rig's threshold, told apart by [`Layer::island_rule`], numbered in raster
    /// order of their first pixel. Absent for every island.
    pub island: Option<u32>,
    /// How `island` counts islands where two opaque pixels touch only at a corner. JSON
    /// `islandRule`; absent means [`IslandRule::Joined`], the counting of documents saved
    /// before it existed.
    pub island_rule: IslandRule,
    /// Back-to-front position: lower draws first. Default 0; ties keep list order.
    pub draw_order: i32,
    /// Whether the layer is drawn. Default `true`.
    pub visible: bool,
    /// Names of the bones allowed to influence this layer; absent for every bone.
    pub bones: Option<Vec<String>>,
    /// The mesh.
    pub mesh: MeshData,
    /// The weights; absent before they are computed.
    pub weights: Option<WeightData>,
    /// The quality report of the meshing that made `mesh` (informational, not checked).
    pub quality: Option<QualityReport>,
}

/// A region left out of a mesh, as the document stores it.
#[derive(Debug, Clone, PartialEq)]
pub struct DroppedReport {
    /// `"island"` (removed) or `"hole"` (filled).
    pub kind: String,
    /// Its pixel count.
    pub pixel_area: u64,
    /// Its bounding box in image pixels.
    pub bbox: PixelRect,
}

/// A layer's mesh quality report as the document stores it (see [`MeshQuality`] for each
/// field's meaning; `minAngle` is in degrees, warnings are sentences). Read leniently: it
/// is informational, so unknown fields are skipped and missing ones are 0, false or empty.
#[derive(Debug, Clone, Default, PartialEq)]
#[allow(missing_docs)]
pub struct QualityReport {
    pub vertex_count: usize,
    pub triangle_count: usize,
    pub outline_vertex_count: usize,
    pub min_angle: f64,
    pub share_under_20_deg: f64,
    pub opaque_pixels_outside: u64,
    pub opaque_pixels_dropped: u64,
    pub transparent_pixels_inside: u64,
    pub iou: f64,
    pub outline_max_distance: f64,
    pub mask_loops: usize,
    pub mask_loops_kept: usize,
    pub mesh_loops: usize,
    pub dropped: Vec<DroppedReport>,
    pub min_edge_length: f64,
    pub edges_below_min_spacing: usize,
    pub refinement_complete: bool,
    pub warnings: Vec<String>,
}

impl From<&MeshQuality> for QualityReport {
    fn from(q: &MeshQuality) -> Self {
        Self {
            vertex_count: q.vertex_count,
            triangle_count: q.triangle_count,
            outline_vertex_count: q.outline_vertex_count,
            min_angle: q.min_angle_deg,
            share_under_20_deg: q.share_under_20_deg,
            opaque_pixels_outside: q.opaque_pixels_outside,
            opaque_pixels_dropped: q.opaque_pixels_dropped,
            transparent_pixels_inside: q.transparent_pixels_inside,
            iou: q.iou,
            outline_max_distance: q.outline_max_distance,
            mask_loops: q.mask_loops,
            mask_loops_kept: q.mask_loops_kept,
            mesh_loops: q.mesh_loops,
            dropped: q
                .dropped
                .iter()
                .map(|d| DroppedReport {
                    kind: match d.kind {
                        RegionKind::Island => "island".into(),
                        RegionKind::Hole => "hole".into(),
                    },
                    pixel_area: d.pixel_area,
                    bbox: d.bbox,
                })
                .collect(),
            min_edge_length: q.min_edge_length,
            edges_below_min_spacing: q.edges_below_min_spacing,
            refinement_complete: q.refinement_complete,
            warnings: q.warnings.iter().map(ToString::to_string).collect(),
        }
    }
}

/// The whole rig as a document.
#[derive(Debug, Clone, PartialEq)]
pub struct RigDocument {
    /// Always `"sprite-rig"`.
    pub format: String,
    /// Document version; this build reads version 1.
    pub version: u32,
    /// Canvas width in image pixels.
    pub width: u32,
    /// Canvas height in image pixels.
    pub height: u32,
    /// The images layers draw from.
    pub images: Vec<ImageEntry>,
    /// The skeleton, as skeleton JSON (`{"bones": [...]}`).
    pub skeleton: Skeleton,
    /// The layers.
    pub layers: Vec<Layer>,
    /// Animation clips.
    pub clips: Vec<Clip>,
    /// How vertices follow bones. Default `"linear"`.
    pub skinning: SkinMode,
    /// The options the rig was built with (meshing, weights), as given; kept for rebuilding.
    pub options: BTreeMap<String, json::Value>,
}

impl RigDocument {
    /// An empty document for a `width x height` canvas.
    ///
    /// # Errors
    /// [`DocumentError::Invalid`] if the empty skeleton is refused (it never is).
    pub fn new(width: u32, height: u32) -> Result<Self, DocumentError> {
        Ok(Self {
            format: FORMAT.to_owned(),
            version: VERSION,
            width,
            height,
            images: Vec::new(),
            skeleton: Skeleton::new(Vec::new()).map_err(|e| invalid("skeleton", e.to_string()))?,
            layers: Vec::new(),
            clips: Vec::new(),
            skinning: SkinMode::Linear,
            options: BTreeMap::new(),
        })
    }

    /// Parses and validates a document.
    ///
    /// # Errors
    /// [`DocumentError::Limit`] for text over [`MAX_DOCUMENT_BYTES`],
    /// [`DocumentError::Json`] for malformed JSON (with the path where it failed), or the
    /// first problem [`RigDocument::validate`] finds.
    pub fn from_json(json: &str) -> Result<Self, DocumentError> {
        let mut doc = Self::parse(json)?;
        doc.validate()?;
        doc.renormalize_weights();
        Ok(doc)
    }

    /// The document's JSON read, not validated.
    fn parse(json: &str) -> Result<Self, DocumentError> {
        if json.len() as u64 > MAX_DOCUMENT_BYTES {
            return Err(DocumentError::Limit(LimitError {
                limit: Limit::DocumentBytes,
                value: json.len() as u64,
                max: MAX_DOCUMENT_BYTES,
            }));
        }
        json::from_str(json).map_err(|e| match e.limit() {
            // Well-formed but over a limit (a skeleton of 1025 bones): `LIMIT`, as the
            // limits checked after parsing are.
            Some(limit) => DocumentError::Limit(*limit),
            None => DocumentError::Json {
                path: json_path_at(json, e.line(), e.column(), e.message()),
                message: e.to_string(),
            },
        })
    }

    /// [`RigDocument::from_json`], also giving back the decoded images
    /// ([`RigDocument::validate_keeping`]).
    pub(crate) fn from_json_keeping(
        json: &str,
    ) -> Result<(Self, Vec<Option<RgbaImage>>), DocumentError> {
        let mut doc = Self::parse(json)?;
        let pixels = doc.validate_keeping(true)?;
        doc.renormalize_weights();
        Ok((doc, pixels))
    }

    /// Scales each vertex's weights to sum to 1 where a document gave a sum off by more
    /// than 1e-6 (validation accepts 0.999 to 1.001, for weights written with a few
    /// digits by hand or by another tool): otherwise the rest pose would scale such a
    /// vertex towards the origin by up to 0.1%, 4 px at 4096 px. Weights this library
    /// wrote sum to 1 within a few f32 steps and are left alone, so save, load, save stays
    /// byte-identical.
    pub(crate) fn renormalize_weights(&mut self) {
        for layer in &mut self.layers {
            let Some(w) = layer.weights.as_mut() else {
                continue;
            };
            let k = (w.influences as usize).max(1);
            for values in w.values.chunks_exact_mut(k) {
                let sum: f32 = values.iter().sum();
                if (sum - 1.0).abs() > 1e-6 && sum > 0.0 {
                    values.iter_mut().for_each(|v| *v /= sum);
                }
            }
        }
    }

    /// Writes the document as compact JSON; byte-identical for equal documents.
    ///
    /// # Errors
    /// [`DocumentError::Invalid`] if the document does not validate (nothing is written
    /// for a document that could not be read back).
    pub fn to_json(&self) -> Result<String, DocumentError> {
        self.validate()?;
        Ok(json::to_string(self))
    }

    /// The meshing options stored under `options.mesh` (JS names, see
    /// [`MeshOptions`]'s JSON), or `None` when the document has none.
    ///
    /// # Errors
    /// [`DocumentError::Invalid`] at `options.mesh` when it is not a mesh options object.
    pub fn mesh_options(&self) -> Result<Option<MeshOptions>, DocumentError> {
        self.stored_options("mesh")
    }

    /// The weighting options stored under `options.weights` (JS names, see
    /// [`WeightOptions`]'s JSON), or `None` when the document has none.
    ///
    /// # Errors
    /// [`DocumentError::Invalid`] at `options.weights` when it is not a weight options object.
    pub fn weight_options(&self) -> Result<Option<WeightOptions>, DocumentError> {
        self.stored_options("weights")
    }

    /// Stores `options` under `options.mesh`, every field written.
    pub fn set_mesh_options(&mut self, options: &MeshOptions) {
        self.store_options("mesh", options);
    }

    /// Stores `options` under `options.weights` (all but the allowed bones, which each
    /// layer's `bones` holds).
    pub fn set_weight_options(&mut self, options: &WeightOptions) {
        self.store_options("weights", options);
    }

    fn stored_options<T: FromJson>(&self, key: &str) -> Result<Option<T>, DocumentError> {
        self.options
            .get(key)
            .map(|v| {
                json::from_str(&json::to_string(v))
                    .map_err(|e| invalid(format!("options.{key}"), e.message()))
            })
            .transpose()
    }

    fn store_options<T: ToJson>(&mut self, key: &str, options: &T) {
        // Our own compact JSON always reads back as a value.
        if let Ok(v) = json::from_str::<json::Value>(&json::to_string(options)) {
            self.options.insert(key.to_owned(), v);
        }
    }

    /// Checks everything a loaded document must satisfy; see `docs/FORMAT.md`.
    ///
    /// # Errors
    /// The first problem found, with its JSON path.
    pub fn validate(&self) -> Result<(), DocumentError> {
        self.validate_keeping(false).map(|_| ())
    }

    /// [`RigDocument::validate`], also giving back each image's decoded pixels when `keep`
    /// (`None` for an image with only a `uri`, and for every image when not `keep`, so a
    /// plain validation holds one decoded image at a time). A rig keeps them: decoding once
    /// here instead of again after validating (a document with an 8192² image decoded it
    /// three times on load).
    pub(crate) fn validate_keeping(
        &self,
        keep: bool,
    ) -> Result<Vec<Option<RgbaImage>>, DocumentError> {
        if self.format != FORMAT {
            return Err(invalid(
                "format",
                format!("expected \"{FORMAT}\", got \"{}\"", self.format),
            ));
        }
        // Their values too, not only their shape: a rig loaded with options it cannot use
        // would fail every later remesh, re-weighting and bone suggestion.
        if let Some(mesh) = self.mesh_options()? {
            mesh.validate()
                .map_err(|e| invalid("options.mesh", e.to_string()))?;
        }
        if let Some(weights) = self.weight_options()? {
            weights
                .check_values()
                .map_err(|e| invalid("options.weights", e.to_string()))?;
        }
        if self.version != VERSION {
            return Err(invalid(
                "version",
                format!(
                    "this build reads version {VERSION}, the document is version {}",
                    self.version
                ),
            ));
        }
        if self.width == 0 || self.height == 0 {
            return Err(invalid(
                "width",
                format!("canvas {}x{} is empty", self.width, self.height),
            ));
        }
        crate::limits::check_image_size(self.width, self.height).map_err(DocumentError::Limit)?;
        let mut image_names = HashSet::new();
        let mut pixels = Vec::with_capacity(self.images.len());
        for (i, image) in self.images.iter().enumerate() {
            let decoded = self.validate_image(i, image)?;
            pixels.push(decoded.filter(|_| keep));
            if !image_names.insert(image.name.as_str()) {
                return Err(invalid(
                    format!("images[{i}].name"),
                    format!("duplicate image name \"{}\"", image.name),
                ));
            }
        }
        let mut layer_names = HashSet::new();
        for (i, layer) in self.layers.iter().enumerate() {
            self.validate_layer(i, layer, &image_names)?;
            if !layer_names.insert(layer.name.as_str()) {
                return Err(invalid(
                    format!("layers[{i}].name"),
                    format!("duplicate layer name \"{}\"", layer.name),
                ));
            }
        }
        let mut clip_names = HashSet::new();
        for (i, clip) in self.clips.iter().enumerate() {
            clip.validate().map_err(|e| match e {
                crate::animation::AnimationError::Limit(l) => DocumentError::Limit(l),
                other => invalid(format!("clips[{i}]"), other.to_string()),
            })?;
            if !clip_names.insert(clip.name.as_str()) {
                return Err(invalid(
                    format!("clips[{i}].name"),
                    format!("duplicate clip name \"{}\"", clip.name),
                ));
            }
            if let Some(bone) = clip
                .bones
                .keys()
                .find(|b| self.skeleton.index_of(b).is_none())
            {
                return Err(invalid(
                    format!("clips[{i}].bones.{bone}"),
                    "no bone has this name",
                ));
            }
            for (k, key) in clip.draw_order.iter().enumerate() {
                if let Some(name) = key.order.iter().find(|n| !layer_names.contains(n.as_str())) {
                    return Err(invalid(
                        format!("clips[{i}].drawOrder[{k}]"),
                        format!("no layer is named \"{name}\""),
                    ));
                }
            }
        }
        Ok(pixels)
    }

    /// Checks image `i`; its decoded pixels when it embeds a PNG.
    fn validate_image(
        &self,
        i: usize,
        image: &ImageEntry,
    ) -> Result<Option<RgbaImage>, DocumentError> {
        let path = |field: &str| format!("images[{i}].{field}");
        if image.name.is_empty() {
            return Err(invalid(path("name"), "image name is empty"));
        }
        if image.png.is_none() && image.uri.is_none() {
            return Err(invalid(
                path("png"),
                "image has neither embedded png nor uri",
            ));
        }
        crate::limits::check_image_size(image.width, image.height).map_err(DocumentError::Limit)?;
        if let Some(bytes) = image.png_bytes().map_err(|e| match e {
            DocumentError::Invalid { message, .. } => invalid(path("png"), message),
            other => other,
        })? {
            let decoded =
                RgbaImage::from_png(&bytes).map_err(|e| invalid(path("png"), e.to_string()))?;
            if (decoded.width(), decoded.height()) != (image.width, image.height) {
                return Err(invalid(
                    path("width"),
                    format!(
                        "says {}x{} but the PNG is {}x{}",
                        image.width,
                        image.height,
                        decoded.width(),
                        decoded.height()
                    ),
                ));
            }
            return Ok(Some(decoded));
        }
        Ok(None)
    }

    fn validate_layer(
        &self,
        i: usize,
        layer: &Layer,
        images: &HashSet<&str>,
    ) -> Result<(), DocumentError> {
        let path = |field: &str| format!("layers[{i}].{field}");
        if layer.name.is_empty() {
            return Err(invalid(path("name"), "layer name is empty"));
        }
        if let Some(image) = &layer.image {
            if !images.contains(image.as_str()) {
                return Err(invalid(
                    path("image"),
                    format!("no image is named \"{image}\""),
                ));
            }
        }
        if let Some(region) = layer.region {
            if region.width == 0 || region.height == 0 {
                return Err(invalid(path("region"), "region is empty"));
            }
        }
        if let Some(bones) = &layer.bones {
            for (b, name) in bones.iter().enumerate() {
                if self.skeleton.index_of(name).is_none() {
                    return Err(invalid(
                        format!("layers[{i}].bones[{b}]"),
                        format!("no bone is named \"{name}\""),
                    ));
                }
            }
        }
        let mesh = &layer.mesh;
        let mpath = |field: &str| format!("layers[{i}].mesh.{field}");
        if !mesh.vertices.len().is_multiple_of(2) {
            return Err(invalid(
                mpath("vertices"),
                format!("{} numbers is not 2 per vertex", mesh.vertices.len()),
            ));
        }
        let n = mesh.vertex_count();
        if n > MAX_VERTICES {
            return Err(DocumentError::Limit(LimitError {
                limit: Limit::Vertices,
                value: n as u64,
                max: MAX_VERTICES as u64,
            }));
        }
        if let Some(k) = mesh.vertices.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                format!("layers[{i}].mesh.vertices[{k}]"),
                "not a finite number",
            ));
        }
        if mesh.uvs.len() != mesh.vertices.len() {
            return Err(invalid(
                mpath("uvs"),
                format!(
                    "{} numbers for {n} vertices (expected {})",
                    mesh.uvs.len(),
                    2 * n
                ),
            ));
        }
        if let Some(k) = mesh.uvs.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                format!("layers[{i}].mesh.uvs[{k}]"),
                "not a finite number",
            ));
        }
        if !mesh.triangles.len().is_multiple_of(3) {
            return Err(invalid(
                mpath("triangles"),
                format!("{} indices is not 3 per triangle", mesh.triangles.len()),
            ));
        }
        crate::limits::check_count(
            Limit::Triangles,
            mesh.triangles.len() / 3,
            crate::limits::MAX_TRIANGLES,
        )
        .map_err(DocumentError::Limit)?;
        if let Some(k) = mesh.triangles.iter().position(|&t| t as usize >= n) {
            return Err(invalid(
                format!("layers[{i}].mesh.triangles[{k}]"),
                format!(
                    "index {} is out of range ({n} vertices)",
                    mesh.triangles.get(k).copied().unwrap_or(0)
                ),
            ));
        }
        for (l, lp) in mesh.loops.iter().enumerate() {
            if let Some(k) = lp.vertices.iter().position(|&v| v as usize >= n) {
                return Err(invalid(
                    format!("layers[{i}].mesh.loops[{l}].vertices[{k}]"),
                    format!("index out of range ({n} vertices)"),
                ));
            }
        }
        if let Some(w) = &layer.weights {
            self.validate_weights(i, w, n)?;
        }
        Ok(())
    }

    fn validate_weights(&self, i: usize, w: &WeightData, n: usize) -> Result<(), DocumentError> {
        let wpath = |field: &str| format!("layers[{i}].weights.{field}");
        let k = w.influences as usize;
        if !(1..=crate::skin::MAX_INFLUENCES).contains(&k) {
            return Err(invalid(
                wpath("influences"),
                format!("must be 1 to 8, got {k}"),
            ));
        }
        for (field, len) in [("bones", w.bones.len()), ("values", w.values.len())] {
            if len != n * k {
                return Err(invalid(
                    wpath(field),
                    format!(
                        "{len} entries for {n} vertices with {k} influences (expected {})",
                        n * k
                    ),
                ));
            }
        }
        let bone_count = self.skeleton.len();
        if let Some(j) = w.bones.iter().position(|&b| usize::from(b) >= bone_count) {
            return Err(invalid(
                format!("layers[{i}].weights.bones[{j}]"),
                format!("bone index out of range ({bone_count} bones)"),
            ));
        }
        if let Some(j) = w.values.iter().position(|v| !v.is_finite() || *v < 0.0) {
            return Err(invalid(
                format!("layers[{i}].weights.values[{j}]"),
                "weight is negative or not finite",
            ));
        }
        for (v, values) in w.values.chunks_exact(k).enumerate() {
            let sum: f32 = values.iter().sum();
            if (sum - 1.0).abs() > 1e-3 {
                return Err(invalid(
                    format!("layers[{i}].weights.values[{}]", v * k),
                    format!("weights of vertex {v} sum to {sum}, not 1"),
                ));
            }
        }
        Ok(())
    }
}

impl FromJson for ImageEntry {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct ImageEntry", {
            name: "name", png: "png", uri: "uri", width: "width", height: "height",
        });
        Ok(Self {
            name: r.required(name, "name")?,
            png: png.flatten(),
            uri: uri.flatten(),
            width: r.required(width, "width")?,
            height: r.required(height, "height")?,
        })
    }
}

impl ToJson for ImageEntry {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field_opt("png", &self.png)
                .field_opt("uri", &self.uri)
                .field("width", &self.width)
                .field("height", &self.height);
        });
    }
}

impl FromJson for MeshLoop {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct MeshLoop", { island: "island", hole: "hole", vertices: "vertices" });
        Ok(Self {
            island: r.required(island, "island")?,
            hole: r.required(hole, "hole")?,
            vertices: r.required(vertices, "vertices")?,
        })
    }
}

impl ToJson for MeshLoop {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("island", &self.island)
                .field("hole", &self.hole)
                .field("vertices", &self.vertices);
        });
    }
}

impl FromJson for MeshData {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct MeshData", {
            vertices: "vertices", uvs: "uvs", triangles: "triangles", loops: "loops",
        });
        let v: VertexNumbers = r.required(vertices, "vertices")?;
        let uv: VertexNumbers = r.required(uvs, "uvs")?;
        let t: TriangleIndices = r.required(triangles, "triangles")?;
        Ok(Self {
            vertices: v.0,
            uvs: uv.0,
            triangles: t.0,
            loops: loops.unwrap_or_default(),
        })
    }
}

/// A JSON array read with a cap of `per_item * max` elements, past which the rest is only
/// counted (read and dropped) and the whole refused as `ceil(count / per_item)` items over
/// `limit`: a document of 125 million vertex numbers took 1.5 GB before its vertex count
/// was checked, now no more than the limit's worth.
fn read_capped<T: FromJson>(
    r: &mut Reader<'_>,
    per_item: usize,
    max: usize,
    limit: Limit,
) -> Result<Vec<T>, JsonError> {
    let cap = per_item.saturating_mul(max);
    let mut out = Vec::new();
    let mut count = 0usize;
    r.array("a sequence", |r| {
        let value = T::from_json(r)?;
        if count < cap {
            out.push(value);
        }
        count += 1;
        Ok(())
    })?;
    if count > cap {
        let e = LimitError {
            limit,
            value: count.div_ceil(per_item.max(1)) as u64,
            max: max as u64,
        };
        return Err(r.limit_error(e.to_string(), e));
    }
    Ok(out)
}

/// A layer's `weights.bones` or `values`: at most 8 (the most influences) per vertex of
/// [`MAX_VERTICES`].
struct WeightNumbers<T>(Vec<T>);

impl<T: FromJson> FromJson for WeightNumbers<T> {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_capped(r, 8, MAX_VERTICES, Limit::Vertices).map(Self)
    }
}

/// A mesh's `vertices` or `uvs`: two numbers per vertex, at most [`MAX_VERTICES`] vertices.
struct VertexNumbers(Vec<f32>);

impl FromJson for VertexNumbers {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_capped(r, 2, MAX_VERTICES, Limit::Vertices).map(Self)
    }
}

/// A mesh's `triangles`: three indices per triangle, at most [`MAX_TRIANGLES`] triangles.
struct TriangleIndices(Vec<u32>);

impl FromJson for TriangleIndices {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_capped(r, 3, MAX_TRIANGLES, Limit::Triangles).map(Self)
    }
}

impl ToJson for MeshData {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("vertices", &self.vertices)
                .field("uvs", &self.uvs)
                .field("triangles", &self.triangles)
                .field_unless(self.loops.is_empty(), "loops", &self.loops);
        });
    }
}

impl FromJson for WeightData {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct WeightData", {
            influences: "influences", bones: "bones", values: "values",
        });
        // Capped at the most influences for the vertex limit while reading: `influences`
        // may come after the arrays, so their exact length is checked on validation.
        let b: WeightNumbers<u16> = r.required(bones, "bones")?;
        let v: WeightNumbers<f32> = r.required(values, "values")?;
        Ok(Self {
            influences: r.required(influences, "influences")?,
            bones: b.0,
            values: v.0,
        })
    }
}

impl ToJson for WeightData {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("influences", &self.influences)
                .field("bones", &self.bones)
                .field("values", &self.values);
        });
    }
}

impl FromJson for Layer {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct Layer", {
            name: "name", image: "image", region: "region", island: "island",
            island_rule: "islandRule", draw_order: "drawOrder", visible: "visible",
            bones: "bones", mesh: "mesh", weights: "weights", quality: "quality",
        });
        Ok(Self {
            name: r.required(name, "name")?,
            image: image.flatten(),
            region: region.flatten(),
            island: island.flatten(),
            island_rule: island_rule.flatten().unwrap_or_default(),
            draw_order: draw_order.unwrap_or_default(),
            visible: visible.unwrap_or(true),
            bones: bones.flatten(),
            mesh: r.required(mesh, "mesh")?,
            weights: weights.flatten(),
            quality: quality.flatten(),
        })
    }
}

impl ToJson for Layer {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("name", &self.name)
                .field_opt("image", &self.image)
                .field_opt("region", &self.region)
                .field_opt("island", &self.island)
                .field_unless(
                    self.island_rule == IslandRule::Joined,
                    "islandRule",
                    &self.island_rule,
                )
                .field("drawOrder", &self.draw_order)
                .field_unless(self.visible, "visible", &self.visible)
                .field_opt("bones", &self.bones)
                .field("mesh", &self.mesh)
                .field_opt("weights", &self.weights)
                .field_opt("quality", &self.quality);
        });
    }
}

impl FromJson for DroppedReport {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct DroppedReport", { kind: "kind", pixel_area: "pixelArea", bbox: "bbox" });
        Ok(Self {
            kind: r.required(kind, "kind")?,
            pixel_area: r.required(pixel_area, "pixelArea")?,
            bbox: r.required(bbox, "bbox")?,
        })
    }
}

impl ToJson for DroppedReport {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("kind", &self.kind)
                .field("pixelArea", &self.pixel_area)
                .field("bbox", &self.bbox);
        });
    }
}

impl FromJson for QualityReport {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        // Informational (docs/FORMAT.md: "not checked on load"): read leniently, so a report
        // another build wrote still loads. Unknown fields are skipped, and a missing or
        // unreadable one is 0, false or empty; it must still be JSON and an object.
        fn lenient<T: FromJson + Default>(r: &mut Reader<'_>) -> Result<T, JsonError> {
            let v = r.value_lenient()?;
            Ok(json::from_str(&json::to_string(&v)).unwrap_or_default())
        }
        let mut q = QualityReport::default();
        r.object("struct QualityReport", |r, key| {
            match key {
                "vertexCount" => q.vertex_count = lenient(r)?,
                "triangleCount" => q.triangle_count = lenient(r)?,
                "outlineVertexCount" => q.outline_vertex_count = lenient(r)?,
                "minAngle" => q.min_angle = lenient(r)?,
                "shareUnder20Deg" => q.share_under_20_deg = lenient(r)?,
                "opaquePixelsOutside" => q.opaque_pixels_outside = lenient(r)?,
                "opaquePixelsDropped" => q.opaque_pixels_dropped = lenient(r)?,
                "transparentPixelsInside" => q.transparent_pixels_inside = lenient(r)?,
                "iou" => q.iou = lenient(r)?,
                "outlineMaxDistance" => q.outline_max_distance = lenient(r)?,
                "maskLoops" => q.mask_loops = lenient(r)?,
                "maskLoopsKept" => q.mask_loops_kept = lenient(r)?,
                "meshLoops" => q.mesh_loops = lenient(r)?,
                "dropped" => q.dropped = lenient(r)?,
                "minEdgeLength" => q.min_edge_length = lenient(r)?,
                "edgesBelowMinSpacing" => q.edges_below_min_spacing = lenient(r)?,
                "refinementComplete" => q.refinement_complete = lenient(r)?,
                "warnings" => q.warnings = lenient(r)?,
                _ => {
                    r.value_lenient()?;
                }
            }
            Ok(())
        })?;
        Ok(q)
    }
}

impl ToJson for QualityReport {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("vertexCount", &self.vertex_count)
                .field("triangleCount", &self.triangle_count)
                .field("outlineVertexCount", &self.outline_vertex_count)
                .field("minAngle", &self.min_angle)
                .field("shareUnder20Deg", &self.share_under_20_deg)
                .field("opaquePixelsOutside", &self.opaque_pixels_outside)
                .field("opaquePixelsDropped", &self.opaque_pixels_dropped)
                .field("transparentPixelsInside", &self.transparent_pixels_inside)
                .field("iou", &self.iou)
                .field("outlineMaxDistance", &self.outline_max_distance)
                .field("maskLoops", &self.mask_loops)
                .field("maskLoopsKept", &self.mask_loops_kept)
                .field("meshLoops", &self.mesh_loops)
                .field("dropped", &self.dropped)
                .field("minEdgeLength", &self.min_edge_length)
                .field("edgesBelowMinSpacing", &self.edges_below_min_spacing)
                .field("refinementComplete", &self.refinement_complete)
                .field("warnings", &self.warnings);
        });
    }
}

impl FromJson for RigDocument {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct RigDocument", {
            format: "format", version: "version", width: "width", height: "height",
            images: "images", skeleton: "skeleton", layers: "layers", clips: "clips",
            skinning: "skinning", options: "options",
        });
        Ok(Self {
            format: r.required(format, "format")?,
            version: r.required(version, "version")?,
            width: r.required(width, "width")?,
            height: r.required(height, "height")?,
            images: images.unwrap_or_default(),
            skeleton: r.required(skeleton, "skeleton")?,
            layers: layers.unwrap_or_default(),
            clips: clips.unwrap_or_default(),
            skinning: skinning.unwrap_or_default(),
            options: options.unwrap_or_default(),
        })
    }
}

impl ToJson for RigDocument {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("format", &self.format)
                .field("version", &self.version)
                .field("width", &self.width)
                .field("height", &self.height)
                .field_unless(self.images.is_empty(), "images", &self.images)
                .field("skeleton", &self.skeleton)
                .field("layers", &self.layers)
                .field_unless(self.clips.is_empty(), "clips", &self.clips)
                .field("skinning", &self.skinning)
                .field_unless(self.options.is_empty(), "options", &self.options);
        });
    }
}

/// The JSON path (`layers[0].mesh.triangles[3]`) of the value at 1-based `line` and
/// `column` of `json`, found by scanning the text up to there: what the reader's position means
/// to a person. `.` for the top level. The reader's `message` says what the position is:
/// a missing field is found at its object's end, so the path is the object's own; an
/// unknown or repeated field at its key, so the path ends in that key.
fn json_path_at(json: &str, line: usize, column: usize, message: &str) -> String {
    enum Frame {
        Object(Option<String>),
        Array(usize),
    }
    let mut stack: Vec<Frame> = Vec::new();
    let (mut l, mut c) = (1usize, 0usize);
    let mut chars = json.chars().peekable();
    let mut pending_key: Option<String> = None;
    while let Some(ch) = chars.next() {
        if ch == '\n' {
            l += 1;
            c = 0;
        } else {
            c += 1;
        }
        if l > line || (l == line && c >= column) {
            break;
        }
        match ch {
            '{' => stack.push(Frame::Object(None)),
            '[' => stack.push(Frame::Array(0)),
            '}' | ']' => {
                stack.pop();
            }
            ',' => {
                if let Some(Frame::Array(i)) = stack.last_mut() {
                    *i += 1;
                }
            }
            ':' => {
                if let (Some(Frame::Object(key)), Some(k)) = (stack.last_mut(), pending_key.take())
                {
                    *key = Some(k);
                }
            }
            '"' => {
                let mut text = String::new();
                while let Some(sc) = chars.next() {
                    c += 1;
                    match sc {
                        '\\' => {
                            chars.next();
                            c += 1;
                        }
                        '"' => break,
                        other => text.push(other),
                    }
                }
                if matches!(stack.last(), Some(Frame::Object(_))) {
                    pending_key = Some(text);
                }
            }
            _ => {}
        }
    }
    if let Some(Frame::Object(key)) = stack.last_mut() {
        if message.starts_with("missing field") {
            *key = None;
        } else if message.starts_with("unknown field") || message.starts_with("duplicate") {
            if let Some(k) = pending_key {
                *key = Some(k);
            }
        }
    }
    let mut path = String::new();
    for frame in &stack {
        match frame {
            Frame::Object(Some(key)) => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(key);
            }
            Frame::Object(None) => {}
            Frame::Array(i) => path.push_str(&format!("[{i}]")),
        }
    }
    if path.is_empty() {
        ".".into()
    } else {
        path
    }
}
