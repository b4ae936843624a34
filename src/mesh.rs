//! Stage 2b: a triangle mesh of a sprite's opaque part, with a quality report.
//!
//! [`build_mesh`] traces the mask ([`crate::outline::trace`]), drops islands and holes
//! below the minimum areas, simplifies the rings with the guarantees of
//! [`crate::outline::simplify`], and triangulates the result with spade's constrained
//! Delaunay triangulation and Delaunay refinement (Ruppert/Chew), outer faces and holes
//! excluded. Refinement only subdivides the outline's edges, so the mesh covers exactly
//! the simplified outline's area.
//!
//! ## Guarantees at every setting
//!
//! - **Coverage**: every pixel with alpha at or above the threshold has its centre inside
//!   a triangle, except pixels of islands dropped as specks (reported).
//! - **Topology**: the mesh has as many boundary loops as the mask after dropping
//!   (islands plus holes, with [`crate::mask`]'s corner rule: two solid corners touching
//!   at a point stay apart, a one-pixel diagonal stroke stays one piece). Gaps stay open,
//!   nothing is welded.
//! - **Tolerance**: the mesh outline is within `tolerance` pixels of the traced outline.
//! - **No transparent pixel inside** either, unless a hole was filled: simplification
//!   moves no pixel centre across the outline, so with nothing dropped the mesh covers
//!   exactly the opaque pixel centres (IoU 1 by pixel centres).
//! - The minimum angle is the requested one unless the outline itself has a sharper
//!   corner or the vertex budget runs out; both cases are reported as warnings.
//! - Outline vertices closer than `min_vertex_spacing` to a ring neighbour are removed
//!   wherever the guarantees above allow. Refinement may still put vertices closer near
//!   features one or two pixels wide; the report counts such edges.
//!
//! Tracing and simplification are hand-written (see [`crate::outline`]); triangulation
//! and refinement are spade's.
//!
//! ## Conventions
//!
//! Positions are image pixels: x right, y down, origin at the image's top-left corner.
//! UVs are `position / (width, height)`, in `0..=1`. Every triangle `[a, b, c]` is
//! **counter-clockwise as seen on screen** (y down): walking a → b → c turns left as the
//! image is displayed. In raw pixel coordinates that is a *negative* cross product,
//! `(b - a).x * (c - a).y - (b - a).y * (c - a).x < 0` (it would be positive with y up).
//! Boundary loops keep the mesh on their left as seen on screen: an island's outer loop
//! runs counter-clockwise on screen, a hole's loop clockwise. Each island's outer loop
//! comes first, followed by its holes.
//!
//! ## Edge cases
//!
//! | input | result |
//! | --- | --- |
//! | fully transparent image, or every island dropped | `Ok`, empty mesh, [`MeshWarning::Empty`] |
//! | single opaque pixel | dropped as a speck at the default `min_island_area` 16 (reported); meshed as a small diamond with `min_island_area` 0 |
//! | entirely opaque image | one loop along the image border; the four corners are cut by marching squares (each pixel centre is covered) |
//! | 1xN or Nx1 image | meshed like any other |
//! | two solid areas touching only at a corner | two islands: no triangle crosses the contact, and the distance fields keep them apart too |
//! | a one-pixel diagonal stroke, or one ending at an area's corner | one island with a narrow neck at each corner contact |
//! | options out of range | [`MeshError`] naming the option |
//! | refinement out of budget | `Ok`: refined again at lower angles (30, 25, 20, 15, 10, 0 degrees) until one completes, [`MeshWarning::AngleLowered`]; if none does, the one with the largest smallest angle and [`MeshWarning::RefinementIncomplete`] |
//!
//! ```
//! use sprite_rig::mesh::{build_mesh, MeshOptions};
//! use sprite_rig::Mask;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A 24x16 image with an opaque 16x8 rectangle.
//! let (w, h) = (24u32, 16u32);
//! let mut alpha = vec![0u8; (w * h) as usize];
//! for y in 4..12 {
//!     for x in 4..20 {
//!         alpha[y * w as usize + x] = 255;
//!     }
//! }
//! let mask = Mask::from_alpha(w, h, alpha, 128)?;
//! let mesh = build_mesh(&mask, &MeshOptions::default().with_min_angle_deg(25.0))?;
//! let q = mesh.quality();
//! assert_eq!(q.opaque_pixels_outside, 0);
//! assert_eq!((q.mesh_loops, q.mask_loops), (1, 1));
//! assert!(q.min_angle_deg >= 25.0);
//! assert_eq!(mesh.boundary_loops().len(), 1);
//!
//! // Out-of-range options are typed errors.
//! let err = build_mesh(&mask, &MeshOptions::default().with_min_angle_deg(40.0)).unwrap_err();
//! assert_eq!(err.to_string(), "min angle 40 degrees is out of range: must be 0 to 34");
//! # Ok(())
//! # }
//! ```

use crate::limits::{self, Limit, LimitError};
use crate::mask::{Mask, PixelRect};
use crate::outline::{self, RegionFate, RegionKind, RingKind, SimplifyOptions};
use glam::DVec2;
use spade::Triangulation;
use spade::{AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters};
use std::collections::{HashMap, HashSet};
use std::fmt;

/// Largest accepted minimum angle, in degrees: above it Delaunay refinement may not end.
pub const MAX_MIN_ANGLE_DEG: f64 = 34.0;

/// Accepted interior vertex spacings, in pixels ([`MeshOptions::with_interior_spacing`]):
/// the triangle area of any of them is a finite number > 0.
const INTERIOR_SPACING_RANGE: std::ops::RangeInclusive<f64> = 1e-154..=1e154;

