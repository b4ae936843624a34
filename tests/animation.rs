//! Clips: stepped, linear and Bezier sampling against hand-computed values, short-way
//! rotation, looping and clamping, crossfades, and one test per validation error.

use sprite_rig::animation::{mix_poses, AnimationError, Clip, Interpolation, Wrap};
use sprite_rig::both_targets;
use sprite_rig::skin::{BoneTransform, Pose};

fn clip(json: &str) -> Clip {
    Clip::from_json(json).unwrap()
}

fn rotate_at(c: &Clip, bone: &str, t: f32) -> f32 {
    c.sample(t, Wrap::Clamp).bones[bone].rotate
}

both_targets! {
    fn linear_stepped_and_bezier_match_hand_computed_values() {
        let c = clip(r#"{"name": "c", "duration": 4, "bones": {
            "lin": {"rotate": [{"time": 0, "value": 10}, {"time": 2, "value": 50}]},
            "step": {"rotate": [{"time": 0, "value": 10, "interpolation": "stepped"}, {"time": 2, "value": 50}]},
            "ease": {"rotate": [{"time": 0, "value": 0, "interpolation": {"bezier": [0.25, 0.1, 0.25, 1.0]}}, {"time": 1, "value": 100}]},
            "inout": {"translate": [{"time": 1, "value": [0, 0], "interpolation": {"bezier": [0.42, 0, 0.58, 1]}}, {"time": 3, "value": [10, -20]}]}
        }}"#);
        assert!((rotate_at(&c, "lin", 0.5) - 20.0).abs() < 1e-4);
        assert!((rotate_at(&c, "lin", 3.0) - 50.0).abs() < 1e-4, "holds the last key");
        assert_eq!(rotate_at(&c, "step", 1.999), 10.0);
        assert_eq!(rotate_at(&c, "step", 2.0), 50.0);
        // CSS `ease` (0.25, 0.1, 0.25, 1) at x = 0.5 is y = 0.8024034 (solved by hand with
        // the parametric cubic: s = 0.411 gives x = 0.5).
        assert!((rotate_at(&c, "ease", 0.5) - 80.24034).abs() < 1e-2, "{}", rotate_at(&c, "ease", 0.5));
        // A symmetric ease-in-out passes through the midpoint at mid time.
        let mid = c.sample(2.0, Wrap::Clamp).bones["inout"].translate;
        assert!((mid[0] - 5.0).abs() < 1e-3 && (mid[1] + 10.0).abs() < 1e-3, "{mid:?}");
        assert_eq!(c.sample(0.5, Wrap::Clamp).bones["inout"].translate, [0.0, 0.0], "before the first key");
        // Bezier eases are slow at the ends: at 10% of the time, under 10% of the way.
        assert!(Interpolation::Bezier([0.42, 0.0, 0.58, 1.0]).ease(0.1) < 0.1);
    }

    fn a_bezier_ease_is_accurate_near_a_vertical_tangent_too() {
        // Against the curve solved in f64 by bisection. With x1 = 0 the ease grows like
        // sqrt(3u) at the start; the solver stopped within 1e-6 of u there, which jumped the
        // eased value from 3e-6 to 1.7e-3 between u = 0.99e-6 and 1.01e-6.
        fn exact([x1, y1, x2, y2]: [f64; 4], u: f64) -> f64 {
            let cubic = |c1: f64, c2: f64, s: f64| 3.0 * (1.0 - s) * (1.0 - s) * s * c1 + 3.0 * (1.0 - s) * s * s * c2 + s * s * s;
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..200 {
                let s = 0.5 * (lo + hi);
                if cubic(x1, x2, s) < u { lo = s } else { hi = s }
            }
            cubic(y1, y2, 0.5 * (lo + hi))
        }
        for curve in [[0.0, 1.0, 1.0, 1.0], [0.0, 0.5, 0.3, 1.0], [0.42, 0.0, 0.58, 1.0], [0.25, 0.1, 0.25, 1.0]] {
            let ease = Interpolation::Bezier(curve.map(|c| c as f32));
            let mut u = 1e-9f32;
            while u <= 1.0 {
                let (got, want) = (f64::from(ease.ease(u)), exact(curve.map(f64::from), f64::from(u)));
                assert!((got - want).abs() <= 1e-5 * want.max(1e-3), "{curve:?} at {u}: {got} against {want}");
                u *= 1.07;
            }
        }
    }

    fn rotation_takes_the_short_way_unless_told_otherwise() {
        let c = clip(r#"{"name": "c", "duration": 1, "bones": {
            "a": {"rotate": [{"time": 0, "value": 170}, {"time": 1, "value": -170}]},
            "b": {"rotate": [{"time": 0, "value": 0}, {"time": 1, "value": 360}], "shortestRotation": false}
        }}"#);
        assert!((rotate_at(&c, "a", 0.5) - 180.0).abs() < 1e-3, "through 180, not 0: {}", rotate_at(&c, "a", 0.5));
        assert!((rotate_at(&c, "b", 0.5) - 180.0).abs() < 1e-3, "a full turn when asked");
        assert!((rotate_at(&c, "b", 0.25) - 90.0).abs() < 1e-3);
    }

    fn looping_wraps_and_clamping_holds() {
        let c = clip(r#"{"name": "c", "duration": 2, "bones": {"a": {"rotate": [{"time": 0, "value": 0}, {"time": 2, "value": 20}]}}}"#);
        assert!((c.sample(2.5, Wrap::Loop).bones["a"].rotate - 5.0).abs() < 1e-4);
        assert!((c.sample(-0.5, Wrap::Loop).bones["a"].rotate - 15.0).abs() < 1e-4);
        assert_eq!(c.sample(9.0, Wrap::Clamp).bones["a"].rotate, 20.0);
        assert_eq!(c.sample(f32::NAN, Wrap::Loop).bones["a"].rotate, 0.0);
    }

    fn mixing_at_zero_and_one_equals_each_clip() {
        let walk = clip(r#"{"name": "walk", "duration": 1, "bones": {"leg": {"rotate": [{"time": 0, "value": -30}, {"time": 1, "value": 30}]}, "arm": {"translate": [{"time": 0, "value": [1, 2]}]}}}"#);
        let run = clip(r#"{"name": "run", "duration": 1, "bones": {"leg": {"rotate": [{"time": 0, "value": 90}]}, "tail": {"scale": [{"time": 0, "value": [2, 1]}]}}}"#);
        let (a, b) = (walk.sample(0.25, Wrap::Loop), run.sample(0.25, Wrap::Loop));
        let rest = BoneTransform::IDENTITY;
        let at0 = mix_poses(&a, &b, 0.0);
        let at1 = mix_poses(&a, &b, 1.0);
        for name in ["leg", "arm", "tail"] {
            assert_eq!(at0.bones[name], a.bones.get(name).copied().unwrap_or(rest), "{name} at 0");
            assert_eq!(at1.bones[name], b.bones.get(name).copied().unwrap_or(rest), "{name} at 1");
        }
        let half = mix_poses(&a, &b, 0.5);
        assert!((half.bones["leg"].rotate - (-15.0 + 90.0) / 2.0).abs() < 1e-4);
        assert_eq!(half.bones["tail"].scale, [1.5, 1.0]);
        assert_eq!(mix_poses(&Pose::default(), &Pose::default(), 0.3), Pose::default());
    }

    fn draw_order_is_stepped() {
        let c = clip(r#"{"name": "c", "duration": 2, "drawOrder": [{"time": 0, "order": ["body", "arm"]}, {"time": 1, "order": ["arm", "body"]}]}"#);
        assert_eq!(c.draw_order_at(0.5, Wrap::Loop).unwrap(), ["body", "arm"]);
        assert_eq!(c.draw_order_at(1.5, Wrap::Loop).unwrap(), ["arm", "body"]);
        assert_eq!(Clip::new("x", 1.0).draw_order_at(0.5, Wrap::Loop), None);
    }

    fn each_validation_error() {
        let err = |json: &str| Clip::from_json(json).unwrap_err();
        assert!(matches!(err("{"), AnimationError::Json(_)));
        assert!(err(r#"{"name": "c", "duration": 1, "extra": 1}"#).to_string().contains("unknown field `extra`"));
        assert_eq!(err(r#"{"name": "", "duration": 1}"#), AnimationError::EmptyName);
        assert_eq!(err(r#"{"name": "c", "duration": 0}"#).to_string(), "clip duration must be a finite number of seconds above 0, got 0");
        assert_eq!(
            err(r#"{"name": "c", "duration": 1, "bones": {"a": {"rotate": [{"time": 2, "value": 0}]}}}"#).to_string(),
            "bones.a.rotate[0]: key time 2 is outside the clip (0 to its duration)"
        );
        assert_eq!(
            err(r#"{"name": "c", "duration": 1, "bones": {"a": {"scale": [{"time": 0.5, "value": [1, 1]}, {"time": 0.5, "value": [2, 2]}]}}}"#).to_string(),
            "bones.a.scale[1]: key is not later than the key before it"
        );
        assert_eq!(
            err(r#"{"name": "c", "duration": 1, "bones": {"a": {"rotate": [{"time": 0, "value": 0, "interpolation": {"bezier": [1.5, 0, 0.5, 1]}}]}}}"#),
            AnimationError::BadValue { path: "bones.a.rotate[0]".into() }
        );
        let mut c = Clip::new("c", 1.0);
        c.bones.entry("a".into()).or_default().translate.push(sprite_rig::animation::Key { time: 0.0, value: [f32::NAN, 0.0], interpolation: Interpolation::Linear });
        assert_eq!(c.validate().unwrap_err().to_string(), "bones.a.translate[0]: value or curve is not finite (or a Bezier x is outside 0..1)");
        assert_eq!(
            err(r#"{"name": "c", "duration": 1, "drawOrder": [{"time": -1, "order": []}]}"#).to_string(),
            "drawOrder[0]: key time -1 is outside the clip (0 to its duration)"
        );
    }

    fn clip_json_round_trips() {
        let json = r#"{"name": "c", "duration": 1.5, "bones": {"a": {"rotate": [{"time": 0, "value": 5, "interpolation": {"bezier": [0.1, 0.2, 0.3, 0.4]}}], "shortestRotation": false}}, "drawOrder": [{"time": 0, "order": ["x"]}]}"#;
        let c = clip(json);
        let again = c.to_json();
        assert_eq!(Clip::from_json(&again).unwrap(), c);
        assert_eq!(Clip::from_json(&again).unwrap().to_json(), again);
    }
}
