//! # sprite-rig
//!
//! Turns a sprite (an image with alpha) into an animatable 2D rig: a triangle mesh of its
//! opaque part, a skeleton, per-vertex bone weights from the *geodesic* distance to each
//! bone (the shortest path that stays inside the opaque pixels, so a bone in one leg never
//! moves the other), and skinning.
//!
//! The crate is a pure-Rust core with no dependency on wasm-bindgen; the WebAssembly
//! binding layer lives in `src/wasm/` and is compiled for `wasm32` only.
//!
//! ## Pipeline
//!
//! | stage | module |
//! | --- | --- |
//! | image and alpha mask, PNG decoding | [`mask`] |
//! | outline: islands, holes, tracing, simplification | [`outline`] |
//! | triangle mesh and quality report | [`mesh`] |
//! | skeleton (bones, JSON, validation) | [`skeleton`] |
//! | suggested skeletons from the shape (thinning, pruning, chains) | [`autobones`] |
//! | geodesic distance fields | [`distance`] |
//! | bone weights (geodesic, smoothed, brush edits) | [`weights`] |
//! | poses, IK and skinning (linear blend, dual-complex) | [`skin`] |
//! | animation clips, curves and sampling | [`animation`] |
//! | the rig document (JSON, validation) | [`document`] |
//! | a rig: the pipeline over a document's layers | [`rig`] |
//! | pictures: posed sprites, wireframes, heat maps, PNG | [`render`] |
//! | Spine JSON and glTF 2.0 export | [`export`] |
//!
//! Shared by the stages: [`limits`] (sizes every public entry point checks), [`json`] (the
//! JSON reader and writer) and [`sort`]. `ARCHITECTURE.md` says which file owns each.
//!
//! ## Example
//!
//! ```
//! use sprite_rig::{Mask, MaskError, DEFAULT_THRESHOLD};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A 4x4 image with an opaque 2x2 square in the middle.
//! let mut rgba = vec![0u8; 4 * 4 * 4];
//! for (x, y) in [(1, 1), (2, 1), (1, 2), (2, 2)] {
//!     rgba[(y * 4 + x) * 4 + 3] = 255;
//! }
//! let mask = Mask::from_rgba(4, 4, &rgba, DEFAULT_THRESHOLD)?;
//! assert_eq!(mask.opaque_count(), 4);
//!
//! // Bad input is a typed error, never a panic.
//! let err = Mask::from_rgba(4, 4, &rgba[..10], DEFAULT_THRESHOLD).unwrap_err();
//! assert!(matches!(err, MaskError::BufferLength { expected: 64, actual: 10 }));
//! # Ok(())
//! # }
//! ```
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod animation;
pub mod autobones;
pub mod distance;
pub mod document;
pub mod export;
pub mod json;
pub mod limits;
pub mod mask;
pub mod mesh;
pub mod outline;
pub mod render;
pub mod rig;
pub mod skeleton;
pub mod skin;
pub mod sort;
pub mod weights;

#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use distance::{DistanceError, DistanceField, Metric};
pub use limits::{Limit, LimitError};
pub use mask::{Mask, MaskError, PixelRect, RgbaImage, DEFAULT_THRESHOLD};
pub use mesh::{build_mesh, Mesh, MeshError, MeshOptions, MeshQuality};
pub use skeleton::{Bone, Skeleton, SkeletonError};
pub use weights::{WeightError, WeightMode, WeightOptions, Weights};

/// Declares test functions that run natively under `#[test]` and on `wasm32` under
/// `#[wasm_bindgen_test]` (in node), so one body is checked on both targets.
///
/// ```text
/// sprite_rig::both_targets! {
///     fn adds() { assert_eq!(1 + 1, 2); }
/// }
/// ```
#[doc(hidden)]
#[macro_export]
macro_rules! both_targets {
    ($($(#[$meta:meta])* fn $name:ident() $body:block)*) => {
        $(
            $(#[$meta])*
            #[cfg_attr(not(target_family = "wasm"), test)]
            #[cfg_attr(target_family = "wasm", ::wasm_bindgen_test::wasm_bindgen_test)]
            fn $name() $body
        )*
    };
}
