//! Rig document JSON → load → pose and skin → save (save, load, save byte-identical).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| sprite_rig_fuzz::document(data));
