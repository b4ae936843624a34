//! Poses and forward kinematics.
//!
//! Every bone has a *rest frame* in image pixels (x right, y down): its origin at the bone's
//! head, its x axis pointing from head to tail (a zero-length bone, a point handle, keeps the
//! image's axes), no scale. A [`BoneTransform`] moves a bone relative to that rest frame:
//!
//! - `rotate`, degrees, about the head. Angles follow the image's axes: positive turns +x
//!   toward +y, which on screen (y down) is **clockwise**, as in CSS and canvas `rotate()`;
//! - `translate`, pixels, in the **parent's** frame (the image for a root bone), as in Spine;
//! - `scale`, along the bone's own axes (x along the bone), about the head.
//!
//! Transforms are inherited down the hierarchy: a bone's world pose is
//! `parent_world · T(translate) · local_rest · R(rotate) · S(scale)`, where `local_rest` is the
//! bone's rest frame relative to its parent's. A bone's skinning transform is its world pose
//! times the inverse of its world rest frame ([`RestSkeleton::skin_transforms`]).

use crate::json::{self, read_fields, FromJson, JsonError, Reader, ToJson, Writer};
use crate::skeleton::Skeleton;
use glam::{Affine2, Vec2};
use std::collections::BTreeMap;
use std::fmt;

/// One bone's motion relative to its rest pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoneTransform {
    /// Rotation in degrees about the head; positive is clockwise on screen. Default 0.
    pub rotate: f32,
    /// Translation in pixels, in the parent's frame. Default `[0, 0]`.
    pub translate: [f32; 2],
    /// Scale along the bone's own axes. Default `[1, 1]`.
    pub scale: [f32; 2],
}

impl Default for BoneTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl BoneTransform {
    /// The rest pose: no rotation, translation or scale.
    pub const IDENTITY: Self = Self {
        rotate: 0.0,
        translate: [0.0, 0.0],
        scale: [1.0, 1.0],
    };

    /// A pure rotation of `degrees`.
    #[must_use]
    pub const fn rotation(degrees: f32) -> Self {
        Self {
            rotate: degrees,
            ..Self::IDENTITY
        }
    }

    /// Whether every number is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.rotate.is_finite()
            && self.translate.iter().all(|v| v.is_finite())
            && self.scale.iter().all(|v| v.is_finite())
    }
}

