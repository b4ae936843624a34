//! `Rig::compute_layer_weights`: weighting some layers keeps the others' weights (painted
//! ones too) and their unreachable vertices, and what it computes equals a full weighting.
//! Runs natively and on wasm32.

use glam::Vec2;
use sprite_rig::mask::RgbaImage;
use sprite_rig::mesh::MeshOptions;
use sprite_rig::render::encode_png;
use sprite_rig::rig::{Rig, RigError};
use sprite_rig::weights::{Brush, BrushOp, Falloff};
use sprite_rig::{both_targets, Skeleton, WeightOptions};

/// Two layers of the same 60x16 image, three separate opaque squares (x 2..14, 24..36,
/// 46..58): bone `a` in the first square, `b` in the second, none in the third, whose
/// vertices no bone reaches.
fn two_layers() -> Rig {
    let (w, h) = (60u32, 16u32);
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let inside = (2..14).contains(&y)
                && ((2..14).contains(&x) || (24..36).contains(&x) || (46..58).contains(&x));
            rgba.extend_from_slice(&[200, 100, 50, if inside { 255 } else { 0 }]);
        }
    }
    let png = encode_png(&RgbaImage::from_rgba(w, h, rgba.clone()).unwrap()).unwrap();
    let mut rig = Rig::from_rgba(w, h, rgba, &MeshOptions::default()).unwrap();
    assert_eq!(rig.add_layer_png("copy", &png).unwrap(), 1);
    let skeleton = r#"{"bones": [{"name": "a", "head": [4, 8], "tail": [12, 8]}, {"name": "b", "head": [26, 8], "tail": [34, 8]}]}"#;
    rig.set_skeleton(Skeleton::from_json(skeleton).unwrap())
        .unwrap();
    rig
}

fn paint(rig: &mut Rig, layer: usize) {
    let brush = Brush {
        centre: Vec2::new(8.0, 8.0),
        radius: 40.0,
        strength: 0.5,
        falloff: Falloff::Constant,
    };
    assert!(
        rig.paint_weights(layer, "b", BrushOp::Set(0.5), &brush, &[])
            .unwrap()
            > 0
    );
}

fn names(list: &[&str]) -> Option<Vec<String>> {
    Some(list.iter().map(|s| (*s).to_owned()).collect())
}

both_targets! {
    fn weighting_one_layer_keeps_the_others_painted_weights_and_unreachable_vertices() {
        // Before (the editor's `reweightLayers`): every layer was weighted again, and the
        // others' painted weights put back through a document round trip, which lost their
        // unreachable-vertex lists.
        let options = WeightOptions::default();
        let mut rig = two_layers();
        rig.compute_weights(&options).unwrap();
        paint(&mut rig, 0);
        let painted = rig.document().layers[0].weights.clone();
        let unreachable = rig.unreachable_vertices(0).to_vec();
        assert!(!unreachable.is_empty(), "no bone reaches the third square");
        rig.set_layer_bones(1, names(&["b"])).unwrap();
        rig.compute_layer_weights(&[1], &options).unwrap();
        assert_eq!(rig.document().layers[0].weights, painted);
        assert_eq!(rig.unreachable_vertices(0), unreachable.as_slice());
        // The weighted layer equals a full weighting of the same rig.
        let mut full = rig.clone();
        full.compute_weights(&options).unwrap();
        assert_eq!(rig.document().layers[1].weights, full.document().layers[1].weights);
        assert_eq!(rig.unreachable_vertices(1), full.unreachable_vertices(1));
        assert!(!rig.unreachable_vertices(1).is_empty());
        assert_ne!(rig.document().layers[0].weights, full.document().layers[0].weights);
        // The result saves and loads back.
        let saved = rig.to_json().unwrap();
        assert_eq!(Rig::from_json(&saved).unwrap().to_json().unwrap(), saved);
    }

    fn moving_a_bone_after_weighting_some_layers_equals_a_full_weighting() {
        // The other layers' caches stay: the fast path of `move_bone` must still give what
        // a full weighting gives.
        let options = WeightOptions::default().with_smoothness(6.0);
        let mut rig = two_layers();
        rig.compute_weights(&options).unwrap();
        rig.set_layer_bones(1, names(&["a", "b"])).unwrap();
        rig.compute_layer_weights(&[1], &options).unwrap();
        rig.move_bone("a", Vec2::new(5.0, 4.0), Vec2::new(10.0, 12.0)).unwrap();
        let mut full = rig.clone();
        full.compute_weights(&options).unwrap();
        for layer in 0..2 {
            assert_eq!(
                rig.document().layers[layer].weights,
                full.document().layers[layer].weights,
                "layer {layer}"
            );
            assert_eq!(rig.unreachable_vertices(layer), full.unreachable_vertices(layer));
        }
        // With other options than the rig's last ones, too (the caches then go).
        let other = WeightOptions::default().with_smoothness(3.0);
        rig.compute_layer_weights(&[0], &other).unwrap();
        rig.move_bone("b", Vec2::new(25.0, 4.0), Vec2::new(30.0, 12.0)).unwrap();
        let mut full = rig.clone();
        full.compute_weights(&other).unwrap();
        for layer in 0..2 {
            assert_eq!(rig.document().layers[layer].weights, full.document().layers[layer].weights);
        }
    }

    fn locked_bones_keep_their_weights_in_the_layers_weighted() {
        let options = WeightOptions::default();
        let mut rig = two_layers();
        rig.compute_weights(&options).unwrap();
        paint(&mut rig, 0);
        paint(&mut rig, 1);
        let layer1 = rig.document().layers[1].weights.clone();
        rig.set_locked_bones(vec!["b".to_owned()]).unwrap();
        let mut all = rig.clone();
        rig.compute_layer_weights(&[0], &options).unwrap();
        all.compute_weights(&options).unwrap();
        assert_eq!(rig.document().layers[0].weights, all.document().layers[0].weights);
        assert_eq!(rig.document().layers[1].weights, layer1, "layer 1 was not listed");
    }

    fn allowed_bones_in_the_options_go_only_to_the_layers_weighted() {
        let mut rig = two_layers();
        let options = WeightOptions::default().with_allowed_bones(Some(vec![1]));
        rig.compute_layer_weights(&[1, 1], &options).unwrap();
        assert_eq!(rig.document().layers[1].bones, names(&["b"]));
        assert_eq!(rig.document().layers[0].bones, None);
        assert!(rig.document().layers[0].weights.is_none());
        assert!(rig.document().layers[1].weights.is_some());
    }

    fn bad_layer_lists_change_nothing() {
        let mut rig = two_layers();
        rig.compute_weights(&WeightOptions::default()).unwrap();
        paint(&mut rig, 0);
        let before = rig.to_json().unwrap();
        let e = rig.compute_layer_weights(&[1, 2], &WeightOptions::default().with_smoothness(2.0));
        assert!(matches!(&e, Err(RigError::NotFound(m)) if m.contains("layer 2")), "{e:?}");
        assert_eq!(rig.to_json().unwrap(), before);
        // A weighting error for one listed layer leaves the others alone too.
        rig.set_layer_bones(1, Some(Vec::new())).unwrap();
        let before = rig.to_json().unwrap();
        let e = rig.compute_layer_weights(&[0, 1], &WeightOptions::default()).unwrap_err();
        assert!(e.to_string().contains("layer 1"), "{e}");
        assert_eq!(rig.to_json().unwrap(), before);
        // An empty list weights nothing, and keeps the options.
        rig.compute_layer_weights(&[], &WeightOptions::default().with_smoothness(9.0)).unwrap();
        assert_eq!(rig.to_json().unwrap(), before);
    }
}
