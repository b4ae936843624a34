//! Helpers shared by the Rust test binaries (each uses a subset).
//!
//! Mesh checks: independent checks of a mesh against its mask. Nothing here uses the crate's
//! own report numbers: coverage uses exact orientation predicates, loops come from the
//! triangles' unpaired edges, components from a separate flood fill.
//!
//! Weights helpers: synthetic masks and simple meshes for the distance and weights tests.
#![allow(dead_code)]

use glam::{DVec2, Vec2};
use sprite_rig::mesh::Mesh;
use sprite_rig::Mask;
use std::collections::{HashMap, HashSet};

/// Exact orientation of `c` relative to `a -> b` in raw coordinates (positive: left with y up).
pub fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    robust::orient2d(
        robust::Coord { x: a.x, y: a.y },
        robust::Coord { x: b.x, y: b.y },
        robust::Coord { x: c.x, y: c.y },
    )
}

fn tri_points(mesh: &Mesh, t: &[u32; 3]) -> [DVec2; 3] {
    let p = mesh.positions_px();
    [p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]]
}

/// Triangles bucketed by 8 px cells for point queries.
pub struct TriangleGrid<'a> {
    mesh: &'a Mesh,
    cols: usize,
    cells: HashMap<(usize, usize), Vec<usize>>,
}

impl<'a> TriangleGrid<'a> {
    pub fn new(mesh: &'a Mesh) -> Self {
        let mut cells: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
        for (k, t) in mesh.triangles().iter().enumerate() {
            let [a, b, c] = tri_points(mesh, t);
            let lo = a.min(b).min(c);
            let hi = a.max(b).max(c);
            for cy in (lo.y / 8.0).floor() as usize..=(hi.y / 8.0).floor() as usize {
                for cx in (lo.x / 8.0).floor() as usize..=(hi.x / 8.0).floor() as usize {
                    cells.entry((cx, cy)).or_default().push(k);
                }
            }
        }
        Self {
            mesh,
            cols: 0,
            cells,
        }
    }

    /// Whether `p` is inside or on some triangle (exact predicates; triangles are
    /// counter-clockwise on screen, i.e. all three orientations <= 0 inside).
    pub fn contains(&self, p: DVec2) -> bool {
        let _ = self.cols;
        let key = ((p.x / 8.0).floor() as usize, (p.y / 8.0).floor() as usize);
        self.cells.get(&key).is_some_and(|list| {
            list.iter().any(|&k| {
                let [a, b, c] = tri_points(self.mesh, &self.mesh.triangles()[k]);
                orient(a, b, p) <= 0.0 && orient(b, c, p) <= 0.0 && orient(c, a, p) <= 0.0
            })
        })
    }
}

/// Opaque pixels (at the mask's threshold) whose centre is in no triangle.
pub fn opaque_outside(mesh: &Mesh, mask: &Mask) -> Vec<(u32, u32)> {
    let grid = TriangleGrid::new(mesh);
    let mut out = Vec::new();
    for y in 0..mask.height() {
        for x in 0..mask.width() {
            if mask.is_opaque(x.into(), y.into())
                && !grid.contains(DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5))
            {
                out.push((x, y));
            }
        }
    }
    out
}

/// Every triangle is counter-clockwise on screen (negative raw cross product) and not flat.
pub fn assert_triangles_ccw_on_screen(mesh: &Mesh) {
    for t in mesh.triangles() {
        let [a, b, c] = tri_points(mesh, t);
        let o = orient(a, b, c);
        assert!(
            o < 0.0,
            "triangle {t:?} at {a} {b} {c} is not counter-clockwise on screen ({o})"
        );
    }
}

