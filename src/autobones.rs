//! Suggests a skeleton from the sprite's shape (issue 10).
//!
//! [`suggest_skeleton`] thins the opaque area of a [`Mask`] to a one-pixel skeleton and turns
//! that into bones:
//!
//! 1. **Distance transform**: the exact Euclidean distance from every opaque pixel centre
//!    to the nearest transparent one (Felzenszwalb–Huttenlocher; outside the image counts
//!    as transparent). It is the local radius `r` of the shape.
//! 2. **Thinning**: Zhang–Suen thinning of each island to an 8-connected pixel skeleton,
//!    read as a graph with m-adjacency (a diagonal step only where no orthogonal one joins
//!    the same pixels), collapsed to junctions, end points and the pixel paths between them.
//!    Islands are those of the mesh ([`crate::mask`]'s corner rule): two pixels touching at
//!    a corner the rule cuts are no neighbours, for the thinning or the graph, and no bone
//!    passes such a corner. Pinholes (holes under 16 pixels, counted as the outline counts
//!    holes, which the mesh fills too) are filled for the distance transform and the
//!    thinning, then the paths are routed around them on opaque pixels.
//! 3. **Cycles** (around holes) are cut at their thinnest pixel, keeping a spanning tree of
//!    the thickest paths, so the bones form a tree.
//! 4. **Pruning**: a leaf branch is dropped, shortest first, while it reaches less than
//!    `spur_factor × r` beyond the inscribed circle of its junction (`length + r_tip - r`) or
//!    is shorter than `min_branch_length`.
//! 5. **Root**: a point bone at the thickest central junction: among junctions whose radius
//!    is within 70% of the largest, the one closest (along the skeleton) to its farthest
//!    end point. A skeleton without junction gets its root on the thickest part near the
//!    middle of its path; a blob whose skeleton is shorter than its diameter gets only a root.
//! 6. **Chains**: a depth-first walk from the root; at each junction the branch that goes
//!    on straightest continues the chain, the others start chains of their own. A chain's
//!    path becomes bones with a joint where it bends more than `bend_angle_deg`
//!    (Douglas–Peucker, then merging the joints that turn least), with no bone longer than
//!    the maximum bone length, and with extra joints wherever a straight bone would leave
//!    the opaque area (segments are sampled every quarter pixel). The last bone of a branch
//!    is extended along its direction to about a pixel from the outline.
//!
//! Every island with at least `min_island_area` pixels gets its own root. Names say where a
//! bone is: `root`, then `branchK.J` for bone `J` (from 1, root side first) of chain `K`
//! (numbered from 1 in walk order, biggest branches first); islands after the largest are
//! numbered by decreasing area and prefixed, `island2.root`, `island2.branch1.1`, ...
//!
//! ```
//! use sprite_rig::autobones::{suggest_skeleton, SuggestOptions};
//! use sprite_rig::Mask;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A plus sign: four arms 8 px wide around the centre of a 64x64 image.
//! let alpha = (0..64 * 64)
//!     .map(|i| {
//!         let (x, y) = ((i % 64) as i32, (i / 64) as i32);
//!         let arm = |a: i32, b: i32| (a - 32).abs() < 4 && (b - 32).abs() < 28;
//!         if arm(x, y) || arm(y, x) { 255 } else { 0 }
//!     })
//!     .collect();
//! let mask = Mask::from_alpha(64, 64, alpha, 128)?;
//! let skeleton = suggest_skeleton(&mask, &SuggestOptions::default())?;
//! let chains = skeleton.bones().iter().filter(|b| b.name.ends_with(".1")).count();
//! assert_eq!(chains, 4);
//! assert!(skeleton.index_of("root").is_some());
//! # Ok(())
//! # }
//! ```

use crate::limits::MAX_BONES;
use crate::mask::Mask;
use crate::outline::island_labels;
use crate::skeleton::{Bone, Skeleton, SkeletonError};
use glam::Vec2;
use std::fmt;

/// Options of [`suggest_skeleton`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SuggestOptions {
    /// Approximate number of bones wanted, roots included; `None` (default) lets the bend
    /// angle and the maximum bone length decide. The bones are made longer or shorter to
    /// come near it, never to more than it where longer bones can get there; each chain
    /// has at least one bone and a bone bends where a straight one would leave the opaque
    /// area, so a shape with more branches or turns may still get more. Without it, a shape
    /// that would need more than [`MAX_BONES`] at the default lengths gets longer bones, as
    /// if it were [`MAX_BONES`].
    pub bone_count: Option<usize>,
    /// Leaf branches shorter than this many pixels are pruned (default 4).
    pub min_branch_length: f32,
    /// Leaf branches reaching less than this many junction radii beyond the junction's
    /// inscribed circle are pruned as spurs (default 1).
    pub spur_factor: f32,
    /// A joint goes where a branch bends more than this many degrees (default 30).
    pub bend_angle_deg: f32,
    /// Longest bone in pixels; `None` (default) is a fifth of the island's bounding box
    /// diagonal (at least 8 px). A branch's last bone is then stretched toward the outline
    /// (to about a pixel from it, by up to twice the local half-width plus 2 px), so it can
    /// be longer.
    pub max_bone_length: Option<f32>,
    /// Islands with fewer opaque pixels get no bones (default 16, as the mesh's
    /// `min_island_area`).
    pub min_island_area: u64,
}

impl Default for SuggestOptions {
    fn default() -> Self {
        Self {
            bone_count: None,
            min_branch_length: 4.0,
            spur_factor: 1.0,
            bend_angle_deg: 30.0,
            max_bone_length: None,
            min_island_area: 16,
        }
    }
}

impl SuggestOptions {
    /// Sets the approximate number of bones wanted (default: none).
    #[must_use]
    pub fn with_bone_count(mut self, bones: usize) -> Self {
        self.bone_count = Some(bones);
        self
    }

    /// Sets the shortest leaf branch kept, in pixels (default 4).
    #[must_use]
    pub fn with_min_branch_length(mut self, pixels: f32) -> Self {
        self.min_branch_length = pixels;
        self
    }

    /// Sets the spur factor, in junction radii (default 1).
    #[must_use]
    pub fn with_spur_factor(mut self, factor: f32) -> Self {
        self.spur_factor = factor;
        self
    }

    /// Sets the bend angle that makes a joint, in degrees (default 30).
    #[must_use]
    pub fn with_bend_angle_deg(mut self, degrees: f32) -> Self {
        self.bend_angle_deg = degrees;
        self
    }

    /// Sets the longest bone, in pixels (default: a fifth of the island's diagonal; a
    /// branch's last bone is stretched toward the outline past it).
    #[must_use]
    pub fn with_max_bone_length(mut self, pixels: f32) -> Self {
        self.max_bone_length = Some(pixels);
        self
    }

    /// Sets the smallest island that gets bones, in pixels (default 16).
    #[must_use]
    pub fn with_min_island_area(mut self, pixels: u64) -> Self {
        self.min_island_area = pixels;
        self
    }

    fn validate(&self) -> Result<(), SuggestError> {
        let bad = |option: &'static str, value: f64, expected: &'static str| {
            Err(SuggestError::BadOption {
                option,
                value,
                expected,
            })
        };
        if let Some(n) = self.bone_count {
            if n == 0 || n > MAX_BONES {
                return bad("bone_count", n as f64, "a whole number from 1 to 1024");
            }
        }
        if !self.min_branch_length.is_finite() || self.min_branch_length < 0.0 {
            return bad(
                "min_branch_length",
                f64::from(self.min_branch_length),
                "a finite number >= 0",
            );
        }
        if !self.spur_factor.is_finite() || self.spur_factor < 0.0 {
            return bad(
                "spur_factor",
                f64::from(self.spur_factor),
                "a finite number >= 0",
            );
        }
        if !self.bend_angle_deg.is_finite() || !(0.0..=180.0).contains(&self.bend_angle_deg) {
            return bad(
                "bend_angle_deg",
                f64::from(self.bend_angle_deg),
                "a number from 0 to 180",
            );
        }
        if let Some(l) = self.max_bone_length {
            if !l.is_finite() || l < 1.0 {
                return bad("max_bone_length", f64::from(l), "a finite number >= 1");
            }
        }
        Ok(())
    }
}

/// Why no skeleton could be suggested.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SuggestError {
    /// An option is out of range.
    BadOption {
        /// The option's name.
        option: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// No island has `min_island_area` opaque pixels.
    NoIsland {
        /// The smallest island area that gets bones.
        min_island_area: u64,
    },
    /// The bones found do not make a valid skeleton (too many bones for the limit).
    Skeleton(SkeletonError),
}

impl fmt::Display for SuggestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SuggestError::BadOption {
                option,
                value,
                expected,
            } => write!(f, "{option} must be {expected}, got {value}"),
            SuggestError::NoIsland { min_island_area } => write!(
                f,
                "no opaque island has {min_island_area} pixels or more to put bones in"
            ),
            SuggestError::Skeleton(e) => write!(f, "suggested skeleton is invalid: {e}"),
        }
    }
}

impl std::error::Error for SuggestError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SuggestError::Skeleton(e) => Some(e),
            _ => None,
        }
    }
}

