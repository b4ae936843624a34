//! Rig document JSON → load → pose and skin → save (save, load, save byte-identical).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sprite_rig::rig::Rig;
use sprite_rig::skin::{BoneTransform, Pose};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(rig) = Rig::from_json(text) else {
        return;
    };
    sprite_rig_fuzz::check_round_trip(&rig);
    let mut pose = Pose::default();
    for (i, bone) in rig.skeleton().bones().iter().enumerate() {
        let mut t = BoneTransform::default();
        t.rotate = 15.0 * (i as f32 + 1.0);
        t.translate = [1.0, -2.0];
        pose.bones.insert(bone.name.clone(), t);
    }
    sprite_rig_fuzz::check_skinning(&rig, &pose);
    for clip in &rig.document().clips {
        sprite_rig_fuzz::check_clip(&rig, &clip.name, 0.3);
    }
    let _ = rig.posed_bones(&pose);
});
