//! Regressions found by the eighth session's review of the rig, document, animation and IK
//! code: each test failed before its fix. Runs natively and on wasm32.

use glam::Vec2;
use sprite_rig::animation::{Clip, Wrap};
use sprite_rig::mesh::MeshOptions;
use sprite_rig::rig::Rig;
use sprite_rig::skin::{
    chain_ik, end_effector, two_bone_ik, BoneTransform, IkError, IkOptions, Pose, RestBone,
    RestSkeleton,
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
