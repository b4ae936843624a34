//! Stage 2a: the outline of a mask — islands, holes, sub-pixel tracing and simplification.
//!
//! Everything here is hand-written (no contour or polygon crate): [`trace`] finds the
//! mask's connected regions and traces each boundary with marching squares, and
//! [`simplify`] reduces the traced rings to few vertices without giving up what the
//! mesh stage guarantees.
//!
//! ## Coordinates
//!
//! Image pixels: x to the right, y down, origin at the top-left corner of the image. Pixel
//! `(x, y)` covers `[x, x+1) x [y, y+1)` and its centre is `(x + 0.5, y + 0.5)`. Every
//! outline point lies inside the closed image rectangle `[0, width] x [0, height]`.
//!
//! ## Regions and the corner rule
//!
//! An *island* is a connected set of opaque pixels, a *hole* a connected set of
//! transparent pixels that does not reach the image border (the area outside the image
//! counts as transparent). Pixels sharing an edge are connected. Where only two diagonal
//! pixels at a corner are opaque, [`crate::mask`]'s corner rule decides: the two opaque
//! pixels are connected (a one-pixel diagonal stroke, such as an anti-aliased sword, stays
//! one piece) unless both are corners of solid areas (two legs meeting at a point are two
//! islands), and where they are not, the two transparent pixels are. A transparent gap
//! that is 4-connected (one pixel wide, in any straight or stair-step direction) always
//! stays open. Resolving each such corner one way for both kinds is what makes every
//! island have exactly one outer boundary and every hole exactly one boundary, so the
//! number of boundary loops of a mask is `islands + holes`; the distance fields
//! ([`crate::distance`]) and auto-bones follow the same rule.
//!
//! ## Tracing
//!
//! Marching squares runs on the grid of pixel centres. On a grid edge between an opaque
//! centre (alpha `a`) and a transparent one (alpha `b`) the contour crosses at the
//! linear interpolation of the alpha values at level `threshold - 0.5`, clamped to
//! between 0.2 and 0.8 of the way, so the traced contour passes strictly between every
//! opaque and every transparent pixel centre (at least 0.14 px from each). Where an
//! opaque pixel meets the image border the crossing is on the border itself. Saddle cells
//! follow the corner rule: the contour cuts around the two corners that are not
//! connected, and its two pieces there stay at least 0.28 px apart. Rings are oriented with the opaque side on the left *as seen
//! on screen* (y down): outer rings run counter-clockwise on screen, hole rings
//! clockwise.
//!
//! ## Simplification and its guarantees
//!
//! [`simplify`] is a Douglas–Peucker variant on each closed ring. A shortcut (chord)
//! that replaces a run of traced points is accepted only if all of these hold, and is
//! otherwise split at its farthest point:
//!
//! 1. **tolerance**: every traced point of the run is within `tolerance` of the chord
//!    (this bounds the distance both ways between simplified and traced outline);
//! 2. **no pixel centre changes side**: no pixel centre lies in the region swept between
//!    the chord and the run (odd crossing parity of the closed curve run + chord,
//!    counted row by row), and none lies within 0.01 px of the chord. Because the traced
//!    contour separates opaque and transparent centres, the simplified one still does:
//!    every opaque centre stays inside, every transparent centre outside;
//! 3. **no crossings**: the chord does not touch any current segment of any ring (its
//!    own ring included) and keeps 0.2 px clearance from those not sharing its endpoints.
//!
//! Splitting always ends at single traced segments, which are valid by construction, so
//! simplification never fails. Conditions 2 and 3 together keep every ring simple, keep
//! rings disjoint and keep their nesting: a ring swept over by a chord would carry a pixel
//! centre with it, which condition 2 forbids. Hence the simplified outline has exactly the
//! traced loops, a one-pixel gap between two parts stays open, and nothing is welded.
//! A pass then removes vertices closer than `min_vertex_spacing` to a neighbour where the
//! same three conditions allow it. A last *corner pass* replaces two neighbouring
//! vertices `v1 v2` (between `u` and `w`) by the point where the lines `u v1` and
//! `w v2` meet, beyond both, when the same conditions hold for the new edges (condition 1
//! then measured both ways, the edges sampled every 0.2 px with the sampling error
//! added): this puts a vertex on a corner that marching squares cut, and lets a convex
//! arc be circumscribed instead of inscribed. On the fixture sprites it removes 10–16 %
//! of the outline vertices and 13–26 % of the mesh's triangles.
//!
//! Condition 2 is stricter than the coverage guarantee needs (transparent centres stay
//! outside too), which is what makes the topology argument this simple. Its price: the
//! outline stays in the corridor, about a pixel wide, between opaque and transparent
//! centres, so a tolerance above about one pixel rarely removes more vertices; a smaller
//! one does add vertices. Vertices are traced points, except those of the corner pass.
//!
//! Cost: tracing is linear in the pixels (component labels work on runs of equal pixels),
//! and keeps every ring's points before any is dropped (a 1 px checkerboard of 4096² took
//! 2.8 GB); simplification is Douglas–Peucker's, plus, per tried chord, work proportional
//! to its length (crossings row by row, a uniform grid of segments for condition 3). On a
//! ring whose splits are very unbalanced that is near quadratic: a square spiral with 1 px
//! walls took 4.2 s at 1024², 56 s at 2048² and 577 s at 4096² (measured in review; known,
//! not yet bounded).
//!
//! ```
//! use sprite_rig::outline::{simplify, trace, RingKind, SimplifyOptions};
//! use sprite_rig::Mask;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A 12x12 opaque square with a 4x4 hole, on an 16x16 transparent image.
//! let mut alpha = vec![0u8; 16 * 16];
//! for y in 2..14 {
//!     for x in 2..14 {
//!         if !(6..10).contains(&x) || !(6..10).contains(&y) {
//!             alpha[y * 16 + x] = 255;
//!         }
//!     }
//! }
//! let mask = Mask::from_alpha(16, 16, alpha, 128)?;
//! let outline = trace(&mask, mask.threshold());
//! assert_eq!(outline.regions().len(), 2);
//! assert_eq!(outline.rings()[0].kind, RingKind::Outer);
//! assert_eq!(outline.rings()[1].kind, RingKind::Hole);
//!
//! let simple = simplify(&outline, &SimplifyOptions::default());
//! // Marching squares cuts each corner (8 points per ring after merging collinear
//! // ones); four vertices suffice, each chord passing just inside a corner pixel centre.
//! assert_eq!(simple.ring_points(0).len(), 4);
//! assert_eq!(simple.ring_points(1).len(), 4);
//! assert!(simple.max_distance() <= 1.0);
//! # Ok(())
//! # }
//! ```

use crate::mask::{Mask, PixelRect};
use glam::DVec2;

/// Crossings are kept at least this fraction of a grid edge away from each pixel centre
/// (0.2 keeps sub-pixel detail and avoids needle-thin features that refinement would
/// fill with tiny triangles).
const CROSSING_MARGIN: f64 = 0.2;
/// A chord must stay at least this far (px) from every pixel centre. Small, so that a
/// chord may pass just inside the centre of a square corner pixel (0.05 cost about 20 %
/// more outline vertices and 35 % more triangles on the fixture sprites), and still
/// far above rounding: positions exported as `f32` move by under 0.001 px in a
/// 16384-pixel image.
const CENTRE_CLEARANCE: f64 = 0.01;
/// A chord must stay at least this far (px) from the segments it does not share an end with.
const RING_CLEARANCE: f64 = 0.2;
/// Cell size (px) of the spatial grid that finds segments near a chord.
const GRID_CELL: f64 = 4.0;

/// What dropping regions does to one region ([`Outline::fates`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegionFate {
    /// It stays.
    Kept,
    /// It is one of the dropped regions: an island removed, a hole filled.
    Dropped,
    /// It lies inside a filled hole: part of the filled area now.
    Filled,
    /// A hole of a dropped island: part of the transparent area around that island now.
    Erased,
}

