//! The SIMD path of linear blend skinning, `wasm32` with `simd128` only. This is the one
//! module allowed `unsafe`: for unaligned 128-bit loads of matrix rows, weights and positions,
//! and 64-bit stores of skinned positions.
//!
//! Two kernels, both summing in the scalar path's order (so both round as it does):
//!
//! - [`linear`]: any `k`, bone indices as given, each one checked against the matrix table;
//!   `k = 4` unrolled, with one 128-bit load of the four weights, a 64-bit load of the position
//!   and a 64-bit store of the result (about 15% less time per vertex than four splatting
//!   weight loads and two scalar stores);
//! - [`linear4`]: `k = 4` over [`BoneOffsets`], byte offsets into the matrix table computed
//!   and range-checked once (when a long-lived skinner is built), so the per-vertex loop has no
//!   bounds check and no index scaling either: 25-30% less time per vertex than the `k = 4`
//!   loop of [`linear`] had before (10k and 100k vertices, 4 influences, 32 bones, node 20 on
//!   x86-64), 10-20% less than it has now.
#![allow(unsafe_code)]

use core::arch::wasm32::{
    f32x4, f32x4_add, f32x4_extract_lane, f32x4_mul, f32x4_splat, i32x4_shuffle, v128, v128_load,
    v128_load64_splat, v128_store64_lane,
};

/// Bytes of one padded matrix `[f32; 8]`.
const MATRIX_BYTES: usize = 32;

/// Four bone indices per vertex stored as byte offsets (`bone * 32`) into a table of padded
/// matrices, with the table length every offset needs. Built once; immutable after.
#[derive(Debug, Clone)]
pub(super) struct BoneOffsets {
    /// `bone * MATRIX_BYTES` for each influence, 4 per vertex.
    offsets: Vec<u16>,
    /// One more than the largest bone index (0 when there are no vertices): a matrix table at
    /// least this long has a whole matrix at every offset.
    rows_needed: usize,
}

impl BoneOffsets {
    /// The offsets of `bones` (4 per vertex), or `None` when `bones` is not a whole number of
    /// vertices or a bone's byte offset does not fit a `u16` (bone 2048 and up).
    pub(super) fn new(bones: &[u16]) -> Option<Self> {
        if !bones.len().is_multiple_of(4) {
            return None;
        }
        let mut offsets = Vec::with_capacity(bones.len());
        let mut rows_needed = 0;
        for &bone in bones {
            let offset = usize::from(bone) * MATRIX_BYTES;
            offsets.push(u16::try_from(offset).ok()?);
            rows_needed = rows_needed.max(usize::from(bone) + 1);
        }
        Some(Self {
            offsets,
            rows_needed,
        })
    }

    /// Number of vertices.
    pub(super) fn vertex_count(&self) -> usize {
        self.offsets.len() / 4
    }
}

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
    if k == 4 {
        // The common case, unrolled.
        for ((p, o), (b, w)) in quads(rest, out, bones, values) {
            let (Some(m0), Some(m1), Some(m2), Some(m3)) = (
                padded.get(usize::from(b[0])),
                padded.get(usize::from(b[1])),
                padded.get(usize::from(b[2])),
                padded.get(usize::from(b[3])),
            ) else {
                continue;
            };
            let (linear, translation) = blend4([load(m0), load(m1), load(m2), load(m3)], w);
            apply_pair(linear, translation, p, o);
        }
        return;
    }
    let vertices = rest.chunks_exact(2).zip(out.chunks_exact_mut(2));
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

/// Per vertex with four influences: its rest position, its output pair, its four bones (or
/// offsets) and its four weights, as arrays (as many vertices as every slice has whole).
#[allow(clippy::type_complexity)]
fn quads<'a>(
    rest: &'a [f32],
    out: &'a mut [f32],
    bones: &'a [u16],
    values: &'a [f32],
) -> impl Iterator<
    Item = (
        (&'a [f32; 2], &'a mut [f32; 2]),
        (&'a [u16; 4], &'a [f32; 4]),
    ),
> {
    let vertices = rest
        .as_chunks::<2>()
        .0
        .iter()
        .zip(out.as_chunks_mut::<2>().0);
    vertices.zip(
        bones
            .as_chunks::<4>()
            .0
            .iter()
            .zip(values.as_chunks::<4>().0),
    )
}

/// The weighted sum of four matrices (their linear and translation halves), summed in the
/// scalar path's order so both round identically.
#[inline(always)]
fn blend4(m: [(v128, v128); 4], w: &[f32; 4]) -> (v128, v128) {
    let [(l0, t0), (l1, t1), (l2, t2), (l3, t3)] = m;
    let (w0, w1, w2, w3) = splat4(w);
    let mut linear = f32x4_mul(w0, l0);
    linear = f32x4_add(linear, f32x4_mul(w1, l1));
    linear = f32x4_add(linear, f32x4_mul(w2, l2));
    linear = f32x4_add(linear, f32x4_mul(w3, l3));
    let mut translation = f32x4_mul(w0, t0);
    translation = f32x4_add(translation, f32x4_mul(w1, t1));
    translation = f32x4_add(translation, f32x4_mul(w2, t2));
    translation = f32x4_add(translation, f32x4_mul(w3, t3));
    (linear, translation)
}

