//! Suggested skeletons (issue 10): synthetic shapes get one chain per arm, ending near the
//! arm's tip; on the eight fixture sprites every bone lies inside the mask and the default
//! weights reach every vertex. Runs natively and on wasm32.

use glam::Vec2;
use sprite_rig::autobones::{suggest_skeleton, SuggestError, SuggestOptions};
use sprite_rig::mesh::MeshOptions;
use sprite_rig::outline::island_labels;
use sprite_rig::rig::{Rig, RigError};
use sprite_rig::skeleton::segment_distance;
use sprite_rig::{both_targets, Mask, Skeleton, WeightOptions, DEFAULT_THRESHOLD};
use std::collections::BTreeSet;

const SPRITES: [(&str, &[u8]); 8] = [
    ("cat", include_bytes!("fixtures/cat.png")),
    ("crab", include_bytes!("fixtures/crab.png")),
    ("dancer", include_bytes!("fixtures/dancer.png")),
    ("fencer", include_bytes!("fixtures/fencer.png")),
    ("flamingo", include_bytes!("fixtures/flamingo.png")),
    ("horse", include_bytes!("fixtures/horse.png")),
    ("lizard", include_bytes!("fixtures/lizard.png")),
    ("t-rex", include_bytes!("fixtures/t-rex.png")),
];

