//! Weights benchmarks: 256² with 12 bones, 1024² with 32 bones, 2048² with 64 bones, each
//! against one bone's full-image distance pass on the same mask (the baseline the issue
//! asks the bone count to be compared with), and 1024² with 8, 32 and 64 bones to show how
//! the work grows with the bone count. Synthetic masks: the t-rex fixture upscaled.
//! Run: `cargo bench --bench weights` (filter with e.g. `-- 1024`).

mod common;

use common::{bones, scaled_mask, vertices};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use glam::Vec2;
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
    for (side, n) in [(256u32, 12usize), (1024, 32), (2048, 64)] {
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

    // The same 1024² mask with 8, 32 and 64 bones: the work should barely grow.
    let mut group = c.benchmark_group("bone_count_1024");
    group.sample_size(10);
    group.warm_up_time(WARM_UP);
    group.measurement_time(MEASUREMENT);
    let mask = scaled_mask(1024);
    let verts = vertices(&mask);
    let options = WeightOptions::default().with_smoothness(64.0);
    for n in [8usize, 32, 64] {
        let skel = bones(&mask, n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &skel, |b, s| {
            b.iter(|| compute_weights(&mask, s, &verts, &[], &options).unwrap())
        });
    }
    group.finish();
}

/// Issue 9's end-to-end target: the full auto-rig (mesh, then weights for 32 bones) of a
/// 1024² sprite against the seed's reference algorithm alone (a 4-neighbour breadth-first
/// pass per bone, Manhattan distance, over the whole image).
fn auto_rig(c: &mut Criterion) {
    let mut group = c.benchmark_group("auto_rig_1024");
    group.sample_size(10);
    group.warm_up_time(WARM_UP);
    group.measurement_time(MEASUREMENT);
    let mask = scaled_mask(1024);
    let skel = bones(&mask, 32);
    let options = WeightOptions::default().with_smoothness(64.0);
    group.bench_function("full_auto_rig", |b| {
        b.iter(|| {
            let mesh = sprite_rig::build_mesh(&mask, &sprite_rig::MeshOptions::default()).unwrap();
            let vertices: Vec<Vec2> = mesh.positions_px().iter().map(|v| v.as_vec2()).collect();
            compute_weights(&mask, &skel, &vertices, mesh.triangles(), &options).unwrap()
        })
    });
    group.bench_function("reference_bfs_per_bone", |b| {
        b.iter(|| {
            skel.bones()
                .iter()
                .map(|bone| distance_field(&mask, bone.head, bone.tail, Metric::Manhattan).unwrap())
                .collect::<Vec<_>>()
        })
    });
    group.finish();
}

criterion_group!(benches, bench, auto_rig);
criterion_main!(benches);
