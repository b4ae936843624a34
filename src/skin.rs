//! Stage: skinning — moving mesh vertices with their bones.
//!
//! Every bone has a *skinning transform*: an affine map from the rest image (image pixels,
//! x right, y down) to the posed image, equal to the bone's world pose times the inverse of
//! its world rest transform. A vertex with influences `(bone_j, w_j)` moves to
//!
//! - **linear blend** ([`SkinMode::Linear`]): `p' = Σ w_j · M_j · p`. Fast, but blending two
//!   rotations shrinks the joint (two bones 90 degrees apart at 50/50 lose `1 - cos 45°` of
//!   their length at the joint);
//! - **dual-complex** ([`SkinMode::DualComplex`]): the rigid part of each `M_j` (rotation and
//!   translation) becomes a 2D dual quaternion (a *dual complex number*) `r + ε d` with
//!   `r = cos(θ/2) + sin(θ/2) k` and `d = ½ t r`; the blend `Σ w_j (r_j + ε d_j)` (signs
//!   aligned with the dominant bone) is normalized by `|r|`, which is always a rigid motion,
//!   so joints keep their area. **Scale and shear:** each `M_j` is split into
//!   `R_j · U_j + t_j` (rotation times stretch, by polar decomposition); the stretches `U_j`
//!   are blended linearly and applied first, then the blended rigid motion. With no scale in
//!   the pose this is exact dual-complex skinning; a single bone with scale is reproduced
//!   exactly.
//!
//! Poses and forward kinematics ([`Pose`], [`BoneTransform`], [`RestSkeleton`]) and inverse
//! kinematics ([`two_bone_ik`], [`chain_ik`]) produce those skinning transforms.
//!
//! Positions cross as flat `[x0, y0, x1, y1, ...]` arrays and influences as `K` entries
//! per vertex (`bones` and `values`), which is how the JS API hands them over.
//!
//! On `wasm32` with the `simd128` target feature (this project's build enables it), linear
//! blending runs on explicit 128-bit SIMD (`core::arch::wasm32`); elsewhere it runs the
//! scalar loop. Both give the same positions bit for bit: the SIMD loop multiplies and adds
//! in the scalar loop's order, with no fused multiply-add (only a position that comes out
//! exactly zero may differ in the sign of that zero). A [`Skinner`] built once for many
//! poses runs the fastest kernel (with 4 influences, each vertex's data and the addresses of
//! its matrices in one record, checked once instead of once per influence).
//!
//! ```
//! use glam::{Affine2, Vec2};
//! use sprite_rig::skin::{skin, Influences, SkinMatrices, SkinMode};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Two vertices, one influence each: bone 0 stays, bone 1 turns 90 degrees about (10, 0).
//! let rest = [5.0, 0.0, 20.0, 0.0];
//! let influences = Influences::new(1, &[0, 1], &[1.0, 1.0], 2)?;
//! let pivot = Vec2::new(10.0, 0.0);
//! let turn = Affine2::from_translation(pivot)
//!     * Affine2::from_angle(std::f32::consts::FRAC_PI_2)
//!     * Affine2::from_translation(-pivot);
//! let matrices = SkinMatrices::new(&[Affine2::IDENTITY, turn])?;
//! let mut out = [0.0; 4];
//! skin(SkinMode::Linear, &rest, &influences, &matrices, &mut out)?;
//! assert!((out[2] - 10.0).abs() < 1e-4 && (out[3] - 10.0).abs() < 1e-4);
//! # Ok(())
//! # }
//! ```

use glam::{Affine2, Mat2, Vec2};
use std::fmt;
use std::sync::OnceLock;

mod ik;
mod pose;
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod simd;

pub use ik::{chain_ik, end_effector, two_bone_ik, IkError, IkOptions, MAX_IK_ITERATIONS};
pub use pose::{BoneTransform, Pose, PoseError, RestBone, RestSkeleton};