/// Suggests a skeleton for the opaque area of `mask` (see the module docs).
///
/// # Errors
/// [`SuggestError::BadOption`] for an option out of range, [`SuggestError::NoIsland`] when
/// no island is large enough, [`SuggestError::Skeleton`] when more than
/// [`MAX_BONES`] bones would be needed even with the longest bones tried (a shape with
/// that many branches or turns).
pub fn suggest_skeleton(mask: &Mask, options: &SuggestOptions) -> Result<Skeleton, SuggestError> {
    options.validate()?;
    let grid = PixelGrid::new(mask);
    let (labels, count) = island_labels(mask, mask.threshold());
    // Per island: area and bounding box.
    let mut islands: Vec<IslandInfo> = (0..count)
        .map(|label| IslandInfo {
            label,
            area: 0,
            lo: (usize::MAX, usize::MAX),
            hi: (0, 0),
        })
        .collect();
    for (i, &label) in labels.iter().enumerate() {
        if let Some(info) = islands.get_mut(label as usize) {
            let (x, y) = (i % grid.w, i / grid.w);
            info.area += 1;
            info.lo = (info.lo.0.min(x), info.lo.1.min(y));
            info.hi = (info.hi.0.max(x), info.hi.1.max(y));
        }
    }
    islands.retain(|i| i.area >= options.min_island_area.max(1));
    if islands.is_empty() {
        return Err(SuggestError::NoIsland {
            min_island_area: options.min_island_area,
        });
    }
    // Largest first; equal areas in raster order.
    crate::sort::sort_by(&mut islands, |a, b| {
        b.area.cmp(&a.area).then(a.label.cmp(&b.label))
    });

    // Pinholes (holes under SMALL_HOLE pixels, which the mesh fills too) are filled for the
    // local radius and the thinning, so noise neither makes the shape look thin nor rings
    // the skeleton with cycles; the skeleton's paths are then routed around them on real
    // opaque pixels, and every inside check uses the real pixels.
    let filled = grid.with_small_holes_filled(SMALL_HOLE);
    let radius = distance_transform(&filled);
    let skeleton_pixels = zhang_suen(&filled);
    // The filled grid's corner cuts, as the thinning saw them.
    let mut graph = Graph::build(&filled, &skeleton_pixels, &radius);
    route_around_pinholes(&mut graph, &grid);
    let padded_labels = grid.pad_labels(&labels);

    let mut plans = Vec::with_capacity(islands.len());
    for island in &islands {
        plans.push(plan_island(
            &grid,
            &graph,
            &radius,
            &padded_labels,
            island,
            options,
        ));
    }
    let max_lengths: Vec<f32> = islands
        .iter()
        .map(|i| {
            let (w, h) = ((i.hi.0 - i.lo.0 + 1) as f32, (i.hi.1 - i.lo.1 + 1) as f32);
            options
                .max_bone_length
                .unwrap_or_else(|| ((w * w + h * h).sqrt() / 5.0).max(8.0))
        })
        .collect();
    let cap = options.max_bone_length;
    let emitted = |scale: f32| emitted_count(&grid, &plans, &max_lengths, scale, cap);
    let scale = match options.bone_count {
        Some(target) => refit_scale(
            fit_scale(&plans, &max_lengths, target, cap),
            target,
            &emitted,
        ),
        // More than a skeleton may hold at the default lengths (a comb with thousands of
        // teeth): longer bones, as if `bone_count` were the limit, rather than an error.
        None if emitted(1.0) > MAX_BONES => refit_scale(
            fit_scale(&plans, &max_lengths, MAX_BONES, cap),
            MAX_BONES,
            &emitted,
        ),
        None => 1.0,
    };

    let mut bones = Vec::new();
    for (n, (plan, max_length)) in plans.iter().zip(&max_lengths).enumerate() {
        let prefix = if n == 0 {
            String::new()
        } else {
            format!("island{}.", n + 1)
        };
        emit_island(
            &grid,
            &radius,
            plan,
            scaled_length(*max_length, scale, cap),
            &prefix,
            &mut bones,
        );
    }
    Skeleton::new(bones).map_err(SuggestError::Skeleton)
}

struct IslandInfo {
    label: u32,
    area: u64,
    lo: (usize, usize),
    hi: (usize, usize),
}

/// Holes with fewer pixels do not count for the local radius (the mesh's default
/// `min_hole_area`).
const SMALL_HOLE: usize = 16;

/// Padding around the image in [`PixelGrid`]: one transparent pixel on every side.
const PAD: usize = 1;

/// The opaque flags with a one-pixel transparent border (so neighbours need no bounds
/// checks beyond `get`).
struct PixelGrid {
    /// Unpadded size.
    w: usize,
    /// Padded row length and height.
    pw: usize,
    ph: usize,
    opaque: Vec<bool>,
    /// Per padded pixel, bit `k / 2` for each diagonal neighbour `k` of [`PixelGrid::ring`]
    /// (NE, SE, SW, NW) it touches only at a corner where [`crate::mask`]'s corner rule
    /// keeps them apart (two solid corners): the thinning and the skeleton's adjacency do
    /// not link them, so no path runs from one island into the other.
    cut: Vec<u8>,
    /// Whether any [`PixelGrid::cut`] bit is set (most masks have none).
    any_cut: bool,
}

impl PixelGrid {
    fn new(mask: &Mask) -> Self {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        let (pw, ph) = (w + 2 * PAD, h + 2 * PAD);
        let mut opaque = vec![false; pw * ph];
        let t = mask.threshold();
        for (i, &a) in mask.alpha().iter().enumerate() {
            let (x, y) = (i % w.max(1), i / w.max(1));
            if let Some(slot) = opaque.get_mut((y + PAD) * pw + x + PAD) {
                *slot = a >= t;
            }
        }
        let mut grid = Self {
            w,
            pw,
            ph,
            opaque,
            cut: Vec::new(),
            any_cut: false,
        };
        grid.cut = grid.cut_corners();
        grid.any_cut = grid.cut.iter().any(|&c| c != 0);
        grid
    }

    /// The [`PixelGrid::cut`] bits of the opaque pixels.
    fn cut_corners(&self) -> Vec<u8> {
        let pw = self.pw as i64;
        let opaque =
            |x: i64, y: i64| x >= 0 && y >= 0 && x < pw && self.is_opaque((y * pw + x) as usize);
        let mut cut = vec![0u8; self.opaque.len()];
        let (w, h) = (
            self.pw.saturating_sub(2 * PAD),
            self.ph.saturating_sub(2 * PAD),
        );
        for (i, slot) in cut.iter_mut().enumerate() {
            let (x, y) = (i % self.pw, i / self.pw);
            // Image pixels only (the padding is transparent), so the ring is in the grid.
            if x < PAD || y < PAD || x >= w + PAD || y >= h + PAD || !self.is_opaque(i) {
                continue;
            }
            let ring = self.ring(i).map(|j| self.is_opaque(j));
            // NE, SE, SW, NW are ring[1], [3], [5], [7], each between two side neighbours.
            for (bit, (dx, dy)) in [(1, -1), (1, 1), (-1, 1), (-1, -1)].into_iter().enumerate() {
                let k = 2 * bit + 1;
                let saddle = ring[k] && !ring[k - 1] && !ring[(k + 1) % 8];
                if !saddle {
                    continue;
                }
                let (x, y) = (x as i64, y as i64);
                let (cx, cy) = (x + i64::from(dx > 0), y + i64::from(dy > 0));
                if !crate::mask::corner_joins(opaque, cx, cy) {
                    *slot |= 1 << bit;
                }
            }
        }
        cut
    }

    /// Which of the 8 neighbours of [`PixelGrid::ring`] are on in `on` and linked to `i`
    /// (a diagonal one is not across a [`PixelGrid::cut`] corner).
    fn linked_on(&self, on: &[bool], i: usize) -> [bool; 8] {
        let cut = self.cut.get(i).copied().unwrap_or(0);
        let ring = self.ring(i);
        if cut == 0 {
            return ring.map(|j| on.get(j).copied().unwrap_or(false));
        }
        std::array::from_fn(|k| {
            let linked = k % 2 == 0 || cut & (1 << (k / 2)) == 0;
            linked
                && ring
                    .get(k)
                    .and_then(|&j| on.get(j))
                    .copied()
                    .unwrap_or(false)
        })
    }

    fn is_opaque(&self, i: usize) -> bool {
        self.opaque.get(i).copied().unwrap_or(false)
    }

    /// Whether opaque pixel `i` and its diagonal neighbour in direction `(dx, dy)` meet at a
    /// [`PixelGrid::cut`] corner.
    fn cut_towards(&self, i: usize, dx: isize, dy: isize) -> bool {
        let bit = match (dx > 0, dy > 0) {
            (true, false) => 0,
            (true, true) => 1,
            (false, true) => 2,
            (false, false) => 3,
        };
        self.cut.get(i).is_some_and(|c| c & (1 << bit) != 0)
    }

    /// The same grid with every hole of fewer than `max_area` pixels made opaque. Holes are
    /// the outline's: transparent pixels joined by an edge, or at a [`PixelGrid::cut`]
    /// corner, that do not reach the image edge.
    fn with_small_holes_filled(&self, max_area: usize) -> Self {
        // Most masks have no cut corner: then holes are joined by edges only.
        let any_cut = self.any_cut;
        let mut opaque = self.opaque.clone();
        let mut seen = self.opaque.clone();
        let mut component = Vec::new();
        for start in 0..opaque.len() {
            if seen.get(start).copied().unwrap_or(true) {
                continue;
            }
            component.clear();
            component.push(start);
            if let Some(s) = seen.get_mut(start) {
                *s = true;
            }
            let mut k = 0;
            let mut reaches_edge = false;
            while let Some(&p) = component.get(k) {
                k += 1;
                let (x, y) = (p % self.pw, p / self.pw);
                if x == 0 || y == 0 || x + 1 == self.pw || y + 1 == self.ph {
                    reaches_edge = true;
                    continue;
                }
                let mut next = [p - 1, p + 1, p - self.pw, p + self.pw, p, p, p, p];
                if any_cut {
                    let row = self.pw as isize;
                    for (slot, (dx, dy)) in
                        next[4..]
                            .iter_mut()
                            .zip([(1, -1), (1, 1), (-1, 1), (-1, -1)])
                    {
                        // Across a cut corner: both side pixels opaque and kept apart there.
                        let (s1, s2) = (p.wrapping_add_signed(dx), p.wrapping_add_signed(dy * row));
                        if self.is_opaque(s1) && self.is_opaque(s2) && self.cut_towards(s1, -dx, dy)
                        {
                            *slot = p.wrapping_add_signed(dy * row + dx);
                        }
                    }
                }
                // `p` itself (the unused diagonal slots) is seen already.
                for q in next {
                    if !seen.get(q).copied().unwrap_or(true) {
                        if let Some(s) = seen.get_mut(q) {
                            *s = true;
                        }
                        component.push(q);
                    }
                }
            }
            if !reaches_edge && component.len() < max_area {
                for &p in &component {
                    if let Some(o) = opaque.get_mut(p) {
                        *o = true;
                    }
                }
            }
        }
        let mut filled = Self {
            w: self.w,
            pw: self.pw,
            ph: self.ph,
            opaque,
            cut: self.cut.clone(),
            any_cut,
        };
        // The real pixels' cut corners, less those a filled pinhole now closes: a hole lies
        // within one island, so both pixels were on it and filling welds no two islands.
        let pw = filled.pw;
        for (i, bits) in filled
            .cut
            .iter_mut()
            .enumerate()
            .filter(|(_, b)| any_cut && **b != 0)
        {
            for (bit, [side_x, side_y]) in [
                [1, -(pw as isize)],
                [1, pw as isize],
                [-1, pw as isize],
                [-1, -(pw as isize)],
            ]
            .into_iter()
            .enumerate()
            {
                let open = |d: isize| {
                    i.checked_add_signed(d)
                        .is_some_and(|j| !filled.opaque.get(j).copied().unwrap_or(false))
                };
                if *bits & (1 << bit) != 0 && !(open(side_x) && open(side_y)) {
                    *bits &= !(1 << bit);
                }
            }
        }
        filled
    }

