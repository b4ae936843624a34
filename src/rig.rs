//! The rig: the pipeline from image to skinned vertices, and the state the JS API and the
//! editor work on.
//!
//! A [`Rig`] owns a [`RigDocument`] (what is saved) plus what is derived from it and costly
//! to rebuild: decoded images, per-layer masks and mesh quality reports. Every operation
//! that can fail validates first and changes nothing on error, so a failed call leaves the
//! previous state intact.
//!
//! ```
//! use sprite_rig::rig::Rig;
//! use sprite_rig::mesh::MeshOptions;
//! use sprite_rig::skin::Pose;
//! use sprite_rig::{Skeleton, WeightOptions};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A 64x16 opaque bar.
//! let rgba: Vec<u8> = (0..64 * 16).flat_map(|_| [200, 100, 50, 255]).collect();
//! let mut rig = Rig::from_rgba(64, 16, rgba, &MeshOptions::default())?;
//! rig.set_skeleton(Skeleton::from_json(
//!     r#"{"bones": [{"name": "a", "head": [2, 8], "tail": [32, 8]},
//!                   {"name": "b", "parent": "a", "head": [32, 8], "tail": [62, 8]}]}"#)?)?;
//! rig.compute_weights(&WeightOptions::default())?;
//! let posed = rig.skin(&Pose::from_json(r#"{"bones": {"b": {"rotate": 90}}}"#)?)?;
//! assert_eq!(posed[0].len(), rig.document().layers[0].mesh.vertices.len());
//! # Ok(())
//! # }
//! ```

use crate::animation::{Clip, Wrap};
use crate::autobones::{suggest_skeleton, SuggestError, SuggestOptions};
use crate::distance::{bone_distance_field, DistanceField, Metric};
use crate::document::{
    DocumentError, ImageEntry, IslandRule, Layer, MeshData, MeshLoop, QualityReport, RigDocument,
    WeightData,
};
use crate::mask::{Mask, MaskError, PixelRect, RgbaImage};
use crate::mesh::{build_mesh, Mesh, MeshError, MeshOptions, MeshQuality};
use crate::outline::{island_labels, legacy_island_labels, RingKind};
use crate::render::{scale_positions, Canvas, RenderError};
use crate::skeleton::{Skeleton, SkeletonError};
use crate::skin::{chain_ik, two_bone_ik, BoneTransform, IkError, IkOptions};
use crate::skin::{
    skin, Influences, Pose, PoseError, RestSkeleton, SkinError, SkinMatrices, SkinMode,
};
use crate::weights::{
    compute_weights_cached, recompute_with_locks, Brush, BrushOp, WeightCache, WeightError,
    WeightOptions, Weights,
};
use glam::Vec2;
use std::fmt;

/// Why a rig operation failed. The rig is unchanged.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RigError {
    /// The image could not be read or is too large.
    Image(MaskError),
    /// Meshing failed (bad options).
    Mesh(MeshError),
    /// The skeleton is invalid.
    Skeleton(SkeletonError),
    /// Weighting failed.
    Weights(WeightError),
    /// A pose does not fit the skeleton.
    Pose(PoseError),
    /// Skinning failed (weights do not fit the mesh).
    Skin(SkinError),
    /// A document could not be read or written.
    Document(DocumentError),
    /// Rendering failed (canvas too large).
    Render(RenderError),
    /// An IK request could not be solved.
    Ik(IkError),
    /// A layer index, clip name or similar does not exist.
    NotFound(String),
    /// The request conflicts with the rig: a name already used, or a skeleton that drops
    /// a bone a clip or layer still needs.
    Invalid(String),
    /// No skeleton could be suggested (bad options, nothing opaque enough).
    Suggest(SuggestError),
}