/// Whether [`skin`] runs linear blending on 128-bit SIMD in this build (`wasm32` with the
/// `simd128` target feature).
pub const SIMD: bool = cfg!(all(target_arch = "wasm32", target_feature = "simd128"));

/// Largest number of influences per vertex.
pub const MAX_INFLUENCES: usize = 8;

/// How blended bone transforms move a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SkinMode {
    /// Linear blend skinning: blend the matrices. The default.
    #[default]
    Linear,
    /// Dual-complex (2D dual-quaternion) skinning: blend rigid motions; no joint collapse.
    DualComplex,
}

/// Why skinning could not run. Nothing was written to the output.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SkinError {
    /// Influences per vertex outside `1..=MAX_INFLUENCES`.
    BadInfluenceCount(usize),
    /// `bones` and `values` lengths differ, or are not a multiple of the influence count.
    InfluenceLength {
        /// Length of `bones`.
        bones: usize,
        /// Length of `values`.
        values: usize,
        /// Influences per vertex.
        k: usize,
    },
    /// An influence names a bone that does not exist.
    BoneOutOfRange {
        /// Vertex index.
        vertex: usize,
        /// The bone index given.
        bone: u16,
        /// Number of bones.
        bones: usize,
    },
    /// A weight is negative or not finite.
    BadWeight {
        /// Vertex index.
        vertex: usize,
        /// The weight given.
        value: f32,
    },
    /// A skinning matrix has a non-finite entry.
    NonFiniteMatrix {
        /// Bone index.
        bone: usize,
    },
    /// More bones than a `u16` bone index can name.
    TooManyBones(usize),
    /// A rest position is NaN or infinite ([`SkinLayout::new`], [`Skinner::new`]).
    NonFiniteRest {
        /// Vertex index.
        vertex: usize,
    },
    /// Position or output arrays do not fit the vertex count.
    PositionLength {
        /// Floats expected (2 per vertex).
        expected: usize,
        /// Floats given.
        actual: usize,
    },
}

impl fmt::Display for SkinError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SkinError::BadInfluenceCount(k) => {
                write!(f, "influences per vertex must be 1 to {MAX_INFLUENCES}, got {k}")
            }
            SkinError::InfluenceLength { bones, values, k } => write!(
                f,
                "influence arrays do not fit: {bones} bone indices and {values} weights for {k} per vertex"
            ),
            SkinError::BoneOutOfRange { vertex, bone, bones } => write!(
                f,
                "vertex {vertex} is influenced by bone {bone}, but there are only {bones} bones"
            ),
            SkinError::BadWeight { vertex, value } => {
                write!(f, "vertex {vertex} has weight {value}; weights must be finite and >= 0")
            }
            SkinError::NonFiniteMatrix { bone } => {
                write!(f, "skinning transform of bone {bone} is not finite")
            }
            SkinError::TooManyBones(n) => write!(f, "{n} bones is more than a u16 index can name"),
            SkinError::NonFiniteRest { vertex } => {
                write!(f, "rest position of vertex {vertex} is not finite")
            }
            SkinError::PositionLength { expected, actual } => write!(
                f,
                "position array has {actual} floats, expected {expected} (2 per vertex)"
            ),
        }
    }
}

impl std::error::Error for SkinError {}

/// Validated per-vertex influences: `k` bone indices and weights per vertex.
#[derive(Debug, Clone, Copy)]
pub struct Influences<'a> {
    k: usize,
    bones: &'a [u16],
    values: &'a [f32],
    /// Every bone index is below this.
    bone_count: usize,
}

