//! Skeleton JSON → weights on a fixed sprite (the cat fixture at 64x64).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sprite_rig::{Skeleton, WeightOptions};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(skeleton) = Skeleton::from_json(text) else {
        return;
    };
    // Round trip of the skeleton JSON itself.
    let again = Skeleton::from_json(&skeleton.to_json()).expect("a skeleton's JSON parses");
    assert_eq!(again.to_json(), skeleton.to_json());
    let mut rig = sprite_rig_fuzz::small_cat().clone();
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
    sprite_rig_fuzz::check_weights(&rig);
    sprite_rig_fuzz::check_round_trip(&rig);
});
