//! Meshing: the issue's "Done when" on the eight real sprites, the synthetic cases, every
//! edge case and bad option. Runs natively and on wasm32 (node). Checks are independent
//! of the crate's own report (see `common`), and the report is checked against them.

mod common;

use common::*;
use glam::DVec2;
use sprite_rig::mesh::{build_mesh, MeshError, MeshOptions, MeshWarning};
use sprite_rig::outline::{simplify, trace, RegionKind, RingKind, SimplifyOptions};
use sprite_rig::{both_targets, Mask};

const SPRITES: [(&str, &[u8]); 8] = [
    ("cat", include_bytes!("fixtures/cat.png")),
    ("crab", include_bytes!("fixtures/crab.png")),
    ("dancer", include_bytes!("fixtures/dancer.png")),
    ("fencer", include_bytes!("fixtures/fencer.png")),
    ("flamingo", include_bytes!("fixtures/flamingo.png")),
    ("horse", include_bytes!("fixtures/horse.png")),
    ("lizard", include_bytes!("fixtures/lizard.png")),
    ("t-rex", include_bytes!("fixtures/t-rex.png")),
];

/// A `w x h` mask whose opaque pixels (alpha 255) are where `f(x, y)` holds.
fn shape(w: u32, h: u32, f: impl Fn(u32, u32) -> bool) -> Mask {
    let mut alpha = vec![0u8; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            if f(x, y) {
                alpha[(y * w + x) as usize] = 255;
            }
        }
    }
    Mask::from_alpha(w, h, alpha, 128).unwrap()
}

fn keep_all() -> MeshOptions {
    MeshOptions::default()
        .with_min_island_area(0)
        .with_min_hole_area(0)
}

fn centre(x: u32, y: u32) -> DVec2 {
    DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5)
}

fn check_sprite(name: &str, png: &[u8]) {
    let mask = Mask::from_png(png, 128).unwrap();
    let options = MeshOptions::default();
    let mesh = build_mesh(&mask, &options).unwrap();
    let q = mesh.quality();

    // Coverage, checked pixel by pixel with exact predicates.
    let outside = opaque_outside(&mesh, &mask);
    assert_eq!(
        outside.len() as u64,
        q.opaque_pixels_outside,
        "{name}: report disagrees"
    );
    assert_eq!(
        q.opaque_pixels_outside, q.opaque_pixels_dropped,
        "{name}: only dropped specks may be outside"
    );
    let dropped_islands: u64 = q
        .dropped
        .iter()
        .filter(|d| d.kind == RegionKind::Island)
        .map(|d| d.pixel_area)
        .sum();
    assert_eq!(q.opaque_pixels_dropped, dropped_islands, "{name}");
    assert!(
        q.opaque_pixels_dropped < 16 * q.dropped.len() as u64 + 1,
        "{name}"
    );

    // Loops: from the triangles, against an independent flood fill of the mask.
    assert_triangles_ccw_on_screen(&mesh);
    let rings = boundary_rings(&mesh);
    let (islands, holes) = components(&mask);
    let kept =
        islands.iter().filter(|&&a| a >= 16).count() + holes.iter().filter(|&&a| a >= 16).count();
    assert_eq!(rings.len(), kept, "{name}: mesh loops vs mask loops");
    assert_eq!(
        (q.mesh_loops, q.mask_loops_kept, q.mask_loops),
        (kept, kept, islands.len() + holes.len()),
        "{name}"
    );
    assert_eq!(mesh.boundary_loops().len(), kept, "{name}");
    assert_rings_simple_and_disjoint(&rings);

    // Minimum angle, or a warning saying it was not reached.
    let warned = q
        .warnings
        .iter()
        .any(|w| matches!(w, MeshWarning::MinAngleNotReached { .. }));
    assert!(
        q.min_angle_deg >= options.min_angle_deg || warned,
        "{name}: min angle {}",
        q.min_angle_deg
    );
    assert!(
        q.triangle_count > 100 && q.vertex_count > 50,
        "{name}: {q:?}"
    );

    // Tolerance: mesh outline vs traced outline (of the kept regions), both ways.
    let traced = trace(&mask, 128);
    let traced_rings: Vec<Vec<DVec2>> = traced
        .rings()
        .iter()
        .filter(|r| traced.regions()[r.region].pixel_area >= 16)
        .map(|r| r.points.clone())
        .collect();
    let d = outline_distance(&rings, &traced_rings);
    assert!(
        d <= options.tolerance + 1e-9,
        "{name}: outline distance {d}"
    );
    assert!(
        q.outline_max_distance <= options.tolerance && d <= q.outline_max_distance + 1e-9,
        "{name}: {d} vs {}",
        q.outline_max_distance
    );

    // UVs are in 0..=1 and match positions.
    for (uv, p) in mesh.uvs().iter().zip(mesh.positions_px()) {
        assert!((0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y));
        assert!((uv.x * 256.0 - p.x).abs() < 1e-9 && (uv.y * 256.0 - p.y).abs() < 1e-9);
    }
    assert!(q.iou > 0.97, "{name}: IoU {}", q.iou);
}

