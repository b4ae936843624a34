//! Weights: no bleeding across gaps (two legs, U, spiral) against straight-line distance,
//! the pruned propagation against a brute-force per-bone computation, gap-safe vertex
//! lookup, unreachable islands, allowed bones, brush edits, locks, the real sprites with
//! hand-placed skeletons, and the elbow scene for both modes. Runs natively and on
//! wasm32 (node).

mod common;

use common::{grid_mesh, mask_from_fn, max_weight_where, spiral, two_legs, u_shape};
use glam::Vec2;
use sprite_rig::distance::distance_field;
use sprite_rig::weights::{
    compute_weights, recompute_with_locks, Brush, BrushOp, Falloff, MAX_INFLUENCES, MAX_SMOOTHING,
};
use sprite_rig::{
    both_targets, Bone, Mask, Metric, Skeleton, WeightError, WeightMode, WeightOptions, Weights,
    DEFAULT_THRESHOLD,
};

/// Every vertex: weights sum to 1 within 1e-6, none NaN or negative, heaviest first,
/// no bone twice, at most K.
/// The largest difference of any vertex's weight for any of `bones` bones.
fn largest_difference(a: &Weights, b: &Weights, bones: usize) -> f32 {
    let mut worst = 0.0f32;
    for v in 0..a.vertex_count().max(b.vertex_count()) {
        for bone in 0..bones as u16 {
            worst = worst.max((a.weight(v, bone) - b.weight(v, bone)).abs());
        }
    }
    worst
}

fn assert_normalized(w: &Weights) {
    for v in 0..w.vertex_count() {
        let list: Vec<(u16, f32)> = w.influences(v).collect();
        assert!(!list.is_empty(), "vertex {v} has no weight");
        assert!(list.len() <= w.stride());
        let sum: f32 = list.iter().map(|e| e.1).sum();
        assert!(
            (sum - 1.0).abs() <= 1e-6,
            "vertex {v} sums to {sum}: {list:?}"
        );
        for pair in list.windows(2) {
            assert!(pair[0].1 >= pair[1].1, "vertex {v} not sorted: {list:?}");
        }
        for (i, &(b, x)) in list.iter().enumerate() {
            assert!(x.is_finite() && x > 0.0 && x <= 1.0, "vertex {v}: {list:?}");
            assert!(
                list[..i].iter().all(|e| e.0 != b),
                "vertex {v} repeats bone {b}"
            );
        }
    }
}

fn skeleton(bones: &[(&str, [f32; 2], [f32; 2])]) -> Skeleton {
    Skeleton::new(
        bones
            .iter()
            .map(|&(n, h, t)| Bone::new(n, Vec2::from(h), Vec2::from(t)))
            .collect(),
    )
    .unwrap()
}

/// Max weight of `bone` where `pred` holds, geodesic and straight-line.
fn bleed(
    mask: &Mask,
    skel: &Skeleton,
    step: u32,
    bone: u16,
    options: WeightOptions,
    pred: &dyn Fn(Vec2) -> bool,
) -> (f32, f32, f32) {
    let (vertices, triangles) = grid_mesh(mask, step);
    let geo = compute_weights(mask, skel, &vertices, &triangles, &options).unwrap();
    assert_normalized(&geo);
    assert!(geo.unreachable_vertices().is_empty());
    let smooth = compute_weights(
        mask,
        skel,
        &vertices,
        &triangles,
        &options.clone().with_mode(WeightMode::Smoothed),
    )
    .unwrap();
    assert_normalized(&smooth);
    let straight = compute_weights(
        mask,
        skel,
        &vertices,
        &triangles,
        &options.with_metric(Metric::StraightLine),
    )
    .unwrap();
    assert_normalized(&straight);
    let (g, n) = max_weight_where(&geo, &vertices, bone, pred);
    assert!(n > 20, "only {n} vertices in the region");
    let (s, _) = max_weight_where(&smooth, &vertices, bone, pred);
    let (e, _) = max_weight_where(&straight, &vertices, bone, pred);
    eprintln!("bleed: geodesic {g:e}, smoothed {s:e}, straight line {e:e}");
    (g, s, e)
}

/// Linear blend skinning of the elbow scene: the fore bone rotated by `angle` about the
/// elbow; returns the signed area of the triangles whose rest centroid lies within
/// `radius` of the elbow, deformed over rest.
fn elbow_area_kept(
    vertices: &[Vec2],
    triangles: &[[u32; 3]],
    w: &Weights,
    fore: u16,
    elbow: Vec2,
    angle: f32,
    radius: f32,
) -> f32 {
    let (s, c) = angle.sin_cos();
    let rotate = |p: Vec2| {
        let d = p - elbow;
        elbow + Vec2::new(c * d.x - s * d.y, s * d.x + c * d.y)
    };
    let deformed: Vec<Vec2> = vertices
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let wf = w.weight(i, fore);
            p * (1.0 - wf) + rotate(p) * wf
        })
        .collect();
    let area = |a: Vec2, b: Vec2, c: Vec2| 0.5 * (b - a).perp_dot(c - a);
    let (mut rest, mut after) = (0.0f64, 0.0f64);
    for t in triangles {
        let [a, b, c] = t.map(|i| i as usize);
        let centroid = (vertices[a] + vertices[b] + vertices[c]) / 3.0;
        if centroid.distance(elbow) <= radius {
            rest += f64::from(area(vertices[a], vertices[b], vertices[c]));
            after += f64::from(area(deformed[a], deformed[b], deformed[c]));
        }
    }
    (after / rest) as f32
}