/// Whether a region is opaque (an island) or transparent (a hole).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RegionKind {
    /// A connected set of opaque pixels (by edges, and at corners by the corner rule).
    Island,
    /// A connected set of transparent pixels (by edges, and at corners where the opaque
    /// pixels are not connected) not touching the image border.
    Hole,
}

/// Which side of a ring the opaque pixels are on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RingKind {
    /// The outer boundary of an island: counter-clockwise on screen (y down).
    Outer,
    /// The boundary of a hole: clockwise on screen.
    Hole,
}

/// One connected region of the mask: an island or a hole.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Region {
    /// Island or hole.
    pub kind: RegionKind,
    /// Number of pixels in the region (its own pixels, not those of regions inside it).
    pub pixel_area: u64,
    /// The smallest rectangle holding the region's pixels.
    pub bbox: PixelRect,
    /// The region this one lies in: the island around a hole, or the hole around an
    /// island; `None` for islands on the image's background.
    pub parent: Option<usize>,
    /// Index of the region's boundary ring in [`Outline::rings`].
    pub ring: usize,
}

/// A closed traced boundary, in image pixels; the last point joins the first.
#[derive(Debug, Clone, PartialEq)]
pub struct Ring {
    /// Outer boundary or hole boundary.
    pub kind: RingKind,
    /// Index of the region this ring bounds in [`Outline::regions`].
    pub region: usize,
    /// The traced points, opaque side on the left as seen on screen.
    pub points: Vec<DVec2>,
}

/// The traced outline of a mask: its regions and one ring per region.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    width: u32,
    height: u32,
    regions: Vec<Region>,
    rings: Vec<Ring>,
    /// Whether the corner rule cut some corner contact (so two islands may touch there).
    cut_corners: bool,
}

impl Outline {
    /// Width of the traced image in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of the traced image in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Islands and holes, in raster order of their first pixel (islands and holes mixed).
    #[must_use]
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    /// One ring per region, in the same order as [`Outline::regions`].
    #[must_use]
    pub fn rings(&self) -> &[Ring] {
        &self.rings
    }

    /// Number of boundary loops: islands plus holes.
    #[must_use]
    pub fn loop_count(&self) -> usize {
        self.rings.len()
    }

    /// Whether [`crate::mask`]'s corner rule kept two opaque pixels apart somewhere, so
    /// that islands may touch at a corner (see [`crate::mesh::MeshOptions::min_island_area`]).
    #[must_use]
    pub fn has_cut_corners(&self) -> bool {
        self.cut_corners
    }

    /// What dropping the regions `dropped` (by index) does to each region.
    ///
    /// A dropped hole is filled: everything inside it becomes part of the filled area. A
    /// dropped island's pixels are removed and its holes join the transparent area around
    /// it, so the islands in those holes are judged on their own (a large island inside a
    /// small frame is not lost with the frame).
    #[must_use]
    pub fn fates(&self, dropped: &[usize]) -> Vec<RegionFate> {
        let n = self.regions.len();
        let mut chosen = vec![false; n];
        for &d in dropped {
            if let Some(c) = chosen.get_mut(d) {
                *c = true;
            }
        }
        // A parent's first pixel comes before its children's in raster order, so parents
        // have smaller indices; regions out of that order are settled by walking up.
        let mut fates: Vec<Option<RegionFate>> = vec![None; n];
        for i in 0..n {
            let mut chain = vec![i];
            let mut cur = self.regions.get(i).and_then(|r| r.parent);
            while let Some(c) = cur {
                if fates.get(c).copied().flatten().is_some() || chain.len() > n {
                    break;
                }
                chain.push(c);
                cur = self.regions.get(c).and_then(|r| r.parent);
            }
            for &r in chain.iter().rev() {
                if fates.get(r).copied().flatten().is_some() {
                    continue;
                }
                let region = self.regions.get(r);
                let parent = region.and_then(|x| x.parent);
                let parent_fate = parent.and_then(|p| fates.get(p).copied().flatten());
                let own = if chosen.get(r).copied().unwrap_or(false) {
                    RegionFate::Dropped
                } else {
                    RegionFate::Kept
                };
                let fate = match (parent_fate, region.map(|x| x.kind)) {
                    (Some(RegionFate::Filled | RegionFate::Dropped), Some(RegionKind::Island)) => {
                        // Inside a filled hole (a dropped hole's island, or deeper).
                        RegionFate::Filled
                    }
                    (Some(RegionFate::Filled), _) => RegionFate::Filled,
                    (Some(RegionFate::Dropped), Some(RegionKind::Hole)) => RegionFate::Erased,
                    _ => own,
                };
                if let Some(slot) = fates.get_mut(r) {
                    *slot = Some(fate);
                }
            }
        }
        fates
            .into_iter()
            .map(|f| f.unwrap_or(RegionFate::Kept))
            .collect()
    }

    /// A copy without the given regions and what they take along ([`Outline::fates`]).
    ///
    /// Dropping an island removes its pixels from the outline, and its holes with it (they
    /// join the transparent area around it; the islands in them stay, judged on their own);
    /// dropping a hole fills it (islands inside the hole are then part of the filled area
    /// and lose their rings). Returns the kept outline and, for each kept region, its index
    /// in `self`.
    #[must_use]
    pub fn without_regions(&self, dropped: &[usize]) -> (Outline, Vec<usize>) {
        let n = self.regions.len();
        let fates = self.fates(dropped);
        let removed: Vec<bool> = fates.iter().map(|f| *f != RegionFate::Kept).collect();
        let kept: Vec<usize> = (0..n).filter(|&i| !removed[i]).collect();
        let mut new_index = vec![usize::MAX; n];
        for (new, &old) in kept.iter().enumerate() {
            new_index[old] = new;
        }
        let mut regions = Vec::with_capacity(kept.len());
        let mut rings = Vec::with_capacity(kept.len());
        for (new, &old) in kept.iter().enumerate() {
            let Some(region) = self.regions.get(old) else {
                continue;
            };
            let Some(ring) = self.rings.get(region.ring) else {
                continue;
            };
            // The nearest kept ancestor: an island in the hole of a dropped island now lies
            // in what was around that island.
            let mut parent = region.parent;
            let mut steps = 0;
            while let Some(p) = parent {
                if !removed.get(p).copied().unwrap_or(true) || steps > n {
                    break;
                }
                parent = self.regions.get(p).and_then(|r| r.parent);
                steps += 1;
            }
            regions.push(Region {
                parent: parent.and_then(|p| new_index.get(p).copied()),
                ring: new,
                ..region.clone()
            });
            rings.push(Ring {
                region: new,
                ..ring.clone()
            });
        }
        (
            Outline {
                width: self.width,
                height: self.height,
                regions,
                rings,
                cut_corners: self.cut_corners,
            },
            kept,
        )
    }
}

/// Labels of the padded sample grid: one sample per pixel plus a transparent border.
struct Grid {
    /// Padded width and height (image size + 2).
    sw: usize,
    sh: usize,
    opaque: Vec<bool>,
    alpha: Vec<u8>,
    /// Every corner contact joins its opaque pixels ([`legacy_island_labels`] only).
    join_every_corner: bool,
}

impl Grid {
    fn new(mask: &Mask, threshold: u8) -> Self {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        let (sw, sh) = (w + 2, h + 2);
        let mut alpha = vec![0u8; sw * sh];
        for (y, row) in mask.alpha().chunks_exact(w.max(1)).enumerate().take(h) {
            let start = (y + 1) * sw + 1;
            if let Some(dst) = alpha.get_mut(start..start + w) {
                dst.copy_from_slice(row);
            }
        }
        let opaque = alpha
            .iter()
            .map(|&a| a >= threshold && threshold > 0)
            .collect();
        Self {
            sw,
            sh,
            opaque,
            alpha,
            join_every_corner: false,
        }
    }

