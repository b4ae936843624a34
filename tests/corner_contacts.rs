//! Opaque pixels that touch only at a corner: the mesh, the distance fields, the weights and
//! auto-bones must agree on whether they are one piece. Two solid bodies meeting at a
//! point (two legs, a foot on its shadow) are two pieces everywhere, so a bone in one never
//! moves the other; a one-pixel diagonal stroke is one piece everywhere. Runs natively and
//! on wasm32 (node).

mod common;

use common::{assert_valid_full_coverage, mask_from_fn};
use glam::Vec2;
use sprite_rig::autobones::{suggest_skeleton, SuggestOptions};
use sprite_rig::distance::distance_field;
use sprite_rig::document::{IslandRule, RigDocument};
use sprite_rig::outline::island_labels;
use sprite_rig::rig::Rig;
use sprite_rig::weights::compute_weights;
use sprite_rig::{
    both_targets, build_mesh, json, Bone, Mask, MeshOptions, Metric, Skeleton, WeightOptions,
};

/// A pixel's `(x, y)`.
type Pixel = (i64, i64);

/// Every region kept, so the mesh's loops are the mask's.
fn keep_all() -> MeshOptions {
    MeshOptions::default()
        .with_min_island_area(0)
        .with_min_hole_area(0)
}

/// Two 10x10 squares meeting only at the corner (14, 14), the second to the bottom-right
/// (`flip` false) or, mirrored left to right, to the bottom-left.
fn touching_squares(flip: bool) -> Mask {
    mask_from_fn(28, 28, move |x, y| {
        let x = if flip { 27 - x } else { x };
        ((4..14).contains(&x) && (4..14).contains(&y))
            || ((14..24).contains(&x) && (14..24).contains(&y))
    })
}

/// Small xorshift generator: fixed seeds, same masks on every target.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// A random mask rich in corner contacts: blocks of 1 to 3 pixels set at random, then a
/// few single pixels flipped.
fn random_mask(rng: &mut Rng) -> Mask {
    let (w, h) = (18 + rng.below(14) as u32, 18 + rng.below(14) as u32);
    let block = 1 + rng.below(3) as u32;
    let density = 35 + rng.below(30);
    let (bw, bh) = (w.div_ceil(block), h.div_ceil(block));
    let blocks: Vec<bool> = (0..bw * bh).map(|_| rng.below(100) < density).collect();
    let mut alpha: Vec<u8> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w / block, i / w / block);
            if blocks[(y * bw + x) as usize] {
                255
            } else {
                0
            }
        })
        .collect();
    for _ in 0..rng.below(8) {
        let i = rng.below(u64::from(w * h)) as usize;
        alpha[i] = 255 - alpha[i];
    }
    Mask::from_alpha(w, h, alpha, 128).unwrap()
}

