//! The fuzz targets' bodies (each target in `fuzz_targets/` calls one), a fixed small
//! sprite rig and the invariants every target checks on what the library returns. The
//! stable-toolchain test `tests/mutations.rs` runs the same bodies on mutated seeds, so
//! `npm test` checks what the fuzzer checks without nightly.

use arbitrary::Unstructured;
use sprite_rig::animation::{Clip, Wrap};
use sprite_rig::rig::Rig;
use sprite_rig::skin::{BoneTransform, Pose};
use sprite_rig::{
    build_mesh, Bone, Mask, MeshOptions, Metric, RgbaImage, Skeleton, WeightMode, WeightOptions,
};
use std::sync::OnceLock;

/// The cat fixture, 256x256.
pub const CAT_PNG: &[u8] = include_bytes!("../../tests/fixtures/cat.png");
/// The cat's hand-placed skeleton, in the fixture's pixels.
pub const CAT_SKELETON: &str = include_str!("../../tests/skeletons/cat.json");

/// Downscale factor of the fixed sprite (256 / 4 = 64 px: weights stay quick per run).
pub const SCALE: u32 = 4;

/// The cat at 64x64 (every 4th pixel), meshed, without a skeleton.
pub fn small_cat() -> &'static Rig {
    static RIG: OnceLock<Rig> = OnceLock::new();
    RIG.get_or_init(|| {
        let image = RgbaImage::from_png(CAT_PNG).expect("the fixture decodes");
        let (w, h) = (image.width() / SCALE, image.height() / SCALE);
        let src = image.as_rgba();
        let mut rgba = Vec::with_capacity((w * h * 4) as usize);
        for y in 0..h {
            for x in 0..w {
                let i = (((y * SCALE) * image.width() + x * SCALE) * 4) as usize;
                rgba.extend_from_slice(&src[i..i + 4]);
            }
        }
        Rig::from_rgba(w, h, rgba, &MeshOptions::default()).expect("the small cat meshes")
    })
}

/// The cat's skeleton scaled to the small cat.
pub fn small_cat_skeleton() -> Skeleton {
    let full = Skeleton::from_json(CAT_SKELETON).expect("the fixture skeleton parses");
    let k = 1.0 / SCALE as f32;
    let bones = full
        .bones()
        .iter()
        .map(|b| {
            let mut b = b.clone();
            b.head *= k;
            b.tail *= k;
            b.smoothness = b.smoothness.map(|s| s * k);
            b
        })
        .collect();
    Skeleton::new(bones).expect("the scaled skeleton is valid")
}

/// The small cat with its skeleton, weights and a clip `"wag"`.
pub fn small_cat_rigged() -> &'static Rig {
    static RIG: OnceLock<Rig> = OnceLock::new();
    RIG.get_or_init(|| {
        let mut rig = small_cat().clone();
        rig.set_skeleton(small_cat_skeleton()).expect("skeleton fits");
        rig.compute_weights(&WeightOptions::default()).expect("weights");
        let clip = Clip::from_json(
            r#"{"name": "wag", "duration": 1, "bones": {"tail": {"rotate": [{"time": 0, "value": -20}, {"time": 0.5, "value": 20, "interpolation": {"bezier": [0.25, 0.1, 0.25, 1]}}]}}}"#,
        )
        .expect("clip");
        rig.set_clip(clip).expect("clip fits");
        rig
    })
}

/// Every layer's weights: finite, in 0..=1, summing to 1 (or all 0 for an unreachable
/// vertex), bone indices in range.
pub fn check_weights(rig: &Rig) {
    let bones = rig.skeleton().len();
    for layer in &rig.document().layers {
        let Some(w) = &layer.weights else { continue };
        let k = w.influences as usize;
        assert!(k >= 1, "influences {k}");
        assert_eq!(w.bones.len(), w.values.len());
        assert_eq!(w.values.len(), k * layer.mesh.vertex_count());
        for (v, chunk) in w.values.chunks(k).enumerate() {
            let sum: f32 = chunk.iter().sum();
            for &x in chunk {
                assert!(
                    x.is_finite() && (0.0..=1.0 + 1e-6).contains(&x),
                    "vertex {v} weight {x}"
                );
            }
            assert!(
                sum == 0.0 || (sum - 1.0).abs() < 1e-4,
                "vertex {v} sums to {sum}"
            );
        }
        for &b in &w.bones {
            assert!((b as usize) < bones.max(1), "bone index {b} of {bones}");
        }
    }
}

