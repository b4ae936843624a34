//! Stage 4: per-bone geodesic distance fields over the opaque pixels of a mask.
//!
//! A bone's segment is rasterized into the mask: every pixel whose square the segment
//! touches, or whose centre lies within 0.5 px of it. The opaque ones among them are the
//! seeds, each starting at the exact straight-line distance from its centre to the
//! segment (0 for a pixel the segment passes through its centre, at most 0.71 px). Opaque
//! pixels within 3 px of the segment whose straight line to it stays on opaque pixels are
//! seeded with their exact distance too (without this band, a slanted bone's distance is
//! up to 17% too long 3 px away). From there the distance propagates through opaque
//! pixels only (Dijkstra), so the distance from one leg to the other walks up one leg and
//! down the other.
//!
//! Metrics ([`Metric`]):
//! - [`Metric::Chamfer`] (the default): Dijkstra over a 32-neighbour stencil (steps
//!   (1,0), (1,1), (2,1), (3,1), (3,2) and their mirror images) with exact Euclidean step
//!   lengths. Every cone between two neighbouring step directions is unimodular, so the
//!   worst relative error against the true Euclidean geodesic is 1/cos(9.2°) - 1 = 1.3%.
//!   Where every pixel within 9 px is opaque, a pixel spreads only along the step it was
//!   reached by and its two neighbouring directions (any other is longer than a route from
//!   the pixel before, by at least 0.044 px), with the same field to the bit.
//! - [`Metric::Manhattan`]: the reference, 4 neighbours with a step of 1 (up to 41% too long
//!   on diagonals).
//! - [`Metric::StraightLine`]: the plain Euclidean distance to the segment, ignoring the
//!   outline (it bleeds across gaps; kept for comparisons and tests).
//!
//! A step is allowed only when every pixel whose interior its segment crosses is opaque
//! and, where it passes exactly through a pixel corner with both pixels beside it there
//! transparent, the corner rule of [`crate::mask`] connects the opaque pair: a path
//! passes along a one-pixel diagonal stroke, but never between two solid corners (two
//! legs that touch at a point, or the two sides of a one-pixel diagonal gap), exactly
//! where the outline and the mesh cut them apart. A path may still graze the single
//! transparent pixel of a concave corner, as the true geodesic does. So with
//! [`Metric::Chamfer`] a pixel is reachable from a bone exactly when the outline puts it on
//! an island under the bone (`tests/corner_contacts.rs` checks it on random masks).
//! [`Metric::Manhattan`], having no diagonal step, never passes a corner, not even along a
//! diagonal stroke.
//!
//! A pixel the bone touches only at a corner point where the corner rule keeps it apart
//! from the pixel across (a bone ending exactly where two legs meet) is not seeded, and
//! the exact band is seeded only from lines that reach the bone on a seeded pixel, unless
//! the bone has nothing else under it (a point bone on that corner seeds both).
//! A bone partly outside the opaque area seeds only from its opaque pixels. A bone with
//! no opaque pixel under it seeds from the opaque pixels nearest to it (those within 1 px
//! of the nearest one), each starting at its straight-line distance.
//!
//! ```
//! use glam::Vec2;
//! use sprite_rig::{distance::distance_field, Mask, Metric};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Two 3-pixel-wide columns joined at the top row: a 7x8 upside-down U.
//! let (w, h) = (7u32, 8u32);
//! let alpha: Vec<u8> = (0..w * h)
//!     .map(|i| { let (x, y) = (i % w, i / w); if y == 0 || x < 3 || x > 3 { 255 } else { 0 } })
//!     .collect();
//! let mask = Mask::from_alpha(w, h, alpha, 128)?;
//! // A point bone at the bottom of the left column.
//! let field = distance_field(&mask, Vec2::new(1.5, 7.5), Vec2::new(1.5, 7.5), Metric::Chamfer)?;
//! assert_eq!(field.get(1, 7), Some(0.0));
//! // The bottom of the right column is 4 px away in a straight line but far more on foot.
//! let across = field.get(5, 7).ok_or("outside")?;
//! assert!(across > 13.0, "{across}");
//! assert_eq!(field.get(3, 7), Some(f32::INFINITY)); // transparent
//! # Ok(())
//! # }
//! ```

use crate::mask::Mask;
use crate::skeleton::{segment_distance, Bone};
use glam::Vec2;
use std::cmp::Ordering;
use std::fmt;
use std::sync::OnceLock;

/// How distance is measured inside the mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Metric {
    /// 4-neighbour steps of 1: the reference breadth-first metric (Manhattan within the
    /// outline), fast but up to 41% too long on diagonals.
    Manhattan,
    /// Geodesic Euclidean distance within 1.3%: Dijkstra over a 32-neighbour stencil with
    /// exact step lengths. The default.
    #[default]
    Chamfer,
    /// Straight-line distance to the bone, ignoring the outline (bleeds across gaps).
    StraightLine,
}

/// Why a distance field could not be computed.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum DistanceError {
    /// A bone coordinate is NaN or infinite.
    NonFiniteBone,
    /// The mask has no opaque pixel to seed from.
    NoOpaquePixels,
    /// [`distance_field_within`]'s `max_distance` is NaN or negative.
    BadMaxDistance,
}

impl fmt::Display for DistanceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DistanceError::NonFiniteBone => write!(f, "bone coordinates must be finite"),
            DistanceError::NoOpaquePixels => {
                write!(f, "the mask has no opaque pixel to measure distance in")
            }
            DistanceError::BadMaxDistance => write!(
                f,
                "max distance must be a number of pixels >= 0 (infinity for no limit)"
            ),
        }
    }
}

impl std::error::Error for DistanceError {}

/// Distance from one bone to every pixel, in pixels; infinity for transparent or
/// unreachable pixels (and beyond the cut-off of a bounded field).
#[derive(Clone, PartialEq)]
pub struct DistanceField {
    width: u32,
    height: u32,
    values: Vec<f32>,
}

impl DistanceField {
    /// Width in pixels (the mask's).
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels (the mask's).
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// One value per pixel, row-major from the top-left pixel.
    #[must_use]
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Distance at pixel `(x, y)`, or `None` outside the image.
    #[must_use]
    pub fn get(&self, x: i64, y: i64) -> Option<f32> {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return None;
        }
        self.values
            .get(y as usize * self.width as usize + x as usize)
            .copied()
    }

    /// The largest finite distance, or `None` if no pixel was reached.
    #[must_use]
    pub fn max_finite(&self) -> Option<f32> {
        self.values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .reduce(f32::max)
    }
}