impl<'a> Influences<'a> {
    /// Checks that the arrays fit `k` per vertex, that every bone index is below
    /// `bone_count`, and that every weight is finite and non-negative. Unused slots carry
    /// weight 0 (their bone index must still be in range).
    ///
    /// # Errors
    /// [`SkinError::BadInfluenceCount`], [`SkinError::InfluenceLength`],
    /// [`SkinError::BoneOutOfRange`] or [`SkinError::BadWeight`].
    pub fn new(
        k: usize,
        bones: &'a [u16],
        values: &'a [f32],
        bone_count: usize,
    ) -> Result<Self, SkinError> {
        if !(1..=MAX_INFLUENCES).contains(&k) {
            return Err(SkinError::BadInfluenceCount(k));
        }
        if bones.len() != values.len() || !bones.len().is_multiple_of(k) {
            return Err(SkinError::InfluenceLength {
                bones: bones.len(),
                values: values.len(),
                k,
            });
        }
        for (i, (&bone, &value)) in bones.iter().zip(values).enumerate() {
            if usize::from(bone) >= bone_count {
                return Err(SkinError::BoneOutOfRange {
                    vertex: i / k,
                    bone,
                    bones: bone_count,
                });
            }
            if !value.is_finite() || value < 0.0 {
                return Err(SkinError::BadWeight {
                    vertex: i / k,
                    value,
                });
            }
        }
        Ok(Self {
            k,
            bones,
            values,
            bone_count,
        })
    }

    /// Influences per vertex.
    #[must_use]
    pub fn k(&self) -> usize {
        self.k
    }

    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.bones.len() / self.k
    }

    /// Each vertex's `k` bone indices and weights, in vertex order.
    fn rows(&self) -> impl Iterator<Item = (&'a [u16], &'a [f32])> {
        self.bones
            .chunks_exact(self.k)
            .zip(self.values.chunks_exact(self.k))
    }

    /// `(bone, weight)` pairs of a vertex (including zero-weight slots); empty past the end.
    pub fn of(&self, vertex: usize) -> impl Iterator<Item = (usize, f32)> + 'a {
        let start = vertex.saturating_mul(self.k);
        let end = start.saturating_add(self.k);
        let bones = self.bones.get(start..end).unwrap_or(&[]);
        let values = self.values.get(start..end).unwrap_or(&[]);
        bones.iter().zip(values).map(|(&b, &w)| (usize::from(b), w))
    }
}

/// Skinning transforms of every bone, with the per-mode data precomputed once per pose.
#[derive(Debug, Clone)]
pub struct SkinMatrices {
    affine: Vec<Affine2>,
    /// Per bone `[m00, m10, m01, m11, tx, ty, 0, 0]`: column-major linear part, then
    /// translation, padded to two 4-lane vectors for the SIMD loop.
    padded: Vec<[f32; 8]>,
    /// Per bone the dual-complex rigid part and the stretch that precedes it; computed on
    /// first use (linear blending never needs it, and it costs an `atan2` and a `sin_cos` per
    /// bone).
    dual: OnceLock<Vec<DualBone>>,
}

#[derive(Debug, Clone, Copy)]
struct DualBone {
    /// `[r_w, r_z, d_x, d_y]`.
    q: [f32; 4],
    /// The stretch `U` with `M = R · U + t`.
    stretch: Mat2,
}

impl SkinMatrices {
    /// Precomputes skinning data for one pose from each bone's skinning transform (image
    /// pixels to image pixels).
    ///
    /// # Errors
    /// [`SkinError::NonFiniteMatrix`] or [`SkinError::TooManyBones`].
    pub fn new(transforms: &[Affine2]) -> Result<Self, SkinError> {
        if transforms.len() > usize::from(u16::MAX) + 1 {
            return Err(SkinError::TooManyBones(transforms.len()));
        }
        let mut padded = Vec::with_capacity(transforms.len());
        for (bone, m) in transforms.iter().enumerate() {
            if !m.is_finite() {
                return Err(SkinError::NonFiniteMatrix { bone });
            }
            let (x, y, t) = (m.matrix2.x_axis, m.matrix2.y_axis, m.translation);
            padded.push([x.x, x.y, y.x, y.y, t.x, t.y, 0.0, 0.0]);
        }
        Ok(Self {
            affine: transforms.to_vec(),
            padded,
            dual: OnceLock::new(),
        })
    }

    /// The dual-complex data of every bone, computed on first use.
    fn dual(&self) -> &[DualBone] {
        self.dual
            .get_or_init(|| self.affine.iter().map(DualBone::from_affine).collect())
    }

