//! Shared sorting helpers, so that the crate compiles the standard library's sorts only
//! twice (issue 9, `docs/SIZE.md`).
//!
//! Every `sort*` call on a distinct element type or comparator closure instantiates its own
//! copy of the standard library's sort (quicksort, driftsort, small-sort networks: 3 to 8 KB
//! of wasm each). The crate's call sites go through here instead, onto two instantiations:
//!
//! * [`sort_u64`]: plain `u64` keys, unstable (equal keys are indistinguishable, so the
//!   order is fully determined). Integers, and elements whose order packs into a `u64` key
//!   ([`sort_by_u32_key`]: a 32-bit key and the element's position), sort through it.
//! * [`stable_order`]: a stable sort of the indices `0..len` with a comparator passed as a
//!   `dyn` closure, for orders that do not pack ([`sort_by`]).
//!
//! Every helper is stable (or sorts values whose ties are indistinguishable), so it gives the
//! same order as the standard library's stable `sort_by` with the same comparator.
//!
//! ```
//! use sprite_rig::sort;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Heaviest first, ties in their original order, as `sort_by(|a, b| b.1.total_cmp(&a.1))`.
//! let mut influences = vec![(0u16, 0.25f32), (1, 0.5), (2, 0.25), (3, 1.0)];
//! sort::sort_by_u32_key(&mut influences, |e| !sort::f32_key(e.1));
//! assert_eq!(influences, [(3, 1.0), (1, 0.5), (0, 0.25), (2, 0.25)]);
//!
//! let mut rings = vec![vec![3u32, 4], vec![1], vec![2, 2, 2]];
//! sort::sort_by(&mut rings, |a, b| a.len().cmp(&b.len()));
//! assert_eq!(rings, [vec![1], vec![3, 4], vec![2, 2, 2]]);
//! # Ok(())
//! # }
//! ```

use std::cmp::Ordering;

/// Sorts `keys` ascending (unstable: equal `u64`s are indistinguishable). The one place the
/// crate instantiates the standard library's unstable sort.
pub fn sort_u64(keys: &mut [u64]) {
    keys.sort_unstable();
}

/// Sorts `values` ascending, through [`sort_u64`].
pub fn sort_u32(values: &mut [u32]) {
    let mut keys: Vec<u64> = values.iter().map(|&v| u64::from(v)).collect();
    sort_u64(&mut keys);
    for (v, k) in values.iter_mut().zip(keys) {
        // Exact: every key came from a `u32`.
        *v = k as u32;
    }
}

/// Sorts `values` ascending, through [`sort_u64`].
pub fn sort_u16(values: &mut [u16]) {
    let mut keys: Vec<u64> = values.iter().map(|&v| u64::from(v)).collect();
    sort_u64(&mut keys);
    for (v, k) in values.iter_mut().zip(keys) {
        // Exact: every key came from a `u16`.
        *v = k as u16;
    }
}

/// Sorts `values` ascending, through [`sort_u64`].
pub fn sort_usize(values: &mut [usize]) {
    let mut keys: Vec<u64> = values.iter().map(|&v| v as u64).collect();
    sort_u64(&mut keys);
    for (v, k) in values.iter_mut().zip(keys) {
        // Exact: every key came from a `usize`.
        *v = k as usize;
    }
}

/// Sorts `values` ascending in the order of [`f32::total_cmp`], through [`sort_u64`].
pub fn sort_f32(values: &mut [f32]) {
    let mut keys: Vec<u64> = values.iter().map(|&v| u64::from(f32_key(v))).collect();
    sort_u64(&mut keys);
    for (v, k) in values.iter_mut().zip(keys) {
        // Exact: every key came from `f32_key`.
        *v = f32_from_key(k as u32);
    }
}