impl fmt::Debug for DistanceField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DistanceField")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("max_finite", &self.max_finite())
            .finish_non_exhaustive()
    }
}

/// The distance field of `bone` (see the module docs).
///
/// # Errors
/// As [`distance_field`].
pub fn bone_distance_field(
    mask: &Mask,
    bone: &Bone,
    metric: Metric,
) -> Result<DistanceField, DistanceError> {
    distance_field(mask, bone.head, bone.tail, metric)
}

/// The distance field of the segment `head`-`tail` (a point when equal) over `mask`.
///
/// # Errors
/// [`DistanceError::NonFiniteBone`] or [`DistanceError::NoOpaquePixels`].
pub fn distance_field(
    mask: &Mask,
    head: Vec2,
    tail: Vec2,
    metric: Metric,
) -> Result<DistanceField, DistanceError> {
    distance_field_within(mask, head, tail, metric, f32::INFINITY)
}

/// Like [`distance_field`] but stops propagating beyond `max_distance` px (pixels further
/// away stay infinite): the cost then grows with the area within reach, not the image.
///
/// # Errors
/// [`DistanceError::NonFiniteBone`], [`DistanceError::BadMaxDistance`] for a NaN or
/// negative `max_distance` (it left every pixel infinite), or
/// [`DistanceError::NoOpaquePixels`].
pub fn distance_field_within(
    mask: &Mask,
    head: Vec2,
    tail: Vec2,
    metric: Metric,
    max_distance: f32,
) -> Result<DistanceField, DistanceError> {
    if !head.is_finite() || !tail.is_finite() {
        return Err(DistanceError::NonFiniteBone);
    }
    if max_distance.is_nan() || max_distance < 0.0 {
        return Err(DistanceError::BadMaxDistance);
    }
    let grid = Grid::new(mask);
    if grid.opaque_count == 0 {
        return Err(DistanceError::NoOpaquePixels);
    }
    let values = match metric {
        Metric::StraightLine => straight_line_values(&grid, head, tail, max_distance),
        Metric::Manhattan | Metric::Chamfer => {
            let stencil = Stencil::new(&grid, metric);
            let seeds = grid.seeds(head, tail);
            let mut dist = vec![f32::INFINITY; grid.len()];
            // The Manhattan field is the seed's reference algorithm (issue 9's baseline): it
            // keeps every step.
            let forward = (metric == Metric::Chamfer).then(|| Forward::of(metric, &stencil));
            propagate(&grid, &stencil, forward, &seeds, max_distance, &mut dist);
            grid.unpad(&dist)
        }
    };
    Ok(DistanceField {
        width: mask.width(),
        height: mask.height(),
        values,
    })
}

fn straight_line_values(grid: &Grid, head: Vec2, tail: Vec2, max_distance: f32) -> Vec<f32> {
    let mut out = Vec::with_capacity(grid.w * grid.h);
    for y in 0..grid.h {
        for x in 0..grid.w {
            let i = grid.index(x as i64, y as i64);
            let v = if grid.is_opaque(i) {
                let d = segment_distance(head, tail, Grid::centre(x as i64, y as i64));
                if d <= max_distance {
                    d
                } else {
                    f32::INFINITY
                }
            } else {
                f32::INFINITY
            };
            out.push(v);
        }
    }
    out
}

/// Transparent border around the padded grid: the longest stencil step is 3 px.
const PAD: usize = 3;

/// The mask's opaque flags with a transparent border, so stencil steps need no bounds
/// checks beyond `get`.
pub(crate) struct Grid {
    /// Unpadded width and height.
    pub(crate) w: usize,
    pub(crate) h: usize,
    /// Padded row length.
    pub(crate) pw: usize,
    opaque: Vec<bool>,
    pub(crate) opaque_count: usize,
}

impl Grid {
    pub(crate) fn new(mask: &Mask) -> Self {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        let (pw, ph) = (w + 2 * PAD, h + 2 * PAD);
        let mut opaque = vec![false; pw * ph];
        let mut opaque_count = 0;
        let threshold = mask.threshold();
        for (row, alphas) in mask.alpha().chunks_exact(w.max(1)).enumerate() {
            let start = (row + PAD) * pw + PAD;
            if let Some(dst) = opaque.get_mut(start..start + w) {
                for (d, &a) in dst.iter_mut().zip(alphas) {
                    *d = a >= threshold;
                    opaque_count += usize::from(*d);
                }
            }
        }
        Self {
            w,
            h,
            pw,
            opaque,
            opaque_count,
        }
    }

    /// Number of padded cells.
    pub(crate) fn len(&self) -> usize {
        self.opaque.len()
    }

    /// Padded index of pixel `(x, y)`, which must be inside the image (or the border).
    pub(crate) fn index(&self, x: i64, y: i64) -> usize {
        let px = (x + PAD as i64).max(0) as usize;
        let py = (y + PAD as i64).max(0) as usize;
        py * self.pw + px
    }