    fn is_opaque(&self, sx: usize, sy: usize) -> bool {
        sx < self.sw && self.opaque.get(sy * self.sw + sx).copied().unwrap_or(false)
    }

    /// Whether the opaque samples meeting only at the top-left corner of sample
    /// `(sx, sy)` are connected there ([`crate::mask`]'s corner rule); if not, the
    /// transparent ones are.
    fn corner_joins(&self, sx: usize, sy: usize) -> bool {
        if self.join_every_corner {
            return true;
        }
        let opaque = |x: i64, y: i64| x >= 0 && y >= 0 && self.is_opaque(x as usize, y as usize);
        crate::mask::corner_joins(opaque, sx as i64, sy as i64)
    }

    fn alpha(&self, sx: usize, sy: usize) -> f64 {
        f64::from(self.alpha.get(sy * self.sw + sx).copied().unwrap_or(0))
    }

    fn is_padding(&self, sx: usize, sy: usize) -> bool {
        sx == 0 || sy == 0 || sx + 1 == self.sw || sy + 1 == self.sh
    }

    /// Connected-component labels: samples sharing an edge connect; at a corner where
    /// only two diagonal samples are opaque, the opaque pair connects where
    /// [`Grid::corner_joins`] says so and the transparent pair otherwise.
    /// Label 0 is the background (the transparent component of the padding); labels
    /// follow the raster order of each component's first sample.
    ///
    /// Works on horizontal runs of equal samples: each run joins the runs of the row
    /// above that touch it (sharing a column, or only a corner by the rule above),
    /// with union-find over runs, so the cost is one scan of the samples plus the runs.
    fn label(&self) -> Labels {
        let (sw, sh) = (self.sw, self.sh);
        let op = &self.opaque;
        let mut runs: Vec<(usize, usize, bool)> = Vec::new(); // inclusive [x0, x1], opaque
        let mut row_start = Vec::with_capacity(sh + 1);
        for y in 0..sh {
            row_start.push(runs.len());
            let row = op.get(y * sw..(y + 1) * sw).unwrap_or(&[]);
            let mut x0 = 0;
            for x in 1..=row.len() {
                if x == row.len() || row[x] != row[x0] {
                    runs.push((x0, x - 1, row[x0]));
                    x0 = x;
                }
            }
        }
        row_start.push(runs.len());
        // parent[i] <= i always, so each root is its component's first run.
        let mut cut_corners = false;
        let mut parent: Vec<u32> = (0..runs.len() as u32).collect();
        fn find(parent: &mut [u32], mut x: usize) -> usize {
            while parent[x] as usize != x {
                let up = parent[parent[x] as usize];
                parent[x] = up;
                x = up as usize;
            }
            x
        }
        for y in 1..sh {
            let (prev_lo, prev_hi) = (row_start[y - 1], row_start[y]);
            let mut j = prev_lo;
            for r in row_start[y]..row_start[y + 1] {
                let (x0, x1, o) = runs[r];
                while j < prev_hi && runs[j].1 + 1 < x0 {
                    j += 1;
                }
                let mut k = j;
                while k < prev_hi && runs[k].0 <= x1 + 1 {
                    let (px0, px1, po) = runs[k];
                    // Within one column either side. Runs of a row alternate, so two
                    // runs of one kind meeting only at a corner make it a saddle.
                    let touches = (px0 <= x1 && px1 >= x0) || {
                        let corner = if px1 + 1 == x0 { x0 } else { x1 + 1 };
                        let joins = self.corner_joins(corner, y);
                        cut_corners |= !joins;
                        joins == o
                    };
                    if po == o && touches {
                        let ra = find(&mut parent, r);
                        let rb = find(&mut parent, k);
                        if ra != rb {
                            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
                            parent[hi] = lo as u32;
                        }
                    }
                    k += 1;
                }
            }
        }
        let mut run_label = vec![0u32; runs.len()];
        let mut info: Vec<ComponentInfo> = Vec::new();
        for (y, w) in row_start.windows(2).enumerate() {
            for r in w[0]..w[1] {
                let root = find(&mut parent, r);
                let (x0, x1, o) = runs[r];
                let label = if root == r {
                    info.push((o, 0, [usize::MAX, usize::MAX, 0, 0]));
                    (info.len() - 1) as u32
                } else {
                    run_label[root]
                };
                run_label[r] = label;
                // Image pixels only: columns 1..=sw-2, rows 1..=sh-2.
                let (cx0, cx1) = (x0.max(1), x1.min(sw - 2));
                if y >= 1 && y + 2 <= sh && cx0 <= cx1 {
                    if let Some(c) = info.get_mut(label as usize) {
                        c.1 += (cx1 - cx0 + 1) as u64;
                        c.2[0] = c.2[0].min(cx0 - 1);
                        c.2[1] = c.2[1].min(y - 1);
                        c.2[2] = c.2[2].max(cx1 - 1);
                        c.2[3] = c.2[3].max(y - 1);
                    }
                }
            }
        }
        Labels {
            sw,
            runs,
            row_start,
            run_label,
            info,
            cut_corners,
        }
    }
}

/// Component labels stored per run of equal samples.
struct Labels {
    sw: usize,
    runs: Vec<(usize, usize, bool)>,
    row_start: Vec<usize>,
    run_label: Vec<u32>,
    info: Vec<ComponentInfo>,
    /// Whether some corner contact was cut (its opaque pixels kept apart).
    cut_corners: bool,
}

impl Labels {
    /// Label of the sample with index `sy * sw + sx`, `usize::MAX` if out of range.
    fn at(&self, sample: usize) -> usize {
        let (sx, sy) = (sample % self.sw.max(1), sample / self.sw.max(1));
        let (Some(&lo), Some(&hi)) = (self.row_start.get(sy), self.row_start.get(sy + 1)) else {
            return usize::MAX;
        };
        let row = self.runs.get(lo..hi).unwrap_or(&[]);
        let k = row.partition_point(|r| r.1 < sx);
        self.run_label
            .get(lo + k)
            .map_or(usize::MAX, |&l| l as usize)
    }
}

/// Per component: opaque?, pixel area (image pixels only), bbox `[x0, y0, x1, y1]`.
type ComponentInfo = (bool, u64, [usize; 4]);

/// The falling edge a contour leaves a cell by after entering through rising edge `r`.
/// Corners are TL, TR, BR, BL; edge k joins corner k and corner k + 1.
/// `joins` tells, for a saddle cell, whether its opaque corners connect.
fn pair_falling(c: [bool; 4], r: usize, joins: impl FnOnce() -> bool) -> usize {
    let saddle = c[0] == c[2] && c[1] == c[3] && c[0] != c[1];
    if saddle {
        // Opaque corners connected: cut around each transparent corner, so the rising
        // edge pairs with the falling edge just before it; else around each opaque one,
        // the falling edge just after it.
        return if joins() { (r + 3) % 4 } else { (r + 1) % 4 };
    }
    (0..4)
        .find(|&k| c[k] && !c[(k + 1) % 4])
        .unwrap_or((r + 1) % 4)
}

/// The island of every pixel: for pixel `(x, y)` at index `y * width + x`, the index of its
/// island (by [`crate::mask`]'s corner rule, as in [`trace`]), numbered in raster order
/// of each island's first pixel, or `u32::MAX` for a transparent pixel. Returns the labels
/// and the number of islands.
#[must_use]
pub fn island_labels(mask: &Mask, threshold: u8) -> (Vec<u32>, u32) {
    labels_of_islands(Grid::new(mask, threshold))
}

/// [`island_labels`] as documents saved before the corner rule counted islands: opaque
/// pixels touching at any corner on one island (8-connected). The rig reads the `island`
/// of such documents' layers with it.
#[must_use]
pub(crate) fn legacy_island_labels(mask: &Mask, threshold: u8) -> (Vec<u32>, u32) {
    let mut grid = Grid::new(mask, threshold);
    grid.join_every_corner = true;
    labels_of_islands(grid)
}