/// A `u32` whose unsigned order is [`f32::total_cmp`]'s order of `x` (`-0.0` before `0.0`,
/// NaNs at the ends); `!f32_key(x)` orders descending.
#[must_use]
pub fn f32_key(x: f32) -> u32 {
    let bits = x.to_bits();
    if bits >> 31 == 1 {
        !bits
    } else {
        bits | 0x8000_0000
    }
}

/// The inverse of [`f32_key`].
#[must_use]
pub fn f32_from_key(key: u32) -> f32 {
    f32::from_bits(if key >> 31 == 1 {
        key & 0x7fff_ffff
    } else {
        !key
    })
}

/// A `u32` whose unsigned order is the signed order of `x`.
#[must_use]
pub fn i32_key(x: i32) -> u32 {
    (x as u32) ^ 0x8000_0000
}

/// Stable sort of `values` by a 32-bit key, ascending; equal keys keep their order. Packs
/// key and position into one `u64` for [`sort_u64`] (slices of more than `u32::MAX`
/// elements, which only a 64-bit target can hold, take [`stable_order`] instead).
pub fn sort_by_u32_key<T>(values: &mut [T], mut key: impl FnMut(&T) -> u32) {
    if values.len() < 2 {
        return;
    }
    let mut order: Vec<usize> = if u32::try_from(values.len()).is_ok() {
        let mut packed: Vec<u64> = values
            .iter()
            .enumerate()
            .map(|(i, v)| (u64::from(key(v)) << 32) | i as u64)
            .collect();
        sort_u64(&mut packed);
        packed.iter().map(|&p| (p & 0xffff_ffff) as usize).collect()
    } else {
        let keys: Vec<u32> = values.iter().map(key).collect();
        stable_order(values.len(), &mut |a, b| keys.get(a).cmp(&keys.get(b)))
    };
    apply_order(values, &mut order);
}

/// The indices `0..len` in the order `compare` gives them, equal ones in increasing order
/// (a stable sort of the indices). The one place the crate instantiates the standard
/// library's stable sort; the comparator is a `dyn` closure so every caller shares it.
#[must_use]
pub fn stable_order(len: usize, compare: &mut dyn FnMut(usize, usize) -> Ordering) -> Vec<usize> {
    let mut order: Vec<usize> = (0..len).collect();
    order.sort_by(|&a, &b| compare(a, b));
    order
}

/// Up to this many elements [`sort_by`] sorts in place by insertion, without allocating
/// (the standard library's sorts do the same below 20).
const INSERTION_MAX: usize = 20;

/// Stable sort of `values` with `compare`, the same order as `values.sort_by(compare)`:
/// by insertion for short slices, else through [`stable_order`] (then each element is
/// moved once, in place).
pub fn sort_by<T>(values: &mut [T], mut compare: impl FnMut(&T, &T) -> Ordering) {
    if values.len() < 2 {
        return;
    }
    if values.len() <= INSERTION_MAX {
        for i in 1..values.len() {
            // Move element i left past every element it is strictly less than.
            for j in (1..=i).rev() {
                match values.get_mut(j - 1..=j) {
                    Some([a, b]) if compare(a, b) == Ordering::Greater => std::mem::swap(a, b),
                    _ => break,
                }
            }
        }
        return;
    }
    let mut order = {
        let v: &[T] = values;
        stable_order(v.len(), &mut |a, b| match (v.get(a), v.get(b)) {
            (Some(x), Some(y)) => compare(x, y),
            _ => Ordering::Equal,
        })
    };
    apply_order(values, &mut order);
}

/// Rearranges `values` so that position `p` holds what was at `order[p]` (`order` a
/// permutation of `0..values.len()`), in place by following its cycles; `order` is used up.
fn apply_order<T>(values: &mut [T], order: &mut [usize]) {
    for start in 0..order.len() {
        let mut p = start;
        while let Some(slot) = order.get_mut(p) {
            let from = std::mem::replace(slot, p);
            if from == start || from == p || from >= values.len() {
                break;
            }
            values.swap(p, from);
            p = from;
        }
    }
}
