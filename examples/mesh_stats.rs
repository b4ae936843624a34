//! Prints mesh statistics for the eight fixture sprites: `cargo run --release --example mesh_stats`.
use sprite_rig::{build_mesh, Mask, MeshOptions};
use std::time::Instant;

const SPRITES: [(&str, &[u8]); 8] = [
    ("cat", include_bytes!("../tests/fixtures/cat.png")),
    ("crab", include_bytes!("../tests/fixtures/crab.png")),
    ("dancer", include_bytes!("../tests/fixtures/dancer.png")),
    ("fencer", include_bytes!("../tests/fixtures/fencer.png")),
    ("flamingo", include_bytes!("../tests/fixtures/flamingo.png")),
    ("horse", include_bytes!("../tests/fixtures/horse.png")),
    ("lizard", include_bytes!("../tests/fixtures/lizard.png")),
    ("t-rex", include_bytes!("../tests/fixtures/t-rex.png")),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let angle: f64 = std::env::args().nth(1).map_or(Ok(25.0), |a| a.parse())?;
    println!("| sprite | outline v | vertices | triangles | min angle | <20° | opaque outside | dropped px | loops mesh/mask | max dist | min edge | short edges | ms | warnings |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, png) in SPRITES {
        let mask = Mask::from_png(png, 128)?;
        let t = Instant::now();
        let mesh = build_mesh(&mask, &MeshOptions::default().with_min_angle_deg(angle))?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let q = mesh.quality();
        let w: Vec<String> = q.warnings.iter().map(ToString::to_string).collect();
        println!(
            "| {name} | {} | {} | {} | {:.1} | {:.1}% | {} | {} | {}/{} ({}) | {:.2} | {:.2} | {} | {ms:.1} | {} |",
            q.outline_vertex_count, q.vertex_count, q.triangle_count, q.min_angle_deg,
            q.share_under_20_deg * 100.0, q.opaque_pixels_outside, q.opaque_pixels_dropped,
            q.mesh_loops, q.mask_loops_kept, q.mask_loops, q.outline_max_distance,
            q.min_edge_length, q.edges_below_min_spacing, w.join("; ")
        );
    }
    Ok(())
}
