//! Stage 5: per-vertex bone weights from geodesic distance.
//!
//! The mesh comes in as plain slices (vertex positions in image pixels and triangles as
//! vertex-index triples), so any mesh type plugs in. For every vertex and allowed bone
//! the geodesic distance `d` ([`crate::distance`]) gives `w = exp(-d / s)` with `s` the
//! bone's smoothness (or [`WeightOptions::smoothness`]); the `K` largest are kept
//! ([`WeightOptions::max_influences`]) except any below [`WeightOptions::epsilon`] times
//! the largest, normalized, those below `epsilon` dropped and the rest renormalized, so
//! every vertex's weights sum to 1 (within 1e-6) and none is negative or NaN. `epsilon` is
//! thus a share of the kept bones' total, not of every bone's: the pruned propagation
//! (below) never learns the farther bones' distances, and the straight-line metric and the
//! unreachable vertices' fallback follow the same rule. The exponentials are taken
//! relative to the vertex's smallest `d / s` (log space), so a vertex far from every bone
//! still normalizes exactly instead of dividing 0 by 0.
//!
//! **Lookup without jumping gaps.** A vertex reads the distance of a pixel on the side of
//! its own triangles: it is nudged 0.5 px toward the centroid of each incident triangle
//! and the opaque nudged pixel nearest to a bone is used (then the centroid pixels of its
//! triangles); never simply the nearest opaque pixel, which may belong to the neighbouring
//! leg one pixel away.
//!
//! **Vertices off the pixels.** A vertex with no opaque pixel on its triangles' side (on a
//! neck a pixel wide, or an outline vertex over a stair step, where its nudges and its
//! triangles' centres all fall on transparent pixels) takes the distances of the nearest
//! vertex, along mesh edges through such vertices, whose pixels a bone reaches, each plus
//! that path's length: the mesh lies inside the shape, so the path is one a bone could
//! take. A vertex on opaque pixels that no bone reaches is never given another's distances
//! this way, even where a mesh (a loaded one, say) spans a gap to reached vertices.
//!
//! **Unreachable vertices.** Any other vertex no bone reaches (an island without a bone)
//! falls back to the straight-line distance; such vertices are listed in
//! [`Weights::unreachable_vertices`] and grouped by mesh connectivity in
//! [`Weights::unreachable_islands`].
//!
//! **Cost.** All bones propagate in one Dijkstra that keeps, per pixel, only the bones
//! that can still matter: a bone stops spreading at a pixel where `K` bones of at least its
//! smoothness are already nearer, or one such bone is so much nearer that this bone's
//! weight is below `epsilon` of it (`d/s > d'/s' + ln(1/epsilon)`). Both conditions then
//! hold at every pixel behind it, so the pruning is exact (a test checks it against one
//! full field per bone); each pixel settles about `K` bones whatever their number. The
//! queue is a bucket queue (Dial's algorithm) whose buckets are no wider than the
//! smallest step, each radix-sorted by pixel (then by key within a pixel), which keeps the
//! order exact and the memory access local. With one smoothness for every bone (the usual
//! case) a dedicated loop runs with the step lengths in key units and three checks per
//! pixel header (last label pushed, bound, settled bits, in the order that refuses most
//! first) that refuse nine offers in ten; a pixel's `K + 1` label slots share one 32-byte
//! block, and a shorter path for the label last pushed at a pixel lowers its queue entry in
//! place instead of pushing a second one.
//! A label settled at a pixel whose neighbourhood is opaque (9 px around) spreads along
//! only the step it came by and the two neighbouring directions, 3 offers instead of 32: any
//! other step is longer than a route from the pixel before, so the result is the same to the
//! bit ([`crate::distance`]'s `Forward`; the chamfer pass does the same; with the Manhattan
//! metric only the step back is left out).
//! The cost is about `K` labels per pixel whatever the number of bones, each a little
//! dearer than one bone's pass per pixel: `bench/RESULTS.md` has the measured ratios.
//!
//! **Modes** ([`WeightMode`]): `Geodesic` is the rule above. `Smoothed` is geodesic bone
//! heat: per bone, the screened Poisson problem `(c L + M H) w = M H p` over the mesh,
//! where `p` is the geodesically nearest bone (by `d/s`, softened over about 1 px so ties
//! split evenly), `H = h(d) + c/s²` with `d` the vertex's geodesic distance to its nearest
//! bone, `s` that bone's smoothness, `h(d) = 1/d²` beyond a pixel and `max(c, 1)` within
//! one, `M` the lumped mass, `L` the cotangent Laplacian with negative weights clamped to 0
//! and `c` = [`WeightOptions::smoothing`], solved by conjugate gradients. (At `c = 1`, the
//! default, `H = 1/max(d, 1)² + 1/s²`, Baran and Popović's heat with a reach; the two ends
//! scale with `c` so a larger `c` widens joints without loosening the pin or the reach.)
//! Near a bone its weight is pinned to 1; in between, weights diffuse over a length
//! comparable to the distance to the bones, as in Blender's bone heat (Baran and
//! Popović 2007), but never much further than the smoothness (the `1/s²` term), so a
//! bone's influence still dies out exponentially along a long corridor. Diffusion runs along mesh edges only, so it does not bleed across
//! gaps; the solve keeps the partition of unity and (with non-negative edge weights) the
//! maximum principle. Its weights (over every bone) are then normalized, the `K` largest
//! kept, those below `epsilon` dropped and the rest renormalized.
//!
//! ```
//! use glam::Vec2;
//! use sprite_rig::{Bone, Mask, Skeleton, WeightOptions, weights::compute_weights};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A 20x4 opaque bar with a bone at each end, meshed as a strip of quads.
//! let mask = Mask::from_alpha(20, 4, vec![255; 80], 128)?;
//! let skeleton = Skeleton::new(vec![
//!     Bone::new("left", Vec2::new(1.0, 2.0), Vec2::new(4.0, 2.0)),
//!     Bone::new("right", Vec2::new(16.0, 2.0), Vec2::new(19.0, 2.0)),
//! ])?;
//! let mut vertices = Vec::new();
//! let mut triangles = Vec::new();
//! for i in 0..5u32 {
//!     vertices.push(Vec2::new(i as f32 * 4.5 + 0.5, 0.5));
//!     vertices.push(Vec2::new(i as f32 * 4.5 + 0.5, 3.5));
//!     if i > 0 {
//!         let (a, b, c, d) = (2 * i - 2, 2 * i - 1, 2 * i, 2 * i + 1);
//!         triangles.extend([[a, b, c], [b, d, c]]);
//!     }
//! }
//! let options = WeightOptions::default().with_smoothness(2.0);
//! let weights = compute_weights(&mask, &skeleton, &vertices, &triangles, &options)?;
//! let left = weights.weight(0, 0);
//! assert!(left > 0.99, "{left}");
//! let sum: f32 = weights.influences(4).map(|(_, w)| w).sum();
//! assert!((sum - 1.0).abs() < 1e-6);
//! assert!(weights.unreachable_vertices().is_empty());
//! # Ok(())
//! # }
//! ```

use crate::distance::{step_target, BucketQueue, Entry, Forward, Grid, Metric, Stencil};
use crate::limits::{LimitError, MAX_BONES};
use crate::mask::Mask;
use crate::skeleton::{segment_distance, Skeleton};
use glam::Vec2;
use std::collections::HashMap;
use std::fmt;

/// Largest number of influences per vertex ([`WeightOptions::max_influences`]).
pub const MAX_INFLUENCES: usize = 8;

/// Largest smoothness a weighting accepts, in pixels ([`WeightOptions::smoothness`] and
/// each bone's own; both must be above 0): with 1,000,000 px every weight is the same to
/// within 3% across the largest image. All bones propagate in one bucket queue whose
/// buckets are as narrow as the smallest step of the smoothest bone, and a bone of 1e20 px
/// beside bones of 2 px saturated the bucket numbers (distances off by tens of pixels).
pub const MAX_SMOOTHNESS: f32 = 1.0e6;

/// Largest [`WeightOptions::smoothing`]: by 1e6 the smoothed solve has converged (on a bent
/// arm, going from 1e5 to 1e6 moves no weight by more than 0.002), and past about 1e8 it
/// breaks down in `f32`.
pub const MAX_SMOOTHING: f32 = 1.0e6;

/// How weights are made from distances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum WeightMode {
    /// `exp(-d / s)` of the geodesic distance, normalized and truncated (the default).
    #[default]
    Geodesic,
    /// The geodesic weights smoothed over the mesh by a screened Poisson solve.
    Smoothed,
}

/// Options of [`compute_weights`]. Build with [`WeightOptions::default`] and the
/// `with_*` setters.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct WeightOptions {
    /// Falloff length in pixels for bones without their own smoothness, above 0 and at
    /// most [`MAX_SMOOTHNESS`] (as each bone's own). Default 16.
    pub smoothness: f32,
    /// Most bones influencing one vertex, `1..=8`. Default 4.
    pub max_influences: usize,
    /// Weights below this share of the kept bones' total are dropped, as are bones whose
    /// weight is below this times the largest (see the module docs), `0 <= epsilon < 0.5`.
    /// Default 1e-4.
    pub epsilon: f32,
    /// Distance metric. Default [`Metric::Chamfer`] (geodesic, within 1.3%).
    pub metric: Metric,
    /// Weighting mode. Default [`WeightMode::Geodesic`].
    pub mode: WeightMode,
    /// Diffusion strength `c` of [`WeightMode::Smoothed`] (bone heat's `1/c`), above 0 and
    /// at most [`MAX_SMOOTHING`]; larger spreads joints wider. Default 1.
    pub smoothing: f32,
    /// Bones allowed to influence the mesh (skeleton indices), or `None` for all.
    /// Default `None`. A layer that must move with its own bones only lists them here.
    pub allowed_bones: Option<Vec<u16>>,
}

impl Default for WeightOptions {
    fn default() -> Self {
        Self {
            smoothness: 16.0,
            max_influences: 4,
            epsilon: 1e-4,
            metric: Metric::Chamfer,
            mode: WeightMode::Geodesic,
            smoothing: 1.0,
            allowed_bones: None,
        }
    }
}

impl WeightOptions {
    /// Sets [`WeightOptions::smoothness`].
    #[must_use]
    pub fn with_smoothness(mut self, smoothness: f32) -> Self {
        self.smoothness = smoothness;
        self
    }

    /// Sets [`WeightOptions::max_influences`].
    #[must_use]
    pub fn with_max_influences(mut self, k: usize) -> Self {
        self.max_influences = k;
        self
    }

    /// Sets [`WeightOptions::epsilon`].
    #[must_use]
    pub fn with_epsilon(mut self, epsilon: f32) -> Self {
        self.epsilon = epsilon;
        self
    }

    /// Sets [`WeightOptions::metric`].
    #[must_use]
    pub fn with_metric(mut self, metric: Metric) -> Self {
        self.metric = metric;
        self
    }

    /// Sets [`WeightOptions::mode`].
    #[must_use]
    pub fn with_mode(mut self, mode: WeightMode) -> Self {
        self.mode = mode;
        self
    }

    /// Sets [`WeightOptions::smoothing`].
    #[must_use]
    pub fn with_smoothing(mut self, smoothing: f32) -> Self {
        self.smoothing = smoothing;
        self
    }

    /// Sets [`WeightOptions::allowed_bones`].
    #[must_use]
    pub fn with_allowed_bones(mut self, bones: Option<Vec<u16>>) -> Self {
        self.allowed_bones = bones;
        self
    }

    /// Every option's value but the allowed bones (which need the skeleton): what a
    /// document's stored `options.weights` must pass. A smoothness above
    /// [`MAX_SMOOTHNESS`] passes here (documents saved before that bound still load, their
    /// weights are valid); weighting with it again is refused.
    pub(crate) fn check_values(&self) -> Result<(), WeightError> {
        // Every bone index is below usize::MAX: only the values are checked.
        self.validate_with(usize::MAX, f32::MAX)
    }

    fn validate(&self, bone_count: usize) -> Result<(), WeightError> {
        self.validate_with(bone_count, MAX_SMOOTHNESS)
    }

    fn validate_with(&self, bone_count: usize, max_smoothness: f32) -> Result<(), WeightError> {
        let bad =
            |option: &'static str, message: String| Err(WeightError::BadOption { option, message });
        if !(self.smoothness > 0.0 && self.smoothness <= max_smoothness) {
            return bad(
                "smoothness",
                format!(
                    "must be above 0 and at most 1e6 px, got {}",
                    self.smoothness
                ),
            );
        }
        if !(1..=MAX_INFLUENCES).contains(&self.max_influences) {
            return bad(
                "influences",
                format!("must be 1 to {MAX_INFLUENCES}, got {}", self.max_influences),
            );
        }
        if !(self.epsilon >= 0.0 && self.epsilon < 0.5) {
            return bad(
                "epsilon",
                format!("must be at least 0 and below 0.5, got {}", self.epsilon),
            );
        }
        if !(self.smoothing > 0.0 && self.smoothing <= MAX_SMOOTHING) {
            return bad(
                "smoothing",
                format!("must be above 0 and at most 1e6, got {}", self.smoothing),
            );
        }
        if let Some(allowed) = &self.allowed_bones {
            if let Some(&b) = allowed.iter().find(|&&b| usize::from(b) >= bone_count) {
                return bad(
                    "allowed_bones",
                    format!("bone index {b} is out of range (the skeleton has {bone_count})"),
                );
            }
        }
        Ok(())
    }
}

/// Why weights could not be computed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum WeightError {
    /// An option is out of range.
    BadOption {
        /// The option's name: the JS and document name where there is one (`influences`
        /// for [`WeightOptions::max_influences`]), else the field's.
        option: &'static str,
        /// What is wrong.
        message: String,
    },
    /// No bone may influence the mesh (empty skeleton or empty allowed set).
    NoBones,
    /// A vertex position is NaN or infinite.
    NonFiniteVertex {
        /// The vertex index.
        index: usize,
    },
    /// A triangle names a vertex that does not exist.
    BadTriangle {
        /// The triangle index.
        index: usize,
    },
    /// Previous weights given for locking do not match the mesh or options.
    LockMismatch {
        /// What does not match.
        message: String,
    },
    /// A bone index given to an edit is out of range.
    UnknownBone {
        /// The bone index.
        bone: u16,
    },
    /// A brush parameter is not finite or out of range.
    BadBrush {
        /// What is wrong.
        message: String,
    },
    /// More bones than [`MAX_BONES`].
    Limit(LimitError),
}

impl fmt::Display for WeightError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WeightError::BadOption { option, message } => {
                write!(f, "weight option {option} {message}")
            }
            WeightError::NoBones => write!(f, "no bone may influence the mesh"),
            WeightError::NonFiniteVertex { index } => {
                write!(f, "vertex {index} has a non-finite position")
            }
            WeightError::BadTriangle { index } => {
                write!(f, "triangle {index} refers to a vertex that does not exist")
            }
            WeightError::LockMismatch { message } => {
                write!(f, "locked weights do not fit: {message}")
            }
            WeightError::UnknownBone { bone } => write!(f, "bone index {bone} is out of range"),
            WeightError::BadBrush { message } => write!(f, "bad brush: {message}"),
            WeightError::Limit(e) => write!(f, "too many bones: {e}"),
        }
    }
}

impl std::error::Error for WeightError {}

/// Per-vertex weights: up to `K` (bone, weight) pairs per vertex, heaviest first, in flat
/// arrays with stride `K` (unused slots hold bone 0 and weight 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    stride: usize,
    bone_count: usize,
    bones: Vec<u16>,
    values: Vec<f32>,
    counts: Vec<u8>,
    unreachable_vertices: Vec<u32>,
    unreachable_islands: Vec<Vec<u32>>,
}