/// For each island of [`island_labels`], in its order, the pixel area of its *corner
/// group*: the island with every island it touches at a corner the corner rule keeps apart,
/// and so on (one island with every corner joined). The mesh drops an island as a speck
/// only when its group is small, so a small part touching a larger one at a point stays.
#[must_use]
pub(crate) fn corner_group_areas(mask: &Mask, threshold: u8) -> Vec<u64> {
    let (labels, count) = island_labels(mask, threshold);
    let (joined, joined_count) = legacy_island_labels(mask, threshold);
    let mut joined_area = vec![0u64; joined_count as usize];
    for &j in &joined {
        if let Some(a) = joined_area.get_mut(j as usize) {
            *a += 1;
        }
    }
    let mut out = vec![0u64; count as usize];
    for (&k, &j) in labels.iter().zip(&joined) {
        if let (Some(slot), Some(&a)) = (out.get_mut(k as usize), joined_area.get(j as usize)) {
            *slot = a;
        }
    }
    out
}

fn labels_of_islands(grid: Grid) -> (Vec<u32>, u32) {
    let labels = grid.label();
    // Component label -> island ordinal (opaque components only, in label order).
    let mut ordinal = vec![u32::MAX; labels.info.len()];
    let mut count = 0u32;
    for (label, component) in labels.info.iter().enumerate() {
        if component.0 && component.1 > 0 {
            if let Some(o) = ordinal.get_mut(label) {
                *o = count;
            }
            count += 1;
        }
    }
    let (w, h) = (grid.sw - 2, grid.sh - 2);
    let mut out = vec![u32::MAX; w * h];
    // Run by run: samples are padded by one on every side, so sample row y + 1 is pixel
    // row y and sample column x + 1 pixel column x.
    for (y, rows) in labels.row_start.windows(2).enumerate().skip(1).take(h) {
        let runs = labels.runs.get(rows[0]..rows[1]).unwrap_or_default();
        let run_labels = labels.run_label.get(rows[0]..rows[1]).unwrap_or_default();
        for (&(x0, x1, opaque), &label) in runs.iter().zip(run_labels) {
            let (x0, x1) = (x0.max(1), x1.min(w));
            if !opaque || x0 > x1 {
                continue;
            }
            let island = ordinal.get(label as usize).copied().unwrap_or(u32::MAX);
            let row = (y - 1) * w;
            if let Some(pixels) = out.get_mut(row + x0 - 1..row + x1) {
                pixels.fill(island);
            }
        }
    }
    (out, count)
}

/// Traces the outline of `mask` at `threshold` (a pixel is opaque when alpha >= threshold).
///
/// Returns every island and hole with its ring; no region is dropped here (see
/// [`Outline::without_regions`]). A fully transparent mask gives an empty outline. A
/// threshold of 0 is treated as "nothing is opaque".
#[must_use]
pub fn trace(mask: &Mask, threshold: u8) -> Outline {
    let grid = Grid::new(mask, threshold);
    let labels = grid.label();
    let info = &labels.info;
    let t = f64::from(threshold) - 0.5;

    // Crossing point on a grid edge between an opaque and a transparent sample.
    let crossing = |horizontal: bool, sx: usize, sy: usize| -> (DVec2, usize, usize) {
        let (qx, qy) = if horizontal {
            (sx + 1, sy)
        } else {
            (sx, sy + 1)
        };
        let (o, tr) = if grid.is_opaque(sx, sy) {
            ((sx, sy), (qx, qy))
        } else {
            ((qx, qy), (sx, sy))
        };
        let s = if grid.is_padding(tr.0, tr.1) {
            0.5
        } else {
            let a = grid.alpha(o.0, o.1);
            let b = grid.alpha(tr.0, tr.1);
            ((a - t) / (a - b)).clamp(CROSSING_MARGIN, 1.0 - CROSSING_MARGIN)
        };
        // Sample (sx, sy) has its centre at pixel coordinates (sx - 0.5, sy - 0.5).
        let po = DVec2::new(o.0 as f64 - 0.5, o.1 as f64 - 0.5);
        let pt = DVec2::new(tr.0 as f64 - 0.5, tr.1 as f64 - 0.5);
        let pos = po + (pt - po) * s;
        (
            pos.clamp(
                DVec2::ZERO,
                DVec2::new(f64::from(mask.width()), f64::from(mask.height())),
            ),
            o.1 * grid.sw + o.0,
            tr.1 * grid.sw + tr.0,
        )
    };

    // Contour following, cell to cell. In each cell the corners are taken clockwise on
    // screen (TL, TR, BR, BL) and edge k runs from corner k to corner k + 1 (top, right,
    // bottom, left). An edge is *rising* in a cell when it goes from a transparent to an
    // opaque corner; each crossed grid edge is rising in exactly one of its two cells.
    // The contour enters a cell through a rising edge and leaves through a falling one,
    // which keeps the opaque side on its left.
    let corners = |cx: usize, cy: usize| {
        [
            grid.is_opaque(cx, cy),
            grid.is_opaque(cx + 1, cy),
            grid.is_opaque(cx + 1, cy + 1),
            grid.is_opaque(cx, cy + 1),
        ]
    };
    // Global id of edge k of cell (cx, cy): horizontal edges first, then vertical ones.
    let (sw, sh) = (grid.sw, grid.sh);
    let edge_id = |cx: usize, cy: usize, k: usize| -> (bool, usize, usize, usize) {
        let (horizontal, sx, sy) = match k {
            0 => (true, cx, cy),
            1 => (false, cx + 1, cy),
            2 => (true, cx, cy + 1),
            _ => (false, cx, cy),
        };
        let id = if horizontal { 0 } else { sw * sh } + sy * sw + sx;
        (horizontal, sx, sy, id)
    };
    let mut visited = vec![0u64; (2 * sw * sh).div_ceil(64)];
    let mut mark = |id: usize| -> bool {
        // Returns whether the id was already marked.
        match visited.get_mut(id / 64) {
            Some(word) => {
                let bit = 1u64 << (id % 64);
                let was = *word & bit != 0;
                *word |= bit;
                was
            }
            None => true,
        }
    };
    let mut rings: Vec<(Vec<DVec2>, usize, usize)> = Vec::new();
    let max_steps = 2 * sw * sh;
    for cy in 0..sh - 1 {
        for cx in 0..sw - 1 {
            let c = corners(cx, cy);
            if c[0] == c[1] && c[1] == c[2] && c[2] == c[3] {
                continue;
            }
            for k0 in 0..4 {
                if c[k0] || !c[(k0 + 1) % 4] {
                    continue; // not rising
                }
                let (h0, sx0, sy0, id0) = edge_id(cx, cy, k0);
                if mark(id0) {
                    continue;
                }
                let (p, o, tr) = crossing(h0, sx0, sy0);
                let mut points = vec![p];
                let (mut x, mut y, mut k, mut corners_here) = (cx, cy, k0, c);
                for _ in 0..max_steps {
                    // Leave through the falling edge paired with rising edge k.
                    let f = pair_falling(corners_here, k, || grid.corner_joins(x + 1, y + 1));
                    // Step into the neighbour across edge f, where it is rising.
                    let (nx, ny, nk) = match f {
                        0 if y > 0 => (x, y - 1, 2),
                        1 if x + 2 < sw => (x + 1, y, 3),
                        2 if y + 2 < sh => (x, y + 1, 0),
                        3 if x > 0 => (x - 1, y, 1),
                        _ => break, // cannot happen: the border samples are transparent
                    };
                    let (h, sx, sy, id) = edge_id(nx, ny, nk);
                    if mark(id) {
                        break; // back at the start
                    }
                    points.push(crossing(h, sx, sy).0);
                    (x, y, k) = (nx, ny, nk);
                    corners_here = corners(x, y);
                }
                if points.len() >= 3 {
                    rings.push((points, o, tr));
                }
            }
        }
    }

    // One region per label except the background; map labels to regions.
    let mut region_of_label = vec![usize::MAX; info.len()];
    let mut regions: Vec<Region> = Vec::new();
    for (label, &(opaque, area, bbox)) in info.iter().enumerate() {
        if label == 0 {
            continue; // background: the transparent component holding the padding
        }
        region_of_label[label] = regions.len();
        regions.push(Region {
            kind: if opaque {
                RegionKind::Island
            } else {
                RegionKind::Hole
            },
            pixel_area: area,
            bbox: PixelRect {
                x: bbox[0] as u32,
                y: bbox[1] as u32,
                width: (bbox[2].saturating_sub(bbox[0]) + 1) as u32,
                height: (bbox[3].saturating_sub(bbox[1]) + 1) as u32,
            },
            parent: None,
            ring: usize::MAX,
        });
    }
    let mut out_rings: Vec<Option<Ring>> = vec![None; regions.len()];
    for (points, o, tr) in rings {
        let kind = if signed_area(&points) < 0.0 {
            RingKind::Outer
        } else {
            RingKind::Hole
        };
        let (own, other) = match kind {
            RingKind::Outer => (o, tr),
            RingKind::Hole => (tr, o),
        };
        let lab = |s: usize| labels.at(s);
        let Some(&region) = region_of_label.get(lab(own)) else {
            continue;
        };
        let parent = region_of_label.get(lab(other)).copied();
        if let Some(r) = regions.get_mut(region) {
            r.parent = parent.filter(|&p| p != usize::MAX);
            r.ring = region;
        }
        if let Some(slot) = out_rings.get_mut(region) {
            *slot = Some(Ring {
                kind,
                region,
                points,
            });
        }
    }
    // Every region has exactly one ring by the corner rule; keep only consistent pairs.
    let keep: Vec<usize> = (0..regions.len())
        .filter(|&i| out_rings[i].is_some())
        .collect();
    let mut outline = Outline {
        width: mask.width(),
        height: mask.height(),
        regions,
        rings: Vec::new(),
        cut_corners: labels.cut_corners,
    };
    if keep.len() != outline.regions.len() {
        let all: Vec<usize> = (0..outline.regions.len())
            .filter(|i| !keep.contains(i))
            .collect();
        outline.rings = out_rings
            .iter()
            .map(|r| r.clone().unwrap_or(empty_ring()))
            .collect();
        return outline.without_regions(&all).0;
    }
    outline.rings = out_rings.into_iter().flatten().collect();
    outline
}