/// Options of [`build_mesh`]. Start from [`MeshOptions::default`] and chain `with_*`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MeshOptions {
    /// Alpha threshold (opaque means alpha >= threshold), 1..=255. Default `None`: the
    /// mask's own threshold, which is 128 for masks made with the default.
    pub threshold: Option<u8>,
    /// Largest distance in pixels between the mesh outline and the traced outline.
    /// Default 1.0; must be finite and >= 0.
    pub tolerance: f64,
    /// Minimum triangle angle in degrees that refinement aims for. Default 25; must be
    /// 0 to [`MAX_MIN_ANGLE_DEG`] (34). 0 turns angle refinement off.
    pub min_angle_deg: f64,
    /// Largest triangle area in square pixels. Default `None` (no limit: triangle size
    /// follows the outline's features); must be finite and > 0. Also set from a spacing by
    /// [`MeshOptions::with_interior_spacing`].
    pub max_triangle_area: Option<f64>,
    /// Most vertices the mesh may have, outline included: the step budget of refinement.
    /// Default 20 000; must be 1 to [`crate::limits::MAX_VERTICES`] (1 000 000).
    /// Refinement stops there (see [`MeshWarning::AngleLowered`] and
    /// [`MeshWarning::RefinementIncomplete`]); an outline that alone has more vertices is
    /// still meshed, unrefined, with [`MeshWarning::OutlineOverBudget`].
    pub vertex_budget: usize,
    /// Islands with fewer opaque pixels are dropped (reported). Default 16. An island
    /// touching others at a corner where [`crate::mask`]'s corner rule keeps them apart is
    /// measured with them, so a small part touching a larger one at a point is kept.
    pub min_island_area: u64,
    /// Holes with fewer transparent pixels are filled (reported). Default 16.
    pub min_hole_area: u64,
    /// Keep holes; when false every hole is filled (reported). Default true.
    pub keep_holes: bool,
    /// Outline vertices closer than this (px) to a neighbour are removed where the
    /// guarantees allow. Default 2.0; must be finite and >= 0.
    pub min_vertex_spacing: f64,
    /// A spacing [`MeshOptions::with_interior_spacing`] was given outside
    /// [`INTERIOR_SPACING_RANGE`], kept so that [`MeshOptions::validate`] names it rather
    /// than the area it made. `None` once a valid spacing or
    /// [`MeshOptions::with_max_triangle_area`] sets the area again.
    invalid_interior_spacing: Option<f64>,
}

impl Default for MeshOptions {
    fn default() -> Self {
        Self {
            threshold: None,
            tolerance: 1.0,
            min_angle_deg: 25.0,
            max_triangle_area: None,
            vertex_budget: 20_000,
            min_island_area: 16,
            min_hole_area: 16,
            keep_holes: true,
            min_vertex_spacing: 2.0,
            invalid_interior_spacing: None,
        }
    }
}

impl MeshOptions {
    /// Sets the alpha threshold (default: the mask's own, 128 unless made otherwise).
    #[must_use]
    pub fn with_threshold(mut self, threshold: u8) -> Self {
        self.threshold = Some(threshold);
        self
    }

    /// Sets the outline tolerance in pixels (default 1.0).
    #[must_use]
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Sets the minimum angle in degrees (default 25, at most 34).
    #[must_use]
    pub fn with_min_angle_deg(mut self, degrees: f64) -> Self {
        self.min_angle_deg = degrees;
        self
    }

    /// Sets the largest triangle area in square pixels, finite and > 0 (default: no
    /// limit). Replaces an area set by [`MeshOptions::with_interior_spacing`], valid or not.
    #[must_use]
    pub fn with_max_triangle_area(mut self, area: f64) -> Self {
        self.max_triangle_area = Some(area);
        self.invalid_interior_spacing = None;
        self
    }

    /// Sets the largest triangle area from an interior vertex spacing in pixels: the
    /// area of an equilateral triangle with that side, `spacing² · √3 / 4` (default: no
    /// limit). The spacing must be 1e-154 to 1e154 pixels; any other (negative, zero, NaN,
    /// infinite, or one whose area would overflow or round to 0) makes
    /// [`MeshOptions::validate`] and [`build_mesh`] fail with
    /// [`MeshError::InvalidInteriorSpacing`], until a valid spacing or
    /// [`MeshOptions::with_max_triangle_area`] replaces it.
    #[must_use]
    pub fn with_interior_spacing(mut self, spacing: f64) -> Self {
        self.max_triangle_area = Some(spacing * spacing * 3f64.sqrt() / 4.0);
        self.invalid_interior_spacing =
            (!INTERIOR_SPACING_RANGE.contains(&spacing)).then_some(spacing);
        self
    }

    /// Sets the vertex budget (default 20 000).
    #[must_use]
    pub fn with_vertex_budget(mut self, budget: usize) -> Self {
        self.vertex_budget = budget;
        self
    }

    /// Sets the smallest kept island, in opaque pixels (default 16).
    #[must_use]
    pub fn with_min_island_area(mut self, pixels: u64) -> Self {
        self.min_island_area = pixels;
        self
    }

    /// Sets the smallest kept hole, in transparent pixels (default 16).
    #[must_use]
    pub fn with_min_hole_area(mut self, pixels: u64) -> Self {
        self.min_hole_area = pixels;
        self
    }

