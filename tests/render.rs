//! The render stage: a quad reproduces its texture, the top-left fill rule draws every pixel
//! of a tiled square exactly once, translation moves the picture, heat-map ramp and mask,
//! lines and discs, bad input is a typed error that leaves the canvas unchanged, PNG round
//! trip. Runs natively and on wasm32.

use sprite_rig::both_targets;
use sprite_rig::mesh::{build_mesh, MeshOptions};
use sprite_rig::render::{heat_color, scale_positions, Canvas, RenderError};
use sprite_rig::{Limit, Mask, RgbaImage, DEFAULT_THRESHOLD};

const QUAD_UVS: [f32; 8] = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0];
const QUAD_TRIANGLES: [u32; 6] = [0, 1, 2, 0, 2, 3];

fn t_rex() -> RgbaImage {
    RgbaImage::from_png(include_bytes!("fixtures/t-rex.png")).unwrap()
}

/// The corners of the rectangle `[x0, x1] x [y0, y1]`, clockwise on screen from the top-left.
fn quad(x0: f32, y0: f32, x1: f32, y1: f32) -> [f32; 8] {
    [x0, y0, x1, y0, x1, y1, x0, y1]
}

/// A `w x h` texture of one straight-alpha colour.
fn solid(w: u32, h: u32, color: [u8; 4]) -> RgbaImage {
    RgbaImage::from_rgba(w, h, color.repeat((w * h) as usize)).unwrap()
}

fn pixel(image: &RgbaImage, x: u32, y: u32) -> [u8; 4] {
    let i = ((y * image.width() + x) * 4) as usize;
    let p = &image.as_rgba()[i..i + 4];
    [p[0], p[1], p[2], p[3]]
}

fn max_channel_diff(a: [u8; 4], b: [u8; 4]) -> u8 {
    a.iter().zip(b).map(|(&x, y)| x.abs_diff(y)).max().unwrap()
}

/// The t-rex drawn as one quad of two triangles at `scale`, offset by `offset`.
fn render_t_rex(canvas_w: u32, canvas_h: u32, scale: f32, offset: [f32; 2]) -> RgbaImage {
    let texture = t_rex();
    let (w, h) = (texture.width() as f32, texture.height() as f32);
    let positions = scale_positions(&quad(0.0, 0.0, w, h), scale, offset);
    let mut canvas = Canvas::new(canvas_w, canvas_h).unwrap();
    canvas
        .draw_textured_mesh(&texture, &positions, &QUAD_UVS, &QUAD_TRIANGLES)
        .unwrap();
    canvas.into_image()
}

/// Small fixed-seed generator (xorshift32), so the same data runs on both targets.
struct Rng(u32);
impl Rng {
    /// Uniform in `0..1`.
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 as f32) / (u32::MAX as f32)
    }
}

/// A `cells x cells` grid of `cell`-pixel squares from `(origin, origin)`: boundary vertices
/// on the square, interior vertices moved by up to `jitter` (snapped to `snap` when it is
/// not 0), each quad split along a random diagonal, every other triangle wound the other way.
fn jittered_grid(
    rng: &mut Rng,
    origin: f32,
    cell: f32,
    cells: u32,
    jitter: f32,
    snap: f32,
) -> (Vec<f32>, Vec<u32>) {
    let n = cells + 1;
    let mut positions = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let mut p = [origin + i as f32 * cell, origin + j as f32 * cell];
            for (k, c) in p.iter_mut().enumerate() {
                let on_boundary = if k == 0 {
                    i == 0 || i == cells
                } else {
                    j == 0 || j == cells
                };
                if !on_boundary {
                    let mut d = (rng.next() * 2.0 - 1.0) * jitter;
                    if snap > 0.0 {
                        d = (d / snap).round() * snap;
                    }
                    *c += d;
                }
            }
            positions.extend(p);
        }
    }
    let mut triangles = Vec::new();
    for j in 0..cells {
        for i in 0..cells {
            let (a, b, c, d) = (
                j * n + i,
                j * n + i + 1,
                (j + 1) * n + i + 1,
                (j + 1) * n + i,
            );
            let quad = if rng.next() < 0.5 {
                [a, b, c, a, c, d]
            } else {
                [a, b, d, b, c, d]
            };
            triangles.extend(quad);
        }
    }
    for (k, t) in triangles.chunks_exact_mut(3).enumerate() {
        if k % 2 == 1 {
            t.swap(1, 2);
        }
    }
    (positions, triangles)
}

