//! Every size limit sprite-rig enforces, in one place.
//!
//! Limits are checked before any work starts (a PNG's size is read from its header
//! before a single pixel is decoded), and a breach is reported as a [`LimitError`]
//! naming the limit, the value that was asked for and the maximum. Through JS the
//! error's `code` is `LIMIT`.

use std::fmt;

/// Largest accepted image width or height, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16_384;

/// Largest accepted image area, in pixels (8192 x 8192; the RGBA buffer is then 256 MiB).
pub const MAX_IMAGE_PIXELS: u64 = 8192 * 8192;

/// Largest number of bones in a skeleton (bone indices are `u16` in the weights).
pub const MAX_BONES: usize = 1024;

/// Largest number of vertices in one layer's mesh.
pub const MAX_VERTICES: usize = 1_000_000;

/// Largest number of triangles in one layer's mesh (a planar mesh has fewer than twice
/// its vertices, so this never binds before [`MAX_VERTICES`] for a mesh sprite-rig made).
pub const MAX_TRIANGLES: usize = 2_000_000;

/// Most keys one animation clip may hold, across all its tracks (draw-order keys included).
pub const MAX_CLIP_KEYS: usize = 100_000;

/// Largest rig document accepted, in bytes of JSON text (256 MiB).
pub const MAX_DOCUMENT_BYTES: u64 = 256 << 20;

/// Which documented limit was exceeded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Limit {
    /// [`MAX_IMAGE_SIDE`]: an image's width or height.
    ImageSide,
    /// [`MAX_IMAGE_PIXELS`]: an image's width times height.
    ImagePixels,
    /// [`MAX_BONES`]: the number of bones in a skeleton.
    Bones,
    /// [`MAX_VERTICES`]: the number of vertices in a mesh.
    Vertices,
    /// [`MAX_DOCUMENT_BYTES`]: the size of a rig document.
    DocumentBytes,
    /// [`MAX_TRIANGLES`]: the number of triangles in a mesh.
    Triangles,
    /// [`MAX_CLIP_KEYS`]: the number of keys in one animation clip.
    ClipKeys,
    /// [`MAX_VERTICES`] as a meshing step budget: the vertex budget asked of refinement
    /// (`MeshOptions::vertex_budget`).
    VertexBudget,
}

impl Limit {
    /// The limit's stable name, as used in error messages.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Limit::ImageSide => "image side",
            Limit::ImagePixels => "image pixels",
            Limit::Bones => "bones",
            Limit::Vertices => "vertices",
            Limit::DocumentBytes => "document bytes",
            Limit::Triangles => "triangles",
            Limit::ClipKeys => "clip keys",
            Limit::VertexBudget => "vertex budget",
        }
    }
}

/// Checks a count against a maximum.
///
/// ```
/// use sprite_rig::limits::{check_count, Limit, MAX_TRIANGLES};
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// check_count(Limit::Triangles, 10, MAX_TRIANGLES)?;
/// let err = check_count(Limit::Triangles, MAX_TRIANGLES + 1, MAX_TRIANGLES).unwrap_err();
/// assert_eq!(err.to_string(), "triangles limit exceeded: 2000001 is over the maximum of 2000000");
/// # Ok(())
/// # }
/// ```
///
/// # Errors
/// A [`LimitError`] naming `limit` when `value > max`.
pub fn check_count(limit: Limit, value: usize, max: usize) -> Result<(), LimitError> {
    if value > max {
        return Err(LimitError {
            limit,
            value: value as u64,
            max: max as u64,
        });
    }
    Ok(())
}

/// A documented limit was exceeded; nothing was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LimitError {
    /// The limit that was exceeded.
    pub limit: Limit,
    /// The value that was asked for.
    pub value: u64,
    /// The largest value allowed.
    pub max: u64,
}

impl fmt::Display for LimitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} limit exceeded: {} is over the maximum of {}",
            self.limit.name(),
            self.value,
            self.max
        )
    }
}

impl std::error::Error for LimitError {}

/// Checks an image size against [`MAX_IMAGE_SIDE`] and [`MAX_IMAGE_PIXELS`].
///
/// # Errors
/// A [`LimitError`] for the first limit the size exceeds.
pub fn check_image_size(width: u32, height: u32) -> Result<(), LimitError> {
    let side = width.max(height);
    if side > MAX_IMAGE_SIDE {
        return Err(LimitError {
            limit: Limit::ImageSide,
            value: u64::from(side),
            max: u64::from(MAX_IMAGE_SIDE),
        });
    }
    let pixels = u64::from(width) * u64::from(height);
    if pixels > MAX_IMAGE_PIXELS {
        return Err(LimitError {
            limit: Limit::ImagePixels,
            value: pixels,
            max: MAX_IMAGE_PIXELS,
        });
    }
    Ok(())
}