/// Boundary loops from unpaired directed triangle edges, as point lists.
pub fn boundary_rings(mesh: &Mesh) -> Vec<Vec<DVec2>> {
    let mut directed = HashSet::new();
    for t in mesh.triangles() {
        for k in 0..3 {
            directed.insert((t[k], t[(k + 1) % 3]));
        }
    }
    let mut next = HashMap::new();
    for &(a, b) in &directed {
        if !directed.contains(&(b, a)) {
            assert!(
                next.insert(a, b).is_none(),
                "vertex {a} starts two boundary edges (pinch)"
            );
        }
    }
    let mut seen = HashSet::new();
    let mut keys: Vec<u32> = next.keys().copied().collect();
    keys.sort_unstable();
    let mut rings = Vec::new();
    for s in keys {
        if seen.contains(&s) {
            continue;
        }
        let mut ring = Vec::new();
        let mut cur = s;
        while seen.insert(cur) {
            ring.push(mesh.positions_px()[cur as usize]);
            cur = next[&cur];
        }
        assert_eq!(cur, s, "boundary chain does not close");
        rings.push(ring);
    }
    rings
}

fn proper_or_touching(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let d1 = orient(a, b, c);
    let d2 = orient(a, b, d);
    let d3 = orient(c, d, a);
    let d4 = orient(c, d, b);
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return true;
    }
    let on = |p: DVec2, q: DVec2, r: DVec2, o: f64| {
        o == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4)
}

/// No two boundary segments cross or touch, except consecutive ones at their shared vertex.
pub fn assert_rings_simple_and_disjoint(rings: &[Vec<DVec2>]) {
    let mut segs = Vec::new();
    for (r, ring) in rings.iter().enumerate() {
        for k in 0..ring.len() {
            segs.push((r, k, ring[k], ring[(k + 1) % ring.len()]));
        }
    }
    // Sort by min x to prune pairs.
    segs.sort_by(|s, t| s.2.x.min(s.3.x).total_cmp(&t.2.x.min(t.3.x)));
    for i in 0..segs.len() {
        let (r1, k1, a, b) = segs[i];
        let max_x = a.x.max(b.x);
        for &(r2, k2, c, d) in &segs[i + 1..] {
            if c.x.min(d.x) > max_x {
                break;
            }
            if r1 == r2 {
                let n = rings[r1].len();
                if (k1 + 1) % n == k2 || (k2 + 1) % n == k1 {
                    // Neighbours share one vertex; they must not fold onto each other.
                    let (shared, p, q) = if (k1 + 1) % n == k2 {
                        (b, a, d)
                    } else {
                        (a, b, c)
                    };
                    let u = p - shared;
                    let v = q - shared;
                    assert!(
                        !(orient(shared, p, q) == 0.0 && u.dot(v) > 0.0),
                        "ring {r1} folds back at {shared}"
                    );
                    continue;
                }
            }
            assert!(
                !proper_or_touching(a, b, c, d),
                "segments {a}-{b} (ring {r1}) and {c}-{d} (ring {r2}) cross or touch"
            );
        }
    }
}