    /// Keeps (default) or fills holes.
    #[must_use]
    pub fn with_keep_holes(mut self, keep: bool) -> Self {
        self.keep_holes = keep;
        self
    }

    /// Sets the minimum outline vertex spacing in pixels (default 2.0).
    #[must_use]
    pub fn with_min_vertex_spacing(mut self, spacing: f64) -> Self {
        self.min_vertex_spacing = spacing;
        self
    }

    /// Checks every option against its documented range.
    ///
    /// # Errors
    /// The [`MeshError`] of the first option out of range.
    pub fn validate(&self) -> Result<(), MeshError> {
        if self.threshold == Some(0) {
            return Err(MeshError::ZeroThreshold);
        }
        if !self.tolerance.is_finite() || self.tolerance < 0.0 {
            return Err(MeshError::InvalidTolerance(self.tolerance));
        }
        if !self.min_angle_deg.is_finite()
            || self.min_angle_deg < 0.0
            || self.min_angle_deg > MAX_MIN_ANGLE_DEG
        {
            return Err(MeshError::MinAngleOutOfRange(self.min_angle_deg));
        }
        if let Some(s) = self.invalid_interior_spacing {
            return Err(MeshError::InvalidInteriorSpacing(s));
        }
        if let Some(a) = self.max_triangle_area {
            if !a.is_finite() || a <= 0.0 {
                return Err(MeshError::InvalidMaxArea(a));
            }
        }
        if self.vertex_budget == 0 {
            return Err(MeshError::ZeroVertexBudget);
        }
        limits::check_count(
            Limit::VertexBudget,
            self.vertex_budget,
            limits::MAX_VERTICES,
        )
        .map_err(MeshError::Limit)?;
        if !self.min_vertex_spacing.is_finite() || self.min_vertex_spacing < 0.0 {
            return Err(MeshError::InvalidVertexSpacing(self.min_vertex_spacing));
        }
        Ok(())
    }
}

/// Why no mesh was made.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MeshError {
    /// [`MeshOptions::threshold`] is 0.
    ZeroThreshold,
    /// [`MeshOptions::tolerance`] is negative or not finite.
    InvalidTolerance(f64),
    /// [`MeshOptions::min_angle_deg`] is outside 0..=34 or not finite.
    MinAngleOutOfRange(f64),
    /// [`MeshOptions::max_triangle_area`] is not a finite positive number.
    InvalidMaxArea(f64),
    /// [`MeshOptions::vertex_budget`] is 0.
    ZeroVertexBudget,
    /// [`MeshOptions::min_vertex_spacing`] is negative or not finite.
    InvalidVertexSpacing(f64),
    /// The spacing given to [`MeshOptions::with_interior_spacing`] is outside
    /// 1e-154..=1e154 pixels (negative, zero, not finite, or so large or small that its
    /// triangle area would overflow or round to 0).
    InvalidInteriorSpacing(f64),
    /// A documented limit was exceeded: the vertex budget asked for
    /// ([`Limit::VertexBudget`]) or the simplified outline's vertices ([`Limit::Vertices`]).
    Limit(LimitError),
    /// spade refused the outline (a bug: the simplified rings are checked not to cross).
    Triangulation {
        /// What went wrong.
        message: String,
    },
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::ZeroThreshold => {
                write!(f, "alpha threshold must be between 1 and 255, got 0")
            }
            MeshError::InvalidTolerance(t) => write!(
                f,
                "tolerance {t} px is invalid: must be a finite number of pixels >= 0"
            ),
            MeshError::MinAngleOutOfRange(a) => write!(
                f,
                "min angle {a} degrees is out of range: must be 0 to {MAX_MIN_ANGLE_DEG}"
            ),
            MeshError::InvalidMaxArea(a) => write!(
                f,
                "max triangle area {a} px² is invalid: must be a finite number > 0"
            ),
            MeshError::ZeroVertexBudget => {
                write!(f, "vertex budget is 0: it must allow at least one vertex")
            }
            MeshError::InvalidVertexSpacing(s) => write!(
                f,
                "min vertex spacing {s} px is invalid: must be a finite number of pixels >= 0"
            ),
            MeshError::InvalidInteriorSpacing(s) => write!(
                f,
                "interior spacing {s} px is invalid: must be a number of pixels from 1e-154 to 1e154"
            ),
            MeshError::Triangulation { message } => {
                write!(f, "triangulation failed: {message}")
            }
            MeshError::Limit(e) => write!(f, "mesh too large: {e}"),
        }
    }
}

impl std::error::Error for MeshError {}

/// Something the mesh did not fully achieve; the mesh is still valid.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MeshWarning {
    /// No opaque pixels left to mesh (fully transparent, or every island dropped).
    Empty,
    /// Refinement stopped at the vertex budget before meeting the angle and area limits.
    RefinementIncomplete {
        /// The vertex budget that was reached.
        vertex_budget: usize,
    },
    /// The smallest angle is below the requested one (sharp outline corners, which
    /// refinement cannot change, or an incomplete refinement).
    MinAngleNotReached {
        /// Smallest angle in the mesh, degrees.
        achieved_deg: f64,
        /// Requested minimum, degrees.
        requested_deg: f64,
    },
    /// Refinement at the requested angle ran out of vertex budget, so the mesh was
    /// refined at a lower angle limit instead (the first of 30, 25, 20, 15, 10, 0
    /// degrees below the request that completes).
    AngleLowered {
        /// Requested minimum angle, degrees.
        requested_deg: f64,
        /// Angle limit of the returned mesh, degrees.
        used_deg: f64,
        /// The vertex budget.
        vertex_budget: usize,
    },
    /// The simplified outline alone has more vertices than the budget allows.
    OutlineOverBudget {
        /// Vertices of the simplified outline.
        outline_vertices: usize,
        /// The vertex budget.
        vertex_budget: usize,
    },
}

