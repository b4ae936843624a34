//! The rig document: save, load, save is byte-identical (also for fixed-seed random
//! documents), and each validation error names its JSON path.

use sprite_rig::animation::Clip;
use sprite_rig::both_targets;
use sprite_rig::document::{
    DocumentError, ImageEntry, Layer, MeshData, MeshLoop, RigDocument, WeightData,
};
use sprite_rig::skeleton::Skeleton;
use sprite_rig::skin::SkinMode;

const T_REX: &[u8] = include_bytes!("fixtures/t-rex.png");

fn skeleton() -> Skeleton {
    Skeleton::from_json(
        r#"{"bones": [{"name": "body", "head": [85, 140], "tail": [195, 140]}, {"name": "neck", "parent": "body", "head": [75, 118], "tail": [58, 45], "smoothness": 12}]}"#,
    )
    .unwrap()
}

/// A valid two-layer document with an embedded PNG, weights and a clip.
fn sample() -> RigDocument {
    let mut doc = RigDocument::new(256, 256).unwrap();
    doc.images.push(ImageEntry::embed("t-rex", T_REX).unwrap());
    doc.skeleton = skeleton();
    let mesh = MeshData {
        vertices: vec![10.0, 10.0, 100.5, 10.0, 10.0, 100.25, 100.0, 100.0],
        uvs: vec![
            0.0390625, 0.0390625, 0.3925781, 0.0390625, 0.0390625, 0.3916, 0.390625, 0.390625,
        ],
        triangles: vec![0, 2, 1, 1, 2, 3],
        loops: vec![MeshLoop {
            island: 0,
            hole: false,
            vertices: vec![0, 2, 3, 1],
        }],
    };
    let weights = WeightData {
        influences: 2,
        bones: vec![0, 1, 0, 1, 1, 0, 0, 0],
        values: vec![0.75, 0.25, 1.0, 0.0, 0.1, 0.9, 1.0, 0.0],
    };
    doc.layers.push(Layer {
        name: "body".into(),
        image: Some("t-rex".into()),
        region: None,
        island: None,
        island_rule: Default::default(),
        draw_order: 0,
        visible: true,
        bones: None,
        mesh: mesh.clone(),
        weights: Some(weights),
        quality: None,
    });
    doc.layers.push(Layer {
        name: "arm".into(),
        image: Some("t-rex".into()),
        island: Some(0),
        island_rule: Default::default(),
        region: Some(sprite_rig::PixelRect {
            x: 30,
            y: 90,
            width: 40,
            height: 50,
        }),
        draw_order: 1,
        visible: false,
        bones: Some(vec!["neck".into()]),
        mesh,
        weights: None,
        quality: None,
    });
    doc.clips.push(
        Clip::from_json(r#"{"name": "nod", "duration": 1, "bones": {"neck": {"rotate": [{"time": 0, "value": 0}, {"time": 0.5, "value": -20, "interpolation": {"bezier": [0.25, 0.1, 0.25, 1]}}]}}, "drawOrder": [{"time": 0, "order": ["arm", "body"]}]}"#)
            .unwrap(),
    );
    doc.skinning = SkinMode::DualComplex;
    doc.options.insert(
        "mesh".into(),
        sprite_rig::json::from_str(r#"{"tolerance": 1.0, "minAngle": 25}"#).unwrap(),
    );
    doc
}

fn error_of(doc: &RigDocument) -> String {
    doc.validate().unwrap_err().to_string()
}

/// Small fixed-seed generator (xorshift32).
struct Rng(u32);
impl Rng {
    fn next(&mut self) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        self.0
    }
    fn float(&mut self) -> f32 {
        (self.next() as f32 / u32::MAX as f32) * 1000.0 - 500.0
    }
}

both_targets! {
    fn weights_summing_nearly_to_one_are_renormalized_on_load_so_the_rest_pose_stays_put() {
        // Vertex 0 of the body layer sums to 0.9996: accepted (within 0.001), and before
        // this was renormalized the rest pose pulled the vertex 0.04% towards the origin.
        let mut doc = sample();
        if let Some(w) = doc.layers[0].weights.as_mut() {
            w.values[0] = 0.7496;
        }
        let saved = doc.to_json().unwrap();
        let loaded = RigDocument::from_json(&saved).unwrap();
        let values = &loaded.layers[0].weights.as_ref().unwrap().values;
        assert!((values[0] + values[1] - 1.0).abs() <= 1e-6, "{values:?}");
        assert!((values[0] / values[1] - 0.7496 / 0.25).abs() < 1e-5, "{values:?}");
        // The other vertices, already summing to 1, keep their exact values.
        assert_eq!(values[2..], doc.layers[0].weights.as_ref().unwrap().values[2..]);
        let again = loaded.to_json().unwrap();
        assert_eq!(RigDocument::from_json(&again).unwrap().to_json().unwrap(), again);

        let rig = sprite_rig::rig::Rig::from_json(&saved).unwrap();
        let posed = rig.skin(&sprite_rig::skin::Pose::default()).unwrap();
        for (a, b) in doc.layers[0].mesh.vertices.iter().zip(&posed[0]) {
            assert!((a - b).abs() <= 1e-5 * a.abs().max(1.0), "rest pose moved {a} to {b}");
        }
    }

    fn save_load_save_is_byte_identical() {
        let doc = sample();
        let saved = doc.to_json().unwrap();
        let loaded = RigDocument::from_json(&saved).unwrap();
        assert_eq!(loaded, doc);
        assert_eq!(loaded.to_json().unwrap(), saved);
        // The named fields are where the format says.
        let v: serde_json::Value = serde_json::from_str(&saved).unwrap();
        assert_eq!(v["layers"][0]["mesh"]["vertices"][1], 10.0);
        assert_eq!(v["layers"][0]["mesh"]["triangles"][1], 2);
        assert_eq!(v["layers"][0]["weights"]["influences"], 2);
        assert_eq!(v["layers"][0]["weights"]["bones"].as_array().unwrap().len(), 8);
        assert_eq!(v["skeleton"]["bones"][1]["parent"], "body");
        assert_eq!(v["skinning"], "dualComplex");
    }

    fn random_documents_round_trip_byte_identically() {
        let mut rng = Rng(0xC0FF_EE11);
        for round in 0..20 {
            let mut doc = sample();
            let n = 3 + (rng.next() % 40) as usize;
            let mut mesh = MeshData::default();
            for _ in 0..n {
                mesh.vertices.extend([rng.float(), rng.float()]);
                mesh.uvs.extend([rng.float() / 1000.0 + 0.5, rng.float() / 1000.0 + 0.5]);
            }
            for _ in 0..(rng.next() % 30) {
                mesh.triangles.extend([rng.next() % n as u32, rng.next() % n as u32, rng.next() % n as u32]);
            }
            let k = 1 + (rng.next() % 4) as usize;
            let mut bones = Vec::new();
            let mut values = Vec::new();
            for _ in 0..n {
                let raw: Vec<f32> = (0..k).map(|_| (rng.next() % 1000) as f32 + 1.0).collect();
                let sum: f32 = raw.iter().sum();
                for w in raw {
                    bones.push((rng.next() % 2) as u16);
                    values.push(w / sum);
                }
            }
            doc.layers[0].mesh = mesh;
            doc.layers[0].weights = Some(WeightData { influences: k as u32, bones, values });
            let saved = doc.to_json().unwrap();
            let again = RigDocument::from_json(&saved).unwrap().to_json().unwrap();
            assert_eq!(again, saved, "round {round}");
        }
    }

    fn malformed_json_names_the_path() {
        let err = RigDocument::from_json("{").unwrap_err();
        assert!(matches!(err, DocumentError::Json { .. }), "{err}");
        let saved = sample().to_json().unwrap();
        let bad = saved.replacen("\"triangles\":[0,2,1", "\"triangles\":[0,\"x\",1", 1);
        let err = RigDocument::from_json(&bad).unwrap_err().to_string();
        assert!(err.starts_with("malformed rig document at layers[0].mesh.triangles[1]: invalid type: string \"x\""), "{err}");
        let bad = saved.replacen("\"format\"", "\"colour\":1,\"format\"", 1);
        let err = RigDocument::from_json(&bad).unwrap_err().to_string();
        assert!(err.contains("unknown field `colour`"), "{err}");
        let bad = saved.replacen("\"parent\":\"body\"", "\"parent\":\"tail\"", 1);
        let err = RigDocument::from_json(&bad).unwrap_err().to_string();
        assert!(err.starts_with("malformed rig document at skeleton"), "{err}");
        assert!(err.contains("tail"), "{err}");
        let err = RigDocument::from_json(&format!("{saved} x")).unwrap_err();
        assert!(matches!(err, DocumentError::Json { .. }));
    }

    fn each_validation_error_names_its_path() {
        let mut d = sample();
        d.format = "spine".into();
        assert_eq!(error_of(&d), "invalid rig document at format: expected \"sprite-rig\", got \"spine\"");
        let mut d = sample();
        d.version = 2;
        assert_eq!(error_of(&d), "invalid rig document at version: this build reads version 1, the document is version 2");
        let mut d = sample();
        d.width = 0;
        assert_eq!(error_of(&d), "invalid rig document at width: canvas 0x256 is empty");
        let mut d = sample();
        d.images.push(d.images[0].clone());
        assert_eq!(error_of(&d), "invalid rig document at images[1].name: duplicate image name \"t-rex\"");
        let mut d = sample();
        d.images[0].png = Some("!!!".into());
        assert!(error_of(&d).starts_with("invalid rig document at images[0].png: not base64"), "{}", error_of(&d));
        let mut d = sample();
        d.images[0].width = 10;
        assert_eq!(error_of(&d), "invalid rig document at images[0].width: says 10x256 but the PNG is 256x256");
        let mut d = sample();
        d.images[0].png = None;
        assert_eq!(error_of(&d), "invalid rig document at images[0].png: image has neither embedded png nor uri");
        let mut d = sample();
        d.layers[1].name = "body".into();
        assert_eq!(error_of(&d), "invalid rig document at layers[1].name: duplicate layer name \"body\"");
        let mut d = sample();
        d.layers[0].image = Some("cat".into());
        assert_eq!(error_of(&d), "invalid rig document at layers[0].image: no image is named \"cat\"");
        let mut d = sample();
        d.layers[1].bones = Some(vec!["wing".into()]);
        assert_eq!(error_of(&d), "invalid rig document at layers[1].bones[0]: no bone is named \"wing\"");
        let mut d = sample();
        d.layers[0].mesh.vertices.push(1.0);
        assert_eq!(error_of(&d), "invalid rig document at layers[0].mesh.vertices: 9 numbers is not 2 per vertex");
        let mut d = sample();
        d.layers[0].mesh.vertices[3] = f32::NAN;
        assert_eq!(error_of(&d), "invalid rig document at layers[0].mesh.vertices[3]: not a finite number");
        let mut d = sample();
        d.layers[0].mesh.uvs.pop();
        assert_eq!(error_of(&d), "invalid rig document at layers[0].mesh.uvs: 7 numbers for 4 vertices (expected 8)");
        let mut d = sample();
        d.layers[0].mesh.triangles[4] = 9;
        assert_eq!(error_of(&d), "invalid rig document at layers[0].mesh.triangles[4]: index 9 is out of range (4 vertices)");
        let mut d = sample();
        d.layers[0].mesh.triangles.pop();
        assert_eq!(error_of(&d), "invalid rig document at layers[0].mesh.triangles: 5 indices is not 3 per triangle");
        let mut d = sample();
        d.layers[0].mesh.loops[0].vertices.push(4);
        assert_eq!(error_of(&d), "invalid rig document at layers[0].mesh.loops[0].vertices[4]: index out of range (4 vertices)");
        let mut d = sample();
        d.layers[0].weights.as_mut().unwrap().influences = 9;
        assert_eq!(error_of(&d), "invalid rig document at layers[0].weights.influences: must be 1 to 8, got 9");
        let mut d = sample();
        d.layers[0].weights.as_mut().unwrap().values.pop();
        assert_eq!(error_of(&d), "invalid rig document at layers[0].weights.values: 7 entries for 4 vertices with 2 influences (expected 8)");
        let mut d = sample();
        d.layers[0].weights.as_mut().unwrap().bones[5] = 2;
        assert_eq!(error_of(&d), "invalid rig document at layers[0].weights.bones[5]: bone index out of range (2 bones)");
        let mut d = sample();
        d.layers[0].weights.as_mut().unwrap().values[2] = -1.0;
        assert_eq!(error_of(&d), "invalid rig document at layers[0].weights.values[2]: weight is negative or not finite");
        let mut d = sample();
        d.layers[0].weights.as_mut().unwrap().values[2] = 0.5;
        assert_eq!(error_of(&d), "invalid rig document at layers[0].weights.values[2]: weights of vertex 1 sum to 0.5, not 1");
        let mut d = sample();
        d.clips.push(d.clips[0].clone());
        assert_eq!(error_of(&d), "invalid rig document at clips[1].name: duplicate clip name \"nod\"");
        let mut d = sample();
        d.clips[0].duration = -1.0;
        assert_eq!(error_of(&d), "invalid rig document at clips[0]: clip duration must be a finite number of seconds above 0, got -1");
        let mut d = sample();
        let track = d.clips[0].bones.remove("neck").unwrap();
        d.clips[0].bones.insert("jaw".into(), track);
        assert_eq!(error_of(&d), "invalid rig document at clips[0].bones.jaw: no bone has this name");
        let mut d = sample();
        d.clips[0].draw_order[0].order.push("tail".into());
        assert_eq!(error_of(&d), "invalid rig document at clips[0].drawOrder[0]: no layer is named \"tail\"");
        // A document that does not validate is never written.
        assert!(d.to_json().is_err());
    }

    fn oversized_documents_are_refused_before_parsing() {
        let huge = " ".repeat(256 * 1024 * 1024 + 1);
        let err = RigDocument::from_json(&huge).unwrap_err();
        assert!(matches!(err, DocumentError::Limit(_)));
        assert_eq!(err.to_string(), "rig document too large: document bytes limit exceeded: 268435457 is over the maximum of 268435456");
    }

    fn f64_report_numbers_round_trip_exactly() {
        // "0.9190485415447049" read back as ...048 before serde_json's exact float parsing
        // (17 significant digits take its approximate slow path).
        let mut doc = sample();
        let rig = sprite_rig::rig::Rig::from_png(T_REX, &sprite_rig::mesh::MeshOptions::default()).unwrap();
        let mut quality = rig.quality(0).unwrap().clone();
        for (i, x) in [0.9190485415447049, 0.1 + 0.2, 1.0 / 3.0, 2.0f64.sqrt()].into_iter().enumerate() {
            quality.outline_max_distance = x;
            quality.iou = x / (i as f64 + 2.0);
            doc.layers[0].quality = Some(quality.clone());
            let saved = doc.to_json().unwrap();
            let loaded = RigDocument::from_json(&saved).unwrap();
            assert_eq!(loaded.layers[0].quality.as_ref().unwrap().outline_max_distance, x);
            assert_eq!(loaded.to_json().unwrap(), saved);
        }
    }
}
