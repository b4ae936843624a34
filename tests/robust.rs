//! Issue 11: every documented limit is refused with a typed error naming the limit and the
//! value, before the work starts, and the rig is unchanged after; plus regression tests for
//! what the fuzz targets (`fuzz/`) found. Runs natively and on wasm32.

use sprite_rig::animation::{AnimationError, BoneTrack, Clip, Key};
use sprite_rig::both_targets;
use sprite_rig::document::{DocumentError, RigDocument};
use sprite_rig::limits::{Limit, LimitError, MAX_CLIP_KEYS, MAX_TRIANGLES, MAX_VERTICES};
use sprite_rig::rig::{Rig, RigError};
use sprite_rig::{build_mesh, Mask, MeshError, MeshOptions, RgbaImage};

/// A small opaque square rig (12x12, square 2..10).
fn square_rig() -> Rig {
    let (w, h) = (12u32, 12u32);
    let mut rgba = vec![0u8; (w * h * 4) as usize];
    for y in 2..10 {
        for x in 2..10 {
            rgba[((y * w + x) * 4 + 3) as usize] = 255;
        }
    }
    Rig::from_rgba(w, h, rgba, &MeshOptions::default()).unwrap()
}

/// A clip with `n` rotate keys on bone `root`, 1 ms apart.
fn clip_with_keys(n: usize) -> Clip {
    let mut clip = Clip::new("many", n as f32);
    let track = BoneTrack {
        rotate: (0..n)
            .map(|i| Key {
                time: i as f32 * 0.001,
                value: 0.0,
                interpolation: Default::default(),
            })
            .collect(),
        ..BoneTrack::default()
    };
    clip.bones.insert("root".into(), track);
    clip
}

both_targets! {
    fn a_vertex_budget_over_the_vertex_limit_is_refused_before_meshing() {
        let mask = Mask::from_alpha(4, 4, vec![255; 16], 128).unwrap();
        let options = MeshOptions::default().with_vertex_budget(MAX_VERTICES + 1);
        let err = build_mesh(&mask, &options).unwrap_err();
        assert_eq!(
            err,
            MeshError::Limit(LimitError {
                limit: Limit::VertexBudget,
                value: MAX_VERTICES as u64 + 1,
                max: MAX_VERTICES as u64,
            })
        );
        assert_eq!(
            err.to_string(),
            "mesh too large: vertex budget limit exceeded: 1000001 is over the maximum of 1000000"
        );
        // The largest budget allowed is accepted.
        let ok = MeshOptions::default().with_vertex_budget(MAX_VERTICES);
        assert!(build_mesh(&mask, &ok).is_ok());
        // Through the rig, the rig is unchanged.
        let mut rig = square_rig();
        let before = rig.to_json().unwrap();
        let err = rig.remesh(&options).unwrap_err();
        assert!(matches!(err, RigError::Mesh(MeshError::Limit(l)) if l.limit == Limit::VertexBudget));
        assert_eq!(rig.to_json().unwrap(), before);
    }

    fn too_many_triangles_in_a_document_is_a_limit_error() {
        let rig = square_rig();
        let mut doc: RigDocument = rig.document().clone();
        doc.layers[0].mesh.triangles = vec![0; 3 * (MAX_TRIANGLES + 1)];
        let err = doc.validate().unwrap_err();
        assert_eq!(
            err,
            DocumentError::Limit(LimitError {
                limit: Limit::Triangles,
                value: MAX_TRIANGLES as u64 + 1,
                max: MAX_TRIANGLES as u64,
            })
        );
        assert_eq!(
            err.to_string(),
            "rig document too large: triangles limit exceeded: 2000001 is over the maximum of 2000000"
        );
        // Exactly at the limit only the usual checks apply (these triangles are valid indices).
        doc.layers[0].mesh.triangles = vec![0; 3 * MAX_TRIANGLES];
        assert!(doc.validate().is_ok());
    }

    fn too_many_clip_keys_is_a_limit_error_for_clips_and_documents() {
        let err = clip_with_keys(MAX_CLIP_KEYS + 1).validate().unwrap_err();
        assert_eq!(
            err,
            AnimationError::Limit(LimitError {
                limit: Limit::ClipKeys,
                value: MAX_CLIP_KEYS as u64 + 1,
                max: MAX_CLIP_KEYS as u64,
            })
        );
        assert_eq!(
            err.to_string(),
            "clip too large: clip keys limit exceeded: 100001 is over the maximum of 100000"
        );
        assert!(clip_with_keys(MAX_CLIP_KEYS).validate().is_ok());
        // In a document the limit stays a limit, not a generic invalid clip.
        let mut doc = square_rig().document().clone();
        doc.skeleton = sprite_rig::Skeleton::from_json(
            r#"{"bones": [{"name": "root", "head": [2, 2], "tail": [10, 10]}]}"#,
        )
        .unwrap();
        doc.clips.push(clip_with_keys(MAX_CLIP_KEYS + 1));
        let err = doc.validate().unwrap_err();
        assert!(matches!(err, DocumentError::Limit(l) if l.limit == Limit::ClipKeys), "{err}");
        // Rig::set_clip leaves the rig as it was.
        let mut rig = Rig::from_document(square_rig().document().clone()).unwrap();
        rig.set_skeleton(doc.skeleton.clone()).unwrap();
        let before = rig.to_json().unwrap();
        assert!(rig.set_clip(clip_with_keys(MAX_CLIP_KEYS + 1)).is_err());
        assert_eq!(rig.to_json().unwrap(), before);
    }

    fn an_outline_over_the_vertex_limit_is_refused_before_triangulation() {
        // A 1000x1000 checkerboard: one island (opaque pixels touch at corners) with
        // 500 000 one-pixel holes of 4 outline vertices each, over a million in all.
        let (w, h) = (1000u32, 1000u32);
        let alpha: Vec<u8> = (0..w * h)
            .map(|i| if (i % w + i / w) % 2 == 0 { 255 } else { 0 })
            .collect();
        let mask = Mask::from_alpha(w, h, alpha, 128).unwrap();
        let options = MeshOptions::default().with_min_hole_area(0).with_min_island_area(0);
        let err = build_mesh(&mask, &options).unwrap_err();
        match err {
            MeshError::Limit(l) => {
                assert_eq!(l.limit, Limit::Vertices);
                assert!(l.value > MAX_VERTICES as u64, "{l}");
            }
            other => panic!("expected a vertices limit, got {other}"),
        }
    }

    fn weight_arrays_over_the_vertex_limit_are_refused_while_parsing() {
        // `weights.bones` and `values` were read whole before their length was checked
        // (their length depends on `influences`, which may come later in the object): a
        // document of 125 million weight numbers took gigabytes before its error. Past
        // 8 entries (the most influences) per vertex of the limit, the rest is only counted.
        let over = 8 * MAX_VERTICES + 1;
        for field in ["values", "bones"] {
            let mut numbers = "0,".repeat(over);
            numbers.pop();
            let other = if field == "values" { "bones" } else { "values" };
            let json = format!(
                r#"{{"format":"sprite-rig","version":1,"width":4,"height":4,"skeleton":{{"bones":[]}},
                "layers":[{{"name":"a","mesh":{{"vertices":[],"uvs":[],"triangles":[]}},
                "weights":{{"{field}":[{numbers}],"{other}":[],"influences":8}}}}]}}"#
            );
            match RigDocument::from_json(&json) {
                Err(DocumentError::Limit(l)) => {
                    assert_eq!(l.limit, Limit::Vertices, "{field}");
                    assert_eq!(l.value, MAX_VERTICES as u64 + 1, "{field}");
                }
                other => panic!("{field}: expected a vertices limit, got {other:?}"),
            }
        }
    }

    fn a_huge_png_header_is_refused_at_once_through_the_rig() {
        // Signature, IHDR of 100000x100000 RGBA8, then nothing: refused from the header.
        let mut png = vec![0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n', 0, 0, 0, 13];
        png.extend_from_slice(b"IHDR");
        png.extend_from_slice(&100_000u32.to_be_bytes());
        png.extend_from_slice(&100_000u32.to_be_bytes());
        png.extend_from_slice(&[8, 6, 0, 0, 0, 0, 0, 0, 0]);
        let err = Rig::from_png(&png, &MeshOptions::default()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "image too large: image side limit exceeded: 100000 is over the maximum of 16384"
        );
        assert!(RgbaImage::from_png(&png).is_err());
    }
}

