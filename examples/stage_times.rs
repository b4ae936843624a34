//! Times each meshing stage on t-rex upscaled 8x (nearest): `cargo run --release --example stage_times`.
use sprite_rig::outline::{simplify, trace, SimplifyOptions};
use sprite_rig::{build_mesh, Mask, MeshOptions};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let small = Mask::from_png(include_bytes!("../tests/fixtures/t-rex.png"), 128)?;
    let f = 8;
    let (w, h) = (small.width() * f, small.height() * f);
    let mut alpha = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            alpha.push(small.alpha_at(i64::from(x / f), i64::from(y / f)));
        }
    }
    let mask = Mask::from_alpha(w, h, alpha, 128)?;
    let t = Instant::now();
    let o = trace(&mask, 128);
    let t_trace = t.elapsed();
    let t = Instant::now();
    let s = simplify(&o, &SimplifyOptions::default());
    let t_simplify = t.elapsed();
    let t = Instant::now();
    let mesh = build_mesh(&mask, &MeshOptions::default())?;
    let t_all = t.elapsed();
    let n: usize = (0..s.ring_count()).map(|r| s.ring_points(r).len()).sum();
    println!(
        "trace {:?}, simplify {:?} ({} -> {n} points), build_mesh total {:?}, {} triangles",
        t_trace,
        t_simplify,
        o.rings().iter().map(|r| r.points.len()).sum::<usize>(),
        t_all,
        mesh.quality().triangle_count
    );
    Ok(())
}