impl fmt::Display for MeshWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshWarning::Empty => write!(f, "no opaque pixels to mesh: the mesh is empty"),
            MeshWarning::RefinementIncomplete { vertex_budget } => write!(
                f,
                "refinement stopped at the vertex budget of {vertex_budget}: angle and area limits may not hold everywhere"
            ),
            MeshWarning::MinAngleNotReached {
                achieved_deg,
                requested_deg,
            } => write!(
                f,
                "smallest angle {achieved_deg:.2} degrees is below the requested {requested_deg} degrees"
            ),
            MeshWarning::AngleLowered {
                requested_deg,
                used_deg,
                vertex_budget,
            } => write!(
                f,
                "refinement at {requested_deg} degrees ran out of the vertex budget of {vertex_budget}; the mesh was refined at {used_deg} degrees instead"
            ),
            MeshWarning::OutlineOverBudget {
                outline_vertices,
                vertex_budget,
            } => write!(
                f,
                "the outline alone has {outline_vertices} vertices, over the vertex budget of {vertex_budget}"
            ),
        }
    }
}

/// A region left out of the mesh: an island below the minimum area (its pixels are not
/// covered) or a hole below the minimum area or with `keep_holes` off (filled).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DroppedRegion {
    /// Island (removed) or hole (filled).
    pub kind: RegionKind,
    /// Its pixel count.
    pub pixel_area: u64,
    /// Its bounding box in image pixels.
    pub bbox: PixelRect,
}

/// How well a mesh fits its mask. Pixel counts sample pixel centres.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MeshQuality {
    /// Number of vertices.
    pub vertex_count: usize,
    /// Number of triangles.
    pub triangle_count: usize,
    /// Vertices of the simplified outline (before refinement).
    pub outline_vertex_count: usize,
    /// Smallest triangle angle, degrees (0 for an empty mesh).
    pub min_angle_deg: f64,
    /// Share (0..=1) of triangles whose smallest angle is below 20 degrees.
    pub share_under_20_deg: f64,
    /// Opaque pixels whose centre is in no triangle, dropped specks included.
    pub opaque_pixels_outside: u64,
    /// Opaque pixels of dropped islands (these are the only ones allowed outside).
    pub opaque_pixels_dropped: u64,
    /// Transparent pixels whose centre is inside a triangle.
    pub transparent_pixels_inside: u64,
    /// Intersection over union of covered and opaque pixel centres (1 for two empty sets).
    pub iou: f64,
    /// Upper bound of the distance, both ways, between the mesh outline and the traced
    /// outline, in pixels.
    pub outline_max_distance: f64,
    /// Boundary loops of the mask before dropping anything (islands + holes).
    pub mask_loops: usize,
    /// Boundary loops of the mask after dropping specks and small holes.
    pub mask_loops_kept: usize,
    /// Boundary loops of the mesh.
    pub mesh_loops: usize,
    /// Regions left out, outermost only (their nested regions go with them).
    pub dropped: Vec<DroppedRegion>,
    /// Shortest mesh edge, pixels (0 for an empty mesh).
    pub min_edge_length: f64,
    /// Mesh edges shorter than the minimum vertex spacing.
    pub edges_below_min_spacing: usize,
    /// Whether refinement met its limits within the budget.
    pub refinement_complete: bool,
    /// What was not fully achieved.
    pub warnings: Vec<MeshWarning>,
}

/// A closed boundary loop of a mesh.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BoundaryLoop {
    /// Outer boundary of an island, or boundary of a hole.
    pub kind: RingKind,
    /// Index of the island this loop belongs to (0 = first island).
    pub island: usize,
    /// Vertex indices in loop order, the mesh on the left as seen on screen.
    pub vertices: Vec<u32>,
}

/// A triangle mesh of a sprite's opaque part. See the module docs for conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    width: u32,
    height: u32,
    positions: Vec<DVec2>,
    triangles: Vec<[u32; 3]>,
    loops: Vec<BoundaryLoop>,
    quality: MeshQuality,
}

impl Mesh {
    /// Width of the meshed image in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of the meshed image in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Vertex positions in image pixels (x right, y down, origin top-left).
    #[must_use]
    pub fn positions_px(&self) -> &[DVec2] {
        &self.positions
    }

    /// Vertex positions as `[x0, y0, x1, y1, ...]` in image pixels, for a `Float32Array`.
    #[must_use]
    pub fn positions_px_f32(&self) -> Vec<f32> {
        self.positions
            .iter()
            .flat_map(|p| [p.x as f32, p.y as f32])
            .collect()
    }

    /// Texture coordinates in `0..=1`: position divided by the image size.
    #[must_use]
    pub fn uvs(&self) -> Vec<DVec2> {
        let size = DVec2::new(f64::from(self.width), f64::from(self.height));
        self.positions
            .iter()
            .map(|p| (*p / size).clamp(DVec2::ZERO, DVec2::ONE))
            .collect()
    }

    /// UVs as `[u0, v0, u1, v1, ...]`, for a `Float32Array`.
    #[must_use]
    pub fn uvs_f32(&self) -> Vec<f32> {
        self.uvs()
            .iter()
            .flat_map(|p| [p.x as f32, p.y as f32])
            .collect()
    }

