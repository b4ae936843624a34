//! Property test (native only): for random masks, bones, meshes and options, weights are
//! always finite, non-negative, at most K per vertex and sum to 1 within 1e-6.
#![cfg(not(target_arch = "wasm32"))]

mod common;

use common::grid_mesh;
use glam::Vec2;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use sprite_rig::weights::compute_weights;
use sprite_rig::{Bone, Mask, Metric, Skeleton, WeightMode, WeightOptions};

#[derive(Debug, Clone)]
struct Case {
    w: u32,
    h: u32,
    alpha: Vec<u8>,
    bones: Vec<([f32; 4], Option<f32>)>,
    k: usize,
    smoothness: f32,
    epsilon: f32,
    metric: u8,
    smoothed: bool,
    step: u32,
}

fn case() -> impl Strategy<Value = Case> {
    (8u32..40, 8u32..40).prop_flat_map(|(w, h)| {
        (
            // Blobs: mostly opaque cells with random holes and cuts.
            prop::collection::vec(
                prop::sample::select(vec![0u8, 255, 255, 255, 200, 90]),
                (w * h) as usize,
            ),
            prop::collection::vec(
                (
                    [
                        -10.0f32..50.0,
                        -10.0f32..50.0,
                        -10.0f32..50.0,
                        -10.0f32..50.0,
                    ],
                    prop::option::of(0.2f32..40.0),
                ),
                1..7,
            ),
            1usize..=8,
            0.3f32..60.0,
            prop::sample::select(vec![0.0f32, 1e-6, 1e-4, 0.01, 0.2]),
            0u8..3,
            any::<bool>(),
            1u32..4,
        )
            .prop_map(
                move |(alpha, bones, k, smoothness, epsilon, metric, smoothed, step)| Case {
                    w,
                    h,
                    alpha,
                    bones,
                    k,
                    smoothness,
                    epsilon,
                    metric,
                    smoothed,
                    step,
                },
            )
    })
}

#[test]
fn weights_are_always_normalized_and_finite() {
    let config = Config {
        cases: 200,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    runner
        .run(&case(), |c| {
            let mask = Mask::from_alpha(c.w, c.h, c.alpha.clone(), 128).unwrap();
            let bones: Vec<Bone> = c
                .bones
                .iter()
                .enumerate()
                .map(|(i, &([a, b, x, y], s))| {
                    let bone = Bone::new(format!("b{i}"), Vec2::new(a, b), Vec2::new(x, y));
                    match s {
                        Some(s) => bone.with_smoothness(s),
                        None => bone,
                    }
                })
                .collect();
            let skel = Skeleton::new(bones).unwrap();
            let (mut vertices, triangles) = grid_mesh(&mask, c.step);
            // Plus some loose vertices anywhere, even off the image.
            vertices.extend([
                Vec2::new(-3.0, 2.0),
                Vec2::new(c.w as f32 + 5.0, 1.0),
                Vec2::new(0.0, 0.0),
            ]);
            let metric =
                [Metric::Chamfer, Metric::Manhattan, Metric::StraightLine][c.metric as usize];
            let mode = if c.smoothed {
                WeightMode::Smoothed
            } else {
                WeightMode::Geodesic
            };
            let options = WeightOptions::default()
                .with_max_influences(c.k)
                .with_smoothness(c.smoothness)
                .with_epsilon(c.epsilon)
                .with_metric(metric)
                .with_mode(mode);
            let w = compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap();
            prop_assert_eq!(w.vertex_count(), vertices.len());
            prop_assert_eq!(w.bones().len(), vertices.len() * c.k);
            for v in 0..vertices.len() {
                let list: Vec<(u16, f32)> = w.influences(v).collect();
                prop_assert!(
                    !list.is_empty() && list.len() <= c.k,
                    "vertex {} {:?}",
                    v,
                    list
                );
                let sum: f32 = list.iter().map(|e| e.1).sum();
                prop_assert!(
                    (sum - 1.0).abs() <= 1e-6,
                    "vertex {} sums to {}: {:?}",
                    v,
                    sum,
                    list
                );
                for &(b, x) in &list {
                    prop_assert!(
                        x.is_finite() && x > 0.0 && x <= 1.0,
                        "vertex {} {:?}",
                        v,
                        list
                    );
                    prop_assert!((b as usize) < skel.len());
                }
            }
            Ok(())
        })
        .unwrap();
}
