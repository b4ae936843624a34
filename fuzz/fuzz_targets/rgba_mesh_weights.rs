//! RGBA bytes with a random size, random mesh options, random bones and weight options →
//! mesh → weights (the invariants of `check_weights`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sprite_rig_fuzz::rgba_mesh_weights(data);
});