both_targets! {
    fn sprites_cat_crab_dancer_fencer() {
        for (name, png) in &SPRITES[..4] {
            check_sprite(name, png);
        }
    }

    fn sprites_flamingo_horse_lizard_t_rex() {
        for (name, png) in &SPRITES[4..] {
            check_sprite(name, png);
        }
    }

    fn tolerance_binds_below_the_pixel_corridor_and_guarantees_hold_at_any() {
        // No pixel centre may change side, so the outline stays in the corridor between
        // opaque and transparent centres: a tolerance above about a pixel changes little,
        // one below it adds vertices. Coverage and loops hold at every tolerance.
        for (name, png) in [SPRITES[3], SPRITES[4]] {
            let mask = Mask::from_png(png, 128).unwrap();
            let counts: Vec<usize> = [0.25, 1.0, 3.0]
                .iter()
                .map(|&t| {
                    let mesh = build_mesh(&mask, &MeshOptions::default().with_tolerance(t)).unwrap();
                    assert!(opaque_outside(&mesh, &mask).is_empty(), "{name} at {t}");
                    assert_eq!(boundary_rings(&mesh).len(), mesh.quality().mask_loops_kept, "{name} at {t}");
                    assert!(mesh.quality().outline_max_distance <= t, "{name} at {t}");
                    mesh.quality().outline_vertex_count
                })
                .collect();
            assert!(counts[0] > counts[1] && counts[1] >= counts[2], "{name}: {counts:?}");
        }
    }

    fn two_rectangles_one_pixel_apart_stay_two_loops() {
        // Columns 4..20 and 21..37, gap column 20; rows 4..30.
        let mask = shape(42, 34, |x, y| (4..30).contains(&y) && ((4..20).contains(&x) || (21..37).contains(&x)));
        for tolerance in [0.5, 1.0, 2.0] {
            let mesh = build_mesh(&mask, &MeshOptions::default().with_tolerance(tolerance)).unwrap();
            let rings = assert_valid_full_coverage(&mesh, &mask);
            assert_eq!(rings.len(), 2);
            let grid = TriangleGrid::new(&mesh);
            for y in 0..34 {
                assert!(!grid.contains(centre(20, y)), "gap pixel (20, {y}) covered at tolerance {tolerance}");
            }
            assert_eq!(mesh.quality().transparent_pixels_inside, 0);
            assert_eq!(mesh.boundary_loops().iter().filter(|l| l.kind == RingKind::Outer).count(), 2);
        }
    }

    fn legs_one_pixel_apart_are_never_welded() {
        // One island shaped like an upside-down U: two 5 px legs 1 px apart (column 12),
        // joined at the top. The slot belongs to the same ring as both legs.
        let mask = shape(26, 40, |x, y| (2..35).contains(&y) && ((7..12).contains(&x) || (13..18).contains(&x) || y < 6));
        for tolerance in [1.0, 3.0] {
            let mesh = build_mesh(&mask, &MeshOptions::default().with_tolerance(tolerance)).unwrap();
            let rings = assert_valid_full_coverage(&mesh, &mask);
            assert_eq!(rings.len(), 1);
            let grid = TriangleGrid::new(&mesh);
            for y in 6..40 {
                assert!(!grid.contains(centre(12, y)), "slot pixel (12, {y}) covered at tolerance {tolerance}");
            }
        }
    }

    fn nested_island_in_a_hole_and_dropping_the_hole() {
        // A 30x30 square with a 14x14 hole holding a 4x4 island.
        let mask = shape(36, 36, |x, y| {
            let outer = (3..33).contains(&x) && (3..33).contains(&y);
            let hole = (11..25).contains(&x) && (11..25).contains(&y);
            let inner = (16..20).contains(&x) && (16..20).contains(&y);
            (outer && !hole) || inner
        });
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        assert_valid_full_coverage(&mesh, &mask);
        let loops: Vec<(RingKind, usize)> = mesh.boundary_loops().iter().map(|l| (l.kind, l.island)).collect();
        assert_eq!(loops, [(RingKind::Outer, 0), (RingKind::Hole, 0), (RingKind::Outer, 1)]);
        // A hole below the minimum area is filled with what it holds: one loop, every
        // opaque pixel still covered, the hole's transparent pixels now inside.
        let filled = build_mesh(&mask, &MeshOptions::default().with_min_hole_area(14 * 14)).unwrap();
        let q = filled.quality();
        assert_eq!((q.mask_loops, q.mask_loops_kept, q.mesh_loops), (3, 1, 1));
        assert_eq!(q.dropped.len(), 1);
        assert_eq!((q.dropped[0].kind, q.dropped[0].pixel_area), (RegionKind::Hole, 14 * 14 - 16));
        assert!(opaque_outside(&filled, &mask).is_empty());
        assert_eq!(q.transparent_pixels_inside, 14 * 14 - 16);
        // An island below the minimum area goes with its pixels, and only those are outside.
        let speck = build_mesh(&mask, &MeshOptions::default().with_min_island_area(17)).unwrap();
        let q = speck.quality();
        assert_eq!((q.mask_loops_kept, q.mesh_loops), (2, 2));
        assert_eq!(opaque_outside(&speck, &mask).len(), 16);
        assert_eq!((q.opaque_pixels_outside, q.opaque_pixels_dropped), (16, 16));
    }

    fn a_ring_keeps_its_hole() {
        let mask = shape(40, 40, |x, y| {
            let d = (f64::from(x) - 19.5).hypot(f64::from(y) - 19.5);
            (7.0..16.0).contains(&d)
        });
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        assert_valid_full_coverage(&mesh, &mask);
        let loops = mesh.boundary_loops();
        assert_eq!(loops.len(), 2);
        assert_eq!((loops[0].kind, loops[1].kind), (RingKind::Outer, RingKind::Hole));
        assert_eq!((loops[0].island, loops[1].island), (0, 0));
        let grid = TriangleGrid::new(&mesh);
        for (x, y) in [(19, 19), (20, 20), (15, 19), (19, 24)] {
            assert!(!grid.contains(centre(x, y)), "hole pixel ({x}, {y}) covered");
        }
        // Loops keep the mesh on their left as seen on screen: outer CCW, hole CW.
        let p = mesh.positions_px();
        let area = |l: &[u32]| {
            let pts: Vec<DVec2> = l.iter().map(|&i| p[i as usize]).collect();
            sprite_rig::outline::signed_area(&pts)
        };
        assert!(area(&loops[0].vertices) < 0.0 && area(&loops[1].vertices) > 0.0);
        // With keep_holes off the hole is filled and reported.
        let filled = build_mesh(&mask, &MeshOptions::default().with_keep_holes(false)).unwrap();
        assert_eq!(filled.boundary_loops().len(), 1);
        assert!(TriangleGrid::new(&filled).contains(centre(19, 19)));
        let q = filled.quality();
        assert_eq!(q.dropped.len(), 1);
        assert_eq!(q.dropped[0].kind, RegionKind::Hole);
        assert!(q.transparent_pixels_inside >= q.dropped[0].pixel_area);
        assert_eq!((q.mask_loops, q.mask_loops_kept), (2, 1));
    }

    fn diagonal_touching_pairs_follow_the_corner_rule() {
        // Two 6x6 squares sharing one corner: solid corners, so two islands.
        let mask = shape(20, 20, |x, y| ((2..8).contains(&x) && (2..8).contains(&y)) || ((8..14).contains(&x) && (8..14).contains(&y)));
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        let rings = assert_valid_full_coverage(&mesh, &mask);
        assert_eq!(rings.len(), 2);
        // The two transparent pixels at that corner are not covered.
        let grid = TriangleGrid::new(&mesh);
        assert!(!grid.contains(centre(8, 7)) && !grid.contains(centre(7, 8)));

        // A 6x6 square and a one-pixel diagonal stroke leaving its corner: the stroke's
        // pixel is a thin tip, so one island.
        let mask = shape(24, 24, |x, y| ((2..8).contains(&x) && (2..8).contains(&y)) || (x == y && (8..20).contains(&x)));
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        assert_eq!(assert_valid_full_coverage(&mesh, &mask).len(), 1);

        // Two 4x4 holes sharing a corner: the opaque pixels there are solid corners, kept
        // apart, so the two transparent ones connect and the holes are one.
        let mask = shape(20, 20, |x, y| {
            let a = (4..8).contains(&x) && (4..8).contains(&y);
            let b = (8..12).contains(&x) && (8..12).contains(&y);
            (1..17).contains(&x) && (1..17).contains(&y) && !a && !b
        });
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        let rings = assert_valid_full_coverage(&mesh, &mask);
        assert_eq!(rings.len(), 2);
        let kinds: Vec<RingKind> = mesh.boundary_loops().iter().map(|l| l.kind).collect();
        assert_eq!(kinds, [RingKind::Outer, RingKind::Hole]);

        // Three pinholes in a diagonal row: the opaque pixels between them are solid
        // corners too, so the pinholes make one hole of 3 pixels.
        let mask = shape(20, 20, |x, y| (2..18).contains(&x) && (2..18).contains(&y) && !(x == y && (8..11).contains(&x)));
        let options = MeshOptions::default().with_min_hole_area(0);
        let mesh = build_mesh(&mask, &options).unwrap();
        assert_eq!(assert_valid_full_coverage(&mesh, &mask).len(), 2);
    }

    fn thin_lines_survive() {
        // 2 px wide: horizontal, vertical and a diagonal band.
        let lines = [
            shape(64, 12, |x, y| (3..61).contains(&x) && (5..7).contains(&y)),
            shape(12, 64, |x, y| (5..7).contains(&x) && (3..61).contains(&y)),
            shape(48, 48, |x, y| (3..45).contains(&x) && (i64::from(y) - i64::from(x)).abs() <= 1 && y > 2 && y < 45),
            // 1 px wide diagonal: one island by the corner rule.
            shape(40, 40, |x, y| x == y && (2..38).contains(&x)),
        ];
        for (k, mask) in lines.iter().enumerate() {
            let mesh = build_mesh(mask, &MeshOptions::default()).unwrap();
            let rings = assert_valid_full_coverage(&mesh, mask);
            assert_eq!(rings.len(), 1, "line {k}");
            assert_eq!(mesh.quality().transparent_pixels_inside, 0, "line {k}");
        }
    }

    fn triangles_are_counter_clockwise_on_screen() {
        // On screen (y down) a counter-clockwise triangle turns left: from the top-left
        // corner down to the bottom-left, then to the top-right. Raw cross product < 0.
        let (a, b, c) = (DVec2::new(0.0, 0.0), DVec2::new(0.0, 1.0), DVec2::new(1.0, 0.0));
        assert!(orient(a, b, c) < 0.0);
        let mask = shape(16, 16, |x, y| (3..13).contains(&x) && (3..13).contains(&y));
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        assert!(!mesh.is_empty());
        assert_triangles_ccw_on_screen(&mesh);
        assert_eq!(mesh.indices().len(), 3 * mesh.triangles().len());
        assert_eq!(mesh.positions_px_f32().len(), 2 * mesh.positions_px().len());
        assert_eq!(mesh.uvs_f32().len(), 2 * mesh.positions_px().len());
    }

    fn fully_transparent_image_gives_an_empty_mesh_with_a_warning() {
        let mask = shape(8, 8, |_, _| false);
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        assert!(mesh.is_empty() && mesh.positions_px().is_empty() && mesh.boundary_loops().is_empty());
        let q = mesh.quality();
        assert_eq!(q.warnings, [MeshWarning::Empty]);
        assert_eq!(q.warnings[0].to_string(), "no opaque pixels to mesh: the mesh is empty");
        assert_eq!((q.mask_loops, q.mesh_loops, q.iou), (0, 0, 1.0));
    }

    fn single_pixel_is_dropped_by_default_and_meshed_with_min_area_zero() {
        let mask = shape(5, 5, |x, y| (x, y) == (2, 2));
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        assert!(mesh.is_empty());
        let q = mesh.quality();
        assert_eq!(q.dropped.len(), 1);
        assert_eq!((q.dropped[0].kind, q.dropped[0].pixel_area), (RegionKind::Island, 1));
        assert_eq!((q.dropped[0].bbox.x, q.dropped[0].bbox.y), (2, 2));
        assert_eq!((q.opaque_pixels_outside, q.opaque_pixels_dropped), (1, 1));
        assert!(q.warnings.contains(&MeshWarning::Empty));

        let mesh = build_mesh(&mask, &keep_all()).unwrap();
        assert_valid_full_coverage(&mesh, &mask);
        assert!(mesh.triangles().len() >= 2);
        // In a corner of the image too.
        let mask = shape(3, 3, |x, y| (x, y) == (0, 0));
        assert_valid_full_coverage(&build_mesh(&mask, &keep_all()).unwrap(), &mask);
    }

    fn entirely_opaque_images_are_one_loop() {
        for (w, h) in [(1, 1), (1, 40), (40, 1), (2, 2), (33, 17)] {
            let mask = shape(w, h, |_, _| true);
            let mesh = build_mesh(&mask, &keep_all()).unwrap();
            let rings = assert_valid_full_coverage(&mesh, &mask);
            assert_eq!(rings.len(), 1, "{w}x{h}");
            for p in mesh.positions_px() {
                assert!(p.x >= 0.0 && p.y >= 0.0 && p.x <= f64::from(w) && p.y <= f64::from(h));
            }
        }
    }

    fn one_pixel_wide_images_with_gaps() {
        // 1x40: three runs separated by single transparent pixels.
        let mask = shape(1, 40, |_, y| y % 13 != 12);
        let mesh = build_mesh(&mask, &keep_all()).unwrap();
        let rings = assert_valid_full_coverage(&mesh, &mask);
        assert_eq!(rings.len(), 4);
        let grid = TriangleGrid::new(&mesh);
        for y in [12, 25, 38] {
            assert!(!grid.contains(centre(0, y)));
        }
    }

    fn bad_options_are_typed_errors() {
        let mask = shape(4, 4, |_, _| true);
        let cases: Vec<(MeshOptions, MeshError, &str)> = vec![
            (MeshOptions::default().with_tolerance(-1.0), MeshError::InvalidTolerance(-1.0), "tolerance -1 px is invalid: must be a finite number of pixels >= 0"),
            (MeshOptions::default().with_min_angle_deg(35.0), MeshError::MinAngleOutOfRange(35.0), "min angle 35 degrees is out of range: must be 0 to 34"),
            (MeshOptions::default().with_min_angle_deg(-5.0), MeshError::MinAngleOutOfRange(-5.0), "min angle -5 degrees is out of range: must be 0 to 34"),
            (MeshOptions::default().with_vertex_budget(0), MeshError::ZeroVertexBudget, "vertex budget is 0: it must allow at least one vertex"),
            (MeshOptions::default().with_max_triangle_area(0.0), MeshError::InvalidMaxArea(0.0), "max triangle area 0 px² is invalid: must be a finite number > 0"),
            (MeshOptions::default().with_min_vertex_spacing(-2.0), MeshError::InvalidVertexSpacing(-2.0), "min vertex spacing -2 px is invalid: must be a finite number of pixels >= 0"),
            (MeshOptions::default().with_threshold(0), MeshError::ZeroThreshold, "alpha threshold must be between 1 and 255, got 0"),
        ];
        for (options, expected, message) in cases {
            let err = build_mesh(&mask, &options).unwrap_err();
            assert_eq!(err, expected);
            assert_eq!(err.to_string(), message);
        }
        let err = build_mesh(&mask, &MeshOptions::default().with_tolerance(f64::NAN)).unwrap_err();
        assert!(matches!(err, MeshError::InvalidTolerance(t) if t.is_nan()));
        assert!(build_mesh(&mask, &MeshOptions::default().with_min_angle_deg(f64::INFINITY)).is_err());
        assert!(build_mesh(&mask, &MeshOptions::default().with_max_triangle_area(f64::NAN)).is_err());
        // The edges of the ranges are accepted.
        assert!(build_mesh(&mask, &MeshOptions::default().with_min_angle_deg(34.0).with_min_island_area(0)).is_ok());
        assert!(build_mesh(&mask, &MeshOptions::default().with_tolerance(0.0).with_min_angle_deg(0.0)).is_ok());
    }

    fn small_budget_returns_the_best_mesh_with_a_warning() {
        let mask = Mask::from_png(SPRITES[0].1, 128).unwrap();
        let full = build_mesh(&mask, &MeshOptions::default()).unwrap();
        let budget = full.quality().outline_vertex_count + 20;
        let mesh = build_mesh(&mask, &MeshOptions::default().with_vertex_budget(budget)).unwrap();
        let q = mesh.quality();
        // Either a lower angle limit completed within the budget, or none did.
        let lowered = q.warnings.iter().any(|w| matches!(w, MeshWarning::AngleLowered { requested_deg, used_deg, .. } if *requested_deg == 25.0 && *used_deg < 25.0));
        let incomplete = q.warnings.contains(&MeshWarning::RefinementIncomplete { vertex_budget: budget });
        assert!(lowered, "{:?}", q.warnings);
        assert_eq!(incomplete, !q.refinement_complete);
        assert!(q.vertex_count <= budget, "{} > {budget}", q.vertex_count);
        assert!(opaque_outside(&mesh, &mask).is_empty());
        assert_eq!(boundary_rings(&mesh).len(), 1);
        // A budget below the outline itself still meshes the outline.
        let tiny = build_mesh(&mask, &MeshOptions::default().with_vertex_budget(10)).unwrap();
        assert!(tiny.quality().warnings.iter().any(|w| matches!(w, MeshWarning::OutlineOverBudget { .. })));
        assert!(opaque_outside(&tiny, &mask).is_empty());
    }

    fn an_angle_refinement_cannot_reach_falls_back_to_a_lower_one() {
        // 34 degrees exhausts the budget on real sprites; the mesh is refined at 30.
        let mask = Mask::from_png(SPRITES[7].1, 128).unwrap();
        let mesh = build_mesh(&mask, &MeshOptions::default().with_min_angle_deg(34.0)).unwrap();
        let q = mesh.quality();
        assert!(q.warnings.contains(&MeshWarning::AngleLowered { requested_deg: 34.0, used_deg: 30.0, vertex_budget: 20_000 }), "{:?}", q.warnings);
        assert_eq!(
            q.warnings[0].to_string(),
            "refinement at 34 degrees ran out of the vertex budget of 20000; the mesh was refined at 30 degrees instead"
        );
        assert!(q.refinement_complete && q.min_angle_deg >= 30.0);
        assert!(q.vertex_count < 5_000, "{}", q.vertex_count);
        assert!(q.warnings.iter().any(|w| matches!(w, MeshWarning::MinAngleNotReached { .. })));
        assert!(opaque_outside(&mesh, &mask).is_empty());
    }

    fn max_area_and_angle_options_take_effect() {
        let mask = Mask::from_png(SPRITES[7].1, 128).unwrap();
        let base = build_mesh(&mask, &MeshOptions::default()).unwrap();
        let dense = build_mesh(&mask, &MeshOptions::default().with_interior_spacing(6.0)).unwrap();
        let limit = 36.0 * 3f64.sqrt() / 4.0;
        let p = dense.positions_px();
        for t in dense.triangles() {
            let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
            let area = -orient(a, b, c) / 2.0;
            assert!(area <= limit * 1.0001, "triangle area {area} over {limit}");
        }
        assert!(dense.quality().triangle_count > base.quality().triangle_count);
        let sharp = build_mesh(&mask, &MeshOptions::default().with_min_angle_deg(30.0)).unwrap();
        let q = sharp.quality();
        assert!(q.min_angle_deg >= 30.0 || q.warnings.iter().any(|w| matches!(w, MeshWarning::MinAngleNotReached { .. })));
        assert!(q.triangle_count > base.quality().triangle_count);
        assert!(opaque_outside(&sharp, &mask).is_empty() && opaque_outside(&dense, &mask).is_empty());
    }

    fn threshold_option_overrides_the_masks() {
        // Alpha 100 is transparent at 128 and opaque at 100.
        let mut alpha = vec![0u8; 20 * 20];
        for y in 4..16 {
            for x in 4..16 {
                alpha[y * 20 + x] = 100;
            }
        }
        let mask = Mask::from_alpha(20, 20, alpha, 128).unwrap();
        assert!(build_mesh(&mask, &MeshOptions::default()).unwrap().is_empty());
        let mesh = build_mesh(&mask, &MeshOptions::default().with_threshold(100)).unwrap();
        assert_eq!(mesh.quality().opaque_pixels_outside, 0);
        assert_eq!(mesh.quality().mesh_loops, 1);
    }

    fn sub_pixel_tracing_follows_the_alpha() {
        // A 4-column block whose right neighbour column has alpha `edge` (transparent at
        // threshold 128): the crossing moves with that alpha, by linear interpolation at
        // level 127.5 between the centres at x = 5.5 and 6.5.
        let make = |edge: u8| {
            let mut alpha = vec![0u8; 10 * 10];
            for y in 2..8 {
                for x in 2..6 {
                    alpha[y * 10 + x] = 255;
                }
                alpha[y * 10 + 6] = edge;
            }
            Mask::from_alpha(10, 10, alpha, 128).unwrap()
        };
        let right_edge = |m: &Mask| {
            let o = trace(m, 128);
            o.rings()[0].points.iter().filter(|p| p.y > 3.0 && p.y < 7.0).map(|p| p.x).fold(0.0, f64::max)
        };
        // Edge 0: halfway. Edge 50: 5.5 + (255 - 127.5) / (255 - 50) = 6.122. Edge 120
        // would be 6.44 of the way, clamped to 0.8 so the contour keeps off the centre.
        assert!((right_edge(&make(0)) - 6.0).abs() < 1e-9);
        assert!((right_edge(&make(50)) - (5.5 + 127.5 / 205.0)).abs() < 1e-9);
        assert!((right_edge(&make(120)) - 6.3).abs() < 1e-9);
        // Simplification keeps every traced ring and stays within tolerance.
        let o = trace(&make(50), 128);
        let s = simplify(&o, &SimplifyOptions::default());
        assert_eq!(s.ring_count(), 1);
        assert!(s.max_distance() <= 1.0);
    }
}