impl Weights {
    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.counts.len()
    }

    /// `K`, the slots per vertex in [`Weights::bones`] and [`Weights::values`].
    #[must_use]
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Bone indices, `stride` per vertex.
    #[must_use]
    pub fn bones(&self) -> &[u16] {
        &self.bones
    }

    /// Weights, `stride` per vertex, matching [`Weights::bones`].
    #[must_use]
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// How many slots of each vertex are used.
    #[must_use]
    pub fn counts(&self) -> &[u8] {
        &self.counts
    }

    /// The (bone, weight) pairs of `vertex`, heaviest first (empty when out of range).
    pub fn influences(&self, vertex: usize) -> impl Iterator<Item = (u16, f32)> + '_ {
        let n = usize::from(self.counts.get(vertex).copied().unwrap_or(0));
        let start = vertex.saturating_mul(self.stride);
        let bones = self.bones.get(start..start + n).unwrap_or_default();
        let values = self.values.get(start..start + n).unwrap_or_default();
        bones.iter().copied().zip(values.iter().copied())
    }

    /// Weight of `bone` at `vertex` (0 when it has none).
    #[must_use]
    pub fn weight(&self, vertex: usize, bone: u16) -> f32 {
        self.influences(vertex)
            .find(|&(b, _)| b == bone)
            .map_or(0.0, |(_, w)| w)
    }

    /// Vertices no bone reaches geodesically; their weights use straight-line distance.
    #[must_use]
    pub fn unreachable_vertices(&self) -> &[u32] {
        &self.unreachable_vertices
    }

    /// The unreachable vertices grouped into mesh-connected islands.
    #[must_use]
    pub fn unreachable_islands(&self) -> &[Vec<u32>] {
        &self.unreachable_islands
    }

    fn set_vertex(&mut self, vertex: usize, list: &[(u16, f32)]) {
        let start = vertex * self.stride;
        let n = list.len().min(self.stride);
        for k in 0..self.stride {
            let (b, w) = list.get(k).copied().unwrap_or((0, 0.0));
            if let Some(slot) = self.bones.get_mut(start + k) {
                *slot = b;
            }
            if let Some(slot) = self.values.get_mut(start + k) {
                *slot = w;
            }
        }
        if let Some(c) = self.counts.get_mut(vertex) {
            *c = n as u8;
        }
    }

    /// Weights from flat arrays as [`Weights::bones`] and [`Weights::values`] give them
    /// (`stride` entries per vertex, for a skeleton of `bone_count` bones), for example
    /// read back from a rig document. Unused entries hold weight 0; wherever they are, a
    /// vertex's used entries are moved first (in their order, the unused ones after them
    /// as they were), so arrays already in that order come back byte for byte.
    ///
    /// # Errors
    /// [`WeightError::BadOption`] when the stride is not `1..=8` or the arrays do not fit
    /// it; [`WeightError::UnknownBone`] for a bone index out of range; [`WeightError::BadOption`]
    /// for a negative or non-finite weight.
    pub fn from_parts(
        stride: usize,
        bone_count: usize,
        bones: Vec<u16>,
        values: Vec<f32>,
    ) -> Result<Self, WeightError> {
        if !(1..=MAX_INFLUENCES).contains(&stride)
            || bones.len() != values.len()
            || !bones.len().is_multiple_of(stride)
        {
            return Err(WeightError::BadOption {
                option: "influences",
                message: format!(
                    "weights need 1..={MAX_INFLUENCES} entries per vertex and as many bones as values; got stride {stride}, {} bones, {} values",
                    bones.len(),
                    values.len()
                ),
            });
        }
        if let Some(&bone) = bones.iter().find(|&&b| usize::from(b) >= bone_count) {
            return Err(WeightError::UnknownBone { bone });
        }
        if let Some(w) = values.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
            return Err(WeightError::BadOption {
                option: "values",
                message: format!("weight {w} is not a finite number >= 0"),
            });
        }
        let (mut bones, mut values) = (bones, values);
        let mut counts = Vec::with_capacity(values.len() / stride);
        for (b, w) in bones
            .chunks_exact_mut(stride)
            .zip(values.chunks_exact_mut(stride))
        {
            // A stable partition, used entries first: `influences` reads the first `count`.
            let mut pairs = [(0u16, 0.0f32); MAX_INFLUENCES];
            let mut n = 0;
            for used in [true, false] {
                for (&bone, &weight) in b.iter().zip(w.iter()) {
                    if (weight > 0.0) == used {
                        if let Some(p) = pairs.get_mut(n) {
                            *p = (bone, weight);
                        }
                        n += 1;
                    }
                }
                if used {
                    counts.push(n as u8);
                }
            }
            for ((bone, weight), &(pb, pw)) in b.iter_mut().zip(w.iter_mut()).zip(&pairs) {
                *bone = pb;
                *weight = pw;
            }
        }
        Ok(Self {
            stride,
            bone_count,
            bones,
            values,
            counts,
            unreachable_vertices: Vec::new(),
            unreachable_islands: Vec::new(),
        })
    }

    fn from_lists(
        stride: usize,
        bone_count: usize,
        lists: &[Vec<(u16, f32)>],
        unreachable_vertices: Vec<u32>,
        unreachable_islands: Vec<Vec<u32>>,
    ) -> Self {
        let mut w = Self {
            stride,
            bone_count,
            bones: vec![0; lists.len() * stride],
            values: vec![0.0; lists.len() * stride],
            counts: vec![0; lists.len()],
            unreachable_vertices,
            unreachable_islands,
        };
        for (v, list) in lists.iter().enumerate() {
            w.set_vertex(v, list);
        }
        w
    }
}

/// Computes the weights of a mesh for a skeleton over a mask (see the module docs).
///
/// `vertices` are positions in image pixels, `triangles` index into them.
///
/// # Errors
/// [`WeightError::BadOption`], [`WeightError::NoBones`],
/// [`WeightError::NonFiniteVertex`], [`WeightError::BadTriangle`] or
/// [`WeightError::Limit`].
pub fn compute_weights(
    mask: &Mask,
    skeleton: &Skeleton,
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    options: &WeightOptions,
) -> Result<Weights, WeightError> {
    let allowed: Vec<u16> = match &options.allowed_bones {
        Some(a) => {
            let mut a = a.clone();
            crate::sort::sort_u16(&mut a);
            a.dedup();
            a
        }
        None => (0..skeleton.len().min(MAX_BONES) as u16).collect(),
    };
    compute_for_bones(mask, skeleton, vertices, triangles, options, &allowed, None)
}

/// [`compute_weights`], also returning what it propagated, so that moving one bone later
/// ([`WeightCache::move_bone`]) recomputes only what that bone changes. The cache is
/// `None` where the incremental path does not apply: straight-line metric, the smoothed
/// mode (its mesh solve couples every vertex), or bones of different smoothness.
///
/// # Errors
/// As [`compute_weights`].
pub fn compute_weights_cached(
    mask: &Mask,
    skeleton: &Skeleton,
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    options: &WeightOptions,
) -> Result<(Weights, Option<WeightCache>), WeightError> {
    let allowed: Vec<u16> = match &options.allowed_bones {
        Some(a) => {
            let mut a = a.clone();
            crate::sort::sort_u16(&mut a);
            a.dedup();
            a
        }
        None => (0..skeleton.len().min(MAX_BONES) as u16).collect(),
    };
    let mut kept = None;
    let weights = compute_for_bones(
        mask,
        skeleton,
        vertices,
        triangles,
        options,
        &allowed,
        Some(&mut kept),
    )?;
    let cache = kept
        .filter(|p: &Propagation| options.mode == WeightMode::Geodesic && p.is_uniform())
        .map(|prop| WeightCache {
            prop,
            options: options.clone(),
            vertices: vertices.to_vec(),
            triangles: triangles.to_vec(),
            incident: incident_triangles(vertices.len(), triangles),
            skeleton_len: skeleton.len(),
        });
    Ok((weights, cache))
}

/// The propagation behind a set of weights (from [`compute_weights_cached`]), to move one
/// bone and re-weight only the pixels and vertices it changes: the bone's labels are
/// removed, the pixels it held are refilled from their neighbours' labels and from the
/// other bones' seeds among them (other bones' distances never depend on it, only which
/// are kept), and it spreads again from its new place. The result equals a full
/// [`compute_weights`] with the moved skeleton (where two bones are exactly as far from a
/// pixel at the `K`-th place, either may be kept, as a full run would with its bones in
/// another order).
pub struct WeightCache {
    prop: Propagation,
    options: WeightOptions,
    vertices: Vec<Vec2>,
    triangles: Vec<[u32; 3]>,
    incident: Vec<Vec<u32>>,
    skeleton_len: usize,
}

impl fmt::Debug for WeightCache {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("WeightCache")
            .field("bones", &self.prop.bones.len())
            .field("vertices", &self.vertices.len())
            .finish_non_exhaustive()
    }
}

impl WeightCache {
    /// Moves skeleton bone `bone` to `head`-`tail` (image pixels) and returns the new
    /// weights. A bone the weights do not use (not allowed) changes nothing.
    ///
    /// # Errors
    /// [`WeightError::UnknownBone`] for a bone index out of range,
    /// [`WeightError::BadOption`] for a non-finite head or tail; the cache is then unchanged.
    pub fn move_bone(&mut self, bone: u16, head: Vec2, tail: Vec2) -> Result<Weights, WeightError> {
        if usize::from(bone) >= self.skeleton_len {
            return Err(WeightError::UnknownBone { bone });
        }
        if !(head.is_finite() && tail.is_finite()) {
            return Err(WeightError::BadOption {
                option: "bone",
                message: format!("head and tail must be finite, got {head} and {tail}"),
            });
        }
        if let Some(bi) = self.prop.bones.iter().position(|b| b.index == bone) {
            self.prop.move_bone(bi, head, tail);
        }
        let mut reached = vec![true; self.vertices.len()];
        let keys = self.prop.vertex_keys(
            &self.vertices,
            &self.triangles,
            &self.incident,
            &mut reached,
        );
        Ok(finish(
            keys,
            &reached,
            &self.prop.bones,
            &self.options,
            &self.vertices,
            &self.triangles,
            self.skeleton_len,
        ))
    }
}

/// Recomputes weights keeping the weights of `locked` bones exactly as in `previous`.
///
/// Semantics, per vertex: the locked bones keep their previous weights; the remaining
/// mass `1 - Σ locked` is shared among the unlocked allowed bones in proportion to their
/// freshly computed weights (computed as if the locked bones did not exist), using at
/// most `K - (number of locked bones present)` of them. When the locked weights already
/// sum to 1, or no unlocked bone reaches the vertex, the locked weights are rescaled to
/// sum to 1 (the only case where a locked weight changes). A vertex without locked bones
/// gets exactly the fresh weights; when every allowed bone is locked there are none, and
/// such a vertex keeps its previous weights (normalized), even on bones no longer allowed:
/// nothing may take their place.
///
/// # Errors
/// As [`compute_weights`] (checked first, also when every bone is locked), plus
/// [`WeightError::LockMismatch`] when `previous` has another
/// vertex count or stride, or when every allowed bone is locked and a vertex has no
/// previous weight at all (no bone may then give it one), and [`WeightError::UnknownBone`]
/// for a locked bone out of range.
pub fn recompute_with_locks(
    mask: &Mask,
    skeleton: &Skeleton,
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    options: &WeightOptions,
    previous: &Weights,
    locked: &[u16],
) -> Result<Weights, WeightError> {
    let base: Vec<u16> = match &options.allowed_bones {
        Some(a) => a.clone(),
        None => (0..skeleton.len().min(MAX_BONES) as u16).collect(),
    };
    // First, as compute_weights does: with every bone locked nothing else would check.
    check_inputs(skeleton, vertices, triangles, options, &base)?;
    if previous.vertex_count() != vertices.len() || previous.stride != options.max_influences {
        return Err(WeightError::LockMismatch {
            message: format!(
                "previous weights have {} vertices and stride {}, the mesh has {} vertices and K is {}",
                previous.vertex_count(),
                previous.stride,
                vertices.len(),
                options.max_influences
            ),
        });
    }
    // Kept as they are where every allowed bone is locked: weights of another skeleton
    // would come back naming bones it does not have.
    if previous.bone_count != skeleton.len() {
        return Err(WeightError::LockMismatch {
            message: format!(
                "previous weights are for {} bones, the skeleton has {}",
                previous.bone_count,
                skeleton.len()
            ),
        });
    }
    if let Some(&bone) = locked.iter().find(|&&b| usize::from(b) >= skeleton.len()) {
        return Err(WeightError::UnknownBone { bone });
    }
    let is_locked = |b: u16| locked.contains(&b);
    let mut unlocked: Vec<u16> = base.into_iter().filter(|&b| !is_locked(b)).collect();
    crate::sort::sort_u16(&mut unlocked);
    unlocked.dedup();
    let fresh = if unlocked.is_empty() {
        None
    } else {
        Some(compute_for_bones(
            mask, skeleton, vertices, triangles, options, &unlocked, None,
        )?)
    };
    let k = options.max_influences;
    let mut lists = Vec::with_capacity(vertices.len());
    for v in 0..vertices.len() {
        let mut list: Vec<(u16, f32)> = previous
            .influences(v)
            .filter(|&(b, w)| is_locked(b) && w > 0.0)
            .collect();
        let locked_sum: f32 = list.iter().map(|&(_, w)| w).sum();
        let room = k.saturating_sub(list.len());
        let remaining = 1.0 - locked_sum;
        let mut auto: Vec<(u16, f32)> = fresh
            .as_ref()
            .map(|f| f.influences(v).take(room).collect())
            .unwrap_or_default();
        let auto_sum: f32 = auto.iter().map(|&(_, w)| w).sum();
        if remaining > 1e-6 && auto_sum > 0.0 {
            for e in &mut auto {
                e.1 *= remaining / auto_sum;
            }
            list.extend(auto);
        } else if locked_sum > 0.0 {
            for e in &mut list {
                e.1 /= locked_sum;
            }
        } else if !auto.is_empty() {
            list = auto;
            normalize(&mut list);
        } else {
            // Every allowed bone is locked and none has weight here: keep what was.
            list = previous.influences(v).filter(|&(_, w)| w > 0.0).collect();
            normalize(&mut list);
            if list.is_empty() {
                return Err(WeightError::LockMismatch {
                    message: format!(
                        "vertex {v} has no weight, and every allowed bone is locked: unlock one to weight it"
                    ),
                });
            }
        }
        sort_desc(&mut list);
        lists.push(list);
    }
    let (unreachable, islands) = fresh
        .map(|f| (f.unreachable_vertices, f.unreachable_islands))
        .unwrap_or_default();
    Ok(Weights::from_lists(
        k,
        skeleton.len(),
        &lists,
        unreachable,
        islands,
    ))
}