/// A pose: transforms for some bones by name; bones not named stay at rest.
///
/// Its JSON is exactly `{"bones": {"tail1": {"rotate": 60}, "neck": {"rotate": -10,
/// "translate": [2, 0], "scale": [1, 1]}}}`, every field optional.
///
/// ```
/// use sprite_rig::skin::Pose;
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let pose = Pose::from_json(r#"{"bones": {"tail1": {"rotate": 60}}}"#)?;
/// assert_eq!(pose.bones["tail1"].rotate, 60.0);
/// assert_eq!(pose.bones["tail1"].scale, [1.0, 1.0]);
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pose {
    /// Transforms by bone name.
    pub bones: BTreeMap<String, BoneTransform>,
}

impl Pose {
    /// Parses pose JSON and checks every number is finite.
    ///
    /// # Errors
    /// [`PoseError::Json`] (with the line and column) or [`PoseError::NonFinite`].
    pub fn from_json(json: &str) -> Result<Self, PoseError> {
        let pose: Pose = json::from_str(json).map_err(|e| PoseError::Json(e.to_string()))?;
        pose.validate()?;
        Ok(pose)
    }

    /// One transform per bone of `skeleton`, in its bone order; bones the pose does not
    /// name are at rest.
    ///
    /// # Errors
    /// [`PoseError::UnknownBone`] for a name the skeleton lacks, [`PoseError::NonFinite`].
    pub fn transforms_for(&self, skeleton: &Skeleton) -> Result<Vec<BoneTransform>, PoseError> {
        self.validate()?;
        let mut out = vec![BoneTransform::IDENTITY; skeleton.len()];
        for (name, t) in &self.bones {
            let slot = skeleton
                .index_of(name)
                .and_then(|i| out.get_mut(i))
                .ok_or_else(|| PoseError::UnknownBone(name.clone()))?;
            *slot = *t;
        }
        Ok(out)
    }

    /// Checks every number is finite.
    ///
    /// # Errors
    /// [`PoseError::NonFinite`] naming the first bad bone.
    pub fn validate(&self) -> Result<(), PoseError> {
        match self.bones.iter().find(|(_, t)| !t.is_finite()) {
            Some((name, _)) => Err(PoseError::NonFinite(name.clone())),
            None => Ok(()),
        }
    }
}

/// Why a pose or rest skeleton could not be used.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum PoseError {
    /// The pose JSON is malformed.
    Json(String),
    /// A bone's transform has a NaN or infinite number.
    NonFinite(String),
    /// The pose names a bone the skeleton does not have.
    UnknownBone(String),
    /// A bone's parent index is out of range.
    ParentOutOfRange {
        /// Bone index.
        bone: usize,
        /// The parent index given.
        parent: usize,
    },
    /// The parent links form a cycle through this bone.
    Cycle(usize),
    /// A rest position is NaN or infinite.
    NonFiniteRest(usize),
    /// A bone's world transform under the pose is not finite: finite numbers whose product
    /// overflows (a scale of 1e20 on a bone and on its child).
    WorldOverflow(usize),
    /// A skinned vertex under the pose is not finite, though every bone's world transform
    /// is: finite transforms whose product with the vertex overflows (a scale of 3e38 on a
    /// vertex 2 px from the origin).
    VertexOverflow {
        /// The layer, in document order.
        layer: usize,
        /// The vertex of that layer.
        vertex: usize,
    },
    /// The pose has a different number of transforms than the skeleton has bones.
    PoseLength {
        /// Bones in the skeleton.
        bones: usize,
        /// Transforms given.
        transforms: usize,
    },
}

impl fmt::Display for PoseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PoseError::Json(e) => write!(f, "malformed pose JSON: {e}"),
            PoseError::NonFinite(name) => {
                write!(f, "pose of bone \"{name}\" has a number that is not finite")
            }
            PoseError::UnknownBone(name) => write!(
                f,
                "pose names bone \"{name}\", which the skeleton does not have"
            ),
            PoseError::ParentOutOfRange { bone, parent } => {
                write!(f, "bone {bone} has parent {parent}, which does not exist")
            }
            PoseError::Cycle(bone) => write!(f, "bone {bone} is its own ancestor"),
            PoseError::NonFiniteRest(bone) => {
                write!(f, "rest position of bone {bone} is not finite")
            }
            PoseError::WorldOverflow(bone) => write!(
                f,
                "world transform of bone {bone} under the pose is not finite (its scales or translations overflow)"
            ),
            PoseError::VertexOverflow { layer, vertex } => write!(
                f,
                "vertex {vertex} of layer {layer} under the pose is not finite (the bones' scales or translations overflow)"
            ),
            PoseError::PoseLength { bones, transforms } => {
                write!(f, "pose has {transforms} transforms for {bones} bones")
            }
        }
    }
}

impl std::error::Error for PoseError {}

/// A bone at rest, by index: what forward kinematics needs of a skeleton.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestBone {
    /// Index of the parent bone, if any.
    pub parent: Option<usize>,
    /// The joint the bone rotates about, image pixels.
    pub head: Vec2,
    /// The bone's far end, image pixels.
    pub tail: Vec2,
}

/// A validated hierarchy of rest bones with their rest frames precomputed.
#[derive(Debug, Clone)]
pub struct RestSkeleton {
    bones: Vec<RestBone>,
    /// Bone indices, every parent before its children.
    order: Vec<usize>,
    world_rest: Vec<Affine2>,
    inverse_world_rest: Vec<Affine2>,
    local_rest: Vec<Affine2>,
}

