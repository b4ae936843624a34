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
    both_targets, build_mesh, json, Bone, Mask, MeshOptions, Metric, Skeleton, WeightMode,
    WeightOptions,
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

/// A `w` x `h` mask of `block`-pixel squares inside a transparent margin, each opaque at
/// odds of `density` in 100, then fewer than `flips` single pixels flipped.
fn block_mask(
    rng: &mut Rng,
    (w, h): (u32, u32),
    block: u32,
    margin: u32,
    density: u64,
    flips: u64,
) -> Mask {
    let (bw, bh) = (
        (w - 2 * margin).div_ceil(block),
        (h - 2 * margin).div_ceil(block),
    );
    let blocks: Vec<bool> = (0..bw * bh).map(|_| rng.below(100) < density).collect();
    let mut alpha: Vec<u8> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let inside = x >= margin && y >= margin && x < w - margin && y < h - margin;
            if inside && blocks[(((y - margin) / block) * bw + (x - margin) / block) as usize] {
                255
            } else {
                0
            }
        })
        .collect();
    for _ in 0..rng.below(flips) {
        let i = rng.below(u64::from(w * h)) as usize;
        alpha[i] = 255 - alpha[i];
    }
    Mask::from_alpha(w, h, alpha, 128).unwrap()
}

/// A random mask rich in corner contacts: blocks of 1 to 3 pixels set at random, then a
/// few single pixels flipped.
fn random_mask(rng: &mut Rng) -> Mask {
    let (w, h) = (18 + rng.below(14) as u32, 18 + rng.below(14) as u32);
    let block = 1 + rng.below(3) as u32;
    let density = 35 + rng.below(30);
    block_mask(rng, (w, h), block, 0, density, 8)
}

/// Bones with opaque points on more than one island (points within 0.01 px of a pixel
/// corner are skipped: a bone may end exactly on a contact point).
fn bones_across_islands(mask: &Mask, skeleton: &Skeleton) -> Vec<String> {
    let (labels, _) = island_labels(mask, mask.threshold());
    let (w, h) = (i64::from(mask.width()), i64::from(mask.height()));
    let mut out = Vec::new();
    for bone in skeleton.bones() {
        let mut seen: Vec<u32> = Vec::new();
        for k in 0..=2000 {
            let p = bone.head.lerp(bone.tail, k as f32 / 2000.0);
            if (p.x - p.x.round()).abs() < 0.01 && (p.y - p.y.round()).abs() < 0.01 {
                continue;
            }
            let (x, y) = (p.x.floor() as i64, p.y.floor() as i64);
            if x < 0 || y < 0 || x >= w || y >= h {
                continue;
            }
            let l = labels[(y * w + x) as usize];
            if l != u32::MAX && !seen.contains(&l) {
                seen.push(l);
            }
        }
        if seen.len() > 1 {
            out.push(format!(
                "{} {:?}->{:?} islands {seen:?}",
                bone.name, bone.head, bone.tail
            ));
        }
    }
    out
}

/// A mask from rows of `#` (opaque) and `.`.
fn from_art(art: &[&str]) -> Mask {
    let (w, h) = (art[0].len() as u32, art.len() as u32);
    mask_from_fn(w, h, |x, y| art[y as usize].as_bytes()[x as usize] == b'#')
}

/// A rig of a `w` x `h` image, opaque (alpha 255) where `f(x, y)`, default mesh options.
fn rig_from_fn(w: u32, h: u32, f: impl Fn(u32, u32) -> bool) -> Rig {
    let mut rgba = vec![0u8; (w * h * 4) as usize];
    for (i, px) in rgba.chunks_exact_mut(4).enumerate() {
        if f(i as u32 % w, i as u32 / w) {
            px.copy_from_slice(&[90, 60, 30, 255]);
        }
    }
    Rig::from_rgba(w, h, rgba, &MeshOptions::default()).unwrap()
}

/// Two squares touching at solid corners and a bar apart: islands 0 (the first square),
/// 1 (the bar, first seen on row 4) and 2 now; 0 (both squares) and 1 counted joined.
fn squares_and_bar() -> Rig {
    rig_from_fn(48, 28, |x, y| {
        let square = ((4..14).contains(&x) && (4..14).contains(&y))
            || ((14..24).contains(&x) && (14..24).contains(&y));
        square || ((32..44).contains(&x) && (4..24).contains(&y))
    })
}