fn sort_desc(list: &mut [(u16, f32)]) {
    crate::sort::sort_by(list, |a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
}

fn normalize(list: &mut [(u16, f32)]) {
    let sum: f32 = list.iter().map(|&(_, w)| w).sum();
    if sum > 0.0 {
        for e in list.iter_mut() {
            e.1 /= sum;
        }
    }
}

/// What [`compute_weights`] checks before weighting, in this order: the bone count, the
/// options, that `allowed` is not empty, the vertices and the triangles.
/// A smoothness a weighting takes: above 0, at most [`MAX_SMOOTHNESS`].
fn smoothness_ok(s: f32) -> bool {
    s > 0.0 && s <= MAX_SMOOTHNESS
}

fn check_inputs(
    skeleton: &Skeleton,
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    options: &WeightOptions,
    allowed: &[u16],
) -> Result<(), WeightError> {
    if skeleton.len() > MAX_BONES {
        return Err(WeightError::Limit(LimitError {
            limit: crate::limits::Limit::Bones,
            value: skeleton.len() as u64,
            max: MAX_BONES as u64,
        }));
    }
    options.validate(skeleton.len())?;
    if allowed.is_empty() {
        return Err(WeightError::NoBones);
    }
    // A bone's own smoothness, in the same range as the option's ([`MAX_SMOOTHNESS`]).
    for &b in allowed {
        if let Some(bone) = skeleton.bone(usize::from(b)) {
            if let Some(s) = bone.smoothness.filter(|&s| !smoothness_ok(s)) {
                return Err(WeightError::BadOption {
                    option: "smoothness",
                    message: format!(
                        "of bone \"{}\" must be above 0 and at most 1e6 px, got {s}",
                        bone.name
                    ),
                });
            }
        }
    }
    if let Some(index) = vertices.iter().position(|v| !v.is_finite()) {
        return Err(WeightError::NonFiniteVertex { index });
    }
    if let Some(index) = triangles
        .iter()
        .position(|t| t.iter().any(|&i| i as usize >= vertices.len()))
    {
        return Err(WeightError::BadTriangle { index });
    }
    Ok(())
}

/// The core: weights for the bones in `allowed` (sorted, unique, in range).
fn compute_for_bones(
    mask: &Mask,
    skeleton: &Skeleton,
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    options: &WeightOptions,
    allowed: &[u16],
    keep: Option<&mut Option<Propagation>>,
) -> Result<Weights, WeightError> {
    check_inputs(skeleton, vertices, triangles, options, allowed)?;
    let bones: Vec<LocalBone> = allowed
        .iter()
        .filter_map(|&b| {
            skeleton.bone(usize::from(b)).map(|bone| LocalBone {
                index: b,
                head: bone.head,
                tail: bone.tail,
                smoothness: bone.smoothness.unwrap_or(options.smoothness),
            })
        })
        .collect();
    let k = options.max_influences;
    let log_cut = log_cut(options.epsilon);

    // Scaled distances d/s per vertex, per local bone index: (local bone, key).
    let incident = incident_triangles(vertices.len(), triangles);
    let mut reached = vec![true; vertices.len()];
    let per_vertex: Vec<Vec<(u16, f32)>> = match options.metric {
        Metric::StraightLine => vertices.iter().map(|&v| straight_keys(&bones, v)).collect(),
        Metric::Manhattan | Metric::Chamfer => {
            let prop = Propagation::run(mask, options.metric, bones, k, log_cut);
            let keys = prop.vertex_keys(vertices, triangles, &incident, &mut reached);
            let weights = finish(
                keys,
                &reached,
                &prop.bones,
                options,
                vertices,
                triangles,
                skeleton.len(),
            );
            if let Some(slot) = keep {
                *slot = Some(prop);
            }
            return Ok(weights);
        }
    };
    Ok(finish(
        per_vertex,
        &reached,
        &bones,
        options,
        vertices,
        triangles,
        skeleton.len(),
    ))
}

/// Weights from each vertex's scaled distances `(local bone, d/s)`: the exponential rule,
/// the smoothed mode if asked, top-K, and the unreachable vertices and islands.
fn finish(
    per_vertex: Vec<Vec<(u16, f32)>>,
    reached: &[bool],
    bones: &[LocalBone],
    options: &WeightOptions,
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    skeleton_len: usize,
) -> Weights {
    let k = options.max_influences;
    let mut per_vertex = per_vertex;
    if options.mode == WeightMode::Geodesic {
        // The bones epsilon is applied among (see the module docs): what the pruned
        // propagation keeps at a pixel, and no more than that where it holds more (stale
        // labels in a moved cache, or bones of more smoothness) or every bone (straight
        // line, unreachable vertices).
        let log_cut = log_cut(options.epsilon);
        for keys in &mut per_vertex {
            nearest_within_cut(keys, k, log_cut);
        }
    }
    // Exponential rule in log space: w = exp(-(key - min key)).
    let full: Vec<Vec<(u16, f32)>> = per_vertex
        .iter()
        .map(|keys| {
            let min = keys.iter().map(|&(_, k)| k).fold(f32::INFINITY, f32::min);
            let mut list: Vec<(u16, f32)> = keys
                .iter()
                // key == min first: when every key is infinite, inf - inf is NaN and the
                // vertex would get no weight at all; the tied bones share it instead.
                .map(|&(b, key)| {
                    (
                        b,
                        if key == min {
                            1.0
                        } else {
                            (-(key - min)).exp()
                        },
                    )
                })
                .filter(|&(_, w)| w.is_finite() && w > 0.0)
                .collect();
            normalize(&mut list);
            list
        })
        .collect();

    let smoothed;
    let data: &[Vec<(u16, f32)>] = match options.mode {
        WeightMode::Geodesic => &full,
        WeightMode::Smoothed => {
            // Data term: the nearest bone (by d/s), softened over about 1 px so ties
            // split evenly; screening weight 1/d² of the distance to the nearest bone.
            let sharpness = options.smoothness;
            let mut nearest = Vec::with_capacity(per_vertex.len());
            let target: Vec<Vec<(u16, f32)>> = per_vertex
                .iter()
                .map(|keys| {
                    let min = keys.iter().map(|&(_, k)| k).fold(f32::INFINITY, f32::min);
                    // Distance and smoothness of the nearest bone.
                    let d_min = keys
                        .iter()
                        .filter_map(|&(b, k)| {
                            bones
                                .get(usize::from(b))
                                .map(|lb| (k * lb.smoothness, lb.smoothness))
                        })
                        .fold((f32::INFINITY, options.smoothness), |a, b| {
                            if b.0 < a.0 {
                                b
                            } else {
                                a
                            }
                        });
                    nearest.push(d_min);
                    let mut list: Vec<(u16, f32)> = keys
                        .iter()
                        .map(|&(b, key)| {
                            // As above: tied at the minimum (also both infinite) is weight 1.
                            let w = if key == min {
                                1.0
                            } else {
                                (-(key - min) * sharpness).exp()
                            };
                            (b, w)
                        })
                        .filter(|&(_, w)| w.is_finite() && w > 1e-6)
                        .collect();
                    normalize(&mut list);
                    list
                })
                .collect();
            smoothed = geodesic_envelope(
                smooth_over_mesh(
                    vertices,
                    triangles,
                    &target,
                    &nearest,
                    bones.len(),
                    options.smoothing,
                    options.epsilon,
                ),
                &full,
            );
            &smoothed
        }
    };
    let lists: Vec<Vec<(u16, f32)>> = data
        .iter()
        .map(|list| {
            let mut list: Vec<(u16, f32)> = list.clone();
            truncate(&mut list, k, options.epsilon);
            // Local indices to skeleton indices.
            list.iter()
                .filter_map(|&(b, w)| bones.get(usize::from(b)).map(|lb| (lb.index, w)))
                .collect()
        })
        .collect();

    let unreachable: Vec<u32> = reached
        .iter()
        .enumerate()
        .filter(|(_, &r)| !r)
        .map(|(i, _)| i as u32)
        .collect();
    let islands = islands_of(&unreachable, reached, triangles);
    Weights::from_lists(k, skeleton_len, &lists, unreachable, islands)
}

/// `ln(1/epsilon)`, the most a kept bone's `d/s` may exceed the nearest's (infinite for 0).
fn log_cut(epsilon: f32) -> f32 {
    if epsilon > 0.0 {
        (1.0 / epsilon).ln()
    } else {
        f32::INFINITY
    }
}

/// Keeps the `k` smallest of a vertex's scaled distances `(bone, d/s)`, without those at
/// or beyond the smallest plus `log_cut` (a weight below `epsilon` times the largest): the
/// labels the pruned propagation keeps at a pixel, by the same comparisons
/// ([`Fast::settle_fast`]). Sorted by distance, then bone.
fn nearest_within_cut(keys: &mut Vec<(u16, f32)>, k: usize, log_cut: f32) {
    crate::sort::sort_by(keys, |a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    if let Some(&(_, min)) = keys.first() {
        let bound = min + log_cut;
        keys.retain(|&(_, key)| key == min || key < bound);
    }
    keys.truncate(k);
}

/// Sort, keep the `k` largest, drop those below `epsilon` (after normalizing), renormalize.
/// Always leaves at least the largest weight, so the sum is 1.
fn truncate(list: &mut Vec<(u16, f32)>, k: usize, epsilon: f32) {
    list.retain(|&(_, w)| w.is_finite() && w > 0.0);
    sort_desc(list);
    normalize(list);
    list.truncate(k);
    if list.len() > 1 {
        let first = list.first().copied();
        list.retain(|&(_, w)| w >= epsilon);
        if list.is_empty() {
            list.extend(first);
        }
    }
    normalize(list);
    // Renormalizing in f32 can leave the sum a few ulps off; put the rest on the largest.
    let sum: f32 = list.iter().map(|&(_, w)| w).sum();
    if let Some(first) = list.first_mut() {
        first.1 = (first.1 + (1.0 - sum)).clamp(0.0, 1.0);
    }
    sort_desc(list);
}

struct LocalBone {
    index: u16,
    head: Vec2,
    tail: Vec2,
    smoothness: f32,
}

fn straight_keys(bones: &[LocalBone], v: Vec2) -> Vec<(u16, f32)> {
    bones
        .iter()
        .enumerate()
        .map(|(i, b)| (i as u16, segment_distance(b.head, b.tail, v) / b.smoothness))
        .collect()
}

fn incident_triangles(n: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut inc = vec![Vec::new(); n];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            if let Some(list) = inc.get_mut(v as usize) {
                list.push(t as u32);
            }
        }
    }
    inc
}

/// One label slot: a bone and its scaled distance `d/s`, empty, tentative (pushed on the
/// queue, not yet popped; kept so the same bone is not pushed again with a longer
/// distance) or settled (final). Six bytes, the state in the bone's top bits (fields are
/// only ever copied, never borrowed): the slots are most of the bytes the weighting
/// touches, see [`SlotStore`].
#[derive(Clone, Copy)]
#[repr(C, packed(2))]
struct Slot {
    key: f32,
    /// The bone in the low 14 bits, the state in the top 2.
    tag: u16,
}

const EMPTY: u8 = 0;
/// The bone of an empty slot (bones are below `MAX_BONES`), so a search for a bone never
/// stops at an empty slot.
const NONE: u16 = 0x3fff;
const BONE_BITS: u16 = 0x3fff;
const _: () = assert!(MAX_BONES <= NONE as usize);
const EMPTY_SLOT: Slot = Slot::new(f32::INFINITY, NONE, EMPTY);
const TENTATIVE: u8 = 1;
const SETTLED: u8 = 2;
/// A slot of a [`Block`] beyond the pixel's `cap`.
const UNUSED: u8 = 3;

/// One pixel's slots, `N` of them in a block aligned to 32 bytes, so a pixel's labels sit
/// in one cache line (`N = 5`: 30 bytes in 32) and are not split between two.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
struct Block<const N: usize>([Slot; N]);

impl<const N: usize> Block<N> {
    /// `cap` empty slots, the rest [`UNUSED`]: the fast paths scan all `N` slots (a loop of
    /// fixed length), and an unused slot is never empty, settled or any bone's.
    fn new(cap: usize) -> Self {
        let mut slots = [Slot::new(f32::INFINITY, NONE, UNUSED); N];
        for slot in slots.iter_mut().take(cap) {
            *slot = EMPTY_SLOT;
        }
        Self(slots)
    }
}

/// Every opaque pixel's label slots, in one block per pixel: 32 bytes for up to 5 slots
/// (`K` up to 4, the default), 64 for up to 10. Measured against 8-byte slots in runs of
/// 40 bytes (cachegrind, 512², 32 bones): 5% fewer instructions and 24% fewer simulated
/// cache misses, with the 7-byte packed slots in between.
enum SlotStore {
    Five(Vec<Block<5>>),
    Ten(Vec<Block<10>>),
}

impl SlotStore {
    /// `cap` empty slots (at most 10) for each of `n` pixels.
    fn new(n: usize, cap: usize) -> Self {
        if cap <= 5 {
            Self::Five(vec![Block::new(cap); n])
        } else {
            Self::Ten(vec![Block::new(cap); n])
        }
    }

    /// The first `cap` slots of compact pixel `c`.
    #[inline(always)]
    fn get(&self, c: usize, cap: usize) -> Option<&[Slot]> {
        match self {
            Self::Five(v) => v.get(c).and_then(|b| b.0.get(..cap)),
            Self::Ten(v) => v.get(c).and_then(|b| b.0.get(..cap)),
        }
    }

    /// As [`SlotStore::get`], mutable.
    #[inline(always)]
    fn get_mut(&mut self, c: usize, cap: usize) -> Option<&mut [Slot]> {
        match self {
            Self::Five(v) => v.get_mut(c).and_then(|b| b.0.get_mut(..cap)),
            Self::Ten(v) => v.get_mut(c).and_then(|b| b.0.get_mut(..cap)),
        }
    }
}

impl Slot {
    #[inline(always)]
    const fn new(key: f32, bone: u16, state: u8) -> Self {
        Self {
            key,
            tag: (bone & BONE_BITS) | ((state as u16) << 14),
        }
    }

    #[inline(always)]
    fn bone(self) -> u16 {
        self.tag & BONE_BITS
    }

    #[inline(always)]
    fn state(self) -> u8 {
        (self.tag >> 14) as u8
    }

    #[inline(always)]
    fn set_state(&mut self, state: u8) {
        self.tag = (self.tag & BONE_BITS) | (u16::from(state) << 14);
    }
}

/// Runs `$body` with `$fast` bound to the [`Fast`] view of `$labels` for its layout.
macro_rules! with_fast {
    ($labels:expr, |$fast:ident| $body:expr) => {{
        let labels: &mut Labels = $labels;
        let exact_bits = labels.exact_bits;
        match &mut labels.slots {
            SlotStore::Five(blocks) => {
                let mut $fast = Fast {
                    pixels: &mut labels.pixels,
                    blocks,
                    exact_bits,
                };
                $body
            }
            SlotStore::Ten(blocks) => {
                let mut $fast = Fast {
                    pixels: &mut labels.pixels,
                    blocks,
                    exact_bits,
                };
                $body
            }
        }
    }};
}

/// Per opaque pixel, `cap` slots in one aligned block ([`SlotStore`]). Settled labels beyond the slots go
/// to `overflow` (only with mixed smoothness can more than `K` settle at a pixel).
struct Labels {
    cap: usize,
    /// Per padded pixel: its compact index (`u32::MAX` if transparent) and, with uniform
    /// smoothness, the scaled distance from which a new bone is blocked there (the `K`-th
    /// smallest settled one, or the smallest plus `ln(1/epsilon)`); side by side so an
    /// offer reads one place and most offers stop there.
    pixels: Vec<Pixel>,
    /// Whether [`Pixel::settled`] names bones exactly (at most 32 bones).
    exact_bits: bool,
    slots: SlotStore,
    spilled: Vec<bool>,
    overflow: HashMap<u32, Vec<(u16, f32)>>,
}

/// What an offer reads first at a padded pixel (24 bytes).
#[derive(Clone, Copy)]
struct Pixel {
    /// Compact index, `u32::MAX` if transparent.
    cell: u32,
    /// Uniform smoothness only: keys at or above this are refused (see [`Labels::pixels`]).
    limit: f32,
    /// Bit `b % 32` set for every bone `b` settled here.
    settled: u32,
    /// The last bone pushed on the queue for this pixel, and its key: an offer of the same
    /// bone with no smaller key is refused at once (the front of one bone offers each
    /// pixel up to 32 times in a row).
    pushed_key: f32,
    pushed_bone: u16,
    /// Where that label's entry went in the queue's buckets ([`BucketQueue::push_tracked`]),
    /// so a shorter path for it can lower it in place; `u32::MAX` if not known.
    pushed_at: u32,
    /// Whether every stencil step from here is open (see [`step_masks`]): read with the
    /// header a settle has just loaded, so such pixels need not read their step mask.
    inside: bool,
    /// Whether every pixel within [`Forward::radius`] is opaque: a label settled here
    /// spreads only along its [`Forward`] steps.
    deep: bool,
}

