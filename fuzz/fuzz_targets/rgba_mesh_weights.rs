//! RGBA bytes with a random size, random mesh options, random bones and weight options →
//! mesh → weights (the invariants of `check_weights`).
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use sprite_rig::rig::Rig;
use sprite_rig::{Bone, MeshOptions, Metric, Skeleton, WeightMode, WeightOptions};

fn float(u: &mut Unstructured, lo: f64, hi: f64) -> Result<f64> {
    // Mostly in range, sometimes a raw (possibly NaN or infinite) value.
    Ok(match u.int_in_range(0..=15u8)? {
        0 => f64::from_bits(u.arbitrary()?),
        _ => lo + (hi - lo) * f64::from(u.int_in_range(0..=1000u16)?) / 1000.0,
    })
}

fn run(data: &[u8]) -> Result<()> {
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
        let coord = |u: &mut Unstructured| -> Result<f32> {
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
    sprite_rig_fuzz::check_weights(&rig);
    sprite_rig_fuzz::check_round_trip(&rig);
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(data);
});
