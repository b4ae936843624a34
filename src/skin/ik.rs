//! Inverse kinematics: pull a chain's end toward a target by changing bone rotations.
//!
//! Both solvers read and write a pose (one [`BoneTransform`] per bone) and change only the
//! `rotate` of the chain's bones (and, for [`two_bone_ik`] with `stretch`, their `scale`).
//! `mix` blends from the pose given (0) to the solution (1). The end effector is the tail of
//! the chain's last bone. Rotations are applied about each bone's head; under non-uniform
//! scale of an ancestor the solution is approximate.

use super::pose::{BoneTransform, PoseError, RestSkeleton};
use glam::{Affine2, Vec2};
use std::fmt;

/// Why an IK request could not be solved. The pose was not changed.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum IkError {
    /// The pose does not fit the skeleton.
    Pose(PoseError),
    /// A bone index is out of range.
    BoneOutOfRange(usize),
    /// The child of a two-bone chain is not a child of its parent bone.
    NotParentAndChild {
        /// The first bone given.
        parent: usize,
        /// The second bone given.
        child: usize,
    },
    /// The chain is empty.
    EmptyChain,
    /// A bone is listed twice in the chain.
    RepeatedBone(usize),
    /// A bone of the chain does not descend from the bone listed before it: a chain runs
    /// from its root to its end, each bone an ancestor of the next, or turning a bone would
    /// not move the end.
    NotAChain {
        /// The bone listed first.
        ancestor: usize,
        /// The bone listed after it, which is not its descendant.
        bone: usize,
    },
    /// The target, mix or a numeric option is NaN or infinite, or mix is outside 0..=1.
    BadNumber(&'static str),
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IkError::Pose(e) => write!(f, "{e}"),
            IkError::BoneOutOfRange(i) => write!(f, "IK bone {i} does not exist"),
            IkError::NotParentAndChild { parent, child } => {
                write!(f, "two-bone IK needs a parent and its child, but bone {child} is not a child of bone {parent}")
            }
            IkError::EmptyChain => write!(f, "IK chain has no bones"),
            IkError::RepeatedBone(i) => write!(f, "IK chain lists bone {i} more than once"),
            IkError::NotAChain { ancestor, bone } => write!(
                f,
                "IK chain lists bone {bone} after bone {ancestor}, but it does not descend from it (list a chain from its root to its end)"
            ),
            IkError::BadNumber(what) => write!(f, "IK {what} is not a finite number in range"),
        }
    }
}

impl std::error::Error for IkError {}

impl From<PoseError> for IkError {
    fn from(e: PoseError) -> Self {
        IkError::Pose(e)
    }
}

/// Most passes chain IK may be asked for ([`IkOptions::max_iterations`]): a pass costs a
/// world pose per bone of the chain, and CCD that has not converged in a few hundred
/// passes will not; 2^32 passes with an unreachable target would in practice never return.
pub const MAX_IK_ITERATIONS: u32 = 10_000;

/// A chain IK pass whose largest turn is below this (radians) turned nothing.
const STUCK_TURN: f32 = 1e-6;
/// How far chain IK bends each joint of a chain stuck on one line, radians (about 3 degrees).
const UNSTICK_TURN: f32 = 0.05;

/// Options shared by the IK solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct IkOptions {
    /// Blend from the pose given (0) to the solution (1). Default 1.
    pub mix: f32,
    /// Two-bone IK: put the joint clockwise (on screen) of the line from the chain's root to
    /// the target (`true`), or counter-clockwise (`false`). Default `true`.
    pub bend_clockwise: bool,
    /// Two-bone IK: stretch the chain to reach a target beyond its length, by scaling the
    /// parent along its length (the child inherits the scale). Exact when the child's head
    /// lies on the parent's axis. The stretch multiplies the parent's scale in the given
    /// pose, so a pose already stretched stays so for nearer targets: solve from the pose
    /// before IK each frame (as Spine applies its constraints to the unconstrained pose),
    /// not from the last result. Default `false`.
    pub stretch: bool,
    /// Chain IK: most passes over the chain, at most [`MAX_IK_ITERATIONS`]. Default 32.
    pub max_iterations: u32,
    /// Chain IK: stop once the end is this close to the target, in pixels. Default 0.001.
    pub tolerance: f32,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            mix: 1.0,
            bend_clockwise: true,
            stretch: false,
            max_iterations: 32,
            tolerance: 1e-3,
        }
    }
}