    /// Triangles as vertex indices, counter-clockwise as seen on screen (y down).
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Triangle indices flattened, for a `Uint32Array`.
    #[must_use]
    pub fn indices(&self) -> Vec<u32> {
        self.triangles.iter().flatten().copied().collect()
    }

    /// Boundary loops: for each island its outer loop, then its holes.
    #[must_use]
    pub fn boundary_loops(&self) -> &[BoundaryLoop] {
        &self.loops
    }

    /// The quality report.
    #[must_use]
    pub fn quality(&self) -> &MeshQuality {
        &self.quality
    }

    /// Whether the mesh has no triangles.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }
}

/// Meshes the opaque part of `mask`.
///
/// # Errors
/// A [`MeshError`] for options out of range ([`MeshOptions::validate`]),
/// [`MeshError::Limit`] for an outline of more than [`limits::MAX_VERTICES`] vertices, or
/// [`MeshError::Triangulation`] if spade refuses the outline (not expected to happen).
pub fn build_mesh(mask: &Mask, options: &MeshOptions) -> Result<Mesh, MeshError> {
    options.validate()?;
    let threshold = options.threshold.unwrap_or(mask.threshold());
    let traced = outline::trace(mask, threshold);
    let mask_loops = traced.loop_count();

    // Drop small islands and small (or all) holes with what is nested in them. An island is
    // small when its corner group is: a small part touching a larger one at a point stays.
    let regions = traced.regions();
    let speck = |r: &outline::Region| {
        r.kind == RegionKind::Island && r.pixel_area < options.min_island_area
    };
    let groups = if traced.has_cut_corners() && regions.iter().any(speck) {
        outline::corner_group_areas(mask, threshold)
    } else {
        Vec::new()
    };
    let mut island = 0usize;
    let dropped_set: Vec<bool> = regions
        .iter()
        .map(|r| match r.kind {
            RegionKind::Island => {
                // Islands come in the same order as `island_labels` numbers them.
                let group = groups.get(island).copied().unwrap_or(r.pixel_area);
                island += 1;
                r.pixel_area.max(group) < options.min_island_area
            }
            RegionKind::Hole => !options.keep_holes || r.pixel_area < options.min_hole_area,
        })
        .collect();
    let drop_indices: Vec<usize> = (0..regions.len())
        .filter(|&i| dropped_set.get(i).copied().unwrap_or(false))
        .collect();
    // Each dropped region is reported; the islands in a filled hole stay covered, and those
    // in a dropped island's holes are judged on their own (`Outline::fates`).
    let fates = traced.fates(&drop_indices);
    let mut dropped = Vec::new();
    let mut opaque_pixels_dropped = 0u64;
    for (r, fate) in regions.iter().zip(&fates) {
        if *fate == RegionFate::Dropped {
            dropped.push(DroppedRegion {
                kind: r.kind,
                pixel_area: r.pixel_area,
                bbox: r.bbox,
            });
            if r.kind == RegionKind::Island {
                opaque_pixels_dropped += r.pixel_area;
            }
        }
    }
    let (kept, _) = traced.without_regions(&drop_indices);
    let mask_loops_kept = kept.loop_count();

    let simple = outline::simplify(
        &kept,
        &SimplifyOptions::default()
            .with_tolerance(options.tolerance)
            .with_min_vertex_spacing(options.min_vertex_spacing),
    );

    // Outline vertices and constraint edges.
    let mut vertices: Vec<Point2<f64>> = Vec::new();
    let mut edges: Vec<[usize; 2]> = Vec::new();
    for r in 0..simple.ring_count() {
        let pts = simple.ring_points(r);
        let base = vertices.len();
        let n = pts.len();
        for p in pts {
            vertices.push(Point2::new(p.x, p.y));
        }
        for k in 0..n {
            edges.push([base + k, base + (k + 1) % n]);
        }
    }
    let outline_vertex_count = vertices.len();
    // An outline this large would only be triangulated to be refused later.
    limits::check_count(Limit::Vertices, outline_vertex_count, limits::MAX_VERTICES)
        .map_err(MeshError::Limit)?;

    let mut warnings = Vec::new();
    let (positions, triangles, refinement_complete) = if vertices.is_empty() {
        warnings.push(MeshWarning::Empty);
        (Vec::new(), Vec::new(), true)
    } else {
        if outline_vertex_count > options.vertex_budget {
            warnings.push(MeshWarning::OutlineOverBudget {
                outline_vertices: outline_vertex_count,
                vertex_budget: options.vertex_budget,
            });
        }
        let (t, used_deg) = triangulate_best(&vertices, &edges, options)?;
        if used_deg < options.min_angle_deg {
            warnings.push(MeshWarning::AngleLowered {
                requested_deg: options.min_angle_deg,
                used_deg,
                vertex_budget: options.vertex_budget,
            });
        }
        t
    };
    if !refinement_complete {
        warnings.push(MeshWarning::RefinementIncomplete {
            vertex_budget: options.vertex_budget,
        });
    }

    // Refinement splits border edges where spade rounds: a vertex can come out one ulp
    // past the image (x = 29.000000000000004 on a 29 px image). Back onto the border.
    let (w, h) = (f64::from(mask.width()), f64::from(mask.height()));
    let positions: Vec<DVec2> = positions
        .into_iter()
        .map(|p| DVec2::new(p.x.clamp(0.0, w), p.y.clamp(0.0, h)))
        .collect();
    let loops = boundary_loops(&positions, &triangles);
    let mut mesh = Mesh {
        width: mask.width(),
        height: mask.height(),
        positions,
        triangles,
        loops,
        quality: MeshQuality {
            vertex_count: 0,
            triangle_count: 0,
            outline_vertex_count,
            min_angle_deg: 0.0,
            share_under_20_deg: 0.0,
            opaque_pixels_outside: 0,
            opaque_pixels_dropped,
            transparent_pixels_inside: 0,
            iou: 1.0,
            outline_max_distance: simple.max_distance(),
            mask_loops,
            mask_loops_kept,
            mesh_loops: 0,
            dropped,
            min_edge_length: 0.0,
            edges_below_min_spacing: 0,
            refinement_complete,
            warnings,
        },
    };
    measure(&mut mesh, mask, threshold, options);
    Ok(mesh)
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// Positions, triangles and whether refinement completed.
type Triangulated = (Vec<DVec2>, Vec<[u32; 3]>, bool);

/// Angle limits tried, in order, after refinement at the requested angle runs out of
/// vertex budget (only those below the requested angle).
const FALLBACK_ANGLES_DEG: [f64; 6] = [30.0, 25.0, 20.0, 15.0, 10.0, 0.0];

/// Refines at the requested angle; if that runs out of budget, at lower angles in turn.
/// Returns the first complete refinement, or else the one with the largest smallest
/// angle, and the angle limit it used.
fn triangulate_best(
    vertices: &[Point2<f64>],
    edges: &[[usize; 2]],
    options: &MeshOptions,
) -> Result<(Triangulated, f64), MeshError> {
    let requested = options.min_angle_deg;
    let angles = std::iter::once(requested)
        .chain(FALLBACK_ANGLES_DEG.into_iter().filter(|&a| a < requested));
    let mut best: Option<(Triangulated, f64, f64)> = None;
    for angle in angles {
        let t = triangulate(vertices.to_vec(), edges.to_vec(), options, angle)?;
        // Done if complete, or if the outline alone is over the budget: it is not refined
        // at any angle limit, so retrying would only repeat the same triangulation.
        if t.2 || vertices.len() > options.vertex_budget {
            return Ok((t, angle));
        }
        let achieved = smallest_angle_deg(&t.0, &t.1);
        if best.as_ref().is_none_or(|b| achieved > b.2) {
            best = Some((t, angle, achieved));
        }
    }
    match best {
        Some((t, angle, _)) => Ok((t, angle)),
        None => triangulate(vertices.to_vec(), edges.to_vec(), options, requested)
            .map(|t| (t, requested)),
    }
}

fn smallest_angle_deg(positions: &[DVec2], triangles: &[[u32; 3]]) -> f64 {
    let pos = |i: u32| positions.get(i as usize).copied().unwrap_or(DVec2::ZERO);
    triangles
        .iter()
        .map(|t| min_angle_deg(pos(t[0]), pos(t[1]), pos(t[2])))
        .fold(f64::INFINITY, f64::min)
}

fn triangulate(
    vertices: Vec<Point2<f64>>,
    edges: Vec<[usize; 2]>,
    options: &MeshOptions,
    angle_deg: f64,
) -> Result<Triangulated, MeshError> {
    let mut conflicts = 0usize;
    let mut cdt: Cdt =
        Cdt::try_bulk_load_cdt(vertices, edges, |_| conflicts += 1).map_err(|e| {
            MeshError::Triangulation {
                message: format!("{e:?}"),
            }
        })?;
    if conflicts > 0 {
        return Err(MeshError::Triangulation {
            message: format!("{conflicts} outline edges cross each other"),
        });
    }
    let params = |additional: usize| {
        let params = RefinementParameters::<f64>::new()
            .exclude_outer_faces(true)
            .with_angle_limit(AngleLimit::from_deg(angle_deg))
            .with_max_additional_vertices(additional);
        match options.max_triangle_area {
            Some(a) => params.with_max_allowed_area(a),
            None => params,
        }
    };
    // spade stops (incomplete) as soon as the triangulation has `outline + additional`
    // vertices, before looking whether any work is left. So it is allowed one vertex past
    // the budget: a refinement that fits the budget exactly ends complete, one that takes
    // the extra vertex needs more than the budget and is run again from the start with only
    // the budget, where it stops at exactly the budget (the same deterministic steps). An
    // outline over the budget is not refined at all.
    let (budget, outline) = (options.vertex_budget, cdt.num_vertices());
    let result = match budget.checked_sub(outline) {
        None => cdt.refine(params(0)),
        Some(room) => {
            let start = cdt.clone();
            let result = cdt.refine(params(room.saturating_add(1)));
            if cdt.num_vertices() <= budget {
                result
            } else {
                cdt = start;
                cdt.refine(params(room))
            }
        }
    };
    let excluded: HashSet<_> = result.excluded_faces.iter().copied().collect();

    let mut index_of: HashMap<usize, u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for face in cdt.inner_faces() {
        if excluded.contains(&face.fix()) {
            continue;
        }
        let mut tri = [0u32; 3];
        for (slot, v) in tri.iter_mut().zip(face.vertices()) {
            let key = v.fix().index();
            *slot = *index_of.entry(key).or_insert_with(|| {
                let p = v.position();
                positions.push(DVec2::new(p.x, p.y));
                (positions.len() - 1) as u32
            });
        }
        // spade's faces are counter-clockwise with y up; swap two to make them
        // counter-clockwise on screen (y down).
        triangles.push([tri[0], tri[2], tri[1]]);
    }
    Ok((positions, triangles, result.refinement_complete))
}

/// Boundary loops from the triangles' unpaired edges, grouped island by island.
fn boundary_loops(positions: &[DVec2], triangles: &[[u32; 3]]) -> Vec<BoundaryLoop> {
    let mut directed: HashSet<(u32, u32)> = HashSet::new();
    for t in triangles {
        for k in 0..3 {
            directed.insert((t[k], t[(k + 1) % 3]));
        }
    }
    let mut next: HashMap<u32, u32> = HashMap::new();
    for &(a, b) in &directed {
        if !directed.contains(&(b, a)) {
            next.insert(a, b);
        }
    }
    let pos = |i: u32| positions.get(i as usize).copied().unwrap_or(DVec2::ZERO);
    let mut starts: Vec<u32> = next.keys().copied().collect();
    crate::sort::sort_u32(&mut starts);
    let mut seen: HashSet<u32> = HashSet::new();
    let mut raw: Vec<Vec<u32>> = Vec::new();
    for s in starts {
        if seen.contains(&s) {
            continue;
        }
        let mut ring = Vec::new();
        let mut cur = s;
        while seen.insert(cur) {
            ring.push(cur);
            match next.get(&cur) {
                Some(&n) => cur = n,
                None => break,
            }
        }
        if ring.len() >= 3 {
            raw.push(ring);
        }
    }
    // Outer loops run counter-clockwise on screen: negative shoelace area with y down.
    let area = |ring: &[u32]| {
        let pts: Vec<DVec2> = ring.iter().map(|&i| pos(i)).collect();
        outline::signed_area(&pts)
    };
    let top_left = |ring: &[u32]| {
        ring.iter()
            .map(|&i| pos(i))
            .fold((f64::INFINITY, f64::INFINITY), |m, p| {
                if (p.y, p.x) < m {
                    (p.y, p.x)
                } else {
                    m
                }
            })
    };
    let (mut outers, holes): (Vec<Vec<u32>>, Vec<Vec<u32>>) =
        raw.into_iter().partition(|r| area(r) < 0.0);
    crate::sort::sort_by(&mut outers, |a, b| {
        top_left(a)
            .partial_cmp(&top_left(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let outer_pts: Vec<Vec<DVec2>> = outers
        .iter()
        .map(|r| r.iter().map(|&i| pos(i)).collect())
        .collect();
    let mut holes_of: Vec<Vec<Vec<u32>>> = vec![Vec::new(); outers.len()];
    for h in holes {
        let Some(&first) = h.first() else { continue };
        let p = pos(first);
        let mut best: Option<(f64, usize)> = None;
        for (k, o) in outer_pts.iter().enumerate() {
            if point_in_polygon(p, o) {
                let a = outline::signed_area(o).abs();
                if best.is_none_or(|(ba, _)| a < ba) {
                    best = Some((a, k));
                }
            }
        }
        if let Some((_, k)) = best {
            if let Some(list) = holes_of.get_mut(k) {
                list.push(h);
            }
        }
    }
    let mut loops = Vec::new();
    for (island, (outer, mut hs)) in outers.into_iter().zip(holes_of).enumerate() {
        loops.push(BoundaryLoop {
            kind: RingKind::Outer,
            island,
            vertices: outer,
        });
        crate::sort::sort_by(&mut hs, |a, b| {
            top_left(a)
                .partial_cmp(&top_left(b))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        for h in hs {
            loops.push(BoundaryLoop {
                kind: RingKind::Hole,
                island,
                vertices: h,
            });
        }
    }
    loops
}

/// Even-odd point-in-polygon test.
fn point_in_polygon(p: DVec2, poly: &[DVec2]) -> bool {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Exact orientation of `c` relative to `a -> b` (positive: left with y up).
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    robust::orient2d(
        robust::Coord { x: a.x, y: a.y },
        robust::Coord { x: b.x, y: b.y },
        robust::Coord { x: c.x, y: c.y },
    )
}

/// Marks every pixel whose centre is inside or on a triangle (exact predicates).
fn coverage(width: u32, height: u32, positions: &[DVec2], triangles: &[[u32; 3]]) -> Vec<bool> {
    let (w, h) = (width as usize, height as usize);
    let mut covered = vec![false; w * h];
    for t in triangles {
        let [Some(a), Some(b), Some(c)] = t.map(|i| positions.get(i as usize).copied()) else {
            continue;
        };
        let lo = a.min(b).min(c);
        let hi = a.max(b).max(c);
        let x0 = ((lo.x - 0.5).ceil().max(0.0)) as usize;
        let y0 = ((lo.y - 0.5).ceil().max(0.0)) as usize;
        let x1 = ((hi.x - 0.5).floor().min(w as f64 - 1.0)).max(-1.0);
        let y1 = ((hi.y - 0.5).floor().min(h as f64 - 1.0)).max(-1.0);
        if x1 < 0.0 || y1 < 0.0 {
            continue;
        }
        for y in y0..=y1 as usize {
            for x in x0..=x1 as usize {
                let p = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                // Triangles are clockwise with y up: inside means all orientations <= 0.
                if orient(a, b, p) <= 0.0 && orient(b, c, p) <= 0.0 && orient(c, a, p) <= 0.0 {
                    if let Some(cell) = covered.get_mut(y * w + x) {
                        *cell = true;
                    }
                }
            }
        }
    }
    covered
}

/// Smallest angle of a triangle, degrees.
fn min_angle_deg(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let angle = |p: DVec2, q: DVec2, r: DVec2| {
        let u = q - p;
        let v = r - p;
        cross(u, v).abs().atan2(u.dot(v)).to_degrees()
    };
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

fn measure(mesh: &mut Mesh, mask: &Mask, threshold: u8, options: &MeshOptions) {
    let q = &mut mesh.quality;
    q.vertex_count = mesh.positions.len();
    q.triangle_count = mesh.triangles.len();
    q.mesh_loops = mesh.loops.len();
    let pos = |i: u32| {
        mesh.positions
            .get(i as usize)
            .copied()
            .unwrap_or(DVec2::ZERO)
    };
    let mut min_angle = f64::INFINITY;
    let mut under_20 = 0usize;
    let mut edge_set: HashSet<(u32, u32)> = HashSet::new();
    for t in &mesh.triangles {
        let m = min_angle_deg(pos(t[0]), pos(t[1]), pos(t[2]));
        min_angle = min_angle.min(m);
        if m < 20.0 {
            under_20 += 1;
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edge_set.insert((a.min(b), a.max(b)));
        }
    }
    q.min_angle_deg = if min_angle.is_finite() {
        min_angle
    } else {
        0.0
    };
    q.share_under_20_deg = if mesh.triangles.is_empty() {
        0.0
    } else {
        under_20 as f64 / mesh.triangles.len() as f64
    };
    let mut min_edge = f64::INFINITY;
    let mut short = 0usize;
    for &(a, b) in &edge_set {
        let l = pos(a).distance(pos(b));
        min_edge = min_edge.min(l);
        if l < options.min_vertex_spacing {
            short += 1;
        }
    }
    q.min_edge_length = if min_edge.is_finite() { min_edge } else { 0.0 };
    q.edges_below_min_spacing = short;

    let covered = coverage(mesh.width, mesh.height, &mesh.positions, &mesh.triangles);
    let (mut outside, mut inside_t, mut both, mut either) = (0u64, 0u64, 0u64, 0u64);
    for (&a, &c) in mask.alpha().iter().zip(&covered) {
        let o = a >= threshold;
        match (o, c) {
            (true, true) => {
                both += 1;
                either += 1;
            }
            (true, false) => {
                outside += 1;
                either += 1;
            }
            (false, true) => {
                inside_t += 1;
                either += 1;
            }
            (false, false) => {}
        }
    }
    q.opaque_pixels_outside = outside;
    q.transparent_pixels_inside = inside_t;
    q.iou = if either == 0 {
        1.0
    } else {
        both as f64 / either as f64
    };
    if options.min_angle_deg > 0.0
        && !mesh.triangles.is_empty()
        && q.min_angle_deg < options.min_angle_deg
    {
        q.warnings.push(MeshWarning::MinAngleNotReached {
            achieved_deg: q.min_angle_deg,
            requested_deg: options.min_angle_deg,
        });
    }
}

/// Reads the JS and document names (`threshold`, `tolerance`, `minAngle`, `maxArea`,
/// `spacing` (sets `maxArea`, [`MeshOptions::with_interior_spacing`]), `vertexBudget`,
/// `minIslandArea`, `minHoleArea`, `keepHoles`, `minVertexSpacing`), every one optional
/// (`null` is absent): the rest keep their defaults. Values are checked by [`build_mesh`].
impl crate::json::FromJson for MeshOptions {
    fn from_json(r: &mut crate::json::Reader<'_>) -> Result<Self, crate::json::JsonError> {
        crate::json::read_fields!(r, "struct MeshOptions", {
            threshold: "threshold", tolerance: "tolerance", min_angle: "minAngle",
            max_area: "maxArea", spacing: "spacing", vertex_budget: "vertexBudget",
            min_island_area: "minIslandArea", min_hole_area: "minHoleArea",
            keep_holes: "keepHoles", min_vertex_spacing: "minVertexSpacing",
        });
        let mut o = MeshOptions::default();
        o.threshold = threshold.flatten().or(o.threshold);
        o.tolerance = tolerance.flatten().unwrap_or(o.tolerance);
        o.min_angle_deg = min_angle.flatten().unwrap_or(o.min_angle_deg);
        o.max_triangle_area = max_area.flatten().or(o.max_triangle_area);
        if let Some(s) = spacing.flatten() {
            o = o.with_interior_spacing(s);
        }
        o.vertex_budget = vertex_budget.flatten().unwrap_or(o.vertex_budget);
        o.min_island_area = min_island_area.flatten().unwrap_or(o.min_island_area);
        o.min_hole_area = min_hole_area.flatten().unwrap_or(o.min_hole_area);
        o.keep_holes = keep_holes.flatten().unwrap_or(o.keep_holes);
        o.min_vertex_spacing = min_vertex_spacing.flatten().unwrap_or(o.min_vertex_spacing);
        Ok(o)
    }
}

/// Writes every option by its JS name (`threshold` and `maxArea` only when set), so a
/// document rebuilds with exactly these even if defaults change.
impl crate::json::ToJson for MeshOptions {
    fn to_json(&self, w: &mut crate::json::Writer) {
        w.object(|o| {
            o.field_opt("threshold", &self.threshold)
                .field("tolerance", &self.tolerance)
                .field("minAngle", &self.min_angle_deg)
                .field_opt("maxArea", &self.max_triangle_area)
                .field("vertexBudget", &self.vertex_budget)
                .field("minIslandArea", &self.min_island_area)
                .field("minHoleArea", &self.min_hole_area)
                .field("keepHoles", &self.keep_holes)
                .field("minVertexSpacing", &self.min_vertex_spacing);
        });
    }
}
