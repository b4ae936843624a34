//! Regressions found by the eighth, ninth and later sessions' reviews of the rig, document,
//! animation and IK code: each test failed before its fix. Runs natively and on wasm32.

use glam::Vec2;
use sprite_rig::animation::{mix_poses, Clip, Interpolation, Wrap};
use sprite_rig::mesh::MeshOptions;
use sprite_rig::rig::Rig;
use sprite_rig::skin::{
    chain_ik, end_effector, two_bone_ik, BoneTransform, IkError, IkOptions, Pose, RestBone,
    RestSkeleton, MAX_IK_ITERATIONS,
};
use sprite_rig::{both_targets, Skeleton, WeightOptions};

/// 40x16 image with two separate opaque 12x12 squares.
fn two_islands() -> Vec<u8> {
    let (w, h) = (40u32, 16u32);
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let inside = (2..14).contains(&y) && ((2..14).contains(&x) || (26..38).contains(&x));
            rgba.extend_from_slice(&[200, 100, 50, if inside { 255 } else { 0 }]);
        }
    }
    rgba
}

fn two_bone_rest() -> RestSkeleton {
    RestSkeleton::new(vec![
        RestBone {
            parent: None,
            head: Vec2::ZERO,
            tail: Vec2::new(10.0, 0.0),
        },
        RestBone {
            parent: Some(0),
            head: Vec2::new(10.0, 0.0),
            tail: Vec2::new(20.0, 0.0),
        },
    ])
    .unwrap()
}

both_targets! {
    fn splitting_a_layer_keeps_clips_draw_order_valid() {
        // Before: the clip still named the removed layer, and the rig could no longer be saved.
        let mut rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        let clip = r#"{"name": "c", "duration": 1, "drawOrder": [{"time": 0, "order": ["sprite"]}]}"#;
        rig.set_clip(Clip::from_json(clip).unwrap()).unwrap();
        assert_eq!(rig.split_islands(0).unwrap(), 2);
        let saved = rig.to_json().unwrap();
        let loaded = Rig::from_json(&saved).unwrap();
        let order = loaded.document().clips[0].draw_order[0].order.clone();
        assert_eq!(order, ["sprite.1", "sprite.2"]);
    }

    fn a_document_with_weights_but_no_bones_is_refused() {
        // Before: bone 0 passed the check against `max(1, bones)`, and the loaded rig could
        // not skin.
        let json = r#"{"format": "sprite-rig", "version": 1, "width": 4, "height": 4,
          "skeleton": {"bones": []},
          "layers": [{"name": "body", "mesh": {"vertices": [0, 0, 4, 0, 0, 4], "uvs": [0, 0, 1, 0, 0, 1],
            "triangles": [0, 2, 1]}, "weights": {"influences": 1, "bones": [0, 0, 0], "values": [1, 1, 1]}}]}"#;
        let err = Rig::from_json(json).unwrap_err();
        assert!(err.to_string().contains("bone index out of range"), "{err}");
    }

    fn stepped_and_linear_keys_near_the_float_limit_stay_finite() {
        // Before: `a + (b - a) * 0` with `b - a` overflowing gave NaN for a stepped key.
        let clip = Clip::from_json(
            r#"{"name": "c", "duration": 2, "bones": {"a": {
                "translate": [{"time": 0, "value": [-3e38, 0], "interpolation": "stepped"}, {"time": 2, "value": [3e38, 0]}],
                "rotate": [{"time": 0, "value": -3e38}, {"time": 2, "value": 3e38}],
                "scale": [{"time": 0, "value": [-3e38, 1]}, {"time": 2, "value": [3e38, 1]}]}}}"#,
        )
        .unwrap();
        let pose = clip.sample(1.0, Wrap::Clamp);
        let a = &pose.bones["a"];
        assert_eq!(a.translate, [-3e38, 0.0], "a stepped key holds its value");
        assert_eq!(a.scale, [0.0, 1.0], "halfway between -3e38 and 3e38");
        // The short way from -3e38 to 3e38 (f64 keeps a few hundred degrees of it) stays near
        // -3e38: finite, where `b - a` in f32 was infinite.
        assert!(a.rotate.is_finite(), "{}", a.rotate);
        // Ordinary keys give what they gave before, to the bit.
        let plain = Clip::from_json(
            r#"{"name": "p", "duration": 2, "bones": {"a": {"rotate": [{"time": 0, "value": 10}, {"time": 2, "value": 350}],
                "translate": [{"time": 0, "value": [1, 2]}, {"time": 2, "value": [5, -6]}]}}}"#,
        )
        .unwrap();
        let b = plain.sample(0.5, Wrap::Clamp).bones["a"];
        assert_eq!(b.rotate, 10.0 + (-20.0f32) * 0.25);
        assert_eq!(b.translate, [1.0 + 4.0 * 0.25, 2.0 + (-8.0) * 0.25]);
    }

    fn chain_ik_refuses_a_pose_of_the_wrong_length_even_with_no_pass() {
        let rest = two_bone_rest();
        let mut pose = vec![BoneTransform::IDENTITY; 1];
        let options = IkOptions::default().with_max_iterations(0);
        let r = chain_ik(&rest, &mut pose, &[0], Vec2::new(0.0, 10.0), &options);
        assert!(matches!(r, Err(IkError::Pose(_))), "{r:?}");
    }

    fn chain_ik_refuses_a_bone_listed_twice() {
        // Before: the repeated bone had `mix` applied twice (22.5 degrees for 45).
        let rest = two_bone_rest();
        let mut pose = vec![BoneTransform::IDENTITY; 2];
        let options = IkOptions::default().with_mix(0.5);
        let r = chain_ik(&rest, &mut pose, &[0, 1, 0], Vec2::new(0.0, 10.0), &options);
        assert_eq!(r, Err(IkError::RepeatedBone(0)));
        assert_eq!(pose, vec![BoneTransform::IDENTITY; 2], "the pose is unchanged");
        let _ = Pose::default();
    }

    fn allowed_bones_given_to_compute_weights_survive_save_and_load() {
        // Before: the options' allowed bones were honoured once but saved nowhere, so a
        // loaded rig re-weighted with every bone after a move.
        let rgba: Vec<u8> = (0..64 * 16).flat_map(|_| [200, 100, 50, 255]).collect();
        let mut rig = Rig::from_rgba(64, 16, rgba, &MeshOptions::default()).unwrap();
        rig.set_skeleton(
            Skeleton::from_json(
                r#"{"bones": [{"name": "a", "head": [2, 8], "tail": [32, 8]},
                              {"name": "b", "parent": "a", "head": [32, 8], "tail": [62, 8]}]}"#,
            )
            .unwrap(),
        )
        .unwrap();
        rig.compute_weights(&WeightOptions::default().with_allowed_bones(Some(vec![0])))
            .unwrap();
        assert_eq!(rig.document().layers[0].bones, Some(vec!["a".to_owned()]));
        let mut loaded = Rig::from_json(&rig.to_json().unwrap()).unwrap();
        let (head, tail) = (Vec2::new(32.0, 8.0), Vec2::new(60.0, 8.0));
        rig.move_bone("b", head, tail).unwrap();
        loaded.move_bone("b", head, tail).unwrap();
        let w = rig.document().layers[0].weights.clone().unwrap();
        assert_eq!(Some(&w), loaded.document().layers[0].weights.as_ref());
        assert!(w.values.chunks(w.influences as usize).zip(w.bones.chunks(w.influences as usize))
            .all(|(v, b)| v.iter().zip(b).all(|(&v, &b)| v == 0.0 || b == 0)), "only bone a weighs");
    }

    fn stretched_two_bone_ik_reaches_the_target_with_a_bent_child() {
        // Before: the parent's stretch sheared the bent child, which ended about 10 px short.
        for (bend, target) in [(45f32, Vec2::new(100.0, 0.0)), (80.0, Vec2::new(0.0, 60.0)), (-30.0, Vec2::new(-40.0, -40.0))] {
            let a = bend.to_radians();
            let rest = RestSkeleton::new(vec![
                RestBone { parent: None, head: Vec2::ZERO, tail: Vec2::new(10.0, 0.0) },
                RestBone { parent: Some(0), head: Vec2::new(10.0, 0.0), tail: Vec2::new(10.0 + 10.0 * a.cos(), 10.0 * a.sin()) },
            ])
            .unwrap();
            let mut pose = vec![BoneTransform::IDENTITY; 2];
            two_bone_ik(&rest, &mut pose, 0, 1, target, &IkOptions::default().with_stretch(true)).unwrap();
            let end = end_effector(&rest, &pose, 1).unwrap();
            assert!(end.distance(target) < 1e-2, "bend {bend}: end {end}, target {target}");
        }
    }

    fn dropping_weights_drops_the_unreachable_vertices_too() {
        // Before: remesh and set_layer_bones kept the list, indices into the old mesh.
        let mut rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        rig.set_skeleton(
            Skeleton::from_json(r#"{"bones": [{"name": "a", "head": [3, 8], "tail": [12, 8]}]}"#)
                .unwrap(),
        )
        .unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let unreached = rig.unreachable_vertices(0).len();
        assert!(unreached > 0, "the right square is out of the bone's reach");
        rig.set_layer_bones(0, Some(vec!["a".to_owned()])).unwrap();
        assert!(rig.unreachable_vertices(0).is_empty());
        rig.compute_weights(&WeightOptions::default()).unwrap();
        assert_eq!(rig.unreachable_vertices(0).len(), unreached);
        rig.remesh(&MeshOptions::default()).unwrap();
        assert!(rig.unreachable_vertices(0).is_empty());
    }
}