    /// Number of bones.
    #[must_use]
    pub fn len(&self) -> usize {
        self.affine.len()
    }

    /// Whether there are no bones.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.affine.is_empty()
    }

    /// The skinning transforms given.
    #[must_use]
    pub fn transforms(&self) -> &[Affine2] {
        &self.affine
    }
}

impl DualBone {
    fn from_affine(m: &Affine2) -> Self {
        let l = m.matrix2;
        // Polar decomposition in 2D: the closest rotation to L has the angle of
        // (l00 + l11, l10 - l01); a degenerate L (all zero) keeps angle 0.
        let angle = (l.x_axis.y - l.y_axis.x).atan2(l.x_axis.x + l.y_axis.y);
        let rotation = Mat2::from_angle(angle);
        let stretch = rotation.transpose() * l;
        let (s, c) = (angle * 0.5).sin_cos();
        let t = m.translation;
        // d = ½ t r, with r = c + s k and t = tx i + ty j (i k = -j, j k = i); halved first,
        // so a translation near the f32 limit does not overflow in the sum (the same bits
        // otherwise: a power of two scales exactly).
        let h = t * 0.5;
        let d = Vec2::new(h.x * c + h.y * s, h.y * c - h.x * s);
        Self {
            q: [c, s, d.x, d.y],
            stretch,
        }
    }
}

/// Rest positions and influences held together for skinning many poses, checked once when
/// built. [`Skinner`] adds the pose and the fastest kernel.
///
/// [`SkinLayout::skin`] gives exactly the positions [`skin`] gives for the same rest positions
/// and influences.
///
/// ```
/// use glam::{Affine2, Vec2};
/// use sprite_rig::skin::{Influences, SkinLayout, SkinMatrices, SkinMode};
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let influences = Influences::new(1, &[0, 1], &[1.0, 1.0], 2)?;
/// let layout = SkinLayout::new(&[5.0, 0.0, 20.0, 0.0], &influences)?;
/// let shift = Affine2::from_translation(Vec2::new(0.0, 3.0));
/// let matrices = SkinMatrices::new(&[Affine2::IDENTITY, shift])?;
/// let mut out = [0.0; 4];
/// layout.skin(SkinMode::Linear, &matrices, &mut out)?;
/// assert_eq!(out, [5.0, 0.0, 20.0, 3.0]);
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone)]
pub struct SkinLayout {
    rest: Vec<f32>,
    k: usize,
    bones: Vec<u16>,
    values: Vec<f32>,
    bone_count: usize,
}