/// Counts pixels by alpha: (alpha == 0, alpha == `once`, anything else).
fn alpha_histogram(image: &RgbaImage, once: u8) -> (usize, usize, usize) {
    let mut counts = (0, 0, 0);
    for p in image.as_rgba().chunks_exact(4) {
        match p[3] {
            0 => counts.0 += 1,
            a if a == once => counts.1 += 1,
            _ => counts.2 += 1,
        }
    }
    counts
}

both_targets! {
    fn a_quad_at_scale_1_reproduces_the_texture() {
        let source = t_rex();
        let out = render_t_rex(source.width(), source.height(), 1.0, [0.0, 0.0]);
        let mut checked = 0;
        for y in 0..source.height() {
            for x in 0..source.width() {
                let (s, o) = (pixel(&source, x, y), pixel(&out, x, y));
                assert!(
                    s[3].abs_diff(o[3]) <= 2,
                    "alpha at ({x}, {y}): {s:?} vs {o:?}"
                );
                if s[3] > 16 {
                    checked += 1;
                    for c in 0..3 {
                        assert!(
                            s[c].abs_diff(o[c]) <= 3,
                            "colour at ({x}, {y}): {s:?} vs {o:?}"
                        );
                    }
                }
            }
        }
        assert!(checked > 1000, "only {checked} opaque pixels compared");
    }

    fn two_triangles_sharing_an_edge_draw_each_pixel_once() {
        let positions = quad(8.0, 8.0, 56.0, 56.0);
        // Opaque: the square is fully covered, nothing outside.
        let mut canvas = Canvas::new(64, 64).unwrap();
        let white = solid(1, 1, [255, 255, 255, 255]);
        canvas
            .draw_textured_mesh(&white, &positions, &QUAD_UVS, &QUAD_TRIANGLES)
            .unwrap();
        let opaque = canvas.into_image();
        // Half alpha: a pixel drawn twice would have alpha 191, not 128.
        let mut canvas = Canvas::new(64, 64).unwrap();
        let half = solid(1, 1, [255, 255, 255, 128]);
        canvas
            .draw_textured_mesh(&half, &positions, &QUAD_UVS, &QUAD_TRIANGLES)
            .unwrap();
        let blended = canvas.into_image();
        for y in 0..64 {
            for x in 0..64 {
                let inside = (8..56).contains(&x) && (8..56).contains(&y);
                let (o, b) = (pixel(&opaque, x, y), pixel(&blended, x, y));
                if inside {
                    assert_eq!(o, [255, 255, 255, 255], "opaque at ({x}, {y})");
                    assert_eq!(b, [255, 255, 255, 128], "half alpha at ({x}, {y})");
                } else {
                    assert_eq!(o[3], 0, "opaque outside at ({x}, {y})");
                    assert_eq!(b[3], 0, "half alpha outside at ({x}, {y})");
                }
            }
        }
        // The other diagonal, and the other winding for one triangle.
        let mut canvas = Canvas::new(64, 64).unwrap();
        let other = [0, 1, 3, 3, 2, 1];
        canvas
            .draw_textured_mesh(&half, &positions, &QUAD_UVS, &other)
            .unwrap();
        assert_eq!(
            alpha_histogram(&canvas.into_image(), 128),
            (64 * 64 - 48 * 48, 48 * 48, 0)
        );
    }

    fn a_fan_through_pixel_centres_draws_each_pixel_once() {
        // Eight triangles around a pixel centre, with every vertex on a pixel centre, so many
        // centres lie exactly on edges. Alternate windings. The union is the square of
        // centres [16.5, 48.5]^2: the top-left rule keeps its left column and top row, drops
        // its right column and bottom row, so exactly pixels 16..48 in x and y are drawn.
        let c = 32.5;
        let (lo, hi) = (16.5, 48.5);
        let rim = [
            (lo, lo),
            (c, lo),
            (hi, lo),
            (hi, c),
            (hi, hi),
            (c, hi),
            (lo, hi),
            (lo, c),
        ];
        let mut positions = vec![c, c];
        for (x, y) in rim {
            positions.extend([x, y]);
        }
        let mut triangles = Vec::new();
        for k in 0..8u32 {
            let (a, b) = (1 + k, 1 + (k + 1) % 8);
            if k % 2 == 0 {
                triangles.extend([0, a, b]);
            } else {
                triangles.extend([0, b, a]);
            }
        }
        let uvs = vec![0.5; positions.len()];
        let mut canvas = Canvas::new(64, 64).unwrap();
        let half = solid(1, 1, [255, 255, 255, 128]);
        canvas
            .draw_textured_mesh(&half, &positions, &uvs, &triangles)
            .unwrap();
        let image = canvas.into_image();
        for y in 0..64 {
            for x in 0..64 {
                let inside = (16..48).contains(&x) && (16..48).contains(&y);
                let want = if inside { 128 } else { 0 };
                assert_eq!(pixel(&image, x, y)[3], want, "at ({x}, {y})");
            }
        }
    }

    fn jittered_grids_tile_their_square_exactly() {
        // Vertices on the half-pixel lattice (many edges through pixel centres) and at
        // arbitrary positions: every pixel of the square is drawn exactly once.
        let mut rng = Rng(0x9e37_79b9);
        let half = solid(1, 1, [255, 255, 255, 128]);
        for (snap, seed_round) in [(0.5, 0), (0.25, 1), (0.0, 2), (0.5, 3), (0.0, 4)] {
            let (positions, triangles) = jittered_grid(&mut rng, 8.0, 8.0, 6, 3.0, snap);
            let uvs = vec![0.5; positions.len()];
            let mut canvas = Canvas::new(64, 64).unwrap();
            canvas
                .draw_textured_mesh(&half, &positions, &uvs, &triangles)
                .unwrap();
            let image = canvas.into_image();
            for y in 0..64 {
                for x in 0..64 {
                    let inside = (8..56).contains(&x) && (8..56).contains(&y);
                    let want = if inside { 128 } else { 0 };
                    assert_eq!(
                        pixel(&image, x, y)[3],
                        want,
                        "round {seed_round} at ({x}, {y})"
                    );
                }
            }
        }
    }

    fn a_real_mesh_draws_no_pixel_twice_and_matches_the_sprite() {
        let source = t_rex();
        let mask = Mask::from_image(&source, DEFAULT_THRESHOLD).unwrap();
        let mesh = build_mesh(&mask, &MeshOptions::default()).unwrap();
        let (positions, uvs, triangles) = (mesh.positions_px_f32(), mesh.uvs_f32(), mesh.indices());
        assert!(triangles.len() > 100);
        // Half-alpha white: any pixel drawn twice would show alpha 191.
        let mut canvas = Canvas::new(256, 256).unwrap();
        let half = solid(1, 1, [255, 255, 255, 128]);
        canvas
            .draw_textured_mesh(&half, &positions, &uvs, &triangles)
            .unwrap();
        let (_, once, other) = alpha_histogram(&canvas.into_image(), 128);
        assert_eq!(other, 0, "pixels drawn more than once");
        assert!(
            once as u64 > mask.opaque_count() * 9 / 10,
            "{once} of {}",
            mask.opaque_count()
        );
        // Textured: where the mesh draws, it shows the sprite's own pixels.
        let mut canvas = Canvas::new(256, 256).unwrap();
        canvas
            .draw_textured_mesh(&source, &positions, &uvs, &triangles)
            .unwrap();
        let out = canvas.into_image();
        for y in 0..256 {
            for x in 0..256 {
                let (s, o) = (pixel(&source, x, y), pixel(&out, x, y));
                if o[3] > 0 {
                    assert!(
                        s[3].abs_diff(o[3]) <= 2,
                        "alpha at ({x}, {y}): {s:?} vs {o:?}"
                    );
                }
                if o[3] > 16 {
                    assert!(max_channel_diff(s, o) <= 3, "at ({x}, {y}): {s:?} vs {o:?}");
                }
            }
        }
    }

    fn a_translated_mesh_moves_the_picture() {
        let base = render_t_rex(266, 256, 1.0, [0.0, 0.0]);
        let moved = render_t_rex(266, 256, 1.0, [10.0, 0.0]);
        for y in 0..256 {
            for x in 0..10 {
                assert_eq!(pixel(&moved, x, y)[3], 0, "left margin at ({x}, {y})");
            }
            for x in 0..256 {
                let (a, b) = (pixel(&base, x, y), pixel(&moved, x + 10, y));
                assert!(max_channel_diff(a, b) <= 1, "at ({x}, {y}): {a:?} vs {b:?}");
            }
        }
    }

    fn scaling_by_2_doubles_each_texel() {
        // Pixel centres at (2x + 0.5, 2y + 0.5) and (2x + 1.5, ...) sample a quarter texel
        // away from texel centre (x, y): alpha stays close where the sprite is solid.
        let source = t_rex();
        let out = render_t_rex(512, 512, 2.0, [0.0, 0.0]);
        assert_eq!((out.width(), out.height()), (512, 512));
        let mut solid_pixels = 0;
        for y in 1..255 {
            for x in 1..255 {
                let neighbourhood =
                    (0..9).all(|k| pixel(&source, x + k % 3 - 1, y + k / 3 - 1)[3] == 255);
                if neighbourhood {
                    solid_pixels += 1;
                    assert_eq!(pixel(&out, 2 * x, 2 * y)[3], 255);
                    assert_eq!(pixel(&out, 2 * x + 1, 2 * y + 1)[3], 255);
                }
            }
        }
        assert!(solid_pixels > 1000);
    }

    fn heat_map_has_the_ramp_colours_at_the_vertices() {
        // A right triangle filling half the canvas: value 0 at the right angle, 1 elsewhere.
        let positions = [0.0, 0.0, 256.0, 0.0, 0.0, 256.0];
        let mut canvas = Canvas::new(256, 256).unwrap();
        canvas
            .draw_heat_mesh(&positions, &[0, 1, 2], &[0.0, 1.0, 1.0], 1.0, None)
            .unwrap();
        let image = canvas.into_image();
        for (x, y, value) in [(0, 0, 0.0), (254, 0, 1.0), (0, 254, 1.0)] {
            let got = pixel(&image, x, y);
            let want = heat_color(value);
            assert!(
                max_channel_diff(got, want) <= 3,
                "at ({x}, {y}): {got:?} vs {want:?}"
            );
        }
        // In between the ramp is evaluated on the interpolated value, at every pixel.
        for (x, y) in [(63, 0), (127, 0), (40, 100), (100, 100)] {
            let value = (x as f32 + y as f32 + 1.0) / 256.0;
            let got = pixel(&image, x, y);
            assert!(
                max_channel_diff(got, heat_color(value)) <= 1,
                "at ({x}, {y})"
            );
        }
        // The far side of the hypotenuse is untouched.
        assert_eq!(pixel(&image, 255, 255), [0, 0, 0, 0]);
        // The documented ramp.
        assert_eq!(heat_color(0.0), [0, 0, 128, 255]);
        assert_eq!(heat_color(0.5), [255, 0, 0, 255]);
        assert_eq!(heat_color(1.0), [255, 255, 0, 255]);
        assert_eq!(heat_color(0.75), [255, 128, 0, 255]);
        assert_eq!(heat_color(-3.0), heat_color(0.0));
        assert_eq!(heat_color(7.0), heat_color(1.0));
        assert_eq!(heat_color(f32::NAN), heat_color(0.0));
    }

    fn heat_map_opacity_and_mask() {
        // An 8x1 texture: left half transparent (with a colour that must not matter),
        // right half opaque; drawn over a 64x64 canvas as one quad.
        let mut rgba = Vec::new();
        for x in 0..8 {
            rgba.extend(if x < 4 {
                [255, 0, 255, 0]
            } else {
                [0, 0, 0, 255]
            });
        }
        let texture = RgbaImage::from_rgba(8, 1, rgba).unwrap();
        let positions = quad(0.0, 0.0, 64.0, 64.0);
        let values = [0.5; 4];
        let mut canvas = Canvas::new(64, 64).unwrap();
        canvas
            .draw_heat_mesh(
                &positions,
                &QUAD_TRIANGLES,
                &values,
                0.5,
                Some((&texture, &QUAD_UVS)),
            )
            .unwrap();
        let image = canvas.into_image();
        for y in 0..64 {
            // Taps in texels 0..4 only: u * 8 - 0.5 < 3, centres x + 0.5 < 28.
            for x in 0..28 {
                assert_eq!(
                    pixel(&image, x, y),
                    [0, 0, 0, 0],
                    "masked out at ({x}, {y})"
                );
            }
            // Taps in texels 4..8 only: centres x + 0.5 >= 36.
            for x in 36..64 {
                assert_eq!(
                    pixel(&image, x, y),
                    [255, 0, 0, 128],
                    "masked in at ({x}, {y})"
                );
            }
            // In between alpha rises monotonically.
            let alphas: Vec<u8> = (27..37).map(|x| pixel(&image, x, y)[3]).collect();
            assert!(alphas.windows(2).all(|w| w[0] <= w[1]), "{alphas:?}");
        }
        // Without a mask the whole quad is covered, at the opacity.
        let mut canvas = Canvas::filled(64, 64, [0, 0, 0, 255]).unwrap();
        canvas
            .draw_heat_mesh(&positions, &QUAD_TRIANGLES, &values, 0.5, None)
            .unwrap();
        let image = canvas.into_image();
        for p in image.as_rgba().chunks_exact(4) {
            assert_eq!(p, [128, 0, 0, 255]);
        }
    }

    fn lines_discs_and_wireframes() {
        let mut canvas = Canvas::new(32, 32).unwrap();
        canvas
            .draw_line([4.0, 10.5], [28.0, 10.5], 3.0, [0, 255, 0, 255])
            .unwrap();
        assert_eq!(canvas.pixel(16, 10), Some([0, 255, 0, 255]));
        assert_eq!(canvas.pixel(16, 9), Some([0, 255, 0, 255]));
        assert_eq!(canvas.pixel(16, 11), Some([0, 255, 0, 255]));
        assert_eq!(canvas.pixel(16, 13), Some([0, 0, 0, 0]));
        // Round caps: half the width past the end point, anti-aliased.
        assert_eq!(canvas.pixel(28, 10), Some([0, 255, 0, 255]));
        assert_eq!(canvas.pixel(29, 10), Some([0, 255, 0, 128]));
        assert_eq!(canvas.pixel(30, 10), Some([0, 0, 0, 0]));
        assert_eq!(canvas.pixel(2, 10), Some([0, 255, 0, 128]));
        assert_eq!(canvas.pixel(1, 10), Some([0, 0, 0, 0]));

        canvas
            .draw_disc([16.0, 24.0], 4.0, [0, 0, 255, 255])
            .unwrap();
        assert_eq!(canvas.pixel(16, 24), Some([0, 0, 255, 255]));
        assert_eq!(canvas.pixel(13, 23), Some([0, 0, 255, 255]));
        assert_eq!(canvas.pixel(16, 30), Some([0, 0, 0, 0]));
        let edge = canvas.pixel(19, 24).map(|p| p[3]).unwrap();
        assert!(edge > 0 && edge < 255, "anti-aliased rim: {edge}");

        // A translucent wireframe of two triangles: edge pixels get the colour once, even
        // where edges meet, and the interior away from edges is untouched.
        let mut canvas = Canvas::new(32, 32).unwrap();
        let positions = quad(4.0, 4.0, 28.0, 28.0);
        canvas
            .draw_wireframe(&positions, &QUAD_TRIANGLES, 2.0, [255, 0, 0, 128])
            .unwrap();
        for (x, y) in [
            (4, 4),
            (16, 4),
            (27, 27),
            (4, 16),
            (16, 16),
            (3, 16),
            (27, 4),
        ] {
            assert_eq!(
                canvas.pixel(x, y),
                Some([255, 0, 0, 128]),
                "edge at ({x}, {y})"
            );
        }
        for (x, y) in [(20, 10), (10, 20), (0, 0), (31, 31)] {
            assert_eq!(
                canvas.pixel(x, y),
                Some([0, 0, 0, 0]),
                "off the edges at ({x}, {y})"
            );
        }

        // Zero width draws nothing.
        let before = canvas.clone();
        canvas
            .draw_line([0.0, 0.0], [31.0, 31.0], 0.0, [255; 4])
            .unwrap();
        assert_eq!(canvas, before);
    }

    fn huge_and_off_canvas_coordinates_are_clipped() {
        let white = solid(2, 2, [255, 255, 255, 255]);
        let mut canvas = Canvas::new(16, 16).unwrap();
        // A triangle far larger than the canvas covers all of it.
        let big = [-1e30, -1e30, 1e30, -1e30, 0.0, 1e30];
        canvas
            .draw_textured_mesh(&white, &big, &[0.0, 0.0, 1.0, 0.0, 0.5, 1.0], &[0, 1, 2])
            .unwrap();
        assert!(canvas
            .to_image()
            .as_rgba()
            .chunks_exact(4)
            .all(|p| p == [255; 4]));
        // Entirely off the canvas: nothing drawn, and it returns at once.
        let mut canvas = Canvas::new(16, 16).unwrap();
        let off = [1e9, 1e9, 2e9, 1e9, 1e9, 2e9];
        canvas
            .draw_textured_mesh(&white, &off, &[0.0; 6], &[0, 1, 2])
            .unwrap();
        canvas
            .draw_heat_mesh(&off, &[0, 1, 2], &[0.0; 3], 1.0, None)
            .unwrap();
        canvas
            .draw_wireframe(&off, &[0, 1, 2], 3.0, [255; 4])
            .unwrap();
        canvas
            .draw_line([-1e30, -1e30], [-1e29, 5.0], 2.0, [255; 4])
            .unwrap();
        canvas.draw_disc([-1e30, 1e30], 1e6, [255; 4]).unwrap();
        canvas.draw_disc([f32::MAX, 0.0], 4.0, [255; 4]).unwrap();
        assert!(canvas.to_image().as_rgba().iter().all(|&b| b == 0));
        // A huge disc covers everything.
        canvas.draw_disc([8.0, 8.0], 1e30, [255; 4]).unwrap();
        assert!(canvas.to_image().as_rgba().iter().all(|&b| b == 255));
        // Degenerate triangles draw nothing.
        let mut canvas = Canvas::new(16, 16).unwrap();
        let flat = [0.0, 0.0, 8.0, 8.0, 16.0, 16.0];
        canvas
            .draw_textured_mesh(&white, &flat, &[0.0; 6], &[0, 1, 2, 0, 0, 0])
            .unwrap();
        assert!(canvas.into_image().as_rgba().iter().all(|&b| b == 0));
    }

    fn bad_input_is_a_typed_error_and_changes_nothing() {
        let white = solid(2, 2, [255; 4]);
        let positions = quad(0.0, 0.0, 8.0, 8.0);
        let mut canvas = Canvas::filled(8, 8, [10, 20, 30, 40]).unwrap();
        let before = canvas.clone();

        let err = canvas
            .draw_textured_mesh(&white, &positions[..7], &QUAD_UVS, &QUAD_TRIANGLES)
            .unwrap_err();
        assert_eq!(
            err,
            RenderError::NotMultiple {
                what: "positions",
                len: 7,
                multiple: 2
            }
        );
        assert_eq!(
            err.to_string(),
            "positions has 7 numbers: expected a multiple of 2"
        );

        let err = canvas
            .draw_textured_mesh(&white, &positions, &QUAD_UVS[..6], &QUAD_TRIANGLES)
            .unwrap_err();
        assert_eq!(
            err,
            RenderError::LengthMismatch {
                what: "uvs",
                len: 6,
                expected: 8
            }
        );
        assert_eq!(
            err.to_string(),
            "uvs has 6 numbers but the positions call for 8"
        );

        let err = canvas
            .draw_textured_mesh(&white, &positions, &QUAD_UVS, &QUAD_TRIANGLES[..5])
            .unwrap_err();
        assert_eq!(
            err,
            RenderError::NotMultiple {
                what: "triangles",
                len: 5,
                multiple: 3
            }
        );

        let err = canvas
            .draw_textured_mesh(&white, &positions, &QUAD_UVS, &[0, 1, 2, 0, 2, 4])
            .unwrap_err();
        assert_eq!(
            err,
            RenderError::IndexOutOfRange {
                triangle: 1,
                index: 4,
                vertices: 4
            }
        );
        assert_eq!(
            err.to_string(),
            "triangle 1 refers to vertex 4, but there are only 4 vertices"
        );

        let mut nan = positions;
        nan[3] = f32::NAN;
        let err = canvas
            .draw_textured_mesh(&white, &nan, &QUAD_UVS, &QUAD_TRIANGLES)
            .unwrap_err();
        assert!(
            matches!(
                err,
                RenderError::NotFinite {
                    what: "positions",
                    index: 3,
                    ..
                }
            ),
            "{err:?}"
        );
        assert_eq!(
            err.to_string(),
            "positions[3] is NaN: every number must be finite"
        );

        let mut inf_uvs = QUAD_UVS;
        inf_uvs[0] = f32::INFINITY;
        let err = canvas
            .draw_textured_mesh(&white, &positions, &inf_uvs, &QUAD_TRIANGLES)
            .unwrap_err();
        assert!(
            matches!(
                err,
                RenderError::NotFinite {
                    what: "uvs",
                    index: 0,
                    ..
                }
            ),
            "{err:?}"
        );

        // Heat maps: values, opacity, mask uvs.
        let err = canvas
            .draw_heat_mesh(&positions, &QUAD_TRIANGLES, &[0.0; 3], 1.0, None)
            .unwrap_err();
        assert_eq!(
            err,
            RenderError::LengthMismatch {
                what: "values",
                len: 3,
                expected: 4
            }
        );
        let err = canvas
            .draw_heat_mesh(
                &positions,
                &QUAD_TRIANGLES,
                &[0.0, 1.0, f32::NAN, 0.0],
                1.0,
                None,
            )
            .unwrap_err();
        assert!(
            matches!(
                err,
                RenderError::NotFinite {
                    what: "values",
                    index: 2,
                    ..
                }
            ),
            "{err:?}"
        );
        for opacity in [-0.1, 1.5, f32::NAN] {
            let err = canvas
                .draw_heat_mesh(&positions, &QUAD_TRIANGLES, &[0.0; 4], opacity, None)
                .unwrap_err();
            assert!(
                matches!(
                    err,
                    RenderError::BadParameter {
                        what: "opacity",
                        ..
                    }
                ),
                "{err:?}"
            );
        }
        let err = canvas
            .draw_heat_mesh(
                &positions,
                &QUAD_TRIANGLES,
                &[0.0; 4],
                1.0,
                Some((&white, &QUAD_UVS[..4])),
            )
            .unwrap_err();
        assert_eq!(
            err,
            RenderError::LengthMismatch {
                what: "uvs",
                len: 4,
                expected: 8
            }
        );
        let err = canvas
            .draw_heat_mesh(&positions, &[0, 1, 7], &[0.0; 4], 1.0, None)
            .unwrap_err();
        assert!(
            matches!(err, RenderError::IndexOutOfRange { index: 7, .. }),
            "{err:?}"
        );

        // Lines, wireframes, discs.
        let err = canvas
            .draw_line([0.0, f32::NAN], [1.0, 1.0], 1.0, [255; 4])
            .unwrap_err();
        assert!(
            matches!(
                err,
                RenderError::NotFinite {
                    what: "line start",
                    index: 1,
                    ..
                }
            ),
            "{err:?}"
        );
        let err = canvas
            .draw_line([0.0, 0.0], [1.0, 1.0], -1.0, [255; 4])
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "line width is -1: expected a finite number of pixels, at least 0"
        );
        let err = canvas
            .draw_wireframe(&positions, &[0, 1, 2, 3], 1.0, [255; 4])
            .unwrap_err();
        assert!(
            matches!(
                err,
                RenderError::NotMultiple {
                    what: "triangles",
                    ..
                }
            ),
            "{err:?}"
        );
        let err = canvas
            .draw_wireframe(&positions, &QUAD_TRIANGLES, f32::INFINITY, [255; 4])
            .unwrap_err();
        assert!(
            matches!(
                err,
                RenderError::BadParameter {
                    what: "line width",
                    ..
                }
            ),
            "{err:?}"
        );
        let err = canvas
            .draw_disc([f32::INFINITY, 0.0], 1.0, [255; 4])
            .unwrap_err();
        assert!(
            matches!(
                err,
                RenderError::NotFinite {
                    what: "disc centre",
                    ..
                }
            ),
            "{err:?}"
        );
        let err = canvas
            .draw_disc([0.0, 0.0], f32::NAN, [255; 4])
            .unwrap_err();
        assert!(
            matches!(
                err,
                RenderError::BadParameter {
                    what: "disc radius",
                    ..
                }
            ),
            "{err:?}"
        );

        assert_eq!(canvas, before, "a refused call changed the canvas");

        // Canvas sizes.
        let err = Canvas::new(0, 10).unwrap_err();
        assert_eq!(
            err,
            RenderError::ZeroSize {
                width: 0,
                height: 10
            }
        );
        assert_eq!(
            err.to_string(),
            "canvas size 0x10 is empty: width and height must be at least 1"
        );
        assert!(matches!(
            Canvas::filled(10, 0, [0; 4]),
            Err(RenderError::ZeroSize { .. })
        ));
        let err = Canvas::new(20_000, 10).unwrap_err();
        assert!(
            matches!(err, RenderError::Limit(e) if e.limit == Limit::ImageSide),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .starts_with("canvas too large: image side limit exceeded"),
            "{err}"
        );
        assert!(std::error::Error::source(&err).is_some());
        let err = Canvas::new(16_384, 16_384).unwrap_err();
        assert!(
            matches!(err, RenderError::Limit(e) if e.limit == Limit::ImagePixels),
            "{err:?}"
        );

        // Empty meshes are fine and draw nothing.
        canvas.draw_textured_mesh(&white, &[], &[], &[]).unwrap();
        canvas.draw_heat_mesh(&[], &[], &[], 1.0, None).unwrap();
        canvas.draw_wireframe(&[], &[], 1.0, [255; 4]).unwrap();
        assert_eq!(canvas, before);
    }

    fn filled_and_scale_positions() {
        let canvas = Canvas::filled(3, 2, [200, 100, 50, 128]).unwrap();
        assert_eq!((canvas.width(), canvas.height()), (3, 2));
        assert_eq!(canvas.pixel(2, 1), Some([200, 100, 50, 128]));
        assert_eq!(canvas.pixel(3, 0), None);
        assert_eq!(canvas.pixel(0, 2), None);
        let image = canvas.into_image();
        assert!(image
            .as_rgba()
            .chunks_exact(4)
            .all(|p| p == [200, 100, 50, 128]));
        // Fully transparent pixels come out as [0, 0, 0, 0] whatever their colour.
        let canvas = Canvas::filled(1, 1, [200, 100, 50, 0]).unwrap();
        assert_eq!(canvas.pixel(0, 0), Some([0, 0, 0, 0]));

        assert_eq!(
            scale_positions(&[1.0, 2.0, 3.0, 4.0], 2.0, [10.0, 20.0]),
            vec![12.0, 24.0, 16.0, 28.0]
        );
        assert!(scale_positions(&[], 2.0, [1.0, 1.0]).is_empty());
    }

    fn png_round_trip() {
        let texture = t_rex();
        let positions = scale_positions(&quad(0.0, 0.0, 256.0, 256.0), 0.5, [3.0, 5.0]);
        let mut canvas = Canvas::new(140, 140).unwrap();
        canvas
            .draw_textured_mesh(&texture, &positions, &QUAD_UVS, &QUAD_TRIANGLES)
            .unwrap();
        canvas
            .draw_wireframe(&positions, &QUAD_TRIANGLES, 1.5, [0, 0, 0, 200])
            .unwrap();
        let png = canvas.to_png().unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let decoded = RgbaImage::from_png(&png).unwrap();
        assert_eq!(decoded, canvas.into_image());
        assert_eq!(sprite_rig::render::encode_png(&decoded).unwrap(), png);
    }
}
