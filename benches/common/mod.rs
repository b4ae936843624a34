//! Scenes shared by the weights benches (`weights.rs`, criterion, and `ratios.rs`, the
//! interleaved ratios): the t-rex fixture upscaled, short bones spread over it, and a grid
//! of vertices.

use glam::Vec2;
use sprite_rig::{Bone, Mask, Skeleton, DEFAULT_THRESHOLD};

const T_REX: &[u8] = include_bytes!("../../tests/fixtures/t-rex.png");

/// The t-rex mask scaled to `side` x `side` (nearest neighbour).
pub fn scaled_mask(side: u32) -> Mask {
    let base = Mask::from_png(T_REX, DEFAULT_THRESHOLD).unwrap();
    let (bw, bh) = (base.width(), base.height());
    let alpha = (0..side * side)
        .map(|i| {
            let (x, y) = (i % side, i / side);
            base.alpha_at(i64::from(x * bw / side), i64::from(y * bh / side))
        })
        .collect();
    Mask::from_alpha(side, side, alpha, DEFAULT_THRESHOLD).unwrap()
}

/// `n` short bones spread over the opaque pixels (a deterministic sample along rows).
pub fn bones(mask: &Mask, n: usize) -> Skeleton {
    let opaque: Vec<Vec2> = (0..mask.height())
        .flat_map(|y| (0..mask.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| mask.is_opaque(i64::from(x), i64::from(y)))
        .map(|(x, y)| Vec2::new(x as f32 + 0.5, y as f32 + 0.5))
        .collect();
    let scale = mask.width() as f32 / 256.0;
    let bones = (0..n)
        .map(|i| {
            // Golden-ratio stride through the opaque pixels.
            let j = ((i as f64 * 0.618_033_988_75).fract() * opaque.len() as f64) as usize;
            let head = opaque[j];
            Bone::new(format!("b{i}"), head, head + Vec2::new(6.0, 3.0) * scale)
        })
        .collect();
    Skeleton::new(bones).unwrap()
}

/// Mesh vertices: every 8th pixel of the upscaled image that is opaque (no triangles, so
/// the benchmark measures the distance work, not mesh processing).
pub fn vertices(mask: &Mask) -> Vec<Vec2> {
    let step = (mask.width() / 64).max(2);
    let mut v = Vec::new();
    for y in (0..mask.height()).step_by(step as usize) {
        for x in (0..mask.width()).step_by(step as usize) {
            if mask.is_opaque(i64::from(x), i64::from(y)) {
                v.push(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            }
        }
    }
    v
}
