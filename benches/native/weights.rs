//! Weights benchmarks: 256² with 12 bones and 1024² with 32 bones, each
//! against one bone's full-image distance pass on the same mask (the baseline the issue
//! asks the bone count to be compared with). Synthetic masks: the t-rex fixture upscaled.
//! 64 bones (at 1024²), the bone-count growth and the full auto-rig against the reference
//! BFS are timed interleaved in `ratios.rs` instead of in criterion windows of their own
//! (those criterion copies and 2048² with 64 bones were most of criterion's time in
//! `npm run bench`; the wasm benchmark times 2048² with 64 bones).
//! Run: `cargo bench --bench native -- weights/` (filter further with e.g. `weights/.*1024`).

use crate::common::{bones, scaled_mask, vertices};
use criterion::{criterion_group, BenchmarkId, Criterion};
use sprite_rig::distance::distance_field;
use sprite_rig::weights::compute_weights;
use sprite_rig::{Metric, WeightOptions};
use std::time::Duration;

/// Criterion's windows, cut so `npm run bench` fits in 10 minutes on a shared 2-core machine
/// (with 10 samples, the smallest criterion allows, a slow benchmark takes 10 runs anyway).
const WARM_UP: Duration = Duration::from_millis(200);
const MEASUREMENT: Duration = Duration::from_secs(1);

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("weights");
    group.sample_size(10);
    group.warm_up_time(WARM_UP);
    group.measurement_time(MEASUREMENT);
    for (side, n) in [(256u32, 12usize), (1024, 32)] {
        let mask = scaled_mask(side);
        let skel = bones(&mask, n);
        let verts = vertices(&mask);
        let options = WeightOptions::default().with_smoothness(16.0 * side as f32 / 256.0);
        let b0 = skel.bone(0).unwrap().clone();
        group.bench_with_input(
            BenchmarkId::new("one_bone_full_pass", side),
            &mask,
            |b, m| b.iter(|| distance_field(m, b0.head, b0.tail, Metric::Chamfer).unwrap()),
        );
        group.bench_with_input(
            BenchmarkId::new(format!("{n}_bones"), side),
            &mask,
            |b, m| b.iter(|| compute_weights(m, &skel, &verts, &[], &options).unwrap()),
        );
    }
    group.finish();
}

criterion_group!(benches, bench);