impl SkinLayout {
    /// Copies `rest` (flat `[x, y, ...]` image pixels, 2 floats per vertex of `influences`)
    /// and `influences` into one layout.
    ///
    /// # Errors
    /// [`SkinError::PositionLength`] when `rest` does not have 2 floats per vertex,
    /// [`SkinError::NonFiniteRest`] when one is NaN or infinite (it would skin to NaN).
    pub fn new(rest: &[f32], influences: &Influences<'_>) -> Result<Self, SkinError> {
        check_positions(influences.vertex_count() * 2, rest.len())?;
        if let Some(i) = rest.iter().position(|v| !v.is_finite()) {
            return Err(SkinError::NonFiniteRest { vertex: i / 2 });
        }
        Ok(Self {
            rest: rest.to_vec(),
            k: influences.k,
            bones: influences.bones.to_vec(),
            values: influences.values.to_vec(),
            bone_count: influences.bone_count,
        })
    }

    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.rest.len() / 2
    }

    /// The rest positions, flat `[x, y, ...]` image pixels.
    #[must_use]
    pub fn rest(&self) -> &[f32] {
        &self.rest
    }

    /// The influences, as [`Influences::new`] accepted them.
    #[must_use]
    pub fn influences(&self) -> Influences<'_> {
        Influences {
            k: self.k,
            bones: &self.bones,
            values: &self.values,
            bone_count: self.bone_count,
        }
    }

    /// Skins the rest positions into `out` (2 floats per vertex) with `mode`: the same
    /// positions as [`skin`] with this layout's rest positions and influences.
    ///
    /// # Errors
    /// As [`skin`]; on error `out` is untouched.
    pub fn skin(
        &self,
        mode: SkinMode,
        matrices: &SkinMatrices,
        out: &mut [f32],
    ) -> Result<(), SkinError> {
        check_positions(self.rest.len(), out.len())?;
        self.skin_range(mode, matrices, 0, out)
    }

    /// Skins the vertices `first_vertex..first_vertex + out.len() / 2` into `out` (2 floats
    /// per vertex): the same positions [`SkinLayout::skin`] writes for them. For skinning in
    /// chunks that stay in cache (the JS `Skinner` copies each chunk out while it is hot).
    ///
    /// # Errors
    /// [`SkinError::PositionLength`] when `out` has an odd length or runs past the last
    /// vertex (`expected` is then the floats from `first_vertex` to the end), or
    /// [`SkinError::BoneOutOfRange`] when a vertex of the range names a bone `matrices`
    /// lacks. On error `out` is untouched.
    pub fn skin_range(
        &self,
        mode: SkinMode,
        matrices: &SkinMatrices,
        first_vertex: usize,
        out: &mut [f32],
    ) -> Result<(), SkinError> {
        let k = self.k;
        let start = first_vertex.saturating_mul(2).min(self.rest.len());
        let after = self.rest.len() - start;
        let end = first_vertex.saturating_add(out.len() / 2);
        let (Some(rest), Some(bones), Some(values), true) = (
            self.rest.get(start..start + out.len()),
            self.bones
                .get(first_vertex.saturating_mul(k)..end.saturating_mul(k)),
            self.values
                .get(first_vertex.saturating_mul(k)..end.saturating_mul(k)),
            out.len().is_multiple_of(2),
        ) else {
            return Err(SkinError::PositionLength {
                expected: after,
                actual: out.len(),
            });
        };
        let range = Influences {
            k,
            bones,
            values,
            bone_count: self.bone_count,
        };
        check_call(rest, &range, matrices, out).map_err(|e| match e {
            SkinError::BoneOutOfRange {
                vertex,
                bone,
                bones,
            } => SkinError::BoneOutOfRange {
                vertex: vertex + first_vertex,
                bone,
                bones,
            },
            other => other,
        })?;
        match mode {
            SkinMode::Linear => linear(rest, &range, matrices, out),
            SkinMode::DualComplex => dual_complex(rest, &range, matrices, out),
        }
        Ok(())
    }

    /// Linear blend skinning on the scalar path (as [`skin_linear_scalar`]).
    ///
    /// # Errors
    /// As [`skin`].
    pub fn skin_linear_scalar(
        &self,
        matrices: &SkinMatrices,
        out: &mut [f32],
    ) -> Result<(), SkinError> {
        skin_linear_scalar(&self.rest, &self.influences(), matrices, out)
    }
}

/// A [`SkinLayout`] that keeps the pose it skins: set the bones' matrices once per pose
/// ([`Skinner::set_pose`]), then skin the whole mesh or a range of it. For a long-lived
/// skinner such as the JS `Skinner`; the same positions as [`SkinLayout::skin`] with the same
/// matrices, bit for bit.
///
/// With 4 influences per vertex on the SIMD build it also keeps a matrix table of its own at a
/// fixed place in memory, and each vertex's weights, rest position and the addresses of its
/// four matrices side by side, so the kernel reads one stream and computes no address from a
/// bone index. That is why it is not `Clone`: build another one from [`Skinner::layout`].
///
/// ```
/// use glam::{Affine2, Vec2};
/// use sprite_rig::skin::{Influences, SkinMatrices, SkinMode, Skinner};
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let influences = Influences::new(1, &[0, 1], &[1.0, 1.0], 2)?;
/// let mut skinner = Skinner::new(&[5.0, 0.0, 20.0, 0.0], &influences)?;
/// let shift = Affine2::from_translation(Vec2::new(0.0, 3.0));
/// skinner.set_pose(SkinMatrices::new(&[Affine2::IDENTITY, shift])?);
/// let mut out = [0.0; 4];
/// skinner.skin(SkinMode::Linear, &mut out)?;
/// assert_eq!(out, [5.0, 0.0, 20.0, 3.0]);
/// # Ok(())
/// # }
/// ```
#[derive(Debug)]
pub struct Skinner {
    layout: SkinLayout,
    /// The pose set last; every bone at identity before any.
    matrices: SkinMatrices,
    /// The `k = 4` SIMD kernel's records and matrix table (when it can run: 4 influences per
    /// vertex, addresses that fit), holding `matrices` whenever it has enough bones.
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    fixed: Option<simd::Fixed4>,
    /// Whether `fixed`'s table holds `matrices` (false when the pose has too few bones).
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    fixed_ready: bool,
}