/// What [`Labels::scan`] needs besides the pixel and the label.
#[derive(Clone, Copy)]
struct Pruning<'a> {
    bones: &'a [LocalBone],
    k: usize,
    log_cut: f32,
    uniform: bool,
}

impl Labels {
    /// Empty labels for `grid`, whose [`step_masks`] are `masks` (`all` when every step is
    /// open).
    fn new(
        grid: &Grid,
        masks: &[u32],
        all: u32,
        deep: &[bool],
        cap: usize,
        bone_count: usize,
    ) -> Self {
        let mut pixels = vec![
            Pixel {
                cell: u32::MAX,
                limit: f32::NEG_INFINITY,
                settled: 0,
                pushed_key: f32::INFINITY,
                pushed_bone: NONE,
                pushed_at: u32::MAX,
                inside: false,
                deep: false,
            };
            grid.len()
        ];
        let mut n = 0u32;
        for (i, px) in pixels.iter_mut().enumerate() {
            if grid.is_opaque(i) {
                px.cell = n;
                px.limit = f32::INFINITY;
                px.inside = masks.get(i) == Some(&all);
                px.deep = deep.get(i) == Some(&true);
                n += 1;
            }
        }
        let n = n as usize;
        Self {
            cap,
            pixels,
            exact_bits: bone_count <= 32,
            slots: SlotStore::new(n, cap),
            spilled: vec![false; n],
            overflow: HashMap::new(),
        }
    }

    fn cell(&self, i: usize) -> Option<usize> {
        self.pixels
            .get(i)
            .map(|px| px.cell)
            .filter(|&c| c != u32::MAX)
            .map(|c| c as usize)
    }

    fn slots(&self, c: usize) -> &[Slot] {
        self.slots.get(c, self.cap).unwrap_or_default()
    }

    fn slots_mut(&mut self, c: usize) -> &mut [Slot] {
        self.slots.get_mut(c, self.cap).unwrap_or_default()
    }

    /// Calls `f(bone, d/s)` for every settled label of padded pixel `i`.
    fn for_each_settled(&self, i: usize, mut f: impl FnMut(u16, f32)) {
        let Some(c) = self.cell(i) else {
            return;
        };
        for slot in self.slots(c) {
            if slot.state() == SETTLED {
                f(slot.bone(), slot.key);
            }
        }
        if self.spilled.get(c) == Some(&true) {
            if let Some(extra) = self.overflow.get(&(c as u32)) {
                for &(b, k) in extra {
                    f(b, k);
                }
            }
        }
    }

    /// Whether bone `b` at scaled distance `key` is already settled at compact pixel `c`
    /// or can no longer matter there or behind it (`K` settled bones of at least its
    /// smoothness are no further, or one of them is `ln(1/epsilon)` nearer), and the slot
    /// holding `b` as tentative, if any.
    fn scan(&self, c: usize, b: u16, key: f32, rule: &Pruning<'_>) -> (bool, Option<usize>) {
        let s = if rule.uniform {
            0.0
        } else {
            rule.bones
                .get(usize::from(b))
                .map_or(1.0, |lb| lb.smoothness)
        };
        let mut nearer = 0usize;
        let mut pending = None;
        let mut check = |cb: u16, kc: f32| -> bool {
            if cb == b {
                return true;
            }
            if kc <= key
                && (rule.uniform
                    || rule
                        .bones
                        .get(usize::from(cb))
                        .map_or(0.0, |lb| lb.smoothness)
                        >= s)
            {
                nearer += 1;
                if nearer >= rule.k || kc + rule.log_cut < key {
                    return true;
                }
            }
            false
        };
        for (n, slot) in self.slots(c).iter().enumerate() {
            if slot.state() == SETTLED {
                if check(slot.bone(), slot.key) {
                    return (true, None);
                }
            } else if slot.state() == TENTATIVE && slot.bone() == b {
                pending = Some(n);
            }
        }
        if self.spilled.get(c) == Some(&true) {
            if let Some(extra) = self.overflow.get(&(c as u32)) {
                for &(cb, kc) in extra {
                    if check(cb, kc) {
                        return (true, None);
                    }
                }
            }
        }
        (false, pending)
    }

    /// Recomputes the bound of padded pixel `i` (compact `c`) after a label settled there.
    fn update_block(&mut self, i: usize, c: usize, rule: &Pruning<'_>) {
        if !rule.uniform {
            return;
        }
        // The `K` smallest settled keys, in increasing order.
        let mut smallest = [f32::INFINITY; MAX_INFLUENCES];
        let k = rule.k.clamp(1, MAX_INFLUENCES);
        let mut insert = |key: f32| {
            let Some(top) = smallest.get_mut(..k) else {
                return;
            };
            if top.last().is_some_and(|&last| key < last) {
                let at = top.partition_point(|&x| x <= key);
                if let Some(tail) = top.get_mut(at..) {
                    tail.rotate_right(1);
                    if let Some(first) = tail.first_mut() {
                        *first = key;
                    }
                }
            }
        };
        for slot in self.slots(c) {
            if slot.state() == SETTLED {
                insert(slot.key);
            }
        }
        if self.spilled.get(c) == Some(&true) {
            if let Some(extra) = self.overflow.get(&(c as u32)) {
                for &(_, key) in extra {
                    insert(key);
                }
            }
        }
        let kth = smallest.get(k - 1).copied().unwrap_or(f32::INFINITY);
        let cut = smallest.first().copied().unwrap_or(f32::INFINITY) + rule.log_cut;
        if let Some(px) = self.pixels.get_mut(i) {
            px.limit = kth.min(cut);
        }
    }

    /// [`Fast::offer_fast`] on these labels.
    fn offer_fast(&mut self, i: usize, b: u16, key: f32) -> bool {
        with_fast!(self, |fast| fast.offer_fast(i, b, key))
    }

    /// [`Fast::settle_fast`] on these labels.
    fn settle_fast(&mut self, i: usize, b: u16, key: f32, k: usize, log_cut: f32) -> bool {
        with_fast!(self, |fast| fast.settle_fast(i, b, key, k, log_cut))
    }

    /// A neighbour offers bone `b` at `key` to padded pixel `i`: whether to push it.
    fn offer(&mut self, i: usize, b: u16, key: f32, rule: &Pruning<'_>) -> bool {
        if rule.uniform {
            return self.offer_fast(i, b, key);
        }
        let Some(c) = self.cell(i) else {
            return false;
        };
        let (blocked, pending) = self.scan(c, b, key, rule);
        if blocked {
            return false;
        }
        let slots = self.slots_mut(c);
        match pending.and_then(|n| slots.get_mut(n)) {
            Some(slot) => {
                if slot.key <= key {
                    return false;
                }
                slot.key = key;
            }
            None => {
                if let Some(slot) = slots.iter_mut().find(|s| s.state() == EMPTY) {
                    *slot = Slot::new(key, b, TENTATIVE);
                }
            }
        }
        true
    }

    /// Bone `b` popped at `key` at padded pixel `i`: whether it settles there (and spreads).
    fn settle(&mut self, i: usize, b: u16, key: f32, rule: &Pruning<'_>) -> bool {
        let Some(c) = self.cell(i) else {
            return false;
        };
        if rule.uniform {
            return self.settle_fast(i, b, key, rule.k, rule.log_cut);
        }
        let settled = self.settle_at(c, b, key, rule);
        if settled {
            self.update_block(i, c, rule);
        }
        settled
    }

    /// [`Labels::offer`] with uniform smoothness at one pixel's slots, once the pixel's
    /// bound passed `key`.
    #[inline(always)]
    fn offer_slots(slots: &mut [Slot], b: u16, key: f32) -> bool {
        if let Some(slot) = slots.iter_mut().find(|s| s.bone() == b) {
            if slot.state() == SETTLED || slot.key <= key {
                return false;
            }
            slot.key = key;
            return true;
        }
        if let Some(slot) = slots.iter_mut().find(|s| s.tag == EMPTY_SLOT.tag) {
            *slot = Slot::new(key, b, TENTATIVE);
        }
        true
    }

    /// Settles `b` in one pixel's slots with uniform smoothness, once the pixel's bound
    /// passed `key`. When every slot holds a settled label, the largest gives way if `key`
    /// is smaller (only the `K` smallest can matter, and the bound then refuses the one
    /// dropped), so nothing overflows.
    #[inline(always)]
    fn settle_slots(slots: &mut [Slot], b: u16, key: f32) -> bool {
        let (mut empty, mut other, mut largest) = (None, None, None::<(usize, f32)>);
        for (n, slot) in slots.iter_mut().enumerate() {
            if slot.state() == EMPTY {
                empty = empty.or(Some(n));
            } else if slot.bone() == b {
                if slot.state() == SETTLED || slot.key < key {
                    // Settled already, or a shorter path is still on the queue.
                    return false;
                }
                slot.set_state(SETTLED);
                slot.key = key;
                return true;
            } else if slot.state() == TENTATIVE {
                other = other.or(Some(n));
            } else if slot.state() == SETTLED && largest.is_none_or(|(_, k)| slot.key > k) {
                largest = Some((n, slot.key));
            }
        }
        let at = match (empty, other, largest) {
            (Some(n), _, _) | (None, Some(n), _) => n,
            (None, None, Some((n, k))) if key < k => n,
            _ => return false,
        };
        if let Some(slot) = slots.get_mut(at) {
            *slot = Slot::new(key, b, SETTLED);
        }
        true
    }

    /// Frees a tentative slot of `b` at compact pixel `c`, if any (`b` is dead there).
    fn free_tentative(&mut self, c: usize, b: u16) {
        if let Some(slot) = self
            .slots_mut(c)
            .iter_mut()
            .find(|s| s.state() == TENTATIVE && s.bone() == b)
        {
            *slot = EMPTY_SLOT;
        }
    }

    fn settle_at(&mut self, c: usize, b: u16, key: f32, rule: &Pruning<'_>) -> bool {
        let (blocked, pending) = self.scan(c, b, key, rule);
        if blocked {
            self.free_tentative(c, b);
            return false;
        }
        let slots = self.slots_mut(c);
        if let Some(slot) = pending.and_then(|n| slots.get_mut(n)) {
            if slot.key < key {
                return false; // a shorter path is still on the queue
            }
            slot.set_state(SETTLED);
            slot.key = key;
            return true;
        }
        let settled = Slot::new(key, b, SETTLED);
        // An empty slot, else a tentative one (that only costs duplicate pushes).
        if let Some(slot) = slots.iter_mut().find(|s| s.state() == EMPTY) {
            *slot = settled;
            return true;
        }
        if let Some(slot) = slots.iter_mut().find(|s| s.state() == TENTATIVE) {
            *slot = settled;
            return true;
        }
        self.overflow.entry(c as u32).or_default().push((b, key));
        if let Some(flag) = self.spilled.get_mut(c) {
            *flag = true;
        }
        true
    }
}

/// The one-smoothness fast paths of [`Labels`] over one [`SlotStore`] layout, so that the
/// hot loop is compiled once per block size with nothing to dispatch inside it.
struct Fast<'a, const N: usize> {
    pixels: &'a mut [Pixel],
    blocks: &'a mut [Block<N>],
    exact_bits: bool,
}

impl<const N: usize> Fast<'_, N> {
    /// [`Labels::offer`] with uniform smoothness.
    #[inline(always)]
    fn offer_fast(&mut self, i: usize, b: u16, key: f32) -> bool {
        let bit = self.settled_bit(b);
        self.offer_fast_bit(i, b, bit, key)
    }

    /// The bit [`Pixel::settled`] has for bone `b` when those bits are exact, else 0.
    #[inline(always)]
    fn settled_bit(&self, b: u16) -> u32 {
        if self.exact_bits {
            1 << (b & 31)
        } else {
            0
        }
    }

    /// [`Fast::offer_fast`] with `b`'s [`Fast::settled_bit`] computed once by the caller.
    /// The checks go from the most to the least often refusing: the last label pushed
    /// (three offers in four), the bound, the settled bits.
    #[inline(always)]
    fn offer_fast_bit(&mut self, i: usize, b: u16, bit: u32, key: f32) -> bool {
        let Some(px) = self.pixels.get_mut(i) else {
            return false;
        };
        if (px.pushed_bone == b && px.pushed_key <= key) || key >= px.limit || px.settled & bit != 0
        {
            return false;
        }
        let c = px.cell as usize;
        let Some(slots) = self.blocks.get_mut(c).map(|s| &mut s.0) else {
            return false;
        };
        if !Labels::offer_slots(slots, b, key) {
            return false;
        }
        px.pushed_bone = b;
        px.pushed_key = key;
        px.pushed_at = u32::MAX;
        true
    }

    /// [`Fast::offer_fast_bit`] that also queues what it takes: a shorter path for the
    /// label last pushed here lowers that entry in place when it stays in its bucket (seven
    /// of ten such offers; one offer in three that passes), instead of pushing another.
    /// The checks are written out again: sharing them with [`Fast::offer_fast_bit`] through
    /// one function returning the header cost 2% more instructions (cachegrind, 512²/32).
    /// `tag` is `b` with the step of the offer above it ([`step_tag`]).
    #[inline(always)]
    fn offer_into(
        &mut self,
        queue: &mut BucketQueue,
        i: usize,
        b: u16,
        bit: u32,
        key: f32,
        tag: u32,
    ) {
        let Some(px) = self.pixels.get_mut(i) else {
            return;
        };
        if (px.pushed_bone == b && px.pushed_key <= key) || key >= px.limit || px.settled & bit != 0
        {
            return;
        }
        let c = px.cell as usize;
        let Some(slots) = self.blocks.get_mut(c).map(|s| &mut s.0) else {
            return;
        };
        if !Labels::offer_slots(slots, b, key) {
            return;
        }
        let node = i as u32;
        if px.pushed_bone != b || !queue.decrease(px.pushed_at, node, tag, px.pushed_key, key) {
            px.pushed_at = queue.push_tracked(Entry { key, node, tag });
        }
        px.pushed_bone = b;
        px.pushed_key = key;
    }

    /// [`Labels::settle`] with uniform smoothness: the bound, the slots and the new bound
    /// in one visit of the pixel.
    #[inline(always)]
    fn settle_fast(&mut self, i: usize, b: u16, key: f32, k: usize, log_cut: f32) -> bool {
        let Some(px) = self.pixels.get_mut(i) else {
            return false;
        };
        if key >= px.limit {
            if let Some(slot) = self
                .blocks
                .get_mut(px.cell as usize)
                .map(|s| &mut s.0)
                .and_then(|s| {
                    s.iter_mut()
                        .find(|s| s.state() == TENTATIVE && s.bone() == b)
                })
            {
                *slot = EMPTY_SLOT; // `b` is dead here
            }
            return false;
        }
        let c = px.cell as usize;
        let Some(slots) = self.blocks.get_mut(c).map(|s| &mut s.0) else {
            return false;
        };
        if !Labels::settle_slots(slots, b, key) {
            return false;
        }
        px.settled |= 1 << (b & 31);
        // The new bound: the `K`-th smallest settled key (at most `cap = K + 1` settle),
        // or the smallest plus `ln(1/epsilon)`.
        let (mut count, mut smallest, mut first, mut second) =
            (0usize, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
        for slot in slots.iter() {
            if slot.state() == SETTLED {
                count += 1;
                smallest = smallest.min(slot.key);
                if slot.key > first {
                    second = first;
                    first = slot.key;
                } else if slot.key > second {
                    second = slot.key;
                }
            }
        }
        let kth = if count < k {
            f32::INFINITY
        } else if count == k {
            first
        } else {
            second
        };
        px.limit = kth.min(smallest + log_cut);
        true
    }
}