/// `saved`, the three-layer split of [`squares_and_bar`], as an older version saved it:
/// two layers, islands 0 (both squares) and 1 (the bar), no `islandRule`.
fn as_saved_before_the_corner_rule(saved: &str) -> String {
    let mut doc: RigDocument = json::from_str(saved).unwrap();
    doc.layers.truncate(2);
    doc.layers[1].island = Some(1);
    for layer in &mut doc.layers {
        layer.island_rule = IslandRule::Joined;
    }
    json::to_string(&doc)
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
        let mut rig = squares_and_bar();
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
        let old = as_saved_before_the_corner_rule(&saved);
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

    // The rest came from a review of the corner rule; each failed before its fix.

    fn auto_bones_count_pinholes_as_the_outline_does() {
        // Two squares touching at solid corners, with a little staircase that closes one of
        // the two transparent pixels at the contact by edges only. It is no hole (it meets
        // the background across the cut corner); auto-bones filled it as a pinhole, welded
        // the squares and ran a chain from one into the other.
        let mask = mask_from_fn(64, 64, |x, y| {
            ((4..32).contains(&x) && (4..32).contains(&y))
                || ((32..60).contains(&x) && (32..60).contains(&y))
                || (x == 32 && (y == 29 || y == 30))
                || (y == 31 && (x == 33 || x == 34))
        });
        assert_eq!(island_labels(&mask, 128).1, 2);
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        let roots = skeleton.bones().iter().filter(|b| b.parent.is_none()).count();
        let across = bones_across_islands(&mask, &skeleton);
        assert!(across.is_empty() && roots == 2, "roots {roots}, bones across: {across:#?}");

        // A diagonal slit of 16 pixels is one hole of 16 for the outline, kept by the mesh
        // at its default `min_hole_area` 16; auto-bones saw 16 pinholes and laid bones on it.
        let slit = |x: i64, y: i64| (0..16).contains(&(x - 30)) && y - 6 == x - 30;
        let mask = mask_from_fn(68, 28, |x, y| (4..64).contains(&x) && (4..24).contains(&y) && !slit(x, y));
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        assert_eq!(mesh.boundary_loops().len(), 2);
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        for b in skeleton.bones() {
            for k in 0..=1000 {
                let p = b.head.lerp(b.tail, k as f32 / 1000.0);
                assert!(!slit(p.x.floor() as i64, p.y.floor() as i64), "{} lies over the hole", b.name);
            }
        }
    }

    fn a_bone_tip_never_extends_through_a_cut_corner() {
        // A leaf bone's tip is stretched toward the outline along a 45° line; every sample
        // of that line fell on one of the two diagonal pixels, so it ran into the island
        // across the contact at (14, 14).
        let mask = from_art(&[
            "............................",
            "......#.....................",
            "......##########.#..........",
            "......############..........",
            "......############..........",
            "......############......#...",
            "..########..................",
            "..########...........#......",
            "..########..................",
            "..########..................",
            "......########..............",
            "......####.###..............",
            "......########..............",
            "......########..............",
            "......####....########......",
            "......####....########......",
            "......####....########......",
            "......####....########......",
            "............................",
            ".......#...........#........",
        ]);
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        let across = bones_across_islands(&mask, &skeleton);
        assert!(across.is_empty(), "{across:#?}");
    }

    fn auto_bones_stay_on_their_islands_on_random_block_masks() {
        let mut rng = Rng(0xfeed_beef_1234_5678);
        let mut bad = Vec::new();
        for case in 0..200 {
            let block = 4 + rng.below(10) as u32;
            let (bw, bh) = (2 + rng.below(5) as u32, 2 + rng.below(5) as u32);
            let mask = block_mask(&mut rng, (bw * block + 4, bh * block + 4), block, 2, 45, 10);
            if let Ok(skeleton) = suggest_skeleton(&mask, &SuggestOptions::default()) {
                let across = bones_across_islands(&mask, &skeleton);
                if !across.is_empty() {
                    bad.push(format!("case {case}: {across:?}"));
                }
            }
        }
        assert!(bad.is_empty(), "{} cases: {:#?}", bad.len(), &bad[..bad.len().min(4)]);
    }

    fn a_bone_ending_on_a_contact_point_seeds_only_its_own_island() {
        // Integer bone ends are common; one ending exactly where two solid corners meet
        // touched the other square's pixel at that point and seeded it.
        for flip in [false, true] {
            let mask = touching_squares(flip);
            let head = if flip { Vec2::new(22.0, 6.0) } else { Vec2::new(6.0, 6.0) };
            let f = distance_field(&mask, head, Vec2::new(14.0, 14.0), Metric::Chamfer).unwrap();
            let (own, other) = if flip { ((14, 13), (8, 20)) } else { ((13, 13), (20, 20)) };
            assert!(f.get(own.0, own.1).unwrap() < 1.0, "flip {flip}");
            assert_eq!(f.get(other.0, other.1), Some(f32::INFINITY), "flip {flip}: the other square is reached");
        }
        // A point bone on the contact point has nothing else under it: both squares start.
        let mask = touching_squares(false);
        let p = Vec2::new(14.0, 14.0);
        let f = distance_field(&mask, p, p, Metric::Chamfer).unwrap();
        assert!(f.get(13, 13).unwrap() < 1.0 && f.get(14, 14).unwrap() < 1.0);
    }

    fn a_small_part_touching_a_body_at_a_point_is_not_dropped_as_a_speck() {
        // A 3x3 detail at a 20x20 body's corner is an island of its own now, of 9 pixels:
        // the default `min_island_area` 16 dropped it, 9 opaque pixels out of the mesh.
        let mask = mask_from_fn(30, 30, |x, y| ((2..22).contains(&x) && (2..22).contains(&y)) || ((22..25).contains(&x) && (22..25).contains(&y)));
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        assert_eq!(mesh.quality().opaque_pixels_outside, 0);
        assert_eq!(assert_valid_full_coverage(&mesh, &mask).len(), 2);
        // Alone it is a speck.
        let alone = mask_from_fn(30, 30, |x, y| (22..25).contains(&x) && (22..25).contains(&y));
        assert!(build_mesh(&alone, &MeshOptions::default()).unwrap().triangles().is_empty());
    }

    fn a_layer_of_an_older_document_whose_island_is_now_two_can_be_split() {
        let mut rig = squares_and_bar();
        assert_eq!(rig.split_islands(0).unwrap(), 3);
        let mut rig = Rig::from_json(&as_saved_before_the_corner_rule(&rig.to_json().unwrap())).unwrap();
        // The bar is one island either way: nothing to split.
        assert_eq!(rig.split_islands(1).unwrap(), 1);
        // Layer 0 (both squares, counted joined) becomes the two squares, islands 0 and 2
        // of the image under the corner rule (the bar, first seen on row 4, is island 1).
        assert_eq!(rig.split_islands(0).unwrap(), 2);
        let layers = &rig.document().layers;
        let names: Vec<&str> = layers.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["sprite.1.1", "sprite.1.2", "sprite.2"]);
        assert_eq!((layers[0].island, layers[1].island), (Some(0), Some(2)));
        assert!(layers[..2].iter().all(|l| l.island_rule == IslandRule::SolidCorners));
        assert_eq!(layers[2].island_rule, IslandRule::Joined);
        // Saved and loaded, each part keeps its square.
        let again = Rig::from_json(&rig.to_json().unwrap()).unwrap();
        assert_eq!(again.to_json().unwrap(), rig.to_json().unwrap());
    }

    fn a_bone_per_island_weights_only_its_island_on_random_masks() {
        // A vertex of a thin neck whose pixels all lie outside (its nudges and its
        // triangles' centres on transparent pixels) fell back to straight-line distance to
        // every bone, other islands' bones too. It now takes the distances of the nearest
        // vertex a bone reaches over its mesh's edges, plus that path.
        let mut rng = Rng(0x00ab_cdef_0123_4567);
        let mut bad = Vec::new();
        for case in 0..300 {
            let (w, h) = (10 + rng.below(30) as u32, 10 + rng.below(30) as u32);
            let block = 1 + rng.below(5) as u32;
            let mask = block_mask(&mut rng, (w, h), block, 0, 45, 8);
            let (labels, count) = island_labels(&mask, 128);
            if count == 0 || count > 60 {
                continue;
            }
            let mesh = build_mesh(&mask, &keep_all()).unwrap();
            // A point bone on the first pixel of each island.
            let bones: Vec<Bone> = (0..count)
                .map(|k| {
                    let i = labels.iter().position(|&l| l == k).unwrap() as u32;
                    let c = Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
                    Bone::new(format!("b{k}"), c, c)
                })
                .collect();
            let skeleton = Skeleton::new(bones).unwrap();
            let vertices: Vec<Vec2> = mesh.positions_px().iter().map(|p| p.as_vec2()).collect();
            // Each vertex's island: that of its mesh component, whose triangles' centroid
            // pixels lie on one island (or outside, on a thin neck).
            let mut root: Vec<usize> = (0..vertices.len()).collect();
            fn find(root: &mut [usize], mut x: usize) -> usize {
                while root[x] != x {
                    root[x] = root[root[x]];
                    x = root[x];
                }
                x
            }
            for t in mesh.triangles() {
                let a = find(&mut root, t[0] as usize);
                for &v in &t[1..] {
                    let b = find(&mut root, v as usize);
                    root[b] = a;
                }
            }
            let mut component_island = std::collections::HashMap::new();
            for t in mesh.triangles() {
                let c = (vertices[t[0] as usize] + vertices[t[1] as usize] + vertices[t[2] as usize]) / 3.0;
                let l = labels[(c.y.floor() as u32 * w + c.x.floor() as u32) as usize];
                if l != u32::MAX {
                    let r = find(&mut root, t[0] as usize);
                    let old = component_island.insert(r, l);
                    assert!(old.is_none_or(|o| o == l), "case {case}: a mesh component on islands {old:?} and {l}");
                }
            }
            let island_of: Vec<u32> = (0..vertices.len())
                .map(|v| component_island.get(&find(&mut root, v)).copied().unwrap_or(u32::MAX))
                .collect();
            for mode in [WeightMode::Geodesic, WeightMode::Smoothed] {
                let options = WeightOptions::default().with_smoothness(200.0).with_epsilon(0.0).with_mode(mode);
                let weights = compute_weights(&mask, &skeleton, &vertices, mesh.triangles(), &options).unwrap();
                for (v, &isl) in island_of.iter().enumerate() {
                    for (b, wt) in weights.influences(v) {
                        if isl != u32::MAX && u32::from(b) != isl && wt > 0.0 {
                            bad.push(format!("case {case} {mode:?}: vertex {v} at {} of island {isl}: {wt} from bone {b}", vertices[v]));
                        }
                    }
                }
            }
        }
        assert!(bad.is_empty(), "{} weights from other islands: {:#?}", bad.len(), &bad[..bad.len().min(6)]);
    }

    fn splitting_keeps_a_small_part_that_touches_a_body_at_a_point() {
        // A 3x3 detail at a 20x20 body's corner, and a bar apart. The whole image's mesh
        // keeps the detail (its corner group is large); split, it was an island of 9 pixels
        // meshed alone, dropped as a speck, and no layer had its pixels.
        let mut rig = rig_from_fn(48, 30, |x, y| {
            let body = (2..22).contains(&x) && (2..22).contains(&y);
            let detail = (22..25).contains(&x) && (22..25).contains(&y);
            body || detail || ((32..44).contains(&x) && (2..22).contains(&y))
        });
        assert_eq!(rig.document().layers[0].mesh.loops.len(), 3);
        assert_eq!(rig.split_islands(0).unwrap(), 3);
        let in_detail = |layer: &sprite_rig::document::Layer| {
            layer.mesh.vertices.chunks(2).all(|p| (21.5..25.5).contains(&p[0]) && (21.5..25.5).contains(&p[1]))
        };
        assert_eq!(rig.document().layers.iter().filter(|l| in_detail(l)).count(), 1);
        // Remeshing keeps it too.
        rig.remesh(&MeshOptions::default().with_tolerance(0.75)).unwrap();
        assert!(rig.document().layers.iter().all(|l| !l.mesh.triangles.is_empty()));
        assert_eq!(rig.document().layers.iter().filter(|l| in_detail(l)).count(), 1);
    }

    fn a_mesh_across_a_gap_does_not_carry_weights_to_an_island_no_bone_reaches() {
        // Two squares 2 px apart, a hand-made mesh with a quad bridging the gap (a loaded
        // document's mesh may), both bones in the left square. The right square's vertices
        // lie on opaque pixels no bone reaches: they stay unreachable (the editor marks
        // them), and are not given the left square's weights over the bridge.
        let mask = mask_from_fn(30, 14, |x, y| (2..12).contains(&y) && ((2..12).contains(&x) || (14..24).contains(&x)));
        let vertices = [(2.5, 2.5), (11.5, 2.5), (11.5, 11.5), (2.5, 11.5), (14.5, 2.5), (23.5, 2.5), (23.5, 11.5), (14.5, 11.5)]
            .map(|(x, y)| Vec2::new(x, y));
        let triangles = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [1, 4, 7], [1, 7, 2]];
        let skeleton = Skeleton::new(vec![
            Bone::new("l", Vec2::new(4.0, 7.0), Vec2::new(10.0, 7.0)),
            Bone::new("l2", Vec2::new(4.0, 3.0), Vec2::new(10.0, 3.0)),
        ])
        .unwrap();
        let weights = compute_weights(&mask, &skeleton, &vertices, &triangles, &WeightOptions::default()).unwrap();
        assert_eq!(weights.unreachable_vertices(), [4, 5, 6, 7]);
    }
}
