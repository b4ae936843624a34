//! Degenerate large inputs (long strips, checkerboards, noise), timed:
//! `cargo run --release --example stress`.
use sprite_rig::{build_mesh, Mask, MeshOptions};
use std::time::Instant;

fn run(
    name: &str,
    w: u32,
    h: u32,
    f: impl Fn(u32, u32) -> u8,
    options: &MeshOptions,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut alpha = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            alpha.push(f(x, y));
        }
    }
    let mask = Mask::from_alpha(w, h, alpha, 128)?;
    let t = Instant::now();
    let mesh = build_mesh(&mask, options)?;
    let q = mesh.quality();
    println!(
        "{name}: {:?}, {} vertices, {} triangles, loops {}/{} (of {}), outside {}, dropped {}, warnings {:?}",
        t.elapsed(), q.vertex_count, q.triangle_count, q.mesh_loops, q.mask_loops_kept, q.mask_loops,
        q.opaque_pixels_outside, q.opaque_pixels_dropped,
        q.warnings.iter().map(ToString::to_string).collect::<Vec<_>>()
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let d = MeshOptions::default();
    let all = MeshOptions::default()
        .with_min_island_area(0)
        .with_min_hole_area(0);
    run("16384x1 opaque", 16384, 1, |_, _| 255, &d)?;
    run("1x16384 opaque", 1, 16384, |_, _| 255, &d)?;
    run(
        "checker 512 default",
        512,
        512,
        |x, y| if (x + y) % 2 == 0 { 255 } else { 0 },
        &d,
    )?;
    run(
        "checker 256 keep all",
        256,
        256,
        |x, y| if (x + y) % 2 == 0 { 255 } else { 0 },
        &all,
    )?;
    let noise = |x: u32, y: u32| {
        let mut z = (u64::from(y) << 32 | u64::from(x)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        z ^= z >> 29;
        z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        (z >> 56) as u8
    };
    run("noise 1024 default", 1024, 1024, noise, &d)?;
    {
        let mut alpha = Vec::new();
        for y in 0..1024 {
            for x in 0..1024 {
                alpha.push(noise(x, y));
            }
        }
        let mask = Mask::from_alpha(1024, 1024, alpha, 128)?;
        let t = Instant::now();
        let o = sprite_rig::outline::trace(&mask, 128);
        println!("  trace {:?} ({} rings)", t.elapsed(), o.rings().len());
        let t = Instant::now();
        let s = sprite_rig::outline::simplify(&o, &sprite_rig::outline::SimplifyOptions::default());
        println!(
            "  simplify all rings {:?} ({})",
            t.elapsed(),
            s.ring_count()
        );
    }
    run("noise 256 keep all", 256, 256, noise, &all)?;
    run("4096 opaque", 4096, 4096, |_, _| 255, &d)?;
    Ok(())
}
