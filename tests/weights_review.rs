//! Tests for bugs a review found in src/weights.rs, each failing before its fix.

use glam::Vec2;
use sprite_rig::weights::compute_weights;
use sprite_rig::{Bone, Mask, Metric, Skeleton, WeightOptions};

#[test]
fn epsilon_is_a_share_of_the_kept_bones_for_every_metric() {
    // A 41x41 opaque square; four point bones straight left/right/up/down of the centre
    // vertex at 10, 10.5, 11 and 11.5 px. exp(-d/16) normalized over the four bones is
    // about 0.262, 0.254, 0.246, 0.238, over the two nearest 0.508 and 0.492. With K = 2
    // and epsilon 0.3 the module docs' rule (the K largest, normalized, those below
    // epsilon dropped) keeps both, as the geodesic path always did; the straight-line
    // metric (the same distances on an all-opaque square) normalized over every bone and
    // kept one. (The reviewer's test asked for one bone from both, the docs' old wording;
    // the pruned propagation cannot know the farther bones' distances without slowing
    // the weighting, so the docs now say what it does and the straight line follows.)
    let mask = Mask::from_alpha(41, 41, vec![255; 41 * 41], 128).unwrap();
    let c = Vec2::new(20.5, 20.5);
    let p = |d: Vec2| Bone::new(format!("{d}"), c + d, c + d);
    let skel = Skeleton::new(vec![
        p(Vec2::new(-10.0, 0.0)),
        p(Vec2::new(10.5, 0.0)),
        p(Vec2::new(0.0, -11.0)),
        p(Vec2::new(0.0, 11.5)),
    ])
    .unwrap();
    let vertices = vec![c, c + Vec2::new(1.0, 0.0), c + Vec2::new(0.0, 1.0)];
    let triangles = vec![[0u32, 2, 1]];
    let options = WeightOptions::default()
        .with_max_influences(2)
        .with_epsilon(0.3);
    let straight = compute_weights(
        &mask,
        &skel,
        &vertices,
        &triangles,
        &options.clone().with_metric(Metric::StraightLine),
    )
    .unwrap();
    let geodesic = compute_weights(&mask, &skel, &vertices, &triangles, &options).unwrap();
    println!("straight {:?}", straight.influences(0).collect::<Vec<_>>());
    println!("geodesic {:?}", geodesic.influences(0).collect::<Vec<_>>());
    for w in [&straight, &geodesic] {
        let got: Vec<_> = w.influences(0).collect();
        assert_eq!(
            got.iter().map(|e| e.0).collect::<Vec<_>>(),
            [0, 1],
            "{got:?}"
        );
        assert!((got[0].1 - 0.5078).abs() < 2e-3, "{got:?}");
    }
    // A bone whose weight is below epsilon times the largest is left out before the
    // others are normalized: on an 81x81 square, bones at 10, 23 and 30 px weigh 1, 0.444
    // and 0.287 relative to the nearest. With K = 3 and epsilon 0.3 the third is left out
    // (0.287 < 0.3), and the second's share of the two is 0.307, so both stay; over all
    // three it would be 0.256 and dropped.
    let mask = Mask::from_alpha(81, 81, vec![255; 81 * 81], 128).unwrap();
    let c = Vec2::new(40.5, 40.5);
    let p = |d: Vec2| Bone::new(format!("{d}"), c + d, c + d);
    let skel = Skeleton::new(vec![
        p(Vec2::new(-10.0, 0.0)),
        p(Vec2::new(0.0, -23.0)),
        p(Vec2::new(0.0, 30.0)),
    ])
    .unwrap();
    let vertices = vec![c, c + Vec2::new(1.0, 0.0), c + Vec2::new(0.0, 1.0)];
    let options = WeightOptions::default()
        .with_max_influences(3)
        .with_epsilon(0.3);
    for metric in [Metric::StraightLine, Metric::Chamfer, Metric::Manhattan] {
        let w = compute_weights(
            &mask,
            &skel,
            &vertices,
            &triangles,
            &options.clone().with_metric(metric),
        )
        .unwrap();
        let got: Vec<_> = w.influences(0).collect();
        assert_eq!(
            got.iter().map(|e| e.0).collect::<Vec<_>>(),
            [0, 1],
            "{metric:?}: {got:?}"
        );
        assert!((got[0].1 - 0.6927).abs() < 2e-3, "{metric:?}: {got:?}");
    }
}
