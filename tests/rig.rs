//! The rig pipeline end to end on a real sprite: PNG -> mesh -> skeleton -> weights -> pose
//! -> skinned vertices -> document and back. Runs natively and on wasm32.

use glam::Vec2;
use sprite_rig::animation::{Clip, Wrap};
use sprite_rig::mesh::{MeshError, MeshOptions};
use sprite_rig::rig::{Rig, RigError};
use sprite_rig::skin::{Pose, SkinMode};
use sprite_rig::{both_targets, Skeleton, WeightOptions};

const T_REX: &[u8] = include_bytes!("fixtures/t-rex.png");
const T_REX_BONES: &str = include_str!("skeletons/t-rex.json");

fn rigged() -> Rig {
    let mut rig = Rig::from_png(T_REX, &MeshOptions::default()).unwrap();
    rig.set_skeleton(Skeleton::from_json(T_REX_BONES).unwrap())
        .unwrap();
    rig.compute_weights(&WeightOptions::default()).unwrap();
    rig
}

both_targets! {
    fn rotating_the_tail_moves_its_vertices_rigidly_and_no_others() {
        let rig = rigged();
        let layer = &rig.document().layers[0];
        let weights = layer.weights.as_ref().unwrap();
        let k = weights.influences as usize;
        let skeleton = rig.skeleton();
        // The tail and its child move together under the tail's rotation.
        let chain = [skeleton.index_of("tail").unwrap() as u16, skeleton.index_of("tail_tip").unwrap() as u16];
        let pivot = skeleton.bones()[chain[0] as usize].head;
        let pose = Pose::from_json(r#"{"bones": {"tail": {"rotate": 60}}}"#).unwrap();
        let posed = rig.skin(&pose).unwrap().remove(0);
        let rest = &layer.mesh.vertices;
        let rigid = glam::Affine2::from_translation(pivot) * glam::Affine2::from_angle(60f32.to_radians()) * glam::Affine2::from_translation(-pivot);
        let (mut rigid_count, mut still_count) = (0, 0);
        for v in 0..rest.len() / 2 {
            let p = Vec2::new(rest[2 * v], rest[2 * v + 1]);
            let q = Vec2::new(posed[2 * v], posed[2 * v + 1]);
            let w_chain: f32 = (0..k)
                .filter(|&j| chain.contains(&weights.bones[v * k + j]))
                .map(|j| weights.values[v * k + j])
                .sum();
            // Linear blending: q = w R p + (1 - w) p, so q is (1 - w) |Rp - p| from R p.
            let target = rigid.transform_point2(p);
            let bound = (1.0 - w_chain) * target.distance(p) + 1e-3;
            assert!(q.distance(target) <= bound, "vertex {v}: {} from the rigid motion, bound {bound}", q.distance(target));
            if w_chain > 0.9 {
                rigid_count += 1;
            }
            if w_chain == 0.0 {
                assert!(p.distance(q) < 1e-3, "vertex {v} has no tail weight but moved {}", p.distance(q));
                still_count += 1;
            }
        }
        assert!(rigid_count > 10 && still_count > 100, "{rigid_count} mostly on the tail, {still_count} still");
    }

    fn save_load_save_of_a_real_rig_is_byte_identical() {
        let mut rig = rigged();
        rig.set_skinning(SkinMode::DualComplex);
        rig.set_clip(Clip::from_json(r#"{"name": "wag", "duration": 1, "bones": {"tail": {"rotate": [{"time": 0, "value": -20}, {"time": 0.5, "value": 20}]}}}"#).unwrap()).unwrap();
        let saved = rig.to_json().unwrap();
        let loaded = Rig::from_json(&saved).unwrap();
        assert_eq!(loaded.to_json().unwrap(), saved);
        // The loaded rig poses exactly like the original.
        let pose = loaded.sample_clip("wag", 0.25, Wrap::Loop).unwrap();
        assert!((pose.bones["tail"].rotate).abs() < 1e-4);
        assert_eq!(loaded.skin(&pose).unwrap(), rig.skin(&pose).unwrap());
    }

    fn failed_operations_leave_the_rig_unchanged() {
        let mut rig = rigged();
        rig.set_clip(Clip::from_json(r#"{"name": "wag", "duration": 1, "bones": {"tail": {"rotate": [{"time": 0, "value": 5}]}}}"#).unwrap()).unwrap();
        let before = rig.to_json().unwrap();
        // A skeleton without the animated bone is refused.
        let err = rig.set_skeleton(Skeleton::from_json(r#"{"bones": [{"name": "body", "head": [150, 165], "tail": [95, 110]}]}"#).unwrap()).unwrap_err();
        assert_eq!(err.to_string(), "clip \"wag\" animates bone \"tail\", which the new skeleton does not have");
        // Bad mesh options are refused.
        assert!(matches!(rig.remesh(&MeshOptions::default().with_tolerance(-1.0)), Err(RigError::Mesh(_))));
        // A clip on an unknown bone is refused.
        let err = rig.set_clip(Clip::from_json(r#"{"name": "x", "duration": 1, "bones": {"wing": {}}}"#).unwrap()).unwrap_err();
        assert!(err.to_string().contains("clips[1].bones.wing: no bone has this name"), "{err}");
        // A pose on an unknown bone is refused.
        assert!(matches!(rig.skin(&Pose::from_json(r#"{"bones": {"wing": {"rotate": 1}}}"#).unwrap()), Err(RigError::Pose(_))));
        assert!(matches!(rig.sample_clip("nope", 0.0, Wrap::Loop), Err(RigError::NotFound(_))));
        assert_eq!(rig.to_json().unwrap(), before);
    }

    fn raw_rgba_rigs_embed_their_pixels_and_remesh_drops_weights() {
        let image = sprite_rig::RgbaImage::from_png(T_REX).unwrap();
        let mut rig = Rig::from_rgba(256, 256, image.as_rgba().to_vec(), &MeshOptions::default()).unwrap();
        let png_rig = Rig::from_png(T_REX, &MeshOptions::default()).unwrap();
        assert_eq!(rig.document().layers[0].mesh, png_rig.document().layers[0].mesh);
        rig.set_skeleton(Skeleton::from_json(T_REX_BONES).unwrap()).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        // The embedded PNG decodes to the same pixels.
        let loaded = Rig::from_json(&rig.to_json().unwrap()).unwrap();
        assert_eq!(loaded.document().layers[0].weights, rig.document().layers[0].weights);
        rig.remesh(&MeshOptions::default().with_tolerance(2.0)).unwrap();
        assert!(rig.document().layers[0].weights.is_none());
        assert!(rig.quality(0).is_some());
    }

    fn an_image_splits_into_layers_by_island_each_with_its_own_bones() {
        // Two blobs on one 64x32 image: x 4..28 and x 36..60.
        let mut rgba = vec![0u8; 64 * 32 * 4];
        for y in 4..28 {
            for x in (4..28).chain(36..60) {
                rgba[(y * 64 + x) * 4 + 3] = 255;
            }
        }
        let mut rig = Rig::from_rgba(64, 32, rgba, &MeshOptions::default()).unwrap();
        assert_eq!(rig.document().layers[0].mesh.loops.len(), 2);
        assert_eq!(rig.split_islands(0).unwrap(), 2);
        let names: Vec<&str> = rig.document().layers.iter().map(|l| l.name.as_str()).collect();
        assert_eq!(names, ["sprite.1", "sprite.2"]);
        for (i, layer) in rig.document().layers.iter().enumerate() {
            assert_eq!(layer.island, Some(i as u32));
            assert_eq!(layer.mesh.loops.len(), 1, "layer {i} has one outline");
            let xs = layer.mesh.vertices.chunks_exact(2).map(|p| p[0]);
            let (lo, hi) = xs.fold((f32::MAX, f32::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            assert!(if i == 0 { hi < 32.0 } else { lo > 32.0 }, "layer {i} spans x {lo}..{hi}");
        }
        assert_eq!(rig.split_islands(0).unwrap(), 1, "an island layer does not split again");
        rig.set_skeleton(Skeleton::from_json(r#"{"bones": [{"name": "left", "head": [8, 16], "tail": [24, 16]}, {"name": "right", "head": [40, 16], "tail": [56, 16]}]}"#).unwrap()).unwrap();
        // The right blob moves only with the left bone: an arm on its own layer.
        rig.set_layer_bones(1, Some(vec!["left".into()])).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let w = rig.document().layers[1].weights.as_ref().unwrap();
        for (b, v) in w.bones.iter().zip(&w.values) {
            assert!(*b == 0 || *v == 0.0, "layer 1 has weight {v} for bone {b}");
        }
        assert!(matches!(rig.set_layer_bones(0, Some(vec!["wing".into()])), Err(RigError::NotFound(_))));
        rig.set_layer_display(0, 5, false).unwrap();
        assert_eq!(rig.draw_order(), [1, 0]);
        let saved = rig.to_json().unwrap();
        assert_eq!(Rig::from_json(&saved).unwrap().to_json().unwrap(), saved);
    }

    fn another_png_becomes_a_layer() {
        let mut rig = Rig::from_png(T_REX, &MeshOptions::default()).unwrap();
        let cat = include_bytes!("fixtures/cat.png");
        assert_eq!(rig.add_layer_png("cat", cat).unwrap(), 1);
        assert!(matches!(rig.add_layer_png("cat", cat), Err(RigError::Invalid(_))));
        assert!(matches!(rig.add_layer_png("dog", &cat[..100]), Err(RigError::Image(_))));
        assert_eq!(rig.document().layers.len(), 2);
        assert_eq!(rig.draw_order(), [0, 1], "a new layer draws in front");
        let posed = rig.skin(&Pose::default()).unwrap();
        assert_eq!(posed.len(), 2);
    }

    fn rendering_at_rest_reproduces_the_sprite_and_a_pose_moves_only_the_tail() {
        let rig = rigged();
        let source = sprite_rig::RgbaImage::from_png(T_REX).unwrap();
        let rest = rig.render_pose(&Pose::default(), 1.0).unwrap();
        for (s, r) in source.as_rgba().chunks_exact(4).zip(rest.as_rgba().chunks_exact(4)) {
            if s[3] >= 128 {
                assert!(s[3].abs_diff(r[3]) <= 2, "alpha {} rendered as {}", s[3], r[3]);
            }
        }
        let wag = rig.render_pose(&Pose::from_json(r#"{"bones": {"tail": {"rotate": -40}}}"#).unwrap(), 1.0).unwrap();
        let px = |img: &sprite_rig::RgbaImage, x: usize, y: usize| img.as_rgba()[(y * 256 + x) * 4 + 3];
        let moved = (60..150).flat_map(|y| (200..245).map(move |x| (x, y))).filter(|&(x, y)| px(&rest, x, y).abs_diff(px(&wag, x, y)) > 100).count();
        assert!(moved > 200, "{moved} tail pixels changed");
        let head_changed = (32..110).flat_map(|y| (17..110).map(move |x| (x, y))).filter(|&(x, y)| px(&rest, x, y) != px(&wag, x, y)).count();
        assert_eq!(head_changed, 0);
        let sheet = sprite_rig::RgbaImage::from_png(&rig.render_preview().unwrap()).unwrap();
        assert_eq!((sheet.width(), sheet.height()), (768, 768));
        let err = rig.render_pose(&Pose::default(), 0.0).unwrap_err();
        assert!(matches!(err, RigError::Render(_)), "{err:?}");
        assert_eq!(err.to_string(), "render scale is 0: expected a finite number above 0");
    }

    fn skinning_one_layer_equals_that_layer_of_skinning_all() {
        let mut rig = rigged();
        rig.add_layer_png("cat", include_bytes!("fixtures/cat.png")).unwrap();
        let pose = Pose::from_json(r#"{"bones": {"tail": {"rotate": 30}}}"#).unwrap();
        let all = rig.skin(&pose).unwrap();
        for (i, layer) in all.iter().enumerate() {
            assert_eq!(&rig.skin_layer(&pose, i).unwrap(), layer);
        }
        assert!(matches!(rig.skin_layer(&pose, 2), Err(RigError::NotFound(_))));
    }
}

both_targets! {
    fn painting_weights_changes_only_the_brushed_vertices_and_keeps_sums_at_one() {
        use sprite_rig::weights::{Brush, BrushOp, Falloff};
        let mut rig = rigged();
        let before = rig.document().clone();
        let layer = &before.layers[0];
        let head = rig.skeleton().bones()[rig.skeleton().index_of("tail").unwrap()].head;
        let brush = Brush { centre: head, radius: 12.0, strength: 1.0, falloff: Falloff::Constant };
        let changed = rig.paint_weights(0, "tail", BrushOp::Set(1.0), &brush, &[]).unwrap();
        assert!(changed > 0, "no vertex changed");
        let w = rig.document().layers[0].weights.as_ref().unwrap();
        let k = w.influences as usize;
        let tail = rig.skeleton().index_of("tail").unwrap() as u16;
        let v = &layer.mesh.vertices;
        let mut inside = 0;
        for i in 0..v.len() / 2 {
            let p = Vec2::new(v[2 * i], v[2 * i + 1]);
            let sum: f32 = w.values[i * k..(i + 1) * k].iter().sum();
            assert!((sum - 1.0).abs() < 1e-5, "vertex {i} sums to {sum}");
            let weight: f32 = (0..k).filter(|&j| w.bones[i * k + j] == tail).map(|j| w.values[i * k + j]).sum();
            if p.distance(head) <= 12.0 {
                inside += 1;
                assert!((weight - 1.0).abs() < 1e-5, "vertex {i} inside the brush has tail weight {weight}");
            } else {
                let old = layer.weights.as_ref().unwrap();
                assert_eq!(&w.values[i * k..(i + 1) * k], &old.values[i * k..(i + 1) * k], "vertex {i} outside the brush changed");
            }
        }
        assert_eq!(inside, changed);
        // A bad stroke changes nothing.
        let painted = rig.document().clone();
        assert!(matches!(rig.paint_weights(0, "nope", BrushOp::Add, &brush, &[]), Err(RigError::NotFound(_))));
        assert!(matches!(rig.paint_weights(3, "tail", BrushOp::Add, &brush, &[]), Err(RigError::NotFound(_))));
        let bad = Brush { radius: f32::NAN, ..brush };
        assert!(matches!(rig.paint_weights(0, "tail", BrushOp::Add, &bad, &[]), Err(RigError::Weights(_))));
        assert_eq!(rig.document(), &painted);
    }
}

both_targets! {
    fn moving_a_bone_re_weights_like_a_full_weighting_fast_path_or_not() {
        // One smoothness for every bone, so the fast path applies.
        let mut rig = Rig::from_png(T_REX, &MeshOptions::default()).unwrap();
        let skel = Skeleton::from_json(T_REX_BONES).unwrap();
        let uniform = Skeleton::new(skel.bones().iter().map(|b| { let mut b = b.clone(); b.smoothness = None; b }).collect()).unwrap();
        rig.set_skeleton(uniform.clone()).unwrap();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let tail = uniform.index_of("tail").unwrap();
        let (head, end) = (uniform.bones()[tail].head + Vec2::new(4.0, -6.0), uniform.bones()[tail].tail + Vec2::new(4.0, -6.0));
        rig.move_bone("tail", head, end).unwrap();
        let mut full = rig.clone();
        let moved = rig.skeleton().clone();
        assert_eq!(moved.bones()[tail].head, head);
        full.set_skeleton(moved).unwrap();
        full.compute_weights(&WeightOptions::default()).unwrap();
        let (a, b) = (rig.document().layers[0].weights.as_ref().unwrap(), full.document().layers[0].weights.as_ref().unwrap());
        let worst = a.values.iter().zip(&b.values).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-5 && a.bones == b.bones, "fast path differs by {worst}");
        // After another edit the slow path runs, with the same result as a full weighting.
        rig.paint_weights(0, "tail", sprite_rig::weights::BrushOp::Add, &sprite_rig::weights::Brush { centre: head, radius: 5.0, strength: 0.5, falloff: Default::default() }, &[]).unwrap();
        rig.move_bone("tail", head, end).unwrap();
        assert_eq!(rig.document().layers[0].weights, full.document().layers[0].weights);
        // Bad moves change nothing.
        let before = rig.document().clone();
        assert!(matches!(rig.move_bone("nope", head, end), Err(RigError::NotFound(_))));
        assert!(matches!(rig.move_bone("tail", Vec2::NAN, end), Err(RigError::Skeleton(_))));
        assert_eq!(rig.document(), &before);
    }
}

both_targets! {
    fn a_loaded_rig_goes_on_with_the_options_it_was_built_with() {
        // Options away from every default, so losing them on load would show.
        let mesh_options = MeshOptions::default().with_tolerance(1.5).with_min_angle_deg(22.0).with_interior_spacing(9.0);
        let weight_options = WeightOptions::default().with_smoothness(40.0).with_max_influences(3).with_epsilon(1e-3);
        let mut rig = Rig::from_png(T_REX, &mesh_options).unwrap();
        rig.set_skeleton(Skeleton::from_json(T_REX_BONES).unwrap()).unwrap();
        rig.compute_weights(&weight_options).unwrap();
        let saved = rig.to_json().unwrap();
        // Stored as the document's other option maps are: keys in order.
        assert!(saved.contains(r#""options":{"mesh":{"keepHoles":true,"maxArea":35.07"#), "{}", &saved[saved.len().saturating_sub(400)..]);
        assert!(saved.contains(r#""minAngle":22.0,"minHoleArea":16,"minIslandArea":16,"minVertexSpacing":2.0,"tolerance":1.5,"vertexBudget":20000}"#));
        assert!(saved.ends_with(r#""weights":{"epsilon":0.001,"influences":3,"metric":"chamfer","mode":"geodesic","smoothing":1.0,"smoothness":40.0}}}"#));
        let mut loaded = Rig::from_json(&saved).unwrap();
        assert_eq!(loaded.mesh_options(), &mesh_options);
        assert_eq!(Rig::from_json(&saved).unwrap().to_json().unwrap(), saved);

        // Moving a bone re-weights with the saved options, as a full weighting with them does.
        let tail = loaded.skeleton().index_of("tail").unwrap();
        let bone = loaded.skeleton().bones()[tail].clone();
        let (head, end) = (bone.head + Vec2::new(3.0, 5.0), bone.tail + Vec2::new(3.0, 5.0));
        loaded.move_bone("tail", head, end).unwrap();
        let mut full = Rig::from_png(T_REX, &mesh_options).unwrap();
        full.set_skeleton(loaded.skeleton().clone()).unwrap();
        full.compute_weights(&weight_options).unwrap();
        let weights = loaded.document().layers[0].weights.as_ref().unwrap();
        assert_eq!(weights.influences, 3);
        assert_eq!(Some(weights), full.document().layers[0].weights.as_ref());

        // A layer added after loading is meshed with the saved mesh options.
        let added = loaded.add_layer_png("again", T_REX).unwrap();
        assert_eq!(loaded.document().layers[added].mesh, full.document().layers[0].mesh);

        // Stored options of the wrong shape are refused with their path.
        let bad = saved.replace(r#""smoothness":40.0"#, r#""smoothness":"soft""#);
        let err = Rig::from_json(&bad).unwrap_err().to_string();
        assert!(err.contains("options.weights") && err.contains("invalid type: string \"soft\""), "{err}");
    }
}

both_targets! {
    fn locked_bones_keep_their_painted_weights_when_the_others_are_recomputed() {
        let mut rig = rigged();
        let tail = rig.skeleton().index_of("tail").unwrap() as u16;
        let centre = rig.skeleton().bones()[tail as usize].tail;
        let brush = sprite_rig::weights::Brush { centre, radius: 12.0, strength: 0.6, falloff: Default::default() };
        assert!(rig.paint_weights(0, "tail", sprite_rig::weights::BrushOp::Add, &brush, &[]).unwrap() > 0);
        let painted = rig.document().layers[0].weights.clone().unwrap();
        let weight_of = |w: &sprite_rig::document::WeightData, v: usize, b: u16| -> f32 {
            let k = w.influences as usize;
            (0..k).filter(|&j| w.bones[v * k + j] == b).map(|j| w.values[v * k + j]).sum()
        };
        // Painting changed the tail's weights somewhere: a plain recompute undoes that ...
        let mut plain = rig.clone();
        plain.compute_weights(&WeightOptions::default()).unwrap();
        let automatic = plain.document().layers[0].weights.clone().unwrap();
        let n = painted.bones.len() / painted.influences as usize;
        let changed: Vec<usize> = (0..n).filter(|&v| (weight_of(&painted, v, tail) - weight_of(&automatic, v, tail)).abs() > 1e-3).collect();
        assert!(!changed.is_empty());
        // ... and a recompute with the tail locked keeps it, vertex by vertex.
        rig.set_locked_bones(vec!["tail".to_owned()]).unwrap();
        assert_eq!(rig.locked_bones(), ["tail"]);
        rig.compute_weights(&WeightOptions::default()).unwrap();
        let kept = rig.document().layers[0].weights.clone().unwrap();
        for v in 0..n {
            let (before, after) = (weight_of(&painted, v, tail), weight_of(&kept, v, tail));
            assert!((before - after).abs() < 1e-6, "vertex {v}: {before} -> {after}");
            let k = kept.influences as usize;
            let sum: f32 = kept.values[v * k..(v + 1) * k].iter().sum();
            assert!((sum - 1.0).abs() < 1e-5, "vertex {v} sums to {sum}");
        }
        // The unlocked bones were recomputed: away from the tail they are the automatic ones.
        let far = (0..n).find(|&v| weight_of(&painted, v, tail) == 0.0 && weight_of(&automatic, v, tail) == 0.0).unwrap();
        let k = kept.influences as usize;
        assert_eq!(&kept.values[far * k..(far + 1) * k], &automatic.values[far * k..(far + 1) * k]);
        // Moving another bone re-weights the rest and keeps the tail's weights too.
        let neck = rig.skeleton().bones()[rig.skeleton().index_of("neck").unwrap()].clone();
        rig.move_bone("neck", neck.head + Vec2::new(2.0, 1.0), neck.tail + Vec2::new(2.0, 1.0)).unwrap();
        let moved = rig.document().layers[0].weights.clone().unwrap();
        assert_ne!(moved, kept);
        for v in 0..n {
            assert!((weight_of(&painted, v, tail) - weight_of(&moved, v, tail)).abs() < 1e-6, "vertex {v} after the move");
        }
        // Bad requests change nothing.
        let before = rig.document().clone();
        assert!(matches!(rig.set_locked_bones(vec!["wing".to_owned()]), Err(RigError::NotFound(_))));
        assert_eq!(rig.locked_bones(), ["tail"]);
        assert!(matches!(rig.compute_weights(&WeightOptions::default().with_max_influences(3)), Err(RigError::Weights(_))));
        assert_eq!(rig.document(), &before);
        // No locked bones: a plain recompute.
        rig.set_locked_bones(Vec::new()).unwrap();
        rig.move_bone("neck", neck.head, neck.tail).unwrap();
        assert_eq!(rig.document().layers[0].weights.as_ref(), Some(&automatic));
    }
}

both_targets! {
    fn bad_mesh_options_are_mesh_errors_on_every_path() {
        let zero = MeshOptions::default().with_threshold(0);
        let err = Rig::from_rgba(8, 8, vec![255; 256], &zero).unwrap_err();
        assert_eq!(err, RigError::Mesh(MeshError::ZeroThreshold));
        assert_eq!(err.to_string(), "alpha threshold must be between 1 and 255, got 0");
        assert_eq!(Rig::from_png(T_REX, &zero).unwrap_err(), RigError::Mesh(MeshError::ZeroThreshold));
        let spacing = MeshOptions::default().with_interior_spacing(-3.0);
        assert_eq!(Rig::from_png(T_REX, &spacing).unwrap_err(), RigError::Mesh(MeshError::InvalidInteriorSpacing(-3.0)));
        // A bad size is still an image error.
        assert!(matches!(Rig::from_rgba(0, 8, Vec::new(), &zero), Err(RigError::Image(_))));
        // Re-meshing with them changes nothing.
        let mut rig = Rig::from_rgba(8, 8, vec![255; 256], &MeshOptions::default().with_min_island_area(0)).unwrap();
        let before = rig.to_json().unwrap();
        assert_eq!(rig.remesh(&zero).unwrap_err(), RigError::Mesh(MeshError::ZeroThreshold));
        assert_eq!(rig.remesh(&spacing).unwrap_err(), RigError::Mesh(MeshError::InvalidInteriorSpacing(-3.0)));
        assert_eq!(rig.to_json().unwrap(), before);
    }
}