/// Saves the rig, loads the text back and checks save, load, save is byte-identical.
pub fn check_round_trip(rig: &Rig) {
    let saved = rig.to_json().expect("a valid rig saves");
    let loaded = Rig::from_json(&saved).expect("a saved rig loads");
    assert_eq!(
        loaded.to_json().expect("saves again"),
        saved,
        "save, load, save differs"
    );
}

/// Skins every layer at rest and checks the rest positions come back (within 1e-3 px
/// relative), and under `pose` checks the output is finite when the pose's numbers and
/// the rest positions are moderate.
pub fn check_skinning(rig: &Rig, pose: &Pose) {
    let rest = Pose::default();
    if let Ok(layers) = rig.skin(&rest) {
        for (layer, posed) in rig.document().layers.iter().zip(&layers) {
            for (a, b) in layer.mesh.vertices.iter().zip(posed) {
                assert!(
                    (a - b).abs() <= 1e-3 * a.abs().max(1.0),
                    "rest pose moved {a} to {b}"
                );
            }
        }
    }
    let moderate_pose = pose.bones.values().all(|t| {
        t.translate.iter().all(|v| v.abs() <= 1e4) && t.scale.iter().all(|v| v.abs() <= 100.0)
    }) && rig.skeleton().len() <= 16;
    let moderate_rest = rig
        .document()
        .layers
        .iter()
        .all(|l| l.mesh.vertices.iter().all(|v| v.abs() <= 1e5))
        && rig
            .skeleton()
            .bones()
            .iter()
            .all(|b| b.head.abs().max_element() <= 1e5 && b.tail.abs().max_element() <= 1e5);
    if let Ok(layers) = rig.skin(pose) {
        if moderate_pose && moderate_rest {
            for posed in &layers {
                assert!(
                    posed.iter().all(|v| v.is_finite()),
                    "a moderate pose gave a non-finite vertex"
                );
            }
        }
    }
}

/// Samples clip `name` at a few times (and the given one) and checks every pose is finite.
pub fn check_clip(rig: &Rig, name: &str, time: f32) {
    for t in [0.0, 0.25, 0.5, 1.0, -1.0, 1e6, time] {
        for wrap in [Wrap::Loop, Wrap::Clamp] {
            if let Ok(pose) = rig.sample_clip(name, t, wrap) {
                assert!(
                    pose.validate().is_ok(),
                    "clip {name} at {t} gave a non-finite pose"
                );
            }
        }
    }
}

/// The `document` target: Rig document JSON → load → pose and skin → save (save, load, save byte-identical). Panics when an invariant breaks.
pub fn document(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(rig) = Rig::from_json(text) else {
        return;
    };
    check_round_trip(&rig);
    let mut pose = Pose::default();
    for (i, bone) in rig.skeleton().bones().iter().enumerate() {
        let t = BoneTransform {
            rotate: 15.0 * (i as f32 + 1.0),
            translate: [1.0, -2.0],
            ..Default::default()
        };
        pose.bones.insert(bone.name.clone(), t);
    }
    check_skinning(&rig, &pose);
    for clip in &rig.document().clips {
        check_clip(&rig, &clip.name, 0.3);
    }
    let _ = rig.posed_bones(&pose);
    check_exports(&rig);
}

/// Exports a loaded rig to Spine and glTF: either a typed error or files whose JSON reads
/// back (the GLB's JSON chunk too), and a small render of the rest pose.
pub fn check_exports(rig: &Rig) {
    use sprite_rig::export::{gltf, spine, ExportOptions};
    use sprite_rig::json::Value;
    let options = ExportOptions::default();
    let doc = rig.document();
    if let Ok(out) = spine::to_spine(doc, &options) {
        sprite_rig::json::from_str::<Value>(&out.json).expect("Spine JSON reads back");
        assert!(
            RgbaImage::from_png(&out.png).is_ok(),
            "the Spine atlas page decodes"
        );
    }
    if let Ok(text) = gltf::to_gltf(doc, &options) {
        sprite_rig::json::from_str::<Value>(&text).expect("glTF JSON reads back");
    }
    if let Ok(glb) = gltf::to_glb(doc, &options) {
        assert_eq!(glb.get(0..4), Some(&b"glTF"[..]), "GLB magic");
        let json_len = glb
            .get(12..16)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .expect("GLB JSON chunk header");
        let json = glb.get(20..20 + json_len).expect("GLB JSON chunk");
        let text = std::str::from_utf8(json).expect("GLB JSON is UTF-8");
        sprite_rig::json::from_str::<Value>(text.trim_end()).expect("GLB JSON reads back");
    }
    let _ = rig.render_pose(&Pose::default(), 0.25);
}

