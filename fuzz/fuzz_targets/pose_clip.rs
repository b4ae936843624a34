//! Pose JSON and clip JSON (separated by a NUL byte) → sampling and skinning on a fixed
//! rig (the cat fixture at 64x64 with its skeleton and weights).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sprite_rig::animation::{Clip, Wrap};
use sprite_rig::skin::Pose;

fuzz_target!(|data: &[u8]| {
    let (pose_bytes, clip_bytes) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let base = sprite_rig_fuzz::small_cat_rigged();
    if let Ok(pose) = std::str::from_utf8(pose_bytes)
        .map_err(|_| ())
        .and_then(|t| Pose::from_json(t).map_err(|_| ()))
    {
        sprite_rig_fuzz::check_skinning(base, &pose);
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
    sprite_rig_fuzz::check_clip(&rig, &name, t);
    if let Ok(pose) = rig.sample_clip(&name, t, Wrap::Loop) {
        sprite_rig_fuzz::check_skinning(&rig, &pose);
    }
    sprite_rig_fuzz::check_round_trip(&rig);
});