both_targets! {
    /// Found by `robust_props::the_rest_pose_returns_the_rest_positions`: with a bone far
    /// from the origin, `world * inverse(world)` in f32 is not the identity, so the rest
    /// pose moved a vertex at the origin by 0.007 px. Bones at rest (with their ancestors)
    /// now get the exact identity.
    fn the_rest_pose_gives_back_the_rest_positions_exactly_far_from_the_origin() {
        let mut doc = square_rig().document().clone();
        doc.skeleton = sprite_rig::Skeleton::from_json(
            r#"{"bones": [{"name": "far", "head": [98765.4, -45678.9], "tail": [12345.6, 7.5]},
                {"name": "child", "parent": "far", "head": [3.3, 99999.1], "tail": [0, 0]}]}"#,
        )
        .unwrap();
        let n = doc.layers[0].mesh.vertex_count();
        doc.layers[0].weights = Some(sprite_rig::document::WeightData {
            influences: 2,
            bones: (0..n).flat_map(|_| [0u16, 1]).collect(),
            values: (0..n).flat_map(|_| [0.5f32, 0.5]).collect(),
        });
        let mut rig = Rig::from_document(doc).unwrap();
        for mode in [sprite_rig::skin::SkinMode::Linear, sprite_rig::skin::SkinMode::DualComplex] {
            rig.set_skinning(mode);
            let rest = rig.document().layers[0].mesh.vertices.clone();
            let posed = rig.skin_layer(&sprite_rig::skin::Pose::default(), 0).unwrap();
            assert_eq!(posed, rest, "{mode:?}");
            // A posed child under a resting parent still moves.
            let moved = rig
                .skin_layer(&sprite_rig::skin::Pose::from_json(r#"{"bones": {"child": {"rotate": 90}}}"#).unwrap(), 0)
                .unwrap();
            assert_ne!(moved, rest);
        }
    }
}