/// The 40x30 ellipse of radii 17 and 6 centred at (19.5, 14.5): at 30 degrees it refines to
/// 71 vertices.
fn ellipse() -> Mask {
    shape(40, 30, |x, y| {
        let (dx, dy) = ((f64::from(x) - 19.5) / 17.0, (f64::from(y) - 14.5) / 6.0);
        dx * dx + dy * dy <= 1.0
    })
}

both_targets! {
    fn a_mesh_that_needs_exactly_the_budget_is_complete_and_one_less_runs_out() {
        let cases = [
            (ellipse(), MeshOptions::default().with_min_angle_deg(30.0)),
            (shape(24, 16, |x, y| (4..20).contains(&x) && (4..12).contains(&y)), MeshOptions::default().with_min_angle_deg(0.0)),
        ];
        for (mask, options) in cases {
            let full = build_mesh(&mask, &options).unwrap();
            let q = full.quality();
            assert!(q.refinement_complete && q.warnings.is_empty(), "{:?}", q.warnings);
            let needed = q.vertex_count;
            // Exactly the budget: the same mesh, complete.
            let exact = build_mesh(&mask, &options.clone().with_vertex_budget(needed)).unwrap();
            assert_eq!(exact, full, "budget {needed}");
            // One vertex short: it runs out (the outline alone, or refinement).
            let short = build_mesh(&mask, &options.clone().with_vertex_budget(needed - 1)).unwrap();
            let s = short.quality();
            assert!(s.vertex_count <= (needed - 1).max(s.outline_vertex_count), "{} vertices in a budget of {}", s.vertex_count, needed - 1);
            let ran_out = s.warnings.iter().any(|w| matches!(w, MeshWarning::AngleLowered { .. } | MeshWarning::RefinementIncomplete { .. }));
            assert!(ran_out, "{:?}", s.warnings);
            // Around the boundary: no mesh over its budget (unless its outline alone is),
            // complete at the requested angle from the needed budget on.
            for budget in needed.saturating_sub(4).max(1)..needed + 3 {
                let mesh = build_mesh(&mask, &options.clone().with_vertex_budget(budget)).unwrap();
                let q = mesh.quality();
                assert!(q.vertex_count <= budget.max(q.outline_vertex_count), "{} vertices in a budget of {budget}", q.vertex_count);
                assert_eq!(budget >= needed, q.refinement_complete && q.warnings.is_empty(), "budget {budget}: {:?}", q.warnings);
            }
        }
    }
}