impl IkOptions {
    /// Sets [`IkOptions::mix`] (default 1).
    #[must_use]
    pub fn with_mix(mut self, mix: f32) -> Self {
        self.mix = mix;
        self
    }

    /// Sets [`IkOptions::bend_clockwise`] (default `true`).
    #[must_use]
    pub fn with_bend_clockwise(mut self, clockwise: bool) -> Self {
        self.bend_clockwise = clockwise;
        self
    }

    /// Sets [`IkOptions::stretch`] (default `false`).
    #[must_use]
    pub fn with_stretch(mut self, stretch: bool) -> Self {
        self.stretch = stretch;
        self
    }

    /// Sets [`IkOptions::max_iterations`] (default 32; more than [`MAX_IK_ITERATIONS`] is
    /// refused when solving).
    #[must_use]
    pub fn with_max_iterations(mut self, iterations: u32) -> Self {
        self.max_iterations = iterations;
        self
    }

    /// Sets [`IkOptions::tolerance`] (default 0.001 px).
    #[must_use]
    pub fn with_tolerance(mut self, tolerance: f32) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// The target, these options and every transform of `pose`.
    fn check(&self, target: Vec2, pose: &[BoneTransform]) -> Result<(), IkError> {
        if !target.is_finite() {
            return Err(IkError::BadNumber("target"));
        }
        if !pose.iter().all(BoneTransform::is_finite) {
            return Err(IkError::BadNumber("pose"));
        }
        if !(0.0..=1.0).contains(&self.mix) {
            return Err(IkError::BadNumber("mix"));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(IkError::BadNumber("tolerance"));
        }
        if self.max_iterations > MAX_IK_ITERATIONS {
            return Err(IkError::BadNumber("iterations"));
        }
        Ok(())
    }
}

fn angle(v: Vec2) -> f32 {
    v.y.atan2(v.x)
}

/// Wraps radians into (-π, π].
fn wrap(a: f32) -> f32 {
    let two_pi = std::f32::consts::TAU;
    let r = (a + std::f32::consts::PI).rem_euclid(two_pi) - std::f32::consts::PI;
    if r <= -std::f32::consts::PI {
        r + two_pi
    } else {
        r
    }
}

/// Sign that turns a world rotation into a local one: -1 under a reflecting ancestor.
fn handedness(parent: Option<&Affine2>) -> f32 {
    match parent {
        Some(p) if p.matrix2.determinant() < 0.0 => -1.0,
        _ => 1.0,
    }
}

fn bone_length(rest: &RestSkeleton, bone: usize) -> f32 {
    rest.bones()
        .get(bone)
        .map_or(0.0, |b| (b.tail - b.head).length())
}

/// World position of a bone's tail under `world`.
fn tail(world: &[Affine2], rest: &RestSkeleton, bone: usize) -> Vec2 {
    world.get(bone).map_or(Vec2::ZERO, |w| {
        w.transform_point2(Vec2::new(bone_length(rest, bone), 0.0))
    })
}

fn head(world: &[Affine2], bone: usize) -> Vec2 {
    world.get(bone).map_or(Vec2::ZERO, |w| w.translation)
}

/// Rotates `bone` (about its head, in world terms) by `delta` radians within `pose`.
fn turn(
    rest: &RestSkeleton,
    world: &[Affine2],
    pose: &mut [BoneTransform],
    bone: usize,
    delta: f32,
) {
    let parent = rest
        .bones()
        .get(bone)
        .and_then(|b| b.parent)
        .and_then(|p| world.get(p));
    let sign = handedness(parent);
    if let Some(t) = pose.get_mut(bone) {
        t.rotate += sign * delta.to_degrees();
    }
}

/// Wraps degrees into (-180, 180]; values already there are returned as they are.
fn wrap_degrees(d: f32) -> f32 {
    if d > -180.0 && d <= 180.0 {
        return d;
    }
    let r = (d + 180.0).rem_euclid(360.0) - 180.0;
    if r <= -180.0 {
        r + 360.0
    } else {
        r
    }
}

/// Blends each of `bones` from `from` toward `to` by `mix`. The rotation goes the short way:
/// the solvers add up turns (CCD over many passes can pass a full turn), and blending those
/// degrees as they are would swing a bone the long way round.
fn blend(from: &[BoneTransform], to: &mut [BoneTransform], bones: &[usize], mix: f32) {
    for &b in bones {
        if let (Some(f), Some(t)) = (from.get(b), to.get_mut(b)) {
            t.rotate = f.rotate + wrap_degrees(t.rotate - f.rotate) * mix;
            for (ts, fs) in t.scale.iter_mut().zip(f.scale) {
                *ts = fs + (*ts - fs) * mix;
            }
        }
    }
}