both_targets! {
    /// Found by the `rgba_mesh_weights` fuzz target: a bone smoothness so small (a valid,
    /// positive, finite 1e-40) that every distance key overflows to infinity made the
    /// distance queue's bucket index saturate, then overflow `cur + ring` (a panic in debug
    /// builds, an endless loop with wrapping arithmetic in release builds). The weights
    /// now come out, normalized and finite.
    fn a_tiny_bone_smoothness_gives_weights_instead_of_an_overflow() {
        for smoothness in [1e-40f32, 1e-30, f32::MIN_POSITIVE] {
            let mut rig = square_rig();
            let skeleton = sprite_rig::Skeleton::new(vec![
                sprite_rig::Bone::new("a", glam::Vec2::new(3.0, 3.0), glam::Vec2::new(8.0, 3.0))
                    .with_smoothness(smoothness),
                sprite_rig::Bone::new("b", glam::Vec2::new(3.0, 8.0), glam::Vec2::new(8.0, 8.0)),
            ])
            .unwrap();
            rig.set_skeleton(skeleton).unwrap();
            for metric in [sprite_rig::Metric::Chamfer, sprite_rig::Metric::Manhattan] {
                rig.compute_weights(&sprite_rig::WeightOptions::default().with_metric(metric))
                    .unwrap();
                let w = rig.document().layers[0].weights.as_ref().unwrap();
                let k = w.influences as usize;
                for chunk in w.values.chunks(k) {
                    assert!(chunk.iter().all(|v| v.is_finite() && *v >= 0.0));
                    let sum: f32 = chunk.iter().sum();
                    assert!((sum - 1.0).abs() < 1e-4, "{smoothness}: sum {sum}");
                }
            }
        }
    }
}

both_targets! {
    /// Found by the `rgba_mesh_weights` fuzz target: with every bone's key infinite at a
    /// vertex (distance over a 1e-40 px smoothness), `exp(-(key - min))` was NaN for all
    /// of them, so the vertex got no weight at all; the rig then refused to save ("weights
    /// of vertex 0 sum to 0"). Such a vertex now goes to the bones tied at the smallest key.
    fn a_vertex_whose_keys_all_overflow_still_gets_weights_and_the_rig_saves() {
        for mode in [sprite_rig::WeightMode::Geodesic, sprite_rig::WeightMode::Smoothed] {
            let mut rig = square_rig();
            let skeleton = sprite_rig::Skeleton::new(vec![sprite_rig::Bone::new(
                "a",
                glam::Vec2::new(3.0, 3.0),
                glam::Vec2::new(8.0, 3.0),
            )
            .with_smoothness(1e-40)])
            .unwrap();
            rig.set_skeleton(skeleton).unwrap();
            rig.compute_weights(&sprite_rig::WeightOptions::default().with_mode(mode))
                .unwrap();
            let w = rig.document().layers[0].weights.as_ref().unwrap();
            let k = w.influences as usize;
            for chunk in w.values.chunks(k) {
                let sum: f32 = chunk.iter().sum();
                assert!((sum - 1.0).abs() < 1e-4, "{mode:?}: sum {sum}");
            }
            let saved = rig.to_json().unwrap();
            assert_eq!(Rig::from_json(&saved).unwrap().to_json().unwrap(), saved);
        }
    }
}

both_targets! {
    /// Found by the `rgba_mesh_weights` fuzz target: a bone head 2.5e24 px away made the
    /// f32 point-to-segment distance inf / inf = NaN, the vertex got no weight and the rig
    /// could not be saved. `segment_distance` now works in f64.
    fn smoothed_weights_with_a_bone_far_away_still_sum_to_one() {
        let rig_options = MeshOptions::default().with_min_island_area(0);
        let mut rig = Rig::from_rgba(1, 1, vec![255, 255, 255, 255], &rig_options).unwrap();
        let skeleton = sprite_rig::Skeleton::new(vec![sprite_rig::Bone::new(
            "far",
            glam::Vec2::new(2.568_378_8e24, 0.0),
            glam::Vec2::new(-0.01, -0.01),
        )
        .with_smoothness(14.1)])
        .unwrap();
        rig.set_skeleton(skeleton).unwrap();
        let options = sprite_rig::WeightOptions::default()
            .with_mode(sprite_rig::WeightMode::Smoothed)
            .with_smoothness(18.8)
            .with_smoothing(1.88)
            .with_max_influences(5)
            .with_epsilon(0.141);
        rig.compute_weights(&options).unwrap();
        let w = rig.document().layers[0].weights.as_ref().unwrap();
        let k = w.influences as usize;
        assert!(!w.values.is_empty());
        for chunk in w.values.chunks(k) {
            let sum: f32 = chunk.iter().sum();
            assert!((sum - 1.0).abs() < 1e-4, "sum {sum}");
        }
        let saved = rig.to_json().unwrap();
        assert_eq!(Rig::from_json(&saved).unwrap().to_json().unwrap(), saved);
    }
}