impl Skinner {
    /// A skinner of `rest` (flat `[x, y, ...]` image pixels, 2 floats per vertex of
    /// `influences`), every bone the influences name at identity until [`Skinner::set_pose`].
    ///
    /// # Errors
    /// [`SkinError::PositionLength`] when `rest` does not have 2 floats per vertex.
    pub fn new(rest: &[f32], influences: &Influences<'_>) -> Result<Self, SkinError> {
        let layout = SkinLayout::new(rest, influences)?;
        // Identity for every bone a vertex names (indices are `u16`, so at most 65,536).
        let named = influences.bones.iter().map(|&b| usize::from(b) + 1).max();
        let matrices = SkinMatrices::new(&vec![Affine2::IDENTITY; named.unwrap_or(0)])?;
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        let fixed = (influences.k == 4)
            .then(|| simd::Fixed4::new(rest, influences.bones, influences.values))
            .flatten();
        let mut skinner = Self {
            layout,
            matrices,
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            fixed,
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            fixed_ready: false,
        };
        skinner.load_table();
        Ok(skinner)
    }

    /// The rest positions and influences.
    #[must_use]
    pub fn layout(&self) -> &SkinLayout {
        &self.layout
    }

    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.layout.vertex_count()
    }

    /// The pose set last.
    #[must_use]
    pub fn pose(&self) -> &SkinMatrices {
        &self.matrices
    }

    /// Sets the pose every later skinning call uses.
    pub fn set_pose(&mut self, matrices: SkinMatrices) {
        self.matrices = matrices;
        self.load_table();
    }

    fn load_table(&mut self) {
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        {
            self.fixed_ready = self
                .fixed
                .as_mut()
                .is_some_and(|f| f.set_matrices(&self.matrices.padded));
        }
    }

    /// Skins every vertex into `out` (2 floats per vertex) with `mode` under the pose set
    /// last.
    ///
    /// # Errors
    /// As [`SkinLayout::skin`]; on error `out` is untouched.
    pub fn skin(&self, mode: SkinMode, out: &mut [f32]) -> Result<(), SkinError> {
        check_positions(self.layout.rest.len(), out.len())?;
        self.skin_range(mode, 0, out)
    }

    /// Skins the vertices `first_vertex..first_vertex + out.len() / 2` into `out` under the
    /// pose set last.
    ///
    /// # Errors
    /// As [`SkinLayout::skin_range`]; on error `out` is untouched.
    pub fn skin_range(
        &self,
        mode: SkinMode,
        first_vertex: usize,
        out: &mut [f32],
    ) -> Result<(), SkinError> {
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        if let (SkinMode::Linear, Some(fixed), true) = (mode, &self.fixed, self.fixed_ready) {
            if fixed.linear(first_vertex, out).is_ok() {
                return Ok(());
            }
        }
        self.layout
            .skin_range(mode, &self.matrices, first_vertex, out)
    }
}

fn check_positions(expected: usize, actual: usize) -> Result<(), SkinError> {
    if expected != actual {
        return Err(SkinError::PositionLength { expected, actual });
    }
    Ok(())
}

