//! PNG bytes → image (size checked from the header first) → mesh → rig document.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sprite_rig::rig::Rig;
use sprite_rig::{build_mesh, Mask, MeshOptions, RgbaImage};

fuzz_target!(|data: &[u8]| {
    let Ok(image) = RgbaImage::from_png(data) else {
        // Rig::from_png must refuse the same bytes.
        assert!(Rig::from_png(data, &MeshOptions::default()).is_err());
        return;
    };
    // Meshing a large image is slow, not wrong: keep the fuzzer on small ones.
    let pixels = u64::from(image.width()) * u64::from(image.height());
    if pixels > 128 * 128 {
        return;
    }
    let mask = Mask::from_rgba(image.width(), image.height(), image.as_rgba(), 128)
        .expect("a decoded image makes a mask");
    // A smaller vertex budget than the default keeps noisy images (which retry refinement
    // at lower angles) quick; the guarantees hold at any budget.
    let options = MeshOptions::default()
        .with_min_island_area(0)
        .with_min_hole_area(0)
        .with_vertex_budget(2000);
    let mesh = build_mesh(&mask, &options).expect("default options always mesh");
    let q = mesh.quality();
    assert_eq!(
        q.opaque_pixels_outside, 0,
        "an opaque pixel is outside the mesh"
    );
    assert_eq!(q.mesh_loops, q.mask_loops, "loop count changed");
    if pixels <= 32 * 32 {
        let rig = Rig::from_png(data, &MeshOptions::default()).expect("a decodable PNG rigs");
        sprite_rig_fuzz::check_round_trip(&rig);
    }
});