fn empty_ring() -> Ring {
    Ring {
        kind: RingKind::Outer,
        region: 0,
        points: Vec::new(),
    }
}

/// Signed area of a closed polygon by the shoelace formula on raw (y-down) coordinates:
/// negative for counter-clockwise on screen.
#[must_use]
pub fn signed_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    let mut sum = 0.0;
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        sum += a.x * b.y - b.x * a.y;
    }
    sum * 0.5
}

/// Options of [`simplify`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SimplifyOptions {
    /// Largest distance, in pixels, between the simplified and the traced outline.
    /// Default 1.0. Zero keeps every traced point that is not exactly on a chord.
    pub tolerance: f64,
    /// Vertices closer than this (px) to a neighbour on their ring are removed where the
    /// guarantees allow. Default 2.0.
    pub min_vertex_spacing: f64,
}

impl Default for SimplifyOptions {
    fn default() -> Self {
        Self {
            tolerance: 1.0,
            min_vertex_spacing: 2.0,
        }
    }
}

impl SimplifyOptions {
    /// Sets [`SimplifyOptions::tolerance`].
    #[must_use]
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Sets [`SimplifyOptions::min_vertex_spacing`].
    #[must_use]
    pub fn with_min_vertex_spacing(mut self, spacing: f64) -> Self {
        self.min_vertex_spacing = spacing;
        self
    }
}

/// A simplified outline: for each ring of the traced [`Outline`], the traced points kept.
#[derive(Debug, Clone, PartialEq)]
pub struct SimplifiedOutline {
    outline: Outline,
    rings: Vec<Vec<DVec2>>,
    max_distance: f64,
}

impl SimplifiedOutline {
    /// The traced outline this was simplified from.
    #[must_use]
    pub fn traced(&self) -> &Outline {
        &self.outline
    }

    /// The vertices of ring `ring`, in image pixels, in the traced ring's order.
    #[must_use]
    pub fn ring_points(&self, ring: usize) -> &[DVec2] {
        self.rings.get(ring).map_or(&[], Vec::as_slice)
    }

    /// Number of rings (equal to the traced outline's).
    #[must_use]
    pub fn ring_count(&self) -> usize {
        self.rings.len()
    }

    /// An upper bound of the distance, both ways, between the simplified and the traced
    /// outline, in pixels; never above the tolerance.
    ///
    /// For a chord between two traced points it is the largest distance of the traced
    /// points it replaced (every point of the chord projects onto the traced run, so
    /// this bounds both directions); for a corner vertex it is measured both ways.
    #[must_use]
    pub fn max_distance(&self) -> f64 {
        self.max_distance
    }
}

/// Distance from point `p` to segment `a b`.
#[must_use]
pub fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 <= 0.0 {
        return p.distance(a);
    }
    let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Distance between segments `a b` and `c d` (0 when they cross).
fn segment_distance(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> f64 {
    let d1 = cross(b - a, c - a);
    let d2 = cross(b - a, d - a);
    let d3 = cross(d - c, a - c);
    let d4 = cross(d - c, b - c);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return 0.0;
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

/// Current segments of every ring, in a uniform grid, for crossing checks.
struct SegmentIndex {
    cols: usize,
    rows: usize,
    cells: Vec<Vec<(u32, u32)>>,
}

impl SegmentIndex {
    fn new(width: u32, height: u32) -> Self {
        let cols = (f64::from(width) / GRID_CELL).ceil().max(1.0) as usize;
        let rows = (f64::from(height) / GRID_CELL).ceil().max(1.0) as usize;
        Self {
            cols,
            rows,
            cells: vec![Vec::new(); cols * rows],
        }
    }

    fn cell_range(&self, a: DVec2, b: DVec2, pad: f64) -> (usize, usize, usize, usize) {
        let lo = a.min(b) - DVec2::splat(pad);
        let hi = a.max(b) + DVec2::splat(pad);
        let cx = |v: f64| ((v / GRID_CELL).floor().max(0.0) as usize).min(self.cols - 1);
        let cy = |v: f64| ((v / GRID_CELL).floor().max(0.0) as usize).min(self.rows - 1);
        (cx(lo.x), cy(lo.y), cx(hi.x), cy(hi.y))
    }

    /// Indices of the cells holding a point within `pad` of segment `a b`: per column of
    /// cells, only the rows the segment passes (so a long diagonal costs its length, not
    /// its bounding box).
    fn cells_near(&self, a: DVec2, b: DVec2, pad: f64) -> Vec<usize> {
        let (x0, _, x1, _) = self.cell_range(a, b, pad);
        let (sx0, sx1) = (a.x.min(b.x), a.x.max(b.x));
        let y_at = |x: f64| {
            let dx = b.x - a.x;
            if dx.abs() <= f64::EPSILON {
                return (a.y.min(b.y), a.y.max(b.y));
            }
            let t = ((x - a.x) / dx).clamp(0.0, 1.0);
            let y = a.y + (b.y - a.y) * t;
            (y, y)
        };
        let row = |v: f64| ((v / GRID_CELL).floor().max(0.0) as usize).min(self.rows - 1);
        let mut out = Vec::new();
        for cx in x0..=x1 {
            let lo = (cx as f64 * GRID_CELL - pad).max(sx0);
            let hi = ((cx + 1) as f64 * GRID_CELL + pad).min(sx1);
            let (l0, h0) = y_at(lo);
            let (l1, h1) = y_at(hi);
            let (ylo, yhi) = (l0.min(l1), h0.max(h1));
            for cy in row(ylo - pad)..=row(yhi + pad) {
                out.push(cy * self.cols + cx);
            }
        }
        out
    }

    fn insert(&mut self, key: (u32, u32), a: DVec2, b: DVec2) {
        for c in self.cells_near(a, b, 0.0) {
            if let Some(cell) = self.cells.get_mut(c) {
                cell.push(key);
            }
        }
    }

    fn remove(&mut self, key: (u32, u32), a: DVec2, b: DVec2) {
        for c in self.cells_near(a, b, 0.0) {
            if let Some(cell) = self.cells.get_mut(c) {
                if let Some(pos) = cell.iter().position(|&k| k == key) {
                    cell.swap_remove(pos);
                }
            }
        }
    }
}

/// Working state of one ring during simplification.
struct WorkRing<'a> {
    points: &'a [DVec2],
    /// For kept points, the index of the next kept point; `usize::MAX` for dropped ones.
    next: Vec<usize>,
    prev: Vec<usize>,
    kept_count: usize,
}

struct Simplifier<'a> {
    rings: Vec<WorkRing<'a>>,
    index: SegmentIndex,
    tolerance: f64,
    crossings: Vec<(i64, f64)>,
}