/// The `skeleton_weights` target: Skeleton JSON → weights on a fixed sprite (the cat fixture at 64x64). Panics when an invariant breaks.
pub fn skeleton_weights(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(skeleton) = Skeleton::from_json(text) else {
        return;
    };
    // Round trip of the skeleton JSON itself.
    let again = Skeleton::from_json(&skeleton.to_json()).expect("a skeleton's JSON parses");
    assert_eq!(again.to_json(), skeleton.to_json());
    let mut rig = small_cat().clone();
    let before = rig.to_json().expect("saves");
    if rig.set_skeleton(skeleton).is_err() {
        assert_eq!(rig.to_json().expect("saves"), before);
        return;
    }
    let with_skeleton = rig.to_json().expect("saves");
    if rig.compute_weights(&WeightOptions::default()).is_err() {
        assert_eq!(rig.to_json().expect("saves"), with_skeleton);
        return;
    }
    check_weights(&rig);
    check_round_trip(&rig);
}

/// The `pose_clip` target: Pose JSON and clip JSON (separated by a NUL byte) → sampling and skinning on a fixed rig (the cat fixture at 64x64 with its skeleton and weights). Panics when an invariant breaks.
pub fn pose_clip(data: &[u8]) {
    let (pose_bytes, clip_bytes) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let base = small_cat_rigged();
    if let Ok(pose) = std::str::from_utf8(pose_bytes)
        .map_err(|_| ())
        .and_then(|t| Pose::from_json(t).map_err(|_| ()))
    {
        check_skinning(base, &pose);
        let _ = base.posed_bones(&pose);
        let _ = base.skin_layer(&pose, 0);
    }
    let Ok(text) = std::str::from_utf8(clip_bytes) else {
        return;
    };
    let Ok(clip) = Clip::from_json(text) else {
        return;
    };
    let name = clip.name.clone();
    let t = clip.duration * 0.37;
    for wrap in [Wrap::Loop, Wrap::Clamp] {
        let pose = clip.sample(t, wrap);
        assert!(
            pose.validate().is_ok(),
            "a valid clip sampled to a non-finite pose"
        );
    }
    let mut rig = base.clone();
    let before = rig.to_json().expect("saves");
    if rig.set_clip(clip).is_err() {
        assert_eq!(
            rig.to_json().expect("saves"),
            before,
            "a failed set_clip changed the rig"
        );
        return;
    }
    check_clip(&rig, &name, t);
    if let Ok(pose) = rig.sample_clip(&name, t, Wrap::Loop) {
        check_skinning(&rig, &pose);
    }
    check_round_trip(&rig);
}

/// The `png_mesh` target: PNG bytes → image (size checked from the header first) → mesh →
/// rig document. Panics when an invariant breaks.
pub fn png_mesh(data: &[u8]) {
    let Ok(image) = RgbaImage::from_png(data) else {
        // Rig::from_png must refuse the same bytes.
        assert!(Rig::from_png(data, &MeshOptions::default()).is_err());
        return;
    };
    // Meshing a large image is slow, not wrong: keep the fuzzer on small ones.
    let pixels = u64::from(image.width()) * u64::from(image.height());
    if pixels > 128 * 128 {
        return;
    }
    let mask = Mask::from_rgba(image.width(), image.height(), image.as_rgba(), 128)
        .expect("a decoded image makes a mask");
    // A smaller vertex budget than the default keeps noisy images (which retry refinement
    // at lower angles) quick; the guarantees hold at any budget.
    let options = MeshOptions::default()
        .with_min_island_area(0)
        .with_min_hole_area(0)
        .with_vertex_budget(2000);
    let mesh = build_mesh(&mask, &options).expect("default options always mesh");
    let q = mesh.quality();
    assert_eq!(
        q.opaque_pixels_outside, 0,
        "an opaque pixel is outside the mesh"
    );
    assert_eq!(q.mesh_loops, q.mask_loops, "loop count changed");
    if pixels <= 32 * 32 {
        let rig = Rig::from_png(data, &MeshOptions::default()).expect("a decodable PNG rigs");
        check_round_trip(&rig);
    }
}

