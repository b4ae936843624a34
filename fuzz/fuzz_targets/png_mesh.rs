//! PNG bytes → image (size checked from the header first) → mesh → rig document.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| sprite_rig_fuzz::png_mesh(data));