impl RestSkeleton {
    /// Validates parents (in range, no cycles) and positions (finite) and precomputes the
    /// rest frames.
    ///
    /// # Errors
    /// [`PoseError::ParentOutOfRange`], [`PoseError::Cycle`] or [`PoseError::NonFiniteRest`].
    pub fn new(bones: Vec<RestBone>) -> Result<Self, PoseError> {
        let n = bones.len();
        for (i, b) in bones.iter().enumerate() {
            if let Some(p) = b.parent {
                if p >= n {
                    return Err(PoseError::ParentOutOfRange { bone: i, parent: p });
                }
            }
            if !(b.head.is_finite() && b.tail.is_finite()) {
                return Err(PoseError::NonFiniteRest(i));
            }
        }
        let order = parent_first_order(&bones)?;
        let world_rest: Vec<Affine2> = bones.iter().map(rest_frame).collect();
        let inverse_world_rest: Vec<Affine2> = world_rest.iter().map(Affine2::inverse).collect();
        let local_rest = bones
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let world = world_rest.get(i).copied().unwrap_or(Affine2::IDENTITY);
                match b.parent.and_then(|p| inverse_world_rest.get(p)) {
                    Some(parent_inverse) => *parent_inverse * world,
                    None => world,
                }
            })
            .collect();
        Ok(Self {
            bones,
            order,
            world_rest,
            inverse_world_rest,
            local_rest,
        })
    }

    /// The rest skeleton of a validated [`Skeleton`], bone for bone.
    ///
    /// # Errors
    /// Never for a skeleton that [`Skeleton::new`] accepted; the checks of
    /// [`RestSkeleton::new`] otherwise.
    pub fn from_skeleton(skeleton: &Skeleton) -> Result<Self, PoseError> {
        let bones = skeleton
            .bones()
            .iter()
            .enumerate()
            .map(|(i, b)| RestBone {
                parent: skeleton.parent_of(i),
                head: b.head,
                tail: b.tail,
            })
            .collect();
        Self::new(bones)
    }

    /// The bones, by index.
    #[must_use]
    pub fn bones(&self) -> &[RestBone] {
        &self.bones
    }

    /// Number of bones.
    #[must_use]
    pub fn len(&self) -> usize {
        self.bones.len()
    }

    /// Whether there are no bones.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.bones.is_empty()
    }

    /// Bone indices with every parent before its children.
    #[must_use]
    pub fn parent_first(&self) -> &[usize] {
        &self.order
    }

    /// Each bone's rest frame in the image (origin at the head, x axis toward the tail).
    #[must_use]
    pub fn world_rest(&self) -> &[Affine2] {
        &self.world_rest
    }

    /// World pose of every bone (bone frame to image pixels) for one transform per bone.
    ///
    /// # Errors
    /// [`PoseError::PoseLength`] when `pose` does not have one transform per bone,
    /// [`PoseError::WorldOverflow`] when a world transform is not finite (a pose with a
    /// non-finite number gives that too; [`Pose`](super::Pose)s refuse those when read).
    pub fn world_pose(&self, pose: &[BoneTransform]) -> Result<Vec<Affine2>, PoseError> {
        if pose.len() != self.bones.len() {
            return Err(PoseError::PoseLength {
                bones: self.bones.len(),
                transforms: pose.len(),
            });
        }
        let mut world = vec![Affine2::IDENTITY; self.bones.len()];
        for &i in &self.order {
            let (Some(bone), Some(t), Some(local)) =
                (self.bones.get(i), pose.get(i), self.local_rest.get(i))
            else {
                continue;
            };
            let parent = bone
                .parent
                .and_then(|p| world.get(p))
                .copied()
                .unwrap_or(Affine2::IDENTITY);
            let local_pose = Affine2::from_translation(Vec2::from(t.translate))
                * *local
                * Affine2::from_angle(t.rotate.to_radians())
                * Affine2::from_scale(Vec2::from(t.scale));
            let w = parent * local_pose;
            if !w.is_finite() {
                return Err(PoseError::WorldOverflow(i));
            }
            if let Some(slot) = world.get_mut(i) {
                *slot = w;
            }
        }
        Ok(world)
    }

    /// Skinning transform of every bone (world pose times inverse world rest), image pixels
    /// to image pixels. A bone that is at rest together with all its ancestors gets the
    /// exact identity, so the rest pose gives back the rest positions without the f32
    /// rounding of `world * inverse(world)` (0.008 px for a bone 100 000 px from the origin).
    ///
    /// # Errors
    /// As [`RestSkeleton::world_pose`].
    pub fn skin_transforms(&self, pose: &[BoneTransform]) -> Result<Vec<Affine2>, PoseError> {
        let world = self.world_pose(pose)?;
        let mut at_rest = vec![false; self.bones.len()];
        for &i in &self.order {
            let parent_at_rest = self
                .bones
                .get(i)
                .and_then(|b| b.parent)
                .is_none_or(|p| at_rest.get(p).copied().unwrap_or(false));
            let own = pose.get(i).is_some_and(|t| *t == BoneTransform::IDENTITY);
            if let Some(r) = at_rest.get_mut(i) {
                *r = parent_at_rest && own;
            }
        }
        Ok(world
            .iter()
            .zip(&self.inverse_world_rest)
            .zip(&at_rest)
            .map(|((w, inv), &rest)| if rest { Affine2::IDENTITY } else { *w * *inv })
            .collect())
    }
}

