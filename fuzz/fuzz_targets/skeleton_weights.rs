//! Skeleton JSON → weights on a fixed sprite (the cat fixture at 64x64).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| sprite_rig_fuzz::skeleton_weights(data));