fn check_call(
    rest: &[f32],
    influences: &Influences<'_>,
    matrices: &SkinMatrices,
    out: &[f32],
) -> Result<(), SkinError> {
    let floats = influences.vertex_count() * 2;
    check_positions(floats, rest.len())?;
    check_positions(floats, out.len())?;
    if influences.bone_count > matrices.len() {
        // Influences were checked against more bones than there are transforms: find the
        // first index that has none.
        let bad = influences
            .bones
            .iter()
            .position(|&b| usize::from(b) >= matrices.len());
        if let Some(bad) = bad {
            return Err(SkinError::BoneOutOfRange {
                vertex: bad / influences.k,
                bone: influences.bones.get(bad).copied().unwrap_or(0),
                bones: matrices.len(),
            });
        }
    }
    Ok(())
}

/// Skins `rest` (flat `[x, y, ...]` image pixels) into `out` (same length) with `mode`.
///
/// Weights are used as given (the weights stage normalizes them); a vertex whose weights
/// are all zero stays where it is. Rest positions are used as given too (this runs every
/// frame): a NaN one skins to NaN. [`Skinner`] checks them once, when it is made.
///
/// # Errors
/// [`SkinError::PositionLength`] when `rest` or `out` is not 2 floats per vertex, or
/// [`SkinError::BoneOutOfRange`] when an influence names a bone `matrices` lacks. On error
/// `out` is untouched.
pub fn skin(
    mode: SkinMode,
    rest: &[f32],
    influences: &Influences<'_>,
    matrices: &SkinMatrices,
    out: &mut [f32],
) -> Result<(), SkinError> {
    check_call(rest, influences, matrices, out)?;
    match mode {
        SkinMode::Linear => linear(rest, influences, matrices, out),
        SkinMode::DualComplex => dual_complex(rest, influences, matrices, out),
    }
    Ok(())
}

/// Linear blend skinning on the scalar path, whatever the target (for comparisons and
/// benchmarks; [`skin`] picks SIMD where it can).
///
/// # Errors
/// As [`skin`].
pub fn skin_linear_scalar(
    rest: &[f32],
    influences: &Influences<'_>,
    matrices: &SkinMatrices,
    out: &mut [f32],
) -> Result<(), SkinError> {
    check_call(rest, influences, matrices, out)?;
    linear_scalar(rest, influences, matrices, out);
    Ok(())
}

fn linear(rest: &[f32], influences: &Influences<'_>, matrices: &SkinMatrices, out: &mut [f32]) {
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    {
        simd::linear(
            rest,
            influences.k,
            influences.bones,
            influences.values,
            &matrices.padded,
            out,
        );
    }
    #[cfg(not(all(target_arch = "wasm32", target_feature = "simd128")))]
    {
        linear_scalar(rest, influences, matrices, out);
    }
}

fn linear_scalar(
    rest: &[f32],
    influences: &Influences<'_>,
    matrices: &SkinMatrices,
    out: &mut [f32],
) {
    let vertices = rest.chunks_exact(2).zip(out.chunks_exact_mut(2));
    let per_vertex = influences.rows();
    for ((p, o), (bones, values)) in vertices.zip(per_vertex) {
        if values.iter().all(|&w| w == 0.0) {
            o.copy_from_slice(p);
            continue;
        }
        let mut m = [0.0f32; 6];
        for (&bone, &w) in bones.iter().zip(values) {
            if let Some(b) = matrices.padded.get(usize::from(bone)) {
                for (acc, &e) in m.iter_mut().zip(b.iter()) {
                    *acc += w * e;
                }
            }
        }
        let (x, y) = (p[0], p[1]);
        o[0] = m[0] * x + m[2] * y + m[4];
        o[1] = m[1] * x + m[3] * y + m[5];
    }
}