/// Each of four weights in all four lanes: one 128-bit load and four shuffles (cheaper than
/// four splatting loads).
#[inline(always)]
fn splat4(w: &[f32; 4]) -> (v128, v128, v128, v128) {
    // SAFETY: `w` is 16 readable bytes, exactly what the load reads; no alignment needed.
    let weights = unsafe { v128_load(w.as_ptr().cast::<v128>()) };
    (
        i32x4_shuffle::<0, 0, 0, 0>(weights, weights),
        i32x4_shuffle::<1, 1, 1, 1>(weights, weights),
        i32x4_shuffle::<2, 2, 2, 2>(weights, weights),
        i32x4_shuffle::<3, 3, 3, 3>(weights, weights),
    )
}

/// [`apply`] for a position read as one 64-bit load and written as one 64-bit store.
#[inline(always)]
fn apply_pair(linear: v128, translation: v128, p: &[f32; 2], o: &mut [f32; 2]) {
    // SAFETY: `p` is 8 readable bytes, exactly what the 64-bit load reads; no alignment needed.
    let xy = unsafe { v128_load64_splat(p.as_ptr().cast::<u64>()) };
    let scaled = f32x4_mul(linear, i32x4_shuffle::<0, 0, 1, 1>(xy, xy));
    let upper = i32x4_shuffle::<2, 3, 2, 3>(scaled, scaled);
    let sum = f32x4_add(f32x4_add(scaled, upper), translation);
    // SAFETY: `o` is 8 writable bytes, exactly what the 64-bit lane store writes (lanes 0 and
    // 1: x and y); no alignment needed.
    unsafe { v128_store64_lane::<0>(sum, o.as_mut_ptr().cast::<u64>()) };
}

/// Why [`linear4`] did not run; nothing was written. The caller then takes [`linear`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum KernelError {
    /// An array length does not fit the offsets, the vertex range runs past the last vertex,
    /// or the matrix table lacks a bone the offsets name.
    Mismatch,
}

impl std::fmt::Display for KernelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KernelError::Mismatch => {
                write!(f, "arrays do not fit the bone offsets or the vertex range")
            }
        }
    }
}

impl std::error::Error for KernelError {}

/// `out[v] = (Σ w·M_bone) · rest[v]` for the vertices `first..first + out.len() / 2` of
/// `bones` (`k = 4`), as [`linear`] computes it. `rest` and `values` are those of every
/// vertex (2 and 4 floats per vertex of `bones`).
///
/// # Errors
/// [`KernelError::Mismatch`] when an array length does not fit `bones`, the range runs past the last
/// vertex, or `padded` has fewer matrices than `bones` names.
pub(super) fn linear4(
    rest: &[f32],
    bones: &BoneOffsets,
    values: &[f32],
    padded: &[[f32; 8]],
    first: usize,
    out: &mut [f32],
) -> Result<(), KernelError> {
    let n = bones.vertex_count();
    let count = out.len() / 2;
    let end = first.checked_add(count).ok_or(KernelError::Mismatch)?;
    if padded.len() < bones.rows_needed
        || rest.len() != 2 * n
        || values.len() != 4 * n
        || !out.len().is_multiple_of(2)
        || end > n
    {
        return Err(KernelError::Mismatch);
    }
    let (Some(rest), Some(offsets), Some(values)) = (
        rest.get(2 * first..2 * end),
        bones.offsets.get(4 * first..4 * end),
        values.get(4 * first..4 * end),
    ) else {
        return Err(KernelError::Mismatch);
    };
    let table = padded.as_ptr().cast::<u8>();
    for ((p, o), (b, w)) in quads(rest, out, offsets, values) {
        let matrix = |slot: u16| -> (v128, v128) {
            // SAFETY: every offset is `bone * 32` for a bone below `rows_needed` (checked in
            // `BoneOffsets::new`, and the offsets never change after), and `padded` has at
            // least `rows_needed` matrices of 32 bytes (checked above), so the 32 bytes at the
            // offset are one whole `[f32; 8]` inside `padded`; the two 16-byte loads read
            // bytes 0..16 and 16..32 of it. `v128_load` has no alignment requirement.
            unsafe {
                let m = table.add(usize::from(slot));
                (
                    v128_load(m.cast::<v128>()),
                    v128_load(m.add(16).cast::<v128>()),
                )
            }
        };
        let matrices = [matrix(b[0]), matrix(b[1]), matrix(b[2]), matrix(b[3])];
        let (linear, translation) = blend4(matrices, w);
        apply_pair(linear, translation, p, o);
    }
    Ok(())
}