/// A mask whose pixel is opaque when `inside` holds at its centre.
fn shape(w: u32, h: u32, inside: impl Fn(Vec2) -> bool) -> Mask {
    let alpha = (0..w * h)
        .map(|i| {
            let p = Vec2::new((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            if inside(p) {
                255
            } else {
                0
            }
        })
        .collect();
    Mask::from_alpha(w, h, alpha, 128).unwrap()
}

/// Capsules (segment, radius) and discs (centre, radius).
fn capsules(w: u32, h: u32, parts: &[(Vec2, Vec2, f32)]) -> Mask {
    let parts = parts.to_vec();
    shape(w, h, move |p| {
        parts
            .iter()
            .any(|&(a, b, r)| segment_distance(a, b, p) <= r)
    })
}

/// The prefix of a bone name's island (`""` or `"island2."`) and its chain number.
fn chain_of(name: &str) -> Option<(String, u32)> {
    let (prefix, rest) = match name.find("branch") {
        Some(i) => (name[..i].to_string(), &name[i + "branch".len()..]),
        None => return None,
    };
    let chain = rest.split('.').next()?.parse().ok()?;
    Some((prefix, chain))
}

fn chains(skeleton: &Skeleton) -> BTreeSet<(String, u32)> {
    skeleton
        .bones()
        .iter()
        .filter_map(|b| chain_of(&b.name))
        .collect()
}

fn roots(skeleton: &Skeleton) -> Vec<Vec2> {
    skeleton
        .bones()
        .iter()
        .filter(|b| b.parent.is_none())
        .map(|b| b.head)
        .collect()
}

/// Tails of the bones with no children: where the chains end.
fn chain_ends(skeleton: &Skeleton) -> Vec<Vec2> {
    (0..skeleton.len())
        .filter(|&i| skeleton.children_of(i).is_empty())
        .filter_map(|i| skeleton.bone(i))
        .filter(|b| b.parent.is_some())
        .map(|b| b.tail)
        .collect()
}

/// Every bone, sampled every 0.1 px, lies on opaque pixels.
fn assert_bones_inside(skeleton: &Skeleton, mask: &Mask, what: &str) {
    for b in skeleton.bones() {
        let steps = (b.head.distance(b.tail) * 10.0).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let p = b.head.lerp(b.tail, k as f32 / steps as f32);
            assert!(
                mask.is_opaque(p.x.floor() as i64, p.y.floor() as i64),
                "{what}: bone {} leaves the mask at {p}",
                b.name
            );
        }
    }
}

/// Each tip has a chain end within `tolerance` px, and the chain count is `expected`.
fn assert_arms(skeleton: &Skeleton, tips: &[Vec2], tolerance: f32, expected_chains: usize) {
    let names: Vec<&str> = skeleton.bones().iter().map(|b| b.name.as_str()).collect();
    assert_eq!(
        chains(skeleton).len(),
        expected_chains,
        "chains of {names:?}"
    );
    let ends = chain_ends(skeleton);
    for tip in tips {
        let nearest = ends
            .iter()
            .map(|e| e.distance(*tip))
            .fold(f32::INFINITY, f32::min);
        assert!(
            nearest <= tolerance,
            "tip {tip}: nearest chain end {nearest} px away; ends {ends:?}"
        );
    }
    // Each chain end serves a different tip.
    for (i, a) in tips.iter().enumerate() {
        for b in tips.iter().skip(i + 1) {
            let near_a = ends.iter().position(|e| e.distance(*a) <= tolerance);
            let near_b = ends.iter().position(|e| e.distance(*b) <= tolerance);
            assert_ne!(near_a, near_b, "tips {a} and {b} share a chain end");
        }
    }
}

fn arm_shape(centre: Vec2, count: usize, length: f32, radius: f32, hub: f32) -> (Mask, Vec<Vec2>) {
    let mut parts = vec![(centre, centre, hub)];
    let mut tips = Vec::new();
    for k in 0..count {
        let angle = (k as f32 / count as f32) * std::f32::consts::TAU - std::f32::consts::FRAC_PI_2;
        let dir = Vec2::new(angle.cos(), angle.sin());
        parts.push((centre, centre + dir * length, radius));
        tips.push(centre + dir * (length + radius));
    }
    (capsules(128, 128, &parts), tips)
}

both_targets! {
    fn a_plus_sign_gets_four_chains_from_a_root_at_its_centre() {
        let (mask, tips) = arm_shape(Vec2::new(64.0, 64.0), 4, 48.0, 6.0, 6.0);
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        assert_arms(&skeleton, &tips, 6.0 + 3.0, 4);
        let roots = roots(&skeleton);
        assert_eq!(roots.len(), 1);
        assert!(roots[0].distance(Vec2::new(64.0, 64.0)) <= 4.0, "root at {}", roots[0]);
        assert_eq!(skeleton.bone(skeleton.index_of("root").unwrap()).unwrap().parent, None);
        assert_bones_inside(&skeleton, &mask, "plus");
    }

    fn the_weights_of_each_arm_come_from_its_own_chain() {
        let (mask, tips) = arm_shape(Vec2::new(64.0, 64.0), 4, 48.0, 6.0, 6.0);
        let rgba: Vec<u8> = mask.alpha().iter().flat_map(|&a| [90, 160, 60, a]).collect();
        let mut rig = Rig::from_rgba(128, 128, rgba, &MeshOptions::default()).unwrap();
        let skeleton = rig.suggest_skeleton(&SuggestOptions::default()).unwrap();
        rig.set_skeleton(skeleton.clone()).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let layer = &rig.document().layers[0];
        let weights = layer.weights.as_ref().unwrap();
        let k = weights.influences as usize;
        let mut checked = 0;
        for tip in &tips {
            // The chain whose end is at this tip.
            let end = (0..skeleton.len())
                .filter(|&i| skeleton.children_of(i).is_empty())
                .min_by(|&a, &b| skeleton.bones()[a].tail.distance(*tip).total_cmp(&skeleton.bones()[b].tail.distance(*tip)))
                .unwrap();
            let own = chain_of(&skeleton.bones()[end].name).unwrap();
            for v in 0..layer.mesh.vertices.len() / 2 {
                let p = Vec2::new(layer.mesh.vertices[2 * v], layer.mesh.vertices[2 * v + 1]);
                if p.distance(*tip) > 20.0 {
                    continue;
                }
                checked += 1;
                let foreign: f32 = (0..k)
                    .filter(|&j| {
                        let bone = &skeleton.bones()[weights.bones[v * k + j] as usize];
                        chain_of(&bone.name).is_some_and(|c| c != own)
                    })
                    .map(|j| weights.values[v * k + j])
                    .sum();
                // Other arms' first bones start at the centre, 40 px away: with the default
                // falloff (16 px) they keep a small share, but the arm's own chain dominates.
                assert!(foreign < 0.15, "vertex {v} at {p} near tip {tip}: {foreign} from other chains");
            }
        }
        assert!(checked >= 8, "{checked} vertices near the tips");
    }

    fn a_noisy_shape_full_of_pinholes_gets_the_chains_of_the_clean_shape() {
        // A disc and a bar; the noisy copy has one pixel in seven punched out (hundreds of
        // pinholes, each a cycle in a plain thinning) and specks around.
        let hash = |x: u32, y: u32| (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663)).wrapping_mul(2_654_435_761) >> 16;
        let make = |noisy: bool| {
            let alpha: Vec<u8> = (0..128u32 * 128)
                .map(|i| {
                    let (x, y) = (i % 128, i / 128);
                    let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    let body = p.distance(Vec2::new(50.0, 64.0)) <= 35.0 || segment_distance(Vec2::new(50.0, 64.0), Vec2::new(120.0, 30.0), p) <= 6.0;
                    let hole = noisy && hash(x, y) % 7 == 0;
                    let speck = noisy && hash(x, y) % 97 == 0;
                    if (body && !hole) || speck { 255 } else { 0 }
                })
                .collect();
            Mask::from_alpha(128, 128, alpha, 128).unwrap()
        };
        let (clean, noisy) = (make(false), make(true));
        let expected = suggest_skeleton(&clean, &SuggestOptions::default()).unwrap();
        let skeleton = suggest_skeleton(&noisy, &SuggestOptions::default()).unwrap();
        assert_bones_inside(&skeleton, &noisy, "noisy");
        assert_eq!(roots(&skeleton).len(), 1, "specks are below the island area");
        assert!(!chains(&expected).is_empty());
        assert_eq!(chains(&skeleton).len(), chains(&expected).len(), "{:?}", skeleton.bones());
        // The bar's chain ends near the bar's end in both.
        let tip = Vec2::new(120.0, 30.0) + (Vec2::new(120.0, 30.0) - Vec2::new(50.0, 64.0)).normalize() * 6.0;
        for s in [&expected, &skeleton] {
            let nearest = chain_ends(s).iter().map(|e| e.distance(tip)).fold(f32::INFINITY, f32::min);
            assert!(nearest <= 9.0, "bar tip {nearest} px from a chain end");
        }
        let rgba: Vec<u8> = noisy.alpha().iter().flat_map(|&a| [200, 80, 80, a]).collect();
        let mut rig = Rig::from_rgba(128, 128, rgba, &MeshOptions::default()).unwrap();
        rig.set_skeleton(skeleton).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
    }

    fn a_five_armed_star_gets_five_chains() {
        let (mask, tips) = arm_shape(Vec2::new(64.0, 64.0), 5, 50.0, 5.0, 12.0);
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        assert_arms(&skeleton, &tips, 5.0 + 3.0, 5);
        assert_bones_inside(&skeleton, &mask, "star");
    }

    fn a_letter_y_gets_three_chains() {
        let fork = Vec2::new(64.0, 60.0);
        let (bottom, left, right) = (Vec2::new(64.0, 118.0), Vec2::new(22.0, 12.0), Vec2::new(106.0, 12.0));
        let r = 6.0;
        let mask = capsules(128, 128, &[(fork, bottom, r), (fork, left, r), (fork, right, r)]);
        let out = |to: Vec2| to + (to - fork).normalize() * r;
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        assert_arms(&skeleton, &[out(bottom), out(left), out(right)], r + 3.0, 3);
        assert!(roots(&skeleton)[0].distance(fork) <= 5.0, "root at the fork: {}", roots(&skeleton)[0]);
        assert_bones_inside(&skeleton, &mask, "Y");
    }

    fn two_disjoint_blobs_get_a_root_each() {
        let mask = shape(160, 100, |p| {
            p.distance(Vec2::new(40.0, 50.0)) <= 25.0
                || ((p.x - 115.0) / 35.0).powi(2) + ((p.y - 50.0) / 12.0).powi(2) <= 1.0
        });
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        let roots = roots(&skeleton);
        assert_eq!(roots.len(), 2, "{:?}", skeleton.bones());
        // The larger blob (the disc) is unprefixed, the other island is island2.
        let disc = skeleton.bone(skeleton.index_of("root").unwrap()).unwrap();
        assert!(disc.head.distance(Vec2::new(40.0, 50.0)) <= 4.0, "disc root {}", disc.head);
        let other = skeleton.bone(skeleton.index_of("island2.root").unwrap()).unwrap();
        assert!(other.head.distance(Vec2::new(115.0, 50.0)) <= 8.0, "ellipse root {}", other.head);
        // Every bone stays on its own island.
        let (labels, _) = island_labels(&mask, 128);
        let label = |p: Vec2| labels[p.y.floor() as usize * 160 + p.x.floor() as usize];
        for b in skeleton.bones() {
            let root = if b.name.starts_with("island2.") { other } else { disc };
            assert_eq!(label(b.head), label(root.head), "{}", b.name);
            assert_eq!(label(b.tail), label(root.head), "{}", b.name);
        }
        // The elongated blob gets bones along its length; the disc is a root alone.
        assert!(skeleton.bones().iter().any(|b| b.name.starts_with("island2.branch")));
        assert!(!skeleton.bones().iter().any(|b| b.name.starts_with("branch")));
        assert_bones_inside(&skeleton, &mask, "blobs");
    }

    fn small_islands_get_no_root_and_an_empty_mask_is_an_error() {
        let mask = shape(64, 32, |p| p.distance(Vec2::new(16.0, 16.0)) <= 10.0 || p.distance(Vec2::new(50.0, 16.0)) <= 2.0);
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
        assert_eq!(roots(&skeleton).len(), 1, "the 12-pixel speck gets no root");
        let both = suggest_skeleton(&mask, &SuggestOptions::default().with_min_island_area(1)).unwrap();
        assert_eq!(roots(&both).len(), 2);
        let empty = shape(8, 8, |_| false);
        assert!(matches!(suggest_skeleton(&empty, &SuggestOptions::default()), Err(SuggestError::NoIsland { .. })));
    }

    fn bad_options_are_refused() {
        let (mask, _) = arm_shape(Vec2::new(64.0, 64.0), 4, 40.0, 6.0, 6.0);
        let cases = [
            SuggestOptions::default().with_bend_angle_deg(f32::NAN),
            SuggestOptions::default().with_bend_angle_deg(200.0),
            SuggestOptions::default().with_min_branch_length(-1.0),
            SuggestOptions::default().with_spur_factor(f32::INFINITY),
            SuggestOptions::default().with_max_bone_length(0.0),
            SuggestOptions::default().with_bone_count(0),
        ];
        for options in cases {
            let err = suggest_skeleton(&mask, &options).unwrap_err();
            assert!(matches!(err, SuggestError::BadOption { .. }), "{options:?}: {err}");
        }
    }

    fn the_bend_angle_and_bone_length_set_the_joints() {
        // A quarter ring: one arm bending 90 degrees, and a straight bar.
        let centre = Vec2::new(10.0, 110.0);
        let mask = shape(128, 128, |p| {
            let d = p.distance(centre);
            (d - 90.0).abs() <= 5.0 && p.x >= centre.x && p.y <= centre.y
        });
        let count = |o: SuggestOptions| suggest_skeleton(&mask, &o.with_max_bone_length(1000.0)).unwrap().len();
        let stiff = count(SuggestOptions::default().with_bend_angle_deg(80.0));
        let supple = count(SuggestOptions::default().with_bend_angle_deg(10.0));
        assert!(supple > stiff, "a smaller bend angle gives more joints: {supple} vs {stiff}");
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default().with_max_bone_length(12.0)).unwrap();
        for b in skeleton.bones() {
            assert!(b.head.distance(b.tail) <= 12.0 * 1.5 + 4.0, "{} is {} px", b.name, b.head.distance(b.tail));
        }
        assert_bones_inside(&skeleton, &mask, "arc");
    }

    fn a_bone_count_target_is_approached() {
        let mask = Mask::from_png(SPRITES[5].1, DEFAULT_THRESHOLD).unwrap();
        let few = suggest_skeleton(&mask, &SuggestOptions::default().with_bone_count(12)).unwrap().len();
        let many = suggest_skeleton(&mask, &SuggestOptions::default().with_bone_count(40)).unwrap().len();
        assert!(many > few, "{many} vs {few}");
        assert!(many.abs_diff(40) <= 8, "target 40, got {many}");
    }

    fn the_fixture_sprites_get_bones_inside_the_mask_that_reach_every_vertex() {
        for (name, png) in SPRITES {
            let mask = Mask::from_png(png, DEFAULT_THRESHOLD).unwrap();
            let skeleton = suggest_skeleton(&mask, &SuggestOptions::default()).unwrap();
            assert_bones_inside(&skeleton, &mask, name);
            assert!(skeleton.len() >= 3, "{name}: {} bones", skeleton.len());
            // The JSON form reads back as the same skeleton.
            assert_eq!(Skeleton::from_json(&skeleton.to_json()).unwrap(), skeleton);
            // One root per island large enough, named after where it is.
            let (labels, count) = island_labels(&mask, DEFAULT_THRESHOLD);
            let big = (0..count)
                .filter(|&l| labels.iter().filter(|&&x| x == l).count() >= 16)
                .count();
            assert_eq!(roots(&skeleton).len(), big, "{name}");
            for b in skeleton.bones() {
                let ok = b.name.ends_with("root") || chain_of(&b.name).is_some();
                assert!(ok, "{name}: bone name {}", b.name);
            }

            let mut rig = Rig::from_png(png, &MeshOptions::default()).unwrap();
            let suggested = rig.suggest_skeleton(&SuggestOptions::default()).unwrap();
            assert_eq!(suggested, skeleton, "{name}: the rig suggests from the same mask");
            rig.set_skeleton(suggested).unwrap();
            rig.compute_weights(&WeightOptions::default()).unwrap();
            assert_eq!(rig.unreachable_vertices(0), &[] as &[u32], "{name}");
        }
    }

    fn the_rig_reports_bad_options_as_a_suggest_error() {
        let rig = Rig::from_png(SPRITES[0].1, &MeshOptions::default()).unwrap();
        let err = rig.suggest_skeleton(&SuggestOptions::default().with_bend_angle_deg(-5.0)).unwrap_err();
        assert!(matches!(err, RigError::Suggest(SuggestError::BadOption { option: "bend_angle_deg", .. })), "{err}");
    }
}

