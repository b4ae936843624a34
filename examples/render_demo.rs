//! Writes `target/render_demo.png`: the t-rex fixture meshed, drawn 2x on a light
//! background with its wireframe and vertices over it. A picture for humans; no test uses it.
//!
//! `cargo run --example render_demo`

use sprite_rig::mesh::{build_mesh, MeshOptions};
use sprite_rig::render::{scale_positions, Canvas};
use sprite_rig::{Mask, RgbaImage, DEFAULT_THRESHOLD};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let png = std::fs::read(root.join("tests/fixtures/t-rex.png"))?;
    let sprite = RgbaImage::from_png(&png)?;
    let mask = Mask::from_image(&sprite, DEFAULT_THRESHOLD)?;
    let mesh = build_mesh(&mask, &MeshOptions::default())?;

    let (scale, margin) = (2.0, 16.0);
    let positions = scale_positions(&mesh.positions_px_f32(), scale, [margin, margin]);
    let triangles = mesh.indices();
    let side = |n: u32| (n as f32 * scale + 2.0 * margin) as u32;
    let mut canvas = Canvas::filled(
        side(sprite.width()),
        side(sprite.height()),
        [240, 240, 236, 255],
    )?;
    canvas.draw_textured_mesh(&sprite, &positions, &mesh.uvs_f32(), &triangles)?;
    canvas.draw_wireframe(&positions, &triangles, 1.0, [20, 40, 90, 170])?;
    for p in positions.chunks_exact(2) {
        canvas.draw_disc([p[0], p[1]], 1.5, [200, 30, 30, 255])?;
    }

    let out = root.join("target/render_demo.png");
    std::fs::create_dir_all(root.join("target"))?;
    std::fs::write(&out, canvas.to_png()?)?;
    println!(
        "wrote {} ({}x{}, {} triangles)",
        out.display(),
        canvas.width(),
        canvas.height(),
        triangles.len() / 3
    );
    Ok(())
}
