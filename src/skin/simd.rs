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
//! - [`Fixed4::linear`]: `k = 4` for a long-lived skinner, which owns a matrix table at a fixed
//!   address and stores each vertex as one record (weights, the addresses of its four matrices
//!   in that table, rest position), checked once when built: the per-vertex loop reads one
//!   stream, has no bounds check and computes no address from a bone index. 5-6% less time per
//!   vertex than the previous layout (bone byte offsets in their own array, added to the
//!   table's address per influence) at 100k vertices, 2% at 10k (4 influences, 32 bones, node
//!   20 on x86-64); 25-30% less than the bounds-checked loop of [`linear`] had before either.
#![allow(unsafe_code)]

use core::arch::wasm32::{
    f32x4, f32x4_add, f32x4_extract_lane, f32x4_mul, f32x4_splat, i32x4_shuffle,
    u32x4_extract_lane, v128, v128_load, v128_load64_splat, v128_store64_lane,
};

/// Bytes of one padded matrix `[f32; 8]`.
const MATRIX_BYTES: usize = 32;

/// The identity as a padded matrix.
const IDENTITY: [f32; 8] = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];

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
            if *w == [0.0; 4] {
                *o = *p;
                continue;
            }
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
        if values.iter().all(|&w| w == 0.0) {
            o.copy_from_slice(p);
            continue;
        }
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

/// Per vertex with four influences: its rest position, its output pair, its four bones
/// and its four weights, as arrays (as many vertices as every slice has whole).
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

/// Why [`Fixed4::linear`] did not run; nothing was written. The caller then takes [`linear`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum KernelError {
    /// The vertex range runs past the last vertex, or the output has an odd length.
    Mismatch,
}

impl std::fmt::Display for KernelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KernelError::Mismatch => {
                write!(f, "the output does not fit the vertex range")
            }
        }
    }
}

impl std::error::Error for KernelError {}

/// One vertex with four influences as [`Fixed4`] stores it: its weights, the wasm addresses
/// of its four bones' matrices in the table, and its rest position, so the kernel reads one
/// stream through one pointer (loads at constant offsets) and turns no index into an address.
/// In this order the weights' 16-byte load starts a record (records are 40 bytes); with the
/// rest position first, 100k vertices took 3-7% longer.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
struct Vertex4 {
    weights: [f32; 4],
    /// `table address + bone * 32` for each influence.
    matrices: [u32; 4],
    rest: [f32; 2],
}

/// The `k = 4` kernel's own data: the vertex records and a matrix table at a fixed address
/// the records point into. Not `Clone`: a copy's records would point into this table.
#[derive(Debug)]
pub(super) struct Fixed4 {
    vertices: Vec<Vertex4>,
    /// One padded matrix per bone the vertices name, then the identity (a `Box<[_]>`: it never
    /// grows, so it never moves); [`Fixed4::set_matrices`] writes a pose into it in place.
    table: Box<[[f32; 8]]>,
}

impl Fixed4 {
    /// The records of `rest` (2 floats per vertex), `bones` and `values` (4 per vertex), or
    /// `None` when the lengths do not fit, a rest position is not finite or an address does
    /// not fit a `u32`.
    pub(super) fn new(rest: &[f32], bones: &[u16], values: &[f32]) -> Option<Self> {
        let n = rest.len() / 2;
        if rest.len() != 2 * n || bones.len() != 4 * n || values.len() != 4 * n {
            return None;
        }
        // A vertex without weight takes the identity with weight 1 below, which gives `p`
        // only for a finite `p` (0 · ∞ is NaN); the other paths copy `p`. Rest positions are
        // not checked to be finite, so a layout with one that is not takes the general path.
        if !rest.iter().all(|x| x.is_finite()) {
            return None;
        }
        let rows = bones.iter().map(|&b| usize::from(b) + 1).max().unwrap_or(0);
        // One matrix per bone named, then the identity (row `rows`), which vertices without
        // weight take with weight 1 so they stay where they are.
        let mut table: Box<[[f32; 8]]> = vec![[0.0; 8]; rows + 1].into_boxed_slice();
        *table.last_mut()? = IDENTITY;
        let base = table.as_ptr().addr();
        let address = |row: usize| u32::try_from(base + row * MATRIX_BYTES).ok();
        let mut vertices = Vec::with_capacity(n);
        for ((p, b), w) in rest
            .as_chunks::<2>()
            .0
            .iter()
            .zip(bones.as_chunks::<4>().0)
            .zip(values.as_chunks::<4>().0)
        {
            let (weights, rows) = if *w == [0.0; 4] {
                ([1.0, 0.0, 0.0, 0.0], [rows; 4])
            } else {
                (*w, b.map(usize::from))
            };
            vertices.push(Vertex4 {
                weights,
                matrices: [
                    address(rows[0])?,
                    address(rows[1])?,
                    address(rows[2])?,
                    address(rows[3])?,
                ],
                rest: *p,
            });
        }
        Some(Self { vertices, table })
    }

    /// Writes the first matrices of `padded` (one per bone the vertices name) into the table,
    /// or returns `false` (table unchanged) when `padded` has too few.
    pub(super) fn set_matrices(&mut self, padded: &[[f32; 8]]) -> bool {
        let rows = self.table.len().saturating_sub(1);
        match (padded.get(..rows), self.table.get_mut(..rows)) {
            (Some(pose), Some(table)) => {
                table.copy_from_slice(pose);
                true
            }
            _ => false,
        }
    }

    /// `out[v] = (Σ w·M_bone) · rest[v]` for the vertices `first..first + out.len() / 2`
    /// under the matrices last set, as [`linear`] computes it.
    ///
    /// # Errors
    /// [`KernelError::Mismatch`] when the range runs past the last vertex or `out` has an odd
    /// length; nothing is written.
    pub(super) fn linear(&self, first: usize, out: &mut [f32]) -> Result<(), KernelError> {
        let count = out.len() / 2;
        let vertices = first
            .checked_add(count)
            .and_then(|end| self.vertices.get(first..end))
            .filter(|_| out.len().is_multiple_of(2))
            .ok_or(KernelError::Mismatch)?;
        let table = self.table.as_ptr().cast::<u8>();
        for (v, o) in vertices.iter().zip(out.as_chunks_mut::<2>().0) {
            // SAFETY: `v.matrices` is 16 readable bytes, exactly what the load reads; no
            // alignment needed.
            let addresses = unsafe { v128_load(v.matrices.as_ptr().cast::<v128>()) };
            let matrix = |address: u32| -> (v128, v128) {
                // SAFETY: every address is `table + row * 32` for a row below the table's
                // length (computed in `Fixed4::new` from this very table, which is a
                // `Box<[_]>` that is never replaced, grown or moved, and `Fixed4` is not
                // `Clone`), so the 32 bytes there are one whole `[f32; 8]` of the table;
                // `with_addr` keeps the table's provenance. The two 16-byte loads read bytes
                // 0..16 and 16..32 of it; `v128_load` has no alignment requirement.
                unsafe {
                    let m = table.with_addr(address as usize);
                    (
                        v128_load(m.cast::<v128>()),
                        v128_load(m.add(16).cast::<v128>()),
                    )
                }
            };
            let matrices = [
                matrix(u32x4_extract_lane::<0>(addresses)),
                matrix(u32x4_extract_lane::<1>(addresses)),
                matrix(u32x4_extract_lane::<2>(addresses)),
                matrix(u32x4_extract_lane::<3>(addresses)),
            ];
            let (linear, translation) = blend4(matrices, &v.weights);
            apply_pair(linear, translation, &v.rest, o);
        }
        Ok(())
    }
}
