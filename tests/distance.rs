//! Distance fields: accuracy against analytic Euclidean distances (disc, L corridor), the
//! Manhattan reference being measurably worse, corner contacts, seeding of bones
//! partly or wholly outside the mask. Runs natively and on wasm32 (node).

mod common;

use common::mask_from_fn;
use glam::Vec2;
use sprite_rig::distance::{distance_field, distance_field_within};
use sprite_rig::{both_targets, DistanceError, Mask, Metric};

/// Max relative error of `field` against `truth` over opaque pixels with truth >= `min`.
fn max_rel_error(
    mask: &Mask,
    metric: Metric,
    head: Vec2,
    tail: Vec2,
    min: f32,
    truth: impl Fn(Vec2) -> f32,
) -> (f32, usize) {
    let field = distance_field(mask, head, tail, metric).unwrap();
    let mut worst = 0.0f32;
    let mut n = 0;
    for y in 0..mask.height() as i64 {
        for x in 0..mask.width() as i64 {
            if !mask.is_opaque(x, y) {
                continue;
            }
            let t = truth(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            if t < min {
                continue;
            }
            let d = field.get(x, y).unwrap();
            assert!(d.is_finite(), "({x}, {y}) unreachable");
            worst = worst.max((d - t).abs() / t);
            n += 1;
        }
    }
    (worst, n)
}

fn disc() -> Mask {
    mask_from_fn(128, 128, |x, y| {
        let (dx, dy) = (x as f32 + 0.5 - 64.0, y as f32 + 0.5 - 64.0);
        dx * dx + dy * dy <= 60.0 * 60.0
    })
}

/// L corridor: horizontal bar x 10..110, y 10..30 and vertical bar x 90..110, y 10..110.
fn l_corridor() -> Mask {
    mask_from_fn(120, 120, |x, y| {
        ((10..110).contains(&x) && (10..30).contains(&y))
            || ((90..110).contains(&x) && (10..110).contains(&y))
    })
}

/// Exact Euclidean geodesic distance in the L from a source in the horizontal bar: a
/// straight line when it clears the inner corner (90, 30), else via that corner.
fn l_truth(s: Vec2, p: Vec2) -> f32 {
    let corner = Vec2::new(90.0, 30.0);
    let visible = if p.x <= corner.x || p.y <= corner.y {
        true
    } else {
        let y_at_corner = s.y + (p.y - s.y) * (corner.x - s.x) / (p.x - s.x);
        y_at_corner <= corner.y
    };
    if visible {
        s.distance(p)
    } else {
        s.distance(corner) + corner.distance(p)
    }
}

both_targets! {
    fn a_nan_or_negative_max_distance_is_refused_not_an_all_infinite_field() {
        let mask = Mask::from_alpha(10, 3, vec![255; 30], 128).unwrap();
        let (head, tail) = (Vec2::new(1.5, 1.5), Vec2::new(8.5, 1.5));
        for bad in [f32::NAN, -1.0, f32::NEG_INFINITY] {
            for metric in [Metric::Chamfer, Metric::Manhattan, Metric::StraightLine] {
                assert_eq!(distance_field_within(&mask, head, tail, metric, bad).unwrap_err(), DistanceError::BadMaxDistance, "{bad}");
            }
        }
        // 0 keeps the bone's own pixels; infinity is no limit.
        let zero = distance_field_within(&mask, head, tail, Metric::Chamfer, 0.0).unwrap();
        assert_eq!(zero.get(3, 1), Some(0.0));
        let all = distance_field_within(&mask, head, tail, Metric::Chamfer, f32::INFINITY).unwrap();
        assert_eq!(all, distance_field(&mask, head, tail, Metric::Chamfer).unwrap());
    }

    fn chamfer_is_within_two_percent_on_a_disc_and_manhattan_is_not() {
        let mask = disc();
        let c = Vec2::new(64.5, 64.5);
        let (err, n) = max_rel_error(&mask, Metric::Chamfer, c, c, 3.0, |p| p.distance(c));
        println!("disc, point bone: chamfer max relative error {:.4} over {n} pixels", err);
        assert!(n > 10_000);
        assert!(err <= 0.02, "chamfer {err}");
        let (err_m, _) = max_rel_error(&mask, Metric::Manhattan, c, c, 3.0, |p| p.distance(c));
        println!("disc, point bone: manhattan max relative error {:.4}", err_m);
        assert!(err_m > 0.3, "manhattan should be far worse: {err_m}");
        // An off-centre segment bone: truth is the distance to the segment.
        let (a, b) = (Vec2::new(40.3, 70.8), Vec2::new(85.1, 52.6));
        let seg = |p: Vec2| sprite_rig::skeleton::segment_distance(a, b, p);
        let (err, _) = max_rel_error(&mask, Metric::Chamfer, a, b, 3.0, seg);
        println!("disc, segment bone: chamfer max relative error {:.4}", err);
        assert!(err <= 0.02, "chamfer segment {err}");
        let (err_m, _) = max_rel_error(&mask, Metric::Manhattan, a, b, 3.0, seg);
        assert!(err_m > 0.2, "manhattan segment {err_m}");
    }

    fn chamfer_is_within_two_percent_around_the_corner_of_an_l() {
        let mask = l_corridor();
        let s = Vec2::new(15.5, 20.5);
        let (err, n) = max_rel_error(&mask, Metric::Chamfer, s, s, 5.0, |p| l_truth(s, p));
        println!("L corridor: chamfer max relative error {:.4} over {n} pixels", err);
        assert!(n > 3000);
        assert!(err <= 0.02, "chamfer {err}");
        let (err_m, _) = max_rel_error(&mask, Metric::Manhattan, s, s, 5.0, |p| l_truth(s, p));
        println!("L corridor: manhattan max relative error {:.4}", err_m);
        assert!(err_m > 0.2, "manhattan should be far worse: {err_m}");
        // The far end is really reached around the corner, not through the void.
        let field = distance_field(&mask, s, s, Metric::Chamfer).unwrap();
        let far = field.get(100, 105).unwrap();
        let straight = s.distance(Vec2::new(100.5, 105.5));
        assert!(far > straight * 1.05, "{far} vs straight {straight}");
    }

    fn straight_line_metric_ignores_the_outline() {
        let mask = l_corridor();
        let s = Vec2::new(15.5, 20.5);
        let field = distance_field(&mask, s, s, Metric::StraightLine).unwrap();
        let p = Vec2::new(100.5, 105.5);
        assert!((field.get(100, 105).unwrap() - s.distance(p)).abs() < 1e-3);
        assert_eq!(field.get(50, 60), Some(f32::INFINITY), "transparent pixels stay infinite");
    }

    fn solid_corners_stay_apart_and_a_diagonal_cut_is_crossed_only_at_its_ends() {
        // Two squares touching only at a corner: solid corners, not connected.
        let mask = mask_from_fn(20, 20, |x, y| (x < 10 && y < 10) || (x >= 10 && y >= 10));
        for metric in [Metric::Chamfer, Metric::Manhattan] {
            let f = distance_field(&mask, Vec2::new(2.5, 2.5), Vec2::new(2.5, 2.5), metric).unwrap();
            assert!(f.get(9, 9).unwrap().is_finite());
            assert_eq!(f.get(10, 10), Some(f32::INFINITY), "{metric:?} crossed the corner");
            assert_eq!(f.get(19, 19), Some(f32::INFINITY));
        }
        // A square cut by a one-pixel-wide diagonal line of transparent pixels. Along the
        // line both sides are solid corners, so no step crosses it (knight steps (2,1) and
        // (3,1) do not hop over it either); at its two ends, on the image's edge, the
        // pixels either side are thin tips, which the corner rule joins. So the far side is
        // reached, but only around one of those ends.
        let mask = mask_from_fn(30, 30, |x, y| x != y);
        let s = Vec2::new(20.5, 3.5);
        let f = distance_field(&mask, s, s, Metric::Chamfer).unwrap();
        let ends = [Vec2::new(1.0, 1.0), Vec2::new(29.0, 29.0)];
        for y in 0..30 {
            for x in 0..30 {
                let v = f.get(x, y).unwrap();
                if x == y {
                    assert_eq!(v, f32::INFINITY);
                    continue;
                }
                assert!(v.is_finite(), "({x}, {y}) unreachable");
                if x < y {
                    let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    let around = ends.iter().map(|&e| s.distance(e) + e.distance(p)).fold(f32::INFINITY, f32::min);
                    assert!(v >= around * 0.999, "({x}, {y}) reached across the line: {v} < {around}");
                }
            }
        }
    }

    fn bone_partly_outside_seeds_only_inside() {
        // A 10-wide opaque column x 20..30; a horizontal bone from x=0 to x=25 at y=5.5.
        let mask = mask_from_fn(40, 40, |x, _| (20..30).contains(&x));
        let f = distance_field(&mask, Vec2::new(0.0, 5.5), Vec2::new(25.0, 5.5), Metric::Chamfer).unwrap();
        assert_eq!(f.get(20, 5), Some(0.0));
        assert_eq!(f.get(10, 5), Some(f32::INFINITY));
        // The tail ends at x = 25.0: pixel (29, 5)'s centre is 4.5 px past it.
        let d = f.get(29, 5).unwrap();
        assert!((d - 4.5).abs() < 0.05, "{d}");
        let d = f.get(20, 25).unwrap();
        assert!((d - 20.0).abs() < 0.05, "{d}");
    }

    fn bone_entirely_outside_starts_at_its_straight_line_distance() {
        let mask = mask_from_fn(60, 60, |x, y| {
            let (dx, dy) = (x as f32 + 0.5 - 40.0, y as f32 + 0.5 - 30.0);
            dx * dx + dy * dy <= 15.0 * 15.0
        });
        // A point 6 px left of the disc's leftmost pixel centre (25.5, 29.5).
        let p = Vec2::new(19.5, 29.5);
        let f = distance_field(&mask, p, p, Metric::Chamfer).unwrap();
        let nearest = f.get(25, 29).unwrap();
        assert!((nearest - 6.0).abs() < 0.01, "{nearest}");
        // Further pixels are reached from there, inside the disc.
        let far = f.get(54, 29).unwrap();
        assert!((far - 35.0).abs() < 0.5, "{far}");
        assert!(f.values().iter().filter(|v| v.is_finite()).count() as u64 == mask.opaque_count());
    }

    fn bounded_field_stops_at_the_cutoff() {
        let mask = disc();
        let c = Vec2::new(64.5, 64.5);
        let full = distance_field(&mask, c, c, Metric::Chamfer).unwrap();
        let bounded = distance_field_within(&mask, c, c, Metric::Chamfer, 20.0).unwrap();
        for (a, b) in full.values().iter().zip(bounded.values()) {
            if *a <= 20.0 {
                assert_eq!(a, b);
            } else {
                assert_eq!(*b, f32::INFINITY);
            }
        }
        assert!(full.max_finite().unwrap() > 59.0);
    }

    fn errors_are_typed() {
        let mask = mask_from_fn(4, 4, |_, _| false);
        let e = distance_field(&mask, Vec2::ZERO, Vec2::ONE, Metric::Chamfer).unwrap_err();
        assert_eq!(e, DistanceError::NoOpaquePixels);
        assert_eq!(e.to_string(), "the mask has no opaque pixel to measure distance in");
        let mask = mask_from_fn(4, 4, |_, _| true);
        let e = distance_field(&mask, Vec2::new(f32::NAN, 0.0), Vec2::ONE, Metric::Chamfer).unwrap_err();
        assert_eq!(e, DistanceError::NonFiniteBone);
        assert_eq!(e.to_string(), "bone coordinates must be finite");
    }
}