both_targets! {
    fn an_interior_spacing_out_of_range_is_a_typed_error_naming_it() {
        let mask = shape(4, 4, |_, _| true);
        // Negative, zero, not finite, or so large (or small) that its triangle area would
        // overflow (or round to 0).
        for spacing in [-3.0, 0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, 1e160, -1e160, 1e-170, 2e154] {
            let err = build_mesh(&mask, &MeshOptions::default().with_interior_spacing(spacing)).unwrap_err();
            assert_eq!(err, MeshError::InvalidInteriorSpacing(spacing));
            if spacing.is_finite() {
                let json = format!(r#"{{"spacing": {spacing:e}}}"#);
                let options: MeshOptions = sprite_rig::json::from_str(&json).unwrap();
                assert_eq!(build_mesh(&mask, &options).unwrap_err(), err, "{json}");
            }
        }
        let err = build_mesh(&mask, &MeshOptions::default().with_interior_spacing(f64::NAN)).unwrap_err();
        assert!(matches!(err, MeshError::InvalidInteriorSpacing(s) if s.is_nan()), "{err:?}");
        assert_eq!(
            build_mesh(&mask, &MeshOptions::default().with_interior_spacing(-3.0)).unwrap_err().to_string(),
            "interior spacing -3 px is invalid: must be a number of pixels from 1e-154 to 1e154"
        );
        // The last of spacing and max area set wins.
        let options = MeshOptions::default().with_interior_spacing(-3.0).with_max_triangle_area(5.0);
        assert_eq!(options.max_triangle_area, Some(5.0));
        assert!(build_mesh(&mask, &options).is_ok());
        let options = MeshOptions::default().with_max_triangle_area(-5.0).with_interior_spacing(2.0);
        assert_eq!(options.max_triangle_area, Some(3f64.sqrt()));
        assert!(build_mesh(&mask, &options).is_ok());
        // A valid spacing is only its max area: equal options, saved as maxArea.
        let options = MeshOptions::default().with_interior_spacing(6.0);
        assert_eq!(options, MeshOptions::default().with_max_triangle_area(36.0 * 3f64.sqrt() / 4.0));
        // The ends of the range are accepted.
        for spacing in [1e-154, 1e154] {
            let options = MeshOptions::default().with_interior_spacing(spacing).with_vertex_budget(100);
            assert!(build_mesh(&mask, &options).is_ok(), "{spacing}");
        }
    }
}

both_targets! {
    /// Dropping a small island dropped everything nested in it: a 196 px island inside the
    /// hole of a 76 px frame vanished with the frame at `min_island_area(100)`, unreported.
    /// A dropped island's holes join the transparent area around it; the islands in them are
    /// judged on their own.
    fn an_island_inside_a_dropped_islands_hole_is_judged_on_its_own() {
        let ring = |x: i64, y: i64, a: i64, b: i64| (a..b).contains(&x) && (a..b).contains(&y) && !((a + 1..b - 1).contains(&x) && (a + 1..b - 1).contains(&y));
        let square = |x: i64, y: i64, a: i64, b: i64| (a..b).contains(&x) && (a..b).contains(&y);
        let mask = mask_from_fn(22, 22, |x, y| ring(x, y, 1, 21) || square(x, y, 4, 18));
        let mesh = build_mesh(&mask, &MeshOptions::default().with_min_island_area(100)).unwrap();
        let q = mesh.quality();
        let dropped: Vec<(RegionKind, u64)> = q.dropped.iter().map(|d| (d.kind, d.pixel_area)).collect();
        assert_eq!(dropped, [(RegionKind::Island, 76)]);
        assert_eq!(q.opaque_pixels_dropped, 76);
        assert_eq!(q.opaque_pixels_outside, 76, "only the frame's pixels are outside the mesh");
        assert!(q.triangle_count > 0);
        assert_eq!(mesh.boundary_loops().len(), 1, "the inner island's outline");
        // Nested once more: a speck inside the inner island's hole is dropped on its own,
        // and the inner island keeps its hole.
        let mask = mask_from_fn(30, 30, |x, y| ring(x, y, 1, 29) || (square(x, y, 4, 26) && !square(x, y, 8, 22)) || square(x, y, 14, 16));
        let mesh = build_mesh(&mask, &MeshOptions::default().with_min_island_area(120)).unwrap();
        let q = mesh.quality();
        let mut dropped: Vec<(RegionKind, u64)> = q.dropped.iter().map(|d| (d.kind, d.pixel_area)).collect();
        dropped.sort_by_key(|d| d.1);
        assert_eq!(dropped, [(RegionKind::Island, 4), (RegionKind::Island, 108)]);
        assert_eq!(q.opaque_pixels_dropped, 4 + 108);
        assert_eq!(mesh.boundary_loops().len(), 2, "the middle island and its hole");
        // A hole filled as a speck still takes what is inside it along (covered, not lost).
        let mask = mask_from_fn(20, 20, |x, y| square(x, y, 2, 18) && !square(x, y, 8, 11) || square(x, y, 9, 10));
        let q = build_mesh(&mask, &MeshOptions::default()).unwrap().quality().clone();
        assert_eq!(q.opaque_pixels_outside, 0);
        assert_eq!(q.opaque_pixels_dropped, 0);
    }
}

both_targets! {
    /// Refinement splits border edges where spade rounds: a vertex came out at
    /// x = 29.000000000000004 on a 29 px wide image (4 cases in 30,000 random masks).
    fn every_vertex_lies_within_the_image() {
        let mut state = 3797006453751909196u64;
        let mut next = move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        let (w, h) = (29u32, 23u32);
        let alpha: Vec<u8> = (0..w * h).map(|_| (next() % 256) as u8).collect();
        let mask = Mask::from_alpha(w, h, alpha, 128).unwrap();
        let options = MeshOptions::default().with_min_island_area(0).with_min_hole_area(0).with_tolerance(2.0).with_min_angle_deg(25.0).with_min_vertex_spacing(0.0);
        let mesh = build_mesh(&mask, &options).unwrap();
        for (i, p) in mesh.positions_px().iter().enumerate() {
            assert!(p.x >= 0.0 && p.x <= f64::from(w) && p.y >= 0.0 && p.y <= f64::from(h), "vertex {i} at {p:?}");
        }
        for (uv, p) in mesh.uvs().iter().zip(mesh.positions_px()) {
            assert_eq!(*uv, DVec2::new(p.x / f64::from(w), p.y / f64::from(h)));
        }
        assert_triangles_ccw_on_screen(&mesh);
    }
}
