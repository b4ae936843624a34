//! Poses, forward kinematics and IK. Runs natively and on wasm32.

use glam::{Affine2, Vec2};
use sprite_rig::both_targets;
use sprite_rig::skin::{
    chain_ik, end_effector, skin, two_bone_ik, BoneTransform, IkError, IkOptions, Influences, Pose,
    PoseError, RestBone, RestSkeleton, SkinMatrices, SkinMode,
};

fn bone(parent: Option<usize>, head: (f32, f32), tail: (f32, f32)) -> RestBone {
    RestBone {
        parent,
        head: Vec2::new(head.0, head.1),
        tail: Vec2::new(tail.0, tail.1),
    }
}

/// A straight arm along x: upper (0) 0..40, fore (1) 40..70, hand (2) 70..80, listed
/// children first to check the order does not matter.
fn arm() -> RestSkeleton {
    RestSkeleton::new(vec![
        bone(Some(1), (70.0, 50.0), (80.0, 50.0)),
        bone(Some(2), (40.0, 50.0), (70.0, 50.0)),
        bone(None, (0.0, 50.0), (40.0, 50.0)),
    ])
    .unwrap()
}
const HAND: usize = 0;
const FORE: usize = 1;
const UPPER: usize = 2;

fn close(a: Vec2, b: Vec2, tol: f32) -> bool {
    a.distance(b) <= tol
}

