//! Property tests (native only, fixed seeds) of issue 11 that `mesh_props.rs` and
//! `weights_prop.rs` do not already cover: random rig documents save, load, save
//! byte-identically; skinning with the rest pose returns the rest positions; any pose of
//! moderate size keeps every vertex finite; clip sampling of a valid clip is always finite.
#![cfg(not(target_arch = "wasm32"))]

use glam::Vec2;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use sprite_rig::animation::{BoneTrack, Clip, DrawOrderKey, Interpolation, Key, Wrap};
use sprite_rig::document::{Layer, MeshData, MeshLoop, RigDocument, WeightData};
use sprite_rig::rig::Rig;
use sprite_rig::skin::{BoneTransform, Pose, SkinMode};
use sprite_rig::{Bone, Skeleton};

/// Small fixed-seed generator (splitmix64), driven by a proptest seed.
struct Gen(u64);
impl Gen {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        // Written so that hi - lo cannot overflow for lo = -f32::MAX, hi = f32::MAX.
        let u = self.unit();
        lo * (1.0 - u) + hi * u
    }
    /// A finite f32 that is hard to print and read back: any bit pattern (subnormals,
    /// -0, huge values) a quarter of the time, otherwise in `-lim..lim`.
    fn nasty(&mut self, lim: f32) -> f32 {
        if self.below(4) == 0 {
            let v = f32::from_bits(self.next() as u32);
            if v.is_finite() && v.abs() <= lim {
                return v;
            }
        }
        self.range(-lim, lim)
    }
}

fn interpolation(g: &mut Gen) -> Interpolation {
    match g.below(3) {
        0 => Interpolation::Stepped,
        1 => Interpolation::Linear,
        _ => Interpolation::Bezier([g.unit(), g.nasty(3.0), g.unit(), g.nasty(3.0)]),
    }
}

/// Strictly increasing key times in `0..=duration`.
fn times(g: &mut Gen, n: usize, duration: f32) -> Vec<f32> {
    let mut t: Vec<f32> = (0..n).map(|_| g.range(0.0, duration)).collect();
    t.sort_by(f32::total_cmp);
    t.dedup();
    t
}

fn keys<T>(g: &mut Gen, duration: f32, mut value: impl FnMut(&mut Gen) -> T) -> Vec<Key<T>> {
    let n = g.below(5) as usize;
    times(g, n, duration)
        .into_iter()
        .map(|time| Key {
            time,
            value: value(g),
            interpolation: interpolation(g),
        })
        .collect()
}

/// A random skeleton of 1 to 6 bones (parents before children), coordinates in `-lim..lim`.
fn skeleton(g: &mut Gen, lim: f32) -> Skeleton {
    let n = 1 + g.below(6) as usize;
    let bones = (0..n)
        .map(|i| {
            let head = Vec2::new(g.nasty(lim), g.nasty(lim));
            let tail = Vec2::new(g.nasty(lim), g.nasty(lim));
            let mut b = Bone::new(format!("bone{i}"), head, tail);
            if i > 0 && g.below(3) > 0 {
                b = b.with_parent(format!("bone{}", g.below(i as u64)));
            }
            if g.below(3) == 0 {
                b = b.with_smoothness(g.range(0.5, 40.0));
            }
            b
        })
        .collect();
    Skeleton::new(bones).unwrap()
}

