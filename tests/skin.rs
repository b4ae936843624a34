//! Skinning kernels: SIMD and scalar agree, single-bone motion is rigid in both modes,
//! dual-complex keeps a bent joint's area where linear blending loses it, and bad input is a
//! typed error. Runs natively and on wasm32 (where `skin` takes the SIMD path).

use glam::{Affine2, Vec2};
use sprite_rig::both_targets;
use sprite_rig::skin::{
    skin, skin_linear_scalar, Influences, SkinError, SkinLayout, SkinMatrices, SkinMode, Skinner,
};
use std::f32::consts::{FRAC_PI_2, PI};

/// Small fixed-seed generator (xorshift32), so the same data runs on both targets.
struct Rng(u32);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 as f32) / (u32::MAX as f32)
    }
}

fn rotation_about(pivot: Vec2, angle: f32) -> Affine2 {
    Affine2::from_translation(pivot)
        * Affine2::from_angle(angle)
        * Affine2::from_translation(-pivot)
}

/// A `cols x rows` grid of vertices over `[0, len] x [-half, half]`, and its quads' triangles.
fn arm_grid(len: f32, half: f32, cols: usize, rows: usize) -> (Vec<f32>, Vec<[usize; 3]>) {
    let mut positions = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            positions.push(len * c as f32 / (cols - 1) as f32);
            positions.push(-half + 2.0 * half * r as f32 / (rows - 1) as f32);
        }
    }
    let mut triangles = Vec::new();
    for r in 0..rows - 1 {
        for c in 0..cols - 1 {
            let i = r * cols + c;
            triangles.push([i, i + 1, i + cols + 1]);
            triangles.push([i, i + cols + 1, i + cols]);
        }
    }
    (positions, triangles)
}

fn area(positions: &[f32], triangles: &[[usize; 3]]) -> f32 {
    let p = |i: usize| Vec2::new(positions[2 * i], positions[2 * i + 1]);
    triangles
        .iter()
        .map(|t| (p(t[1]) - p(t[0])).perp_dot(p(t[2]) - p(t[0])).abs() * 0.5)
        .sum()
}

/// A random scene: `bones_n` scaled and rotated transforms, `verts` vertices in a 1024 px
/// square, `k` normalized influences per vertex over bones below `bones_n`.
fn random_scene(
    seed: u32,
    bones_n: usize,
    verts: usize,
    k: usize,
) -> (Vec<Affine2>, Vec<f32>, Vec<u16>, Vec<f32>) {
    let mut rng = Rng(seed);
    let transforms = (0..bones_n)
        .map(|_| {
            Affine2::from_scale_angle_translation(
                Vec2::new(0.5 + rng.next(), 0.5 + rng.next()),
                rng.next() * 2.0 * PI,
                Vec2::new(rng.next() * 512.0 - 256.0, rng.next() * 512.0 - 256.0),
            )
        })
        .collect();
    let rest = (0..verts * 2).map(|_| rng.next() * 1024.0).collect();
    let mut bones = Vec::new();
    let mut values = Vec::new();
    for _ in 0..verts {
        let w: Vec<f32> = (0..k).map(|_| rng.next()).collect();
        let sum: f32 = w.iter().sum();
        for wi in w {
            bones.push(((rng.next() * bones_n as f32) as usize % bones_n) as u16);
            values.push(wi / sum);
        }
    }
    (transforms, rest, bones, values)
}

/// Index and values of the first float whose bits differ, if any.
fn first_bit_difference(a: &[f32], b: &[f32]) -> Option<(usize, f32, f32)> {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .enumerate()
        .find(|(_, (x, y))| x.to_bits() != y.to_bits())
        .map(|(i, (&x, &y))| (i, x, y))
}