fn dual_complex(
    rest: &[f32],
    influences: &Influences<'_>,
    matrices: &SkinMatrices,
    out: &mut [f32],
) {
    let dual = matrices.dual();
    let vertices = rest
        .as_chunks::<2>()
        .0
        .iter()
        .zip(out.as_chunks_mut::<2>().0);
    if influences.k == 4 {
        // The common case with arrays of 4, so the per-influence loops unroll.
        let per_vertex = influences
            .bones
            .as_chunks::<4>()
            .0
            .iter()
            .zip(influences.values.as_chunks::<4>().0);
        for ((p, o), (bones, values)) in vertices.zip(per_vertex) {
            *o = dual_vertex(*p, bones, values, dual);
        }
        return;
    }
    for ((p, o), (bones, values)) in vertices.zip(influences.rows()) {
        *o = dual_vertex(*p, bones, values, dual);
    }
}

/// One vertex's dual-complex position (see the module docs); a vertex without weight, or
/// whose bones all lack data, stays at `p`.
#[inline(always)]
fn dual_vertex(p: [f32; 2], bones: &[u16], values: &[f32], dual: &[DualBone]) -> [f32; 2] {
    // The dominant bone sets the sign of every other rotation (q and -q are the same motion).
    let dominant = bones
        .iter()
        .zip(values)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .and_then(|(&b, _)| dual.get(usize::from(b)));
    let Some(dominant) = dominant else {
        return p;
    };
    let mut q = [0.0f32; 4];
    let mut stretch = Mat2::ZERO;
    let mut total = 0.0f32;
    for (&bone, &w) in bones.iter().zip(values) {
        let Some(b) = dual.get(usize::from(bone)) else {
            continue;
        };
        // `-w` when the rotations point apart, computed without a branch: neighbouring
        // vertices' signs need not agree, and a mispredicted branch per influence cost more
        // than the rest of the blend.
        let apart = b.q[0] * dominant.q[0] + b.q[1] * dominant.q[1] < 0.0;
        let sign = f32::from_bits(w.to_bits() ^ (u32::from(apart) << 31));
        for (acc, &e) in q.iter_mut().zip(b.q.iter()) {
            *acc += sign * e;
        }
        stretch += b.stretch * w;
        total += w;
    }
    if total <= 0.0 {
        return p;
    }
    // The blend is normalized, so the weights' scale must not matter; far from a total of
    // 1 the squares below would under- or overflow: such weights are scaled to it first
    // (weights summing to about 1, the usual case, keep their exact bits).
    let mut unit = total;
    if !(1.0e-6..=1.0e6).contains(&total) {
        let inv = 1.0 / total;
        for e in &mut q {
            *e *= inv;
        }
        unit = 1.0;
    }
    let norm = (q[0] * q[0] + q[1] * q[1]).sqrt();
    if norm <= f32::EPSILON * unit {
        return p;
    }
    let [rw, rz, dx, dy] = q.map(|e| e / norm);
    let stretch = stretch * (1.0 / total);
    // Rotation by r (angle 2·atan2(rz, rw)), translation t = 2 d r*.
    let (cos, sin) = (rw * rw - rz * rz, 2.0 * rw * rz);
    let t = Vec2::new(dx * rw - dy * rz, dy * rw + dx * rz) * 2.0;
    let s = stretch * Vec2::new(p[0], p[1]);
    [cos * s.x - sin * s.y + t.x, sin * s.x + cos * s.y + t.y]
}

/// JSON names of [`SkinMode`]'s variants, in order.
const SKIN_MODES: &[&str] = &["linear", "dualComplex"];

impl crate::json::FromJson for SkinMode {
    fn from_json(r: &mut crate::json::Reader<'_>) -> Result<Self, crate::json::JsonError> {
        Ok(match r.variant("enum SkinMode", SKIN_MODES)? {
            0 => SkinMode::Linear,
            _ => SkinMode::DualComplex,
        })
    }
}

impl crate::json::ToJson for SkinMode {
    fn to_json(&self, w: &mut crate::json::Writer) {
        w.string(match self {
            SkinMode::Linear => "linear",
            SkinMode::DualComplex => "dualComplex",
        });
    }
}