    /// Whether the image point `p` (pixels) lies on an opaque pixel.
    fn opaque_at(&self, p: Vec2) -> bool {
        if !(p.x >= 0.0 && p.y >= 0.0) {
            return false;
        }
        let (x, y) = (p.x.floor() as usize, p.y.floor() as usize);
        if x >= self.pw - 2 * PAD || y >= self.ph - 2 * PAD {
            return false;
        }
        self.is_opaque((y + PAD) * self.pw + x + PAD)
    }

    /// Whether the segment `a`-`b` stays on opaque pixels: every pixel it passes through
    /// is checked (the piece between each pair of successive grid-line crossings, and each
    /// crossing point itself, so a segment through a pixel corner checks that pixel too),
    /// and it never passes a [`PixelGrid::cut`] corner from one pixel to the other.
    fn segment_inside(&self, a: Vec2, b: Vec2) -> bool {
        if !a.is_finite() || !b.is_finite() {
            return false;
        }
        let mut ts = vec![0.0f32, 1.0];
        for (from, to) in [(a.x, b.x), (a.y, b.y)] {
            let d = to - from;
            if d == 0.0 {
                continue;
            }
            let (lo, hi) = (from.min(to).ceil() as i64, from.max(to).floor() as i64);
            for k in lo..=hi {
                let t = (k as f32 - from) / d;
                if (0.0..=1.0).contains(&t) {
                    ts.push(t);
                }
            }
        }
        crate::sort::sort_f32(&mut ts);
        ts.dedup();
        let at = |t: f32| a.lerp(b, t);
        let pixel = |p: Vec2| (p.x.floor() as isize, p.y.floor() as isize);
        ts.iter().all(|&t| self.opaque_at(at(t)))
            && ts
                .windows(2)
                .all(|w| matches!(w, [t0, t1] if self.opaque_at(at((t0 + t1) / 2.0))))
            // Through a pixel corner, from one pixel to its diagonal neighbour: not across a
            // cut corner (there, the two pixels are on different islands).
            && (!self.any_cut || ts.windows(3).all(|w| {
                let [t0, t1, t2] = [w[0], w[1], w[2]];
                let (p, q) = (pixel(at((t0 + t1) / 2.0)), pixel(at((t1 + t2) / 2.0)));
                let (dx, dy) = (q.0 - p.0, q.1 - p.1);
                if dx.abs() != 1 || dy.abs() != 1 {
                    return true;
                }
                let i = (p.1 + PAD as isize) * self.pw as isize + p.0 + PAD as isize;
                usize::try_from(i).is_ok_and(|i| !self.cut_towards(i, dx, dy))
            }))
    }

    /// Centre of padded pixel `i` in image pixels.
    fn centre(&self, i: usize) -> Vec2 {
        let (x, y) = (i % self.pw, i / self.pw);
        Vec2::new(x as f32 - PAD as f32 + 0.5, y as f32 - PAD as f32 + 0.5)
    }

    /// Island labels (as [`island_labels`] gives them) in padded indices.
    fn pad_labels(&self, labels: &[u32]) -> Vec<u32> {
        let mut out = vec![u32::MAX; self.pw * self.ph];
        for (i, &l) in labels.iter().enumerate() {
            let (x, y) = (i % self.w.max(1), i / self.w.max(1));
            if let Some(slot) = out.get_mut((y + PAD) * self.pw + x + PAD) {
                *slot = l;
            }
        }
        out
    }

    /// The 8 neighbours of padded index `i` in the order N, NE, E, SE, S, SW, W, NW
    /// (`i` must not be on the padded border, which is transparent).
    fn ring(&self, i: usize) -> [usize; 8] {
        let pw = self.pw;
        [
            i.wrapping_sub(pw),
            i.wrapping_sub(pw).wrapping_add(1),
            i.wrapping_add(1),
            i.wrapping_add(pw + 1),
            i.wrapping_add(pw),
            i.wrapping_add(pw).wrapping_sub(1),
            i.wrapping_sub(1),
            i.wrapping_sub(pw + 1),
        ]
    }
}

/// Euclidean distance from each padded pixel centre to the nearest transparent one
/// (0 on transparent pixels), by Felzenszwalb and Huttenlocher's exact transform.
fn distance_transform(grid: &PixelGrid) -> Vec<f32> {
    const FAR: f32 = 1e20;
    let (pw, ph) = (grid.pw, grid.ph);
    let mut d: Vec<f32> = grid
        .opaque
        .iter()
        .map(|&o| if o { FAR } else { 0.0 })
        .collect();
    let n = pw.max(ph);
    let mut f = vec![0.0f32; n];
    let mut out = vec![0.0f32; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f32; n + 1];
    // Columns, then rows.
    for x in 0..pw {
        for y in 0..ph {
            if let (Some(slot), Some(&value)) = (f.get_mut(y), d.get(y * pw + x)) {
                *slot = value;
            }
        }
        edt_1d(f.get(..ph).unwrap_or_default(), &mut out, &mut v, &mut z);
        for y in 0..ph {
            if let (Some(slot), Some(&value)) = (d.get_mut(y * pw + x), out.get(y)) {
                *slot = value;
            }
        }
    }
    for y in 0..ph {
        if let Some(row) = d.get(y * pw..(y + 1) * pw) {
            f.get_mut(..pw).unwrap_or_default().copy_from_slice(row);
        }
        edt_1d(f.get(..pw).unwrap_or_default(), &mut out, &mut v, &mut z);
        if let (Some(row), Some(src)) = (d.get_mut(y * pw..(y + 1) * pw), out.get(..pw)) {
            row.copy_from_slice(src);
        }
    }
    d.iter().map(|&s| s.sqrt()).collect()
}

/// One dimension of the squared distance transform: `out[q] = min_p (q - p)² + f[p]`.
fn edt_1d(f: &[f32], out: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let fv = |p: usize| f.get(p).copied().unwrap_or(f32::INFINITY);
    let mut k = 0usize;
    if let Some(v0) = v.get_mut(0) {
        *v0 = 0;
    }
    if let Some(z0) = z.get_mut(0) {
        *z0 = f32::NEG_INFINITY;
    }
    if let Some(z1) = z.get_mut(1) {
        *z1 = f32::INFINITY;
    }
    for q in 1..n {
        let qf = q as f32;
        loop {
            let vk = v.get(k).copied().unwrap_or(0);
            let vkf = vk as f32;
            let s = ((fv(q) + qf * qf) - (fv(vk) + vkf * vkf)) / (2.0 * (qf - vkf));
            let zk = z.get(k).copied().unwrap_or(f32::NEG_INFINITY);
            if s <= zk && k > 0 {
                k -= 1;
                continue;
            }
            k += 1;
            if let Some(slot) = v.get_mut(k) {
                *slot = q;
            }
            if let Some(slot) = z.get_mut(k) {
                *slot = s;
            }
            if let Some(slot) = z.get_mut(k + 1) {
                *slot = f32::INFINITY;
            }
            break;
        }
    }
    let mut k = 0usize;
    for q in 0..n {
        let qf = q as f32;
        while z.get(k + 1).copied().unwrap_or(f32::INFINITY) < qf {
            k += 1;
        }
        let vk = v.get(k).copied().unwrap_or(0);
        let dq = qf - vk as f32;
        if let Some(slot) = out.get_mut(q) {
            *slot = dq * dq + fv(vk);
        }
    }
}

/// Zhang–Suen thinning of the opaque pixels: one-pixel-wide, 8-connected skeleton flags
/// (padded indices). A diagonal neighbour across a [`PixelGrid::cut`] corner counts as
/// off, so each island thins as if alone.
fn zhang_suen(grid: &PixelGrid) -> Vec<bool> {
    let mut on = grid.opaque.clone();
    let is_on = |on: &[bool], j: usize| on.get(j).copied().unwrap_or(false);
    // Only pixels with a transparent neighbour can be deleted (an interior pixel has 8 opaque
    // neighbours, above the limit of 6), and a pixel becomes one only when a neighbour is
    // deleted: the candidates are the boundary, updated as it moves in, so the work follows
    // the area once rather than the area per iteration.
    let mut queued = vec![false; on.len()];
    let mut candidates: Vec<usize> = Vec::new();
    for i in 0..on.len() {
        if is_on(&on, i) && grid.ring(i).iter().any(|&j| !is_on(&on, j)) {
            candidates.push(i);
            if let Some(q) = queued.get_mut(i) {
                *q = true;
            }
        }
    }
    let mut doomed = Vec::new();
    loop {
        let mut changed = false;
        for pass in 0..2 {
            doomed.clear();
            for &i in &candidates {
                if is_on(&on, i) && deletable(grid, &on, i, pass) {
                    doomed.push(i);
                }
            }
            for &i in &doomed {
                if let Some(slot) = on.get_mut(i) {
                    *slot = false;
                }
            }
            for &i in &doomed {
                for j in grid.ring(i) {
                    if is_on(&on, j) && !queued.get(j).copied().unwrap_or(true) {
                        if let Some(q) = queued.get_mut(j) {
                            *q = true;
                        }
                        candidates.push(j);
                    }
                }
            }
            changed |= !doomed.is_empty();
        }
        candidates.retain(|&i| is_on(&on, i));
        if !changed {
            break;
        }
    }
    on
}