/// The tag of a queue entry: bone `b`, with `n + 1` above it for the step `n` the label
/// came by (0: none, a seed or a refilled label, which spreads along every step).
#[inline(always)]
fn step_tag(b: u16, n: usize) -> u32 {
    const _: () = assert!(MAX_BONES <= 1 << 16, "a bone must fit a tag's low 16 bits");
    u32::from(b) | ((n as u32 + 1) << 16)
}

/// The step mask with every step of `stencil` open (its first 32 steps).
fn all_steps(stencil: &Stencil) -> u32 {
    (0..stencil.steps.len().min(32)).fold(0u32, |m, n| m | (1 << n))
}

/// Per padded pixel, a bit per stencil step that may be taken from it. Pixels deep inside
/// (every cell the stencil reaches is opaque) take every step without checking.
fn step_masks(grid: &Grid, stencil: &Stencil) -> Vec<u32> {
    let all = all_steps(stencil);
    let interior = grid.interior(stencil.reach);
    (0..grid.len())
        .map(|i| {
            if !grid.is_opaque(i) {
                return 0;
            }
            if interior.get(i) == Some(&true) {
                return all;
            }
            stencil
                .steps
                .iter()
                .enumerate()
                .filter(|(_, step)| step_target(grid, i, step).is_some())
                .fold(0u32, |m, (n, _)| m | (1 << n))
        })
        .collect()
}

/// The steps open from padded pixel `i`: `(neighbour, step length in pixels)`.
#[inline]
fn open_steps<'a>(
    masks: &'a [u32],
    steps: &'a [(isize, f32)],
    i: usize,
) -> impl Iterator<Item = (usize, f32)> + 'a {
    let mut mask = masks.get(i).copied().unwrap_or(0);
    std::iter::from_fn(move || {
        while mask != 0 {
            let n = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if let Some(&(offset, len)) = steps.get(n) {
                if let Some(j) = i.checked_add_signed(offset) {
                    return Some((j, len));
                }
            }
        }
        None
    })
}

/// Smallest and largest smoothness of `bones`.
fn smoothness_range(bones: &[LocalBone]) -> (f32, f32) {
    bones.iter().fold((f32::INFINITY, 0.0), |(lo, hi), b| {
        (lo.min(b.smoothness), hi.max(b.smoothness))
    })
}

/// The state of the all-bones propagation, kept so one bone can be moved later without
/// redoing the others (see [`WeightCache`]).
struct Propagation {
    grid: Grid,
    labels: Labels,
    masks: Vec<u32>,
    steps: Vec<(isize, f32)>,
    forward: &'static Forward,
    /// Longest stencil step, pixels.
    longest: f32,
    /// The stencil's largest `|dx|` or `|dy|`, pixels.
    reach: usize,
    bones: Vec<LocalBone>,
    /// Each local bone's seed pixels as [`Grid::seeds`] gave them (padded index, distance
    /// in pixels), kept from its last seeding for [`Propagation::move_bone`].
    seeds: Vec<Vec<(usize, f32)>>,
    k: usize,
    log_cut: f32,
}

impl Propagation {
    /// One Dijkstra for all bones, keeping per pixel only the bones that can matter.
    #[inline(never)]
    fn run(mask: &Mask, metric: Metric, bones: Vec<LocalBone>, k: usize, log_cut: f32) -> Self {
        let grid = Grid::new(mask);
        let stencil = Stencil::new(&grid, metric);
        // `K + 1` slots, not `K`: a settled label is only ever dropped (the largest giving
        // way) at a pixel holding `K + 1`, so after one bone is removed a pixel keeps either
        // its `K` nearest others, or never dropped one and its neighbours' labels refill it
        // exactly (`Propagation::move_bone`). With `K` slots a dropped `K`-th label's
        // distance is lost and the refill gets it wrong; the cache test catches that.
        let masks = step_masks(&grid, &stencil);
        let forward = Forward::of(metric, &stencil);
        let deep = grid.interior(forward.radius.max(stencil.reach));
        let labels = Labels::new(
            &grid,
            &masks,
            all_steps(&stencil),
            &deep,
            k + 1,
            bones.len(),
        );
        let steps: Vec<(isize, f32)> = stencil.steps.iter().map(|s| (s.offset, s.len)).collect();
        let longest = stencil.steps.iter().map(|s| s.len).fold(1.0, f32::max);
        let mut prop = Self {
            grid,
            labels,
            masks,
            steps,
            forward,
            longest,
            reach: stencil.reach,
            seeds: vec![Vec::new(); bones.len()],
            bones,
            k,
            log_cut,
        };
        let mut initial = Vec::new();
        for bi in 0..prop.bones.len() {
            prop.seed(bi, &mut initial);
        }
        prop.spread(initial);
        prop
    }

    /// Offers local bone `bi`'s seed pixels, pushing what is taken onto `queue`.
    fn seed(&mut self, bi: usize, queue: &mut Vec<Entry>) {
        let Some(bone) = self.bones.get(bi) else {
            return;
        };
        let (head, tail, s) = (bone.head, bone.tail, bone.smoothness);
        let seeds = self.grid.seeds(head, tail);
        let rule = Pruning {
            bones: &self.bones,
            k: self.k,
            log_cut: self.log_cut,
            uniform: self.is_uniform(),
        };
        for &(i, d) in &seeds {
            let key = d / s;
            if self.labels.offer(i, bi as u16, key, &rule) {
                queue.push(Entry {
                    key,
                    node: i as u32,
                    tag: bi as u32,
                });
            }
        }
        if let Some(slot) = self.seeds.get_mut(bi) {
            *slot = seeds;
        }
    }

    /// Whether every bone has the same smoothness (the fast paths' condition).
    fn is_uniform(&self) -> bool {
        let (lo, hi) = smoothness_range(&self.bones);
        lo == hi
    }

    /// Runs the Dijkstra from `initial` until nothing more can matter.
    fn spread(&mut self, initial: Vec<Entry>) {
        let (s_min, s_max) = smoothness_range(&self.bones);
        if s_min == s_max {
            self.spread_uniform(initial, s_min);
            return;
        }
        let bones = std::mem::take(&mut self.bones);
        let rule = Pruning {
            bones: &bones,
            k: self.k,
            log_cut: self.log_cut,
            uniform: s_max == s_min,
        };
        // Smallest step in key units is 1 / largest smoothness; largest is sqrt(13) / smallest.
        let mut queue = BucketQueue::new(1.0 / s_max, self.longest / s_min, initial).alternating();
        let labels = &mut self.labels;
        while let Some(Entry { key, node, tag }) = queue.pop() {
            let i = node as usize;
            let b = tag as u16;
            let Some(bone) = bones.get(tag as usize) else {
                continue;
            };
            if !labels.settle(i, b, key, &rule) {
                continue;
            }
            let inv_s = 1.0 / bone.smoothness;
            for (j, len) in open_steps(&self.masks, &self.steps, i) {
                let nkey = key + len * inv_s;
                if labels.offer(j, b, nkey, &rule) {
                    queue.push(Entry {
                        key: nkey,
                        node: j as u32,
                        tag,
                    });
                }
            }
        }
        self.bones = bones;
    }

    /// [`Propagation::spread`] with one smoothness `s` for every bone: the hot loop of the
    /// weighting, with the pruning rule's fast paths inlined and every step's length in
    /// key units computed once.
    fn spread_uniform(&mut self, initial: Vec<Entry>, s: f32) {
        let inv_s = 1.0 / s;
        let steps: Vec<(isize, f32)> = self
            .steps
            .iter()
            .map(|&(o, len)| (o, len * inv_s))
            .collect();
        let mut queue = BucketQueue::new(inv_s, self.longest * inv_s, initial).alternating();
        let (k, log_cut, bone_count) = (self.k, self.log_cut, self.bones.len());
        let (masks, forward) = (&self.masks, self.forward);
        with_fast!(&mut self.labels, |fast| {
            spread_uniform_in(
                &mut fast, &mut queue, masks, &steps, forward, bone_count, k, log_cut,
            )
        });
    }

    /// Every vertex's scaled distances; vertices no bone reaches get straight-line ones
    /// and are marked in `reached`. A vertex whose own pixels no bone reaches but whose mesh
    /// leads to a vertex that one does (a thin neck, where its nudges and its triangles'
    /// centres fall on transparent pixels) takes that vertex's distances plus the path over
    /// mesh edges, which stays inside the shape ([`extend_over_mesh`]).
    fn vertex_keys(
        &self,
        vertices: &[Vec2],
        triangles: &[[u32; 3]],
        incident: &[Vec<u32>],
        reached: &mut [bool],
    ) -> Vec<Vec<(u16, f32)>> {
        let mut off_pixels = vec![false; vertices.len()];
        let mut keys =
            self.vertex_keys_at_pixels(vertices, triangles, incident, reached, &mut off_pixels);
        let mesh = MeshRef {
            vertices,
            triangles,
            incident,
        };
        extend_over_mesh(&mut keys, reached, &off_pixels, &self.bones, mesh);
        keys
    }

    /// [`Propagation::vertex_keys`] from each vertex's own pixels only; `off_pixels` marks
    /// the vertices none of whose pixels is opaque.
    fn vertex_keys_at_pixels(
        &self,
        vertices: &[Vec2],
        triangles: &[[u32; 3]],
        incident: &[Vec<u32>],
        reached: &mut [bool],
        off_pixels: &mut [bool],
    ) -> Vec<Vec<(u16, f32)>> {
        vertices
            .iter()
            .enumerate()
            .map(|(vi, &v)| {
                let tris = incident.get(vi).map(Vec::as_slice).unwrap_or_default();
                let found = lookup_vertex(
                    &self.grid,
                    &self.labels,
                    &self.bones,
                    vertices,
                    triangles,
                    tris,
                    v,
                );
                if let Some(r) = reached.get_mut(vi) {
                    *r = matches!(found, Lookup::Keys(_));
                }
                if let Some(o) = off_pixels.get_mut(vi) {
                    *o = matches!(found, Lookup::OffPixels);
                }
                match found {
                    Lookup::Keys(keys) => keys,
                    _ => straight_keys(&self.bones, v),
                }
            })
            .collect()
    }

    /// Moves local bone `bi` to `head`-`tail`: its labels are removed, the pixels that had
    /// it are refilled from their neighbours' labels and from the seeds of other bones that
    /// lie among them (other bones' distances do not depend on it, only which of them are
    /// kept), and it spreads again from its new place. Uniform smoothness only (the caller
    /// checks). Returns how many pixels lost it.
    ///
    /// Why this equals a full run. Write `S(p)` for the labels a full run keeps at pixel
    /// `p`: the `K` nearest bones, without those `ln(1/epsilon)` further than the nearest,
    /// each at its exact distance; a bone in `S(p)` is in `S` all along its shortest path
    /// to `p` (a pixel blocking it would block it at `p` too). The cache keeps `S(p)` plus
    /// possibly stale labels of bones that have left `S(p)`, all at exact distances, so the
    /// bounds it computes are a full run's and it never refuses a label a full run keeps
    /// (the vertex lookup keeps only `S(p)` of what a pixel holds). After the move, a bone
    /// `c` other than `b` can only be new in `S(p)` where `b`'s old place helped block it,
    /// that is where `b` was in `S(p)`: the pixels refilled here. Along `c`'s shortest
    /// path to such a pixel, the first one without `c` either has a neighbour holding `c`
    /// (the refill offers it) or is one of `c`'s own seeds, which is why those seeds are
    /// offered again: a bone blocked at every seed (off the sprite, behind `b`) has no
    /// label anywhere to be refilled from. The refilled pixels' settled bits are rebuilt
    /// from their slots, since a label dropped for a nearer one leaves its bit behind.
    fn move_bone(&mut self, bi: usize, head: Vec2, tail: Vec2) -> usize {
        let b = bi as u16;
        let rule_k = self.k;
        let log_cut = self.log_cut;
        // 1. Drop b everywhere; the pixels that held it (settled or pushed) need refilling.
        let mut lost = Vec::new();
        let mut is_lost = vec![false; self.labels.pixels.len()];
        let cap = self.labels.cap;
        let exact = self.labels.exact_bits;
        // Each pixel's settled bits once `b` is dropped (0 off the mask), 4 bytes a pixel,
        // for the refill below: which lost pixels' neighbourhoods hold no other bone, and
        // the neighbours of the rest. Only exact bits are of use there (at most 32 bones);
        // with more, nothing is kept.
        let mut settled_bits = vec![0u32; if exact { self.labels.pixels.len() } else { 0 }];
        // Only the uniform-smoothness settle sets the bits (the only propagation a
        // `WeightCache` keeps to move bones in).
        let bits_complete = exact && self.is_uniform();
        let b_bit = 1u32 << (b & 31);
        for (i, px) in self.labels.pixels.iter_mut().enumerate() {
            if px.cell == u32::MAX {
                continue;
            }
            let c = px.cell as usize;
            let mut had = false;
            let mut bits = 0u32;
            // Between propagations no slot is tentative (every pushed label has been
            // settled or emptied), and settling sets the bone's bit, which with at most 32
            // bones only this loop clears, for the moved bone alone: so then, without
            // `b`'s bit no slot holds `b`, and the slots (a second cache line) are not
            // read. With more bones the bits alias and clearing one clears another's.
            let slots = if !bits_complete || px.settled & b_bit != 0 {
                self.labels.slots.get_mut(c, cap)
            } else {
                #[cfg(debug_assertions)]
                if let Some(slots) = self.labels.slots.get_mut(c, cap) {
                    for s in slots.iter() {
                        debug_assert!(
                            s.bone() != b && s.state() != TENTATIVE,
                            "pixel {i}: slot bone {} state {} (moving {b}), settled {:#b}",
                            s.bone(),
                            s.state(),
                            px.settled
                        );
                    }
                }
                None
            };
            if let Some(slots) = slots {
                for slot in slots.iter_mut() {
                    if slot.bone() == b {
                        had |= slot.state() == SETTLED;
                        *slot = EMPTY_SLOT;
                    } else if slot.state() == SETTLED {
                        bits |= 1 << (slot.bone() & 31);
                    }
                }
            }
            // b's bit goes everywhere: where b was dropped for a nearer label it is set
            // without b in the slots, and would refuse b's new place there.
            px.settled &= !b_bit;
            if px.pushed_bone == b {
                px.pushed_bone = NONE;
                px.pushed_key = f32::INFINITY;
            }
            if had {
                px.settled = bits;
                // Bones refused here because `b` was nearer must be offered again: what
                // the pushed-label cache remembers was consumed long ago.
                px.pushed_bone = NONE;
                px.pushed_key = f32::INFINITY;
                lost.push((i, c));
                if let Some(flag) = is_lost.get_mut(i) {
                    *flag = true;
                }
            }
            if let Some(bits) = settled_bits.get_mut(i) {
                *bits = px.settled;
            }
        }
        // 2. Their bounds from what is left.
        let rule = Pruning {
            bones: &self.bones,
            k: rule_k,
            log_cut,
            uniform: true,
        };
        for &(i, c) in &lost {
            self.labels.update_block(i, c, &rule);
        }
        // 3. Refill from the neighbours' settled labels (steps are symmetric).
        // Each neighbour's labels give a candidate per bone; only each bone's nearest is
        // offered (a pixel's neighbours hold few distinct bones, in about 150 labels).
        let inv_s = 1.0 / smoothness_range(&self.bones).0;
        let steps: Vec<(isize, f32)> = self
            .steps
            .iter()
            .map(|&(o, len)| (o, len * inv_s))
            .collect();
        let mut initial = Vec::new();
        let mut best: Vec<(u16, f32)> = Vec::new();
        // With at most 32 bones the settled bits are exact: a neighbour whose bones the
        // pixel already has (or `b`) offers nothing new and its slots are not read.
        let without_b = !(1u32 << (b & 31));
        // A lost pixel whose whole stencil neighbourhood has its own settled bits has no
        // neighbour with a bone it lacks: most lost pixels, found without visiting the
        // neighbours one by one.
        let lost_pixels: Vec<usize> = lost.iter().map(|&(i, _)| i).collect();
        let uniform = if exact {
            uniform_neighbourhoods(&settled_bits, self.grid.pw, self.reach, &lost_pixels)
        } else {
            Vec::new()
        };
        for (n, &(i, _)) in lost.iter().enumerate() {
            if uniform.get(n) == Some(&true) {
                continue;
            }
            best.clear();
            let own = self.labels.pixels.get(i).map_or(0, |px| px.settled);
            for (j, len) in open_steps(&self.masks, &steps, i) {
                if exact
                    && settled_bits
                        .get(j)
                        .is_none_or(|&q| q & !own & without_b == 0)
                {
                    continue;
                }
                let Some(q) = self.labels.pixels.get(j) else {
                    continue;
                };
                if q.cell == u32::MAX {
                    continue;
                }
                for slot in self.labels.slots(q.cell as usize) {
                    if slot.state() != SETTLED
                        || slot.bone() == b
                        || (exact && own & (1 << (slot.bone() & 31)) != 0)
                    {
                        continue;
                    }
                    let key = slot.key + len;
                    match best.iter_mut().find(|e| e.0 == slot.bone()) {
                        Some(e) => e.1 = e.1.min(key),
                        None => best.push((slot.bone(), key)),
                    }
                }
            }
            for &(cb, key) in &best {
                if self.labels.offer(i, cb, key, &rule) {
                    initial.push(Entry {
                        key,
                        node: i as u32,
                        tag: u32::from(cb),
                    });
                }
            }
        }
        // 4. The other bones' seeds among those pixels (see above).
        let s = smoothness_range(&self.bones).0;
        for (other, seeds) in self.seeds.iter().enumerate() {
            if other == bi {
                continue;
            }
            for &(i, d) in seeds {
                if is_lost.get(i) != Some(&true) {
                    continue;
                }
                let key = d / s;
                if self.labels.offer(i, other as u16, key, &rule) {
                    initial.push(Entry {
                        key,
                        node: i as u32,
                        tag: other as u32,
                    });
                }
            }
        }
        // 5. The bone from its new place.
        if let Some(bone) = self.bones.get_mut(bi) {
            bone.head = head;
            bone.tail = tail;
        }
        self.seed(bi, &mut initial);
        self.spread(initial);
        lost.len()
    }
}

