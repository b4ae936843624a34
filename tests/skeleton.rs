//! Skeleton JSON and validation: the exact example of the issue, and every error with its
//! message. Runs natively and on wasm32 (node).

use glam::Vec2;
use sprite_rig::limits::MAX_BONES;
use sprite_rig::{both_targets, Bone, Limit, Skeleton, SkeletonError};

const EXAMPLE: &str = r#"{"bones": [{"name": "body", "head": [85, 140], "tail": [195, 140]}, {"name": "neck", "parent": "body", "head": [75, 118], "tail": [58, 45], "smoothness": 12}]}"#;

fn err(json: &str) -> SkeletonError {
    Skeleton::from_json(json).unwrap_err()
}

both_targets! {
    fn parses_the_exact_example() {
        let s = Skeleton::from_json(EXAMPLE).unwrap();
        assert_eq!(s.len(), 2);
        let body = s.bone(0).unwrap();
        assert_eq!(body.name, "body");
        assert_eq!(body.parent, None);
        assert_eq!(body.head, Vec2::new(85.0, 140.0));
        assert_eq!(body.tail, Vec2::new(195.0, 140.0));
        assert_eq!(body.smoothness, None);
        let neck = s.bone(1).unwrap();
        assert_eq!(neck.parent.as_deref(), Some("body"));
        assert_eq!(neck.head, Vec2::new(75.0, 118.0));
        assert_eq!(neck.tail, Vec2::new(58.0, 45.0));
        assert_eq!(neck.smoothness, Some(12.0));
        assert_eq!(s.index_of("neck"), Some(1));
        assert_eq!(s.index_of("tail"), None);
        assert_eq!(s.parent_of(1), Some(0));
        assert_eq!(s.parent_of(0), None);
        assert_eq!(s.children_of(0), vec![1]);
        assert_eq!(s.order(), &[0, 1]);
    }

    fn round_trips_through_json() {
        let s = Skeleton::from_json(EXAMPLE).unwrap();
        let json = s.to_json();
        assert!(!json.contains("\"parent\":null"), "absent fields stay absent: {json}");
        let again = Skeleton::from_json(&json).unwrap();
        assert_eq!(s, again);
    }

    fn children_may_come_first_and_order_is_parent_first() {
        let json = r#"{"bones": [
            {"name": "hand", "parent": "arm", "head": [0, 0], "tail": [1, 0]},
            {"name": "arm", "parent": "body", "head": [0, 0], "tail": [1, 0]},
            {"name": "tail", "parent": "body", "head": [0, 0], "tail": [0, 0]},
            {"name": "body", "head": [0, 0], "tail": [1, 0]}
        ]}"#;
        let s = Skeleton::from_json(json).unwrap();
        let order = s.order();
        assert_eq!(order.len(), 4);
        let pos = |name: &str| order.iter().position(|&i| i == s.index_of(name).unwrap()).unwrap();
        assert!(pos("body") < pos("arm") && pos("arm") < pos("hand") && pos("body") < pos("tail"));
        assert!(s.bone(2).unwrap().is_point(), "zero-length bone is a point handle");
    }

    fn malformed_json_reports_line_and_column() {
        let e = err("{\"bones\": [\n  {\"name\": \"a\" \"head\": [0, 0]}]}");
        match &e {
            SkeletonError::Json { line, column, message } => {
                assert_eq!(*line, 2);
                assert!(*column > 10, "{column}");
                assert!(message.contains("line 2 column"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().starts_with("invalid skeleton JSON: "), "{e}");
        // Missing field, wrong type, unknown field.
        let e = err(r#"{"bones": [{"name": "a", "head": [0, 0]}]}"#);
        assert!(e.to_string().contains("missing field `tail`"), "{e}");
        let e = err(r#"{"bones": [{"name": "a", "head": [0, "x"], "tail": [0, 0]}]}"#);
        assert!(matches!(e, SkeletonError::Json { .. }), "{e}");
        let e = err(r#"{"bones": [{"name": "a", "head": [0, 0], "tail": [0, 0], "parnet": "b"}]}"#);
        assert!(e.to_string().contains("unknown field `parnet`"), "{e}");
        let e = err(r#"{"bones": [{"name": "a", "head": [0, 0, 0], "tail": [0, 0]}]}"#);
        assert!(matches!(e, SkeletonError::Json { .. }), "{e}");
    }

    fn empty_name_is_an_error() {
        let e = err(r#"{"bones": [{"name": "a", "head": [0, 0], "tail": [1, 0]}, {"name": "", "head": [0, 0], "tail": [1, 0]}]}"#);
        assert_eq!(e, SkeletonError::EmptyName { index: 1 });
        assert_eq!(e.to_string(), "bone 1 has an empty name");
    }

    fn duplicate_name_is_an_error() {
        let e = err(r#"{"bones": [{"name": "a", "head": [0, 0], "tail": [1, 0]}, {"name": "a", "head": [0, 0], "tail": [1, 0]}]}"#);
        assert_eq!(e, SkeletonError::DuplicateName { name: "a".into() });
        assert_eq!(e.to_string(), "two bones are named \"a\"");
    }

    fn unknown_parent_is_an_error() {
        let e = err(r#"{"bones": [{"name": "a", "parent": "ghost", "head": [0, 0], "tail": [1, 0]}]}"#);
        assert_eq!(e, SkeletonError::UnknownParent { bone: "a".into(), parent: "ghost".into() });
        assert_eq!(e.to_string(), "bone \"a\" has unknown parent \"ghost\"");
    }

    fn cycles_are_named() {
        let e = err(r#"{"bones": [
            {"name": "root", "head": [0, 0], "tail": [1, 0]},
            {"name": "a", "parent": "c", "head": [0, 0], "tail": [1, 0]},
            {"name": "b", "parent": "a", "head": [0, 0], "tail": [1, 0]},
            {"name": "c", "parent": "b", "head": [0, 0], "tail": [1, 0]}
        ]}"#);
        assert_eq!(e, SkeletonError::Cycle { names: vec!["a".into(), "c".into(), "b".into(), "a".into()] });
        assert_eq!(e.to_string(), "bones form a cycle: a -> c -> b -> a");
        let e = err(r#"{"bones": [{"name": "self", "parent": "self", "head": [0, 0], "tail": [1, 0]}]}"#);
        assert_eq!(e.to_string(), "bones form a cycle: self -> self");
        // A bone hanging below a cycle: the cycle itself is reported.
        let e = Skeleton::new(vec![
            Bone::new("leaf", Vec2::ZERO, Vec2::X).with_parent("x"),
            Bone::new("x", Vec2::ZERO, Vec2::X).with_parent("y"),
            Bone::new("y", Vec2::ZERO, Vec2::X).with_parent("x"),
        ])
        .unwrap_err();
        assert_eq!(e.to_string(), "bones form a cycle: x -> y -> x");
    }

    fn non_finite_values_are_errors() {
        let e = Skeleton::new(vec![Bone::new("a", Vec2::new(f32::NAN, 0.0), Vec2::ZERO)]).unwrap_err();
        assert_eq!(e, SkeletonError::NonFinite { bone: "a".into(), field: "head" });
        assert_eq!(e.to_string(), "bone \"a\" has a non-finite head");
        let e = Skeleton::new(vec![Bone::new("a", Vec2::ZERO, Vec2::new(0.0, f32::INFINITY))]).unwrap_err();
        assert_eq!(e.to_string(), "bone \"a\" has a non-finite tail");
        let e = Skeleton::new(vec![Bone::new("a", Vec2::ZERO, Vec2::ZERO).with_smoothness(f32::NAN)]).unwrap_err();
        assert_eq!(e.to_string(), "bone \"a\" has a non-finite smoothness");
        // A JSON number too large for f32 is refused while parsing, with its position.
        let e = err(r#"{"bones": [{"name": "big", "head": [1e39, 0], "tail": [0, 0]}]}"#);
        assert_eq!(e.to_string(), "invalid skeleton JSON: number out of range at line 1 column 40");
    }

    fn smoothness_must_be_above_zero() {
        for (json_value, shown) in [("0", "0"), ("-3", "-3")] {
            let json = format!(r#"{{"bones": [{{"name": "a", "head": [0, 0], "tail": [1, 0], "smoothness": {json_value}}}]}}"#);
            let e = err(&json);
            assert!(matches!(e, SkeletonError::BadSmoothness { .. }), "{e:?}");
            assert_eq!(e.to_string(), format!("bone \"a\" has smoothness {shown}: it must be above 0"));
        }
    }

    fn too_many_bones_is_a_limit_error() {
        let bones: Vec<Bone> = (0..=MAX_BONES).map(|i| Bone::new(format!("b{i}"), Vec2::ZERO, Vec2::X)).collect();
        let e = Skeleton::new(bones).unwrap_err();
        match &e {
            SkeletonError::Limit(l) => {
                assert_eq!(l.limit, Limit::Bones);
                assert_eq!(l.value, MAX_BONES as u64 + 1);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            e.to_string(),
            format!("too many bones: bones limit exceeded: {} is over the maximum of {MAX_BONES}", MAX_BONES + 1)
        );
        let ok: Vec<Bone> = (0..MAX_BONES).map(|i| Bone::new(format!("b{i}"), Vec2::ZERO, Vec2::X)).collect();
        assert_eq!(Skeleton::new(ok).unwrap().len(), MAX_BONES);
    }
}