impl fmt::Display for RigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RigError::Image(e) => write!(f, "{e}"),
            RigError::Mesh(e) => write!(f, "{e}"),
            RigError::Skeleton(e) => write!(f, "{e}"),
            RigError::Weights(e) => write!(f, "{e}"),
            RigError::Pose(e) => write!(f, "{e}"),
            RigError::Skin(e) => write!(f, "{e}"),
            RigError::Document(e) => write!(f, "{e}"),
            RigError::Render(e) => write!(f, "{e}"),
            RigError::Ik(e) => write!(f, "{e}"),
            RigError::NotFound(what) | RigError::Invalid(what) => write!(f, "{what}"),
            RigError::Suggest(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RigError {}

macro_rules! from_error {
    ($($source:ty => $variant:ident),*) => {
        $(impl From<$source> for RigError {
            fn from(e: $source) -> Self {
                RigError::$variant(e)
            }
        })*
    };
}
from_error!(MaskError => Image, MeshError => Mesh, SkeletonError => Skeleton, WeightError => Weights,
    PoseError => Pose, SkinError => Skin, DocumentError => Document, RenderError => Render, IkError => Ik,
    SuggestError => Suggest);

/// A rig being built or played: the document plus derived state.
#[derive(Debug, Clone)]
pub struct Rig {
    doc: RigDocument,
    /// Decoded pixels of `doc.images`, same order (`None` for an image only referenced).
    pixels: Vec<Option<RgbaImage>>,
    /// Per layer: the unreachable vertices of its last weighting.
    unreachable: Vec<Vec<u32>>,
    rest: RestSkeleton,
    mesh_options: MeshOptions,
    /// The options of the last weighting (also in the document's `options.weights`).
    weight_options: Option<WeightOptions>,
    /// Bones whose weights re-weighting keeps ([`Rig::set_locked_bones`]).
    locked: Vec<String>,
    /// The propagation behind the last weighting, for moving one bone fast.
    caches: Caches,
}

/// Per layer, the [`WeightCache`] of the last [`Rig::compute_weights`], with the skeleton,
/// options and weights it produced: valid only while the document still has exactly those
/// (any other edit makes [`Rig::move_bone`] fall back to a full weighting). Derived state:
/// a clone of the rig starts without it.
#[derive(Default)]
struct Caches {
    layers: Vec<Option<WeightCache>>,
    skeleton: Option<Skeleton>,
    weights: Vec<Option<WeightData>>,
}

impl Clone for Caches {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl fmt::Debug for Caches {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Caches")
            .field("layers", &self.layers.len())
            .finish_non_exhaustive()
    }
}

/// What part of an image a layer uses.
#[derive(Debug, Clone, Copy, Default)]
struct Part {
    region: Option<PixelRect>,
    island: Option<u32>,
    island_rule: IslandRule,
}

impl Part {
    fn of(layer: &Layer) -> Self {
        Self {
            region: layer.region,
            island: layer.island,
            island_rule: layer.island_rule,
        }
    }
}

/// Meshes the `part` of `image` and converts the mesh to document form. The options are
/// checked first, so a bad one (a threshold of 0 included) is a [`RigError::Mesh`], not an
/// error of the layer's mask.
fn mesh_image(
    image: &RgbaImage,
    part: Part,
    options: &MeshOptions,
) -> Result<(MeshData, MeshQuality), RigError> {
    options.validate()?;
    let threshold = options.threshold.unwrap_or(crate::DEFAULT_THRESHOLD);
    let mask = layer_mask(image, part, threshold)?;
    // An island meshed alone is measured for speck dropping as in the whole image: with the
    // islands it touches at cut corners (`MeshOptions::min_island_area`).
    let relaxed;
    let mut options = options;
    if let (Some(k), IslandRule::SolidCorners) = (part.island, part.island_rule) {
        if mask.opaque_count() < options.min_island_area {
            let whole = Part {
                island: None,
                ..part
            };
            let groups = crate::outline::corner_group_areas(
                &layer_mask(image, whole, threshold)?,
                threshold,
            );
            if groups
                .get(k as usize)
                .is_some_and(|&g| g >= options.min_island_area)
            {
                relaxed = options.clone().with_min_island_area(0);
                options = &relaxed;
            }
        }
    }
    let mesh = build_mesh(&mask, options)?;
    Ok((mesh_data(&mesh), mesh.quality().clone()))
}

fn mesh_data(mesh: &Mesh) -> MeshData {
    MeshData {
        vertices: mesh.positions_px_f32(),
        uvs: mesh.uvs_f32(),
        triangles: mesh.indices(),
        loops: mesh
            .boundary_loops()
            .iter()
            .map(|l| MeshLoop {
                island: u32::try_from(l.island).unwrap_or(u32::MAX),
                hole: l.kind == RingKind::Hole,
                vertices: l.vertices.clone(),
            })
            .collect(),
    }
}

/// The mask of `image`, with everything outside the part's region and island transparent.
fn layer_mask(image: &RgbaImage, part: Part, threshold: u8) -> Result<Mask, MaskError> {
    let mut alpha = image.alpha_channel();
    if let Some(r) = part.region {
        let w = image.width() as usize;
        for (i, a) in alpha.iter_mut().enumerate() {
            let (x, y) = ((i % w) as u32, (i / w) as u32);
            let inside = x >= r.x && x - r.x < r.width && y >= r.y && y - r.y < r.height;
            if !inside {
                *a = 0;
            }
        }
    }
    let mask = Mask::from_alpha(image.width(), image.height(), alpha, threshold)?;
    let Some(island) = part.island else {
        return Ok(mask);
    };
    // A document saved before the corner rule counted its islands with every corner joined.
    let (labels, _) = match part.island_rule {
        IslandRule::SolidCorners => island_labels(&mask, threshold),
        _ => legacy_island_labels(&mask, threshold),
    };
    let mut alpha = mask.alpha().to_vec();
    for (a, &label) in alpha.iter_mut().zip(&labels) {
        if label != island {
            *a = 0;
        }
    }
    Mask::from_alpha(image.width(), image.height(), alpha, threshold)
}

fn positions(mesh: &MeshData) -> Vec<Vec2> {
    mesh.vertices
        .chunks_exact(2)
        .map(|p| Vec2::new(p[0], p[1]))
        .collect()
}

fn triangles(mesh: &MeshData) -> Vec<[u32; 3]> {
    mesh.triangles
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect()
}

fn weight_data(w: &Weights) -> WeightData {
    WeightData {
        influences: u32::try_from(w.stride()).unwrap_or(1),
        bones: w.bones().to_vec(),
        values: w.values().to_vec(),
    }
}

impl Rig {
    /// A rig of one layer (`"sprite"`) meshed from straight-alpha RGBA8 pixels; the pixels
    /// are embedded in the document as a PNG.
    ///
    /// # Errors
    /// [`RigError::Image`] for bad sizes, [`RigError::Mesh`] for bad options.
    pub fn from_rgba(
        width: u32,
        height: u32,
        rgba: Vec<u8>,
        options: &MeshOptions,
    ) -> Result<Self, RigError> {
        let image = RgbaImage::from_rgba(width, height, rgba)?;
        let png = crate::render::encode_png(&image).map_err(|e| MaskError::Png {
            message: e.to_string(),
        })?;
        Self::from_image(image, &png, options)
    }

    /// A rig of one layer (`"sprite"`) meshed from PNG bytes, which the document embeds.
    ///
    /// # Errors
    /// [`RigError::Image`] for an unreadable or too large PNG, [`RigError::Mesh`].
    pub fn from_png(png: &[u8], options: &MeshOptions) -> Result<Self, RigError> {
        Self::from_image(RgbaImage::from_png(png)?, png, options)
    }

    fn from_image(image: RgbaImage, png: &[u8], options: &MeshOptions) -> Result<Self, RigError> {
        let (mesh, quality) = mesh_image(&image, Part::default(), options)?;
        let mut doc = RigDocument::new(image.width(), image.height())?;
        let entry = ImageEntry {
            name: "sprite".into(),
            png: Some(base64_encode(png)),
            uri: None,
            width: image.width(),
            height: image.height(),
        };
        doc.images.push(entry);
        doc.layers.push(Layer {
            name: "sprite".into(),
            image: Some("sprite".into()),
            region: None,
            island: None,
            island_rule: IslandRule::default(),
            draw_order: 0,
            visible: true,
            bones: None,
            mesh,
            weights: None,
            quality: Some(QualityReport::from(&quality)),
        });
        doc.set_mesh_options(options);
        let rest = RestSkeleton::from_skeleton(&doc.skeleton)?;
        Ok(Self {
            doc,
            pixels: vec![Some(image)],
            unreachable: vec![Vec::new()],
            rest,
            mesh_options: options.clone(),
            weight_options: None,
            locked: Vec::new(),
            caches: Caches::default(),
        })
    }

    /// Loads a rig document; images embedded in it are decoded.
    ///
    /// # Errors
    /// [`RigError::Document`] for any problem in the document (see [`RigDocument::from_json`]).
    pub fn from_json(json: &str) -> Result<Self, RigError> {
        let (doc, pixels) = RigDocument::from_json_keeping(json)?;
        Self::from_checked(doc, pixels)
    }

    /// Wraps a document after validating it.
    ///
    /// # Errors
    /// [`RigError::Document`] if it does not validate (an embedded PNG that cannot be
    /// decoded included).
    pub fn from_document(mut doc: RigDocument) -> Result<Self, RigError> {
        let pixels = doc.validate_keeping(true)?;
        // As `RigDocument::from_json` does, so what this rig saves loads back the same.
        doc.renormalize_weights();
        Self::from_checked(doc, pixels)
    }

    /// A rig of a validated document with its images decoded (each embedded PNG decoded
    /// once, by the validation).
    fn from_checked(
        mut doc: RigDocument,
        pixels: Vec<Option<RgbaImage>>,
    ) -> Result<Self, RigError> {
        let rest = RestSkeleton::from_skeleton(&doc.skeleton)?;
        let n = doc.layers.len();
        // The options the rig was built with, so remeshing, adding a layer and moving a
        // bone after loading go on as before saving.
        let mesh_options = doc.mesh_options()?.unwrap_or_default();
        let weight_options = doc.weight_options()?;
        // Written back in their own form, so a document that went through another JSON
        // writer (`1.0` printed as `1`) saves the same bytes as the original.
        if doc.options.contains_key("mesh") {
            doc.set_mesh_options(&mesh_options);
        }
        if let Some(w) = &weight_options {
            doc.set_weight_options(w);
        }
        Ok(Self {
            doc,
            pixels,
            unreachable: vec![Vec::new(); n],
            rest,
            mesh_options,
            weight_options,
            locked: Vec::new(),
            caches: Caches::default(),
        })
    }

    /// The rig document as JSON (byte-identical for equal rigs).
    ///
    /// # Errors
    /// [`RigError::Document`] (not expected: the rig keeps its document valid).
    pub fn to_json(&self) -> Result<String, RigError> {
        Ok(self.doc.to_json()?)
    }

    /// The document: layers with meshes and weights, skeleton, clips.
    #[must_use]
    pub fn document(&self) -> &RigDocument {
        &self.doc
    }

    /// The skeleton.
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.doc.skeleton
    }

    /// The quality report of layer `layer`'s meshing, if the document has one.
    #[must_use]
    pub fn quality(&self, layer: usize) -> Option<&QualityReport> {
        self.doc.layers.get(layer).and_then(|l| l.quality.as_ref())
    }

    /// Vertices of layer `layer` that no bone reached geodesically at the last weighting
    /// (none once its weights are dropped: by a remesh, new allowed bones or a new skeleton;
    /// none on a rig loaded from a document, which does not store them, until it is
    /// weighted again).
    #[must_use]
    pub fn unreachable_vertices(&self, layer: usize) -> &[u32] {
        self.unreachable.get(layer).map_or(&[], Vec::as_slice)
    }

    /// The options of the last meshing.
    #[must_use]
    pub fn mesh_options(&self) -> &MeshOptions {
        &self.mesh_options
    }

    fn layer_image(&self, layer: &Layer) -> Option<&RgbaImage> {
        let name = layer.image.as_deref()?;
        let index = self.doc.images.iter().position(|i| i.name == name)?;
        self.pixels.get(index)?.as_ref()
    }

    /// Re-meshes every layer with `options`. Weights are dropped (the
    /// vertices changed); call [`Rig::compute_weights`] again. A rig with layers split
    /// into islands ([`Rig::split_islands`]) keeps the threshold they were split at: a
    /// split layer is island `k` at that threshold, and another would count the islands
    /// differently (two islands joined by half-transparent pixels become one).
    ///
    /// Options without a threshold take the split threshold on such a rig (elsewhere the
    /// default, [`crate::DEFAULT_THRESHOLD`]).
    ///
    /// # Errors
    /// [`RigError::Mesh`] or [`RigError::Image`]; [`RigError::Invalid`] for another
    /// threshold on a rig with split layers; [`RigError::NotFound`] for a layer without
    /// pixels (no image, or an image given only by `uri`); the rig is then unchanged.
    pub fn remesh(&mut self, options: &MeshOptions) -> Result<(), RigError> {
        // Checked even when no layer has pixels to mesh: the options are kept.
        options.validate()?;
        let split = self.doc.layers.iter().any(|l| l.island.is_some());
        let kept;
        let options = match options.threshold {
            None if split => {
                kept = options.clone().with_threshold(self.threshold());
                &kept
            }
            _ => options,
        };
        let threshold = options.threshold.unwrap_or(crate::DEFAULT_THRESHOLD);
        if threshold != self.threshold() {
            if let Some(split) = self.doc.layers.iter().find(|l| l.island.is_some()) {
                return Err(RigError::Invalid(format!(
                    "layer \"{}\" is an island split at threshold {}, which another threshold \
                     ({threshold}) would count differently: keep the threshold, or undo the split",
                    split.name,
                    self.threshold()
                )));
            }
        }
        let mut meshed = Vec::with_capacity(self.doc.layers.len());
        for (i, layer) in self.doc.layers.iter().enumerate() {
            // Every layer or none: a layer whose image is only a `uri` cannot be meshed, and
            // remeshing the others would drop their weights for good, since weighting
            // refuses a rig with such a layer (`weighting_inputs`).
            let Some(image) = self.layer_image(layer) else {
                return Err(RigError::NotFound(format!(
                    "layer {i} (\"{}\") has no pixels to mesh (its image is only a uri)",
                    layer.name
                )));
            };
            meshed.push(mesh_image(image, Part::of(layer), options)?);
        }
        for (i, ((mesh, quality), layer)) in
            meshed.into_iter().zip(&mut self.doc.layers).enumerate()
        {
            layer.mesh = mesh;
            layer.weights = None;
            layer.quality = Some(QualityReport::from(&quality));
            // Indices into the old mesh, of weights that are gone.
            if let Some(u) = self.unreachable.get_mut(i) {
                u.clear();
            }
        }
        self.mesh_options = options.clone();
        self.doc.set_mesh_options(options);
        Ok(())
    }

    /// Replaces the skeleton. Weights are dropped (bone indices changed), unless only
    /// parents changed: the same bones in the same order, with the same ends and
    /// smoothness, weight the same (weights do not depend on the hierarchy), so a reparent
    /// keeps every weight, painted ones included. Refused when a clip or a layer's allowed
    /// bones name a bone the new skeleton lacks.
    ///
    /// # Errors
    /// [`RigError::Invalid`] naming the clip or layer; the rig is then unchanged.
    pub fn set_skeleton(&mut self, skeleton: Skeleton) -> Result<(), RigError> {
        for clip in &self.doc.clips {
            if let Some(bone) = clip.bones.keys().find(|b| skeleton.index_of(b).is_none()) {
                return Err(RigError::Invalid(format!(
                    "clip \"{}\" animates bone \"{bone}\", which the new skeleton does not have",
                    clip.name
                )));
            }
        }
        for layer in &self.doc.layers {
            if let Some(bone) = layer
                .bones
                .iter()
                .flatten()
                .find(|b| skeleton.index_of(b).is_none())
            {
                return Err(RigError::Invalid(format!(
                    "layer \"{}\" allows bone \"{bone}\", which the new skeleton does not have",
                    layer.name
                )));
            }
        }
        let rest = RestSkeleton::from_skeleton(&skeleton)?;
        let old = self.doc.skeleton.bones();
        let only_parents = old.len() == skeleton.bones().len()
            && old.iter().zip(skeleton.bones()).all(|(a, b)| {
                a.name == b.name
                    && a.head == b.head
                    && a.tail == b.tail
                    && a.smoothness == b.smoothness
            });
        self.rest = rest;
        self.locked.retain(|name| skeleton.index_of(name).is_some());
        if only_parents {
            // The weights, the unreachable vertices and the cache that moves a bone stay
            // valid: they describe the same bones.
            if self.caches.skeleton.as_ref() == Some(&self.doc.skeleton) {
                self.caches.skeleton = Some(skeleton.clone());
            }
        } else {
            for layer in &mut self.doc.layers {
                layer.weights = None;
            }
            for u in &mut self.unreachable {
                u.clear();
            }
        }
        self.doc.skeleton = skeleton;
        Ok(())
    }

    /// Computes every layer's weights from the geodesic distance to each bone it allows.
    /// Allowed bones given in `options` apply to the layers without a list of their own, and
    /// become that list (saved with the layer), so later re-weighting keeps them.
    ///
    /// # Errors
    /// [`RigError::Weights`] (no bones, bad options) or [`RigError::Image`]; the rig is then
    /// unchanged.
    pub fn compute_weights(&mut self, options: &WeightOptions) -> Result<(), RigError> {
        if !self.locked.is_empty() {
            return self.compute_weights_with_locks(options);
        }
        let threshold = self
            .mesh_options
            .threshold
            .unwrap_or(crate::DEFAULT_THRESHOLD);
        let mut results = Vec::with_capacity(self.doc.layers.len());
        for (i, layer) in self.doc.layers.iter().enumerate() {
            let (mask, layer_options) = self.weighting_inputs(i, layer, threshold, options)?;
            results.push(self.weigh_layer(layer, &mask, &layer_options, &[])?);
        }
        let mut caches = Caches {
            skeleton: Some(self.doc.skeleton.clone()),
            ..Caches::default()
        };
        self.remember_weight_options(options, None);
        for (i, (w, cache)) in results.into_iter().enumerate() {
            let data = weight_data(&w);
            caches.weights.push(Some(data.clone()));
            caches.layers.push(cache);
            if let Some(layer) = self.doc.layers.get_mut(i) {
                layer.weights = Some(data);
            }
            if let Some(u) = self.unreachable.get_mut(i) {
                *u = w.unreachable_vertices().to_vec();
            }
        }
        self.caches = caches;
        Ok(())
    }

    /// [`Rig::compute_weights`] for the layers listed in `layers` only: every other layer
    /// keeps its weights (painted ones included) and its list of vertices no bone reaches.
    /// Locked bones ([`Rig::set_locked_bones`]) keep their weights in the listed layers as
    /// in [`Rig::compute_weights`]. Allowed bones given in `options` become the list of each
    /// listed layer that has none. `options` become the rig's weight options (those
    /// [`Rig::move_bone`] re-weights with); the other layers keep the weights their own
    /// options made. A layer listed twice is weighted once; an empty list changes nothing.
    ///
    /// For an editor whose user changes one layer's bones, or adds a layer, while the
    /// others hold painted weights. Right after it, with the same options as the other
    /// layers' last weighting, [`Rig::move_bone`] still takes its fast path.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for a layer index past the last layer (naming it); otherwise
    /// as [`Rig::compute_weights`]. The rig is then unchanged.
    pub fn compute_layer_weights(
        &mut self,
        layers: &[usize],
        options: &WeightOptions,
    ) -> Result<(), RigError> {
        let mut chosen = vec![false; self.doc.layers.len()];
        for &i in layers {
            self.layer_at(i)?;
            if let Some(c) = chosen.get_mut(i) {
                *c = true;
            }
        }
        if !chosen.contains(&true) {
            return Ok(());
        }
        if !chosen.contains(&false) {
            return self.compute_weights(options);
        }
        let locked = self.locked_indices()?;
        let threshold = self
            .mesh_options
            .threshold
            .unwrap_or(crate::DEFAULT_THRESHOLD);
        let mut results = Vec::new();
        for (i, layer) in self.doc.layers.iter().enumerate() {
            if chosen.get(i) != Some(&true) {
                continue;
            }
            let (mask, layer_options) = self.weighting_inputs(i, layer, threshold, options)?;
            let (weights, cache) = self.weigh_layer(layer, &mask, &layer_options, &locked)?;
            results.push((i, weights, cache));
        }
        // The other layers' caches stay valid for moving a bone when they describe this
        // skeleton and were made with these options; otherwise they go (a move then
        // re-weights every layer, as after any other edit).
        let n = self.doc.layers.len();
        let stored = options.clone().with_allowed_bones(None);
        let keep_others = locked.is_empty()
            && self.caches.skeleton.as_ref() == Some(&self.doc.skeleton)
            && self.weight_options.as_ref() == Some(&stored);
        if !keep_others {
            self.caches = Caches {
                skeleton: locked.is_empty().then(|| self.doc.skeleton.clone()),
                ..Caches::default()
            };
        }
        self.caches.layers.resize_with(n, || None);
        self.caches.weights.resize(n, None);
        for (i, w, cache) in results {
            let data = weight_data(&w);
            if locked.is_empty() {
                if let Some(slot) = self.caches.layers.get_mut(i) {
                    *slot = cache;
                }
                if let Some(slot) = self.caches.weights.get_mut(i) {
                    *slot = Some(data.clone());
                }
            }
            if let Some(layer) = self.doc.layers.get_mut(i) {
                layer.weights = Some(data);
            }
            if let Some(u) = self.unreachable.get_mut(i) {
                *u = w.unreachable_vertices().to_vec();
            }
        }
        self.remember_weight_options(options, Some(&chosen));
        Ok(())
    }

    /// The skeleton indices of the locked bones.
    fn locked_indices(&self) -> Result<Vec<u16>, RigError> {
        self.locked
            .iter()
            .map(|name| {
                self.doc
                    .skeleton
                    .index_of(name)
                    .and_then(|i| u16::try_from(i).ok())
                    .ok_or_else(|| RigError::NotFound(format!("no bone named \"{name}\"")))
            })
            .collect()
    }

    /// Weights one layer from its `mask` and `options` ([`Rig::weighting_inputs`]): with
    /// `locked` bones and weights already there, those bones keep theirs
    /// ([`recompute_with_locks`], no cache); otherwise in full, with the cache that moves a
    /// bone.
    fn weigh_layer(
        &self,
        layer: &Layer,
        mask: &Mask,
        options: &WeightOptions,
        locked: &[u16],
    ) -> Result<(Weights, Option<WeightCache>), RigError> {
        let (vertices, triangles) = (positions(&layer.mesh), triangles(&layer.mesh));
        match &layer.weights {
            Some(data) if !locked.is_empty() => {
                let previous = Weights::from_parts(
                    usize::try_from(data.influences).unwrap_or(0),
                    self.doc.skeleton.len(),
                    data.bones.clone(),
                    data.values.clone(),
                )?;
                let weights = recompute_with_locks(
                    mask,
                    &self.doc.skeleton,
                    &vertices,
                    &triangles,
                    options,
                    &previous,
                    locked,
                )?;
                Ok((weights, None))
            }
            _ => {
                let (weights, cache) = compute_weights_cached(
                    mask,
                    &self.doc.skeleton,
                    &vertices,
                    &triangles,
                    options,
                )?;
                Ok((weights, cache))
            }
        }
    }

    /// The mask and options (with the layer's allowed bones) that weight layer `i`.
    fn weighting_inputs(
        &self,
        i: usize,
        layer: &Layer,
        threshold: u8,
        options: &WeightOptions,
    ) -> Result<(Mask, WeightOptions), RigError> {
        let Some(image) = self.layer_image(layer) else {
            return Err(RigError::NotFound(format!(
                "layer {i} (\"{}\") has no pixels to weight",
                layer.name
            )));
        };
        let mask = layer_mask(image, Part::of(layer), threshold)?;
        let mut layer_options = options.clone();
        if layer.bones.as_ref().is_some_and(Vec::is_empty) {
            // As `NoBones`, naming the layer: the weighting failed with no hint of which.
            return Err(RigError::Weights(crate::weights::WeightError::BadOption {
                option: "bones",
                message: format!(
                    "of layer {i} (\"{}\") list no bone: give it bones, or none for every bone",
                    layer.name
                ),
            }));
        }
        if let Some(names) = &layer.bones {
            let allowed = names
                .iter()
                .filter_map(|n| self.doc.skeleton.index_of(n))
                .filter_map(|i| u16::try_from(i).ok())
                .collect();
            layer_options = layer_options.with_allowed_bones(Some(allowed));
        }
        Ok((mask, layer_options))
    }

    /// Locks the weights of the bones named in `names` (replacing the last set): from now
    /// on [`Rig::compute_weights`] and [`Rig::move_bone`] keep their current weights at every
    /// vertex (painted ones included) and share the rest among the other bones
    /// ([`crate::weights::recompute_with_locks`]); brush strokes leave them alone when
    /// passed the same names. Locks are editing state, not saved in the document; a
    /// [`Rig::set_skeleton`] without a locked bone drops its lock.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for a name the skeleton lacks; the locks are then unchanged.
    pub fn set_locked_bones(&mut self, names: Vec<String>) -> Result<(), RigError> {
        if let Some(name) = names
            .iter()
            .find(|n| self.doc.skeleton.index_of(n).is_none())
        {
            return Err(RigError::NotFound(format!("no bone named \"{name}\"")));
        }
        self.locked = names;
        Ok(())
    }

    /// The bones whose weights re-weighting keeps ([`Rig::set_locked_bones`]).
    #[must_use]
    pub fn locked_bones(&self) -> &[String] {
        &self.locked
    }

    /// [`Rig::compute_weights`] keeping the weights of the locked bones (some, names
    /// checked by [`Rig::set_locked_bones`]): a layer without weights yet is weighted
    /// in full; a layer whose weights have another number of influences than `options` is
    /// refused (lock mismatch).
    fn compute_weights_with_locks(&mut self, options: &WeightOptions) -> Result<(), RigError> {
        let locked = self.locked_indices()?;
        let threshold = self
            .mesh_options
            .threshold
            .unwrap_or(crate::DEFAULT_THRESHOLD);
        let mut results = Vec::with_capacity(self.doc.layers.len());
        for (i, layer) in self.doc.layers.iter().enumerate() {
            let (mask, layer_options) = self.weighting_inputs(i, layer, threshold, options)?;
            results.push(self.weigh_layer(layer, &mask, &layer_options, &locked)?.0);
        }
        for (i, w) in results.iter().enumerate() {
            if let Some(layer) = self.doc.layers.get_mut(i) {
                layer.weights = Some(weight_data(w));
            }
            if let Some(u) = self.unreachable.get_mut(i) {
                *u = w.unreachable_vertices().to_vec();
            }
        }
        // The caches describe automatic weights only: moving a bone re-weights in full.
        self.caches = Caches::default();
        self.remember_weight_options(options, None);
        Ok(())
    }

    /// Keeps `options` for later re-weighting, in the rig and in the document. Allowed bones
    /// given in the options become the allowed-bone list of each layer that has none (the
    /// layers were just weighted with them), and are not kept in the options: the document
    /// saves allowed bones per layer only, so a loaded rig re-weights as this one does.
    /// With `only`, just the layers it marks were weighted, and only they take the list.
    fn remember_weight_options(&mut self, options: &WeightOptions, only: Option<&[bool]>) {
        if let Some(allowed) = &options.allowed_bones {
            let names: Vec<String> = allowed
                .iter()
                .filter_map(|&b| self.doc.skeleton.bone(usize::from(b)))
                .map(|b| b.name.clone())
                .collect();
            for (i, layer) in self.doc.layers.iter_mut().enumerate() {
                let weighted = only.is_none_or(|marks| marks.get(i) == Some(&true));
                if weighted && layer.bones.is_none() {
                    layer.bones = Some(names.clone());
                }
            }
        }
        let stored = options.clone().with_allowed_bones(None);
        self.doc.set_weight_options(&stored);
        self.weight_options = Some(stored);
    }

    /// Moves bone `name` to `head`-`tail` (image pixels) and re-weights. Right after
    /// [`Rig::compute_weights`] (geodesic mode, one smoothness for all bones) only what the
    /// bone changes is recomputed: its own distance field and the pixels and vertices where
    /// it was or becomes one of the `K` nearest; otherwise every layer is weighted again
    /// with the last options. Either way the result equals a full weighting. Without
    /// weights yet, only the skeleton changes.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for an unknown bone, [`RigError::Skeleton`] for non-finite
    /// points; weighting errors as [`Rig::compute_weights`]. The rig is then unchanged.
    pub fn move_bone(&mut self, name: &str, head: Vec2, tail: Vec2) -> Result<(), RigError> {
        let index = self
            .doc
            .skeleton
            .index_of(name)
            .ok_or_else(|| RigError::NotFound(format!("no bone named \"{name}\"")))?;
        let mut bones = self.doc.skeleton.bones().to_vec();
        if let Some(bone) = bones.get_mut(index) {
            bone.head = head;
            bone.tail = tail;
        }
        let skeleton = Skeleton::new(bones)?;
        let weighted = self.doc.layers.iter().any(|l| l.weights.is_some());
        let fresh = self.locked.is_empty()
            && self.caches.skeleton.as_ref() == Some(&self.doc.skeleton)
            && self.caches.layers.len() == self.doc.layers.len()
            && self.caches.layers.iter().all(Option::is_some)
            && self
                .caches
                .weights
                .iter()
                .zip(&self.doc.layers)
                .all(|(w, l)| w == &l.weights);
        let bone = u16::try_from(index).map_err(|_| RigError::NotFound(name.to_owned()))?;
        if fresh {
            let mut results = Vec::with_capacity(self.caches.layers.len());
            for cache in self.caches.layers.iter_mut().flatten() {
                results.push(cache.move_bone(bone, head, tail)?);
            }
            self.rest = RestSkeleton::from_skeleton(&skeleton)?;
            self.doc.skeleton = skeleton.clone();
            self.caches.skeleton = Some(skeleton);
            self.caches.weights.clear();
            for (i, w) in results.iter().enumerate() {
                let data = weight_data(w);
                self.caches.weights.push(Some(data.clone()));
                if let Some(layer) = self.doc.layers.get_mut(i) {
                    layer.weights = Some(data);
                }
                if let Some(u) = self.unreachable.get_mut(i) {
                    *u = w.unreachable_vertices().to_vec();
                }
            }
            return Ok(());
        }
        let options = self.weight_options.clone().unwrap_or_default();
        let mut next = self.clone();
        next.set_skeleton(skeleton)?;
        if weighted {
            if !self.locked.is_empty() {
                // The bones keep their indices: the current weights are what locks keep.
                for (layer, old) in next.doc.layers.iter_mut().zip(&self.doc.layers) {
                    layer.weights.clone_from(&old.weights);
                }
            }
            next.compute_weights(&options)?;
        }
        *self = next;
        Ok(())
    }

    /// Paints layer `layer`'s weights for bone `bone` with `brush` (image pixels): set,
    /// add, subtract or smooth, keeping every vertex's sum at 1; bones named in `locked`
    /// keep their weights. Returns how many vertices changed. The edit lives in the
    /// document's weights (a later [`Rig::compute_weights`] replaces it).
    ///
    /// # Errors
    /// [`RigError::NotFound`] for a missing layer or bone, or a layer with no weights yet;
    /// brush errors as [`RigError::Weights`]. The rig is then unchanged.
    pub fn paint_weights(
        &mut self,
        layer: usize,
        bone: &str,
        op: BrushOp,
        brush: &Brush,
        locked: &[String],
    ) -> Result<usize, RigError> {
        let bone_count = self.doc.skeleton.len();
        let find = |name: &str| {
            self.doc
                .skeleton
                .index_of(name)
                .and_then(|i| u16::try_from(i).ok())
                .ok_or_else(|| RigError::NotFound(format!("no bone named \"{name}\"")))
        };
        let target = find(bone)?;
        let locked = locked
            .iter()
            .map(|n| find(n))
            .collect::<Result<Vec<u16>, RigError>>()?;
        let l = self
            .doc
            .layers
            .get(layer)
            .ok_or_else(|| RigError::NotFound(format!("no layer {layer}")))?;
        let data = l.weights.as_ref().ok_or_else(|| {
            RigError::NotFound(format!(
                "layer {layer} (\"{}\") has no weights yet to paint",
                l.name
            ))
        })?;
        if locked.contains(&target) {
            return Err(RigError::Invalid(format!(
                "bone \"{bone}\" is locked: a locked bone's weights stay as they are"
            )));
        }
        if let Some(allowed) = &l.bones {
            if !allowed.iter().any(|b| b == bone) {
                return Err(RigError::Invalid(format!(
                    "bone \"{bone}\" may not influence layer {layer} (\"{}\"), whose bones are {}",
                    l.name,
                    allowed.join(", ")
                )));
            }
        }
        let mut weights = Weights::from_parts(
            usize::try_from(data.influences).unwrap_or(0),
            bone_count,
            data.bones.clone(),
            data.values.clone(),
        )?;
        let changed = weights.apply_brush(
            &positions(&l.mesh),
            &triangles(&l.mesh),
            target,
            op,
            brush,
            &locked,
        )?;
        if let Some(l) = self.doc.layers.get_mut(layer) {
            l.weights = Some(weight_data(&weights));
        }
        Ok(changed)
    }

    /// The geodesic distance field of bone `bone` over layer `layer`'s mask, image pixels
    /// (infinite where the bone cannot reach), for heat maps and checks.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for a missing layer, bone or layer image, and for distance
    /// errors (a mask with no opaque pixel), with the distance error's message.
    pub fn distance_field(
        &self,
        layer: usize,
        bone: &str,
        metric: Metric,
    ) -> Result<DistanceField, RigError> {
        let b = self
            .doc
            .skeleton
            .index_of(bone)
            .and_then(|i| self.doc.skeleton.bone(i))
            .ok_or_else(|| RigError::NotFound(format!("no bone is named \"{bone}\"")))?;
        let mask = self.mask_at(layer)?;
        bone_distance_field(&mask, b, metric).map_err(|e| RigError::NotFound(e.to_string()))
    }

    /// A skeleton suggested from the shape of the first layer's mask, at the rig's alpha
    /// threshold (see [`crate::autobones`]). The rig is not changed; pass the result to
    /// [`Rig::set_skeleton`].
    ///
    /// # Errors
    /// [`RigError::NotFound`] when the rig has no layer with pixels, [`RigError::Suggest`]
    /// for bad options or a mask with no island large enough.
    pub fn suggest_skeleton(&self, options: &SuggestOptions) -> Result<Skeleton, RigError> {
        let mask = self.mask_at(0)?;
        Ok(suggest_skeleton(&mask, options)?)
    }

    /// The alpha threshold of the rig's meshing (and so of its masks).
    fn threshold(&self) -> u8 {
        self.mesh_options
            .threshold
            .unwrap_or(crate::DEFAULT_THRESHOLD)
    }

    /// The mask of layer `layer`: its image, restricted to its region and island.
    fn mask_at(&self, layer: usize) -> Result<Mask, RigError> {
        let l = self.layer_at(layer)?;
        let image = self
            .layer_image(l)
            .ok_or_else(|| RigError::NotFound(format!("layer {layer} has no pixels")))?;
        Ok(layer_mask(image, Part::of(l), self.threshold())?)
    }

    fn layer_at(&self, layer: usize) -> Result<&Layer, RigError> {
        self.doc.layers.get(layer).ok_or_else(|| {
            RigError::NotFound(format!(
                "no layer {layer} (the rig has {})",
                self.doc.layers.len()
            ))
        })
    }

    /// Adds a layer meshed from another PNG (placed at the canvas origin), with the rig's
    /// mesh options. The PNG is embedded under the layer's name.
    ///
    /// # Errors
    /// [`RigError::Invalid`] when the name is empty or taken by a layer or image,
    /// [`RigError::Image`] or [`RigError::Mesh`]; the rig is then unchanged.
    pub fn add_layer_png(&mut self, name: &str, png: &[u8]) -> Result<usize, RigError> {
        if name.is_empty()
            || self.doc.layers.iter().any(|l| l.name == name)
            || self.doc.images.iter().any(|i| i.name == name)
        {
            return Err(RigError::Invalid(format!(
                "layer name \"{name}\" is empty or already used"
            )));
        }
        let image = RgbaImage::from_png(png)?;
        let (mesh, quality) = mesh_image(&image, Part::default(), &self.mesh_options)?;
        let draw_order = self
            .doc
            .layers
            .iter()
            .map(|l| l.draw_order)
            .max()
            .map_or(0, |d| d.saturating_add(1));
        self.doc.images.push(ImageEntry {
            name: name.to_owned(),
            png: Some(base64_encode(png)),
            uri: None,
            width: image.width(),
            height: image.height(),
        });
        self.pixels.push(Some(image));
        self.doc.layers.push(Layer {
            name: name.to_owned(),
            image: Some(name.to_owned()),
            region: None,
            island: None,
            island_rule: IslandRule::default(),
            draw_order,
            visible: true,
            bones: None,
            mesh,
            weights: None,
            quality: Some(QualityReport::from(&quality)),
        });
        self.unreachable.push(Vec::new());
        Ok(self.doc.layers.len() - 1)
    }

    /// Splits layer `layer` into one layer per island of its image that the mesh keeps
    /// (islands under `min_island_area` are left out, an island measured with those it
    /// touches at a corner the corner rule cuts, as in the whole image's mesh; named
    /// `name.1`, `name.2`, ... in
    /// raster order of each island's first pixel), each meshed on its own
    /// with the rig's mesh options, keeping the layer's region, draw order, visibility and
    /// allowed bones; in clips' draw-order keys the parts take the layer's place, in order.
    /// Weights are dropped. Returns the number of layers it became (1 when
    /// the layer has one island, and then nothing changes). A layer already split is one
    /// island, except one of a document saved before the corner rule
    /// ([`crate::document::IslandRule::Joined`]) whose island is several under that rule:
    /// it splits into those.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for a missing layer or one without pixels,
    /// [`RigError::Invalid`] for names already taken; [`RigError::Mesh`]; the rig is then unchanged.
    pub fn split_islands(&mut self, layer: usize) -> Result<usize, RigError> {
        let (labels, count) = island_labels(&self.mask_at(layer)?, self.threshold());
        let l = self.layer_at(layer)?;
        let image = self
            .layer_image(l)
            .ok_or_else(|| RigError::NotFound(format!("layer {layer} has no pixels")))?;
        if count <= 1 || (l.island.is_some() && l.island_rule != IslandRule::Joined) {
            return Ok(1);
        }
        let islands: Vec<u32> = if l.island.is_some() {
            // A layer of a document saved before the corner rule: its island, counted with
            // every corner joined, is now several. They are islands of the whole region.
            let whole = Part {
                island: None,
                ..Part::of(l)
            };
            let (all, _) = island_labels(
                &layer_mask(image, whole, self.threshold())?,
                self.threshold(),
            );
            let mut ks: Vec<u32> = labels
                .iter()
                .zip(&all)
                .filter(|&(&own, _)| own != u32::MAX)
                .map(|(_, &k)| k)
                .collect();
            crate::sort::sort_u32(&mut ks);
            ks.dedup();
            ks
        } else {
            (0..count).collect()
        };
        let mut meshed = Vec::with_capacity(islands.len());
        for k in islands {
            let part = Part {
                region: l.region,
                island: Some(k),
                island_rule: IslandRule::SolidCorners,
            };
            let (mesh, quality) = mesh_image(image, part, &self.mesh_options)?;
            // An island the mesh drops (under `min_island_area`) is no layer.
            if !mesh.triangles.is_empty() {
                meshed.push((k, mesh, quality));
            }
        }
        if meshed.len() <= 1 {
            return Ok(1);
        }
        let mut parts = Vec::with_capacity(meshed.len());
        for (n, (k, mesh, quality)) in meshed.into_iter().enumerate() {
            let name = format!("{}.{}", l.name, n + 1);
            if self.doc.layers.iter().any(|o| o.name == name) {
                return Err(RigError::Invalid(format!(
                    "layer name \"{name}\" is already used"
                )));
            }
            parts.push(Layer {
                name,
                island: Some(k),
                island_rule: IslandRule::SolidCorners,
                mesh,
                weights: None,
                quality: Some(QualityReport::from(&quality)),
                ..l.clone()
            });
        }
        let n = parts.len();
        // Clips' draw-order keys name layers: the split layer's place goes to its parts, in
        // order, so every key stays valid (and the document savable).
        let old_name = l.name.clone();
        let new_names: Vec<String> = parts.iter().map(|p| p.name.clone()).collect();
        for clip in &mut self.doc.clips {
            for key in &mut clip.draw_order {
                if key.order.contains(&old_name) {
                    key.order = key
                        .order
                        .iter()
                        .flat_map(|name| {
                            if *name == old_name {
                                new_names.clone()
                            } else {
                                vec![name.clone()]
                            }
                        })
                        .collect();
                }
            }
        }
        self.doc.layers.splice(layer..=layer, parts);
        self.unreachable
            .splice(layer..=layer, std::iter::repeat_with(Vec::new).take(n));
        // The caches stay in step with the layers (the new ones have none): only the
        // weights check of `move_bone` kept a cache from being paired with another layer.
        if layer < self.caches.layers.len() {
            self.caches
                .layers
                .splice(layer..=layer, std::iter::repeat_with(|| None).take(n));
        }
        if layer < self.caches.weights.len() {
            self.caches
                .weights
                .splice(layer..=layer, std::iter::repeat_with(|| None).take(n));
        }
        Ok(n)
    }

    /// Sets which bones may influence layer `layer` (`None` for all) and drops its weights.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for a missing layer or an unknown bone name. An empty list is
    /// kept, but weighting the rig is then refused, naming the layer, until it has bones.
    pub fn set_layer_bones(
        &mut self,
        layer: usize,
        bones: Option<Vec<String>>,
    ) -> Result<(), RigError> {
        self.layer_at(layer)?;
        if let Some(name) = bones
            .iter()
            .flatten()
            .find(|b| self.doc.skeleton.index_of(b).is_none())
        {
            return Err(RigError::NotFound(format!("no bone is named \"{name}\"")));
        }
        if let Some(l) = self.doc.layers.get_mut(layer) {
            l.bones = bones;
            l.weights = None;
        }
        if let Some(u) = self.unreachable.get_mut(layer) {
            u.clear();
        }
        Ok(())
    }

    /// Sets layer `layer`'s draw order (lower draws first) and visibility.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for a missing layer.
    pub fn set_layer_display(
        &mut self,
        layer: usize,
        draw_order: i32,
        visible: bool,
    ) -> Result<(), RigError> {
        self.layer_at(layer)?;
        if let Some(l) = self.doc.layers.get_mut(layer) {
            l.draw_order = draw_order;
            l.visible = visible;
        }
        Ok(())
    }

    /// Layer indices in drawing order (back to front): by draw order, ties in list order.
    #[must_use]
    pub fn draw_order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.doc.layers.len()).collect();
        crate::sort::sort_by_u32_key(&mut order, |&i| {
            crate::sort::i32_key(self.doc.layers.get(i).map_or(0, |l| l.draw_order))
        });
        order
    }

    /// Renders every visible layer under `pose`, back to front, at `scale` times the canvas
    /// size, with the software rasterizer (the same on every target).
    ///
    /// # Errors
    /// [`RigError::Pose`] for a bad pose, [`RigError::Render`] for a canvas over the limits
    /// or a scale that is not a positive finite number.
    pub fn render_pose(&self, pose: &Pose, scale: f32) -> Result<RgbaImage, RigError> {
        let mut canvas = self.canvas(scale)?;
        let posed = self.skin(pose)?;
        for i in self.draw_order() {
            let (Some(layer), Some(positions)) = (self.doc.layers.get(i), posed.get(i)) else {
                continue;
            };
            let Some(image) = self.layer_image(layer).filter(|_| layer.visible) else {
                continue;
            };
            let positions = scale_positions(positions, scale, [0.0, 0.0]);
            canvas.draw_textured_mesh(image, &positions, &layer.mesh.uvs, &layer.mesh.triangles)?;
        }
        Ok(canvas.into_image())
    }

    /// A contact sheet of the rig at rest, as PNG bytes: the first tile is every layer with its
    /// mesh wireframe and the bones; then one tile per bone with that bone's weights as a heat
    /// map over the sprite (dark blue 0, red 0.5, yellow 1), in skeleton order, left to right
    /// and top to bottom.
    ///
    /// # Errors
    /// [`RigError::Render`] when the sheet would exceed the image limits.
    pub fn render_preview(&self) -> Result<Vec<u8>, RigError> {
        let (w, h) = (self.doc.width, self.doc.height);
        let tiles = 1 + self.doc.skeleton.len();
        let columns = (tiles as f64).sqrt().ceil().max(1.0) as u32;
        let rows = (tiles as u32).div_ceil(columns);
        let mut sheet = Canvas::filled(
            w.saturating_mul(columns),
            h.saturating_mul(rows),
            [40, 42, 46, 255],
        )?;
        let order = self.draw_order();
        for tile in 0..tiles as u32 {
            let offset = [((tile % columns) * w) as f32, ((tile / columns) * h) as f32];
            for &i in &order {
                let Some(layer) = self.doc.layers.get(i).filter(|l| l.visible) else {
                    continue;
                };
                let Some(image) = self.layer_image(layer) else {
                    continue;
                };
                let positions = scale_positions(&layer.mesh.vertices, 1.0, offset);
                let (m, t) = (&layer.mesh, &layer.mesh.triangles);
                if tile == 0 {
                    sheet.draw_textured_mesh(image, &positions, &m.uvs, t)?;
                    sheet.draw_wireframe(&positions, t, 0.6, [79, 195, 247, 200])?;
                    continue;
                }
                let bone = (tile - 1) as u16;
                let heat: Vec<f32> = match &layer.weights {
                    Some(w) => {
                        let k = (w.influences as usize).max(1);
                        w.bones
                            .chunks_exact(k)
                            .zip(w.values.chunks_exact(k))
                            .map(|(b, v)| {
                                b.iter()
                                    .zip(v)
                                    .filter(|(b, _)| **b == bone)
                                    .map(|(_, v)| *v)
                                    .sum()
                            })
                            .collect()
                    }
                    None => vec![0.0; m.vertex_count()],
                };
                sheet.draw_heat_mesh(&positions, t, &heat, 1.0, Some((image, &m.uvs)))?;
            }
            let bones = self.doc.skeleton.bones();
            for (b, bone) in bones.iter().enumerate() {
                let selected = tile as usize == b + 1;
                if tile != 0 && !selected {
                    continue;
                }
                let at = |p: Vec2| [p.x + offset[0], p.y + offset[1]];
                let color = if selected {
                    [255, 255, 255, 255]
                } else {
                    [255, 255, 255, 220]
                };
                sheet.draw_line(at(bone.head), at(bone.tail), 2.0, color)?;
                sheet.draw_disc(at(bone.head), 3.0, color)?;
            }
        }
        Ok(sheet.to_png()?)
    }

    fn canvas(&self, scale: f32) -> Result<Canvas, RigError> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(RigError::Render(RenderError::BadParameter {
                what: "render scale",
                value: scale,
                expected: "a finite number above 0",
            }));
        }
        let size = |v: u32| (v as f32 * scale).round().max(1.0) as u32;
        Ok(Canvas::new(size(self.doc.width), size(self.doc.height))?)
    }

    /// Sets how vertices follow bones.
    pub fn set_skinning(&mut self, mode: SkinMode) {
        self.doc.skinning = mode;
    }

    /// Adds a clip, replacing one of the same name.
    ///
    /// # Errors
    /// [`RigError::Document`] when it animates a bone or layer the rig lacks (the path and
    /// name in the message) or the document would be invalid with it otherwise; the rig is
    /// then unchanged.
    pub fn set_clip(&mut self, clip: Clip) -> Result<(), RigError> {
        let mut candidate = self.doc.clone();
        candidate.clips.retain(|c| c.name != clip.name);
        candidate.clips.push(clip);
        candidate.validate()?;
        self.doc.clips = candidate.clips;
        Ok(())
    }

    /// The pose of clip `name` at `time` seconds.
    ///
    /// # Errors
    /// [`RigError::NotFound`] when there is no such clip.
    pub fn sample_clip(&self, name: &str, time: f32, wrap: Wrap) -> Result<Pose, RigError> {
        Ok(self.clip(name)?.sample(time, wrap))
    }

    /// The clip named `name`.
    ///
    /// # Errors
    /// [`RigError::NotFound`] when there is no such clip.
    pub fn clip(&self, name: &str) -> Result<&Clip, RigError> {
        self.doc
            .clips
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| RigError::NotFound(format!("no clip is named \"{name}\"")))
    }

    /// Layer indices in drawing order (back to front) at `time` seconds of clip `name`: the
    /// rig's own order ([`Rig::draw_order`]) with the clip's last draw-order key at or before
    /// that time applied (the layers it names take, in its order, the places they hold; the
    /// others keep theirs), as the Spine export plays it. Before the first key, or in a clip
    /// without draw-order keys, the rig's own order.
    ///
    /// # Errors
    /// [`RigError::NotFound`] when there is no such clip.
    pub fn clip_draw_order(
        &self,
        name: &str,
        time: f32,
        wrap: Wrap,
    ) -> Result<Vec<usize>, RigError> {
        let base = self.draw_order();
        let Some(key) = self.clip(name)?.draw_order_at(time, wrap) else {
            return Ok(base);
        };
        let names: Vec<&str> = base
            .iter()
            .map(|&i| self.doc.layers.get(i).map_or("", |l| l.name.as_str()))
            .collect();
        Ok(crate::animation::keyed_order(&names, key)
            .into_iter()
            .filter_map(|place| base.get(place).copied())
            .collect())
    }

    /// Skinning transforms (image pixels to image pixels) of every bone for `pose`.
    ///
    /// # Errors
    /// [`RigError::Pose`] when the pose names an unknown bone or has non-finite numbers.
    pub fn skin_transforms(&self, pose: &Pose) -> Result<Vec<glam::Affine2>, RigError> {
        let transforms = pose.transforms_for(&self.doc.skeleton)?;
        Ok(self.rest.skin_transforms(&transforms)?)
    }

    /// Pulls the end of the chain `bones` (names, from the chain's root to its end effector,
    /// whose tail reaches for `target` in image pixels) toward `target`, starting from `pose`,
    /// and returns the new pose. Two bones where the second is the first's child use the
    /// analytic two-bone solver (bend side and stretch from `options`); other chains use CCD.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for an unknown bone, [`RigError::Pose`] for a bad pose,
    /// [`RigError::Ik`] for bad numbers, an empty chain, a bone listed twice or after a bone
    /// it does not descend from, or a pose whose world transforms overflow.
    pub fn solve_ik(
        &self,
        pose: &Pose,
        bones: &[String],
        target: Vec2,
        options: &IkOptions,
    ) -> Result<Pose, RigError> {
        let skeleton = &self.doc.skeleton;
        let chain: Vec<usize> = bones
            .iter()
            .map(|n| {
                skeleton
                    .index_of(n)
                    .ok_or_else(|| RigError::NotFound(format!("no bone is named \"{n}\"")))
            })
            .collect::<Result<_, _>>()?;
        let mut transforms = pose.transforms_for(skeleton)?;
        match chain.as_slice() {
            [a, b] if skeleton.parent_of(*b) == Some(*a) => {
                two_bone_ik(&self.rest, &mut transforms, *a, *b, target, options)?;
            }
            _ => chain_ik(&self.rest, &mut transforms, &chain, target, options)?,
        }
        let mut out = pose.clone();
        for (i, t) in transforms.iter().enumerate() {
            if let Some(bone) = skeleton.bone(i) {
                if *t != BoneTransform::IDENTITY || out.bones.contains_key(&bone.name) {
                    out.bones.insert(bone.name.clone(), *t);
                }
            }
        }
        Ok(out)
    }

    /// Head and tail of every bone under `pose`, in image pixels, skeleton order.
    ///
    /// # Errors
    /// [`RigError::Pose`] when the pose names an unknown bone or has non-finite numbers.
    pub fn posed_bones(&self, pose: &Pose) -> Result<Vec<[Vec2; 2]>, RigError> {
        let transforms = pose.transforms_for(&self.doc.skeleton)?;
        let world = self.rest.world_pose(&transforms)?;
        let ends: Vec<[Vec2; 2]> = self
            .doc
            .skeleton
            .bones()
            .iter()
            .zip(&world)
            .map(|(b, w)| {
                [
                    w.translation,
                    w.transform_point2(Vec2::new((b.tail - b.head).length(), 0.0)),
                ]
            })
            .collect();
        // A finite world transform can still carry a long bone's tail past the float range.
        if let Some(bone) = ends
            .iter()
            .position(|[h, t]| !(h.is_finite() && t.is_finite()))
        {
            return Err(PoseError::WorldOverflow(bone).into());
        }
        Ok(ends)
    }

    /// Every layer's vertices under `pose`, `[x0, y0, ...]` in image pixels, with the rig's
    /// skinning mode. A layer without weights stays at rest.
    ///
    /// # Errors
    /// [`RigError::Pose`] for a bad pose, [`RigError::Skin`] for weights that do not fit.
    pub fn skin(&self, pose: &Pose) -> Result<Vec<Vec<f32>>, RigError> {
        let matrices = SkinMatrices::new(&self.skin_transforms(pose)?)?;
        self.doc
            .layers
            .iter()
            .enumerate()
            .map(|(i, layer)| self.skin_with(i, layer, &matrices))
            .collect()
    }

    /// Layer `layer`'s vertices under `pose`, as [`Rig::skin`] gives them, without skinning
    /// the other layers.
    ///
    /// # Errors
    /// [`RigError::NotFound`] for a missing layer, or as [`Rig::skin`].
    pub fn skin_layer(&self, pose: &Pose, layer: usize) -> Result<Vec<f32>, RigError> {
        let found = self.layer_at(layer)?;
        let matrices = SkinMatrices::new(&self.skin_transforms(pose)?)?;
        self.skin_with(layer, found, &matrices)
    }

    /// Layer `index`'s vertices skinned by `matrices`; [`PoseError::VertexOverflow`] when one
    /// leaves the float range (finite matrices can still carry a vertex there).
    fn skin_with(
        &self,
        index: usize,
        layer: &Layer,
        matrices: &SkinMatrices,
    ) -> Result<Vec<f32>, RigError> {
        let rest = &layer.mesh.vertices;
        let mut posed = rest.clone();
        if let Some(w) = &layer.weights {
            let influences =
                Influences::new(w.influences as usize, &w.bones, &w.values, matrices.len())?;
            skin(self.doc.skinning, rest, &influences, matrices, &mut posed)?;
            if let Some(vertex) = posed.iter().position(|v| !v.is_finite()) {
                return Err(PoseError::VertexOverflow {
                    layer: index,
                    vertex: vertex / 2,
                }
                .into());
            }
        }
        Ok(posed)
    }
}

fn base64_encode(bytes: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}