both_targets! {
    fn the_wasm_build_takes_the_simd_path() {
        assert_eq!(sprite_rig::skin::SIMD, cfg!(target_arch = "wasm32"));
    }

    fn simd_and_scalar_agree_within_1e4_px() {
        let (bones_n, verts, k) = (12usize, 1000usize, 4usize);
        let (transforms, rest, bones, values) = random_scene(0x1234_5678, bones_n, verts, k);
        let matrices = SkinMatrices::new(&transforms).unwrap();
        let influences = Influences::new(k, &bones, &values, bones_n).unwrap();
        let mut fast = vec![0.0; verts * 2];
        let mut scalar = vec![0.0; verts * 2];
        skin(SkinMode::Linear, &rest, &influences, &matrices, &mut fast).unwrap();
        skin_linear_scalar(&rest, &influences, &matrices, &mut scalar).unwrap();
        let worst = fast.iter().zip(&scalar).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst <= 1e-4, "max difference {worst} px");
    }

    fn one_bone_moves_its_vertices_rigidly_in_both_modes() {
        let pivot = Vec2::new(40.0, 30.0);
        let turn = rotation_about(pivot, 60f32.to_radians());
        let matrices = SkinMatrices::new(&[Affine2::IDENTITY, turn]).unwrap();
        let rest = [50.0, 30.0, 40.0, 80.0, 0.0, 0.0, 10.0, 5.0];
        // Vertices 0 and 1 belong to bone 1 only; 2 and 3 to bone 0 only.
        let bones = [1, 0, 1, 0, 0, 1, 0, 1];
        let values = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
        let influences = Influences::new(2, &bones, &values, 2).unwrap();
        for mode in [SkinMode::Linear, SkinMode::DualComplex] {
            let mut out = [0.0; 8];
            skin(mode, &rest, &influences, &matrices, &mut out).unwrap();
            for v in 0..2 {
                let expected = turn.transform_point2(Vec2::new(rest[2 * v], rest[2 * v + 1]));
                assert!(Vec2::new(out[2 * v], out[2 * v + 1]).distance(expected) < 0.01, "{mode:?} vertex {v}");
            }
            assert_eq!(&out[4..], &rest[4..], "{mode:?}: zero-weight vertices stay put");
        }
    }

    fn dual_complex_reproduces_a_single_scaled_bone_exactly() {
        let head = Vec2::new(10.0, 20.0);
        let m = Affine2::from_translation(head)
            * Affine2::from_scale_angle_translation(Vec2::new(2.0, 0.5), 0.7, Vec2::ZERO)
            * Affine2::from_translation(-head);
        let matrices = SkinMatrices::new(&[m]).unwrap();
        let rest = [13.0, 27.0, -5.0, 4.0];
        let influences = Influences::new(1, &[0, 0], &[1.0, 1.0], 1).unwrap();
        let mut out = [0.0; 4];
        skin(SkinMode::DualComplex, &rest, &influences, &matrices, &mut out).unwrap();
        for v in 0..2 {
            let expected = m.transform_point2(Vec2::new(rest[2 * v], rest[2 * v + 1]));
            assert!(Vec2::new(out[2 * v], out[2 * v + 1]).distance(expected) < 1e-3, "vertex {v}: {out:?}");
        }
    }

    fn dual_complex_keeps_a_half_turn_joint_from_collapsing() {
        // 50/50 between a bone at rest and one turned 180 degrees about the joint (0, 0):
        // linear blending sends a point 10 px from the joint to the joint itself.
        let matrices = SkinMatrices::new(&[Affine2::IDENTITY, Affine2::from_angle(PI)]).unwrap();
        let rest = [10.0, 0.0];
        let influences = Influences::new(2, &[0, 1], &[0.5, 0.5], 2).unwrap();
        let mut lbs = [0.0; 2];
        let mut dcs = [0.0; 2];
        skin(SkinMode::Linear, &rest, &influences, &matrices, &mut lbs).unwrap();
        skin(SkinMode::DualComplex, &rest, &influences, &matrices, &mut dcs).unwrap();
        assert!(Vec2::from(lbs).length() < 1e-4, "linear collapses: {lbs:?}");
        assert!((Vec2::from(dcs).length() - 10.0).abs() < 1e-3, "dual-complex keeps the radius: {dcs:?}");
    }

    fn elbow_area_dual_complex_beats_linear_blend() {
        // An arm along x, elbow at x = 50, the forearm bent 90 degrees; weights ramp from the
        // upper arm to the forearm over 20 px around the elbow.
        let (rest, triangles) = arm_grid(100.0, 8.0, 51, 9);
        let elbow = Vec2::new(50.0, 0.0);
        let matrices = SkinMatrices::new(&[Affine2::IDENTITY, rotation_about(elbow, FRAC_PI_2)]).unwrap();
        let mut bones = Vec::new();
        let mut values = Vec::new();
        for p in rest.chunks_exact(2) {
            let t = ((p[0] - 40.0) / 20.0).clamp(0.0, 1.0);
            bones.extend([0u16, 1]);
            values.extend([1.0 - t, t]);
        }
        let influences = Influences::new(2, &bones, &values, 2).unwrap();
        // Area of the triangles near the elbow (rest x in 30..70).
        let near: Vec<[usize; 3]> = triangles
            .iter()
            .copied()
            .filter(|t| t.iter().all(|&i| (30.0..=70.0).contains(&rest[2 * i])))
            .collect();
        let rest_area = area(&rest, &near);
        let mut kept = Vec::new();
        for mode in [SkinMode::Linear, SkinMode::DualComplex] {
            let mut out = vec![0.0; rest.len()];
            skin(mode, &rest, &influences, &matrices, &mut out).unwrap();
            kept.push(area(&out, &near) / rest_area);
        }
        let (linear, dual) = (kept[0], kept[1]);
        println!("elbow area kept: linear {linear:.3}, dual-complex {dual:.3}");
        assert!(dual > 0.97, "dual-complex keeps {dual:.3} of the elbow area");
        assert!(linear < dual - 0.03, "linear {linear:.3} should lose area against dual {dual:.3}");
    }

    fn bad_input_is_a_typed_error_and_leaves_output_untouched() {
        let matrices = SkinMatrices::new(&[Affine2::IDENTITY]).unwrap();
        let err = Influences::new(0, &[], &[], 1).unwrap_err();
        assert_eq!(err.to_string(), "influences per vertex must be 1 to 8, got 0");
        let err = Influences::new(2, &[0, 0, 0], &[1.0, 0.0, 1.0], 1).unwrap_err();
        assert_eq!(err.to_string(), "influence arrays do not fit: 3 bone indices and 3 weights for 2 per vertex");
        let err = Influences::new(1, &[0, 3], &[1.0, 1.0], 1).unwrap_err();
        assert_eq!(err, SkinError::BoneOutOfRange { vertex: 1, bone: 3, bones: 1 });
        assert_eq!(err.to_string(), "vertex 1 is influenced by bone 3, but there are only 1 bones");
        let err = Influences::new(1, &[0], &[f32::NAN], 1).unwrap_err();
        assert!(matches!(err, SkinError::BadWeight { vertex: 0, .. }));
        let err = Influences::new(1, &[0], &[-0.5], 1).unwrap_err();
        assert_eq!(err.to_string(), "vertex 0 has weight -0.5; weights must be finite and >= 0");
        let mut bad = Affine2::IDENTITY;
        bad.translation.x = f32::INFINITY;
        assert_eq!(SkinMatrices::new(&[Affine2::IDENTITY, bad]).unwrap_err(), SkinError::NonFiniteMatrix { bone: 1 });

        let influences = Influences::new(1, &[0, 0], &[1.0, 1.0], 1).unwrap();
        let mut out = [7.0; 4];
        let err = skin(SkinMode::Linear, &[0.0; 3], &influences, &matrices, &mut out).unwrap_err();
        assert_eq!(err.to_string(), "position array has 3 floats, expected 4 (2 per vertex)");
        assert_eq!(out, [7.0; 4]);
        // Influences validated for 2 bones, skinned with 1.
        let two = Influences::new(1, &[0, 1], &[1.0, 1.0], 2).unwrap();
        let err = skin(SkinMode::DualComplex, &[0.0; 4], &two, &matrices, &mut out).unwrap_err();
        assert_eq!(err, SkinError::BoneOutOfRange { vertex: 1, bone: 1, bones: 1 });
        assert_eq!(out, [7.0; 4]);
    }

    fn layout_skins_bitwise_as_skin_and_as_the_scalar_path_for_every_k() {
        for k in 1..=8 {
            // 1001 vertices: an odd count, so no kernel may assume pairs.
            let (transforms, rest, bones, values) = random_scene(0x9e37_79b9 + k as u32, 32, 1001, k);
            let matrices = SkinMatrices::new(&transforms).unwrap();
            let influences = Influences::new(k, &bones, &values, 32).unwrap();
            let layout = SkinLayout::new(&rest, &influences).unwrap();
            assert_eq!(layout.vertex_count(), 1001);
            assert_eq!(layout.rest(), &rest[..]);
            assert_eq!(layout.influences().k(), k);
            let n = rest.len();
            let (mut fast, mut direct, mut scalar) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            layout.skin(SkinMode::Linear, &matrices, &mut fast).unwrap();
            skin(SkinMode::Linear, &rest, &influences, &matrices, &mut direct).unwrap();
            layout.skin_linear_scalar(&matrices, &mut scalar).unwrap();
            assert_eq!(first_bit_difference(&fast, &direct), None, "k = {k}: layout vs skin");
            assert_eq!(first_bit_difference(&fast, &scalar), None, "k = {k}: layout vs scalar");
            assert!(fast.iter().zip(&rest).any(|(a, b)| (a - b).abs() > 1.0), "k = {k}: the pose moved nothing");
            let (mut dual_layout, mut dual_direct) = (vec![0.0; n], vec![0.0; n]);
            layout.skin(SkinMode::DualComplex, &matrices, &mut dual_layout).unwrap();
            skin(SkinMode::DualComplex, &rest, &influences, &matrices, &mut dual_direct).unwrap();
            assert_eq!(first_bit_difference(&dual_layout, &dual_direct), None, "k = {k}: dual-complex");
        }
    }

    fn skin_and_the_scalar_path_agree_bitwise() {
        let (transforms, rest, bones, values) = random_scene(0x0bad_cafe, 12, 777, 4);
        let matrices = SkinMatrices::new(&transforms).unwrap();
        let influences = Influences::new(4, &bones, &values, 12).unwrap();
        let (mut fast, mut scalar) = (vec![0.0; rest.len()], vec![0.0; rest.len()]);
        skin(SkinMode::Linear, &rest, &influences, &matrices, &mut fast).unwrap();
        skin_linear_scalar(&rest, &influences, &matrices, &mut scalar).unwrap();
        assert_eq!(first_bit_difference(&fast, &scalar), None);
    }

    fn layout_and_skinner_with_bones_past_2048_skin_as_the_scalar_path() {
        // Bone 2048 and up had no 16-bit byte offset in an earlier layout; the skinner's
        // records hold full addresses.
        let (mut transforms, rest, mut bones, values) = random_scene(0x5eed, 8, 300, 4);
        let far = Affine2::from_angle_translation(1.0, Vec2::new(30.0, -40.0));
        transforms.resize(3000, Affine2::IDENTITY);
        transforms[2999] = far;
        bones[5] = 2999;
        bones[401] = 2048;
        let matrices = SkinMatrices::new(&transforms).unwrap();
        let influences = Influences::new(4, &bones, &values, 3000).unwrap();
        let layout = SkinLayout::new(&rest, &influences).unwrap();
        let (mut fast, mut scalar) = (vec![0.0; rest.len()], vec![0.0; rest.len()]);
        layout.skin(SkinMode::Linear, &matrices, &mut fast).unwrap();
        skin_linear_scalar(&rest, &influences, &matrices, &mut scalar).unwrap();
        assert_eq!(first_bit_difference(&fast, &scalar), None);
        let mut skinner = Skinner::new(&rest, &influences).unwrap();
        skinner.set_pose(matrices);
        let mut kept = vec![0.0; rest.len()];
        skinner.skin(SkinMode::Linear, &mut kept).unwrap();
        assert_eq!(first_bit_difference(&kept, &scalar), None);
    }

    fn skinner_skins_bitwise_as_the_layout_for_every_k_whole_and_in_ranges() {
        for k in 1..=8 {
            let (transforms, rest, bones, values) = random_scene(0x2545_f491 + k as u32, 24, 1001, k);
            let influences = Influences::new(k, &bones, &values, 24).unwrap();
            let layout = SkinLayout::new(&rest, &influences).unwrap();
            let mut skinner = Skinner::new(&rest, &influences).unwrap();
            assert_eq!(skinner.vertex_count(), 1001);
            assert_eq!(skinner.layout().rest(), &rest[..]);
            // Two poses in turn: the second must replace the first everywhere.
            let other: Vec<Affine2> = transforms.iter().rev().copied().collect();
            for pose in [&transforms, &other] {
                let matrices = SkinMatrices::new(pose).unwrap();
                skinner.set_pose(matrices.clone());
                assert_eq!(skinner.pose().transforms(), &pose[..]);
                for mode in [SkinMode::Linear, SkinMode::DualComplex] {
                    let n = rest.len();
                    let (mut kept, mut laid, mut scalar) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                    skinner.skin(mode, &mut kept).unwrap();
                    layout.skin(mode, &matrices, &mut laid).unwrap();
                    assert_eq!(first_bit_difference(&kept, &laid), None, "k = {k}, {mode:?}");
                    if mode == SkinMode::Linear {
                        layout.skin_linear_scalar(&matrices, &mut scalar).unwrap();
                        assert_eq!(first_bit_difference(&kept, &scalar), None, "k = {k}: scalar");
                    }
                    let mut pieces = vec![0.0; n];
                    for (i, part) in pieces.chunks_mut(2 * 250).enumerate() {
                        skinner.skin_range(mode, 250 * i, part).unwrap();
                    }
                    assert_eq!(first_bit_difference(&kept, &pieces), None, "k = {k}, {mode:?}: ranges");
                }
            }
        }
    }

    fn skinner_starts_at_identity_and_refuses_bad_calls_leaving_output_untouched() {
        // Vertex 0 has all its weight on bones 0..4, vertex 1 none at all (it stays put).
        let influences = Influences::new(4, &[0, 1, 2, 3, 3, 2, 1, 0], &[0.25, 0.25, 0.25, 0.25, 0.0, 0.0, 0.0, 0.0], 6).unwrap();
        let mut skinner = Skinner::new(&[1.0, 2.0, 3.0, 4.0], &influences).unwrap();
        assert_eq!(skinner.pose().len(), 4, "identity for the bones the influences name");
        let mut out = [7.0; 4];
        skinner.skin(SkinMode::Linear, &mut out).unwrap();
        assert_eq!(out, [1.0, 2.0, 3.0, 4.0]);
        let shift = SkinMatrices::new(&[Affine2::from_translation(Vec2::new(10.0, 20.0)); 4]).unwrap();
        skinner.set_pose(shift.clone());
        for mode in [SkinMode::Linear, SkinMode::DualComplex] {
            let mut out = [7.0; 5];
            let err = skinner.skin(mode, &mut out).unwrap_err();
            assert_eq!(err, SkinError::PositionLength { expected: 4, actual: 5 });
            assert_eq!(out, [7.0; 5]);
            let mut out = [7.0; 4];
            let err = skinner.skin_range(mode, 1, &mut out).unwrap_err();
            assert_eq!(err, SkinError::PositionLength { expected: 2, actual: 4 });
            let err = skinner.skin_range(mode, usize::MAX, &mut out).unwrap_err();
            assert_eq!(err, SkinError::PositionLength { expected: 0, actual: 4 });
            assert_eq!(out, [7.0; 4]);
        }
        // A pose without bone 3: every mode refuses, the output stays.
        skinner.set_pose(SkinMatrices::new(&[Affine2::IDENTITY; 3]).unwrap());
        for mode in [SkinMode::Linear, SkinMode::DualComplex] {
            let mut out = [7.0; 4];
            let err = skinner.skin(mode, &mut out).unwrap_err();
            assert_eq!(err, SkinError::BoneOutOfRange { vertex: 0, bone: 3, bones: 3 });
            assert_eq!(out, [7.0; 4]);
        }
        // A whole pose again: the fast path is back and moves vertex 0 only.
        skinner.set_pose(shift);
        skinner.skin(SkinMode::Linear, &mut out).unwrap();
        assert_eq!(out, [11.0, 22.0, 3.0, 4.0]);
    }

    fn a_vertex_without_weight_stays_where_it_is_in_every_path() {
        // Regression: linear blending moved such a vertex to the origin (a zero matrix),
        // though `skin` documents that it stays; dual-complex kept it.
        for k in [1, 3, 4, 8] {
            let (transforms, mut rest, bones, mut values) = random_scene(0x7777 + k as u32, 8, 40, k);
            for v in [0, 17, 39] {
                values[v * k..(v + 1) * k].fill(0.0);
            }
            rest[0] = -0.0;
            // A position that is not finite is refused by the layout and the skinner (it would
            // skin to NaN); the largest finite one stays put too.
            rest[2 * 39] = f32::INFINITY;
            let influences = Influences::new(k, &bones, &values, 8).unwrap();
            assert_eq!(SkinLayout::new(&rest, &influences).err(), Some(SkinError::NonFiniteRest { vertex: 39 }));
            assert_eq!(Skinner::new(&rest, &influences).err(), Some(SkinError::NonFiniteRest { vertex: 39 }));
            rest[2 * 39] = f32::MAX;
            let matrices = SkinMatrices::new(&transforms).unwrap();
            let layout = SkinLayout::new(&rest, &influences).unwrap();
            let mut skinner = Skinner::new(&rest, &influences).unwrap();
            skinner.set_pose(matrices.clone());
            let n = rest.len();
            for mode in [SkinMode::Linear, SkinMode::DualComplex] {
                let mut outs = vec![vec![0.0; n]; 3];
                skin(mode, &rest, &influences, &matrices, &mut outs[0]).unwrap();
                layout.skin(mode, &matrices, &mut outs[1]).unwrap();
                skinner.skin(mode, &mut outs[2]).unwrap();
                if mode == SkinMode::Linear {
                    let mut scalar = vec![0.0; n];
                    skin_linear_scalar(&rest, &influences, &matrices, &mut scalar).unwrap();
                    outs.push(scalar);
                }
                for (i, out) in outs.iter().enumerate() {
                    for v in [0, 17, 39] {
                        assert_eq!(out[2 * v..2 * v + 2], rest[2 * v..2 * v + 2], "k = {k}, {mode:?}, path {i}, vertex {v}");
                    }
                    assert!(out[2..].iter().zip(&rest[2..]).any(|(a, b)| (a - b).abs() > 1.0), "the others move");
                }
            }
        }
    }

    fn layout_refuses_bad_sizes_and_missing_bones_and_leaves_output_untouched() {
        let influences = Influences::new(4, &[0, 1, 2, 3, 3, 2, 1, 0], &[0.25; 8], 4).unwrap();
        let err = SkinLayout::new(&[0.0; 3], &influences).unwrap_err();
        assert_eq!(err, SkinError::PositionLength { expected: 4, actual: 3 });
        let layout = SkinLayout::new(&[1.0, 2.0, 3.0, 4.0], &influences).unwrap();
        let four = SkinMatrices::new(&[Affine2::IDENTITY; 4]).unwrap();
        for mode in [SkinMode::Linear, SkinMode::DualComplex] {
            let mut out = [7.0; 5];
            let err = layout.skin(mode, &four, &mut out).unwrap_err();
            assert_eq!(err, SkinError::PositionLength { expected: 4, actual: 5 });
            assert_eq!(out, [7.0; 5]);
            // Bone 3 is named but only bones 0..3 have transforms.
            let three = SkinMatrices::new(&[Affine2::IDENTITY; 3]).unwrap();
            let mut out = [7.0; 4];
            let err = layout.skin(mode, &three, &mut out).unwrap_err();
            assert_eq!(err, SkinError::BoneOutOfRange { vertex: 0, bone: 3, bones: 3 });
            assert_eq!(out, [7.0; 4]);
            let err = layout.skin_linear_scalar(&three, &mut out).unwrap_err();
            assert_eq!(err, SkinError::BoneOutOfRange { vertex: 0, bone: 3, bones: 3 });
            assert_eq!(out, [7.0; 4]);
            layout.skin(mode, &four, &mut out).unwrap();
            assert_eq!(out, [1.0, 2.0, 3.0, 4.0]);
        }
        // Validated for 8 bones, every one named has a transform among 4: skins.
        let wide = Influences::new(4, &[0, 1, 2, 3, 3, 2, 1, 0], &[0.25; 8], 8).unwrap();
        let layout = SkinLayout::new(&[1.0, 2.0, 3.0, 4.0], &wide).unwrap();
        let shift = [Affine2::from_translation(Vec2::new(1.0, -1.0)); 4];
        let mut out = [0.0; 4];
        layout.skin(SkinMode::Linear, &SkinMatrices::new(&shift).unwrap(), &mut out).unwrap();
        assert_eq!(out, [2.0, 1.0, 4.0, 3.0]);
    }

    fn matrices_give_the_same_dual_complex_result_before_and_after_a_linear_use() {
        // The dual-complex data is computed on first use: using the matrices for linear
        // blending first must not change it.
        let (transforms, rest, bones, values) = random_scene(0xfeed, 6, 50, 2);
        let influences = Influences::new(2, &bones, &values, 6).unwrap();
        let fresh = SkinMatrices::new(&transforms).unwrap();
        let used = fresh.clone();
        let mut scratch = vec![0.0; rest.len()];
        skin(SkinMode::Linear, &rest, &influences, &used, &mut scratch).unwrap();
        let (mut a, mut b) = (vec![0.0; rest.len()], vec![0.0; rest.len()]);
        skin(SkinMode::DualComplex, &rest, &influences, &fresh, &mut a).unwrap();
        skin(SkinMode::DualComplex, &rest, &influences, &used, &mut b).unwrap();
        assert_eq!(first_bit_difference(&a, &b), None);
        assert!(a.iter().zip(&rest).any(|(x, r)| (x - r).abs() > 1.0));
    }

    fn layout_ranges_give_the_whole_skin_piece_by_piece() {
        for k in [4, 3] {
            let (transforms, rest, bones, values) = random_scene(0x1357 + k as u32, 16, 1000, k);
            let matrices = SkinMatrices::new(&transforms).unwrap();
            let influences = Influences::new(k, &bones, &values, 16).unwrap();
            let layout = SkinLayout::new(&rest, &influences).unwrap();
            for mode in [SkinMode::Linear, SkinMode::DualComplex] {
                let mut whole = vec![0.0; rest.len()];
                layout.skin(mode, &matrices, &mut whole).unwrap();
                // Chunks of 333 vertices: the last one is short.
                let mut pieces = vec![0.0; rest.len()];
                for (i, part) in pieces.chunks_mut(2 * 333).enumerate() {
                    layout.skin_range(mode, &matrices, 333 * i, part).unwrap();
                }
                assert_eq!(first_bit_difference(&whole, &pieces), None, "k = {k}, {mode:?}");
            }
            let mut out = [7.0; 4];
            let err = layout.skin_range(SkinMode::Linear, &matrices, 999, &mut out).unwrap_err();
            assert_eq!(err, SkinError::PositionLength { expected: 2, actual: 4 });
            let err = layout.skin_range(SkinMode::Linear, &matrices, 0, &mut out[..3]).unwrap_err();
            assert_eq!(err, SkinError::PositionLength { expected: 2000, actual: 3 });
            let err = layout.skin_range(SkinMode::Linear, &matrices, usize::MAX, &mut out).unwrap_err();
            assert_eq!(err, SkinError::PositionLength { expected: 0, actual: 4 });
            assert_eq!(out, [7.0; 4]);
        }
        // A missing bone is reported with the vertex's index in the whole layout.
        let influences = Influences::new(1, &[0, 0, 0, 1], &[1.0; 4], 2).unwrap();
        let layout = SkinLayout::new(&[0.0; 8], &influences).unwrap();
        let one = SkinMatrices::new(&[Affine2::IDENTITY]).unwrap();
        let mut out = [7.0; 4];
        let err = layout.skin_range(SkinMode::Linear, &one, 2, &mut out).unwrap_err();
        assert_eq!(err, SkinError::BoneOutOfRange { vertex: 3, bone: 1, bones: 1 });
        assert_eq!(out, [7.0; 4]);
        layout.skin_range(SkinMode::Linear, &one, 1, &mut out).unwrap();
        assert_eq!(out, [0.0; 4]);
    }
}
