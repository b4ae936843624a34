//! Helpers shared by the distance and weights tests: synthetic masks and simple meshes.
//! (Each test binary uses a different subset.)
#![allow(dead_code)]

use glam::Vec2;
use sprite_rig::Mask;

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