    /// Padded index of pixel `(x, y)` if it is inside the image.
    pub(crate) fn index_checked(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h)
            .then(|| self.index(x, y))
    }

    /// Pixel coordinates of padded index `i`.
    pub(crate) fn coords(&self, i: usize) -> (i64, i64) {
        (
            (i % self.pw) as i64 - PAD as i64,
            (i / self.pw) as i64 - PAD as i64,
        )
    }

    pub(crate) fn centre(x: i64, y: i64) -> Vec2 {
        Vec2::new(x as f32 + 0.5, y as f32 + 0.5)
    }

    pub(crate) fn is_opaque(&self, i: usize) -> bool {
        self.opaque.get(i).copied().unwrap_or(false)
    }

    /// Per padded cell, whether every cell within `reach` of it (a square of side
    /// `2 * reach + 1`) is opaque: from there every step of a stencil reaching no further
    /// is open, with no need to check the cells it crosses. Two running counts, O(cells).
    pub(crate) fn interior(&self, reach: usize) -> Vec<bool> {
        let n = self.opaque.len();
        let span = 2 * reach + 1;
        let mut rows = vec![false; n];
        for (y, row) in self.opaque.chunks_exact(self.pw).enumerate() {
            let mut run = 0usize;
            for (x, &o) in row.iter().enumerate() {
                run = if o { run + 1 } else { 0 };
                if run >= span {
                    if let Some(r) = rows.get_mut(y * self.pw + x - reach) {
                        *r = true;
                    }
                }
            }
        }
        let mut inside = vec![false; n];
        let mut runs = vec![0usize; self.pw];
        for (y, row) in rows.chunks_exact(self.pw).enumerate() {
            for ((x, &o), run) in row.iter().enumerate().zip(runs.iter_mut()) {
                *run = if o { *run + 1 } else { 0 };
                if *run >= span {
                    if let Some(c) = (y + 1)
                        .checked_sub(reach + 1)
                        .and_then(|yc| inside.get_mut(yc * self.pw + x))
                    {
                        *c = true;
                    }
                }
            }
        }
        inside
    }

    /// Padded values back to one value per image pixel.
    pub(crate) fn unpad(&self, padded: &[f32]) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.w * self.h);
        for y in 0..self.h {
            let start = (y + PAD) * self.pw + PAD;
            if let Some(row) = padded.get(start..start + self.w) {
                out.extend_from_slice(row);
            }
        }
        out
    }

    /// Seeds of a segment: `(padded index, straight-line distance)` of its opaque pixels,
    /// or of the nearest opaque pixels when none is under it.
    pub(crate) fn seeds(&self, head: Vec2, tail: Vec2) -> Vec<(usize, f32)> {
        let lo = head.min(tail).floor() - Vec2::splat(SEED_BAND + 1.0);
        let hi = head.max(tail).floor() + Vec2::splat(SEED_BAND + 1.0);
        let x0 = (lo.x.max(0.0) as i64).min(self.w as i64);
        let y0 = (lo.y.max(0.0) as i64).min(self.h as i64);
        let x1 = (hi.x.min(self.w as f32 - 1.0) as i64).max(-1);
        let y1 = (hi.y.min(self.h as f32 - 1.0) as i64).max(-1);
        let mut seeds = Vec::new();
        let mut band = Vec::new();
        // Pixels the segment touches only at a corner where the corner rule keeps them apart
        // from the pixel across it: another island, unless nothing else is under the bone.
        let mut across = Vec::new();
        for y in y0..=y1 {
            for x in x0..=x1 {
                let i = self.index(x, y);
                if !self.is_opaque(i) {
                    continue;
                }
                let c = Self::centre(x, y);
                let d = segment_distance(head, tail, c);
                if d <= 0.5 || segment_touches_square(head, tail, c) {
                    match touches_only_at_corner(head, tail, c) {
                        Some((kx, ky)) if !self.joined_at(x, y, kx, ky) => across.push((i, d)),
                        _ => seeds.push((i, d)),
                    }
                } else if d <= SEED_BAND {
                    band.push((i, d, c));
                }
            }
        }
        if seeds.is_empty() {
            seeds = std::mem::take(&mut across);
        }
        if !seeds.is_empty() {
            // Pixels near the bone with a clear straight line to it start at their exact
            // distance, which keeps the propagated distance within 2% close to the bone.
            // The line must reach the bone on a pixel under it, not one across a cut corner.
            for (i, d, c) in band {
                let last = self.clear_path(c, nearest_on_segment(head, tail, c));
                if last.is_some_and(|(x, y)| !across.iter().any(|&(j, _)| j == self.index(x, y))) {
                    seeds.push((i, d));
                }
            }
        }
        if seeds.is_empty() {
            // Entirely off the opaque area: start from the nearest opaque pixels.
            let mut all = Vec::new();
            let mut nearest = f32::INFINITY;
            for y in 0..self.h as i64 {
                for x in 0..self.w as i64 {
                    let i = self.index(x, y);
                    if self.is_opaque(i) {
                        let d = segment_distance(head, tail, Self::centre(x, y));
                        nearest = nearest.min(d);
                        all.push((i, d));
                    }
                }
            }
            all.retain(|&(_, d)| d <= nearest + 1.0);
            seeds = all;
        }
        seeds
    }
}

/// Pixels within this distance of a bone, with a clear line to it, are seeded exactly.
const SEED_BAND: f32 = 3.0;

/// The point of segment `a`-`b` nearest to `p`.
fn nearest_on_segment(a: Vec2, b: Vec2, p: Vec2) -> Vec2 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a + ab * t
}

impl Grid {
    fn opaque_at(&self, x: i64, y: i64) -> bool {
        self.index_checked(x, y).is_some_and(|i| self.is_opaque(i))
    }

    /// Whether a path may pass the corner where the diagonal cells `a` and `b` (padded
    /// indices) meet, between the two other cells there: always when `a` or `b` is
    /// opaque, else where [`crate::mask`]'s corner rule connects those two.
    pub(crate) fn passes_corner(&self, a: usize, b: usize) -> bool {
        if self.is_opaque(a) || self.is_opaque(b) {
            return true;
        }
        let ((ax, ay), (bx, by)) = (self.coords(a), self.coords(b));
        crate::mask::corner_joins(|x, y| self.opaque_at(x, y), ax.max(bx), ay.max(by))
    }

    /// Whether opaque pixel `(x, y)` connects at its corner point `(kx, ky)` with the pixel
    /// diagonally across it: not where that corner is a saddle the corner rule cuts.
    fn joined_at(&self, x: i64, y: i64, kx: i64, ky: i64) -> bool {
        let (px, py) = (2 * kx - x - 1, 2 * ky - y - 1);
        let saddle = self.opaque_at(px, py) && !self.opaque_at(px, y) && !self.opaque_at(x, py);
        !saddle || crate::mask::corner_joins(|x, y| self.opaque_at(x, y), kx, ky)
    }

    /// Whether the straight line from `a` to `b` stays on opaque pixels, passing a pixel
    /// corner only where [`Grid::passes_corner`] allows (the rule of the stencil steps):
    /// the last pixel it is in when it reaches `b` if so.
    fn clear_path(&self, a: Vec2, b: Vec2) -> Option<(i64, i64)> {
        let (mut x, mut y) = (a.x.floor() as i64, a.y.floor() as i64);
        let d = b - a;
        let sx: i64 = if d.x > 0.0 {
            1
        } else if d.x < 0.0 {
            -1
        } else {
            0
        };
        let sy: i64 = if d.y > 0.0 {
            1
        } else if d.y < 0.0 {
            -1
        } else {
            0
        };
        let first = |p: f32, dp: f32, cell: i64| {
            if dp > 0.0 {
                ((cell + 1) as f32 - p) / dp
            } else if dp < 0.0 {
                (cell as f32 - p) / dp
            } else {
                f32::INFINITY
            }
        };
        let mut tx = first(a.x, d.x, x);
        let mut ty = first(a.y, d.y, y);
        let dtx = if d.x != 0.0 {
            1.0 / d.x.abs()
        } else {
            f32::INFINITY
        };
        let dty = if d.y != 0.0 {
            1.0 / d.y.abs()
        } else {
            f32::INFINITY
        };
        let max_steps = (d.x.abs() + d.y.abs()) as usize + 4;
        for _ in 0..max_steps {
            if !self.opaque_at(x, y) {
                return None;
            }
            let t = tx.min(ty);
            if t >= 1.0 {
                return Some((x, y));
            }
            if (tx - ty).abs() <= 1e-5 {
                let (Some(a), Some(b)) =
                    (self.index_checked(x + sx, y), self.index_checked(x, y + sy))
                else {
                    return None; // a corner on the image's edge: the far pixel is outside
                };
                if !self.passes_corner(a, b) {
                    return None;
                }
                x += sx;
                y += sy;
                tx += dtx;
                ty += dty;
            } else if tx < ty {
                x += sx;
                tx += dtx;
            } else {
                y += sy;
                ty += dty;
            }
        }
        self.opaque_at(x, y).then_some((x, y))
    }
}