/// For each of `pixels` (indices into a grid `pw` wide holding `bits`), whether every
/// pixel within Chebyshev distance `reach` of it holds the same bits. Conservative: `false`
/// for a pixel whose square reaches past the grid, and a difference just outside a square
/// may also give `false`; `true` is exact. One pass of a summed-area table of "differs
/// from the right or lower neighbour" over the pixels' bounding box.
#[must_use]
fn uniform_neighbourhoods(bits: &[u32], pw: usize, reach: usize, pixels: &[usize]) -> Vec<bool> {
    let mut flags = vec![false; pixels.len()];
    if pw == 0 || pixels.is_empty() {
        return flags;
    }
    let ph = bits.len() / pw;
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for &i in pixels {
        let (x, y) = (i % pw, i / pw);
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    let (x0, y0) = (x0.saturating_sub(reach), y0.saturating_sub(reach));
    let (x1, y1) = (
        (x1 + reach).min(pw - 1),
        (y1 + reach).min(ph.saturating_sub(1)),
    );
    if x0 > x1 || y0 > y1 {
        return flags;
    }
    let (bw, bh) = (x1 - x0 + 1, y1 - y0 + 1);
    let at = |x: usize, y: usize| bits.get(y * pw + x).copied().unwrap_or(0);
    // sums[(y + 1) * (bw + 1) + x + 1]: differing pixels in the box's [0, x] x [0, y].
    let mut sums = vec![0u32; (bw + 1) * (bh + 1)];
    for y in 0..bh {
        let mut row = 0u32;
        for x in 0..bw {
            let v = at(x0 + x, y0 + y);
            let right = x + 1 < bw && at(x0 + x + 1, y0 + y) != v;
            let down = y + 1 < bh && at(x0 + x, y0 + y + 1) != v;
            row += u32::from(right || down);
            let above = sums.get(y * (bw + 1) + x + 1).copied().unwrap_or(0);
            if let Some(cell) = sums.get_mut((y + 1) * (bw + 1) + x + 1) {
                *cell = above + row;
            }
        }
    }
    let sum = |x: usize, y: usize| sums.get(y * (bw + 1) + x).copied().unwrap_or(0);
    for (flag, &i) in flags.iter_mut().zip(pixels) {
        let (x, y) = (i % pw, i / pw);
        if x < x0 + reach || y < y0 + reach || x + reach > x1 || y + reach > y1 {
            continue;
        }
        // The square [x - reach, x + reach] x [y - reach, y + reach] in box coordinates.
        let (ax, ay, bx, by) = (
            x - reach - x0,
            y - reach - y0,
            x + reach - x0 + 1,
            y + reach - y0 + 1,
        );
        // Differences counted at the square's last row and column compare with pixels
        // just outside it: conservative.
        *flag = sum(bx, by) + sum(ax, ay) == sum(ax, by) + sum(bx, ay);
    }
    flags
}

/// The loop of [`Propagation::spread_uniform`] over one slot layout; `steps` in key units.
#[allow(clippy::too_many_arguments)]
fn spread_uniform_in<const N: usize>(
    labels: &mut Fast<'_, N>,
    queue: &mut BucketQueue,
    masks: &[u32],
    steps: &[(isize, f32)],
    forward: &Forward,
    bone_count: usize,
    k: usize,
    log_cut: f32,
) {
    while let Some(Entry { key, node, tag }) = queue.pop() {
        let i = node as usize;
        let (b, came_by) = ((tag & 0xffff) as usize, (tag >> 16) as usize);
        if b >= bone_count {
            continue;
        }
        let b = b as u16;
        if !labels.settle_fast(i, b, key, k, log_cut) {
            continue;
        }
        let bit = labels.settled_bit(b);
        let (inside, deep) = labels
            .pixels
            .get(i)
            .map_or((false, false), |px| (px.inside, px.deep));
        if deep && came_by > 0 {
            // The hot loop: three steps, unchecked (see `Forward`).
            let mut next = forward.after(came_by - 1);
            while next != 0 {
                let n = next.trailing_zeros() as usize;
                next &= next - 1;
                if let Some(&(offset, len)) = steps.get(n) {
                    let j = i.wrapping_add_signed(offset);
                    labels.offer_into(queue, j, b, bit, key + len, step_tag(b, n));
                }
            }
        } else if inside {
            // Every step open: unchecked.
            for (n, &(offset, len)) in steps.iter().enumerate() {
                let j = i.wrapping_add_signed(offset);
                labels.offer_into(queue, j, b, bit, key + len, step_tag(b, n));
            }
        } else {
            let mut open = masks.get(i).copied().unwrap_or(0);
            while open != 0 {
                let n = open.trailing_zeros() as usize;
                open &= open - 1;
                if let Some(&(offset, len)) = steps.get(n) {
                    if let Some(j) = i.checked_add_signed(offset) {
                        labels.offer_into(queue, j, b, bit, key + len, step_tag(b, n));
                    }
                }
            }
        }
    }
}

/// The scaled distances a vertex reads, from a pixel on its own triangles' side.
/// What a vertex reads from its pixels.
enum Lookup {
    /// The scaled distances of its best pixel.
    Keys(Vec<(u16, f32)>),
    /// It has opaque pixels, and no bone reaches them.
    Unreached,
    /// None of its pixels is opaque.
    OffPixels,
}

/// The mesh as slices, with each vertex's incident triangles.
#[derive(Clone, Copy)]
struct MeshRef<'a> {
    vertices: &'a [Vec2],
    triangles: &'a [[u32; 3]],
    incident: &'a [Vec<u32>],
}

fn lookup_vertex(
    grid: &Grid,
    labels: &Labels,
    bones: &[LocalBone],
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    incident: &[u32],
    v: Vec2,
) -> Lookup {
    let mut any_opaque = false;
    let mut nudged = Vec::with_capacity(incident.len() + 1);
    let mut centroids = Vec::with_capacity(incident.len());
    for &t in incident {
        let Some(tri) = triangles.get(t as usize) else {
            continue;
        };
        let mut c = Vec2::ZERO;
        for &i in tri {
            c += vertices.get(i as usize).copied().unwrap_or(v);
        }
        c /= 3.0;
        let dir = (c - v).normalize_or_zero();
        nudged.push(v + dir * (0.5f32).min(c.distance(v)));
        centroids.push(c);
    }
    if incident.is_empty() {
        nudged.push(v);
    }
    for candidates in [&nudged, &centroids] {
        let mut best: Option<(f32, usize)> = None;
        for p in candidates.iter() {
            let Some(i) = grid.index_checked(p.x.floor() as i64, p.y.floor() as i64) else {
                continue;
            };
            if !grid.is_opaque(i) {
                continue;
            }
            any_opaque = true;
            let mut min = f32::INFINITY;
            labels.for_each_settled(i, |_, key| min = min.min(key));
            if min.is_finite() && best.is_none_or(|(m, _)| min < m) {
                best = Some((min, i));
            }
        }
        if let Some((_, i)) = best {
            let mut keys = Vec::new();
            let (x, y) = grid.coords(i);
            // Add the sub-pixel offset from the pixel centre to the vertex.
            let offset = Grid::centre(x, y).distance(v).min(0.75);
            labels.for_each_settled(i, |b, key| {
                if let Some(lb) = bones.get(usize::from(b)) {
                    keys.push((b, key + offset / lb.smoothness));
                }
            });
            return Lookup::Keys(keys);
        }
    }
    if any_opaque {
        Lookup::Unreached
    } else {
        Lookup::OffPixels
    }
}

/// Gives each vertex with no opaque pixel (`off_pixels`) that a reached one leads to over
/// mesh edges (through such vertices only) the scaled distances of the nearest such vertex
/// (by path length over the edges, `L`), each plus `L / s` for its bone's smoothness `s`,
/// and marks it reached. One Dijkstra from every reached vertex at once. A vertex on opaque
/// pixels no bone reaches is another island's (a mesh may span a gap): it keeps its keys.
fn extend_over_mesh(
    keys: &mut [Vec<(u16, f32)>],
    reached: &mut [bool],
    off_pixels: &[bool],
    bones: &[LocalBone],
    mesh: MeshRef<'_>,
) {
    if !off_pixels.iter().any(|&o| o) {
        return;
    }
    let MeshRef {
        vertices,
        triangles,
        incident,
    } = mesh;
    let n = vertices.len().min(reached.len()).min(keys.len());
    // Per vertex: (path length, source); the heap pops the shortest first.
    let mut best: Vec<(f32, usize)> = reached
        .iter()
        .take(n)
        .enumerate()
        .map(|(v, &r)| {
            if r {
                (0.0, v)
            } else {
                (f32::INFINITY, usize::MAX)
            }
        })
        .collect();
    let mut heap: std::collections::BinaryHeap<_> = (0..n)
        .filter(|&v| reached.get(v) == Some(&true))
        .map(|v| std::cmp::Reverse((crate::sort::f32_key(0.0), v)))
        .collect();
    while let Some(std::cmp::Reverse((key, v))) = heap.pop() {
        let Some(&(l, source)) = best.get(v) else {
            continue;
        };
        if key > crate::sort::f32_key(l) {
            continue;
        }
        let around = incident.get(v).map(Vec::as_slice).unwrap_or_default();
        for &t in around {
            let Some(tri) = triangles.get(t as usize) else {
                continue;
            };
            for &u in tri {
                let u = u as usize;
                if u >= n || reached.get(u) == Some(&true) || off_pixels.get(u) != Some(&true) {
                    continue;
                }
                let (Some(&pv), Some(&pu)) = (vertices.get(v), vertices.get(u)) else {
                    continue;
                };
                let lu = l + pv.distance(pu);
                if let Some(slot) = best.get_mut(u).filter(|slot| lu < slot.0) {
                    *slot = (lu, source);
                    heap.push(std::cmp::Reverse((crate::sort::f32_key(lu), u)));
                }
            }
        }
    }
    for (v, &(l, source)) in best.iter().enumerate() {
        if reached.get(v) == Some(&true) || source == usize::MAX || !l.is_finite() {
            continue;
        }
        let Some(from) = keys.get(source) else {
            continue;
        };
        let extended: Vec<(u16, f32)> = from
            .iter()
            .map(|&(b, k)| {
                let s = bones.get(usize::from(b)).map_or(1.0, |lb| lb.smoothness);
                (b, k + l / s)
            })
            .collect();
        if let (Some(slot), Some(r)) = (keys.get_mut(v), reached.get_mut(v)) {
            *slot = extended;
            *r = true;
        }
    }
}

/// Connected components of the unreachable vertices over mesh edges.
fn islands_of(unreachable: &[u32], reached: &[bool], triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    if unreachable.is_empty() {
        return Vec::new();
    }
    let n = reached.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while let Some(&p) = parent.get(x) {
            if p == x {
                break;
            }
            let gp = parent.get(p).copied().unwrap_or(p);
            if let Some(slot) = parent.get_mut(x) {
                *slot = gp;
            }
            x = gp;
        }
        x
    }
    let is_out = |v: u32| reached.get(v as usize) == Some(&false);
    for tri in triangles {
        for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
            if is_out(a) && is_out(b) {
                let (ra, rb) = (find(&mut parent, a as usize), find(&mut parent, b as usize));
                if ra != rb {
                    if let Some(slot) = parent.get_mut(ra.max(rb)) {
                        *slot = ra.min(rb);
                    }
                }
            }
        }
    }
    let mut groups: HashMap<usize, Vec<u32>> = HashMap::new();
    for &v in unreachable {
        let r = find(&mut parent, v as usize);
        groups.entry(r).or_default().push(v);
    }
    let mut islands: Vec<Vec<u32>> = groups.into_values().collect();
    crate::sort::sort_by(&mut islands, |a, b| a.first().cmp(&b.first()));
    islands
}