impl<'a> Simplifier<'a> {
    fn new(outline: &'a Outline, tolerance: f64) -> Self {
        let mut index = SegmentIndex::new(outline.width, outline.height);
        let mut rings = Vec::with_capacity(outline.rings.len());
        for (r, ring) in outline.rings.iter().enumerate() {
            let n = ring.points.len();
            let next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
            let prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
            for i in 0..n {
                index.insert(
                    (r as u32, i as u32),
                    ring.points[i],
                    ring.points[(i + 1) % n],
                );
            }
            rings.push(WorkRing {
                points: &ring.points,
                next,
                prev,
                kept_count: n,
            });
        }
        Self {
            rings,
            index,
            tolerance,
            crossings: Vec::new(),
        }
    }

    /// Largest distance of the traced points strictly between `i` and `j` to chord `i j`,
    /// and the index of the farthest.
    fn farthest(&self, r: usize, i: usize, j: usize) -> (f64, usize) {
        let ring = &self.rings[r];
        let n = ring.points.len();
        let (a, b) = (ring.points[i], ring.points[j]);
        let mut best = (-1.0, (i + 1) % n);
        let mut k = (i + 1) % n;
        while k != j {
            let d = point_segment_distance(ring.points[k], a, b);
            if d > best.0 {
                best = (d, k);
            }
            k = (k + 1) % n;
        }
        best
    }

    /// Whether chord `i -> j` on ring `r` meets conditions 2 and 3 (see module docs).
    fn chord_valid(&mut self, r: usize, i: usize, j: usize) -> bool {
        let n = self.rings[r].points.len();
        let span = (j + n - i) % n;
        if span < 2 {
            return true;
        }
        // Kept vertices left after the replacement: the ring must keep at least 3.
        let mut removed = 0;
        let mut k = self.rings[r].next[i];
        while k != j {
            removed += 1;
            k = self.rings[r].next.get(k).copied().unwrap_or(usize::MAX);
            if k == usize::MAX || removed > n {
                return false; // j is not ahead of i on the ring: refuse
            }
        }
        if self.rings[r].kept_count - removed < 3 {
            return false;
        }
        self.centres_unchanged(r, i, j) && self.no_crossing(r, i, j)
    }

    /// Condition 2: no pixel centre inside the curve (traced run i..j, then chord j -> i)
    /// with odd parity, and none within `CENTRE_CLEARANCE` of the chord.
    fn centres_unchanged(&mut self, r: usize, i: usize, j: usize) -> bool {
        let pts = self.rings[r].points;
        let n = pts.len();
        let (a, b) = (pts[i], pts[j]);
        if !chord_clear_of_centres(a, b) {
            return false;
        }
        self.crossings.clear();
        let mut k = i;
        loop {
            let p = pts[k];
            let (q, last) = if k == j {
                (a, true)
            } else {
                (pts[(k + 1) % n], false)
            };
            push_row_crossings(&mut self.crossings, p, q);
            if last {
                break;
            }
            k = (k + 1) % n;
        }
        self.crossings.sort_unstable_by(by_row_then_x);
        for pair in self.crossings.chunks(2) {
            let [(r0, x0), (r1, x1)] = pair else {
                return false;
            };
            if r0 != r1 {
                return false; // cannot happen for a closed curve; refuse rather than guess
            }
            // Any centre c + 0.5 in [x0, x1]?
            if (x1 - 0.5).floor() >= (x0 - 0.5).ceil() {
                return false;
            }
        }
        true
    }