fn deletable(grid: &PixelGrid, on: &[bool], i: usize, pass: usize) -> bool {
    let p = grid.linked_on(on, i);
    let [p2, _, p4, _, p6, _, p8, _] = p;
    let b = p.iter().filter(|&&x| x).count();
    if !(2..=6).contains(&b) {
        return false;
    }
    let transitions = (0..8)
        .filter(|&k| {
            !p.get(k).copied().unwrap_or(false) && p.get((k + 1) % 8).copied().unwrap_or(false)
        })
        .count();
    if transitions != 1 {
        return false;
    }
    if pass == 0 {
        !(p4 && p6 && (p2 || p8))
    } else {
        !(p2 && p8 && (p4 || p6))
    }
}

/// Skeleton neighbours of `i` under m-adjacency: the 4 orthogonal neighbours, and a
/// diagonal neighbour only when neither orthogonal pixel between them is on (and the
/// corner between them is not [`PixelGrid::cut`]).
fn m_neighbours(grid: &PixelGrid, on: &[bool], i: usize) -> Vec<usize> {
    let ring = grid.ring(i);
    let linked = grid.linked_on(on, i);
    let is_on = |k: usize| linked.get(k).copied().unwrap_or(false);
    let mut out = Vec::with_capacity(4);
    for k in 0..8 {
        if !is_on(k) {
            continue;
        }
        if k % 2 == 1 && (is_on(k - 1) || is_on((k + 1) % 8)) {
            continue;
        }
        if let Some(&j) = ring.get(k) {
            out.push(j);
        }
    }
    out
}

/// The path `from`..=`to` a breadth-first search recorded in `came_from` (each pixel's
/// predecessor, `from` its own).
fn path_back(
    came_from: &std::collections::HashMap<usize, usize>,
    from: usize,
    to: usize,
) -> Vec<usize> {
    let mut out = vec![to];
    let mut cur = to;
    while cur != from {
        let Some(&prev) = came_from.get(&cur) else {
            break;
        };
        out.push(prev);
        cur = prev;
    }
    out.reverse();
    out
}

/// Pixels from `from` to `to` (both included) through the pixels of node `id`, each step
/// to an m-neighbour, so consecutive path pixels are always adjacent (a breadth-first
/// search; `[from, to]` if they are not connected, which the cluster growth rules out).
fn cluster_link(
    grid: &PixelGrid,
    on: &[bool],
    node_of: &[usize],
    id: usize,
    from: usize,
    to: usize,
) -> Vec<usize> {
    if from == to {
        return vec![from];
    }
    let mut came_from: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
    came_from.insert(from, from);
    let mut queue = std::collections::VecDeque::from([from]);
    while let Some(p) = queue.pop_front() {
        if p == to {
            return path_back(&came_from, from, to);
        }
        for q in m_neighbours(grid, on, p) {
            if node_of.get(q) == Some(&id) && !came_from.contains_key(&q) {
                came_from.insert(q, p);
                queue.push_back(q);
            }
        }
    }
    vec![from, to]
}

/// A junction or end point of the pixel skeleton.
#[derive(Debug, Clone)]
struct Node {
    /// Padded pixel index.
    pixel: usize,
    alive: bool,
}

/// A path of skeleton pixels between two nodes, both ends included.
#[derive(Debug, Clone)]
struct Edge {
    a: usize,
    b: usize,
    path: Vec<usize>,
    alive: bool,
}

/// The skeleton as nodes and pixel paths.
#[derive(Debug, Clone)]
struct Graph {
    nodes: Vec<Node>,
    edges: Vec<Edge>,
}

impl Graph {
    fn build(grid: &PixelGrid, on: &[bool], radius: &[f32]) -> Self {
        let n = on.len();
        // Neighbours are found on demand (at most 4 under m-adjacency), not stored per pixel.
        let neighbours = |i: usize| -> Vec<usize> {
            if on.get(i).copied().unwrap_or(false) {
                m_neighbours(grid, on, i)
            } else {
                Vec::new()
            }
        };
        let degree = |i: usize| neighbours(i).len();
        let r = |i: usize| radius.get(i).copied().unwrap_or(0.0);
        // Node pixels: degree other than 2. Adjacent junction pixels form one node.
        let mut node_of = vec![usize::MAX; n];
        let mut nodes = Vec::new();
        for i in 0..n {
            if !on.get(i).copied().unwrap_or(false)
                || degree(i) == 2
                || node_of.get(i) != Some(&usize::MAX)
            {
                continue;
            }
            let id = nodes.len();
            let mut cluster = vec![i];
            if let Some(slot) = node_of.get_mut(i) {
                *slot = id;
            }
            let mut k = 0;
            while let Some(&p) = cluster.get(k) {
                k += 1;
                if degree(p) < 3 {
                    continue;
                }
                for &q in &neighbours(p) {
                    if degree(q) >= 3 && node_of.get(q) == Some(&usize::MAX) {
                        if let Some(slot) = node_of.get_mut(q) {
                            *slot = id;
                        }
                        cluster.push(q);
                    }
                }
            }
            let pixel = cluster
                .iter()
                .copied()
                .fold(i, |best, p| if r(p) > r(best) { p } else { best });
            nodes.push(Node { pixel, alive: true });
        }
        let mut visited = vec![false; n];
        let mut edges = Vec::new();
        let trace = |start_node: usize,
                     from: usize,
                     first: usize,
                     nodes: &mut Vec<Node>,
                     node_of: &mut Vec<usize>,
                     visited: &mut Vec<bool>|
         -> Option<Edge> {
            let start_pixel = nodes.get(start_node).map(|n| n.pixel)?;
            let mut path = cluster_link(grid, on, node_of, start_node, start_pixel, from);
            let (mut prev, mut cur) = (from, first);
            loop {
                let id = node_of.get(cur).copied().unwrap_or(usize::MAX);
                if id != usize::MAX {
                    let end_pixel = nodes.get(id).map_or(cur, |n| n.pixel);
                    path.extend(cluster_link(grid, on, node_of, id, cur, end_pixel));
                    return Some(Edge {
                        a: start_node,
                        b: id,
                        path,
                        alive: true,
                    });
                }
                if visited.get(cur).copied().unwrap_or(true) {
                    // A pure cycle traced from one of its own pixels: closes on the start.
                    return None;
                }
                if let Some(v) = visited.get_mut(cur) {
                    *v = true;
                }
                path.push(cur);
                let next = neighbours(cur).into_iter().find(|&q| q != prev);
                match next {
                    Some(q) => {
                        prev = cur;
                        cur = q;
                    }
                    None => return None,
                }
            }
        };
        // Paths from every node pixel.
        for p in 0..n {
            let id = node_of.get(p).copied().unwrap_or(usize::MAX);
            if id == usize::MAX {
                continue;
            }
            for &q in &neighbours(p) {
                let other = node_of.get(q).copied().unwrap_or(usize::MAX);
                if other == id {
                    continue;
                }
                if other != usize::MAX {
                    // Two node pixels side by side (an end point next to a junction).
                    if id < other {
                        let (a_pixel, b_pixel) = (
                            nodes.get(id).map_or(p, |n| n.pixel),
                            nodes.get(other).map_or(q, |n| n.pixel),
                        );
                        let mut path = cluster_link(grid, on, &node_of, id, a_pixel, p);
                        path.extend(cluster_link(grid, on, &node_of, other, q, b_pixel));
                        edges.push(Edge {
                            a: id,
                            b: other,
                            path,
                            alive: true,
                        });
                    }
                    continue;
                }
                if visited.get(q).copied().unwrap_or(true) {
                    continue;
                }
                if let Some(e) = trace(id, p, q, &mut nodes, &mut node_of, &mut visited) {
                    edges.push(e);
                }
            }
        }
        // Pure cycles: a node on one of their pixels, and a loop path around.
        for p in 0..n {
            if !on.get(p).copied().unwrap_or(false)
                || visited.get(p).copied().unwrap_or(true)
                || node_of.get(p) != Some(&usize::MAX)
            {
                continue;
            }
            let id = nodes.len();
            nodes.push(Node {
                pixel: p,
                alive: true,
            });
            if let Some(slot) = node_of.get_mut(p) {
                *slot = id;
            }
            if let Some(v) = visited.get_mut(p) {
                *v = true;
            }
            let first = neighbours(p).first().copied();
            if let Some(q) = first {
                if let Some(e) = trace(id, p, q, &mut nodes, &mut node_of, &mut visited) {
                    edges.push(e);
                }
            }
        }
        Self { nodes, edges }
    }

    fn add_node(&mut self, pixel: usize) -> usize {
        self.nodes.push(Node { pixel, alive: true });
        self.nodes.len() - 1
    }

    /// Merges the two edges of a degree-2 node into one.
    fn merge_through(&mut self, node: usize) {
        let ids: Vec<usize> = self
            .edges
            .iter()
            .enumerate()
            .filter(|(_, e)| e.alive && (e.a == node || e.b == node))
            .map(|(i, _)| i)
            .collect();
        let (Some(&i), Some(&j), None) = (ids.first(), ids.get(1), ids.get(2)) else {
            return;
        };
        let (Some(ei), Some(ej)) = (self.edges.get(i).cloned(), self.edges.get(j).cloned()) else {
            return;
        };
        if ei.a == ei.b || ej.a == ej.b {
            return;
        }
        // Orient ei to end at node and ej to start at it.
        let (start, mut path) = if ei.b == node {
            (ei.a, ei.path)
        } else {
            (ei.b, ei.path.into_iter().rev().collect())
        };
        let (end, tail): (usize, Vec<usize>) = if ej.a == node {
            (ej.b, ej.path)
        } else {
            (ej.a, ej.path.into_iter().rev().collect())
        };
        path.extend(tail.into_iter().skip(1));
        if let Some(e) = self.edges.get_mut(i) {
            *e = Edge {
                a: start,
                b: end,
                path,
                alive: true,
            };
        }
        if let Some(e) = self.edges.get_mut(j) {
            e.alive = false;
        }
        if let Some(n) = self.nodes.get_mut(node) {
            n.alive = false;
        }
    }
}