/// A random valid document: random skeleton, 1 to 3 layers with random meshes and
/// (usually) weights, random clips, random skinning mode. Vertex and bone coordinates in
/// `-lim..lim`.
fn document(seed: u64, lim: f32) -> RigDocument {
    let mut g = Gen(seed);
    let mut doc = RigDocument::new(1 + g.below(4096) as u32, 1 + g.below(4096) as u32).unwrap();
    doc.skeleton = skeleton(&mut g, lim);
    let bones = doc.skeleton.len();
    let layers = 1 + g.below(3) as usize;
    for l in 0..layers {
        let n = 3 + g.below(40) as usize;
        let mut mesh = MeshData::default();
        for _ in 0..n {
            mesh.vertices.extend([g.nasty(lim), g.nasty(lim)]);
            mesh.uvs.extend([g.unit(), g.unit()]);
        }
        for _ in 0..g.below(30) {
            mesh.triangles.extend([
                g.below(n as u64) as u32,
                g.below(n as u64) as u32,
                g.below(n as u64) as u32,
            ]);
        }
        if g.below(2) == 0 {
            mesh.loops.push(MeshLoop {
                island: 0,
                hole: g.below(2) == 0,
                vertices: (0..n as u32).collect(),
            });
        }
        let weights = (g.below(5) > 0).then(|| {
            let k = 1 + g.below(8) as usize;
            let mut bone_ids = Vec::new();
            let mut values = Vec::new();
            for _ in 0..n {
                let raw: Vec<f32> = (0..k).map(|_| g.below(1000) as f32 + 1.0).collect();
                let sum: f32 = raw.iter().sum();
                for w in raw {
                    bone_ids.push(g.below(bones as u64) as u16);
                    values.push(w / sum);
                }
            }
            WeightData {
                influences: k as u32,
                bones: bone_ids,
                values,
            }
        });
        doc.layers.push(Layer {
            name: format!("layer{l}"),
            image: None,
            region: None,
            island: None,
            island_rule: Default::default(),
            draw_order: g.below(7) as i32 - 3,
            visible: g.below(4) > 0,
            bones: None,
            mesh,
            weights,
            quality: None,
        });
    }
    for c in 0..g.below(3) {
        let duration = g.range(0.01, 10.0);
        let mut clip = Clip::new(format!("clip{c}"), duration);
        for b in 0..bones {
            if g.below(2) == 0 {
                continue;
            }
            let mut track = BoneTrack {
                rotate: keys(&mut g, duration, |g| g.nasty(720.0)),
                translate: keys(&mut g, duration, |g| [g.nasty(100.0), g.nasty(100.0)]),
                scale: keys(&mut g, duration, |g| [g.nasty(3.0), g.nasty(3.0)]),
                ..BoneTrack::default()
            };
            track.shortest_rotation = g.below(2) == 0;
            clip.bones.insert(format!("bone{b}"), track);
        }
        let n = g.below(3) as usize;
        clip.draw_order = times(&mut g, n, duration)
            .into_iter()
            .map(|time| DrawOrderKey {
                time,
                order: (0..layers).rev().map(|l| format!("layer{l}")).collect(),
            })
            .collect();
        doc.clips.push(clip);
    }
    doc.skinning = if g.below(2) == 0 {
        SkinMode::Linear
    } else {
        SkinMode::DualComplex
    };
    if g.below(2) == 0 {
        // As a rig stores them: every field, in its own number form.
        doc.set_mesh_options(
            &sprite_rig::MeshOptions::default()
                .with_tolerance(f64::from_bits(g.next() >> 2) % 1e6)
                .with_min_angle_deg(g.below(35) as f64),
        );
    }
    if g.below(3) == 0 {
        doc.set_weight_options(
            &sprite_rig::WeightOptions::default()
                .with_smoothness(1.0 + g.below(100) as f32 / 3.0)
                .with_max_influences(1 + g.below(8) as usize),
        );
    }
    if g.below(4) == 0 {
        // Options other tools keep in the document stay as they are.
        doc.options.insert(
            "myTool".into(),
            sprite_rig::json::from_str(r#"{"x": 1, "y": [2.5, null]}"#).unwrap(),
        );
    }
    doc
}

/// A random pose of moderate size: any rotation up to a million degrees, translations up
/// to 10 000 px, scales up to 100 (zero and negative included).
fn pose(g: &mut Gen, skeleton: &Skeleton) -> Pose {
    let mut pose = Pose::default();
    for b in skeleton.bones() {
        if g.below(4) == 0 {
            continue;
        }
        let t = BoneTransform {
            rotate: g.nasty(1e6),
            translate: [g.nasty(1e4), g.nasty(1e4)],
            scale: [g.nasty(100.0), g.nasty(100.0)],
        };
        pose.bones.insert(b.name.clone(), t);
    }
    pose
}

fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(1000, 0x0011_2026))]

    #[test]
    fn random_documents_save_load_save_byte_identically(seed in any::<u64>()) {
        // Full f32 range for the numbers: the text must round-trip whatever they are.
        let doc = document(seed, f32::MAX);
        let saved = doc.to_json().unwrap();
        let loaded = RigDocument::from_json(&saved).unwrap();
        prop_assert_eq!(&loaded, &doc);
        prop_assert_eq!(loaded.to_json().unwrap(), saved.clone());
        // Through the rig too.
        let rig = Rig::from_json(&saved).unwrap();
        prop_assert_eq!(rig.to_json().unwrap(), saved);
        // Partial stored options written by another program (integers for floats) are read
        // with their defaults and written back whole, once: then saving is a fixed point.
        let mut partial = doc.clone();
        partial.options.insert("mesh".into(), sprite_rig::json::from_str(r#"{"minAngle": 20, "keepHoles": false}"#).unwrap());
        let rig = Rig::from_json(&partial.to_json().unwrap()).unwrap();
        prop_assert_eq!(rig.mesh_options(), &sprite_rig::MeshOptions::default().with_min_angle_deg(20.0).with_keep_holes(false));
        let resaved = rig.to_json().unwrap();
        prop_assert_eq!(Rig::from_json(&resaved).unwrap().to_json().unwrap(), resaved);
    }
}

proptest! {
    #![proptest_config(config(1000, 0x0012_2026))]

    #[test]
    fn the_rest_pose_returns_the_rest_positions(seed in any::<u64>()) {
        let rig = Rig::from_document(document(seed, 1e5)).unwrap();
        for pose in [Pose::default(), {
            // Naming every bone with the identity transform is the rest pose too.
            let mut p = Pose::default();
            for b in rig.skeleton().bones() {
                p.bones.insert(b.name.clone(), BoneTransform::IDENTITY);
            }
            p
        }] {
            let layers = rig.skin(&pose).unwrap();
            for (layer, posed) in rig.document().layers.iter().zip(&layers) {
                prop_assert_eq!(posed.len(), layer.mesh.vertices.len());
                for (&rest, &now) in layer.mesh.vertices.iter().zip(posed) {
                    // Weights sum to 1 within 1e-3 in a valid document (f32 normalization).
                    prop_assert!((rest - now).abs() <= 1e-3 * rest.abs().max(1.0), "{} became {}", rest, now);
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(config(1000, 0x0013_2026))]

    #[test]
    fn any_moderate_pose_keeps_every_vertex_finite(seed in any::<u64>()) {
        let rig = Rig::from_document(document(seed, 1e4)).unwrap();
        let mut g = Gen(seed ^ 0xA5A5);
        for _ in 0..4 {
            let pose = pose(&mut g, rig.skeleton());
            let layers = rig.skin(&pose).unwrap();
            for posed in &layers {
                prop_assert!(posed.iter().all(|v| v.is_finite()));
            }
            let bones = rig.posed_bones(&pose).unwrap();
            prop_assert!(bones.iter().all(|[h, t]| h.is_finite() && t.is_finite()));
        }
    }
}

proptest! {
    #![proptest_config(config(1000, 0x0014_2026))]

    #[test]
    fn sampling_a_valid_clip_is_finite_and_skins_finitely(seed in any::<u64>(), time in -100.0f32..100.0) {
        let rig = Rig::from_document(document(seed, 1e4)).unwrap();
        for clip in &rig.document().clips {
            for t in [time, 0.0, clip.duration, clip.duration * 0.5] {
                for wrap in [Wrap::Loop, Wrap::Clamp] {
                    let pose = rig.sample_clip(&clip.name, t, wrap).unwrap();
                    prop_assert!(pose.validate().is_ok(), "clip {} at {}", clip.name, t);
                    let layers = rig.skin(&pose).unwrap();
                    prop_assert!(layers.iter().flatten().all(|v| v.is_finite()));
                }
            }
        }
    }
}
