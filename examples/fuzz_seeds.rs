//! Writes the seed corpora of the fuzz targets (`fuzz/`) from the test fixtures, so no
//! corpus is committed: `cargo run --example fuzz_seeds -- fuzz/corpus` (scripts/fuzz.sh
//! runs it). One directory per target; existing files are overwritten, others kept.

use sprite_rig::animation::Clip;
use sprite_rig::rig::Rig;
use sprite_rig::{MeshOptions, RgbaImage, Skeleton, WeightOptions};
use std::error::Error;
use std::fs;
use std::path::{Path, PathBuf};

const NAMES: [&str; 8] = [
    "cat", "crab", "dancer", "fencer", "flamingo", "horse", "lizard", "t-rex",
];

const CLIPS: [&str; 3] = [
    r#"{"name": "wag", "duration": 1, "bones": {"tail": {"rotate": [{"time": 0, "value": -20}, {"time": 0.5, "value": 20, "interpolation": {"bezier": [0.25, 0.1, 0.25, 1]}}]}}}"#,
    r#"{"name": "step", "duration": 2, "bones": {"body": {"translate": [{"time": 0, "value": [0, 0], "interpolation": "stepped"}, {"time": 1, "value": [3, -2]}], "scale": [{"time": 0.5, "value": [1.2, 0.8]}]}}, "drawOrder": [{"time": 0, "order": ["sprite"]}]}"#,
    r#"{"name": "spin", "duration": 0.5, "bones": {"head": {"rotate": [{"time": 0, "value": 0}, {"time": 0.5, "value": 350}], "shortestRotation": false}}}"#,
];

const POSES: [&str; 3] = [
    r#"{"bones": {"tail": {"rotate": 30}}}"#,
    r#"{"bones": {"body": {"translate": [4, -3], "scale": [1.5, 0.5]}, "head": {"rotate": -45}}}"#,
    r#"{}"#,
];

/// Every `factor`-th pixel of the image.
fn downscale(image: &RgbaImage, factor: u32) -> (u32, u32, Vec<u8>) {
    let (w, h) = (image.width() / factor, image.height() / factor);
    let src = image.as_rgba();
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let i = (((y * factor) * image.width() + x * factor) * 4) as usize;
            rgba.extend_from_slice(src.get(i..i + 4).unwrap_or(&[0; 4]));
        }
    }
    (w, h, rgba)
}

/// The skeleton with every coordinate divided by `factor`.
fn scaled(skeleton: &Skeleton, factor: f32) -> Result<Skeleton, Box<dyn Error>> {
    let bones = skeleton
        .bones()
        .iter()
        .map(|b| {
            let mut b = b.clone();
            b.head /= factor;
            b.tail /= factor;
            b.smoothness = b.smoothness.map(|s| s / factor);
            b
        })
        .collect();
    Ok(Skeleton::new(bones)?)
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), Box<dyn Error>> {
    fs::create_dir_all(dir)?;
    fs::write(dir.join(name), bytes)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "fuzz/corpus".into()),
    );
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    for name in NAMES {
        let png = fs::read(root.join("fixtures").join(format!("{name}.png")))?;
        let skeleton_text =
            fs::read_to_string(root.join("skeletons").join(format!("{name}.json")))?;
        let image = RgbaImage::from_png(&png)?;
        let skeleton = Skeleton::from_json(&skeleton_text)?;

        // PNG bytes: the fixture re-encoded at 32x32 and 64x64 (the target meshes images up
        // to 128x128; small inputs mutate faster).
        for factor in [4, 8] {
            let (w, h, small) = downscale(&image, factor);
            let small_png = sprite_rig::render::encode_png(&RgbaImage::from_rgba(w, h, small)?)?;
            write(
                &out.join("png_mesh"),
                &format!("{name}-{w}.png"),
                &small_png,
            )?;
        }
        let (w, h, small) = downscale(&image, 8);

        // RGBA + options: sizes and option bytes first, then a 16x16 sprite's pixels.
        let (_, _, tiny) = downscale(&image, 16);
        let mut raw = vec![15, 15, 7, 100, 200, 9, 9, 20, 1, 30];
        raw.extend_from_slice(&tiny);
        write(&out.join("rgba_mesh_weights"), &format!("{name}.bin"), &raw)?;

        // Skeleton JSON, in the 64x64 sprite's pixels (the fuzz target's fixed sprite).
        let skeleton64 = scaled(&skeleton, 4.0)?;
        write(
            &out.join("skeleton_weights"),
            &format!("{name}.json"),
            skeleton64.to_json().as_bytes(),
        )?;

        // Rig documents: a 32x32 rig with skeleton, weights and a clip.
        let mut rig = Rig::from_rgba(w, h, small, &MeshOptions::default())?;
        rig.set_skeleton(scaled(&skeleton, 8.0)?)?;
        rig.compute_weights(&WeightOptions::default())?;
        for clip in CLIPS {
            let clip = Clip::from_json(clip)?;
            // A clip naming a bone this skeleton lacks is skipped.
            let _ = rig.set_clip(clip);
        }
        write(
            &out.join("document"),
            &format!("{name}-32.json"),
            rig.to_json()?.as_bytes(),
        )?;
    }
    // Pose and clip JSON, separated by a NUL byte.
    for (p, pose) in POSES.iter().enumerate() {
        for (c, clip) in CLIPS.iter().enumerate() {
            let mut bytes = pose.as_bytes().to_vec();
            bytes.push(0);
            bytes.extend_from_slice(clip.as_bytes());
            write(
                &out.join("pose_clip"),
                &format!("pose{p}-clip{c}.json"),
                &bytes,
            )?;
        }
    }
    println!("seed corpora written to {}", out.display());
    Ok(())
}