/// Moves nodes off pinhole pixels to the nearest opaque pixel and replaces the pinhole
/// pixels of every path by detours over opaque pixels (4-connected steps).
fn route_around_pinholes(g: &mut Graph, grid: &PixelGrid) {
    for n in &mut g.nodes {
        if !grid.is_opaque(n.pixel) {
            if let Some(p) = nearest_opaque(grid, n.pixel) {
                n.pixel = p;
            }
        }
    }
    let pixels: Vec<usize> = g.nodes.iter().map(|n| n.pixel).collect();
    for e in &mut g.edges {
        if e.path.iter().all(|&p| grid.is_opaque(p))
            && e.path.first() == pixels.get(e.a)
            && e.path.last() == pixels.get(e.b)
        {
            continue;
        }
        let (Some(&pa), Some(&pb)) = (pixels.get(e.a), pixels.get(e.b)) else {
            continue;
        };
        let mut kept: Vec<usize> = vec![pa];
        kept.extend(e.path.iter().copied().filter(|&p| grid.is_opaque(p)));
        kept.push(pb);
        kept.dedup();
        let mut path = Vec::with_capacity(kept.len());
        for w in kept.windows(2) {
            let [from, to] = [
                w.first().copied().unwrap_or(0),
                w.get(1).copied().unwrap_or(0),
            ];
            path.push(from);
            let (dx, dy) = (
                (from % grid.pw).abs_diff(to % grid.pw),
                (from / grid.pw).abs_diff(to / grid.pw),
            );
            if dx > 1 || dy > 1 {
                let detour = detour(grid, from, to);
                path.extend(detour.iter().skip(1).take(detour.len().saturating_sub(2)));
            }
        }
        path.push(pb);
        path.dedup();
        e.path = path;
    }
}

/// The opaque pixel nearest padded pixel `i`, within 4 px.
fn nearest_opaque(grid: &PixelGrid, i: usize) -> Option<usize> {
    let (x, y) = ((i % grid.pw) as i64, (i / grid.pw) as i64);
    let mut best: Option<(usize, i64)> = None;
    for dy in -4i64..=4 {
        for dx in -4i64..=4 {
            let (qx, qy) = (x + dx, y + dy);
            if qx < 0 || qy < 0 || qx >= grid.pw as i64 || qy >= grid.ph as i64 {
                continue;
            }
            let q = qy as usize * grid.pw + qx as usize;
            let d = dx * dx + dy * dy;
            if grid.is_opaque(q) && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((q, d));
            }
        }
    }
    best.map(|b| b.0)
}

/// A 4-connected path of opaque pixels from `from` to `to` (both included) within their
/// bounding box grown by 4 px, or just `[from, to]` when there is none.
fn detour(grid: &PixelGrid, from: usize, to: usize) -> Vec<usize> {
    let (fx, fy) = (from % grid.pw, from / grid.pw);
    let (tx, ty) = (to % grid.pw, to / grid.pw);
    let (x0, x1) = (
        fx.min(tx).saturating_sub(4),
        (fx.max(tx) + 4).min(grid.pw - 1),
    );
    let (y0, y1) = (
        fy.min(ty).saturating_sub(4),
        (fy.max(ty) + 4).min(grid.ph - 1),
    );
    let mut came_from: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
    came_from.insert(from, from);
    let mut queue = std::collections::VecDeque::from([from]);
    while let Some(p) = queue.pop_front() {
        if p == to {
            return path_back(&came_from, from, to);
        }
        let (px, py) = (p % grid.pw, p / grid.pw);
        let steps = [
            (px > x0).then(|| p - 1),
            (px < x1).then(|| p + 1),
            (py > y0).then(|| p - grid.pw),
            (py < y1).then(|| p + grid.pw),
        ];
        for q in steps.into_iter().flatten() {
            if grid.is_opaque(q) && !came_from.contains_key(&q) {
                came_from.insert(q, p);
                queue.push_back(q);
            }
        }
    }
    vec![from, to]
}

/// Length in pixels of a pixel path.
fn path_length(grid: &PixelGrid, path: &[usize]) -> f32 {
    path.windows(2)
        .map(|w| match w {
            [a, b] => grid.centre(*a).distance(grid.centre(*b)),
            _ => 0.0,
        })
        .sum()
}

/// One island's bone plan: the tree of pixel paths hanging from its root.
struct IslandPlan {
    /// Root pixel (padded index).
    root: usize,
    /// Chains, parents before children.
    chains: Vec<ChainPlan>,
}

/// One chain: a pixel path from its start (the root or a junction) to its end.
struct ChainPlan {
    /// Chain number within the island, from 1.
    number: usize,
    /// Where the chain hangs: `None` from the root, else (chain index, pixel index in
    /// that chain's path) of the junction.
    parent: Option<(usize, usize)>,
    /// Pixel path (padded indices), continued straight through junctions.
    path: Vec<usize>,
    /// Indices into `path` of the joints where it bends (both ends included).
    joints: Vec<usize>,
    /// Path length between consecutive bend joints, pixels.
    pieces: Vec<f32>,
    /// Whether the chain ends at a leaf (its last bone is extended to the outline).
    leaf: bool,
}

fn plan_island(
    grid: &PixelGrid,
    graph: &Graph,
    radius: &[f32],
    labels: &[u32],
    island: &IslandInfo,
    options: &SuggestOptions,
) -> IslandPlan {
    let r = |i: usize| radius.get(i).copied().unwrap_or(0.0);
    let in_island = |p: usize| labels.get(p) == Some(&island.label);
    // The island's subgraph, with local node ids.
    let mut g = Graph {
        nodes: graph.nodes.clone(),
        edges: graph
            .edges
            .iter()
            .filter(|e| e.path.first().is_some_and(|&p| in_island(p)))
            .cloned()
            .collect(),
    };
    for n in &mut g.nodes {
        n.alive = in_island(n.pixel);
    }
    cut_cycles(&mut g, radius);
    prune(&mut g, grid, radius, options);
    // The component with the most skeleton length.
    let components = components(&g);
    let best = components
        .iter()
        .max_by(|a, b| {
            let la: f32 =
                a.1.iter()
                    .filter_map(|&e| g.edges.get(e))
                    .map(|e| path_length(grid, &e.path))
                    .sum();
            let lb: f32 =
                b.1.iter()
                    .filter_map(|&e| g.edges.get(e))
                    .map(|e| path_length(grid, &e.path))
                    .sum();
            la.total_cmp(&lb)
        })
        .cloned();
    let fallback = || {
        // No skeleton left (a speck): the root at the island's thickest pixel.
        let root = (0..labels.len())
            .filter(|&p| in_island(p))
            .fold(None, |best: Option<usize>, p| match best {
                Some(b) if r(b) >= r(p) => Some(b),
                _ => Some(p),
            })
            .unwrap_or(0);
        IslandPlan {
            root,
            chains: Vec::new(),
        }
    };
    let Some((node_ids, edge_ids)) = best else {
        return fallback();
    };
    if edge_ids.is_empty() {
        return match node_ids.first().and_then(|&n| g.nodes.get(n)) {
            Some(n) => IslandPlan {
                root: n.pixel,
                chains: Vec::new(),
            },
            None => fallback(),
        };
    }
    // Root: the thickest central junction.
    let adjacency = alive_adjacency(&g);
    let junctions: Vec<usize> = node_ids
        .iter()
        .copied()
        .filter(|&n| degree_in(&g, &adjacency, n) >= 3)
        .collect();
    let root_node =
        if junctions.is_empty() {
            // One path: split it at its thickest part near the middle.
            let Some(edge) = edge_ids.first().and_then(|&e| g.edges.get(e)).cloned() else {
                return fallback();
            };
            let length = path_length(grid, &edge.path);
            let r_max = edge.path.iter().map(|&p| r(p)).fold(0.0f32, f32::max);
            if length < 2.0 * r_max {
                // A blob: the root alone, at its thickest pixel.
                let root = edge.path.iter().copied().fold(
                    edge.path.first().copied().unwrap_or(0),
                    |b, p| if r(p) > r(b) { p } else { b },
                );
                return IslandPlan {
                    root,
                    chains: Vec::new(),
                };
            }
            let mut along = 0.0f32;
            let mut best: Option<(usize, f32)> = None;
            for (k, w) in edge.path.iter().enumerate() {
                if k > 0 {
                    if let (Some(&a), Some(&b)) = (edge.path.get(k - 1), edge.path.get(k)) {
                        along += grid.centre(a).distance(grid.centre(b));
                    }
                }
                if r(*w) >= 0.7 * r_max {
                    let off = (along - length / 2.0).abs();
                    if best.is_none_or(|(_, o)| off < o) {
                        best = Some((k, off));
                    }
                }
            }
            let k = best.map_or(0, |b| b.0);
            split_edge(&mut g, edge_ids.first().copied().unwrap_or(0), k)
        } else {
            let r_max = junctions
                .iter()
                .filter_map(|&n| g.nodes.get(n))
                .map(|n| r(n.pixel))
                .fold(0.0f32, f32::max);
            let mut best: Option<(usize, f32)> = None;
            let lengths = edge_lengths(&g, grid);
            for &n in &junctions {
                let Some(node) = g.nodes.get(n) else { continue };
                if r(node.pixel) < 0.7 * r_max {
                    continue;
                }
                let far = eccentricity(&g, &lengths, &adjacency, n);
                if best.is_none_or(|(_, f)| far < f) {
                    best = Some((n, far));
                }
            }
            best.map_or(0, |b| b.0)
        };
    let root = g.nodes.get(root_node).map_or(0, |n| n.pixel);
    let mut chains = walk_chains(&g, grid, radius, root_node);
    for chain in &mut chains {
        chain.joints = bend_joints(grid, radius, &chain.path, options.bend_angle_deg);
        chain.pieces = chain
            .joints
            .windows(2)
            .map(|w| match w {
                [a, b] => path_length(grid, chain.path.get(*a..=*b).unwrap_or_default()),
                _ => 0.0,
            })
            .collect();
    }
    IslandPlan { root, chains }
}