/// Bone-heat style smoothing over the mesh: per bone, `(c L + M H) w = M H p` with `L` the
/// cotangent stiffness matrix, `M` the lumped mass, `H = 1 / max(d, 1)² + 1 / s²` from
/// each vertex's distance `d` to its nearest bone and that bone's smoothness `s`, `p` the
/// data term and `c = smoothing`.
fn smooth_over_mesh(
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    data: &[Vec<(u16, f32)>],
    nearest: &[(f32, f32)],
    bone_count: usize,
    smoothing: f32,
    epsilon: f32,
) -> Vec<Vec<(u16, f32)>> {
    let n = vertices.len();
    let (mass, adjacency) = fem_operators(vertices, triangles);
    // The screening `H`: the heat `1/d²` (1 within a pixel of a bone), and `1/s²`, which
    // ends a bone's reach a few smoothness lengths away. Both ends scale with `c` where
    // diffusion would outweigh them: the pin within a pixel of a bone is `max(c, 1)` and
    // the reach `c/s²`, so at any `c` a vertex on a bone keeps it (at c = 1e6 a vertex on
    // one arm of a U took half its weight from the other arm's bone) and the decay length
    // along a corridor stays `s`. In between, `1/d²` is not scaled: there larger `c`
    // spreads a joint wider. At c = 1 (the default) this is bone heat as it was.
    let c = smoothing;
    let screen: Vec<f32> = (0..n)
        .map(|i| {
            let (d, s) = nearest.get(i).copied().unwrap_or((1.0, 1.0));
            let heat = if !d.is_finite() {
                1.0e-8
            } else if d <= 1.0 {
                c.max(1.0)
            } else {
                1.0 / (d * d)
            };
            mass.get(i).copied().unwrap_or(1.0) * (heat + c / (s * s))
        })
        .collect();
    // A = diag(screen) + c L, applied matrix-free; Jacobi preconditioner diag(A).
    let diag: Vec<f32> = (0..n)
        .map(|i| {
            let off: f32 = adjacency
                .get(i)
                .map(|a| a.iter().map(|&(_, w)| w).sum())
                .unwrap_or(0.0);
            screen.get(i).copied().unwrap_or(1.0) + smoothing * off
        })
        .collect();
    let apply = |x: &[f32], y: &mut [f32]| {
        for (i, yi) in y.iter_mut().enumerate() {
            let xi = x.get(i).copied().unwrap_or(0.0);
            let mut acc = screen.get(i).copied().unwrap_or(1.0) * xi;
            if let Some(adj) = adjacency.get(i) {
                for &(j, w) in adj {
                    acc += smoothing * w * (xi - x.get(j as usize).copied().unwrap_or(0.0));
                }
            }
            *yi = acc;
        }
    };
    let mut out: Vec<Vec<(u16, f32)>> = vec![Vec::new(); n];
    let mut rhs = vec![0.0f32; n];
    let mut x = vec![0.0f32; n];
    for b in 0..bone_count as u16 {
        let mut any = false;
        for (i, list) in data.iter().enumerate() {
            let w = list.iter().find(|e| e.0 == b).map_or(0.0, |e| e.1);
            any |= w > 0.0;
            if let (Some(r), Some(xi)) = (rhs.get_mut(i), x.get_mut(i)) {
                *r = screen.get(i).copied().unwrap_or(1.0) * w;
                *xi = w;
            }
        }
        if !any {
            continue;
        }
        conjugate_gradient(&apply, &diag, &rhs, &mut x, 1000, 1e-5);
        for (i, &w) in x.iter().enumerate() {
            if w.is_finite() && w > epsilon * 0.01 {
                if let Some(list) = out.get_mut(i) {
                    list.push((b, w));
                }
            }
        }
    }
    for (list, original) in out.iter_mut().zip(data) {
        if list.is_empty() {
            list.clone_from(original);
        }
        normalize(list);
    }
    out
}

/// Below this exponential (geodesic) weight, a smoothed weight is scaled down in
/// proportion, so diffusion over the mesh never carries a bone further than the geodesic
/// rule does (where the geodesic weight is `e < ENVELOPE`, the weight becomes
/// `w * e / ENVELOPE`, at most `e` wherever `w <= ENVELOPE`). Joints, where both bones
/// have geodesic weights well above it, are left as smoothed.
const ENVELOPE: f32 = 0.05;

/// Applies [`ENVELOPE`] to smoothed lists with the exponential lists `full`; renormalizes.
fn geodesic_envelope(
    mut smoothed: Vec<Vec<(u16, f32)>>,
    full: &[Vec<(u16, f32)>],
) -> Vec<Vec<(u16, f32)>> {
    for (list, geodesic) in smoothed.iter_mut().zip(full) {
        let before = list.clone();
        for (b, w) in list.iter_mut() {
            let e = geodesic.iter().find(|g| g.0 == *b).map_or(0.0, |g| g.1);
            if e < ENVELOPE {
                *w *= e / ENVELOPE;
            }
        }
        list.retain(|&(_, w)| w.is_finite() && w > 0.0);
        if list.is_empty() {
            *list = if geodesic.is_empty() {
                before
            } else {
                geodesic.clone()
            };
        }
        normalize(list);
    }
    smoothed
}

/// Lumped mass per vertex and cotangent edge weights (negative ones clamped to 0).
fn fem_operators(vertices: &[Vec2], triangles: &[[u32; 3]]) -> (Vec<f32>, Vec<Vec<(u32, f32)>>) {
    let n = vertices.len();
    let mut mass = vec![0.0f32; n];
    let mut edges: HashMap<(u32, u32), f32> = HashMap::new();
    for tri in triangles {
        let p: Vec<Vec2> = tri
            .iter()
            .map(|&i| vertices.get(i as usize).copied().unwrap_or(Vec2::ZERO))
            .collect();
        let (Some(&a), Some(&b), Some(&c)) = (p.first(), p.get(1), p.get(2)) else {
            continue;
        };
        let area2 = (b - a).perp_dot(c - a).abs();
        if area2 <= 1e-9 {
            continue;
        }
        for &i in tri {
            if let Some(m) = mass.get_mut(i as usize) {
                *m += area2 / 6.0;
            }
        }
        // Cotangent of the angle at each corner, for the opposite edge.
        for (corner, (e0, e1)) in [(0usize, (1usize, 2usize)), (1, (2, 0)), (2, (0, 1))] {
            let (Some(&o), Some(&u), Some(&v)) = (p.get(corner), p.get(e0), p.get(e1)) else {
                continue;
            };
            let cot = (u - o).dot(v - o) / area2;
            let (Some(&iu), Some(&iv)) = (tri.get(e0), tri.get(e1)) else {
                continue;
            };
            let key = (iu.min(iv), iu.max(iv));
            *edges.entry(key).or_insert(0.0) += 0.5 * cot;
        }
    }
    let mean_mass = {
        let positive: Vec<f32> = mass.iter().copied().filter(|&m| m > 0.0).collect();
        if positive.is_empty() {
            1.0
        } else {
            positive.iter().sum::<f32>() / positive.len() as f32
        }
    };
    for m in &mut mass {
        if *m <= 0.0 {
            *m = mean_mass;
        }
    }
    let mut adjacency = vec![Vec::new(); n];
    for ((a, b), w) in edges {
        let w = w.max(0.0);
        if w > 0.0 {
            if let Some(l) = adjacency.get_mut(a as usize) {
                l.push((b, w));
            }
            if let Some(l) = adjacency.get_mut(b as usize) {
                l.push((a, w));
            }
        }
    }
    for l in &mut adjacency {
        crate::sort::sort_by(l, |a, b| a.0.cmp(&b.0));
    }
    (mass, adjacency)
}

/// Jacobi-preconditioned conjugate gradients for `A x = b`, starting from `x`.
fn conjugate_gradient(
    apply: &dyn Fn(&[f32], &mut [f32]),
    diag: &[f32],
    b: &[f32],
    x: &mut [f32],
    max_iterations: usize,
    tolerance: f32,
) {
    let n = b.len();
    let mut ax = vec![0.0f32; n];
    apply(x, &mut ax);
    let mut r: Vec<f32> = b.iter().zip(&ax).map(|(b, a)| b - a).collect();
    let precond = |r: &[f32]| -> Vec<f32> {
        r.iter()
            .zip(diag)
            .map(|(&r, &d)| if d > 0.0 { r / d } else { r })
            .collect()
    };
    let mut z = precond(&r);
    let mut p = z.clone();
    let mut rz: f64 = r
        .iter()
        .zip(&z)
        .map(|(&a, &b)| f64::from(a) * f64::from(b))
        .sum();
    let b_norm: f64 = b
        .iter()
        .map(|&v| f64::from(v) * f64::from(v))
        .sum::<f64>()
        .sqrt();
    if b_norm == 0.0 {
        return;
    }
    let mut ap = vec![0.0f32; n];
    for _ in 0..max_iterations {
        let r_norm: f64 = r
            .iter()
            .map(|&v| f64::from(v) * f64::from(v))
            .sum::<f64>()
            .sqrt();
        if r_norm <= f64::from(tolerance) * b_norm {
            break;
        }
        apply(&p, &mut ap);
        let pap: f64 = p
            .iter()
            .zip(&ap)
            .map(|(&a, &b)| f64::from(a) * f64::from(b))
            .sum();
        if pap <= 0.0 {
            break;
        }
        let alpha = (rz / pap) as f32;
        for ((xi, ri), (&pi, &api)) in x.iter_mut().zip(r.iter_mut()).zip(p.iter().zip(&ap)) {
            *xi += alpha * pi;
            *ri -= alpha * api;
        }
        z = precond(&r);
        let rz_new: f64 = r
            .iter()
            .zip(&z)
            .map(|(&a, &b)| f64::from(a) * f64::from(b))
            .sum();
        let beta = (rz_new / rz) as f32;
        rz = rz_new;
        for (pi, &zi) in p.iter_mut().zip(&z) {
            *pi = zi + beta * *pi;
        }
    }
}

/// How a brush's strength falls off from its centre to its radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Falloff {
    /// Full strength everywhere inside the radius.
    Constant,
    /// `1 - r/R`.
    Linear,
    /// Smoothstep `1 - (3t² - 2t³)` with `t = r/R` (the default).
    #[default]
    Smooth,
}

/// A circular brush in image pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Brush {
    /// Centre.
    pub centre: Vec2,
    /// Radius, > 0.
    pub radius: f32,
    /// Strength at the centre, `0..=1`.
    pub strength: f32,
    /// Falloff from centre to radius.
    pub falloff: Falloff,
}

/// What a brush stroke does to the chosen bone's weight `w` at a vertex with brush
/// factor `f = strength * falloff(r / radius)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum BrushOp {
    /// `w ← w + f (value - w)`.
    Set(f32),
    /// `w ← w + f`.
    Add,
    /// `w ← w - f`.
    Subtract,
    /// `w ← w + f (mean of w over the vertex's mesh neighbours - w)`.
    Smooth,
}

impl Weights {
    /// Edits `bone`'s weight at the vertices inside `brush`, keeping every sum at 1.
    ///
    /// The new weight is clamped to `[0, 1 - Σ locked]`; the other unlocked bones of the
    /// vertex are rescaled to fill the rest in proportion to their weights. `locked`
    /// bones keep their weights exactly (`bone` itself may not be among them). If the vertex has no other
    /// unlocked bone, the freed weight goes to the other unlocked bones of its mesh
    /// neighbours (in proportion to their summed weights, within the free slots), and if
    /// there are none either the edited bone keeps all that is left (so a lone bone stays
    /// at 1). Adding a bone to a vertex whose `K` slots are full replaces its lightest
    /// unlocked bone. All edits of one call read the weights as they were before it.
    /// Returns how many vertices changed.
    ///
    /// # Errors
    /// [`WeightError::UnknownBone`], [`WeightError::BadBrush`] for `bone` in `locked`, a
    /// non-finite or non-positive radius, a strength outside `0..=1` or a `Set` value
    /// outside `0..=1`,
    /// [`WeightError::LockMismatch`] if `vertices` does not match the weights, or
    /// [`WeightError::BadTriangle`].
    pub fn apply_brush(
        &mut self,
        vertices: &[Vec2],
        triangles: &[[u32; 3]],
        bone: u16,
        op: BrushOp,
        brush: &Brush,
        locked: &[u16],
    ) -> Result<usize, WeightError> {
        if usize::from(bone) >= self.bone_count {
            return Err(WeightError::UnknownBone { bone });
        }
        if locked.contains(&bone) {
            return Err(WeightError::BadBrush {
                message: format!("bone {bone} is locked: a locked bone's weights stay as they are"),
            });
        }
        if !(brush.radius.is_finite() && brush.radius > 0.0 && brush.centre.is_finite()) {
            return Err(WeightError::BadBrush {
                message: format!(
                    "centre must be finite and radius above 0, got radius {}",
                    brush.radius
                ),
            });
        }
        if !(0.0..=1.0).contains(&brush.strength) {
            return Err(WeightError::BadBrush {
                message: format!("strength must be 0 to 1, got {}", brush.strength),
            });
        }
        if let BrushOp::Set(v) = op {
            if !(0.0..=1.0).contains(&v) {
                return Err(WeightError::BadBrush {
                    message: format!("set value must be 0 to 1, got {v}"),
                });
            }
        }
        if vertices.len() != self.vertex_count() {
            return Err(WeightError::LockMismatch {
                message: format!(
                    "the weights have {} vertices, {} positions given",
                    self.vertex_count(),
                    vertices.len()
                ),
            });
        }
        if let Some(index) = triangles
            .iter()
            .position(|t| t.iter().any(|&i| i as usize >= vertices.len()))
        {
            return Err(WeightError::BadTriangle { index });
        }
        let neighbours = {
            let mut nb = vec![Vec::new(); vertices.len()];
            for tri in triangles {
                for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
                    if let Some(l) = nb.get_mut(a as usize) {
                        l.push(b);
                    }
                    if let Some(l) = nb.get_mut(b as usize) {
                        l.push(a);
                    }
                }
            }
            // Each neighbour once: one across an edge two triangles share was in twice,
            // which weighted it double in a smoothing mean and in the fill.
            for l in &mut nb {
                crate::sort::sort_u32(l);
                l.dedup();
            }
            nb
        };
        let before = self.clone();
        let mut changed = 0;
        for (v, &p) in vertices.iter().enumerate() {
            let r = p.distance(brush.centre);
            if r.is_nan() || r > brush.radius {
                continue;
            }
            let t = r / brush.radius;
            let fall = match brush.falloff {
                Falloff::Constant => 1.0,
                Falloff::Linear => 1.0 - t,
                Falloff::Smooth => 1.0 - t * t * (3.0 - 2.0 * t),
            };
            let f = brush.strength * fall;
            if f <= 0.0 {
                continue;
            }
            let old = before.weight(v, bone);
            let target = match op {
                BrushOp::Set(value) => old + f * (value - old),
                BrushOp::Add => old + f,
                BrushOp::Subtract => old - f,
                BrushOp::Smooth => {
                    let nb = neighbours.get(v).map(Vec::as_slice).unwrap_or_default();
                    if nb.is_empty() {
                        old
                    } else {
                        let mean = nb
                            .iter()
                            .map(|&j| before.weight(j as usize, bone))
                            .sum::<f32>()
                            / nb.len() as f32;
                        old + f * (mean - old)
                    }
                }
            };
            // Where the weight goes if the vertex has no other unlocked bone: the mean of
            // its neighbours' other unlocked bones.
            let mut fill: Vec<(u16, f32)> = Vec::new();
            for &j in neighbours.get(v).map(Vec::as_slice).unwrap_or_default() {
                for (b, w) in before.influences(j as usize) {
                    if b == bone || locked.contains(&b) {
                        continue;
                    }
                    match fill.iter_mut().find(|e| e.0 == b) {
                        Some(e) => e.1 += w,
                        None => fill.push((b, w)),
                    }
                }
            }
            sort_desc(&mut fill);
            let edit = Edit {
                bone,
                target,
                locked,
                k: self.stride,
                fill,
            };
            if let Some(list) = rebalance(&before, v, &edit) {
                // Counted when the weights differ, not when a stroke only touched the
                // vertex (a lone bone at 1 stays at 1).
                let by_bone = |mut l: Vec<(u16, f32)>| {
                    crate::sort::sort_by(&mut l, |a, b| a.0.cmp(&b.0));
                    l
                };
                if by_bone(list.clone()) != by_bone(before.influences(v).collect()) {
                    self.set_vertex(v, &list);
                    changed += 1;
                }
            }
        }
        Ok(changed)
    }
}

/// One vertex's edit: the bone, its target weight, the locked bones, `K`, and where
/// freed weight goes when the vertex has no other unlocked bone.
struct Edit<'a> {
    bone: u16,
    target: f32,
    locked: &'a [u16],
    k: usize,
    fill: Vec<(u16, f32)>,
}