/// Analytic two-bone IK: rotates `parent` and its child `child` so the child's tail reaches
/// `target` (image pixels), bending to the side [`IkOptions::bend_clockwise`] picks. An
/// unreachable target leaves the chain straight, pointing at it (or stretched to it with
/// [`IkOptions::stretch`]).
///
/// # Errors
/// [`IkError`] for a pose that does not fit, bad indices, a child that is not `parent`'s
/// child, or non-finite numbers; `pose` is then unchanged.
pub fn two_bone_ik(
    rest: &RestSkeleton,
    pose: &mut [BoneTransform],
    parent: usize,
    child: usize,
    target: Vec2,
    options: &IkOptions,
) -> Result<(), IkError> {
    options.check(target, pose)?;
    for b in [parent, child] {
        if b >= rest.len() {
            return Err(IkError::BoneOutOfRange(b));
        }
    }
    if rest.bones().get(child).and_then(|b| b.parent) != Some(parent) {
        return Err(IkError::NotParentAndChild { parent, child });
    }
    let before = pose.to_vec();
    let mut solved = pose.to_vec();
    let world = rest.world_pose(&solved)?;
    let shoulder = head(&world, parent);
    let elbow = head(&world, child);
    let end = tail(&world, rest, child);
    let (mut l1, mut l2) = ((elbow - shoulder).length(), (end - elbow).length());
    let to_target = target - shoulder;
    let mut d = to_target.length();
    let stretched = options.stretch && d > l1 + l2 && l1 + l2 > 0.0;
    if stretched {
        let k = d / (l1 + l2);
        // Scale the parent along its length; the child inherits it, and once the chain is
        // straight (as it is at full reach) that lengthens the child by the same factor.
        if let Some(t) = solved.get_mut(parent) {
            t.scale[0] *= k;
        }
        l1 *= k;
        l2 *= k;
    }
    // Lengths past about 1.8e19 px overflow `f32` (a squared length first): refused, not
    // clamped between infinities.
    if !(d.is_finite() && (l1 + l2).is_finite()) {
        return Err(IkError::BadNumber("chain length or target distance"));
    }
    d = d.clamp((l1 - l2).abs(), l1 + l2);
    // Angle at the shoulder between the target line and the upper bone (law of cosines).
    let shoulder_angle = if l1 > 0.0 && d > 0.0 {
        ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d))
            .clamp(-1.0, 1.0)
            .acos()
    } else {
        0.0
    };
    // Clockwise on screen (y down) is a positive angle.
    let side = if options.bend_clockwise { 1.0 } else { -1.0 };
    let upper_direction = angle(to_target) + side * shoulder_angle;
    turn(
        rest,
        &world,
        &mut solved,
        parent,
        wrap(upper_direction - angle(elbow - shoulder)),
    );
    let world = rest.world_pose(&solved)?;
    let elbow = head(&world, child);
    let end = tail(&world, rest, child);
    turn(
        rest,
        &world,
        &mut solved,
        child,
        wrap(angle(target - elbow) - angle(end - elbow)),
    );
    if stretched {
        // The parent's stretch is a scale along its own axis, which shears a child that is
        // not on that axis: turning the child's local rotation by an angle turns it by
        // another angle in the world, so the turn above falls short. The child's rotation
        // turns it rigidly in its parent's frame, though: measure what is left there (the
        // world directions through the inverse of the parent's linear part) and turn by
        // that. One step is exact up to rounding; a second takes up the rounding.
        for _ in 0..2 {
            let world = rest.world_pose(&solved)?;
            let Some(frame) = world.get(parent) else {
                break;
            };
            if frame.matrix2.determinant().abs() <= f32::EPSILON {
                break;
            }
            let to_local = frame.matrix2.inverse();
            let elbow = head(&world, child);
            let end = tail(&world, rest, child);
            let left = wrap(angle(to_local * (target - elbow)) - angle(to_local * (end - elbow)));
            // `turn` takes a world angle and flips it under a mirrored parent; this one is in
            // the parent's frame already.
            turn(
                rest,
                &world,
                &mut solved,
                child,
                handedness(Some(frame)) * left,
            );
        }
    }
    blend(&before, &mut solved, &[parent, child], options.mix);
    pose.copy_from_slice(&solved);
    Ok(())
}