/// Splits edge `e` at path index `k` with a new node there; returns that node (or an end
/// node when `k` is at an end).
fn split_edge(g: &mut Graph, e: usize, k: usize) -> usize {
    let Some(edge) = g.edges.get(e).cloned() else {
        return 0;
    };
    if k == 0 {
        return edge.a;
    }
    if k + 1 >= edge.path.len() {
        return edge.b;
    }
    let pixel = edge.path.get(k).copied().unwrap_or(0);
    let node = g.add_node(pixel);
    let first: Vec<usize> = edge.path.get(..=k).unwrap_or_default().to_vec();
    let second: Vec<usize> = edge.path.get(k..).unwrap_or_default().to_vec();
    if let Some(slot) = g.edges.get_mut(e) {
        *slot = Edge {
            a: edge.a,
            b: node,
            path: first,
            alive: true,
        };
    }
    g.edges.push(Edge {
        a: node,
        b: edge.b,
        path: second,
        alive: true,
    });
    node
}

/// Cuts every cycle at its thinnest pixel: a maximum spanning forest over the edges'
/// thinnest radius keeps the thick paths; each other edge is split in two dangling halves.
fn cut_cycles(g: &mut Graph, radius: &[f32]) {
    let r = |i: usize| radius.get(i).copied().unwrap_or(0.0);
    let thinnest = |e: &Edge| -> (usize, f32) {
        let inner = e
            .path
            .get(1..e.path.len().saturating_sub(1))
            .unwrap_or_default();
        inner
            .iter()
            .enumerate()
            .fold((0, f32::INFINITY), |(bk, br), (k, &p)| {
                if r(p) < br {
                    (k + 1, r(p))
                } else {
                    (bk, br)
                }
            })
    };
    let mut order: Vec<(usize, f32)> = g
        .edges
        .iter()
        .enumerate()
        .filter(|(_, e)| e.alive)
        .map(|(i, e)| (i, thinnest(e).1))
        .collect();
    crate::sort::sort_by_u32_key(&mut order, |e| !crate::sort::f32_key(e.1));
    let mut parent: Vec<usize> = (0..g.nodes.len()).collect();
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
    let mut cut = Vec::new();
    for (i, _) in order {
        let Some(e) = g.edges.get(i) else { continue };
        let (ra, rb) = (find(&mut parent, e.a), find(&mut parent, e.b));
        if ra == rb {
            cut.push(i);
        } else if let Some(slot) = parent.get_mut(ra) {
            *slot = rb;
        }
    }
    for i in cut {
        let Some(e) = g.edges.get(i).cloned() else {
            continue;
        };
        let (k, _) = thinnest(&e);
        if let Some(slot) = g.edges.get_mut(i) {
            slot.alive = false;
        }
        if k == 0 {
            continue; // no pixel between the two nodes: dropping the edge breaks the cycle
        }
        let first: Vec<usize> = e.path.get(..k).unwrap_or_default().to_vec();
        let second: Vec<usize> = e
            .path
            .get(k + 1..)
            .unwrap_or_default()
            .iter()
            .rev()
            .copied()
            .collect();
        for (from, half) in [(e.a, first), (e.b, second)] {
            if half.len() < 2 {
                continue;
            }
            let Some(&end) = half.last() else { continue };
            let leaf = g.add_node(end);
            g.edges.push(Edge {
                a: from,
                b: leaf,
                path: half,
                alive: true,
            });
        }
    }
}

/// Drops spurs, shortest first (see the module docs), merging junctions left with two paths.
fn prune(g: &mut Graph, grid: &PixelGrid, radius: &[f32], options: &SuggestOptions) {
    let r = |i: usize| radius.get(i).copied().unwrap_or(0.0);
    // Degrees kept up to date as spurs go (a merge leaves its end nodes' degrees as they were).
    let mut degrees = vec![0usize; g.nodes.len()];
    for e in g.edges.iter().filter(|e| e.alive) {
        for n in [e.a, e.b] {
            if let Some(d) = degrees.get_mut(n) {
                *d += 1;
            }
        }
    }
    loop {
        let deg = |n: usize| degrees.get(n).copied().unwrap_or(0);
        let mut best: Option<(usize, f32)> = None;
        for (i, e) in g.edges.iter().enumerate() {
            if !e.alive || e.a == e.b {
                continue;
            }
            let (junction, tip) = if deg(e.a) == 1 && deg(e.b) >= 3 {
                (e.b, e.a)
            } else if deg(e.b) == 1 && deg(e.a) >= 3 {
                (e.a, e.b)
            } else {
                continue;
            };
            let (Some(j), Some(t)) = (g.nodes.get(junction), g.nodes.get(tip)) else {
                continue;
            };
            let length = path_length(grid, &e.path);
            let reach = length + r(t.pixel) - r(j.pixel);
            let spur =
                length < options.min_branch_length || reach < options.spur_factor * r(j.pixel);
            if spur && best.is_none_or(|(_, l)| length < l) {
                best = Some((i, length));
            }
        }
        let Some((i, _)) = best else { break };
        let Some(e) = g.edges.get(i).cloned() else {
            break;
        };
        if let Some(slot) = g.edges.get_mut(i) {
            slot.alive = false;
        }
        let (junction, tip) = if deg(e.a) == 1 {
            (e.b, e.a)
        } else {
            (e.a, e.b)
        };
        if let Some(n) = g.nodes.get_mut(tip) {
            n.alive = false;
        }
        if let Some(d) = degrees.get_mut(tip) {
            *d = 0;
        }
        if let Some(d) = degrees.get_mut(junction) {
            *d = d.saturating_sub(1);
            if *d == 2 {
                g.merge_through(junction);
            }
        }
    }
}

/// Connected components of the alive graph: (node ids, edge ids).
fn components(g: &Graph) -> Vec<(Vec<usize>, Vec<usize>)> {
    let adjacency = alive_adjacency(g);
    let mut seen = vec![false; g.nodes.len()];
    let mut out = Vec::new();
    for start in 0..g.nodes.len() {
        let alive = g.nodes.get(start).is_some_and(|n| n.alive);
        if !alive || seen.get(start).copied().unwrap_or(true) {
            continue;
        }
        let mut nodes = vec![start];
        if let Some(s) = seen.get_mut(start) {
            *s = true;
        }
        let mut edges = Vec::new();
        let mut k = 0;
        while let Some(&n) = nodes.get(k) {
            k += 1;
            // The node's alive edges in edge order, as a scan of every edge met them (a scan
            // per node was quadratic in the nodes: seconds for a comb-like sprite).
            for (i, e) in edges_at(g, &adjacency, n) {
                if e.a == n {
                    edges.push(i);
                }
                for other in [e.a, e.b] {
                    if !seen.get(other).copied().unwrap_or(true) {
                        if let Some(s) = seen.get_mut(other) {
                            *s = true;
                        }
                        nodes.push(other);
                    }
                }
            }
        }
        crate::sort::sort_usize(&mut edges);
        edges.dedup();
        out.push((nodes, edges));
    }
    out
}

/// The alive edges at each node, in edge order (a loop once).
fn alive_adjacency(g: &Graph) -> Vec<Vec<usize>> {
    let mut adjacency = vec![Vec::new(); g.nodes.len()];
    for (i, e) in g.edges.iter().enumerate().filter(|(_, e)| e.alive) {
        if let Some(list) = adjacency.get_mut(e.a) {
            list.push(i);
        }
        if e.b != e.a {
            if let Some(list) = adjacency.get_mut(e.b) {
                list.push(i);
            }
        }
    }
    adjacency
}

/// Each edge's path length, by edge index.
fn edge_lengths(g: &Graph, grid: &PixelGrid) -> Vec<f32> {
    g.edges.iter().map(|e| path_length(grid, &e.path)).collect()
}

/// A node's degree from `adjacency` ([`alive_adjacency`]): a loop counts twice, as a scan of
/// every edge would count it, without that scan.
fn degree_in(g: &Graph, adjacency: &[Vec<usize>], node: usize) -> usize {
    edges_at(g, adjacency, node)
        .map(|(_, e)| 1 + usize::from(e.a == e.b))
        .sum()
}