/// The vertex's list with `bone` at `target` and the other unlocked bones rescaled.
fn rebalance(weights: &Weights, v: usize, edit: &Edit<'_>) -> Option<Vec<(u16, f32)>> {
    let Edit {
        bone,
        target,
        locked,
        k,
        ref fill,
    } = *edit;
    let mut list: Vec<(u16, f32)> = weights.influences(v).collect();
    let is_locked = |b: u16| b != bone && locked.contains(&b);
    let locked_sum: f32 = list.iter().filter(|e| is_locked(e.0)).map(|e| e.1).sum();
    let room = (1.0 - locked_sum).max(0.0);
    let mut t = target.clamp(0.0, room);
    if !list.iter().any(|e| e.0 == bone) {
        if t <= 0.0 {
            return None;
        }
        if list.len() >= k {
            // Replace the lightest unlocked other bone.
            let lightest = list
                .iter()
                .enumerate()
                .filter(|(_, e)| !is_locked(e.0))
                .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
                .map(|(i, _)| i)?;
            list.remove(lightest);
        }
        list.push((bone, 0.0));
    }
    let mut others_sum: f32 = list
        .iter()
        .filter(|e| e.0 != bone && !is_locked(e.0))
        .map(|e| e.1)
        .sum();
    let rest = room - t;
    if others_sum <= 0.0 && rest > 0.0 {
        // Nothing to rescale: hand the rest to the neighbours' bones, if any. A bone going
        // to 0 frees its slot (with one influence, it is the only one).
        let freed = usize::from(t <= 0.0);
        let slots = (k + freed).saturating_sub(list.len());
        let chosen: Vec<(u16, f32)> = fill
            .iter()
            .filter(|e| !list.iter().any(|l| l.0 == e.0))
            .take(slots)
            .copied()
            .collect();
        let share: f32 = chosen.iter().map(|e| e.1).sum();
        if share > 0.0 {
            list.extend(chosen);
            others_sum = share;
        } else {
            t = room;
        }
    }
    for e in &mut list {
        if e.0 == bone {
            e.1 = t;
        } else if !is_locked(e.0) && others_sum > 0.0 {
            e.1 *= rest / others_sum;
        }
    }
    list.retain(|e| e.1 > 0.0);
    if list.is_empty() {
        return None;
    }
    // Rounded back to a sum of 1 through the unlocked weights only, so the locked ones
    // keep their bits.
    let locked_sum: f32 = list.iter().filter(|e| is_locked(e.0)).map(|e| e.1).sum();
    let free_sum: f32 = list.iter().filter(|e| !is_locked(e.0)).map(|e| e.1).sum();
    if free_sum > 0.0 && locked_sum < 1.0 {
        let scale = (1.0 - locked_sum) / free_sum;
        for e in list.iter_mut().filter(|e| !is_locked(e.0)) {
            e.1 *= scale;
        }
    } else {
        normalize(&mut list);
    }
    sort_desc(&mut list);
    Some(list)
}

/// JSON names of [`Metric`]'s and [`WeightMode`]'s variants, in their order.
const METRICS: &[&str] = &["chamfer", "manhattan", "straightLine"];
const MODES: &[&str] = &["geodesic", "smoothed"];

/// Reads the JS and document names (`smoothness`, `influences`, `epsilon`, `metric`
/// (`"chamfer"`, `"manhattan"`, `"straightLine"`), `mode` (`"geodesic"`, `"smoothed"`),
/// `smoothing`), every one optional (`null` is absent): the rest keep their defaults.
/// Allowed bones are per layer and not read here. Values are checked by [`compute_weights`].
impl crate::json::FromJson for WeightOptions {
    fn from_json(r: &mut crate::json::Reader<'_>) -> Result<Self, crate::json::JsonError> {
        crate::json::read_fields!(r, "struct WeightOptions", {
            smoothness: "smoothness", influences: "influences", epsilon: "epsilon",
            metric: "metric", mode: "mode", smoothing: "smoothing",
        });
        let mut o = WeightOptions::default();
        o.smoothness = smoothness.flatten().unwrap_or(o.smoothness);
        o.max_influences = influences.flatten().unwrap_or(o.max_influences);
        o.epsilon = epsilon.flatten().unwrap_or(o.epsilon);
        if let Some(MetricName(m)) = metric.flatten() {
            o.metric = m;
        }
        if let Some(ModeName(m)) = mode.flatten() {
            o.mode = m;
        }
        o.smoothing = smoothing.flatten().unwrap_or(o.smoothing);
        Ok(o)
    }
}

/// Writes every option but the allowed bones by its JS name.
impl crate::json::ToJson for WeightOptions {
    fn to_json(&self, w: &mut crate::json::Writer) {
        let metric = match self.metric {
            Metric::Chamfer => "chamfer",
            Metric::Manhattan => "manhattan",
            Metric::StraightLine => "straightLine",
        };
        let mode = match self.mode {
            WeightMode::Geodesic => "geodesic",
            WeightMode::Smoothed => "smoothed",
        };
        w.object(|o| {
            o.field("smoothness", &self.smoothness)
                .field("influences", &self.max_influences)
                .field("epsilon", &self.epsilon)
                .field("metric", metric)
                .field("mode", mode)
                .field("smoothing", &self.smoothing);
        });
    }
}

/// A [`Metric`] read by its JSON name.
struct MetricName(Metric);

impl crate::json::FromJson for MetricName {
    fn from_json(r: &mut crate::json::Reader<'_>) -> Result<Self, crate::json::JsonError> {
        Ok(MetricName(match r.variant("enum Metric", METRICS)? {
            0 => Metric::Chamfer,
            1 => Metric::Manhattan,
            _ => Metric::StraightLine,
        }))
    }
}

/// A [`WeightMode`] read by its JSON name.
struct ModeName(WeightMode);

impl crate::json::FromJson for ModeName {
    fn from_json(r: &mut crate::json::Reader<'_>) -> Result<Self, crate::json::JsonError> {
        Ok(ModeName(match r.variant("enum WeightMode", MODES)? {
            0 => WeightMode::Geodesic,
            _ => WeightMode::Smoothed,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::{uniform_neighbourhoods, LocalBone, Propagation};
    use crate::distance::tests::{blob_mask, Rng};
    use crate::distance::{distance_field, Forward, Grid, Metric, Stencil};
    use crate::mask::Mask;
    use glam::Vec2;

    crate::both_targets! {
        /// `uniform_neighbourhoods` against a look at every square, on fixed-seed grids of
        /// patches with specks: `true` only where the whole square holds the pixel's bits,
        /// and `true` wherever the square one pixel wider does too.
        fn uniform_neighbourhoods_match_a_look_at_each_square() {
            let (mut found, mut uniform_wider) = (0usize, 0usize);
            for seed in 1..=40u64 {
                let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
                let (pw, ph) = (8 + rng.below(40) as usize, 8 + rng.below(40) as usize);
                let (sx, sy) = (1 + rng.below(12) as usize, 1 + rng.below(12) as usize);
                let mut bits: Vec<u32> = (0..pw * ph)
                    .map(|i| ((i % pw / sx + 2 * (i / pw / sy)) % 3) as u32)
                    .collect();
                for _ in 0..rng.below(6) {
                    let i = rng.below((pw * ph) as u64) as usize;
                    bits[i] ^= 8;
                }
                let reach = 1 + rng.below(3) as usize;
                let pixels: Vec<usize> = (0..pw * ph).filter(|_| rng.below(3) == 0).collect();
                let flags = uniform_neighbourhoods(&bits, pw, reach, &pixels);
                assert_eq!(flags.len(), pixels.len());
                // Some(all equal) for a square inside the grid, None past its edge.
                let square = |i: usize, r: usize| {
                    let (x, y) = (i % pw, i / pw);
                    if x < r || y < r || x + r >= pw || y + r >= ph {
                        return None;
                    }
                    Some((y - r..=y + r).all(|yy| (x - r..=x + r).all(|xx| bits[yy * pw + xx] == bits[i])))
                };
                for (&i, &flag) in pixels.iter().zip(&flags) {
                    if flag {
                        assert_eq!(square(i, reach), Some(true), "seed {seed}, pixel {i}");
                        found += 1;
                    }
                    if square(i, reach + 1) == Some(true) {
                        assert!(flag, "seed {seed}, pixel {i}: a uniform square missed");
                        uniform_wider += 1;
                    }
                }
            }
            assert!(found > 400 && uniform_wider > 200, "{found} {uniform_wider}");
        }

        /// The table a propagation uses is the one [`Forward::new`] builds for the metric's
        /// stencil, built once and kept.
        fn forward_table_is_built_once_per_metric() {
            let mask = Mask::from_alpha(8, 8, vec![255; 64], 128).unwrap();
            let grid = Grid::new(&mask);
            for metric in [Metric::Chamfer, Metric::Manhattan] {
                let stencil = Stencil::new(&grid, metric);
                let kept = Forward::of(metric, &stencil);
                let fresh = Forward::new(&stencil);
                assert_eq!(kept.sets, fresh.sets, "{metric:?}");
                assert_eq!(kept.radius, fresh.radius, "{metric:?}");
                assert!(std::ptr::eq(kept, Forward::of(metric, &stencil)), "{metric:?}");
            }
            let chamfer = Stencil::new(&grid, Metric::Chamfer);
            assert_eq!(Forward::of(Metric::Chamfer, &chamfer).sets.len(), 32);
        }

        /// The chamfer stencil's forward steps: each direction and its two neighbours.
        fn forward_steps_are_a_direction_and_its_neighbours() {
            let mask = Mask::from_alpha(8, 8, vec![255; 64], 128).unwrap();
            let grid = Grid::new(&mask);
            let stencil = Stencil::new(&grid, Metric::Chamfer);
            let forward = Forward::new(&stencil);
            assert_eq!(forward.sets.len(), 32);
            let angle = |n: usize| {
                let (dx, dy) = stencil.steps[n].delta;
                f64::from(dy).atan2(f64::from(dx))
            };
            for (n, &set) in forward.sets.iter().enumerate() {
                assert_eq!(set.count_ones(), 3, "step {n}: {set:#034b}");
                assert!(set & (1 << n) != 0, "step {n} keeps itself");
                // The other two are the nearest directions on either side.
                let mut others: Vec<f64> = (0..32)
                    .filter(|&m| m != n && set & (1 << m) != 0)
                    .map(|m| (angle(m) - angle(n) + 3.0 * std::f64::consts::PI) % (2.0 * std::f64::consts::PI) - std::f64::consts::PI)
                    .collect();
                others.sort_by(f64::total_cmp);
                assert!(others[0] < 0.0 && others[1] > 0.0, "step {n}: {others:?}");
                let nearest = |sign: f64| {
                    (0..32)
                        .filter(|&m| m != n)
                        .map(|m| (angle(m) - angle(n) + 3.0 * std::f64::consts::PI) % (2.0 * std::f64::consts::PI) - std::f64::consts::PI)
                        .filter(|d| d * sign > 0.0)
                        .map(f64::abs)
                        .fold(f64::INFINITY, f64::min)
                };
                assert!((others[1] - nearest(1.0)).abs() < 1e-12 && (-others[0] - nearest(-1.0)).abs() < 1e-12);
            }
            assert!((3..=12).contains(&forward.radius), "{}", forward.radius);
        }

        /// Without pruning (every bone kept at every pixel), the all-bones propagation, which
        /// spreads a label at a deep pixel along three steps only, gives every pixel every
        /// bone's distance to the bit, as one full pass per bone (every step from every
        /// pixel) does. Blobs with holes and notches, so labels bend round corners and deep
        /// pixels lie next to shallow ones.
        fn forward_steps_give_the_full_fields_to_the_bit() {
            let mut deep_pixels = 0usize;
            for seed in 1..=40u64 {
                let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
                let mask = blob_mask(&mut rng);
                let (w, h) = (mask.width(), mask.height());
                let n = 2 + rng.below(4) as usize;
                let bones: Vec<LocalBone> = (0..n)
                    .map(|b| {
                        let p = |rng: &mut Rng, side: u32| rng.below(u64::from(side)) as f32 + 0.5;
                        LocalBone {
                            index: b as u16,
                            head: Vec2::new(p(&mut rng, w), p(&mut rng, h)),
                            tail: Vec2::new(p(&mut rng, w), p(&mut rng, h)),
                            smoothness: 1.0,
                        }
                    })
                    .collect();
                let fields: Vec<_> = bones
                    .iter()
                    .map(|b| distance_field(&mask, b.head, b.tail, Metric::Chamfer).unwrap())
                    .collect();
                let prop = Propagation::run(&mask, Metric::Chamfer, bones, n, f32::INFINITY);
                for y in 0..i64::from(h) {
                    for x in 0..i64::from(w) {
                        let i = prop.grid.index(x, y);
                        if !mask.is_opaque(x, y) {
                            continue;
                        }
                        if prop.labels.pixels[i].deep {
                            deep_pixels += 1;
                        }
                        let mut got = vec![f32::INFINITY; n];
                        prop.labels.for_each_settled(i, |b, key| got[usize::from(b)] = key);
                        for (b, field) in fields.iter().enumerate() {
                            let want = field.get(x, y).unwrap();
                            assert_eq!(
                                got[b].to_bits(),
                                want.to_bits(),
                                "seed {seed} ({w}x{h}), bone {b} at ({x}, {y}): {} vs {want}",
                                got[b]
                            );
                        }
                    }
                }
            }
            assert!(deep_pixels > 10_000, "{deep_pixels} deep pixels");
        }

        /// With pruning (`K` below the bone count, the `epsilon` cut), more than 32 bones,
        /// mixed smoothness, the Manhattan metric and moved bones, every pixel's settled
        /// labels are the same to the bit as with every step taken from every pixel.
        fn forward_steps_change_no_label_with_pruning_and_moved_bones() {
            let labels = |prop: &Propagation| {
                let mut out = Vec::new();
                for i in 0..prop.grid.len() {
                    let mut v = Vec::new();
                    prop.labels.for_each_settled(i, |b, key| v.push((b, key.to_bits())));
                    v.sort_unstable();
                    out.push(v);
                }
                out
            };
            let run = |mask: &Mask, metric, bones: &[LocalBone], k, cut, every: bool| {
                crate::distance::EVERY_STEP.with(|c| c.set(every));
                let bones = bones
                    .iter()
                    .map(|b| LocalBone { index: b.index, head: b.head, tail: b.tail, smoothness: b.smoothness })
                    .collect();
                let prop = Propagation::run(mask, metric, bones, k, cut);
                crate::distance::EVERY_STEP.with(|c| c.set(false));
                prop
            };
            for seed in 1..=24u64 {
                let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 3);
                let mask = blob_mask(&mut rng);
                let (w, h) = (mask.width(), mask.height());
                let n = [3usize, 6, 12, 40][rng.below(4) as usize];
                let s = [1.0f32, 0.37, 3.0][rng.below(3) as usize];
                let mixed = seed % 6 == 5;
                let point = |rng: &mut Rng| {
                    Vec2::new(rng.below(u64::from(w)) as f32 + 0.5, rng.below(u64::from(h)) as f32 + 0.5)
                };
                let bones: Vec<LocalBone> = (0..n)
                    .map(|b| LocalBone {
                        index: b as u16,
                        head: point(&mut rng),
                        tail: point(&mut rng),
                        smoothness: if mixed { 0.5 + (b % 3) as f32 } else { s },
                    })
                    .collect();
                let k = 1 + rng.below(4) as usize;
                let cut = if rng.below(2) == 0 { super::log_cut(1e-3) } else { f32::INFINITY };
                let metric = if seed % 4 == 3 { Metric::Manhattan } else { Metric::Chamfer };
                let mut fewer = run(&mask, metric, &bones, k, cut, false);
                let mut every = run(&mask, metric, &bones, k, cut, true);
                assert!(labels(&fewer) == labels(&every), "seed {seed}: n={n} k={k} cut={cut} {metric:?}");
                for m in 0..3 {
                    let bi = rng.below(n as u64) as usize;
                    let head = point(&mut rng);
                    let tail = head + Vec2::new(rng.below(20) as f32 - 10.0, rng.below(20) as f32 - 10.0);
                    fewer.move_bone(bi, head, tail);
                    every.move_bone(bi, head, tail);
                    assert!(labels(&fewer) == labels(&every), "seed {seed}, move {m}");
                }
            }
        }
    }
}