both_targets! {
    fn solid_squares_meeting_at_a_corner_are_two_islands_in_the_mesh() {
        for flip in [false, true] {
            let mask = touching_squares(flip);
            let (_, count) = island_labels(&mask, 128);
            assert_eq!(count, 2, "flip {flip}");
            let mesh = build_mesh(&mask, &keep_all()).unwrap();
            let rings = assert_valid_full_coverage(&mesh, &mask);
            assert_eq!(rings.len(), 2, "flip {flip}");
            // No triangle has a vertex in each square.
            let p = mesh.positions_px();
            for t in mesh.triangles() {
                // Unflipped coordinates: the first square has u + y < 28, the second > 28.
                let side = |v: u32| {
                    let q = p[v as usize];
                    (if flip { 28.0 - q.x } else { q.x }) + q.y - 28.0
                };
                let upper = t.iter().filter(|&&v| side(v) < 0.0).count();
                let lower = t.iter().filter(|&&v| side(v) > 0.0).count();
                assert!(upper == 0 || lower == 0, "flip {flip}: triangle {t:?} spans the contact");
            }
        }
    }

    fn a_bone_in_one_of_two_touching_squares_never_moves_the_other() {
        let mask = touching_squares(false);
        let mesh = build_mesh(&mask, &keep_all()).unwrap();
        let vertices: Vec<Vec2> = mesh.positions_px().iter().map(|p| p.as_vec2()).collect();
        let skeleton = Skeleton::new(vec![
            Bone::new("a", Vec2::new(6.0, 6.0), Vec2::new(12.0, 12.0)),
            Bone::new("b", Vec2::new(22.0, 22.0), Vec2::new(16.0, 16.0)),
        ])
        .unwrap();
        // A large smoothness: any path through the contact would show.
        let options = WeightOptions::default().with_smoothness(200.0).with_epsilon(0.0);
        let weights = compute_weights(&mask, &skeleton, &vertices, mesh.triangles(), &options).unwrap();
        assert!(weights.unreachable_vertices().is_empty());
        for (i, v) in vertices.iter().enumerate() {
            let (own, other) = if v.x + v.y < 28.0 { (0, 1) } else { (1, 0) };
            assert_eq!(weights.weight(i, other), 0.0, "vertex {i} at {v} moves with the other square");
            assert!((weights.weight(i, own) - 1.0).abs() < 1e-6);
        }
        // The distance field agrees: the second square is out of reach of the first.
        let field = distance_field(&mask, Vec2::new(8.5, 8.5), Vec2::new(8.5, 8.5), Metric::Chamfer).unwrap();
        assert!(field.get(13, 13).unwrap().is_finite());
        assert_eq!(field.get(14, 14), Some(f32::INFINITY));
    }

    fn one_pixel_diagonal_strokes_are_one_piece_for_the_mesh_and_the_distance() {
        // A 45° stroke, a stair-step stroke of slope 1/2, and a stroke ending at the corner
        // of a solid square (a sword at a hand).
        let strokes: [(Mask, Pixel, Pixel); 3] = [
            (mask_from_fn(40, 40, |x, y| x == y && (2..38).contains(&x)), (2, 2), (37, 37)),
            (mask_from_fn(60, 30, |x, y| (2..58).contains(&x) && y == x / 2), (2, 1), (57, 28)),
            (
                mask_from_fn(40, 40, |x, y| ((2..12).contains(&x) && (2..12).contains(&y)) || (x == y && (12..38).contains(&x))),
                (3, 3),
                (37, 37),
            ),
        ];
        for (k, (mask, from, to)) in strokes.iter().enumerate() {
            let (_, count) = island_labels(mask, 128);
            assert_eq!(count, 1, "stroke {k}");
            let mesh = build_mesh(mask, &keep_all()).unwrap();
            assert_eq!(assert_valid_full_coverage(&mesh, mask).len(), 1, "stroke {k}");
            let a = Vec2::new(from.0 as f32 + 0.5, from.1 as f32 + 0.5);
            let field = distance_field(mask, a, a, Metric::Chamfer).unwrap();
            let d = field.get(to.0, to.1).unwrap();
            let b = Vec2::new(to.0 as f32 + 0.5, to.1 as f32 + 0.5);
            // Within the stencil's 1.3% of the straight line, plus the stair steps' detour.
            assert!(d.is_finite() && d <= a.distance(b) * 1.12, "stroke {k}: {d} for {}", a.distance(b));
        }
    }

    fn islands_of_the_mesh_are_exactly_what_distance_reaches_on_random_masks() {
        // The rule is one rule: a pixel is reachable from another (Chamfer) exactly when
        // the outline puts them on one island.
        let mut rng = Rng(0x5eed_c0de_2026_1215);
        let mut contacts = 0usize;
        for case in 0..60 {
            let mask = random_mask(&mut rng);
            let (w, h) = (i64::from(mask.width()), i64::from(mask.height()));
            for y in 0..h - 1 {
                for x in 0..w - 1 {
                    let q = [mask.is_opaque(x, y), mask.is_opaque(x + 1, y), mask.is_opaque(x + 1, y + 1), mask.is_opaque(x, y + 1)];
                    contacts += usize::from(q[0] == q[2] && q[1] == q[3] && q[0] != q[1]);
                }
            }
            let (labels, _) = island_labels(&mask, 128);
            let opaque: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] != u32::MAX).collect();
            for _ in 0..3 {
                let Some(&s) = opaque.get(rng.below(opaque.len().max(1) as u64) as usize) else {
                    break;
                };
                let c = Vec2::new((s as i64 % w) as f32 + 0.5, (s as i64 / w) as f32 + 0.5);
                let field = distance_field(&mask, c, c, Metric::Chamfer).unwrap();
                for &i in &opaque {
                    let d = field.get(i as i64 % w, i as i64 / w).unwrap();
                    assert_eq!(
                        d.is_finite(),
                        labels[i] == labels[s],
                        "case {case}: pixel {i} from {s}: distance {d}, islands {} and {}",
                        labels[i],
                        labels[s]
                    );
                }
            }
            let mesh = build_mesh(&mask, &keep_all()).unwrap();
            assert_valid_full_coverage(&mesh, &mask);
        }
        assert!(contacts > 500, "the masks should be rich in corner contacts: {contacts}");
    }

    fn suggested_bones_stay_in_one_of_two_touching_squares() {
        let mask = mask_from_fn(64, 64, |x, y| ((4..32).contains(&x) && (4..32).contains(&y)) || ((32..60).contains(&x) && (32..60).contains(&y)));
        let (labels, count) = island_labels(&mask, 128);
        assert_eq!(count, 2);
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        let label_at = |p: Vec2| {
            let (x, y) = (p.x.floor().clamp(0.0, 63.0) as usize, p.y.floor().clamp(0.0, 63.0) as usize);
            labels[y * 64 + x]
        };
        let mut roots = 0;
        for bone in skeleton.bones() {
            roots += usize::from(bone.parent.is_none());
            // Sample the bone: every opaque point it passes belongs to the island of its head.
            let island = label_at(bone.head);
            for k in 0..=32 {
                let p = bone.head.lerp(bone.tail, k as f32 / 32.0);
                let l = label_at(p);
                assert!(l == u32::MAX || l == island, "bone {} crosses from island {island} to {l}", bone.name);
            }
        }
        assert_eq!(roots, 2, "one root per island");
    }

    fn split_layers_name_their_island_rule_and_documents_without_it_keep_their_islands() {
        // Two squares touching at solid corners, and a bar apart: three islands now, two
        // (the squares joined) for documents saved before the corner rule.
        let (w, h) = (48u32, 28u32);
        let mut rgba = vec![0u8; (w * h * 4) as usize];
        for y in 0..h {
            for x in 0..w {
                let square = ((4..14).contains(&x) && (4..14).contains(&y)) || ((14..24).contains(&x) && (14..24).contains(&y));
                let bar = (32..44).contains(&x) && (4..24).contains(&y);
                if square || bar {
                    let i = ((y * w + x) * 4) as usize;
                    rgba[i..i + 4].copy_from_slice(&[90, 60, 30, 255]);
                }
            }
        }
        let mut rig = Rig::from_rgba(w, h, rgba, &MeshOptions::default()).unwrap();
        assert_eq!(rig.split_islands(0).unwrap(), 3);
        let saved = rig.to_json().unwrap();
        assert_eq!(saved.matches(r#""islandRule":"solidCorners""#).count(), 3, "{saved}");
        let loaded = Rig::from_json(&saved).unwrap();
        assert_eq!(loaded.to_json().unwrap(), saved);
        let spans = |rig: &Rig, layer: usize| {
            let v = &rig.document().layers[layer].mesh.vertices;
            let x: Vec<f32> = v.chunks(2).map(|p| p[0]).collect();
            (x.iter().copied().fold(f32::INFINITY, f32::min), x.iter().copied().fold(f32::NEG_INFINITY, f32::max))
        };
        let (a, b) = (spans(&rig, 0), spans(&rig, 1));
        assert!(a.1 < 15.0 && b.0 > 13.0, "{a:?} {b:?}");

        // The same rig as an older version saved it: islands 0 (both squares) and 1 (the
        // bar), no `islandRule`. Remeshing must keep those islands.
        let mut doc: RigDocument = json::from_str(&saved).unwrap();
        doc.layers.truncate(2);
        doc.layers[1].island = Some(1);
        for layer in &mut doc.layers {
            layer.island_rule = IslandRule::Joined;
        }
        let old = json::to_string(&doc);
        assert!(!old.contains("islandRule"));
        let mut rig = Rig::from_json(&old).unwrap();
        rig.remesh(&MeshOptions::default().with_tolerance(0.75)).unwrap();
        let (a, b) = (spans(&rig, 0), spans(&rig, 1));
        assert!(a.0 < 5.0 && a.1 > 23.0, "layer 0 should hold both squares: {a:?}");
        assert!(b.0 > 31.0, "layer 1 should be the bar: {b:?}");
        // Both squares are in layer 0's mesh, as two islands of their own.
        let loops = &rig.document().layers[0].mesh.loops;
        assert_eq!(loops.iter().filter(|l| !l.hole).count(), 2);
        assert!(!rig.to_json().unwrap().contains("islandRule"));
        // An unknown rule is refused, naming the field.
        let bad = saved.replacen(r#""islandRule":"solidCorners""#, r#""islandRule":"nearest""#, 1);
        let e = Rig::from_json(&bad).unwrap_err().to_string();
        assert!(e.contains("nearest") && e.contains("joined"), "{e}");
    }
}