/// A rig of a 4x4 image with `bones` (skeleton JSON entries) and no mesh.
fn bones_only(bones: &str) -> Rig {
    Rig::from_json(&format!(
        r#"{{"format":"sprite-rig","version":1,"width":4,"height":4,"skeleton":{{"bones":[{bones}]}}}}"#
    ))
    .unwrap()
}

const ARM: &str = r#"{"name":"a","head":[0,0],"tail":[10,0]},{"name":"b","parent":"a","head":[10,0],"tail":[20,0]}"#;

fn names(bones: &[&str]) -> Vec<String> {
    bones.iter().map(|b| b.to_string()).collect()
}

both_targets! {
    fn two_bone_ik_refuses_lengths_past_f32_instead_of_panicking() {
        // Each panicked in f32::clamp (infinite lengths: min > max or NaN).
        let bad = Err(sprite_rig::rig::RigError::Ik(IkError::BadNumber("chain length or target distance")));
        let stretch = IkOptions::default().with_stretch(true);
        let arm = bones_only(ARM);
        assert_eq!(arm.solve_ik(&Pose::default(), &names(&["a", "b"]), Vec2::new(2e19, 0.0), &stretch), bad);
        let huge = Pose::from_json(r#"{"bones":{"a":{"scale":[1e19,1]}}}"#).unwrap();
        assert_eq!(arm.solve_ik(&huge, &names(&["a", "b"]), Vec2::new(5.0, 5.0), &IkOptions::default()), bad);
        let long = bones_only(r#"{"name":"a","head":[0,0],"tail":[2e19,0]},{"name":"b","parent":"a","head":[2e19,0],"tail":[4e19,0]}"#);
        assert_eq!(long.solve_ik(&Pose::default(), &names(&["a", "b"]), Vec2::new(1.0, 1.0), &IkOptions::default()), bad);
        // Large but finite still solves.
        let pose = arm.solve_ik(&Pose::default(), &names(&["a", "b"]), Vec2::new(1e18, 0.0), &stretch).unwrap();
        assert!(pose.validate().is_ok());
    }

    fn mixing_rotations_near_the_f32_limit_stays_finite() {
        let a = Pose::from_json(r#"{"bones":{"x":{"rotate":-3e38}}}"#).unwrap();
        let b = Pose::from_json(r#"{"bones":{"x":{"rotate":3e38}}}"#).unwrap();
        let m = mix_poses(&a, &b, 0.5);
        assert!(m.validate().is_ok(), "{:?}", m.bones["x"]);
        // The short way between the two orientations, from each angle's remainder.
        let (ra, rb) = ((-3e38f32).rem_euclid(360.0), 3e38f32.rem_euclid(360.0));
        let short = ((rb - ra + 540.0).rem_euclid(360.0) - 180.0) * 0.5;
        assert_eq!(m.bones["x"].rotate, -3e38 + short);
        // Ordinary angles blend as before.
        let c = Pose::from_json(r#"{"bones":{"x":{"rotate":170}}}"#).unwrap();
        let d = Pose::from_json(r#"{"bones":{"x":{"rotate":-170}}}"#).unwrap();
        assert_eq!(mix_poses(&c, &d, 0.5).bones["x"].rotate, 180.0);
    }

    fn a_bezier_overshooting_past_f32_samples_finite_values() {
        // y controls are not bounded (CSS and Spine allow overshoot): 1e10 times a 1e30 move
        // gave an infinite translation, and an ease of 2e38 times a 10 degree turn an
        // infinite rotation.
        let c = Clip::from_json(r#"{"name":"c","duration":1,"bones":{"a":{
            "translate":[{"time":0,"value":[0,0],"interpolation":{"bezier":[0.5,1e10,0.5,1e10]}},{"time":1,"value":[1e30,0]}],
            "rotate":[{"time":0,"value":0,"interpolation":{"bezier":[0.5,3e38,0.5,3e38]}},{"time":1,"value":10}]}}}"#).unwrap();
        let p = c.sample(0.5, Wrap::Clamp);
        assert!(p.validate().is_ok(), "{:?}", p.bones["a"]);
        assert_eq!(p.bones["a"].translate[0], f32::MAX, "saturated");
        assert_eq!(p.bones["a"].rotate, f32::MAX, "saturated");
        // The ease itself stays finite (its y factors sum to at most 0.75).
        assert!(Interpolation::Bezier([0.5, f32::MAX, 0.5, f32::MAX]).ease(0.5).is_finite());
    }

    fn sampling_a_clip_with_a_nan_duration_does_not_panic() {
        // `Clip::new` does not validate; `t.clamp(0, NaN)` panicked.
        let clip = Clip::new("x", f32::NAN);
        assert!(clip.sample(0.5, Wrap::Clamp).bones.is_empty());
        assert_eq!(clip.wrap_time(0.5, Wrap::Loop), 0.0);
        assert!(clip.validate().is_err());
    }

    fn chain_ik_bends_a_straight_chain_to_a_target_on_its_line() {
        // Every joint and the target on the x axis: every angle was 0, nothing ever turned,
        // and the end stayed at (30, 0), 1 px from a target within reach.
        let r = bones_only(r#"{"name":"a","head":[0,0],"tail":[10,0]},{"name":"b","parent":"a","head":[10,0],"tail":[20,0]},{"name":"c","parent":"b","head":[20,0],"tail":[30,0]}"#);
        let chain = names(&["a", "b", "c"]);
        for (target, clockwise) in [(Vec2::new(29.0, 0.0), true), (Vec2::new(15.0, 0.0), false)] {
            let options = IkOptions::default().with_max_iterations(1000).with_bend_clockwise(clockwise);
            let pose = r.solve_ik(&Pose::default(), &chain, target, &options).unwrap();
            let bones = r.posed_bones(&pose).unwrap();
            assert!(bones[2][1].distance(target) <= 1e-2, "end {} for {target}", bones[2][1]);
            // A slight bend stays on the side it started to (clockwise on screen is +y);
            // folding to 15 px, CCD may swing the joints over.
            if target.x == 29.0 {
                assert_eq!(bones[1][1].y > 0.0, clockwise, "joint {}", bones[1][1]);
            }
        }
        // A target past the reach on the same line leaves the chain straight, pointing at it.
        let pose = r.solve_ik(&Pose::default(), &chain, Vec2::new(40.0, 0.0), &IkOptions::default()).unwrap();
        let bones = r.posed_bones(&pose).unwrap();
        assert!(bones[2][1].distance(Vec2::new(30.0, 0.0)) < 1e-4, "{}", bones[2][1]);
    }

    fn chain_ik_refuses_more_passes_than_it_can_use() {
        // 2^32 - 1 passes at an unreachable target would never return.
        let r = bones_only(ARM);
        let options = IkOptions::default().with_max_iterations(u32::MAX);
        let chain = names(&["a", "b"]);
        assert_eq!(
            r.solve_ik(&Pose::default(), &chain, Vec2::new(500.0, 0.0), &options),
            Err(sprite_rig::rig::RigError::Ik(IkError::BadNumber("iterations")))
        );
        let at_limit = IkOptions::default().with_max_iterations(MAX_IK_ITERATIONS);
        assert!(r.solve_ik(&Pose::default(), &chain, Vec2::new(5.0, 5.0), &at_limit).is_ok());
    }
}

both_targets! {
    /// A map read twice the same key (a pose's or clip's bone, a document option): the last
    /// value silently won, so `{"arm": {"rotate": 90}, "arm": {}}` posed nothing. Refused.
    fn a_key_given_twice_in_a_map_is_refused() {
        let e = Pose::from_json(r#"{"bones": {"arm": {"rotate": 90}, "arm": {}}}"#).unwrap_err().to_string();
        assert!(e.contains("duplicate key `arm`"), "{e}");
        let e = Clip::from_json(r#"{"name": "c", "duration": 1, "bones": {"a": {"rotate": [{"time": 0, "value": 1}]}, "a": {}}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("duplicate key `a`"), "{e}");
        // Distinct keys, and the same key in two maps, are fine.
        assert!(Pose::from_json(r#"{"bones": {"arm": {"rotate": 90}, "leg": {"rotate": 1}}}"#).is_ok());
        assert!(Clip::from_json(r#"{"name": "c", "duration": 1, "bones": {"a": {"rotate": [{"time": 0, "value": 1}], "scale": [{"time": 0, "value": [1, 1]}]}}}"#).is_ok());
    }
}

both_targets! {
    /// `chain_ik` checked the target and options but not the pose: an infinite scale came
    /// back NaN with `Ok` (two-bone IK refused the same pose, by another check).
    fn ik_refuses_a_pose_with_non_finite_numbers_and_leaves_it_unchanged() {
        let rest = two_bone_rest();
        for bad in [
            BoneTransform { scale: [f32::INFINITY, 1.0], ..BoneTransform::IDENTITY },
            BoneTransform { rotate: f32::NAN, ..BoneTransform::IDENTITY },
            BoneTransform { translate: [0.0, f32::NEG_INFINITY], ..BoneTransform::IDENTITY },
        ] {
            for bone in 0..2 {
                let mut pose = vec![BoneTransform::IDENTITY; 2];
                pose[bone] = bad;
                let before = pose.clone();
                let e = chain_ik(&rest, &mut pose, &[0, 1], Vec2::new(5.0, 5.0), &IkOptions::default()).unwrap_err();
                assert_eq!(e, IkError::BadNumber("pose"));
                assert_eq!(format!("{pose:?}"), format!("{before:?}"));
                let e = two_bone_ik(&rest, &mut pose, 0, 1, Vec2::new(5.0, 5.0), &IkOptions::default()).unwrap_err();
                assert_eq!(e, IkError::BadNumber("pose"));
                assert_eq!(format!("{pose:?}"), format!("{before:?}"));
            }
        }
    }
}

both_targets! {
    /// Dual-complex skinning divides by the weights' total, so it must not depend on their
    /// scale: a single weight of 1e-8 froze the vertex at rest (the blend's norm fell under
    /// an absolute epsilon) and one of 2e19 sent it to the origin (the norm overflowed).
    /// A translation near the f32 limit overflowed where linear blending does not.
    fn dual_complex_skinning_does_not_depend_on_the_weights_scale_or_overflow() {
        use sprite_rig::skin::{skin, Influences, SkinMatrices, SkinMode};
        let run = |mode: SkinMode, rest: [f32; 2], w: f32, m: glam::Affine2| {
            let (bones, values) = ([0u16], [w]);
            let inf = Influences::new(1, &bones, &values, 1).unwrap();
            let mut out = [0.0f32; 2];
            skin(mode, &rest, &inf, &SkinMatrices::new(&[m]).unwrap(), &mut out).unwrap();
            out
        };
        let m = glam::Affine2::from_translation(Vec2::new(3.0, 4.0)) * glam::Affine2::from_angle(0.5);
        let expected = run(SkinMode::DualComplex, [10.0, 0.0], 1.0, m);
        let linear = m.transform_point2(Vec2::new(10.0, 0.0));
        assert!((Vec2::from(expected) - linear).length() < 1e-4);
        for w in [1e-7f32, 1e-8, 1e-20, 1e-37, 1e19, 2e19, 1e30] {
            let got = run(SkinMode::DualComplex, [10.0, 0.0], w, m);
            assert!((Vec2::from(got) - linear).length() < 1e-4, "weight {w:e}: {got:?}");
        }
        let far = glam::Affine2::from_translation(Vec2::new(3e38, 3e38)) * glam::Affine2::from_angle(1.5);
        let lin = run(SkinMode::Linear, [0.0, 0.0], 1.0, far);
        let dc = run(SkinMode::DualComplex, [0.0, 0.0], 1.0, far);
        assert_eq!(lin, [3e38, 3e38]);
        assert!(dc.iter().all(|v| v.is_finite()), "{dc:?}");
        assert!((dc[0] / 3e38 - 1.0).abs() < 1e-5 && (dc[1] / 3e38 - 1.0).abs() < 1e-5, "{dc:?}");
    }
}

/// `w` x `h` RGBA with the rectangles `[x, y, width, height, alpha]` painted.
fn rects(w: u32, h: u32, list: &[[u32; 5]]) -> Vec<u8> {
    let mut rgba = vec![0u8; (w * h * 4) as usize];
    for &[x0, y0, rw, rh, alpha] in list {
        for y in y0..y0 + rh {
            for x in x0..x0 + rw {
                let i = ((y * w + x) * 4) as usize;
                rgba[i..i + 4].copy_from_slice(&[200, 100, 50, alpha as u8]);
            }
        }
    }
    rgba
}

both_targets! {
    /// A split layer is "island k" at the threshold it was split at. Remeshing at another
    /// threshold counted the islands again: two bars joined by a half-transparent bridge
    /// became one island at threshold 50, so `sprite.1` took both bars and `sprite.2` none,
    /// with no error. Another threshold is now refused while the rig has split layers.
    fn a_split_rig_refuses_a_new_threshold_and_keeps_its_layers() {
        let image = rects(64, 64, &[[4, 4, 20, 40, 255], [36, 4, 20, 40, 255], [24, 20, 12, 6, 100]]);
        let mut rig = Rig::from_rgba(64, 64, image, &MeshOptions::default()).unwrap();
        assert_eq!(rig.split_islands(0).unwrap(), 2);
        let before = rig.to_json().unwrap();
        let e = rig.remesh(&MeshOptions::default().with_threshold(50)).unwrap_err().to_string();
        assert!(e.contains("sprite.1") && e.contains("threshold"), "{e}");
        assert_eq!(rig.to_json().unwrap(), before, "a refused remesh changed the rig");
        // The same threshold (other options) still remeshes each island on its own.
        rig.remesh(&MeshOptions::default().with_tolerance(2.0)).unwrap();
        let xs = |layer: usize| {
            let v = &rig.document().layers[layer].mesh.vertices;
            let x: Vec<f32> = v.chunks(2).map(|p| p[0]).collect();
            (x.iter().copied().fold(f32::INFINITY, f32::min), x.iter().copied().fold(f32::NEG_INFINITY, f32::max))
        };
        let (a, b) = (xs(0), xs(1));
        assert!(a.1 < 30.0 && b.0 > 30.0, "{a:?} {b:?}");
    }

    /// Islands the mesh drops (under `min_island_area`) became layers of their own with no
    /// triangles: a 2x2 speck beside two bars made three layers, the third empty.
    fn split_islands_leaves_out_islands_the_mesh_drops() {
        let image = rects(64, 64, &[[4, 4, 20, 40, 255], [36, 4, 20, 40, 255], [60, 60, 2, 2, 255]]);
        let mut rig = Rig::from_rgba(64, 64, image.clone(), &MeshOptions::default()).unwrap();
        assert_eq!(rig.split_islands(0).unwrap(), 2);
        let names: Vec<&str> = rig.document().layers.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["sprite.1", "sprite.2"]);
        assert!(rig.document().layers.iter().all(|l| !l.mesh.triangles.is_empty()));
        // One bar and a speck: one island to mesh, so nothing to split.
        let one = rects(64, 64, &[[4, 4, 20, 40, 255], [60, 60, 2, 2, 255]]);
        let mut rig = Rig::from_rgba(64, 64, one, &MeshOptions::default()).unwrap();
        let before = rig.to_json().unwrap();
        assert_eq!(rig.split_islands(0).unwrap(), 1);
        assert_eq!(rig.to_json().unwrap(), before);
        // With specks kept, the speck is a layer of its own.
        let keep = MeshOptions::default().with_min_island_area(0);
        let mut rig = Rig::from_rgba(64, 64, image, &keep).unwrap();
        assert_eq!(rig.split_islands(0).unwrap(), 3);
    }
}

both_targets! {
    /// Weights summing to 1 within the accepted 0.001 but off by more than 1e-6 are scaled
    /// back to 1 on load; `Rig::from_document` skipped that (only `from_json` did it), so a
    /// Rust caller's document saved bytes that loaded to other weights.
    fn a_rig_from_a_document_saves_what_loads_back_the_same() {
        use sprite_rig::document::RigDocument;
        let json = r#"{"format": "sprite-rig", "version": 1, "width": 4, "height": 4,
          "skeleton": {"bones": [{"name": "root", "head": [0, 0], "tail": [4, 0]}, {"name": "b", "head": [0, 0], "tail": [0, 4]}]},
          "layers": [{"name": "body", "mesh": {"vertices": [0, 0, 4, 0, 0, 4], "uvs": [0, 0, 1, 0, 0, 1],
            "triangles": [0, 2, 1]}, "weights": {"influences": 2, "bones": [0, 1, 0, 1, 0, 1], "values": [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]}}]}"#;
        let mut doc = RigDocument::from_json(json).unwrap();
        doc.layers[0].weights.as_mut().unwrap().values[0] = 0.5005;
        let rig = Rig::from_document(doc).unwrap();
        let values = &rig.document().layers[0].weights.as_ref().unwrap().values;
        assert!((values[0] + values[1] - 1.0).abs() <= 1e-6, "{values:?}");
        let s1 = rig.to_json().unwrap();
        let s2 = Rig::from_json(&s1).unwrap().to_json().unwrap();
        assert_eq!(s1, s2);
    }
}

both_targets! {
    /// A layer's `quality` is informational, "not checked on load" (docs/FORMAT.md), yet
    /// `{}` was refused for its missing fields and a report with one more field (a later
    /// version's) for the unknown one.
    fn a_layers_quality_report_is_read_leniently() {
        let rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        let saved = rig.to_json().unwrap();
        let with = |quality: serde_json::Value| {
            let mut doc: serde_json::Value = serde_json::from_str(&saved).unwrap();
            doc["layers"][0]["quality"] = quality;
            Rig::from_json(&doc.to_string())
        };
        let empty = with(serde_json::json!({})).unwrap();
        assert_eq!(empty.document().layers[0].quality.as_ref().unwrap().vertex_count, 0);
        let mut newer: serde_json::Value = serde_json::from_str(&saved).unwrap();
        let mut quality = newer["layers"][0]["quality"].take();
        let vertices = quality["vertexCount"].as_u64().unwrap();
        quality["aFieldOfALaterVersion"] = serde_json::json!({"x": [1, 2]});
        quality["minAngle"] = serde_json::json!("not a number");
        let loaded = with(quality).unwrap();
        let report = loaded.document().layers[0].quality.as_ref().unwrap();
        assert_eq!(report.vertex_count as u64, vertices);
        assert_eq!(report.min_angle, 0.0);
        // Still JSON, and still an object.
        assert!(with(serde_json::json!(5)).is_err());
        // What this build saves loads back the same.
        assert_eq!(Rig::from_json(&saved).unwrap().to_json().unwrap(), saved);
    }
}

both_targets! {
    /// Stored options were checked for their shape only: a document with
    /// `options.mesh.threshold = 0` or `options.weights.influences = 20` loaded, and then
    /// every re-weighting, `moveBone` and bone suggestion failed. Loading refuses them.
    fn stored_options_out_of_range_are_refused_on_load() {
        let rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        let mut doc: serde_json::Value = serde_json::from_str(&rig.to_json().unwrap()).unwrap();
        doc["options"]["mesh"]["threshold"] = serde_json::json!(0);
        let e = Rig::from_json(&doc.to_string()).unwrap_err().to_string();
        assert!(e.contains("options.mesh") && e.contains("threshold"), "{e}");
        doc["options"]["mesh"]["threshold"] = serde_json::json!(128);
        doc["options"]["weights"] = serde_json::json!({"influences": 20});
        let e = Rig::from_json(&doc.to_string()).unwrap_err().to_string();
        assert!(e.contains("options.weights") && e.contains("influences"), "{e}");
        doc["options"]["weights"] = serde_json::json!({"influences": 8, "smoothing": 2});
        assert!(Rig::from_json(&doc.to_string()).is_ok());
    }
}

both_targets! {
    /// `locked` are "bones whose weights stay as they are", but painting a bone that was in
    /// it changed that bone's weights; and painting a bone the layer does not allow gave it
    /// weight there (which a later weighting with it locked kept). Both are refused.
    fn painting_a_locked_or_disallowed_bone_is_refused() {
        use sprite_rig::weights::{Brush, BrushOp, Falloff};
        let mut rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        let skeleton = r#"{"bones": [{"name": "a", "head": [4, 8], "tail": [12, 8]}, {"name": "b", "head": [28, 8], "tail": [36, 8]}]}"#;
        rig.set_skeleton(Skeleton::from_json(skeleton).unwrap()).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let brush = Brush { centre: Vec2::new(8.0, 8.0), radius: 30.0, strength: 1.0, falloff: Falloff::default() };
        let before = rig.to_json().unwrap();
        let e = rig.paint_weights(0, "a", BrushOp::Add, &brush, &["a".to_owned()]).unwrap_err().to_string();
        assert!(e.contains("locked"), "{e}");
        assert_eq!(rig.to_json().unwrap(), before);
        rig.set_layer_bones(0, Some(vec!["a".to_owned()])).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let before = rig.to_json().unwrap();
        let e = rig.paint_weights(0, "b", BrushOp::Set(0.5), &brush, &[]).unwrap_err().to_string();
        assert!(e.contains("\"b\"") && e.contains("layer"), "{e}");
        assert_eq!(rig.to_json().unwrap(), before);
        // An allowed, unlocked bone still paints.
        assert!(rig.paint_weights(0, "a", BrushOp::Set(0.5), &brush, &[]).is_ok());
    }
}

both_targets! {
    /// A missing field was reported at the path of the last field before it, and an
    /// unknown one at the previous field's (no `skeleton` gave `options`, no
    /// `layers[0].name` gave `layers[0].quality`, an unknown `extra` gave `options`).
    fn load_errors_name_the_object_of_a_missing_field_and_the_unknown_field_itself() {
        let rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        let saved: serde_json::Value = serde_json::from_str(&rig.to_json().unwrap()).unwrap();
        let path = |edit: &dyn Fn(&mut serde_json::Value)| {
            let mut doc = saved.clone();
            edit(&mut doc);
            match Rig::from_json(&serde_json::to_string_pretty(&doc).unwrap()).unwrap_err() {
                sprite_rig::rig::RigError::Document(sprite_rig::document::DocumentError::Json { path, .. }) => path,
                other => panic!("{other}"),
            }
        };
        assert_eq!(path(&|d| { d.as_object_mut().unwrap().remove("skeleton"); }), ".");
        assert_eq!(path(&|d| { d["layers"][0].as_object_mut().unwrap().remove("name"); }), "layers[0]");
        assert_eq!(path(&|d| { d["layers"][0]["mesh"].as_object_mut().unwrap().remove("uvs"); }), "layers[0].mesh");
        assert_eq!(path(&|d| { d["extra"] = serde_json::json!(1); }), "extra");
        assert_eq!(path(&|d| { d["layers"][0]["mesh"]["verts"] = serde_json::json!([]); }), "layers[0].mesh.verts");
        // A bad value is still named by its own path.
        assert_eq!(path(&|d| { d["layers"][0]["mesh"]["triangles"][1] = serde_json::json!("x"); }), "layers[0].mesh.triangles[1]");
        assert_eq!(path(&|d| { d["width"] = serde_json::json!(-1); }), "width");
    }
}

/// A rig of a 4x4 image with a three-bone chain `a` → `b` → `c` along +x (10 px each) and
/// `d`, a second child of `a`.
fn chain_and_branch() -> Rig {
    bones_only(
        r#"{"name":"a","head":[0,0],"tail":[10,0]},{"name":"b","parent":"a","head":[10,0],"tail":[20,0]},{"name":"c","parent":"b","head":[20,0],"tail":[30,0]},{"name":"d","parent":"a","head":[10,0],"tail":[10,10]}"#,
    )
}

fn rotation(pose: &Pose, bone: &str) -> f32 {
    pose.bones.get(bone).map_or(0.0, |t| t.rotate)
}

both_targets! {
    fn chain_ik_mix_blends_the_short_way() {
        // CCD adds up its turns over passes: with the target behind the root it turned `c`
        // by more than 180 degrees, and `mix` blended those degrees as they were, so half a
        // mix swung the bone the long way round.
        let rig = chain_and_branch();
        let chain = names(&["a", "b", "c"]);
        let target = Vec2::new(-12.0, 3.0);
        let full = rig.solve_ik(&Pose::default(), &chain, target, &IkOptions::default()).unwrap();
        let half = rig
            .solve_ik(&Pose::default(), &chain, target, &IkOptions::default().with_mix(0.5))
            .unwrap();
        for bone in ["a", "b", "c"] {
            let (f, h) = (rotation(&full, bone), rotation(&half, bone));
            assert!(f > -180.0 && f <= 180.0, "{bone}: {f}");
            assert!((h - f / 2.0).abs() < 1e-3, "{bone}: mix 0.5 gave {h}, full {f}");
        }
        // The full solution still reaches the target.
        let bones = rig.posed_bones(&full).unwrap();
        assert!(bones[2][1].distance(target) < 0.01, "{:?}", bones[2][1]);
    }

    fn chain_ik_refuses_bones_that_do_not_descend_from_the_one_before() {
        // Before: `d` (a sibling branch) was turned without end, more the more passes ran,
        // and a chain listed end first spun every bone.
        let rig = chain_and_branch();
        let target = Vec2::new(5.0, 20.0);
        let solve = |bones: &[&str]| rig.solve_ik(&Pose::default(), &names(bones), target, &IkOptions::default());
        let not_a_chain = |ancestor, bone| Err(sprite_rig::rig::RigError::Ik(IkError::NotAChain { ancestor, bone }));
        assert_eq!(solve(&["d", "b", "c"]), not_a_chain(3, 1));
        assert_eq!(solve(&["c", "b", "a"]), not_a_chain(2, 1));
        assert_eq!(solve(&["a", "d", "c"]), not_a_chain(3, 2));
        // Two bones that are not parent and child go to the chain solver and are refused too.
        assert_eq!(solve(&["b", "d"]), not_a_chain(1, 3));
        // An ancestor with a bone between (not listed) is a chain: `b` keeps its rotation.
        let skip = solve(&["a", "c"]).unwrap();
        assert_eq!(rotation(&skip, "b"), 0.0);
        assert_ne!(rotation(&skip, "c"), 0.0);
        assert!(solve(&["a", "b", "c"]).is_ok());
    }

    fn overflowing_poses_are_refused_by_pose_bones_and_chain_ik() {
        // Before: `posed_bones` returned NaN and chain IK returned the pose unchanged, where
        // skinning refused the same pose.
        let rig = chain_and_branch();
        let huge = Pose::from_json(r#"{"bones":{"a":{"scale":[1e20,1e20]},"b":{"scale":[1e20,1e20]}}}"#).unwrap();
        let overflow = sprite_rig::skin::PoseError::WorldOverflow(1);
        assert_eq!(rig.posed_bones(&huge), Err(sprite_rig::rig::RigError::Pose(overflow.clone())));
        assert_eq!(
            rig.solve_ik(&huge, &names(&["a", "b", "c"]), Vec2::new(1.0, 1.0), &IkOptions::default()),
            Err(sprite_rig::rig::RigError::Ik(IkError::Pose(overflow)))
        );
        assert!(rig.skin(&huge).is_err());
    }

    fn a_skeleton_that_changes_only_parents_keeps_weights_and_unreachable_vertices() {
        // The thirteenth session: the editor's reparent kept painted weights by a document
        // round trip, which lost the unreachable vertices and the cache that moves a bone.
        let bones = |parent: &str| {
            Skeleton::from_json(&format!(
                r#"{{"bones":[{{"name":"a","head":[4,8],"tail":[12,8]}},{{"name":"b","head":[12,8],"tail":[13,8]{parent}}}]}}"#
            ))
            .unwrap()
        };
        let mut rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        rig.set_skeleton(bones(r#","parent":"a""#)).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let weights = rig.document().layers[0].weights.clone();
        let unreachable = rig.unreachable_vertices(0).to_vec();
        assert!(weights.is_some());
        assert!(!unreachable.is_empty(), "the right square has no bone");
        rig.set_skeleton(bones("")).unwrap();
        assert_eq!(rig.document().layers[0].weights, weights);
        assert_eq!(rig.unreachable_vertices(0), unreachable.as_slice());
        assert_eq!(rig.document().skeleton.bones()[1].parent, None);
        // Moving a bone afterwards still equals a full weighting.
        rig.move_bone("b", glam::Vec2::new(6.0, 4.0), glam::Vec2::new(10.0, 10.0)).unwrap();
        let mut full = rig.clone();
        full.compute_weights(&WeightOptions::default()).unwrap();
        assert_eq!(rig.document().layers[0].weights, full.document().layers[0].weights);
        // A bone moved, renamed or given another smoothness drops them, as before.
        let moved = Skeleton::from_json(r#"{"bones":[{"name":"a","head":[4,8],"tail":[12,9]},{"name":"b","head":[6,4],"tail":[10,10]}]}"#).unwrap();
        rig.set_skeleton(moved).unwrap();
        assert!(rig.document().layers[0].weights.is_none());
        assert!(rig.unreachable_vertices(0).is_empty());
    }

    fn finite_bone_transforms_that_carry_vertices_past_f32_are_refused() {
        // The thirteenth session's review: a root at the origin scaled by 3e38 has a finite
        // matrix, but a vertex 2 px away skins to 6e38; `skin` returned Infinity (and the
        // command line wrote nulls), and a long bone's tail did the same in `posed_bones`.
        let mut rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        rig.set_skeleton(Skeleton::from_json(r#"{"bones":[{"name":"root","head":[0,0],"tail":[10,0]}]}"#).unwrap())
            .unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let huge = Pose::from_json(r#"{"bones":{"root":{"scale":[3e38,3e38]}}}"#).unwrap();
        let refused = rig.skin(&huge).unwrap_err();
        assert!(
            matches!(
                refused,
                sprite_rig::rig::RigError::Pose(sprite_rig::skin::PoseError::VertexOverflow { layer: 0, .. })
            ),
            "{refused:?}"
        );
        assert!(rig.skin_layer(&huge, 0).is_err());
        assert!(rig.render_pose(&huge, 1.0).is_err());
        let tail = Pose::from_json(r#"{"bones":{"root":{"scale":[1e38,1]}}}"#).unwrap();
        assert_eq!(
            rig.posed_bones(&tail),
            Err(sprite_rig::rig::RigError::Pose(sprite_rig::skin::PoseError::WorldOverflow(0)))
        );
        // Large but representable scales still skin.
        let big = Pose::from_json(r#"{"bones":{"root":{"scale":[1e30,1e30]}}}"#).unwrap();
        assert!(rig.skin(&big).unwrap().iter().flatten().all(|v| v.is_finite()));
    }

    fn clip_time_in_f64_loops_without_losing_precision() {
        // Before: the time was narrowed to f32 before looping, so a clock of 1.7e9 s sampled
        // time 0 of every clip.
        let clip = Clip::from_json(r#"{"name":"c","duration":1,"bones":{"a":{"rotate":[{"time":0,"value":0},{"time":1,"value":360}],"shortestRotation":false}}}"#).unwrap();
        assert_eq!(clip.wrap_time_f64(1_700_000_000.25, Wrap::Loop), 0.25);
        assert_eq!(clip.wrap_time_f64(86_400.5, Wrap::Loop), 0.5);
        assert_eq!(clip.wrap_time_f64(-0.25, Wrap::Loop), 0.75);
        assert_eq!(clip.wrap_time_f64(5.0, Wrap::Clamp), 1.0);
        assert_eq!(clip.wrap_time_f64(-5.0, Wrap::Clamp), 0.0);
        assert_eq!(clip.wrap_time_f64(f64::NAN, Wrap::Loop), 0.0);
        // Just below a whole number of loops: the start again, never the duration itself.
        let t = clip.wrap_time_f64(3.0 - 1e-12, Wrap::Loop);
        assert!((0.0..1.0).contains(&t), "{t}");
        let day = 86_400.0;
        let steps: Vec<f32> = (0..6)
            .map(|f| {
                let t = clip.wrap_time_f64(day + 0.25 + f64::from(f) / 60.0, Wrap::Loop);
                clip.sample(t, Wrap::Loop).bones["a"].rotate
            })
            .collect();
        for pair in steps.windows(2) {
            assert!((pair[1] - pair[0] - 6.0).abs() < 0.01, "{steps:?}");
        }
    }

    fn clip_draw_order_applies_the_key_at_the_time() {
        // Before: draw-order keys were stored but nothing but the Spine export played them.
        let mut rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        assert_eq!(rig.split_islands(0).unwrap(), 2);
        let clip = r#"{"name":"swap","duration":1,"drawOrder":[{"time":0.5,"order":["sprite.2","sprite.1"]}]}"#;
        rig.set_clip(Clip::from_json(clip).unwrap()).unwrap();
        assert_eq!(rig.draw_order(), [0, 1]);
        assert_eq!(rig.clip_draw_order("swap", 0.25, Wrap::Loop).unwrap(), [0, 1]);
        assert_eq!(rig.clip_draw_order("swap", 0.75, Wrap::Loop).unwrap(), [1, 0]);
        assert_eq!(rig.clip_draw_order("swap", 1.25, Wrap::Loop).unwrap(), [0, 1]);
        assert_eq!(rig.clip_draw_order("swap", 7.0, Wrap::Clamp).unwrap(), [1, 0]);
        // The key takes the places of the layers it names in the rig's own order.
        rig.set_layer_display(0, 5, true).unwrap();
        assert_eq!(rig.draw_order(), [1, 0]);
        assert_eq!(rig.clip_draw_order("swap", 0.75, Wrap::Loop).unwrap(), [1, 0]);
        let clip = r#"{"name":"front","duration":1,"drawOrder":[{"time":0,"order":["sprite.1","sprite.2"]}]}"#;
        rig.set_clip(Clip::from_json(clip).unwrap()).unwrap();
        assert_eq!(rig.clip_draw_order("front", 0.0, Wrap::Loop).unwrap(), [0, 1]);
        assert!(matches!(rig.clip_draw_order("none", 0.0, Wrap::Loop), Err(sprite_rig::rig::RigError::NotFound(_))));
        assert_eq!(rig.clip("swap").unwrap().duration, 1.0);
    }

    fn skinner_refuses_non_finite_rest_positions() {
        // Before: a NaN rest position was accepted and skinned to NaN without an error.
        use sprite_rig::skin::{Influences, SkinError, Skinner};
        let influences = Influences::new(1, &[0, 0], &[1.0, 1.0], 1).unwrap();
        for bad in [f32::NAN, f32::INFINITY] {
            let e = Skinner::new(&[0.0, 0.0, 10.0, bad], &influences).err();
            assert_eq!(e, Some(SkinError::NonFiniteRest { vertex: 1 }));
        }
        assert!(Skinner::new(&[0.0, 0.0, 10.0, 0.0], &influences).is_ok());
    }
}

both_targets! {
    fn an_empty_list_of_allowed_bones_names_the_layer_when_weighting() {
        // Before: every weighting failed with "no bone may influence the mesh", naming no
        // layer (`move_bone` on a weighted document holding one too). The list itself is
        // kept, and documents holding one load, as they did.
        let mut rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        rig.set_skeleton(Skeleton::from_json(r#"{"bones":[{"name":"a","head":[4,8],"tail":[12,8]}]}"#).unwrap()).unwrap();
        rig.set_layer_bones(0, Some(names(&["a"]))).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let weighted = rig.to_json().unwrap().replacen(r#""bones":["a"]"#, r#""bones":[]"#, 1);
        let mut loaded = Rig::from_json(&weighted).unwrap();
        assert_eq!(loaded.to_json().unwrap(), weighted);
        let e = loaded.move_bone("a", Vec2::new(4.0, 9.0), Vec2::new(12.0, 9.0)).unwrap_err().to_string();
        assert!(e.contains("layer 0 (\"sprite\")") && e.contains("list no bone"), "{e}");
        rig.set_layer_bones(0, Some(Vec::new())).unwrap();
        let e = rig.compute_weights(&WeightOptions::default()).unwrap_err().to_string();
        assert!(e.contains("layer 0 (\"sprite\")"), "{e}");
        rig.set_layer_bones(0, None).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
    }
}

both_targets! {
    fn documents_that_loaded_before_this_session_still_load() {
        // A review of this session's changes: a stored weight smoothness above the new 1e6
        // bound, and a key given twice inside a layer's quality report (read leniently),
        // made documents that loaded before fail.
        let mut rig = Rig::from_rgba(40, 16, two_islands(), &MeshOptions::default()).unwrap();
        rig.set_skeleton(Skeleton::from_json(r#"{"bones":[{"name":"a","head":[4,8],"tail":[12,8]}]}"#).unwrap()).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let saved = rig.to_json().unwrap();
        assert!(saved.contains(r#""smoothness":16.0"#), "{saved}");
        let big = saved.replacen(r#""smoothness":16.0"#, r#""smoothness":2000000.0"#, 1);
        let mut loaded = Rig::from_json(&big).unwrap();
        assert_eq!(loaded.to_json().unwrap(), big);
        // Weighting again with it is what the bound refuses.
        assert!(loaded.move_bone("a", Vec2::new(4.0, 9.0), Vec2::new(12.0, 9.0)).is_err());
        assert!(saved.contains(r#""quality":{"#));
        let quality = saved.replacen(r#""quality":{"#, r#""quality":{"later":{"n":1,"n":2},"#, 1);
        assert!(Rig::from_json(&quality).is_ok());
        // Elsewhere a key given twice is still refused.
        let options = saved.replacen(r#""options":{"#, r#""options":{"editor":{"n":1,"n":2},"#, 1);
        assert!(Rig::from_json(&options).is_err());
    }
}