/// The alive edges at `node` with their indices, in edge order (`adjacency` from
/// [`alive_adjacency`]).
fn edges_at<'g>(
    g: &'g Graph,
    adjacency: &'g [Vec<usize>],
    node: usize,
) -> impl Iterator<Item = (usize, &'g Edge)> + 'g {
    adjacency
        .get(node)
        .map(Vec::as_slice)
        .unwrap_or_default()
        .iter()
        .filter_map(|&i| g.edges.get(i).map(|e| (i, e)))
}

/// Largest path length from `start` to any node of its tree (`lengths` from
/// [`edge_lengths`]).
fn eccentricity(g: &Graph, lengths: &[f32], adjacency: &[Vec<usize>], start: usize) -> f32 {
    let mut dist = vec![f32::INFINITY; g.nodes.len()];
    if let Some(d) = dist.get_mut(start) {
        *d = 0.0;
    }
    let mut stack = vec![start];
    let mut far = 0.0f32;
    while let Some(n) = stack.pop() {
        let dn = dist.get(n).copied().unwrap_or(0.0);
        far = far.max(dn);
        // The node's alive edges in edge order, as a scan of every edge met them.
        for (i, e) in edges_at(g, adjacency, n) {
            let other = if e.a == n { e.b } else { e.a };
            if dist.get(other).is_some_and(|d| d.is_finite()) {
                continue;
            }
            if let Some(d) = dist.get_mut(other) {
                *d = dn + lengths.get(i).copied().unwrap_or(0.0);
            }
            stack.push(other);
        }
    }
    far
}

/// The path of edge `e` oriented to start at node `from`.
fn oriented(e: &Edge, from: usize) -> Vec<usize> {
    if e.a == from {
        e.path.clone()
    } else {
        e.path.iter().rev().copied().collect()
    }
}

/// Direction of a path at its start (`at_end` false) or end, over about `reach` pixels.
fn path_direction(grid: &PixelGrid, path: &[usize], at_end: bool, reach: f32) -> Vec2 {
    let n = path.len();
    if n < 2 {
        return Vec2::ZERO;
    }
    let (anchor, far) = if at_end {
        let a = path.get(n - 1).copied().unwrap_or(0);
        let mut k = n - 1;
        while k > 0
            && grid
                .centre(path.get(k).copied().unwrap_or(0))
                .distance(grid.centre(a))
                < reach
        {
            k -= 1;
        }
        (path.get(k).copied().unwrap_or(0), a)
    } else {
        let a = path.first().copied().unwrap_or(0);
        let mut k = 0;
        while k + 1 < n
            && grid
                .centre(path.get(k).copied().unwrap_or(0))
                .distance(grid.centre(a))
                < reach
        {
            k += 1;
        }
        (a, path.get(k).copied().unwrap_or(0))
    };
    (grid.centre(far) - grid.centre(anchor)).normalize_or_zero()
}

/// Depth-first walk from the root: chains in walk order, biggest subtrees first.
fn walk_chains(g: &Graph, grid: &PixelGrid, radius: &[f32], root: usize) -> Vec<ChainPlan> {
    let r = |i: usize| radius.get(i).copied().unwrap_or(0.0);
    let adjacency = alive_adjacency(g);
    let lengths = edge_lengths(g, grid);
    // The edges at `node` other than `via` and loops, in edge order.
    let others = |node: usize, via: Option<usize>| {
        adjacency
            .get(node)
            .map(Vec::as_slice)
            .unwrap_or_default()
            .iter()
            .copied()
            .filter(move |&i| Some(i) != via && g.edges.get(i).is_some_and(|e| e.a != e.b))
    };
    // Subtree length of each edge seen from a node, each worked out once (walking the whole
    // edge list at every node of every subtree was cubic in the junctions: minutes for a
    // net-like sprite), summed in edge order as before.
    let mut memo: std::collections::HashMap<(usize, usize), f32> = std::collections::HashMap::new();
    // Post-order with a work list, not recursion: the depth is the number of junctions from
    // the root to the far end, thousands for a comb-like sprite, which overflowed the stack.
    // Children are summed in edge order, as the recursion did. The graph is a forest
    // (`cut_cycles`), so every edge is finished once from each side.
    fn subtree(
        g: &Graph,
        lengths: &[f32],
        others: &dyn Fn(usize, Option<usize>) -> Vec<usize>,
        memo: &mut std::collections::HashMap<(usize, usize), f32>,
        edge: usize,
        from: usize,
    ) -> f32 {
        let far_end = |edge: usize, from: usize| {
            g.edges
                .get(edge)
                .map(|e| if e.a == from { e.b } else { e.a })
        };
        let mut work = vec![(edge, from, false)];
        while let Some((edge, from, children_done)) = work.pop() {
            if memo.contains_key(&(edge, from)) {
                continue;
            }
            let Some(to) = far_end(edge, from) else {
                memo.insert((edge, from), 0.0);
                continue;
            };
            let children = others(to, Some(edge));
            if children_done {
                let own = lengths.get(edge).copied().unwrap_or(0.0);
                let mut below = 0.0f32;
                for i in children {
                    below += memo.get(&(i, to)).copied().unwrap_or(0.0);
                }
                memo.insert((edge, from), own + below);
            } else {
                work.push((edge, from, true));
                for i in children.into_iter().rev() {
                    if !memo.contains_key(&(i, to)) {
                        work.push((i, to, false));
                    }
                }
            }
        }
        memo.get(&(edge, from)).copied().unwrap_or(0.0)
    }
    let others_list = |node: usize, via: Option<usize>| others(node, via).collect::<Vec<_>>();
    let mut children_of = |node: usize, via: Option<usize>| -> Vec<usize> {
        let mut c: Vec<(usize, f32)> = others_list(node, via)
            .into_iter()
            .map(|i| (i, subtree(g, &lengths, &others_list, &mut memo, i, node)))
            .collect();
        crate::sort::sort_by_u32_key(&mut c, |e| !crate::sort::f32_key(e.1));
        c.into_iter().map(|(i, _)| i).collect()
    };
    let mut chains: Vec<ChainPlan> = Vec::new();
    // Work stack: (edge, from node, parent (chain, pixel index), chain to continue).
    type Work = (usize, usize, Option<(usize, usize)>, Option<usize>);
    let mut stack: Vec<Work> = children_of(root, None)
        .into_iter()
        .rev()
        .map(|e| (e, root, None, None))
        .collect();
    while let Some((edge, from, parent, cont)) = stack.pop() {
        let Some(e) = g.edges.get(edge) else { continue };
        let path = oriented(e, from);
        let to = if e.a == from { e.b } else { e.a };
        let chain = match cont.filter(|&c| c < chains.len()) {
            Some(c) => {
                if let Some(ch) = chains.get_mut(c) {
                    ch.path.extend(path.iter().skip(1).copied());
                }
                c
            }
            None => {
                chains.push(ChainPlan {
                    number: chains.len() + 1,
                    parent,
                    path: path.clone(),
                    joints: Vec::new(),
                    pieces: Vec::new(),
                    leaf: false,
                });
                chains.len() - 1
            }
        };
        let kids = children_of(to, Some(edge));
        if kids.is_empty() {
            if let Some(ch) = chains.get_mut(chain) {
                ch.leaf = true;
            }
            continue;
        }
        // The straightest continuation keeps the chain going (within 45 degrees).
        let end_pixel = path.last().copied().unwrap_or(0);
        let reach = (2.0 * r(end_pixel)).max(4.0);
        let incoming = path_direction(grid, &path, true, reach);
        let mut best: Option<(usize, f32)> = None;
        for &k in &kids {
            let Some(ke) = g.edges.get(k) else { continue };
            let out = path_direction(grid, &oriented(ke, to), false, reach);
            let cos = incoming.dot(out);
            if cos > std::f32::consts::FRAC_1_SQRT_2 && best.is_none_or(|(_, c)| cos > c) {
                best = Some((k, cos));
            }
        }
        let at = chains
            .get(chain)
            .map_or(0, |c| c.path.len().saturating_sub(1));
        // Continuation first (popped last would renumber it); then the others, biggest
        // subtree walked first.
        for &k in kids.iter().rev() {
            if Some(k) == best.map(|b| b.0) {
                continue;
            }
            stack.push((k, to, Some((chain, at)), None));
        }
        if let Some((k, _)) = best {
            stack.push((k, to, None, Some(chain)));
        }
    }
    chains
}

/// Joint indices (into `path`) for a chain's path: bends, then inside-the-mask splits.
fn bend_joints(grid: &PixelGrid, radius: &[f32], path: &[usize], bend_deg: f32) -> Vec<usize> {
    let pts: Vec<Vec2> = path.iter().map(|&p| grid.centre(p)).collect();
    let n = pts.len();
    if n < 2 {
        return Vec::new();
    }
    // Douglas–Peucker at 1.5 px.
    let mut keep = vec![false; n];
    if let Some(k) = keep.first_mut() {
        *k = true;
    }
    if let Some(k) = keep.last_mut() {
        *k = true;
    }
    let mut stack = vec![(0usize, n - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (pa, pb) = (
            pts.get(a).copied().unwrap_or_default(),
            pts.get(b).copied().unwrap_or_default(),
        );
        let (mut far, mut far_d) = (a, 0.0f32);
        for k in a + 1..b {
            let d =
                crate::skeleton::segment_distance(pa, pb, pts.get(k).copied().unwrap_or_default());
            if d > far_d {
                far = k;
                far_d = d;
            }
        }
        if far_d > 1.5 {
            if let Some(slot) = keep.get_mut(far) {
                *slot = true;
            }
            stack.push((a, far));
            stack.push((far, b));
        }
    }
    let mut joints: Vec<usize> = (0..n)
        .filter(|&k| keep.get(k).copied().unwrap_or(false))
        .collect();
    // Merge the joints that turn least, while they turn less than the bend angle.
    let cos_bend = bend_deg.to_radians().cos();
    let mut fixed = vec![false; n];
    loop {
        let mut best: Option<(usize, f32)> = None;
        for w in 1..joints.len().saturating_sub(1) {
            let (Some(&a), Some(&j), Some(&b)) =
                (joints.get(w - 1), joints.get(w), joints.get(w + 1))
            else {
                continue;
            };
            if fixed.get(j).copied().unwrap_or(true) {
                continue;
            }
            let (pa, pj, pb) = (
                pts.get(a).copied().unwrap_or_default(),
                pts.get(j).copied().unwrap_or_default(),
                pts.get(b).copied().unwrap_or_default(),
            );
            let cos = (pj - pa)
                .normalize_or_zero()
                .dot((pb - pj).normalize_or_zero());
            if cos >= cos_bend && best.is_none_or(|(_, c)| cos > c) {
                best = Some((w, cos));
            }
        }
        let Some((w, _)) = best else { break };
        let (Some(&a), Some(&j), Some(&b)) = (joints.get(w - 1), joints.get(w), joints.get(w + 1))
        else {
            break;
        };
        let (pa, pb) = (
            pts.get(a).copied().unwrap_or_default(),
            pts.get(b).copied().unwrap_or_default(),
        );
        if grid.segment_inside(pa, pb) {
            joints.remove(w);
        } else if let Some(f) = fixed.get_mut(j) {
            *f = true;
        }
    }
    merge_short(grid, radius, path, &pts, &mut joints);
    joints
}

/// Merges bones shorter than the local radius (at least 3 px) into a neighbour, shortest
/// first, where the merged bone stays inside the opaque area: a joint closer than the
/// shape is thick does not bend it usefully.
fn merge_short(
    grid: &PixelGrid,
    radius: &[f32],
    path: &[usize],
    pts: &[Vec2],
    joints: &mut Vec<usize>,
) {
    let r = |k: usize| {
        path.get(k)
            .and_then(|&p| radius.get(p))
            .copied()
            .unwrap_or(0.0)
    };
    let pt = |k: usize| pts.get(k).copied().unwrap_or_default();
    loop {
        let mut best: Option<(usize, f32)> = None;
        for w in 0..joints.len().saturating_sub(1) {
            let (Some(&a), Some(&b)) = (joints.get(w), joints.get(w + 1)) else {
                continue;
            };
            let length = pt(a).distance(pt(b));
            if length >= r(a).max(r(b)).max(3.0) || best.is_some_and(|(_, l)| l <= length) {
                continue;
            }
            // Drop an interior end of the short bone, the one whose merged bone stays inside.
            for cand in [w + 1, w] {
                if cand == 0 || cand + 1 >= joints.len() {
                    continue;
                }
                let (Some(&before), Some(&after)) = (joints.get(cand - 1), joints.get(cand + 1))
                else {
                    continue;
                };
                if grid.segment_inside(pt(before), pt(after)) {
                    best = Some((cand, length));
                    break;
                }
            }
        }
        let Some((cand, _)) = best else { break };
        joints.remove(cand);
    }
}

/// Splits joints so no piece is longer (along the path) than `max_length`, and no straight
/// bone leaves the opaque area.
fn split_joints(grid: &PixelGrid, path: &[usize], joints: &[usize], max_length: f32) -> Vec<usize> {
    let pts: Vec<Vec2> = path.iter().map(|&p| grid.centre(p)).collect();
    let mut along = Vec::with_capacity(pts.len());
    let mut acc = 0.0f32;
    for (k, p) in pts.iter().enumerate() {
        if k > 0 {
            acc += pts.get(k - 1).map_or(0.0, |q| q.distance(*p));
        }
        along.push(acc);
    }
    let at = |k: usize| along.get(k).copied().unwrap_or(0.0);
    let mut out = Vec::new();
    for w in joints.windows(2) {
        let [a, b] = [
            w.first().copied().unwrap_or(0),
            w.get(1).copied().unwrap_or(0),
        ];
        out.push(a);
        let pieces = ((at(b) - at(a)) / max_length).ceil().max(1.0) as usize;
        let mut k = a;
        for piece in 1..pieces {
            let target = at(a) + (at(b) - at(a)) * piece as f32 / pieces as f32;
            while k < b && at(k) < target {
                k += 1;
            }
            if k > a && k < b && out.last() != Some(&k) {
                out.push(k);
            }
        }
    }
    if let Some(&last) = joints.last() {
        out.push(last);
    }
    out.dedup();
    // Inside the mask: split at the middle until every chord stays on opaque pixels.
    let mut i = 0;
    while i + 1 < out.len() {
        let (Some(&a), Some(&b)) = (out.get(i), out.get(i + 1)) else {
            break;
        };
        let inside = grid.segment_inside(
            pts.get(a).copied().unwrap_or_default(),
            pts.get(b).copied().unwrap_or_default(),
        );
        if inside || b <= a + 1 {
            i += 1;
        } else {
            out.insert(i + 1, (a + b) / 2);
        }
    }
    out
}

/// Scale of the default maximum bone lengths that brings the bone count nearest `target`.
fn fit_scale(plans: &[IslandPlan], max_lengths: &[f32], target: usize, cap: Option<f32>) -> f32 {
    let count = |scale: f32| -> usize {
        count_bones(plans, max_lengths, scale, cap, |c, m| {
            c.pieces
                .iter()
                .map(|&l| ((l / m).ceil() as usize).max(1))
                .sum::<usize>()
        })
    };
    // Count falls as the scale grows; find the scale whose count is nearest the target.
    let (lo, hi) = bisect_scale(1e-3, 1e3, 40, |s| count(s) > target);
    let (cl, ch) = (count(lo), count(hi));
    if cl.abs_diff(target) < ch.abs_diff(target) {
        lo
    } else {
        hi
    }
}

/// The bones [`emit_island`] makes for every island at `scale` times the default maximum
/// lengths: the pieces [`split_joints`] cuts, also where a straight bone would leave the
/// opaque area, which [`fit_scale`]'s estimate leaves out. Not inlined: the bone-count
/// search calls it from four places, and inlined it was 7 KB of the wasm.
#[inline(never)]
fn emitted_count(
    grid: &PixelGrid,
    plans: &[IslandPlan],
    max_lengths: &[f32],
    scale: f32,
    cap: Option<f32>,
) -> usize {
    count_bones(plans, max_lengths, scale, cap, |c, m| {
        split_joints(grid, &c.path, &c.joints, m)
            .len()
            .saturating_sub(1)
    })
}

/// Bones at `scale`: a root per island plus `per_chain(chain, its island's scaled length)`
/// for each chain.
fn count_bones(
    plans: &[IslandPlan],
    max_lengths: &[f32],
    scale: f32,
    cap: Option<f32>,
    per_chain: impl Fn(&ChainPlan, f32) -> usize,
) -> usize {
    plans
        .iter()
        .zip(max_lengths)
        .map(|(plan, &m)| {
            let m = scaled_length(m, scale, cap);
            1 + plan.chains.iter().map(|c| per_chain(c, m)).sum::<usize>()
        })
        .sum()
}

/// `scale` ([`fit_scale`]'s estimate) if the bones really made there are at most `target`,
/// else the smallest scale found (by bisection on the real count) that makes at most
/// `target`. If none does (a shape whose bones must bend more often to stay inside than
/// `target` allows), as for the fewest bones found at scales √2 apart from `scale` to the largest
/// (the count is not monotone in the scale there: 650 bones at the largest, 648 below it).
fn refit_scale(scale: f32, target: usize, emitted: &dyn Fn(f32) -> usize) -> f32 {
    if emitted(scale) <= target {
        return scale;
    }
    let (lo, hi) = (scale, 1e3f32.max(scale));
    if emitted(hi) > target {
        let mut best = (emitted(hi), hi);
        // Scales √2 apart (no `powf`: it would link libm's for this alone).
        let mut s = lo;
        while s < hi {
            let n = emitted(s);
            if n < best.0 {
                best = (n, s);
            }
            s *= std::f32::consts::SQRT_2;
        }
        // Then the smallest scale below it that makes no more than that (it may make fewer).
        return bisect_scale(scale, best.1, 24, |s| emitted(s) > best.0).1;
    }
    bisect_scale(lo, hi, 24, |s| emitted(s) > target).1
}

/// A default maximum bone length scaled by `scale`, capped by `cap`, at least 1 px: the
/// length [`emit_island`] cuts at, and the one the counts assume.
fn scaled_length(default: f32, scale: f32, cap: Option<f32>) -> f32 {
    let m = default * scale;
    cap.map_or(m, |c| m.min(c)).max(1.0)
}

/// Geometric bisection of `lo..hi` in `steps` halvings, where `too_many(scale)` holds
/// below some scale and not above it: the last `(lo, hi)`, `too_many(lo)` and not
/// `too_many(hi)` as far as the steps went.
fn bisect_scale(
    mut lo: f32,
    mut hi: f32,
    steps: usize,
    too_many: impl Fn(f32) -> bool,
) -> (f32, f32) {
    for _ in 0..steps {
        let mid = (lo * hi).sqrt();
        if too_many(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, hi)
}

fn emit_island(
    grid: &PixelGrid,
    radius: &[f32],
    plan: &IslandPlan,
    max_length: f32,
    prefix: &str,
    bones: &mut Vec<Bone>,
) {
    let root_name = format!("{prefix}root");
    let root_at = grid.centre(plan.root);
    bones.push(Bone::new(root_name.clone(), root_at, root_at));
    // Per chain: the bone names ending at each pixel index of its path.
    let mut ends: Vec<Vec<(usize, String)>> = Vec::with_capacity(plan.chains.len());
    for chain in &plan.chains {
        let path = &chain.path;
        let joints = split_joints(grid, path, &chain.joints, max_length);
        let parent_name = match chain.parent {
            None => root_name.clone(),
            Some((c, k)) => ends
                .get(c)
                .and_then(|list| list.iter().find(|(end, _)| *end >= k).or(list.last()))
                .map_or_else(|| root_name.clone(), |(_, n)| n.clone()),
        };
        let mut parent = parent_name;
        let mut chain_ends = Vec::new();
        let count = joints.len().saturating_sub(1);
        for (j, w) in joints.windows(2).enumerate() {
            let (Some(&a), Some(&b)) = (w.first(), w.get(1)) else {
                continue;
            };
            let head = path.get(a).map_or(root_at, |&p| grid.centre(p));
            let mut tail = path.get(b).map_or(root_at, |&p| grid.centre(p));
            if chain.leaf && j + 1 == count {
                tail = extend_tip(grid, radius, head, tail, path.get(b).copied().unwrap_or(0));
            }
            let name = format!("{prefix}branch{}.{}", chain.number, j + 1);
            bones.push(Bone::new(name.clone(), head, tail).with_parent(parent.clone()));
            chain_ends.push((b, name.clone()));
            parent = name;
        }
        ends.push(chain_ends);
    }
}

/// Moves a leaf bone's tail along its direction to about a pixel from the outline.
fn extend_tip(grid: &PixelGrid, radius: &[f32], head: Vec2, tail: Vec2, tail_pixel: usize) -> Vec2 {
    let dir = (tail - head).normalize_or_zero();
    if dir == Vec2::ZERO {
        return tail;
    }
    let limit = 2.0 * radius.get(tail_pixel).copied().unwrap_or(0.0) + 2.0;
    let mut reach = 0.0f32;
    while reach + 0.5 <= limit && grid.opaque_at(tail + dir * (reach + 1.5)) {
        reach += 0.5;
    }
    let extended = tail + dir * reach;
    if grid.segment_inside(head, extended) {
        extended
    } else {
        tail
    }
}