/// The elbow scene: an arm bent 90 degrees, upper arm along +x, forearm along +y, 24 px
/// thick, with a rounded outer elbow.
fn bent_arm() -> (Mask, Skeleton, Vec2) {
    let elbow = Vec2::new(80.0, 40.0);
    let mask = mask_from_fn(128, 128, |x, y| {
        let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        let upper = (10.0..80.0).contains(&p.x) && (28.0..52.0).contains(&p.y);
        let fore = (68.0..92.0).contains(&p.x) && (40.0..118.0).contains(&p.y);
        upper || fore || p.distance(elbow) <= 12.0
    });
    let skel = Skeleton::new(vec![
        Bone::new("upper", Vec2::new(14.0, 40.0), elbow),
        Bone::new("fore", elbow, Vec2::new(80.0, 114.0)).with_parent("upper"),
    ])
    .unwrap();
    (mask, skel, elbow)
}

both_targets! {
    fn pruned_propagation_matches_brute_force() {
        // A blob with a hole and a slot; vertices at pixel centres without triangles read
        // exactly their own pixel, so the brute force can use the per-bone fields directly.
        let mask = mask_from_fn(64, 64, |x, y| {
            let (dx, dy) = (x as f32 - 31.5, y as f32 - 31.5);
            let r2 = dx * dx + dy * dy;
            (36.0..=900.0).contains(&r2) && !(x == 31 && y > 36)
        });
        let mut vertices = Vec::new();
        for y in (1..64).step_by(3) {
            for x in (0..64).step_by(3) {
                if mask.is_opaque(x, y) {
                    vertices.push(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
                }
            }
        }
        let spots: [([f32; 2], [f32; 2], Option<f32>); 7] = [
            ([10.0, 30.0], [20.0, 20.0], None),
            ([40.0, 10.0], [40.0, 10.0], Some(6.0)),
            ([50.0, 40.0], [30.0, 55.0], Some(20.0)),
            ([28.0, 50.0], [28.0, 60.0], None),
            ([35.0, 50.0], [35.0, 60.0], Some(9.0)),
            ([5.0, 45.0], [15.0, 50.0], Some(30.0)),
            ([55.0, 20.0], [58.0, 30.0], None),
        ];
        // 40 bones as well: beyond 32, a pixel's settled-bone bits are shared (bit b % 32)
        // and the fast paths must read the slots.
        let opaque: Vec<Vec2> = (0..64 * 64)
            .map(|i| (i % 64, i / 64))
            .filter(|&(x, y)| mask.is_opaque(x, y))
            .map(|(x, y)| Vec2::new(x as f32 + 0.5, y as f32 + 0.5))
            .collect();
        let forty: Vec<Bone> = (0..40)
            .map(|i| {
                let p = opaque[(i * 977 + 5) % opaque.len()];
                Bone::new(format!("m{i}"), p, p + Vec2::new(1.0 + (i % 3) as f32, (i % 4) as f32))
            })
            .collect();
        for (mixed, many) in [(false, false), (true, false), (false, true)] {
            let bones: Vec<Bone> = if many {
                forty.clone()
            } else {
                spots
                    .iter()
                    .enumerate()
                    .map(|(i, &(h, t, s))| {
                        let b = Bone::new(format!("b{i}"), Vec2::from(h), Vec2::from(t));
                        match (mixed, s) {
                            (true, Some(s)) => b.with_smoothness(s),
                            _ => b,
                        }
                    })
                    .collect()
            };
            let skel = Skeleton::new(bones).unwrap();
            // 6: more than 5 slots, the 64-byte slot blocks.
            for k in [1usize, 2, 4, 6] {
                let options = WeightOptions::default().with_max_influences(k).with_smoothness(8.0);
                let w = compute_weights(&mask, &skel, &vertices, &[], &options).unwrap();
                assert_normalized(&w);
                let fields: Vec<_> = skel
                    .bones()
                    .iter()
                    .map(|b| distance_field(&mask, b.head, b.tail, Metric::Chamfer).unwrap())
                    .collect();
                let (mut ties, mut checked) = (0, 0);
                for (vi, v) in vertices.iter().enumerate() {
                    let (x, y) = (v.x as i64, v.y as i64);
                    let mut keys: Vec<(u16, f32)> = fields
                        .iter()
                        .zip(skel.bones())
                        .enumerate()
                        .map(|(b, (f, bone))| {
                            (b as u16, f.get(x, y).unwrap() / bone.smoothness.unwrap_or(8.0))
                        })
                        .filter(|e| e.1.is_finite())
                        .collect();
                    let min = keys.iter().map(|e| e.1).fold(f32::INFINITY, f32::min);
                    for e in &mut keys {
                        e.1 = (min - e.1).exp();
                    }
                    keys.sort_by(|a, b| b.1.total_cmp(&a.1));
                    // A tie at the K-th place may go either way.
                    if keys.len() > k && (keys[k - 1].1 - keys[k].1).abs() <= 1e-4 * keys[k - 1].1 {
                        ties += 1;
                        continue;
                    }
                    checked += 1;
                    // The module docs' rule: the K largest, without any below epsilon
                    // times the largest, normalized; those below epsilon dropped.
                    keys.truncate(k);
                    keys.retain(|e| e.1 >= 1e-4);
                    let total: f32 = keys.iter().map(|e| e.1).sum();
                    keys.retain(|e| e.1 / total >= 1e-4);
                    let kept: f32 = keys.iter().map(|e| e.1).sum();
                    for &(b, x) in &keys {
                        let expected = x / kept;
                        let got = w.weight(vi, b);
                        assert!(
                            (got - expected).abs() < 1e-3,
                            "mixed={mixed} many={many} k={k} vertex {vi} {v} bone {b}: {got} vs {expected}"
                        );
                    }
                }
                assert!(ties * 20 < checked, "{ties} ties, {checked} checked");
            }
        }
    }

    fn two_legs_one_pixel_apart_do_not_bleed() {
        let mask = two_legs();
        let skel = skeleton(&[
            ("body", [12.0, 16.0], [52.0, 16.0]),
            ("left", [20.0, 40.0], [20.0, 150.0]),
            ("right", [45.0, 40.0], [45.0, 150.0]),
        ]);
        let options = WeightOptions::default().with_smoothness(8.0);
        // The right leg's far half: rows 96..160, x 33..57.
        let far_right = |v: Vec2| v.x > 33.0 && v.y > 96.0;
        let (geo, smooth, straight) = bleed(&mask, &skel, 2, 1, options, &far_right);
        println!("two legs: left-leg bone on the right leg's far half: geodesic {geo:.2e}, smoothed {smooth:.2e}, straight line {straight:.3}");
        assert!(geo <= 0.01, "geodesic bleeds {geo}");
        assert!(smooth <= 0.01, "smoothed bleeds {smooth}");
        // The smoothed mode bleeds no more than the exponential rule (issue 4).
        assert!(smooth <= geo, "smoothed bleeds {smooth}, more than geodesic {geo}");
        assert!(straight >= 0.1, "straight line should bleed: {straight}");
    }

    fn u_shape_does_not_bleed() {
        let mask = u_shape();
        let skel = skeleton(&[
            ("left", [10.0, 5.0], [10.0, 60.0]),
            ("right", [31.0, 5.0], [31.0, 60.0]),
        ]);
        let far_right = |v: Vec2| v.x > 21.0 && v.y < 50.0;
        let (geo, smooth, straight) =
            bleed(&mask, &skel, 2, 0, WeightOptions::default(), &far_right);
        println!("U: left bone on the right arm's far half: geodesic {geo:.2e}, smoothed {smooth:.2e}, straight line {straight:.3}");
        assert!(geo <= 0.01, "geodesic bleeds {geo}");
        assert!(smooth <= 0.01, "smoothed bleeds {smooth}");
        // The smoothed mode bleeds no more than the exponential rule (issue 4).
        assert!(smooth <= geo, "smoothed bleeds {smooth}, more than geodesic {geo}");
        assert!(straight >= 0.2, "straight line should bleed: {straight}");
    }

    fn spiral_does_not_bleed() {
        let (mask, points) = spiral();
        let n = points.len();
        let outer_end = points[n - 1];
        let outer_dir = (points[n - 1] - points[n - 2]).normalize();
        let skel = Skeleton::new(vec![
            Bone::new("inner", points[0], points[1]),
            Bone::new("outer", outer_end - outer_dir * 24.0, outer_end - outer_dir * 2.0),
        ])
        .unwrap();
        // Arclength from the centre, measured geodesically; the inner quarter is the far
        // half of the inner branch.
        let from_centre = distance_field(&mask, points[0], points[0], Metric::Chamfer).unwrap();
        let total = from_centre.max_finite().unwrap();
        assert!(total > 300.0, "spiral too short: {total}");
        let inner_quarter = move |v: Vec2| {
            from_centre.get(v.x as i64, v.y as i64).is_some_and(|d| d < total / 4.0)
        };
        let (geo, smooth, straight) =
            bleed(&mask, &skel, 1, 1, WeightOptions::default(), &inner_quarter);
        println!("spiral: outer bone on the inner quarter: geodesic {geo:.2e}, smoothed {smooth:.2e}, straight line {straight:.3}");
        assert!(geo <= 0.01, "geodesic bleeds {geo}");
        assert!(smooth <= 0.01, "smoothed bleeds {smooth}");
        // The smoothed mode bleeds no more than the exponential rule (issue 4).
        assert!(smooth <= geo, "smoothed bleeds {smooth}, more than geodesic {geo}");
        assert!(straight >= 0.2, "straight line should bleed: {straight}");
    }

    fn vertex_lookup_never_jumps_a_gap() {
        // Two columns x 0..10 and 11..21 (column 10 transparent), joined far below.
        let mask = mask_from_fn(21, 200, |x, y| x != 10 || y >= 190);
        let skel = skeleton(&[("left", [5.0, 5.0], [5.0, 20.0]), ("right", [16.0, 5.0], [16.0, 20.0])]);
        // A boundary vertex of the left column that lies in the gap, 0.2 px from the right
        // column's pixels (the nearest opaque pixel is the right column's), with its
        // triangles on the left.
        let vertices = vec![
            Vec2::new(10.8, 40.0),
            Vec2::new(6.0, 36.0),
            Vec2::new(6.0, 44.0),
            Vec2::new(10.8, 48.0),
        ];
        let triangles = vec![[0, 1, 2], [0, 2, 3]];
        let options = WeightOptions::default().with_smoothness(4.0);
        let w = compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap();
        assert_normalized(&w);
        for v in [0, 3] {
            let right = w.weight(v, 1);
            assert!(right < 1e-3, "vertex {v} read the other column: right weight {right}");
        }
        assert!(w.unreachable_vertices().is_empty());
    }

    fn far_bones_normalize_exactly_in_log_space() {
        // Bones 2000 px of corridor away with smoothness 1: exp(-d/s) underflows to 0 for
        // every bone, yet the weights must still be a clean partition of unity.
        let mask = mask_from_fn(2100, 3, |_, _| true);
        let skel = Skeleton::new(vec![
            Bone::new("a", Vec2::new(1.0, 1.5), Vec2::new(2.0, 1.5)).with_smoothness(1.0),
            Bone::new("b", Vec2::new(3.0, 1.5), Vec2::new(4.0, 1.5)).with_smoothness(1.0),
        ])
        .unwrap();
        let vertices = vec![Vec2::new(2050.5, 1.5), Vec2::new(2090.5, 1.5)];
        let w = compute_weights(&mask, &skel, &vertices, &[], &WeightOptions::default()).unwrap();
        assert_normalized(&w);
        // a is 2 px further than b: w_a / w_b = e^-2.
        let (a, b) = (w.weight(0, 0), w.weight(0, 1));
        let ratio = a / b;
        assert!((ratio - (-2.0f32).exp()).abs() < 0.02, "{a} {b} ratio {ratio}");
    }

    fn unreachable_island_falls_back_and_is_listed() {
        // Two blobs; every bone is in the left one.
        let mask = mask_from_fn(60, 20, |x, _| !(25..35).contains(&x));
        let skel = skeleton(&[("a", [5.0, 10.0], [15.0, 10.0]), ("b", [20.0, 3.0], [20.0, 17.0])]);
        let (vertices, triangles) = grid_mesh(&mask, 2);
        let w = compute_weights(&mask, &skel, &vertices, &triangles, &WeightOptions::default()).unwrap();
        assert_normalized(&w);
        let expected: Vec<u32> = vertices
            .iter()
            .enumerate()
            .filter(|(_, v)| v.x > 30.0)
            .map(|(i, _)| i as u32)
            .collect();
        assert!(!expected.is_empty());
        assert_eq!(w.unreachable_vertices(), expected.as_slice());
        assert_eq!(w.unreachable_islands().len(), 1);
        assert_eq!(w.unreachable_islands()[0], expected);
        // Straight-line fallback: the island's vertices nearest b lean to b.
        let v = vertices.iter().position(|v| v.x > 30.0).unwrap();
        assert!(w.weight(v, 1) > w.weight(v, 0));
    }

    fn allowed_bones_restrict_influence() {
        let mask = mask_from_fn(40, 40, |_, _| true);
        let skel = skeleton(&[("a", [5.0, 5.0], [5.0, 35.0]), ("b", [20.0, 5.0], [20.0, 35.0]), ("c", [35.0, 5.0], [35.0, 35.0])]);
        let (vertices, triangles) = grid_mesh(&mask, 3);
        let options = WeightOptions::default().with_allowed_bones(Some(vec![0, 2]));
        let w = compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap();
        assert_normalized(&w);
        for v in 0..vertices.len() {
            assert_eq!(w.weight(v, 1), 0.0, "vertex {v} uses a disallowed bone");
        }
        let e = compute_weights(&mask, &skel, &vertices, &triangles, &WeightOptions::default().with_allowed_bones(Some(vec![]))).unwrap_err();
        assert_eq!(e, WeightError::NoBones);
        let e = compute_weights(&mask, &skel, &vertices, &triangles, &WeightOptions::default().with_allowed_bones(Some(vec![3]))).unwrap_err();
        assert_eq!(e.to_string(), "weight option allowed_bones bone index 3 is out of range (the skeleton has 3)");
    }

    fn options_and_inputs_are_validated() {
        let mask = mask_from_fn(10, 10, |_, _| true);
        let skel = skeleton(&[("a", [2.0, 2.0], [8.0, 8.0])]);
        let v = [Vec2::new(5.0, 5.0)];
        let run = |o: WeightOptions| compute_weights(&mask, &skel, &v, &[], &o).unwrap_err().to_string();
        assert_eq!(run(WeightOptions::default().with_max_influences(0)), "weight option influences must be 1 to 8, got 0");
        assert_eq!(run(WeightOptions::default().with_max_influences(MAX_INFLUENCES + 1)), "weight option influences must be 1 to 8, got 9");
        assert_eq!(run(WeightOptions::default().with_smoothness(0.0)), "weight option smoothness must be above 0 and at most 1e6 px, got 0");
        assert_eq!(run(WeightOptions::default().with_smoothness(2e6)), "weight option smoothness must be above 0 and at most 1e6 px, got 2000000");
        assert_eq!(run(WeightOptions::default().with_epsilon(0.5)), "weight option epsilon must be at least 0 and below 0.5, got 0.5");
        assert_eq!(run(WeightOptions::default().with_smoothing(f32::NAN)), "weight option smoothing must be above 0 and at most 1e6, got NaN");
        // Past 1e6 the smoothed solve has converged, and past about 1e8 f32 breaks down
        // (it fell back to the unsmoothed weights without saying so).
        assert_eq!(run(WeightOptions::default().with_smoothing(1.0e7)), "weight option smoothing must be above 0 and at most 1e6, got 10000000");
        assert_eq!(run(WeightOptions::default().with_smoothing(f32::MAX)).split(", got").next(), Some("weight option smoothing must be above 0 and at most 1e6"));
        assert!(compute_weights(&mask, &skel, &v, &[], &WeightOptions::default().with_smoothing(MAX_SMOOTHING)).is_ok());
        let e = compute_weights(&mask, &skel, &[Vec2::new(f32::NAN, 0.0)], &[], &WeightOptions::default()).unwrap_err();
        assert_eq!(e.to_string(), "vertex 0 has a non-finite position");
        let e = compute_weights(&mask, &skel, &v, &[[0, 0, 1]], &WeightOptions::default()).unwrap_err();
        assert_eq!(e.to_string(), "triangle 0 refers to a vertex that does not exist");
        let d = WeightOptions::default();
        assert_eq!((d.smoothness, d.max_influences, d.epsilon, d.metric, d.mode), (16.0, 4, 1e-4, Metric::Chamfer, WeightMode::Geodesic));
    }

    fn manhattan_metric_weights_are_normalized_and_do_not_bleed() {
        let mask = two_legs();
        let skel = skeleton(&[("left", [20.0, 40.0], [20.0, 150.0]), ("right", [45.0, 40.0], [45.0, 150.0])]);
        let (vertices, triangles) = grid_mesh(&mask, 3);
        let options = WeightOptions::default().with_metric(Metric::Manhattan).with_smoothness(8.0);
        let w = compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap();
        assert_normalized(&w);
        let (m, _) = max_weight_where(&w, &vertices, 0, |v| v.x > 33.0 && v.y > 96.0);
        assert!(m <= 0.01, "{m}");
    }

    fn brush_edits_keep_sums_at_one() {
        let mask = mask_from_fn(40, 40, |_, _| true);
        let skel = skeleton(&[("a", [5.0, 20.0], [15.0, 20.0]), ("b", [25.0, 20.0], [35.0, 20.0]), ("c", [20.0, 2.0], [20.0, 8.0])]);
        let (vertices, triangles) = grid_mesh(&mask, 2);
        let options = WeightOptions::default().with_max_influences(2);
        let original = compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap();
        let brush = Brush { centre: Vec2::new(20.5, 20.5), radius: 6.0, strength: 1.0, falloff: Falloff::Constant };
        let inside: Vec<usize> = (0..vertices.len()).filter(|&i| vertices[i].distance(brush.centre) <= 6.0).collect();
        assert!(inside.len() > 10);

        let mut w = original.clone();
        let changed = w.apply_brush(&vertices, &triangles, 0, BrushOp::Set(0.9), &brush, &[]).unwrap();
        assert_eq!(changed, inside.len());
        assert_normalized(&w);
        for &i in &inside {
            assert!((w.weight(i, 0) - 0.9).abs() < 1e-5, "{}", w.weight(i, 0));
        }
        let outside = (0..vertices.len()).find(|i| !inside.contains(i)).unwrap();
        assert_eq!(w.influences(outside).collect::<Vec<_>>(), original.influences(outside).collect::<Vec<_>>());

        // Add a bone that was not among a vertex's K=2: it replaces the lightest.
        let mut w = original.clone();
        let half = Brush { strength: 0.3, ..brush };
        w.apply_brush(&vertices, &triangles, 2, BrushOp::Add, &half, &[]).unwrap();
        assert_normalized(&w);
        for &i in &inside {
            let before = original.weight(i, 2);
            assert!((w.weight(i, 2) - (before + 0.3).min(1.0)).abs() < 1e-5);
        }

        // Subtract down to zero removes the bone; the others fill in.
        let mut w = original.clone();
        w.apply_brush(&vertices, &triangles, 0, BrushOp::Subtract, &brush, &[]).unwrap();
        assert_normalized(&w);
        for &i in &inside {
            assert_eq!(w.weight(i, 0), 0.0);
        }

        // Smooth moves a weight toward its neighbours' mean and keeps sums.
        let mut w = original.clone();
        w.apply_brush(&vertices, &triangles, 0, BrushOp::Set(1.0), &Brush { radius: 1.0, ..brush }, &[]).unwrap();
        let spiky = w.clone();
        w.apply_brush(&vertices, &triangles, 0, BrushOp::Smooth, &Brush { strength: 0.5, falloff: Falloff::Smooth, ..brush }, &[]).unwrap();
        assert_normalized(&w);
        let centre = (0..vertices.len()).min_by(|&a, &b| vertices[a].distance(brush.centre).total_cmp(&vertices[b].distance(brush.centre))).unwrap();
        assert_eq!(spiky.weight(centre, 0), 1.0);
        assert!(w.weight(centre, 0) < 0.99, "{}", w.weight(centre, 0));

        // Locked bones keep their weights exactly through an edit.
        let mut w = original.clone();
        let locked_before: Vec<f32> = inside.iter().map(|&i| w.weight(i, 1)).collect();
        w.apply_brush(&vertices, &triangles, 0, BrushOp::Add, &half, &[1]).unwrap();
        assert_normalized(&w);
        for (&i, &b) in inside.iter().zip(&locked_before) {
            assert!((w.weight(i, 1) - b).abs() < 1e-6, "locked bone changed at {i}");
        }

        // Bad brushes are typed errors.
        let e = w.apply_brush(&vertices, &triangles, 9, BrushOp::Add, &brush, &[]).unwrap_err();
        assert_eq!(e, WeightError::UnknownBone { bone: 9 });
        let e = w.apply_brush(&vertices, &triangles, 0, BrushOp::Add, &Brush { radius: 0.0, ..brush }, &[]).unwrap_err();
        assert!(matches!(e, WeightError::BadBrush { .. }), "{e}");
        let e = w.apply_brush(&vertices, &triangles, 0, BrushOp::Set(1.5), &brush, &[]).unwrap_err();
        assert_eq!(e.to_string(), "bad brush: set value must be 0 to 1, got 1.5");
    }

    fn locked_bones_keep_their_weights_when_others_are_recomputed() {
        let mask = mask_from_fn(60, 30, |_, _| true);
        let before = skeleton(&[("a", [5.0, 15.0], [20.0, 15.0]), ("b", [25.0, 15.0], [35.0, 15.0]), ("c", [40.0, 15.0], [55.0, 15.0])]);
        let (vertices, triangles) = grid_mesh(&mask, 3);
        let options = WeightOptions::default();
        let mut previous = compute_weights(&mask, &before, &vertices, &triangles, &options).unwrap();
        // Hand-edit bone b, then move bones a and c and recompute with b locked.
        let brush = Brush { centre: Vec2::new(30.0, 15.0), radius: 8.0, strength: 0.5, falloff: Falloff::Linear };
        previous.apply_brush(&vertices, &triangles, 1, BrushOp::Add, &brush, &[]).unwrap();
        let after = skeleton(&[("a", [2.0, 5.0], [10.0, 25.0]), ("b", [25.0, 15.0], [35.0, 15.0]), ("c", [50.0, 5.0], [58.0, 25.0])]);
        let w = recompute_with_locks(&mask, &after, &vertices, &triangles, &options, &previous, &[1]).unwrap();
        assert_normalized(&w);
        let fresh = compute_weights(&mask, &after, &vertices, &triangles, &options).unwrap();
        let mut differs = 0;
        for v in 0..vertices.len() {
            assert!((w.weight(v, 1) - previous.weight(v, 1)).abs() < 1e-6, "vertex {v}: locked weight changed");
            let (a, c) = (w.weight(v, 0), w.weight(v, 2));
            if (a - fresh.weight(v, 0)).abs() > 1e-3 {
                differs += 1;
            }
            // Unlocked bones share the rest in the fresh proportion (a : c).
            let (fa, fc) = (fresh.weight(v, 0), fresh.weight(v, 2));
            if a > 1e-3 && c > 1e-3 && fa > 1e-3 && fc > 1e-3 {
                assert!(((a / c) / (fa / fc) - 1.0).abs() < 0.05, "vertex {v}: {a}/{c} vs fresh {fa}/{fc}");
            }
        }
        assert!(differs > 0, "the lock had no visible effect");
        let e = recompute_with_locks(&mask, &after, &vertices[1..], &triangles[..0], &options, &previous, &[1]).unwrap_err();
        assert!(matches!(e, WeightError::LockMismatch { .. }), "{e}");
    }

    fn real_sprites_with_hand_placed_bones() {
        let sprites: [(&str, &[u8], &str); 8] = [
            ("t-rex", include_bytes!("fixtures/t-rex.png"), include_str!("skeletons/t-rex.json")),
            ("cat", include_bytes!("fixtures/cat.png"), include_str!("skeletons/cat.json")),
            ("crab", include_bytes!("fixtures/crab.png"), include_str!("skeletons/crab.json")),
            ("dancer", include_bytes!("fixtures/dancer.png"), include_str!("skeletons/dancer.json")),
            ("fencer", include_bytes!("fixtures/fencer.png"), include_str!("skeletons/fencer.json")),
            ("flamingo", include_bytes!("fixtures/flamingo.png"), include_str!("skeletons/flamingo.json")),
            ("horse", include_bytes!("fixtures/horse.png"), include_str!("skeletons/horse.json")),
            ("lizard", include_bytes!("fixtures/lizard.png"), include_str!("skeletons/lizard.json")),
        ];
        for (name, png, json) in sprites {
            let mask = Mask::from_png(png, DEFAULT_THRESHOLD).unwrap();
            let skel = Skeleton::from_json(json).unwrap();
            let (vertices, triangles) = grid_mesh(&mask, 4);
            assert!(vertices.len() > 300, "{name}: {} vertices", vertices.len());
            let w = compute_weights(&mask, &skel, &vertices, &triangles, &WeightOptions::default()).unwrap();
            assert_normalized(&w);
            assert!(w.unreachable_vertices().is_empty(), "{name}: unreachable {:?}", w.unreachable_islands());
            // Every bone moves something.
            for b in 0..skel.len() as u16 {
                let max = (0..vertices.len()).map(|v| w.weight(v, b)).fold(0.0, f32::max);
                assert!(max > 0.5, "{name}: bone {} peaks at {max}", skel.bone(b as usize).unwrap().name);
            }
            if name == "t-rex" {
                let tail = skel.index_of("tail").unwrap() as u16;
                let feet = |v: Vec2| v.y >= 222.0;
                let (on_feet, n) = max_weight_where(&w, &vertices, tail, feet);
                println!("t-rex: tail bone on the feet (y >= 222, {n} vertices): {on_feet:.2e}");
                assert!(n > 10);
                assert!(on_feet < 0.01, "tail moves the feet: {on_feet}");
                let smooth = compute_weights(&mask, &skel, &vertices, &triangles, &WeightOptions::default().with_mode(WeightMode::Smoothed)).unwrap();
                assert_normalized(&smooth);
                let (s, _) = max_weight_where(&smooth, &vertices, tail, feet);
                println!("t-rex: smoothed, tail on the feet: {s:.2e}");
                assert!(s < 0.01, "smoothed tail moves the feet: {s}");
            }
        }
    }

    fn elbow_area_kept_under_linear_blend_skinning() {
        let (mask, skel, elbow) = bent_arm();
        let (vertices, triangles) = grid_mesh(&mask, 2);
        let geo = compute_weights(&mask, &skel, &vertices, &triangles, &WeightOptions::default()).unwrap();
        let smooth = compute_weights(&mask, &skel, &vertices, &triangles, &WeightOptions::default().with_mode(WeightMode::Smoothed)).unwrap();
        assert_normalized(&geo);
        assert_normalized(&smooth);
        let radius = 24.0;
        let mut results = Vec::new();
        for (label, angle) in [("straighten 90", -90f32), ("bend 45 more", 45.0), ("straighten 45", -45.0)] {
            let a = angle.to_radians();
            let e = elbow_area_kept(&vertices, &triangles, &geo, 1, elbow, a, radius);
            let s = elbow_area_kept(&vertices, &triangles, &smooth, 1, elbow, a, radius);
            println!("elbow ({label}): area kept within {radius} px: exponential {e:.3}, smoothed {s:.3}");
            results.push((e, s));
        }
        let (e, s) = results[0];
        assert!(e > 0.3 && e < 1.2, "{e}");
        assert!(s >= e, "smoothed {s} should keep at least the exponential rule's {e}");
        assert!(s >= 0.85, "smoothed keeps only {s} of the elbow area");
        for &(e, s) in &results[1..] {
            assert!(s >= e - 0.01, "smoothed {s} vs exponential {e}");
        }
    }
}

both_targets! {
    fn moving_one_of_more_than_32_bones_equals_a_full_recompute() {
        // Beyond 32 bones a pixel's settled bits are shared by several bones (bit b % 32):
        // the fast paths must then read the slots. 40 short bones over the t-rex; bones 3
        // and 35 share a bit.
        use sprite_rig::weights::compute_weights_cached;
        let mask = Mask::from_png(include_bytes!("fixtures/t-rex.png"), DEFAULT_THRESHOLD).unwrap();
        let mut opaque = Vec::new();
        for y in 0..mask.height() as i64 {
            for x in 0..mask.width() as i64 {
                if mask.is_opaque(x, y) {
                    opaque.push(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
                }
            }
        }
        let bones: Vec<Bone> = (0..40)
            .map(|i| {
                let p = opaque[(i * 7919 + 13) % opaque.len()];
                // Lengths differ, so no two bones are translates of each other: with
                // equal distances at the `K`-th place, which bone is kept depends on the
                // order the labels arrive in (both are right).
                Bone::new(format!("p{i}"), p, p + Vec2::new(3.0 + (i % 7) as f32, 1.0 + (i % 5) as f32))
            })
            .collect();
        let mut skel = Skeleton::new(bones).unwrap();
        let (vertices, triangles) = grid_mesh(&mask, 4);
        let options = WeightOptions::default().with_smoothness(10.0);
        let (first, cache) = compute_weights_cached(&mask, &skel, &vertices, &triangles, &options).unwrap();
        assert_eq!(first, compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap());
        let mut cache = cache.expect("uniform geodesic weights keep a cache");
        for (step, &(b, shift)) in [(3usize, Vec2::new(9.0, -6.0)), (35, Vec2::new(-8.0, 5.0)), (3, Vec2::new(-9.0, 6.0))].iter().enumerate() {
            let mut bones = skel.bones().to_vec();
            bones[b].head += shift;
            bones[b].tail += shift;
            let (head, tail) = (bones[b].head, bones[b].tail);
            skel = Skeleton::new(bones).unwrap();
            let fast = cache.move_bone(b as u16, head, tail).unwrap();
            assert_normalized(&fast);
            let full = compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap();
            let worst = largest_difference(&fast, &full, skel.len());
            assert!(worst < 1e-5, "move {step}: incremental differs from full by {worst}");
        }
    }
}

both_targets! {
    fn moving_one_bone_through_the_cache_equals_a_full_recompute() {
        use sprite_rig::weights::compute_weights_cached;
        for (name, png, json) in [
            ("t-rex", &include_bytes!("fixtures/t-rex.png")[..], include_str!("skeletons/t-rex.json")),
            ("crab", &include_bytes!("fixtures/crab.png")[..], include_str!("skeletons/crab.json")),
        ] {
            let mask = Mask::from_png(png, DEFAULT_THRESHOLD).unwrap();
            // One smoothness for every bone (the incremental path's condition).
            let uniform = |skel: &Skeleton| {
                Skeleton::new(skel.bones().iter().map(|b| { let mut b = b.clone(); b.smoothness = None; b }).collect()).unwrap()
            };
            let (vertices, triangles) = grid_mesh(&mask, 4);
            // K = 6 too: more than 5 slots per pixel, the 64-byte slot blocks.
            for k in [4usize, 6] {
                let mut skel = uniform(&Skeleton::from_json(json).unwrap());
                let options = WeightOptions::default().with_max_influences(k);
                let (first, cache) = compute_weights_cached(&mask, &skel, &vertices, &triangles, &options).unwrap();
                assert_eq!(first, compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap());
                let mut cache = cache.expect("uniform geodesic weights keep a cache");
                // Move bone 1, then bone 2, then bone 1 back: each time equal to a full run.
                let original = skel.bones()[1].clone();
                let moves = [(1usize, Vec2::new(12.0, -9.0)), (2, Vec2::new(-7.0, 11.0)), (1, Vec2::ZERO)];
                for (step, &(b, shift)) in moves.iter().enumerate() {
                    let bone = if shift == Vec2::ZERO { original.clone() } else { skel.bones()[b].clone() };
                    let (head, tail) = if shift == Vec2::ZERO { (bone.head, bone.tail) } else { (bone.head + shift, bone.tail + shift) };
                    let mut bones = skel.bones().to_vec();
                    bones[b].head = head;
                    bones[b].tail = tail;
                    skel = Skeleton::new(bones).unwrap();
                    let fast = cache.move_bone(b as u16, head, tail).unwrap();
                    assert_normalized(&fast);
                    let full = compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap();
                    let worst = largest_difference(&fast, &full, skel.len());
                    assert!(worst < 1e-5, "{name} K = {k} move {step}: incremental differs from full by {worst}");
                }
            }
        }
    }

    fn the_weight_cache_refuses_bad_moves_and_is_absent_where_it_cannot_apply() {
        use sprite_rig::weights::compute_weights_cached;
        let mask = two_legs();
        let skel = skeleton(&[("a", [5.0, 5.0], [5.0, 20.0]), ("b", [15.0, 5.0], [15.0, 20.0])]);
        let (vertices, triangles) = grid_mesh(&mask, 2);
        let (w, cache) = compute_weights_cached(&mask, &skel, &vertices, &triangles, &WeightOptions::default()).unwrap();
        let mut cache = cache.unwrap();
        assert!(matches!(cache.move_bone(2, Vec2::ZERO, Vec2::ONE), Err(WeightError::UnknownBone { bone: 2 })));
        assert!(matches!(cache.move_bone(0, Vec2::NAN, Vec2::ONE), Err(WeightError::BadOption { .. })));
        // Still the weights it had: moving a bone to where it is changes nothing.
        let again = cache.move_bone(0, Vec2::new(5.0, 5.0), Vec2::new(5.0, 20.0)).unwrap();
        assert_eq!(again, w);
        let smoothed = WeightOptions::default().with_mode(WeightMode::Smoothed);
        assert!(compute_weights_cached(&mask, &skel, &vertices, &triangles, &smoothed).unwrap().1.is_none());
        let straight = WeightOptions::default().with_metric(Metric::StraightLine);
        assert!(compute_weights_cached(&mask, &skel, &vertices, &triangles, &straight).unwrap().1.is_none());
    }
}
