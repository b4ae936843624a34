//! Prints mesh statistics for the eight fixture sprites:
//! `cargo run --release --example mesh_stats [min_angle] [export_dir]`.
//!
//! With `export_dir`, also writes each sprite's simplified outline as JSON (`vertices`,
//! `segments`, `holes`: one point inside each hole) so another mesher, such as
//! Shewchuk's Triangle, can be run on exactly the same input (see `bench/MESH.md`).
use sprite_rig::outline::{self, RingKind, SimplifyOptions};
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
    let export = std::env::args().nth(2);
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
        if let Some(dir) = &export {
            std::fs::write(format!("{dir}/{name}.json"), outline_json(&mask))?;
        }
    }
    Ok(())
}

/// The simplified outline at default options (nothing dropped in the fixtures) as JSON.
fn outline_json(mask: &Mask) -> String {
    let traced = outline::trace(mask, mask.threshold());
    let simple = outline::simplify(&traced, &SimplifyOptions::default());
    let (mut vertices, mut segments, mut holes) = (Vec::new(), Vec::new(), Vec::new());
    for (r, ring) in traced.rings().iter().enumerate() {
        let pts = simple.ring_points(r);
        let base = vertices.len();
        for (k, p) in pts.iter().enumerate() {
            vertices.push(format!("[{},{}]", p.x, p.y));
            segments.push(format!("[{},{}]", base + k, base + (k + 1) % pts.len()));
        }
        if ring.kind == RingKind::Hole {
            let b = traced.regions()[ring.region].bbox;
            'find: for y in b.y..b.y + b.height {
                for x in b.x..b.x + b.width {
                    let c = glam::DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5);
                    if !mask.is_opaque(x.into(), y.into()) && inside(c, pts) {
                        holes.push(format!("[{},{}]", c.x, c.y));
                        break 'find;
                    }
                }
            }
        }
    }
    format!(
        "{{\"vertices\":[{}],\"segments\":[{}],\"holes\":[{}]}}",
        vertices.join(","),
        segments.join(","),
        holes.join(",")
    )
}

fn inside(p: glam::DVec2, poly: &[glam::DVec2]) -> bool {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
            inside = !inside;
        }
    }
    inside
}