/// Rows of combs hung from a vertical spine: a net-like sprite of many junctions.
fn combs(size: u32) -> Mask {
    let alpha: Vec<u8> = (0..size * size)
        .map(|i| {
            let (x, y) = (i % size, i / size);
            let inside = x >= 2 && y >= 2 && x + 2 < size && y + 2 < size;
            let (spine, bar, tooth) = ((2..6).contains(&x), y % 24 < 4, y % 24 < 18 && x % 8 < 3);
            if inside && (spine || bar || tooth) {
                255
            } else {
                0
            }
        })
        .collect();
    Mask::from_alpha(size, size, alpha, DEFAULT_THRESHOLD).unwrap()
}

#[test]
fn a_net_like_sprite_is_suggested_bones_in_time_linear_in_its_edges_per_junction() {
    // Finding the root (each thick junction's eccentricity) and ordering the chains (each
    // edge's subtree length) scanned every edge at every node: cubic in the junctions, 96 s
    // for the 768² net in release (3173 bones, refused), 1.5 s now. Not timed here: the
    // results must stay those of the edge scans (same DFS order, same sums), checked on a
    // size that was already fast.
    let s = suggest_skeleton(&combs(192), &SuggestOptions::default()).unwrap();
    assert!(s.len() > 100, "{} bones", s.len());
    let names: BTreeSet<&str> = s.bones().iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names.len(), s.len());
    // 3173 bones at the default lengths, more than a skeleton holds: with the longest bones
    // tried (one per branch, nearly) still 3075, refused.
    match suggest_skeleton(&combs(768), &SuggestOptions::default()) {
        Err(SuggestError::Skeleton(e)) => assert!(e.to_string().contains("3075"), "{e}"),
        other => panic!("{other:?}"),
    }
}