fn seg_dist(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

fn dist_to_rings(p: DVec2, rings: &[Vec<DVec2>]) -> f64 {
    let mut best = f64::INFINITY;
    for ring in rings {
        for k in 0..ring.len() {
            best = best.min(seg_dist(p, ring[k], ring[(k + 1) % ring.len()]));
        }
    }
    best
}

/// Symmetric distance between two sets of rings: traced points to mesh outline, and mesh
/// outline (sampled every 0.25 px) to traced outline.
pub fn outline_distance(mesh_rings: &[Vec<DVec2>], traced: &[Vec<DVec2>]) -> f64 {
    let mut worst: f64 = 0.0;
    for ring in traced {
        for &p in ring {
            worst = worst.max(dist_to_rings(p, mesh_rings));
        }
    }
    for ring in mesh_rings {
        for k in 0..ring.len() {
            let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
            let steps = (a.distance(b) / 0.25).ceil().max(1.0) as usize;
            for s in 0..steps {
                let p = a + (b - a) * (s as f64 / steps as f64);
                worst = worst.max(dist_to_rings(p, traced));
            }
        }
    }
    worst
}

/// Whether the opaque pixels `p` and `q`, diagonal neighbours whose two common neighbours
/// `n1` and `n2` are transparent, are connected: unless both are solid corners, each with
/// the two neighbours on its far side from `n1` and `n2` opaque (the crate's corner rule,
/// written here from its definition).
pub fn corner_connects(mask: &Mask, p: (i64, i64), q: (i64, i64)) -> bool {
    let (n1, n2) = ((q.0, p.1), (p.0, q.1));
    let solid = |a: (i64, i64)| {
        [n1, n2].iter().all(|n| {
            // n is a side neighbour of a (same row or column): mirror it through a.
            mask.is_opaque(2 * a.0 - n.0, 2 * a.1 - n.1)
        })
    };
    !(solid(p) && solid(q))
}

/// Islands and holes (transparent, not reaching the border), each as its pixel count; a
/// separate flood fill from the crate's. Pixels sharing an edge connect; at a corner where
/// only two diagonal pixels are opaque, those connect where [`corner_connects`] says so,
/// and the two transparent ones otherwise.
pub fn components(mask: &Mask) -> (Vec<u64>, Vec<u64>) {
    let (w, h) = (mask.width() as i64, mask.height() as i64);
    let mut label = vec![false; ((w + 2) * (h + 2)) as usize];
    let idx = |x: i64, y: i64| ((y + 1) * (w + 2) + (x + 1)) as usize;
    let (mut islands, mut holes) = (Vec::new(), Vec::new());
    for sy in -1..=h {
        for sx in -1..=w {
            if label[idx(sx, sy)] {
                continue;
            }
            let opaque = mask.is_opaque(sx, sy);
            let mut stack = vec![(sx, sy)];
            label[idx(sx, sy)] = true;
            let (mut area, mut border) = (0u64, false);
            while let Some((x, y)) = stack.pop() {
                if x < 0 || y < 0 || x >= w || y >= h {
                    border = true;
                } else {
                    area += 1;
                }
                for (dx, dy) in [
                    (1, 0),
                    (-1, 0),
                    (0, 1),
                    (0, -1),
                    (1, 1),
                    (1, -1),
                    (-1, 1),
                    (-1, -1),
                ] {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < -1 || ny < -1 || nx > w || ny > h || label[idx(nx, ny)] {
                        continue;
                    }
                    if mask.is_opaque(nx, ny) != opaque {
                        continue;
                    }
                    if dx != 0 && dy != 0 {
                        let (s1, s2) = ((nx, y), (x, ny));
                        let saddle = mask.is_opaque(s1.0, s1.1) != opaque
                            && mask.is_opaque(s2.0, s2.1) != opaque;
                        if saddle {
                            let joined = if opaque {
                                corner_connects(mask, (x, y), (nx, ny))
                            } else {
                                corner_connects(mask, s1, s2)
                            };
                            if joined != opaque {
                                continue;
                            }
                        } else if !opaque {
                            continue; // reached through a side neighbour, which is one of them
                        }
                    }
                    label[idx(nx, ny)] = true;
                    stack.push((nx, ny));
                }
            }
            if opaque {
                islands.push(area);
            } else if !border {
                holes.push(area);
            }
        }
    }
    (islands, holes)
}

/// Runs every independent check that holds at any setting with all regions kept
/// (`min_island_area` and `min_hole_area` 0): coverage, loop count, orientation,
/// simple and disjoint boundary. Returns the mesh's boundary rings.
pub fn assert_valid_full_coverage(mesh: &Mesh, mask: &Mask) -> Vec<Vec<DVec2>> {
    let outside = opaque_outside(mesh, mask);
    assert!(
        outside.is_empty(),
        "{} opaque pixels outside the mesh, e.g. {:?}",
        outside.len(),
        &outside[..outside.len().min(5)]
    );
    assert_triangles_ccw_on_screen(mesh);
    let rings = boundary_rings(mesh);
    let (islands, holes) = components(mask);
    assert_eq!(
        rings.len(),
        islands.len() + holes.len(),
        "mesh loops vs mask islands {} + holes {}",
        islands.len(),
        holes.len()
    );
    assert_eq!(mesh.boundary_loops().len(), rings.len());
    assert_rings_simple_and_disjoint(&rings);
    rings
}

/// A mask from a predicate on pixel coordinates.
pub fn mask_from_fn(w: u32, h: u32, f: impl Fn(i64, i64) -> bool) -> Mask {
    let alpha = (0..w * h)
        .map(|i| {
            if f(i64::from(i % w), i64::from(i / w)) {
                255
            } else {
                0
            }
        })
        .collect();
    Mask::from_alpha(w, h, alpha, 128).unwrap()
}

/// A regular grid mesh over the opaque pixels: vertices at the centres of every
/// `step`-th pixel, and each grid cell whose pixels (corners included) are all opaque
/// split into two triangles. Vertices used by no triangle are left out.
pub fn grid_mesh(mask: &Mask, step: u32) -> (Vec<Vec2>, Vec<[u32; 3]>) {
    let (w, h) = (mask.width(), mask.height());
    let (gw, gh) = ((w - 1) / step + 1, (h - 1) / step + 1);
    let block_opaque = |gx: u32, gy: u32| {
        let (x0, y0) = (gx * step, gy * step);
        let (x1, y1) = (x0 + step, y0 + step);
        if x1 >= w || y1 >= h {
            return false;
        }
        (y0..=y1).all(|y| (x0..=x1).all(|x| mask.is_opaque(i64::from(x), i64::from(y))))
    };
    let mut index = vec![u32::MAX; (gw * gh) as usize];
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    let mut id = |gx: u32, gy: u32, vertices: &mut Vec<Vec2>| {
        let slot = &mut index[(gy * gw + gx) as usize];
        if *slot == u32::MAX {
            *slot = vertices.len() as u32;
            vertices.push(Vec2::new(
                (gx * step) as f32 + 0.5,
                (gy * step) as f32 + 0.5,
            ));
        }
        *slot
    };
    for gy in 0..gh {
        for gx in 0..gw {
            if block_opaque(gx, gy) {
                let a = id(gx, gy, &mut vertices);
                let b = id(gx + 1, gy, &mut vertices);
                let c = id(gx, gy + 1, &mut vertices);
                let d = id(gx + 1, gy + 1, &mut vertices);
                triangles.push([a, b, d]);
                triangles.push([a, d, c]);
            }
        }
    }
    (vertices, triangles)
}

/// Two legs one transparent pixel apart under a common body: 64 x 160, body rows 0..32
/// at x 8..57, left leg x 8..32, right leg x 33..57 (column 32 is the gap), rows 32..160.
pub fn two_legs() -> Mask {
    mask_from_fn(64, 160, |x, y| (8..57).contains(&x) && (y < 32 || x != 32))
}

/// A U: two arms x 0..20 and 21..41 (column 20 transparent) joined by rows 100..120.
pub fn u_shape() -> Mask {
    mask_from_fn(41, 120, |x, y| x != 20 || y >= 100)
}

/// A square spiral corridor 7 px wide with 1 px walls, and its polyline (pixel centres)
/// from the centre outward.
pub fn spiral() -> (Mask, Vec<Vec2>) {
    let centre = Vec2::new(64.5, 64.5);
    let mut points = vec![centre];
    let dirs = [Vec2::X, Vec2::Y, -Vec2::X, -Vec2::Y];
    let mut p = centre;
    for i in 0..13usize {
        let len = 8.0 * ((i / 2) + 1) as f32;
        p += dirs[i % 4] * len;
        points.push(p);
    }
    let inside = |x: i64, y: i64| {
        let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        points.windows(2).any(|s| {
            let (lo, hi) = (s[0].min(s[1]), s[0].max(s[1]));
            c.x >= lo.x - 3.5 && c.x <= hi.x + 3.5 && c.y >= lo.y - 3.5 && c.y <= hi.y + 3.5
        })
    };
    (mask_from_fn(130, 130, inside), points)
}

/// Largest weight `bone` gets at the vertices satisfying `pred`.
pub fn max_weight_where(
    weights: &sprite_rig::Weights,
    vertices: &[Vec2],
    bone: u16,
    pred: impl Fn(Vec2) -> bool,
) -> (f32, usize) {
    let mut max = 0.0f32;
    let mut n = 0;
    for (i, &v) in vertices.iter().enumerate() {
        if pred(v) {
            n += 1;
            max = max.max(weights.weight(i, bone));
        }
    }
    (max, n)
}