/// Mostly in `lo..=hi`, sometimes a raw (possibly NaN or infinite) value.
fn float(u: &mut Unstructured, lo: f64, hi: f64) -> arbitrary::Result<f64> {
    // Mostly in range, sometimes a raw (possibly NaN or infinite) value.
    Ok(match u.int_in_range(0..=15u8)? {
        0 => f64::from_bits(u.arbitrary()?),
        _ => lo + (hi - lo) * f64::from(u.int_in_range(0..=1000u16)?) / 1000.0,
    })
}

/// The `rgba_mesh_weights` target: RGBA bytes with a random size, random mesh options,
/// random bones and weight options → mesh → weights (the invariants of [`check_weights`],
/// and a failed call leaves the rig unchanged). Panics when an invariant breaks; `Err` only
/// when `data` ran out before every choice was made.
pub fn rgba_mesh_weights(data: &[u8]) -> arbitrary::Result<()> {
    let mut u = Unstructured::new(data);
    let w = u.int_in_range(1..=48u32)?;
    let h = u.int_in_range(1..=48u32)?;
    let mut o = MeshOptions::default()
        .with_tolerance(float(&mut u, 0.0, 3.0)?)
        .with_min_angle_deg(float(&mut u, 0.0, 35.0)?)
        .with_vertex_budget(u.int_in_range(0..=3000usize)?)
        .with_min_island_area(u.int_in_range(0..=32u64)?)
        .with_min_hole_area(u.int_in_range(0..=32u64)?)
        .with_keep_holes(u.arbitrary()?)
        .with_min_vertex_spacing(float(&mut u, 0.0, 4.0)?);
    if u.arbitrary()? {
        o = o.with_threshold(u.arbitrary()?);
    }
    if u.arbitrary()? {
        o = o.with_max_triangle_area(float(&mut u, 0.0, 50.0)?);
    }
    let n_bones = u.int_in_range(1..=6usize)?;
    let mut bones = Vec::new();
    for i in 0..n_bones {
        let coord = |u: &mut Unstructured| -> arbitrary::Result<f32> {
            Ok(float(u, -8.0, f64::from(w.max(h)) + 8.0)? as f32)
        };
        let head = glam::Vec2::new(coord(&mut u)?, coord(&mut u)?);
        let tail = glam::Vec2::new(coord(&mut u)?, coord(&mut u)?);
        let mut bone = Bone::new(format!("b{i}"), head, tail);
        if i > 0 && u.arbitrary()? {
            bone = bone.with_parent(format!("b{}", u.int_in_range(0..=i - 1)?));
        }
        if u.arbitrary()? {
            bone = bone.with_smoothness(float(&mut u, 0.0, 30.0)? as f32);
        }
        bones.push(bone);
    }
    let mut wo = WeightOptions::default()
        .with_max_influences(u.int_in_range(0..=9usize)?)
        .with_smoothness(float(&mut u, 0.0, 40.0)? as f32)
        .with_epsilon(float(&mut u, 0.0, 0.3)? as f32)
        .with_metric(match u.int_in_range(0..=2u8)? {
            0 => Metric::Chamfer,
            1 => Metric::Manhattan,
            _ => Metric::StraightLine,
        });
    if u.arbitrary()? {
        wo = wo
            .with_mode(WeightMode::Smoothed)
            .with_smoothing(float(&mut u, 0.0, 4.0)? as f32);
    }
    let mut rgba = u.bytes(u.len().min((w * h * 4) as usize))?.to_vec();
    let exact = u.arbitrary().unwrap_or(true);
    if exact {
        rgba.resize((w * h * 4) as usize, 255);
    }
    if std::env::var_os("FUZZ_DEBUG").is_some() {
        eprintln!(
            "{w}x{h} {o:?}\n{bones:?}\n{wo:?}\nalpha: {:?}",
            rgba.iter().skip(3).step_by(4).collect::<Vec<_>>()
        );
    }
    let Ok(mut rig) = Rig::from_rgba(w, h, rgba, &o) else {
        return Ok(());
    };
    let before = rig.to_json().expect("a new rig saves");
    let Ok(skeleton) = Skeleton::new(bones) else {
        return Ok(());
    };
    match rig.set_skeleton(skeleton) {
        Ok(()) => {}
        Err(_) => {
            assert_eq!(
                rig.to_json().expect("saves"),
                before,
                "a failed call changed the rig"
            );
            return Ok(());
        }
    }
    let with_skeleton = rig.to_json().expect("saves");
    if rig.compute_weights(&wo).is_err() {
        assert_eq!(
            rig.to_json().expect("saves"),
            with_skeleton,
            "a failed call changed the rig"
        );
        return Ok(());
    }
    check_weights(&rig);
    check_round_trip(&rig);
    Ok(())
}