/// A serpentine comb `n` px square: rows 2 px thick joined at alternate ends, with a 1 px
/// tooth every 4 px below each row, so its skeleton is a tree about `n * n / 32` junctions
/// deep.
fn serpent(n: usize) -> Mask {
    let mut alpha = vec![0u8; n * n];
    let mut set = |x: usize, y: usize| {
        if let Some(a) = alpha.get_mut(y * n + x).filter(|_| x < n) {
            *a = 255;
        }
    };
    let rows = (n - 4) / 8;
    for r in 0..rows {
        let y0 = 2 + r * 8;
        for x in 2..n - 2 {
            set(x, y0);
            set(x, y0 + 1);
        }
        if r + 1 < rows {
            let xe = if r % 2 == 0 { n - 4 } else { 2 };
            for y in y0..y0 + 10 {
                set(xe, y);
                set(xe + 1, y);
            }
        }
        for x in (8..n - 8).step_by(4) {
            for y in y0 + 2..y0 + 7 {
                set(x, y);
            }
        }
    }
    Mask::from_alpha(n as u32, n as u32, alpha, 128).unwrap()
}

fn deep_comb() {
    let mask = serpent(512);
    let options = SuggestOptions::default()
        .with_spur_factor(0.0)
        .with_min_branch_length(0.0);
    // Every tooth is a branch of its own: more than a skeleton may hold, whatever the bone
    // length, so a LIMIT error, not a trap.
    match suggest_skeleton(&mask, &options) {
        Err(SuggestError::Skeleton(sprite_rig::SkeletonError::Limit(e))) => {
            assert!(e.value > 5000, "{e:?}")
        }
        other => panic!("{other:?}"),
    }
    // Teeth (5 px) pruned: the skeleton is the snake alone, which fits.
    let skeleton = suggest_skeleton(
        &mask,
        &SuggestOptions::default().with_min_branch_length(8.0),
    )
    .unwrap();
    assert!(
        skeleton.len() <= sprite_rig::limits::MAX_BONES,
        "{}",
        skeleton.len()
    );
}

