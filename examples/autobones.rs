//! Suggested skeletons of the fixture sprites: bone and chain counts, and the time per
//! sprite (best of 5). `cargo run --release --example autobones`
use sprite_rig::autobones::{suggest_skeleton, SuggestOptions};
use sprite_rig::render::Canvas;
use sprite_rig::{Mask, RgbaImage, DEFAULT_THRESHOLD};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let verbose = std::env::args().any(|a| a == "--bones");
    if std::env::args().any(|a| a == "--large") {
        // A 2048x2048 image holding a disc of radius 1000 px: the thinning's worst kind.
        let side = 2048u32;
        let alpha = (0..side * side)
            .map(|i| {
                let (x, y) = ((i % side) as f32 - 1024.0, (i / side) as f32 - 1024.0);
                if x * x + y * y <= 1000.0 * 1000.0 {
                    255
                } else {
                    0
                }
            })
            .collect();
        let mask = Mask::from_alpha(side, side, alpha, DEFAULT_THRESHOLD)?;
        let t = Instant::now();
        let skeleton = suggest_skeleton(&mask, &SuggestOptions::default())?;
        println!(
            "disc 2048^2: {} bones, {:.0} ms",
            skeleton.len(),
            t.elapsed().as_secs_f64() * 1e3
        );
        return Ok(());
    }
    for name in [
        "cat", "crab", "dancer", "fencer", "flamingo", "horse", "lizard", "t-rex",
    ] {
        let png = std::fs::read(dir.join(format!("{name}.png")))?;
        let mask = Mask::from_png(&png, DEFAULT_THRESHOLD)?;
        let options = SuggestOptions::default();
        let mut best = f64::INFINITY;
        let mut skeleton = suggest_skeleton(&mask, &options)?;
        for _ in 0..5 {
            let t = Instant::now();
            skeleton = suggest_skeleton(&mask, &options)?;
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
        }
        let mut chains: Vec<String> = skeleton
            .bones()
            .iter()
            .filter_map(|b| b.name.rsplit_once('.').map(|(chain, _)| chain.to_string()))
            .filter(|c| c.contains("branch"))
            .collect();
        chains.dedup();
        let roots = skeleton
            .bones()
            .iter()
            .filter(|b| b.parent.is_none())
            .count();
        println!(
            "{name}: {} bones, {roots} roots, {} chains, {best:.2} ms",
            skeleton.len(),
            chains.len()
        );
        if verbose {
            println!("{}", skeleton.to_json());
        }
        if let Some(dir) = std::env::args().skip_while(|a| a != "--png").nth(1) {
            // The sprite, faded, with each chain's bones in its own colour and joints as dots.
            let image = RgbaImage::from_png(&png)?;
            let faded: Vec<u8> = image
                .as_rgba()
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2], p[3] / 3])
                .collect();
            let texture = RgbaImage::from_rgba(image.width(), image.height(), faded)?;
            let (w, h) = (image.width() as f32, image.height() as f32);
            let mut canvas = Canvas::filled(image.width(), image.height(), [255, 255, 255, 255])?;
            canvas.draw_textured_mesh(
                &texture,
                &[0.0, 0.0, w, 0.0, w, h, 0.0, h],
                &[0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0],
                &[0, 2, 1, 0, 3, 2],
            )?;
            let palette = [
                [220, 30, 30, 255],
                [30, 140, 30, 255],
                [30, 60, 220, 255],
                [200, 120, 0, 255],
                [160, 0, 160, 255],
                [0, 150, 150, 255],
            ];
            for b in skeleton.bones() {
                let chain: usize = b
                    .name
                    .split("branch")
                    .nth(1)
                    .and_then(|c| c.split('.').next())
                    .and_then(|c| c.parse().ok())
                    .unwrap_or(0);
                let color = palette[chain % palette.len()];
                canvas.draw_line(b.head.into(), b.tail.into(), 1.5, color)?;
                canvas.draw_disc(b.head.into(), 2.0, [0, 0, 0, 255])?;
            }
            std::fs::write(
                std::path::Path::new(&dir).join(format!("{name}.png")),
                canvas.to_png()?,
            )?;
        }
    }
    Ok(())
}
