//! Property test (native only, fixed seed): random blobs, rings, thin lines, checkerboards
//! and noise, with every region kept, must mesh with full coverage, the mask's loop count,
//! no inverted triangle and simple, disjoint boundary rings.
#![cfg(not(target_arch = "wasm32"))]

mod common;

use common::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use sprite_rig::mesh::{build_mesh, MeshOptions};
use sprite_rig::outline::{trace, RegionKind};
use sprite_rig::Mask;

#[derive(Debug, Clone)]
enum Shape {
    /// Discs `(cx, cy, r)` with a soft (anti-aliased) edge.
    Blobs(Vec<(f64, f64, f64)>),
    /// Annulus `(cx, cy, inner, outer)`.
    Ring(f64, f64, f64, f64),
    /// Segment `(x0, y0, x1, y1, half width)`.
    Line(f64, f64, f64, f64, f64),
    /// Checkerboard of `cell`-pixel squares inside an inset rectangle.
    Checker(u32, u32),
    /// Each pixel's alpha from a seeded hash; `density` of 256 are opaque-ish.
    Noise(u64, u32),
}

fn render(w: u32, h: u32, shape: &Shape) -> Mask {
    let mut alpha = vec![0u8; (w * h) as usize];
    let soft = |d: f64| ((0.5 - d).clamp(0.0, 1.0) * 255.0).round() as u8; // d = signed distance
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let a = match shape {
                Shape::Blobs(discs) => discs
                    .iter()
                    .map(|&(cx, cy, r)| soft((px - cx).hypot(py - cy) - r))
                    .max()
                    .unwrap_or(0),
                Shape::Ring(cx, cy, r0, r1) => {
                    let d = (px - cx).hypot(py - cy);
                    soft((d - r1).max(r0 - d))
                }
                Shape::Line(x0, y0, x1, y1, hw) => {
                    let (ax, ay, bx, by) = (*x0, *y0, *x1, *y1);
                    let (dx, dy) = (bx - ax, by - ay);
                    let len2 = (dx * dx + dy * dy).max(1e-9);
                    let t = (((px - ax) * dx + (py - ay) * dy) / len2).clamp(0.0, 1.0);
                    soft((px - ax - t * dx).hypot(py - ay - t * dy) - hw)
                }
                Shape::Checker(cell, inset) => {
                    let inside = x >= *inset && y >= *inset && x + inset < w && y + inset < h;
                    if inside && ((x / cell) + (y / cell)) % 2 == 0 {
                        255
                    } else {
                        0
                    }
                }
                Shape::Noise(seed, density) => {
                    let mut z = seed
                        ^ (u64::from(y) << 32 | u64::from(x)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
                    z = (z ^ (z >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                    z ^= z >> 29;
                    let v = (z & 0xff) as u32;
                    if v < *density {
                        (128 + (z >> 8 & 0x7f)) as u8
                    } else {
                        ((z >> 16) & 0x7f) as u8
                    }
                }
            };
            alpha[(y * w + x) as usize] = a;
        }
    }
    Mask::from_alpha(w, h, alpha, 128).unwrap()
}

fn shape_strategy() -> impl Strategy<Value = Shape> {
    let coord = 0.0..40.0f64;
    prop_oneof![
        prop::collection::vec((coord.clone(), coord.clone(), 0.4..9.0f64), 1..5)
            .prop_map(Shape::Blobs),
        (10.0..30.0f64, 10.0..30.0f64, 1.0..6.0f64, 1.0..6.0f64)
            .prop_map(|(cx, cy, r, t)| Shape::Ring(cx, cy, r, r + t)),
        (
            coord.clone(),
            coord.clone(),
            coord.clone(),
            coord,
            0.3..1.6f64
        )
            .prop_map(|(a, b, c, d, hw)| Shape::Line(a, b, c, d, hw)),
        (1u32..4, 0u32..6).prop_map(|(c, i)| Shape::Checker(c, i)),
        (any::<u64>(), 40u32..200).prop_map(|(s, d)| Shape::Noise(s, d)),
    ]
}

proptest! {
    #![proptest_config(Config { cases: 400, rng_seed: RngSeed::Fixed(0x5eed_2026), failure_persistence: None, ..Config::default() })]

    #[test]
    fn random_masks_mesh_with_every_guarantee(
        w in 1u32..42,
        h in 1u32..42,
        shape in shape_strategy(),
        tolerance in 0.0..2.5f64,
        angle in 0.0..30.0f64,
    ) {
        let mask = render(w, h, &shape);
        let options = MeshOptions::default()
            .with_min_island_area(0)
            .with_min_hole_area(0)
            .with_tolerance(tolerance)
            .with_min_angle_deg(angle);
        let mesh = build_mesh(&mask, &options).unwrap();
        assert_valid_full_coverage(&mesh, &mask);
        let q = mesh.quality();
        prop_assert_eq!(q.opaque_pixels_outside, 0);
        prop_assert_eq!(q.transparent_pixels_inside, 0);
        prop_assert!(q.outline_max_distance <= tolerance + 1e-12);
        prop_assert_eq!(q.mesh_loops, q.mask_loops);

        // The traced regions' pixel areas match an independent flood fill.
        let (mut islands, mut holes) = components(&mask);
        let outline = trace(&mask, 128);
        let traced = |kind| {
            let mut v: Vec<u64> = outline.regions().iter().filter(|r| r.kind == kind).map(|r| r.pixel_area).collect();
            v.sort_unstable();
            v
        };
        islands.sort_unstable();
        holes.sort_unstable();
        prop_assert_eq!(traced(RegionKind::Island), islands);
        prop_assert_eq!(traced(RegionKind::Hole), holes);
    }
}