/// A 128 px spiral band, 3 px wide: a skeleton that bends all the way.
fn spiral() -> Mask {
    shape(128, 128, |p| {
        let d = p - Vec2::splat(64.0);
        let turn = (d.length() - 4.0 * d.y.atan2(d.x) / std::f32::consts::PI).rem_euclid(8.0);
        turn < 1.5
    })
}

both_targets! {
    fn a_skeleton_thousands_of_junctions_deep_does_not_overflow_the_stack() {
        // Before: the subtree lengths were summed by recursion as deep as the tree, which
        // overflowed the stack (in wasm a trap that left the JS rig borrowed for good).
        // Natively on a thread with a small stack, so that depth would show here too.
        #[cfg(not(target_arch = "wasm32"))]
        std::thread::Builder::new()
            .stack_size(256 * 1024)
            .spawn(deep_comb)
            .unwrap()
            .join()
            .unwrap();
        #[cfg(target_arch = "wasm32")]
        deep_comb();
    }

    fn bone_count_is_not_overshot_by_the_bends_that_keep_bones_inside() {
        // Before: the count left out the joints added where a straight bone would leave the
        // opaque area: 871 bones for 600, and a LIMIT error for 1000 and 1024.
        let mask = spiral();
        // Fewer than the shape's bends allow: near the fewest bones found (600 gave 650, the
        // count at the longest bones, where 650 gave 648).
        let fewest = suggest_skeleton(&mask, &SuggestOptions::default().with_bone_count(600)).unwrap().len();
        let more = suggest_skeleton(&mask, &SuggestOptions::default().with_bone_count(650)).unwrap().len();
        assert!(fewest < 650 && more <= 650, "600: {fewest}, 650: {more}");
        for target in [700, 800, 1000, 1024] {
            let skeleton = suggest_skeleton(&mask, &SuggestOptions::default().with_bone_count(target)).unwrap();
            assert!(skeleton.len() <= target, "{target}: {}", skeleton.len());
            assert!(skeleton.len() * 10 >= target * 7, "{target}: only {}", skeleton.len());
        }
    }
}
