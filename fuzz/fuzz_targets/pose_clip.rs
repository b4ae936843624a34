//! Pose JSON and clip JSON (separated by a NUL byte) → sampling and skinning on a fixed
//! rig (the cat fixture at 64x64 with its skeleton and weights).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| sprite_rig_fuzz::pose_clip(data));