both_targets! {
    fn pose_json_parses_exactly_the_documented_form() {
        let pose = Pose::from_json(
            r#"{"bones": {"tail1": {"rotate": 60}, "neck": {"rotate": -10, "translate": [2, 0], "scale": [1, 1]}}}"#,
        )
        .unwrap();
        assert_eq!(pose.bones["tail1"], BoneTransform::rotation(60.0));
        assert_eq!(pose.bones["neck"], BoneTransform { rotate: -10.0, translate: [2.0, 0.0], scale: [1.0, 1.0] });
        assert_eq!(Pose::from_json(r#"{"bones": {}}"#).unwrap(), Pose::default());
        assert_eq!(Pose::from_json("{}").unwrap(), Pose::default());
    }

    fn pose_json_errors_are_clear() {
        let err = Pose::from_json(r#"{"bones": {"a": {"rotate": "x"}}}"#).unwrap_err();
        assert!(matches!(err, PoseError::Json(_)));
        assert!(err.to_string().starts_with("malformed pose JSON: invalid type: string \"x\", expected f32 at line 1"), "{err}");
        let err = Pose::from_json(r#"{"bones": {"a": {"spin": 3}}}"#).unwrap_err();
        assert!(err.to_string().contains("unknown field `spin`"), "{err}");
        // A number too large for f32 is refused while parsing ...
        let err = Pose::from_json(r#"{"bones": {"a": {"rotate": 1e39}}}"#).unwrap_err();
        assert_eq!(err.to_string(), "malformed pose JSON: number out of range at line 1 column 31");
        // ... and a non-finite number built in code by validation.
        let mut pose = Pose::default();
        pose.bones.insert("a".into(), BoneTransform::rotation(f32::NAN));
        let err = pose.validate().unwrap_err();
        assert_eq!(err.to_string(), "pose of bone \"a\" has a number that is not finite");
    }

    fn rest_pose_gives_identity_skin_transforms() {
        let rest = arm();
        for m in rest.skin_transforms(&[BoneTransform::IDENTITY; 3]).unwrap() {
            assert!(m.abs_diff_eq(Affine2::IDENTITY, 1e-5), "{m:?}");
        }
    }

    fn rotation_is_about_the_head_and_clockwise_on_screen() {
        let rest = arm();
        let mut pose = [BoneTransform::IDENTITY; 3];
        pose[UPPER].rotate = 90.0;
        let m = rest.skin_transforms(&pose).unwrap();
        // The upper arm's tail (40, 50) turns 90 degrees about the head (0, 50): +x to +y,
        // i.e. down on screen.
        assert!(close(m[UPPER].transform_point2(Vec2::new(40.0, 50.0)), Vec2::new(0.0, 90.0), 1e-3));
        assert!(close(m[UPPER].transform_point2(Vec2::new(0.0, 50.0)), Vec2::new(0.0, 50.0), 1e-4));
    }

    fn a_chain_pose_composes_down_the_hierarchy() {
        let rest = arm();
        let mut pose = [BoneTransform::IDENTITY; 3];
        pose[UPPER].rotate = 90.0;
        pose[FORE].rotate = -90.0;
        let world = rest.world_pose(&pose).unwrap();
        // Upper points down: its tail (and the forearm's head) at (0, 90). The forearm turns
        // back by 90 degrees relative to it, so it points along +x again.
        assert!(close(world[FORE].translation, Vec2::new(0.0, 90.0), 1e-3));
        assert!(close(world[FORE].transform_point2(Vec2::new(30.0, 0.0)), Vec2::new(30.0, 90.0), 1e-3));
        // The hand inherits both, unposed itself.
        assert!(close(end_effector(&rest, &pose, HAND).unwrap(), Vec2::new(40.0, 90.0), 1e-3));
        // Translation is in the parent's frame: +x along the upper arm, which points down.
        pose[FORE].translate = [5.0, 0.0];
        let world = rest.world_pose(&pose).unwrap();
        assert!(close(world[FORE].translation, Vec2::new(0.0, 95.0), 1e-3));
        // Scale stretches along the bone, about its head.
        let mut pose = [BoneTransform::IDENTITY; 3];
        pose[UPPER].scale = [2.0, 1.0];
        assert!(close(end_effector(&rest, &pose, UPPER).unwrap(), Vec2::new(80.0, 50.0), 1e-3));
    }

    fn sixty_degrees_moves_only_weighted_vertices_rigidly() {
        let rest = arm();
        let mut pose = [BoneTransform::IDENTITY; 3];
        pose[FORE].rotate = 60.0;
        let transforms = rest.skin_transforms(&pose).unwrap();
        let matrices = SkinMatrices::new(&transforms).unwrap();
        let positions = [50.0, 48.0, 65.0, 52.0, 10.0, 50.0, 30.0, 45.0];
        let bones = [FORE as u16, FORE as u16, UPPER as u16, UPPER as u16];
        let values = [1.0, 1.0, 1.0, 1.0];
        let influences = Influences::new(1, &bones, &values, 3).unwrap();
        let pivot = Vec2::new(40.0, 50.0);
        let rigid = Affine2::from_translation(pivot) * Affine2::from_angle(60f32.to_radians()) * Affine2::from_translation(-pivot);
        for mode in [SkinMode::Linear, SkinMode::DualComplex] {
            let mut out = [0.0; 8];
            skin(mode, &positions, &influences, &matrices, &mut out).unwrap();
            for v in 0..2 {
                let p = Vec2::new(positions[2 * v], positions[2 * v + 1]);
                assert!(close(Vec2::new(out[2 * v], out[2 * v + 1]), rigid.transform_point2(p), 0.01), "{mode:?} {v}");
            }
            for v in 2..4 {
                assert!(close(Vec2::new(out[2 * v], out[2 * v + 1]), Vec2::new(positions[2 * v], positions[2 * v + 1]), 1e-4));
            }
        }
    }

    fn bad_rest_skeletons_are_refused() {
        let err = RestSkeleton::new(vec![bone(Some(3), (0.0, 0.0), (1.0, 0.0))]).unwrap_err();
        assert_eq!(err.to_string(), "bone 0 has parent 3, which does not exist");
        let err = RestSkeleton::new(vec![bone(Some(1), (0.0, 0.0), (1.0, 0.0)), bone(Some(0), (1.0, 0.0), (2.0, 0.0))]).unwrap_err();
        assert!(matches!(err, PoseError::Cycle(_)), "{err}");
        let err = RestSkeleton::new(vec![bone(None, (f32::NAN, 0.0), (1.0, 0.0))]).unwrap_err();
        assert_eq!(err.to_string(), "rest position of bone 0 is not finite");
        let err = arm().world_pose(&[BoneTransform::IDENTITY; 2]).unwrap_err();
        assert_eq!(err.to_string(), "pose has 2 transforms for 3 bones");
    }

    fn two_bone_ik_reaches_a_reachable_target_on_the_chosen_side() {
        let rest = arm();
        let target = Vec2::new(30.0, 80.0);
        let mut sides = Vec::new();
        for clockwise in [true, false] {
            let mut pose = [BoneTransform::IDENTITY; 3];
            two_bone_ik(&rest, &mut pose, UPPER, FORE, target, &IkOptions::default().with_bend_clockwise(clockwise)).unwrap();
            let end = end_effector(&rest, &pose, FORE).unwrap();
            assert!(close(end, target, 0.01), "clockwise {clockwise}: end {end}");
            let world = rest.world_pose(&pose).unwrap();
            let (shoulder, elbow) = (world[UPPER].translation, world[FORE].translation);
            // Bone lengths unchanged.
            assert!(((elbow - shoulder).length() - 40.0).abs() < 1e-3);
            sides.push((target - shoulder).perp_dot(elbow - shoulder));
        }
        assert!(sides[0] > 0.0 && sides[1] < 0.0, "clockwise puts the elbow on the +perp side: {sides:?}");
    }

    fn two_bone_ik_points_at_an_unreachable_target_or_stretches_to_it() {
        let rest = arm();
        let target = Vec2::new(0.0, 200.0);
        let mut pose = [BoneTransform::IDENTITY; 3];
        two_bone_ik(&rest, &mut pose, UPPER, FORE, target, &IkOptions::default()).unwrap();
        let end = end_effector(&rest, &pose, FORE).unwrap();
        assert!(close(end, Vec2::new(0.0, 120.0), 0.01), "straight toward the target: {end}");
        let mut pose = [BoneTransform::IDENTITY; 3];
        two_bone_ik(&rest, &mut pose, UPPER, FORE, target, &IkOptions::default().with_stretch(true)).unwrap();
        assert!(close(end_effector(&rest, &pose, FORE).unwrap(), target, 0.01));
    }

    fn ik_mix_zero_changes_nothing_and_half_is_between() {
        let rest = arm();
        let target = Vec2::new(30.0, 80.0);
        let mut pose = [BoneTransform::IDENTITY; 3];
        two_bone_ik(&rest, &mut pose, UPPER, FORE, target, &IkOptions::default().with_mix(0.0)).unwrap();
        assert_eq!(pose, [BoneTransform::IDENTITY; 3]);
        let mut full = [BoneTransform::IDENTITY; 3];
        two_bone_ik(&rest, &mut full, UPPER, FORE, target, &IkOptions::default()).unwrap();
        let mut half = [BoneTransform::IDENTITY; 3];
        two_bone_ik(&rest, &mut half, UPPER, FORE, target, &IkOptions::default().with_mix(0.5)).unwrap();
        assert!((half[UPPER].rotate - full[UPPER].rotate * 0.5).abs() < 1e-4);
    }

    fn chain_ik_reaches_reachable_and_points_at_unreachable_targets() {
        let rest = arm();
        let chain = [UPPER, FORE, HAND];
        let target = Vec2::new(20.0, 100.0);
        let mut pose = [BoneTransform::IDENTITY; 3];
        chain_ik(&rest, &mut pose, &chain, target, &IkOptions::default().with_max_iterations(200)).unwrap();
        assert!(close(end_effector(&rest, &pose, HAND).unwrap(), target, 0.01));
        let far = Vec2::new(0.0, 500.0);
        let mut pose = [BoneTransform::IDENTITY; 3];
        chain_ik(&rest, &mut pose, &chain, far, &IkOptions::default()).unwrap();
        let end = end_effector(&rest, &pose, HAND).unwrap();
        assert!(close(end, Vec2::new(0.0, 130.0), 0.05), "chain straightened toward the target: {end}");
    }

    fn ik_errors_leave_the_pose_unchanged() {
        let rest = arm();
        let mut pose = [BoneTransform::rotation(5.0); 3];
        let before = pose;
        let opts = IkOptions::default();
        assert_eq!(two_bone_ik(&rest, &mut pose, UPPER, HAND, Vec2::ZERO, &opts).unwrap_err(), IkError::NotParentAndChild { parent: UPPER, child: HAND });
        assert_eq!(two_bone_ik(&rest, &mut pose, 7, FORE, Vec2::ZERO, &opts).unwrap_err().to_string(), "IK bone 7 does not exist");
        assert_eq!(chain_ik(&rest, &mut pose, &[], Vec2::ZERO, &opts).unwrap_err(), IkError::EmptyChain);
        assert_eq!(chain_ik(&rest, &mut pose, &[UPPER], Vec2::new(f32::NAN, 0.0), &opts).unwrap_err().to_string(), "IK target is not a finite number in range");
        assert_eq!(chain_ik(&rest, &mut pose, &[UPPER], Vec2::ZERO, &opts.with_mix(2.0)).unwrap_err(), IkError::BadNumber("mix"));
        assert_eq!(pose, before);
    }
}

both_targets! {
    fn a_named_pose_resolves_against_a_skeleton() {
        let skeleton = sprite_rig::Skeleton::from_json(
            r#"{"bones": [{"name": "neck", "parent": "body", "head": [75, 118], "tail": [58, 45]}, {"name": "body", "head": [85, 140], "tail": [195, 140]}]}"#,
        )
        .unwrap();
        let rest = RestSkeleton::from_skeleton(&skeleton).unwrap();
        assert_eq!(rest.bones()[0].parent, Some(1));
        let pose = Pose::from_json(r#"{"bones": {"neck": {"rotate": -10}}}"#).unwrap();
        let transforms = pose.transforms_for(&skeleton).unwrap();
        assert_eq!(transforms, vec![BoneTransform::rotation(-10.0), BoneTransform::IDENTITY]);
        let m = rest.skin_transforms(&transforms).unwrap();
        // The neck turns about its head; the body stays.
        assert!(close(m[0].transform_point2(Vec2::new(75.0, 118.0)), Vec2::new(75.0, 118.0), 1e-3));
        assert!(m[1].abs_diff_eq(Affine2::IDENTITY, 1e-5));
        let err = Pose::from_json(r#"{"bones": {"tail": {"rotate": 1}}}"#).unwrap().transforms_for(&skeleton).unwrap_err();
        assert_eq!(err.to_string(), "pose names bone \"tail\", which the skeleton does not have");
    }
}
