//! The SIMD path of linear blend skinning, `wasm32` with `simd128` only. This is the one
//! module allowed `unsafe`: for unaligned 128-bit loads of matrix rows.
#![allow(unsafe_code)]

use core::arch::wasm32::{
    f32x4, f32x4_add, f32x4_extract_lane, f32x4_mul, f32x4_splat, i32x4_shuffle, v128, v128_load,
};

/// The two 4-lane halves of a padded matrix `[m00, m10, m01, m11, tx, ty, 0, 0]`.
#[inline(always)]
fn load(m: &[f32; 8]) -> (v128, v128) {
    let ptr = m.as_ptr();
    // SAFETY: `m` is a `[f32; 8]`, 32 readable bytes; the loads read bytes 0..16 and 16..32
    // of it. `v128_load` has no alignment requirement on wasm32.
    unsafe {
        (
            v128_load(ptr.cast::<v128>()),
            v128_load(ptr.add(4).cast::<v128>()),
        )
    }
}

/// Applies a blended matrix to `(x, y)`: `[m00 x + m01 y + tx, m10 x + m11 y + ty]`.
#[inline(always)]
fn apply(linear: v128, translation: v128, x: f32, y: f32) -> (f32, f32) {
    // [m00 x, m10 x, m01 y, m11 y] + [m01 y, m11 y, ...] (upper half moved down) + t.
    let scaled = f32x4_mul(linear, f32x4(x, x, y, y));
    let upper = i32x4_shuffle::<2, 3, 2, 3>(scaled, scaled);
    let sum = f32x4_add(f32x4_add(scaled, upper), translation);
    (f32x4_extract_lane::<0>(sum), f32x4_extract_lane::<1>(sum))
}

/// `out[v] = (Σ w·M_bone) · rest[v]` for every vertex, with each padded matrix loaded as two
/// `f32x4` and blended with two multiply-adds per influence. Bone indices were checked
/// against `padded` by the caller; one out of range is skipped, never read.
pub(super) fn linear(
    rest: &[f32],
    k: usize,
    bones: &[u16],
    values: &[f32],
    padded: &[[f32; 8]],
    out: &mut [f32],
) {
    let vertices = rest.chunks_exact(2).zip(out.chunks_exact_mut(2));
    if k == 4 {
        // The common case, unrolled.
        let per_vertex = bones.chunks_exact(4).zip(values.chunks_exact(4));
        for ((p, o), (b, w)) in vertices.zip(per_vertex) {
            let (Some(m0), Some(m1), Some(m2), Some(m3)) = (
                padded.get(usize::from(b[0])),
                padded.get(usize::from(b[1])),
                padded.get(usize::from(b[2])),
                padded.get(usize::from(b[3])),
            ) else {
                continue;
            };
            let ((l0, t0), (l1, t1), (l2, t2), (l3, t3)) = (load(m0), load(m1), load(m2), load(m3));
            let (w0, w1, w2, w3) = (
                f32x4_splat(w[0]),
                f32x4_splat(w[1]),
                f32x4_splat(w[2]),
                f32x4_splat(w[3]),
            );
            // Summed in the scalar path's order, so both round identically.
            let mut linear = f32x4_mul(w0, l0);
            linear = f32x4_add(linear, f32x4_mul(w1, l1));
            linear = f32x4_add(linear, f32x4_mul(w2, l2));
            linear = f32x4_add(linear, f32x4_mul(w3, l3));
            let mut translation = f32x4_mul(w0, t0);
            translation = f32x4_add(translation, f32x4_mul(w1, t1));
            translation = f32x4_add(translation, f32x4_mul(w2, t2));
            translation = f32x4_add(translation, f32x4_mul(w3, t3));
            (o[0], o[1]) = apply(linear, translation, p[0], p[1]);
        }
        return;
    }
    let per_vertex = bones.chunks_exact(k).zip(values.chunks_exact(k));
    for ((p, o), (bones, values)) in vertices.zip(per_vertex) {
        let mut linear = f32x4_splat(0.0);
        let mut translation = f32x4_splat(0.0);
        for (&bone, &w) in bones.iter().zip(values) {
            let Some(m) = padded.get(usize::from(bone)) else {
                continue;
            };
            let (l, t) = load(m);
            let w = f32x4_splat(w);
            linear = f32x4_add(linear, f32x4_mul(w, l));
            translation = f32x4_add(translation, f32x4_mul(w, t));
        }
        (o[0], o[1]) = apply(linear, translation, p[0], p[1]);
    }
}
