//! The shared sorting helpers (src/sort.rs) give the same order as the standard library's
//! stable sorts with the comparators the call sites used before, ties and odd floats
//! included. Runs natively and on wasm32.

use sprite_rig::both_targets;
use sprite_rig::sort;
use std::cmp::Ordering;

/// A small deterministic generator (64-bit LCG, high bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }
}

/// Floats with many ties, both zeros, infinities, NaNs and subnormals.
fn odd_floats(rng: &mut Lcg, n: usize) -> Vec<f32> {
    let specials = [
        0.0,
        -0.0,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        -f32::NAN,
        f32::MIN_POSITIVE / 2.0,
        -f32::MIN_POSITIVE / 2.0,
        f32::MAX,
        f32::MIN,
    ];
    (0..n)
        .map(|_| match rng.next() % 4 {
            0 => specials[(rng.next() as usize) % specials.len()],
            1 => (rng.next() % 8) as f32 * 0.25 - 1.0,
            _ => f32::from_bits(rng.next()),
        })
        .collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

both_targets! {
    fn f32_key_orders_as_total_cmp_and_inverts() {
        let mut rng = Lcg(7);
        let v = odd_floats(&mut rng, 400);
        for &a in &v {
            assert_eq!(sort::f32_from_key(sort::f32_key(a)).to_bits(), a.to_bits());
            for &b in v.iter().take(60) {
                assert_eq!(sort::f32_key(a).cmp(&sort::f32_key(b)), a.total_cmp(&b), "{a} {b}");
            }
        }
    }

    fn i32_key_orders_as_signed() {
        let values = [i32::MIN, -5, -1, 0, 1, 7, i32::MAX];
        for &a in &values {
            for &b in &values {
                assert_eq!(sort::i32_key(a).cmp(&sort::i32_key(b)), a.cmp(&b));
            }
        }
    }

    fn integer_sorts_match_std() {
        let mut rng = Lcg(11);
        for n in [0usize, 1, 2, 3, 17, 20, 33, 500] {
            let v64: Vec<u64> = (0..n).map(|_| (u64::from(rng.next()) << 32) | u64::from(rng.next() % 5)).collect();
            let (mut got, mut want) = (v64.clone(), v64);
            sort::sort_u64(&mut got);
            want.sort();
            assert_eq!(got, want);

            let v32: Vec<u32> = (0..n).map(|_| rng.next() % 50).collect();
            let (mut got, mut want) = (v32.clone(), v32);
            sort::sort_u32(&mut got);
            want.sort();
            assert_eq!(got, want);

            let v16: Vec<u16> = (0..n).map(|_| (rng.next() % 70_000) as u16).collect();
            let (mut got, mut want) = (v16.clone(), v16);
            sort::sort_u16(&mut got);
            want.sort();
            assert_eq!(got, want);

            let vs: Vec<usize> = (0..n).map(|_| (rng.next() % 50) as usize).collect();
            let (mut got, mut want) = (vs.clone(), vs);
            sort::sort_usize(&mut got);
            want.sort();
            assert_eq!(got, want);
        }
        let mut extremes = vec![u32::MAX, 0, u32::MAX - 1, 1];
        sort::sort_u32(&mut extremes);
        assert_eq!(extremes, [0, 1, u32::MAX - 1, u32::MAX]);
    }

    fn float_sort_matches_total_cmp() {
        let mut rng = Lcg(3);
        for n in [0usize, 1, 5, 40, 300] {
            let v = odd_floats(&mut rng, n);
            let (mut got, mut want) = (v.clone(), v);
            sort::sort_f32(&mut got);
            want.sort_by(f32::total_cmp);
            assert_eq!(bits(&got), bits(&want));
        }
    }

    fn key_sort_is_stable_like_sort_by() {
        // Descending by weight, ties in input order: the export's and autobones' order.
        let mut rng = Lcg(5);
        for n in [0usize, 1, 2, 9, 64, 700] {
            let weights = odd_floats(&mut rng, n);
            let v: Vec<(usize, f32)> = weights.into_iter().enumerate().map(|(i, w)| (i * 3 % 7, w)).collect();
            let (mut got, mut want) = (v.clone(), v);
            sort::sort_by_u32_key(&mut got, |e| !sort::f32_key(e.1));
            want.sort_by(|a, b| b.1.total_cmp(&a.1));
            let pairs = |v: &[(usize, f32)]| v.iter().map(|&(i, w)| (i, w.to_bits())).collect::<Vec<_>>();
            assert_eq!(pairs(&got), pairs(&want));
        }
        // Layer indices by draw order, ties in list order: `Rig::draw_order`'s order.
        let draw: Vec<i32> = (0..200).map(|_| (rng.next() % 9) as i32 - 4).collect();
        let mut got: Vec<usize> = (0..draw.len()).collect();
        let mut want = got.clone();
        sort::sort_by_u32_key(&mut got, |&i| sort::i32_key(draw[i]));
        want.sort_by_key(|&i| draw[i]);
        assert_eq!(got, want);
    }

    fn comparator_sort_is_stable_like_sort_by() {
        let mut rng = Lcg(9);
        for n in [0usize, 1, 2, 3, 19, 21, 100, 1000] {
            // Vectors compared by first element only: many ties, told apart by the rest.
            let v: Vec<Vec<u32>> = (0..n).map(|i| vec![rng.next() % 6, i as u32]).collect();
            let cmp = |a: &Vec<u32>, b: &Vec<u32>| a.first().cmp(&b.first());
            let (mut got, mut want) = (v.clone(), v);
            sort::sort_by(&mut got, cmp);
            want.sort_by(cmp);
            assert_eq!(got, want);
        }
        let order = sort::stable_order(6, &mut |a, b| (a % 3).cmp(&(b % 3)).reverse());
        assert_eq!(order, [2, 5, 1, 4, 0, 3]);
        // An order that is not total (NaN keys): every element is kept, once.
        let v = [1.0f64, f64::NAN, 0.5, f64::NAN, -2.0];
        let mut got = v.to_vec();
        sort::sort_by(&mut got, |a, b| a.partial_cmp(b).unwrap_or(Ordering::Equal));
        assert_eq!(got.len(), v.len());
        assert_eq!(got.iter().filter(|x| x.is_nan()).count(), 2);
    }
}
