//! Issue 9's native ratios, timed interleaved: one bone's full-image pass, the weights for
//! 32 and 64 bones, the full auto-rig and the seed's reference (a 4-neighbour BFS per bone)
//! on the same 1024² t-rex scene, each timed once per round over many rounds, so machine
//! load hits a baseline and the figure compared with it alike. Criterion (`weights.rs`)
//! times each benchmark in its own window, and on a shared machine the ratio of two such
//! windows drifts with the load between them (1.15x to 1.70x for 64 against 32 bones).
//!
//! Prints a table; with `SPRITE_RIG_RATIOS_JSON=path` also writes the medians as JSON (read
//! by `bench/run.js`). Run: `cargo bench --bench native -- --ratios` (`SPRITE_RIG_RATIOS_ROUNDS=n`,
//! default 9, cut from 15 so `npm run bench` keeps within 10 minutes on a slow host).

use crate::common::{bones, scaled_mask, vertices};
use glam::Vec2;
use sprite_rig::distance::distance_field;
use sprite_rig::weights::compute_weights;
use sprite_rig::{build_mesh, MeshOptions, Metric, WeightOptions};
use std::hint::black_box;
use std::time::Instant;

/// Milliseconds `f` takes, once.
fn time<T>(f: impl FnOnce() -> T) -> f64 {
    let t0 = Instant::now();
    black_box(f());
    t0.elapsed().as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

const NAMES: [&str; 5] = ["onePass", "bones32", "bones64", "autoRig", "reference"];

/// Times the rounds and prints (and, with `SPRITE_RIG_RATIOS_JSON`, writes) the medians.
pub fn run() {
    let rounds: usize = std::env::var("SPRITE_RIG_RATIOS_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(9);
    let mask = scaled_mask(1024);
    let verts = vertices(&mask);
    let options = WeightOptions::default().with_smoothness(64.0);
    let skel32 = bones(&mask, 32);
    let skel64 = bones(&mask, 64);
    let b0 = skel32.bone(0).unwrap().clone();
    let mesh_options = MeshOptions::default();

    let mut runs: [Box<dyn FnMut() -> f64>; 5] = [
        Box::new(|| time(|| distance_field(&mask, b0.head, b0.tail, Metric::Chamfer).unwrap())),
        Box::new(|| time(|| compute_weights(&mask, &skel32, &verts, &[], &options).unwrap())),
        Box::new(|| time(|| compute_weights(&mask, &skel64, &verts, &[], &options).unwrap())),
        Box::new(|| {
            time(|| {
                let mesh = build_mesh(&mask, &mesh_options).unwrap();
                let v: Vec<Vec2> = mesh.positions_px().iter().map(|p| p.as_vec2()).collect();
                compute_weights(&mask, &skel32, &v, mesh.triangles(), &options).unwrap()
            })
        }),
        Box::new(|| {
            time(|| {
                skel32
                    .bones()
                    .iter()
                    .map(|bone| {
                        distance_field(&mask, bone.head, bone.tail, Metric::Manhattan).unwrap()
                    })
                    .collect::<Vec<_>>()
            })
        }),
    ];
    // One untimed warm-up round, then rounds alternating forward and backward so no figure
    // always follows the same one.
    for run in runs.iter_mut() {
        run();
    }
    let mut ms: Vec<[f64; 5]> = Vec::with_capacity(rounds);
    for r in 0..rounds {
        let mut row = [0.0; 5];
        let order: Vec<usize> = if r % 2 == 0 {
            (0..5).collect()
        } else {
            (0..5).rev().collect()
        };
        for i in order {
            row[i] = runs[i]();
        }
        ms.push(row);
    }
    let col = |i: usize| median(ms.iter().map(|row| row[i]).collect());
    let ratio = |a: usize, b: usize| median(ms.iter().map(|row| row[a] / row[b]).collect());
    let medians: Vec<f64> = (0..5).map(col).collect();
    let ratios = [
        ("bones32VsOnePass", ratio(1, 0)),
        ("bones64VsBones32", ratio(2, 1)),
        ("autoRigVsReference", ratio(3, 4)),
    ];

    println!("interleaved native ratios, 1024² t-rex, {rounds} rounds (medians)");
    for (name, m) in NAMES.iter().zip(&medians) {
        println!("  {name:<10} {m:9.2} ms");
    }
    for (name, r) in &ratios {
        println!("  {name:<20} {r:6.3}x");
    }
    if let Ok(path) = std::env::var("SPRITE_RIG_RATIOS_JSON") {
        let ms_json: Vec<String> = NAMES
            .iter()
            .zip(&medians)
            .map(|(n, m)| format!("\"{n}\": {m}"))
            .collect();
        let ratio_json: Vec<String> = ratios
            .iter()
            .map(|(n, r)| format!("\"{n}\": {r}"))
            .collect();
        let json = format!(
            "{{\"rounds\": {rounds}, \"vertices\": {}, \"medianMs\": {{{}}}, \"medianRatio\": {{{}}}}}\n",
            verts.len(),
            ms_json.join(", "),
            ratio_json.join(", ")
        );
        std::fs::write(&path, json).unwrap();
    }
}