/// N-bone chain IK by cyclic coordinate descent: `chain` lists bones from the root of the
/// chain to its end, each an ancestor of the next (not always its parent: bones in between
/// that are not listed keep their rotation); each pass rotates every bone, end first, to point the end effector at
/// `target`. Bone lengths never change. Stops after [`IkOptions::max_iterations`] passes or
/// within [`IkOptions::tolerance`].
///
/// # Errors
/// [`IkError`] for an empty chain, bad or repeated indices, a bone that does not descend
/// from the one before it ([`IkError::NotAChain`]), a pose that does not fit or non-finite
/// numbers (also a pose whose world transforms overflow); `pose` is then unchanged.
pub fn chain_ik(
    rest: &RestSkeleton,
    pose: &mut [BoneTransform],
    chain: &[usize],
    target: Vec2,
    options: &IkOptions,
) -> Result<(), IkError> {
    options.check(target, pose)?;
    let Some(&last) = chain.last() else {
        return Err(IkError::EmptyChain);
    };
    if let Some(&bad) = chain.iter().find(|&&b| b >= rest.len()) {
        return Err(IkError::BoneOutOfRange(bad));
    }
    if let Some(&bone) = chain
        .iter()
        .enumerate()
        .find(|&(i, b)| chain.get(..i).is_some_and(|seen| seen.contains(b)))
        .map(|(_, b)| b)
    {
        return Err(IkError::RepeatedBone(bone));
    }
    for pair in chain.windows(2) {
        if let [ancestor, bone] = *pair {
            if !descends_from(rest, bone, ancestor) {
                return Err(IkError::NotAChain { ancestor, bone });
            }
        }
    }
    // Checked here too, so that a pose of the wrong length is refused with no pass to run.
    rest.world_pose(pose)?;
    let before = pose.to_vec();
    let mut solved = pose.to_vec();
    let root = chain.first().copied().unwrap_or(last);
    for pass in 0..options.max_iterations {
        let mut largest_turn = 0.0f32;
        for &bone in chain.iter().rev() {
            let world = rest.world_pose(&solved)?;
            let pivot = head(&world, bone);
            let end = tail(&world, rest, last);
            if (end - pivot).length_squared() > 0.0 && (target - pivot).length_squared() > 0.0 {
                let delta = wrap(angle(target - pivot) - angle(end - pivot));
                largest_turn = largest_turn.max(delta.abs());
                turn(rest, &world, &mut solved, bone, delta);
            }
        }
        let world = rest.world_pose(&solved)?;
        let end = tail(&world, rest, last);
        if end.distance(target) <= options.tolerance {
            break;
        }
        let pivot = head(&world, root);
        let overshoots = (end - pivot).length() > (target - pivot).length();
        if largest_turn < STUCK_TURN && overshoots && pass + 1 < options.max_iterations {
            // Every joint and the target on one line, the end past the target (a straight
            // chain and a target on it within its reach): each bone already points the end
            // at the target, so no pass would turn anything. Bend the joints a little, to the
            // side two-bone IK bends to, and go on from there. (A target past the reach
            // leaves the chain straight, pointing at it.)
            let side = if options.bend_clockwise { 1.0 } else { -1.0 };
            for &bone in chain.iter().skip(1) {
                let world = rest.world_pose(&solved)?;
                turn(rest, &world, &mut solved, bone, side * UNSTICK_TURN);
            }
        }
    }
    blend(&before, &mut solved, chain, options.mix);
    pose.copy_from_slice(&solved);
    Ok(())
}

/// Whether `ancestor` is a proper ancestor of `bone` (parent links, at most one walk of
/// the skeleton: a rest skeleton has no cycles).
fn descends_from(rest: &RestSkeleton, bone: usize, ancestor: usize) -> bool {
    let mut at = rest.bones().get(bone).and_then(|b| b.parent);
    for _ in 0..rest.len() {
        match at {
            Some(p) if p == ancestor => return true,
            Some(p) => at = rest.bones().get(p).and_then(|b| b.parent),
            None => return false,
        }
    }
    false
}

/// World position of the tail of `bone` under `pose` (the end effector of a chain ending there).
///
/// # Errors
/// As [`RestSkeleton::world_pose`], or [`IkError::BoneOutOfRange`].
pub fn end_effector(
    rest: &RestSkeleton,
    pose: &[BoneTransform],
    bone: usize,
) -> Result<Vec2, IkError> {
    if bone >= rest.len() {
        return Err(IkError::BoneOutOfRange(bone));
    }
    let world = rest.world_pose(pose)?;
    Ok(tail(&world, rest, bone))
}