    /// Condition 3: chord i -> j of ring r crosses no current segment and keeps clearance.
    fn no_crossing(&self, r: usize, i: usize, j: usize) -> bool {
        let ring = &self.rings[r];
        let n = ring.points.len();
        let (a, b) = (ring.points[i], ring.points[j]);
        let span = (j + n - i) % n;
        for c in self.index.cells_near(a, b, RING_CLEARANCE) {
            {
                let Some(cell) = self.index.cells.get(c) else {
                    continue;
                };
                for &(sr, ss) in cell {
                    let (sr, ss) = (sr as usize, ss as usize);
                    let Some(other) = self.rings.get(sr) else {
                        continue;
                    };
                    let se = other.next[ss];
                    if se == usize::MAX {
                        continue;
                    }
                    let (c, d) = (other.points[ss], other.points[se]);
                    if sr == r {
                        // Segments being replaced.
                        if (ss + n - i) % n < span {
                            continue;
                        }
                        let touches_end = ss == j;
                        let touches_start = se == i;
                        if touches_end || touches_start {
                            // Shares a vertex: refuse only a fold back onto the chord.
                            let (shared, away, along) =
                                if touches_end { (b, d, a) } else { (a, c, b) };
                            let u = along - shared;
                            let v = away - shared;
                            if cross(u, v).abs() <= 1e-9 * u.length() * v.length() && u.dot(v) > 0.0
                            {
                                return false;
                            }
                            if touches_end && touches_start {
                                return false;
                            }
                            continue;
                        }
                    }
                    if segment_distance(a, b, c, d) < RING_CLEARANCE {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Replaces the kept path from i to j on ring r by the chord i -> j.
    fn replace(&mut self, r: usize, i: usize, j: usize) {
        let mut k = i;
        let mut removed = 0;
        let n = self.rings[r].points.len();
        while k != j {
            let nk = self.rings[r].next.get(k).copied().unwrap_or(usize::MAX);
            if nk == usize::MAX || removed > n {
                break;
            }
            let (p, q) = (self.rings[r].points[k], self.rings[r].points[nk]);
            self.index.remove((r as u32, k as u32), p, q);
            if k != i {
                self.rings[r].next[k] = usize::MAX;
                self.rings[r].prev[k] = usize::MAX;
                removed += 1;
            }
            k = nk;
        }
        let ring = &mut self.rings[r];
        ring.next[i] = j;
        ring.prev[j] = i;
        ring.kept_count -= removed;
        let (p, q) = (ring.points[i], ring.points[j]);
        self.index.insert((r as u32, i as u32), p, q);
    }

    fn simplify_ring(&mut self, r: usize) {
        let pts = self.rings[r].points;
        let n = pts.len();
        if n < 4 {
            return;
        }
        // Start from the top-left-most point and the point farthest from it.
        let mut first = 0;
        for (k, p) in pts.iter().enumerate() {
            let f = pts[first];
            if p.y < f.y || (p.y == f.y && p.x < f.x) {
                first = k;
            }
        }
        let mut second = (first + n / 2) % n;
        let mut best = -1.0;
        for (k, p) in pts.iter().enumerate() {
            let d = p.distance_squared(pts[first]);
            if d > best {
                best = d;
                second = k;
            }
        }
        if second == first {
            return;
        }
        let mut stack = vec![(second, first), (first, second)];
        while let Some((i, j)) = stack.pop() {
            let span = (j + n - i) % n;
            if span < 2 {
                continue;
            }
            let (dist, far) = self.farthest(r, i, j);
            if dist <= self.tolerance && self.chord_valid(r, i, j) {
                self.replace(r, i, j);
                continue;
            }
            // Split at the farthest point; if every point is on the chord, at the middle.
            let k = if dist > 0.0 { far } else { (i + span / 2) % n };
            stack.push((k, j));
            stack.push((i, k));
        }
    }

    /// Removes vertices closer than `spacing` to a neighbour where the guarantees allow.
    fn enforce_spacing(&mut self, r: usize, spacing: f64) {
        let n = self.rings[r].points.len();
        for _pass in 0..3 {
            let mut changed = false;
            for v in 0..n {
                if self.rings[r].next[v] == usize::MAX || self.rings[r].kept_count <= 3 {
                    continue;
                }
                let w = self.rings[r].next[v];
                let pts = self.rings[r].points;
                if pts[v].distance(pts[w]) >= spacing {
                    continue;
                }
                // Try dropping w (chord v -> next(w)), then v (chord prev(v) -> w).
                let ww = self.rings[r].next[w];
                let pv = self.rings[r].prev[v];
                for (i, j) in [(v, ww), (pv, w)] {
                    if i == usize::MAX || j == usize::MAX || i == j {
                        continue;
                    }
                    let (dist, _) = self.farthest(r, i, j);
                    if dist <= self.tolerance && self.chord_valid(r, i, j) {
                        self.replace(r, i, j);
                        changed = true;
                        break;
                    }
                }
            }
            if !changed {
                break;
            }
        }
    }

    fn kept(&self, r: usize) -> Vec<usize> {
        let ring = &self.rings[r];
        (0..ring.points.len())
            .filter(|&k| ring.next[k] != usize::MAX)
            .collect()
    }
}

/// Whether no pixel centre is within `CENTRE_CLEARANCE` of segment `a b`.
fn chord_clear_of_centres(a: DVec2, b: DVec2) -> bool {
    let d = b - a;
    let pad = CENTRE_CLEARANCE;
    // Walk the chord's longer axis: in each column (or row) of centres, check the two
    // centres nearest the chord, which are the only ones that can be closer than 0.5 px.
    let horizontal = d.x.abs() >= d.y.abs();
    let (lo, hi) = if horizontal {
        (a.x.min(b.x) - pad, a.x.max(b.x) + pad)
    } else {
        (a.y.min(b.y) - pad, a.y.max(b.y) + pad)
    };
    let mut c = (lo - 0.5).ceil();
    while c + 0.5 <= hi {
        let u = c + 0.5;
        // The chord's other coordinate at u (clamped to the segment).
        let (v, len) = if horizontal { (d.y, d.x) } else { (d.x, d.y) };
        let (ua, va) = if horizontal { (a.x, a.y) } else { (a.y, a.x) };
        let t = if len.abs() > 0.0 {
            ((u - ua) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let w = va + v * t;
        for cw in [(w - 0.5).floor(), (w - 0.5).ceil()] {
            let centre = if horizontal {
                DVec2::new(u, cw + 0.5)
            } else {
                DVec2::new(cw + 0.5, u)
            };
            if point_segment_distance(centre, a, b) < CENTRE_CLEARANCE {
                return false;
            }
        }
        c += 1.0;
    }
    true
}

/// Pushes the crossings of segment `p q` with the horizontal lines through pixel centres
/// (`y = k + 0.5`), half-open in y so a closed curve crosses each line an even number of times.
/// The order of row crossings: by row, then by x. One named function for both sorts of
/// crossings, so they share one copy of the sort (a closure each compiled two; docs/SIZE.md).
/// Equal crossings are identical values, so the unstable sort's tie order cannot show.
fn by_row_then_x(a: &(i64, f64), b: &(i64, f64)) -> std::cmp::Ordering {
    a.0.cmp(&b.0).then(a.1.total_cmp(&b.1))
}

fn push_row_crossings(out: &mut Vec<(i64, f64)>, p: DVec2, q: DVec2) {
    if p.y == q.y {
        return;
    }
    let (lo, hi) = if p.y < q.y { (p, q) } else { (q, p) };
    // Rows with lo.y <= k + 0.5 < hi.y.
    let k0 = (lo.y - 0.5).ceil() as i64;
    let k1 = (hi.y - 0.5).ceil() as i64; // exclusive
    for k in k0..k1 {
        let y = k as f64 + 0.5;
        let x = lo.x + (y - lo.y) * (hi.x - lo.x) / (hi.y - lo.y);
        out.push((k, x));
    }
}

/// Simplifies every ring of `outline` with the guarantees in the module docs.
///
/// A negative or non-finite tolerance or spacing is treated as 0 (use the checks of the
/// mesh options for typed errors).
#[must_use]
pub fn simplify(outline: &Outline, options: &SimplifyOptions) -> SimplifiedOutline {
    let tolerance = if options.tolerance.is_finite() {
        options.tolerance.max(0.0)
    } else {
        0.0
    };
    let spacing = if options.min_vertex_spacing.is_finite() {
        options.min_vertex_spacing.max(0.0)
    } else {
        0.0
    };
    let mut s = Simplifier::new(outline, tolerance);
    for r in 0..s.rings.len() {
        s.simplify_ring(r);
    }
    if spacing > 0.0 {
        for r in 0..s.rings.len() {
            s.enforce_spacing(r, spacing);
        }
    }
    let mut corners = CornerPass::new(&s, outline, tolerance);
    if tolerance > 0.0 {
        corners.run();
    }
    let (rings, max_distance) = corners.finish();
    SimplifiedOutline {
        outline: outline.clone(),
        rings,
        max_distance,
    }
}

/// Sample spacing (px) when measuring a corner vertex's edges against the traced run; the
/// measured distance plus half of it bounds the true one (distance is 1-Lipschitz).
const CORNER_SAMPLE: f64 = 0.2;
/// Traced segments ahead of the current one that each sample is measured against.
const CORNER_WINDOW: usize = 12;

/// Second pass: two neighbouring vertices `v1 v2` between `u` and `w` become one vertex
/// where the lines `u v1` and `w v2` meet (beyond both), if all three conditions of the
/// module docs still hold. This puts a vertex on a corner that marching squares cut, and
/// lets a convex arc be circumscribed rather than inscribed.
struct CornerPass<'a> {
    traced: Vec<&'a [DVec2]>,
    size: DVec2,
    pos: Vec<Vec<DVec2>>,
    anchor: Vec<Vec<usize>>,
    next: Vec<Vec<usize>>,
    prev: Vec<Vec<usize>>,
    count: Vec<usize>,
    bound: Vec<Vec<f64>>,
    index: SegmentIndex,
    tolerance: f64,
    crossings: Vec<(i64, f64)>,
}

impl<'a> CornerPass<'a> {
    fn new(s: &Simplifier<'a>, outline: &Outline, tolerance: f64) -> Self {
        let mut index = SegmentIndex::new(outline.width, outline.height);
        let mut pass = CornerPass {
            traced: s.rings.iter().map(|r| r.points).collect(),
            size: DVec2::new(f64::from(outline.width), f64::from(outline.height)),
            pos: Vec::new(),
            anchor: Vec::new(),
            next: Vec::new(),
            prev: Vec::new(),
            count: Vec::new(),
            bound: Vec::new(),
            index: SegmentIndex::new(1, 1),
            tolerance,
            crossings: Vec::new(),
        };
        for r in 0..s.rings.len() {
            let kept = s.kept(r);
            let m = kept.len();
            let pts = s.rings[r].points;
            let pos: Vec<DVec2> = kept.iter().map(|&i| pts[i]).collect();
            let bound: Vec<f64> = (0..m)
                .map(|k| s.farthest(r, kept[k], kept[(k + 1) % m]).0.max(0.0))
                .collect();
            for k in 0..m {
                index.insert((r as u32, k as u32), pos[k], pos[(k + 1) % m]);
            }
            pass.pos.push(pos);
            pass.anchor.push(kept);
            pass.next.push((0..m).map(|k| (k + 1) % m).collect());
            pass.prev.push((0..m).map(|k| (k + m - 1) % m).collect());
            pass.count.push(m);
            pass.bound.push(bound);
        }
        pass.index = index;
        pass
    }

    fn run(&mut self) {
        for r in 0..self.pos.len() {
            for _pass in 0..3 {
                let mut changed = false;
                for v1 in 0..self.pos[r].len() {
                    if self.next[r][v1] != usize::MAX && self.try_merge(r, v1) {
                        changed = true;
                    }
                }
                if !changed {
                    break;
                }
            }
        }
    }

    /// Traced points of ring r from anchor index `from` to `to`, inclusive, cyclically.
    fn run_points(&self, r: usize, from: usize, to: usize) -> impl Iterator<Item = DVec2> + '_ {
        let pts = self.traced[r];
        let n = pts.len().max(1);
        let len = (to + n - from) % n + 1;
        (0..len).map(move |k| pts[(from + k) % n])
    }

    fn try_merge(&mut self, r: usize, v1: usize) -> bool {
        if self.count[r] < 4 {
            return false;
        }
        let (u, v2) = (self.prev[r][v1], self.next[r][v1]);
        let w = self.next[r][v2];
        if u == usize::MAX || v2 == usize::MAX || w == usize::MAX || u == w {
            return false;
        }
        let (a, b1, b2, c) = (
            self.pos[r][u],
            self.pos[r][v1],
            self.pos[r][v2],
            self.pos[r][w],
        );
        let (d1, d2) = (b1 - a, b2 - c);
        let denom = cross(d1, d2);
        if denom.abs() <= 1e-9 * d1.length() * d2.length() {
            return false;
        }
        let t = cross(c - a, d2) / denom;
        let s = cross(c - a, d1) / denom;
        if t <= 1.0 || s <= 1.0 {
            return false;
        }
        let p = a + d1 * t;
        if !(p.x >= 0.0 && p.y >= 0.0 && p.x <= self.size.x && p.y <= self.size.y) {
            return false;
        }
        // Condition 1, both ways, against the traced run from u to w.
        let (from, to) = (self.anchor[r][u], self.anchor[r][w]);
        let tol = self.tolerance;
        let mut worst: f64 = 0.0;
        for q in self.run_points(r, from, to) {
            let d = point_segment_distance(q, a, p).min(point_segment_distance(q, p, c));
            if d > tol {
                return false;
            }
            worst = worst.max(d);
        }
        // Condition 2: no centre inside the closed curve a b1 b2 c p, none near a p or p c.
        if !chord_clear_of_centres(a, p) || !chord_clear_of_centres(p, c) {
            return false;
        }
        self.crossings.clear();
        for (e0, e1) in [(a, b1), (b1, b2), (b2, c), (c, p), (p, a)] {
            push_row_crossings(&mut self.crossings, e0, e1);
        }
        self.crossings.sort_unstable_by(by_row_then_x);
        for pair in self.crossings.chunks(2) {
            let [(r0, x0), (r1, x1)] = pair else {
                return false;
            };
            if r0 != r1 || (x1 - 0.5).floor() >= (x0 - 0.5).ceil() {
                return false;
            }
        }
        // The other direction: samples along both new edges, each against a window of the
        // traced run that moves along with them. A window's distance is an upper bound of
        // the distance to the whole run, so this errs only towards refusing.
        let run: Vec<DVec2> = self.run_points(r, from, to).collect();
        let segs = run.len().saturating_sub(1);
        if segs == 0 {
            return false;
        }
        let seg_d = |x: DVec2, j: usize| point_segment_distance(x, run[j], run[j + 1]);
        let mut j = 0;
        for (e0, e1) in [(a, p), (p, c)] {
            let steps = (e0.distance(e1) / CORNER_SAMPLE).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let x = e0 + (e1 - e0) * (k as f64 / steps as f64);
                let mut best = (seg_d(x, j), j);
                for jj in j + 1..(j + 1 + CORNER_WINDOW).min(segs) {
                    let d = seg_d(x, jj);
                    if d < best.0 {
                        best = (d, jj);
                    }
                }
                j = best.1;
                let d = best.0 + CORNER_SAMPLE / 2.0;
                if d > tol {
                    return false;
                }
                worst = worst.max(d);
            }
        }
        // Condition 3 for both new edges.
        let pu = self.prev[r][u];
        if !self.edge_clear(r, (a, p), [u, v1, v2], Some((pu, a, b1)))
            || !self.edge_clear(r, (p, c), [u, v1, v2], Some((w, c, b2)))
        {
            return false;
        }
        // Apply.
        for k in [u, v1, v2] {
            let (e0, e1) = (self.pos[r][k], self.pos[r][self.next[r][k]]);
            self.index.remove((r as u32, k as u32), e0, e1);
        }
        self.pos[r][v1] = p;
        self.next[r][v1] = w;
        self.prev[r][w] = v1;
        self.next[r][v2] = usize::MAX;
        self.prev[r][v2] = usize::MAX;
        self.count[r] -= 1;
        self.bound[r][u] = worst;
        self.bound[r][v1] = worst;
        self.index.insert((r as u32, u as u32), a, p);
        self.index.insert((r as u32, v1 as u32), p, c);
        true
    }

    /// Whether edge `e` of ring `r` keeps clear of every current segment except those
    /// starting at `skip`; `shared = (segment, shared point, ...)` names the one neighbour
    /// that shares an end with `e`, which only must not fold back onto it.
    fn edge_clear(
        &self,
        r: usize,
        e: (DVec2, DVec2),
        skip: [usize; 3],
        shared: Option<(usize, DVec2, DVec2)>,
    ) -> bool {
        for c in self.index.cells_near(e.0, e.1, RING_CLEARANCE) {
            {
                let Some(cell) = self.index.cells.get(c) else {
                    continue;
                };
                for &(sr, ss) in cell {
                    let (sr, ss) = (sr as usize, ss as usize);
                    let Some(&se) = self.next.get(sr).and_then(|n| n.get(ss)) else {
                        continue;
                    };
                    if se == usize::MAX || (sr == r && skip.contains(&ss)) {
                        continue;
                    }
                    let (c, d) = (self.pos[sr][ss], self.pos[sr][se]);
                    if let Some((seg, at, _)) = shared {
                        if sr == r && ss == seg {
                            // The neighbour shares `at`: refuse only a fold onto `e`.
                            let other = if c == at { d } else { c };
                            let along = if e.0 == at { e.1 } else { e.0 };
                            let (uu, vv) = (along - at, other - at);
                            if cross(uu, vv).abs() <= 1e-9 * uu.length() * vv.length()
                                && uu.dot(vv) > 0.0
                            {
                                return false;
                            }
                            continue;
                        }
                    }
                    if segment_distance(e.0, e.1, c, d) < RING_CLEARANCE {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Final rings (alive vertices in ring order) and the distance bound.
    fn finish(self) -> (Vec<Vec<DVec2>>, f64) {
        let mut rings = Vec::with_capacity(self.pos.len());
        let mut worst: f64 = 0.0;
        for r in 0..self.pos.len() {
            let Some(start) = (0..self.pos[r].len()).find(|&k| self.next[r][k] != usize::MAX)
            else {
                rings.push(Vec::new());
                continue;
            };
            let mut ring = Vec::with_capacity(self.count[r]);
            let mut k = start;
            for _ in 0..self.pos[r].len() {
                ring.push(self.pos[r][k]);
                worst = worst.max(self.bound[r][k]);
                k = self.next[r][k];
                if k == start || k == usize::MAX {
                    break;
                }
            }
            rings.push(ring);
        }
        (rings, worst)
    }
}