/// Whether the segment touches the closed unit square centred on `c`.
fn segment_touches_square(a: Vec2, b: Vec2, c: Vec2) -> bool {
    segment_in_square(a, b, c).is_some()
}

/// The part of the segment in the closed unit square centred on `c`, as `(t0, t1)`.
fn segment_in_square(a: Vec2, b: Vec2, c: Vec2) -> Option<(f32, f32)> {
    // Liang-Barsky clipping of a-b against [c - 0.5, c + 0.5].
    let d = b - a;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [
        (-d.x, a.x - (c.x - 0.5)),
        (d.x, (c.x + 0.5) - a.x),
        (-d.y, a.y - (c.y - 0.5)),
        (d.y, (c.y + 0.5) - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The corner point of the unit square centred on `c` that is all the segment has of that
/// square, if the segment touches it only there.
fn touches_only_at_corner(a: Vec2, b: Vec2, c: Vec2) -> Option<(i64, i64)> {
    let (t0, t1) = segment_in_square(a, b, c)?;
    let (p0, p1) = (a.lerp(b, t0), a.lerp(b, t1));
    let k = p0.round();
    let corner = (k - c).abs() == Vec2::splat(0.5);
    (p0.distance(p1) <= 1e-4 && p0.distance(k) <= 1e-4 && corner)
        .then_some((k.x as i64, k.y as i64))
}

/// One stencil step: offset in the padded grid, Euclidean length, the cells (other than
/// source and target) whose interior its segment crosses, which must all be opaque, and
/// the pairs of cells beside a pixel corner the segment passes exactly through, which
/// [`Grid::passes_corner`] must allow (it squeezes between two transparent ones only
/// where the corner rule connects the opaque ones).
pub(crate) struct Step {
    /// The step in image pixels, `(dx, dy)`.
    pub(crate) delta: (i32, i32),
    pub(crate) offset: isize,
    pub(crate) len: f32,
    pub(crate) via: Vec<isize>,
    pub(crate) corners: Vec<(isize, isize)>,
}

/// The neighbour steps of a metric.
pub(crate) struct Stencil {
    pub(crate) steps: Vec<Step>,
    /// The largest `|dx|` or `|dy|` of a step.
    pub(crate) reach: usize,
}

impl Stencil {
    pub(crate) fn new(grid: &Grid, metric: Metric) -> Self {
        let base: &[(i32, i32)] = match metric {
            Metric::Manhattan | Metric::StraightLine => &[(1, 0)],
            Metric::Chamfer => &[(1, 0), (1, 1), (2, 1), (3, 1), (3, 2)],
        };
        let mut dirs: Vec<(i32, i32)> = Vec::new();
        for &(a, b) in base {
            for (x, y) in [(a, b), (b, a)] {
                for (sx, sy) in [(1, 1), (-1, 1), (1, -1), (-1, -1)] {
                    let d = (x * sx, y * sy);
                    if !dirs.contains(&d) {
                        dirs.push(d);
                    }
                }
            }
        }
        let reach = dirs
            .iter()
            .map(|&(x, y)| x.unsigned_abs().max(y.unsigned_abs()) as usize)
            .max()
            .unwrap_or(1);
        let pw = grid.pw as isize;
        let off = |(cx, cy): (i32, i32)| cy as isize * pw + cx as isize;
        let steps = dirs
            .into_iter()
            .map(|(dx, dy)| {
                let (via, corners) = step_cells(dx, dy);
                Step {
                    delta: (dx, dy),
                    offset: off((dx, dy)),
                    len: ((dx * dx + dy * dy) as f32).sqrt(),
                    via: via.into_iter().map(off).collect(),
                    corners: corners.into_iter().map(|(a, b)| (off(a), off(b))).collect(),
                }
            })
            .collect();
        Self { steps, reach }
    }
}

/// For the segment from the centre of `(0, 0)` to the centre of `(dx, dy)`: the cells
/// other than the ends whose interior it crosses, and the pairs of side cells at each
/// pixel corner it passes exactly through (exact, in half-pixel units).
#[allow(clippy::type_complexity)]
fn step_cells(dx: i32, dy: i32) -> (Vec<(i32, i32)>, Vec<((i32, i32), (i32, i32))>) {
    let mut via = Vec::new();
    let mut touching: Vec<((i32, i32), (i32, i32))> = Vec::new(); // (corner, cell)
    for cy in dy.min(0)..=dy.max(0) {
        for cx in dx.min(0)..=dx.max(0) {
            if (cx, cy) == (0, 0) || (cx, cy) == (dx, dy) {
                continue;
            }
            // Corners of the cell in half-pixel units; the line is dy*x - dx*y = 0.
            let mut pos = false;
            let mut neg = false;
            let mut zero = None;
            for (hx, hy) in [(-1, -1), (1, -1), (-1, 1), (1, 1)] {
                let corner = (2 * cx + hx, 2 * cy + hy);
                let f = dy * corner.0 - dx * corner.1;
                pos |= f > 0;
                neg |= f < 0;
                if f == 0 {
                    zero = Some(corner);
                }
            }
            if pos && neg {
                via.push((cx, cy));
            } else if let Some(corner) = zero {
                touching.push((corner, (cx, cy)));
            }
        }
    }
    let mut corners = Vec::new();
    for (i, &(corner, a)) in touching.iter().enumerate() {
        for &(other, b) in touching.iter().skip(i + 1) {
            if other == corner {
                corners.push((a, b));
            }
        }
    }
    (via, corners)
}

/// Which steps a label settled at a deep pixel spreads along, by the step it came by.
///
/// A label of bone `b` settles at pixel `i` with key `d(i) = d(p) + |s|`, having come from
/// `p = i - s` by step `s`. Its offer to `j = i + t` is useless when the stencil has a
/// route from `p` to `j` shorter than `|s| + |t|`: then `d(j) < d(i) + |t|`, whatever
/// else happens. In a region where every pixel is opaque every route of stencil steps is
/// open, so at a pixel whose neighbourhood of [`Forward::radius`] is opaque the offer is
/// skipped for every such `t`. That leaves `s` and its two neighbouring directions (the
/// shortest route from `p` to `p + s + t` for any other `t`, through the two directions
/// bounding `s + t`, is at least 0.044 px shorter). The result is exactly the same: the
/// offer on a shortest path to `j` is never skipped (it would contradict that path being
/// shortest), and every other offer is refused anyway. A deep pixel thus makes 3 offers a
/// label instead of 32.
///
/// Float keys: the skipped offer is larger by the margin times `1/s`, against a rounding
/// error of a few units in the last place of the key; the margin is at least about
/// 0.044 px against `1.2e-7` times the distance per addition, so this holds for paths
/// up to tens of thousands of pixels.
pub(crate) struct Forward {
    /// Per step `n` (the step a label came by), a bit for each step worth taking next.
    pub(crate) sets: Vec<u32>,
    /// How far (Chebyshev, pixels) from the pixel the skipping routes reach: a pixel is
    /// deep when every pixel this close is opaque.
    pub(crate) radius: usize,
}

/// A skipped step must be at least this much longer (pixels) than the route replacing it.
const FORWARD_MARGIN: f32 = 0.02;

#[cfg(test)]
thread_local! {
    /// Tests only: when set, [`Forward::of`] keeps every step (the propagation before the
    /// forward steps), the baseline the tests compare with.
    pub(crate) static EVERY_STEP: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

impl Forward {
    /// The table of `metric`'s stencil, built on first use and kept: it depends only on the
    /// stencil's steps, which depend only on the metric (building it took 3.7 ms natively,
    /// more than half of a 256² chamfer pass).
    pub(crate) fn of(metric: Metric, stencil: &Stencil) -> &'static Self {
        #[cfg(test)]
        if EVERY_STEP.with(std::cell::Cell::get) {
            // No sets: `after` then offers every step.
            static EVERY: Forward = Forward {
                sets: Vec::new(),
                radius: 0,
            };
            return &EVERY;
        }
        static CHAMFER: OnceLock<Forward> = OnceLock::new();
        static OTHER: OnceLock<Forward> = OnceLock::new();
        let cell = if metric == Metric::Chamfer {
            &CHAMFER
        } else {
            &OTHER
        };
        let table = cell.get_or_init(|| Self::new(stencil));
        debug_assert_eq!(table.sets.len(), stencil.steps.len());
        table
    }

    /// Builds the table of `stencil` (see [`Forward::of`] for the kept one).
    pub(crate) fn new(stencil: &Stencil) -> Self {
        let deltas: Vec<(i32, i32)> = stencil.steps.iter().map(|s| s.delta).collect();
        let lens: Vec<f32> = stencil.steps.iter().map(|s| s.len).collect();
        let all = (0..stencil.steps.len().min(32)).fold(0u32, |m, n| m | (1 << n));
        let mut radius = 0usize;
        let mut sets = Vec::with_capacity(deltas.len());
        for (&s, &ls) in deltas.iter().zip(&lens) {
            let mut set = 0u32;
            for (m, (&t, &lt)) in deltas.iter().zip(&lens).enumerate().take(32) {
                let v = (s.0 + t.0, s.1 + t.1);
                match shortest_route(&deltas, &lens, v) {
                    Some((len, reach)) if len + FORWARD_MARGIN < ls + lt => {
                        // The route starts at `p = i - s`: its cells lie within `reach` of
                        // `p`, so within `reach + |s|` of `i`.
                        let from_i = reach + s.0.unsigned_abs().max(s.1.unsigned_abs()) as usize;
                        radius = radius.max(from_i);
                    }
                    _ => set |= 1 << m,
                }
            }
            sets.push(set & all);
        }
        Self { sets, radius }
    }

    /// The steps to take from a deep pixel after coming by step `n`.
    #[inline(always)]
    pub(crate) fn after(&self, n: usize) -> u32 {
        self.sets.get(n).copied().unwrap_or(u32::MAX)
    }
}

/// The shortest route of stencil steps from a pixel to the one `v` away, through the two
/// neighbouring step directions whose cone holds `v` (integer counts: the cones are
/// unimodular): its length and how far (Chebyshev) its cells, the cells its steps cross
/// included, get from the start. `None` only if no such pair exists.
fn shortest_route(deltas: &[(i32, i32)], lens: &[f32], v: (i32, i32)) -> Option<(f32, usize)> {
    if v == (0, 0) {
        return Some((0.0, 0));
    }
    let mut best: Option<(f32, usize)> = None;
    for (&a, &la) in deltas.iter().zip(lens) {
        for (&b, &lb) in deltas.iter().zip(lens) {
            let det = a.0 * b.1 - a.1 * b.0;
            if det.abs() != 1 {
                continue;
            }
            // v = alpha a + beta b, exactly (det = ±1).
            let alpha = (v.0 * b.1 - v.1 * b.0) * det;
            let beta = (a.0 * v.1 - a.1 * v.0) * det;
            if alpha < 0 || beta < 0 {
                continue;
            }
            let len = alpha as f32 * la + beta as f32 * lb;
            // Every cell a step crosses lies in the box of its two ends, so the route's
            // cells lie in the boxes of its corners: 0, alpha a, alpha a + beta b = v.
            let corner = (alpha * a.0, alpha * a.1);
            let reach = [corner, v]
                .iter()
                .map(|c| c.0.unsigned_abs().max(c.1.unsigned_abs()) as usize)
                .max()
                .unwrap_or(0);
            if best.is_none_or(|(l, _)| len < l) {
                best = Some((len, reach));
            }
        }
    }
    best
}

/// A heap entry ordered by smallest key first.
#[derive(Clone, Copy)]
pub(crate) struct Entry {
    pub(crate) key: f32,
    pub(crate) node: u32,
    pub(crate) tag: u32,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .key
            .total_cmp(&self.key)
            .then_with(|| other.node.cmp(&self.node))
            .then_with(|| other.tag.cmp(&self.tag))
    }
}

/// A monotone bucket queue (Dial's algorithm): keys are grouped in buckets of `width`,
/// buckets are taken in increasing order, and within a bucket entries come by pixel index
/// (for memory locality) and, for one pixel, by increasing key. With `width` at most the
/// smallest step no entry can improve another of its own bucket, so every pixel sees its
/// entries in exactly Dijkstra's order; `span` (the largest step) sizes the ring.
/// Entries outside the ring's window wait in a list sorted by key.
pub(crate) struct BucketQueue {
    width: f32,
    ring: Vec<Vec<Entry>>,
    /// The bucket being processed, sorted with the smallest key last.
    current: Vec<Entry>,
    cur: u64,
    started: bool,
    in_ring: usize,
    /// Entries beyond the ring's window, sorted with the smallest key last.
    pending: Vec<Entry>,
    /// Scratch for the radix sort of a bucket.
    scratch: Vec<Entry>,
    /// Whether every other bucket is swept from the last pixel to the first (see
    /// [`BucketQueue::alternating`]).
    alternate: bool,
}

impl BucketQueue {
    pub(crate) fn new(width: f32, span: f32, mut initial: Vec<Entry>) -> Self {
        let width = if width.is_finite() && width > 0.0 {
            width
        } else {
            1.0
        };
        let buckets = (span / width).ceil();
        let buckets = if buckets.is_finite() {
            buckets.clamp(1.0, 1.0e5) as usize
        } else {
            1
        };
        crate::sort::sort_by_u32_key(&mut initial, |e| !crate::sort::f32_key(e.key));
        let mut q = Self {
            width,
            // A power of two, so a bucket's place in the ring is a mask, not a division
            // (the `%` was 4% of the weighting's native time, a 32-bit `div` per push).
            ring: vec![Vec::new(); (buckets + 2).next_power_of_two()],
            current: Vec::new(),
            cur: 0,
            started: false,
            in_ring: 0,
            pending: initial,
            scratch: Vec::new(),
            alternate: false,
        };
        if let Some(e) = q.pending.last() {
            q.cur = q.bucket(e.key);
        }
        q
    }

    /// Sweeps every other bucket from the last pixel to the first: a bucket then starts
    /// where the one before ended, in what it left in the cache. For the weighting, whose
    /// labels do not fit the cache, that cut its simulated cache misses by 16% (cachegrind,
    /// 512², 32 bones) and its native time by 4-8% (1024²; no change measurable in wasm);
    /// the one-bone pass, which mostly stays in the L2 cache, gained nothing and keeps the
    /// one direction. The order stays exact: a pixel's entries still come by increasing key.
    pub(crate) fn alternating(mut self) -> Self {
        self.alternate = true;
        self
    }

    fn bucket(&self, key: f32) -> u64 {
        (key / self.width).max(0.0) as u64
    }

    /// Where bucket `a` sits in the ring (whose length is a power of two).
    #[inline(always)]
    fn place(&self, a: u64) -> usize {
        (a & (self.ring.len() as u64).wrapping_sub(1)) as usize
    }

    pub(crate) fn push(&mut self, e: Entry) {
        let _ = self.push_tracked(e);
    }

    /// [`BucketQueue::push`], returning the entry's place in its bucket when it went to a
    /// bucket still to come (for [`BucketQueue::decrease`]), else `u32::MAX`.
    pub(crate) fn push_tracked(&mut self, e: Entry) -> u32 {
        let a = self.bucket(e.key);
        let r = self.ring.len() as u64;
        let at = self.place(a);
        if self.started && a <= self.cur {
            // Only by rounding: process it within the current bucket.
            self.current.push(e);
        } else if a - self.cur >= r {
            // (a > cur here; a difference, not `cur + r`, cannot overflow when keys so
            // large that their buckets saturate at u64::MAX.)
            let pos = self.pending.partition_point(|x| x.key > e.key);
            self.pending.insert(pos, e);
        } else if let Some(bucket) = self.ring.get_mut(at) {
            let pos = u32::try_from(bucket.len()).unwrap_or(u32::MAX);
            bucket.push(e);
            self.in_ring += 1;
            return pos;
        }
        u32::MAX
    }

    /// Lowers, in place, the key of the entry [`BucketQueue::push_tracked`] put at `pos`
    /// (`node`, a tag with the same low 16 bits as `tag`, key `old`) to `new`, and gives it
    /// `tag`, when `new` falls in the same bucket and that bucket is still to come: the
    /// same order of pops as pushing `new` afterwards, minus the outdated entry. (The low
    /// 16 bits name the label; the weighting keeps the step it came by above them.)
    /// Returns whether it did; otherwise nothing changed.
    pub(crate) fn decrease(&mut self, pos: u32, node: u32, tag: u32, old: f32, new: f32) -> bool {
        let a = self.bucket(old);
        if !self.started || a <= self.cur || self.bucket(new) != a || new > old {
            return false;
        }
        let r = self.ring.len() as u64;
        if a - self.cur >= r {
            return false;
        }
        let at = self.place(a);
        let entry = self
            .ring
            .get_mut(at)
            .and_then(|bucket| bucket.get_mut(pos as usize));
        match entry {
            Some(e)
                if e.node == node
                    && e.tag & 0xffff == tag & 0xffff
                    && e.key.to_bits() == old.to_bits() =>
            {
                e.key = new;
                e.tag = tag;
                true
            }
            _ => false,
        }
    }

    pub(crate) fn pop(&mut self) -> Option<Entry> {
        loop {
            if let Some(e) = self.current.pop() {
                return Some(e);
            }
            if self.started {
                self.cur = self.cur.saturating_add(1);
            } else {
                self.started = true;
            }
            if self.in_ring == 0 {
                let next = self.pending.last()?.key;
                self.cur = self.cur.max(self.bucket(next));
            }
            let r = self.ring.len() as u64;
            while let Some(&e) = self.pending.last() {
                let a = self.bucket(e.key);
                if a.saturating_sub(self.cur) >= r {
                    break;
                }
                self.pending.pop();
                let at = self.place(a.max(self.cur));
                if let Some(bucket) = self.ring.get_mut(at) {
                    bucket.push(e);
                    self.in_ring += 1;
                }
            }
            let at = self.place(self.cur);
            if let Some(bucket) = self.ring.get_mut(at) {
                std::mem::swap(bucket, &mut self.current);
                self.in_ring -= self.current.len();
                let upward = self.alternate && self.cur & 1 == 1;
                sort_bucket(&mut self.current, &mut self.scratch, upward);
            }
        }
    }
}

/// Orders one bucket by pixel (for locality), then by key: every pixel sees its own entries
/// in increasing key order. Largest first (`pop` takes the end, so the sweep goes from the
/// first pixel to the last), or smallest first when `upward`. A radix sort on the pixel
/// (buckets hold hundreds to thousands of entries; a comparison sort was a fifth of the
/// weighting's time), then an insertion pass over each pixel's few entries by key.
fn sort_bucket(v: &mut Vec<Entry>, scratch: &mut Vec<Entry>, upward: bool) {
    if v.len() < 64 {
        crate::sort::sort_by(v, |a, b| {
            let k = |e: &Entry| (u64::from(e.node) << 32) | u64::from((e.key + 0.0).to_bits());
            if upward {
                a.node.cmp(&b.node).then(k(b).cmp(&k(a)))
            } else {
                k(b).cmp(&k(a))
            }
        });
        return;
    }
    // All four byte histograms in one read.
    let mut counts = [[0u32; 256]; 4];
    for e in v.iter() {
        for (byte, hist) in e.node.to_le_bytes().into_iter().zip(counts.iter_mut()) {
            if let Some(c) = hist.get_mut(usize::from(byte)) {
                *c += 1;
            }
        }
    }
    let n = v.len() as u32;
    if scratch.len() != v.len() {
        scratch.resize(
            v.len(),
            Entry {
                key: 0.0,
                node: 0,
                tag: 0,
            },
        );
    }
    for (shift, hist) in (0u32..).step_by(8).zip(counts.iter_mut()) {
        if hist.contains(&n) {
            continue; // one digit for all: this pass would not move anything
        }
        // Descending digits: the largest pixel first (popped last); ascending when the
        // bucket is swept upward.
        let mut at = 0u32;
        let mut place = |c: &mut u32| {
            let k = *c;
            *c = at;
            at += k;
        };
        if upward {
            hist.iter_mut().for_each(&mut place);
        } else {
            hist.iter_mut().rev().for_each(&mut place);
        }
        for &e in v.iter() {
            if let Some(c) = hist.get_mut(usize::from((e.node >> shift) as u8)) {
                if let Some(slot) = scratch.get_mut(*c as usize) {
                    *slot = e;
                }
                *c += 1;
            }
        }
        std::mem::swap(v, scratch);
    }
    // Within each pixel's run, the largest key first.
    for i in 1..v.len() {
        let mut j = i;
        while j > 0 {
            let (Some(a), Some(b)) = (v.get(j - 1), v.get(j)) else {
                break;
            };
            if a.node != b.node || a.key >= b.key {
                break;
            }
            v.swap(j - 1, j);
            j -= 1;
        }
    }
}

/// Whether the step from padded cell `i` lands on an opaque cell through opaque cells;
/// returns the target.
#[inline]
pub(crate) fn step_target(grid: &Grid, i: usize, step: &Step) -> Option<usize> {
    let j = i.checked_add_signed(step.offset)?;
    if !grid.is_opaque(j) {
        return None;
    }
    for &v in &step.via {
        if !grid.is_opaque(i.checked_add_signed(v)?) {
            return None;
        }
    }
    for &(a, b) in &step.corners {
        if !grid.passes_corner(i.checked_add_signed(a)?, i.checked_add_signed(b)?) {
            return None;
        }
    }
    Some(j)
}

/// Single-source-set Dijkstra into `dist` (padded), not expanding beyond `cutoff`.
pub(crate) fn propagate(
    grid: &Grid,
    stencil: &Stencil,
    forward: Option<&Forward>,
    seeds: &[(usize, f32)],
    cutoff: f32,
    dist: &mut [f32],
) {
    let mut initial = Vec::with_capacity(seeds.len());
    for &(i, d) in seeds {
        if let Some(slot) = dist.get_mut(i) {
            if d < *slot && d <= cutoff {
                *slot = d;
                initial.push(Entry {
                    key: d,
                    node: i as u32,
                    tag: 0,
                });
            }
        }
    }
    let longest = stencil.steps.iter().map(|s| s.len).fold(1.0, f32::max);
    let mut heap = BucketQueue::new(1.0, longest, initial);
    let interior = grid.interior(stencil.reach);
    // With `forward`, a pixel whose neighbourhood is opaque that far spreads only along
    // the forward steps of the step it was reached by (the entry's tag: step + 1, 0 for a
    // seed); the same field to the bit ([`Forward`]).
    let deep = forward.map(|f| grid.interior(f.radius.max(stencil.reach)));
    while let Some(Entry { key, node, tag }) = heap.pop() {
        let i = node as usize;
        if dist.get(i).is_none_or(|&d| key > d) {
            continue;
        }
        let unchecked = interior.get(i) == Some(&true);
        let take = match (forward, &deep) {
            (Some(f), Some(deep)) if tag > 0 && deep.get(i) == Some(&true) => {
                f.after(tag as usize - 1)
            }
            _ => u32::MAX,
        };
        for (n, step) in stencil.steps.iter().enumerate() {
            if n < 32 && take & (1 << n) == 0 {
                continue;
            }
            let target = if unchecked {
                i.checked_add_signed(step.offset)
            } else {
                step_target(grid, i, step)
            };
            let Some(j) = target else {
                continue;
            };
            let nd = key + step.len;
            if nd > cutoff {
                continue;
            }
            if let Some(slot) = dist.get_mut(j) {
                if nd < *slot {
                    *slot = nd;
                    heap.push(Entry {
                        key: nd,
                        node: j as u32,
                        tag: n as u32 + 1,
                    });
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::{BucketQueue, Entry};
    use crate::mask::Mask;

    /// xorshift64: fixed seeds, the same stream on every target.
    pub(crate) struct Rng(pub(crate) u64);

    impl Rng {
        pub(crate) fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }

        pub(crate) fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }

        fn unit(&mut self) -> f32 {
            (self.next() >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// A fixed-seed opaque blob, 48 to 107 px a side, with up to 8 transparent discs and
    /// bars (holes, notches, narrow passages), in two of three single transparent specks
    /// (up to one pixel in 150) that block some routes near a pixel and not others, and up
    /// to 6 one-pixel slits with a gap.
    pub(crate) fn blob_mask(rng: &mut Rng) -> Mask {
        let (w, h) = (48 + rng.below(60) as u32, 48 + rng.below(60) as u32);
        let mut alpha = vec![255u8; (w * h) as usize];
        for _ in 0..rng.below(9) {
            let (cx, cy) = (
                rng.below(u64::from(w)) as i64,
                rng.below(u64::from(h)) as i64,
            );
            let (rx, ry) = (1 + rng.below(12) as i64, 1 + rng.below(12) as i64);
            let disc = rng.below(2) == 0;
            for y in (cy - ry).max(0)..(cy + ry).min(i64::from(h)) {
                for x in (cx - rx).max(0)..(cx + rx).min(i64::from(w)) {
                    let (dx, dy) = ((x - cx) as f32 / rx as f32, (y - cy) as f32 / ry as f32);
                    if !disc || dx * dx + dy * dy <= 1.0 {
                        alpha[(y * i64::from(w) + x) as usize] = 0;
                    }
                }
            }
        }
        for _ in 0..rng.below(3) * u64::from(w * h) / 300 {
            let at = rng.below(u64::from(w * h)) as usize;
            alpha[at] = 0;
        }
        // One-pixel slits along steps of the stencil, each with a one-pixel gap.
        for _ in 0..rng.below(7) {
            let (x0, y0) = (
                rng.below(u64::from(w)) as i64,
                rng.below(u64::from(h)) as i64,
            );
            let dir =
                [(1i64, 0i64), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2)][rng.below(6) as usize];
            let len = 3 + rng.below(40) as i64;
            let gap = rng.below(len as u64) as i64;
            for t in (0..len).filter(|&t| t != gap) {
                let (x, y) = (x0 + dir.0 * t, y0 + dir.1 * t);
                if x >= 0 && y >= 0 && x < i64::from(w) && y < i64::from(h) {
                    alpha[(y * i64::from(w) + x) as usize] = 0;
                }
            }
        }
        Mask::from_alpha(w, h, alpha, 128).unwrap()
    }

    crate::both_targets! {
        /// A chamfer field spreading along forward steps only from deep pixels equals the
        /// field spreading along every step from every pixel, to the bit, on fixed-seed
        /// blobs with holes, bars and single-pixel specks.
        fn forward_steps_give_the_same_chamfer_field() {
            use super::{propagate, Forward, Grid, Metric, Stencil};
            for seed in 1..=40u64 {
                let mut rng = Rng(seed.wrapping_mul(0x2545_f491_4f6c_dd1d) | 1);
                let mask = blob_mask(&mut rng);
                let (w, h) = (mask.width(), mask.height());
                let grid = Grid::new(&mask);
                let stencil = Stencil::new(&grid, Metric::Chamfer);
                let forward = Forward::new(&stencil);
                let (x, y) = (rng.below(u64::from(w)) as f32, rng.below(u64::from(h)) as f32);
                let seeds = grid.seeds(glam::Vec2::new(x, y), glam::Vec2::new(x + 5.0, y + 2.0));
                let mut all = vec![f32::INFINITY; grid.len()];
                let mut fewer = all.clone();
                propagate(&grid, &stencil, None, &seeds, f32::INFINITY, &mut all);
                propagate(&grid, &stencil, Some(&forward), &seeds, f32::INFINITY, &mut fewer);
                for (i, (a, b)) in all.iter().zip(&fewer).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "seed {seed}, cell {i}: {a} vs {b}");
                }
            }
        }

        /// Drives the queue as the Dijkstras do (every push at least one `width` after the key
        /// just popped, at most `span` after it, some pushes lowered in place) and checks what
        /// it promises: buckets come in increasing order, a pixel's entries in increasing key
        /// order, and every entry pushed comes out once, with its lowered key. Ring lengths
        /// from 4 to 64 and spans past the ring's window (entries waiting in `pending`) run
        /// through the place-in-ring arithmetic, wrap-around included.
        fn bucket_queue_pops_in_dijkstra_order() {
            for seed in 1..=40u64 {
                let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
                let width = 0.25 + rng.unit() * 2.0;
                let span = width * (1.0 + rng.below(40) as f32 + rng.unit());
                // Some pushes go beyond the declared span, to the pending list.
                let far = span * 3.0;
                let nodes = 1 + rng.below(50) as u32;
                let initial: Vec<Entry> = (0..1 + rng.below(8))
                    .map(|t| Entry {
                        key: rng.unit() * span,
                        node: rng.below(u64::from(nodes)) as u32,
                        tag: t as u32,
                    })
                    .collect();
                let mut queue = BucketQueue::new(width, span, initial.clone());
                if seed % 2 == 0 {
                    queue = queue.alternating();
                }
                // Live entries by tag: (node, key), and where push_tracked put them.
                let mut live: Vec<Option<(u32, f32)>> =
                    initial.iter().map(|e| Some((e.node, e.key))).collect();
                let mut places: Vec<u32> = vec![u32::MAX; live.len()];
                let mut last_bucket = 0u64;
                let mut last_key_at = vec![f32::NEG_INFINITY; nodes as usize];
                let mut popped = 0usize;
                while let Some(e) = queue.pop() {
                    let slot = live.get_mut(e.tag as usize).expect("a tag that was pushed");
                    let (node, key) = slot.take().expect("each entry popped once");
                    assert_eq!(
                        (node, key.to_bits()),
                        (e.node, e.key.to_bits()),
                        "seed {seed}"
                    );
                    let bucket = (e.key / width) as u64;
                    assert!(
                        bucket >= last_bucket,
                        "seed {seed}: bucket {bucket} after {last_bucket}"
                    );
                    last_bucket = bucket;
                    let at = &mut last_key_at[e.node as usize];
                    assert!(
                        e.key >= *at,
                        "seed {seed}: node {} key {} after {}",
                        e.node,
                        e.key,
                        *at
                    );
                    *at = e.key;
                    popped += 1;
                    if live.len() > 3000 {
                        continue;
                    }
                    for _ in 0..rng.below(4) {
                        let reach = if rng.below(10) == 0 { far } else { span };
                        let key = e.key + width + rng.unit() * (reach - width);
                        let node = rng.below(u64::from(nodes)) as u32;
                        let tag = live.len() as u32;
                        let pos = queue.push_tracked(Entry { key, node, tag });
                        live.push(Some((node, key)));
                        places.push(pos);
                    }
                    // Lower a random live entry in place, as a shorter path for it would.
                    let t = rng.below(live.len() as u64) as usize;
                    if let (Some(Some((node, old))), Some(&pos)) = (live.get(t), places.get(t)) {
                        let (node, old) = (*node, *old);
                        let new = old - rng.unit() * width * 0.5;
                        if new >= e.key + width && queue.decrease(pos, node, t as u32, old, new) {
                            live[t] = Some((node, new));
                        }
                    }
                }
                assert!(
                    live.iter().all(Option::is_none),
                    "seed {seed}: entries left in the queue"
                );
                assert_eq!(popped, live.len(), "seed {seed}");
            }
        }
    }
}
