//! Meshing benchmark: each fixture sprite at default options, and t-rex upscaled to
//! 2048x2048 (bilinear on alpha). Prints triangle counts and a quick timing table, then
//! runs criterion with a small sample. `cargo bench --bench native -- build_mesh`.

use criterion::{criterion_group, Criterion};
use sprite_rig::{build_mesh, Mask, MeshOptions};
use std::hint::black_box;
use std::time::{Duration, Instant};

const SPRITES: [(&str, &[u8]); 8] = [
    ("cat", include_bytes!("../../tests/fixtures/cat.png")),
    ("crab", include_bytes!("../../tests/fixtures/crab.png")),
    ("dancer", include_bytes!("../../tests/fixtures/dancer.png")),
    ("fencer", include_bytes!("../../tests/fixtures/fencer.png")),
    (
        "flamingo",
        include_bytes!("../../tests/fixtures/flamingo.png"),
    ),
    ("horse", include_bytes!("../../tests/fixtures/horse.png")),
    ("lizard", include_bytes!("../../tests/fixtures/lizard.png")),
    ("t-rex", include_bytes!("../../tests/fixtures/t-rex.png")),
];

fn load(png: &[u8]) -> Mask {
    match Mask::from_png(png, 128) {
        Ok(m) => m,
        Err(e) => panic!("fixture does not decode: {e}"),
    }
}

/// Bilinear upscale of the alpha channel by an integer factor.
fn upscale(mask: &Mask, factor: u32) -> Mask {
    let (w, h) = (mask.width(), mask.height());
    let (nw, nh) = (w * factor, h * factor);
    let mut alpha = Vec::with_capacity((nw * nh) as usize);
    for y in 0..nh {
        let sy = (f64::from(y) + 0.5) / f64::from(factor) - 0.5;
        let (y0, fy) = (sy.floor(), sy - sy.floor());
        for x in 0..nw {
            let sx = (f64::from(x) + 0.5) / f64::from(factor) - 0.5;
            let (x0, fx) = (sx.floor(), sx - sx.floor());
            let a = |dx: f64, dy: f64| f64::from(mask.alpha_at((x0 + dx) as i64, (y0 + dy) as i64));
            let top = a(0.0, 0.0) * (1.0 - fx) + a(1.0, 0.0) * fx;
            let bottom = a(0.0, 1.0) * (1.0 - fx) + a(1.0, 1.0) * fx;
            alpha.push((top * (1.0 - fy) + bottom * fy).round() as u8);
        }
    }
    match Mask::from_alpha(nw, nh, alpha, mask.threshold()) {
        Ok(m) => m,
        Err(e) => panic!("upscaled mask: {e}"),
    }
}

fn inputs() -> Vec<(String, Mask)> {
    let mut all: Vec<(String, Mask)> = SPRITES
        .iter()
        .map(|(n, png)| ((*n).to_owned(), load(png)))
        .collect();
    let big = upscale(&load(SPRITES[7].1), 8);
    all.push(("t-rex-2048".to_owned(), big));
    all
}

fn bench(c: &mut Criterion) {
    let options = MeshOptions::default();
    let inputs = inputs();
    println!("| input | vertices | triangles | outline vertices | min angle | opaque outside | best of 5 (ms) | warnings |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, mask) in &inputs {
        let mut best = Duration::MAX;
        let mut last = None;
        for _ in 0..5 {
            let t = Instant::now();
            let mesh = build_mesh(mask, &options);
            best = best.min(t.elapsed());
            last = Some(mesh);
        }
        let Some(Ok(mesh)) = last else {
            panic!("{name}: meshing failed");
        };
        let q = mesh.quality();
        let warnings: Vec<String> = q.warnings.iter().map(ToString::to_string).collect();
        println!(
            "| {name} | {} | {} | {} | {:.2} | {} | {:.1} | {} |",
            q.vertex_count,
            q.triangle_count,
            q.outline_vertex_count,
            q.min_angle_deg,
            q.opaque_pixels_outside,
            best.as_secs_f64() * 1e3,
            warnings.join("; ")
        );
    }
    let mut group = c.benchmark_group("build_mesh");
    // Criterion's smallest sample and short windows: `npm run bench` must fit in 10 minutes
    // on a shared 2-core machine.
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(200));
    group.measurement_time(Duration::from_millis(500));
    for (name, mask) in &inputs {
        group.bench_function(name.as_str(), |b| {
            b.iter(|| build_mesh(black_box(mask), &options))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
