//! The SIMD path of linear blend skinning, `wasm32` with `simd128` only. This is the one
//! module allowed `unsafe`: for unaligned 128-bit loads of matrix rows.
#![allow(unsafe_code)]

use core::arch::wasm32::{f32x4_add, f32x4_extract_lane, f32x4_mul, f32x4_splat, v128, v128_load};

/// `out[v] = (Σ w·M_bone) · rest[v]` for every vertex, with each padded matrix loaded as two
/// `f32x4` and blended with two multiply-adds per influence.
pub(super) fn linear(
    rest: &[f32],
    k: usize,
    bones: &[u16],
    values: &[f32],
    padded: &[[f32; 8]],
    out: &mut [f32],
) {
    let vertices = rest.chunks_exact(2).zip(out.chunks_exact_mut(2));
    let per_vertex = bones.chunks_exact(k).zip(values.chunks_exact(k));
    for ((p, o), (bones, values)) in vertices.zip(per_vertex) {
        let mut linear = f32x4_splat(0.0);
        let mut translation = f32x4_splat(0.0);
        for (&bone, &w) in bones.iter().zip(values) {
            let Some(m) = padded.get(usize::from(bone)) else {
                continue;
            };
            let ptr = m.as_ptr();
            // SAFETY: `m` is a `[f32; 8]`, 32 readable bytes; the loads read bytes 0..16 and
            // 16..32 of it. `v128_load` has no alignment requirement on wasm32.
            let (m0, m1) = unsafe {
                (
                    v128_load(ptr.cast::<v128>()),
                    v128_load(ptr.add(4).cast::<v128>()),
                )
            };
            let w = f32x4_splat(w);
            linear = f32x4_add(linear, f32x4_mul(w, m0));
            translation = f32x4_add(translation, f32x4_mul(w, m1));
        }
        let (x, y) = (p[0], p[1]);
        o[0] = f32x4_extract_lane::<0>(linear) * x
            + f32x4_extract_lane::<2>(linear) * y
            + f32x4_extract_lane::<0>(translation);
        o[1] = f32x4_extract_lane::<1>(linear) * x
            + f32x4_extract_lane::<3>(linear) * y
            + f32x4_extract_lane::<1>(translation);
    }
}