/// Origin at the head, x axis toward the tail; a point handle keeps the image's axes.
fn rest_frame(bone: &RestBone) -> Affine2 {
    let d = bone.tail - bone.head;
    let angle = if d.length_squared() > 0.0 {
        d.y.atan2(d.x)
    } else {
        0.0
    };
    Affine2::from_angle_translation(angle, bone.head)
}

fn parent_first_order(bones: &[RestBone]) -> Result<Vec<usize>, PoseError> {
    // 0 = unvisited, 1 = on the current path, 2 = placed.
    let mut state = vec![0u8; bones.len()];
    let mut order = Vec::with_capacity(bones.len());
    for start in 0..bones.len() {
        let mut path = Vec::new();
        let mut cursor = Some(start);
        while let Some(i) = cursor {
            match state.get(i).copied() {
                Some(0) => {
                    if let Some(s) = state.get_mut(i) {
                        *s = 1;
                    }
                    path.push(i);
                    cursor = bones.get(i).and_then(|b| b.parent);
                }
                Some(1) => return Err(PoseError::Cycle(i)),
                _ => break,
            }
        }
        for &i in path.iter().rev() {
            if let Some(s) = state.get_mut(i) {
                *s = 2;
            }
            order.push(i);
        }
    }
    Ok(order)
}

impl FromJson for BoneTransform {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct BoneTransform", {
            rotate: "rotate", translate: "translate", scale: "scale",
        });
        Ok(Self {
            rotate: rotate.unwrap_or(Self::IDENTITY.rotate),
            translate: translate.unwrap_or(Self::IDENTITY.translate),
            scale: scale.unwrap_or(Self::IDENTITY.scale),
        })
    }
}

impl ToJson for BoneTransform {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("rotate", &self.rotate)
                .field("translate", &self.translate)
                .field("scale", &self.scale);
        });
    }
}

impl FromJson for Pose {
    fn from_json(r: &mut Reader<'_>) -> Result<Self, JsonError> {
        read_fields!(r, "struct Pose", { bones: "bones" });
        Ok(Self {
            bones: bones.unwrap_or_default(),
        })
    }
}

impl ToJson for Pose {
    fn to_json(&self, w: &mut Writer) {
        w.object(|o| {
            o.field("bones", &self.bones);
        });
    }
}
