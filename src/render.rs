//! Stage: pictures. A small software rasterizer that draws a posed sprite, its wireframe
//! and a weight heat map into a [`Canvas`], then writes a PNG; the same code runs natively
//! and in wasm.
//!
//! ## Coordinates
//!
//! Everything is in *canvas* pixels: x to the right, y down, origin at the top-left corner;
//! pixel `(x, y)` covers `[x, x+1) x [y, y+1)` and its centre is `(x + 0.5, y + 0.5)`. There
//! is no transform: callers map image pixels to canvas pixels themselves, for example with
//! [`scale_positions`] (`canvas = image * scale + offset`). Positions are flat
//! `[x0, y0, x1, y1, ...]`, texture coordinates flat `[u0, v0, ...]` in `0..1` of the texture
//! (u right, v down; outside `0..1` the edge texels repeat), triangles flat vertex indices.
//!
//! ## Pixels
//!
//! A canvas keeps *premultiplied* RGBA as `f32` in `0..1` per channel, in the sRGB-encoded
//! values of the input bytes (no linearisation, like most 2D compositors). Every draw call
//! blends *source-over*: `dst = src + dst * (1 - src_alpha)`. [`Canvas::into_image`]
//! converts back to straight-alpha RGBA8, rounding to nearest; a pixel whose alpha rounds
//! to 0 becomes `[0, 0, 0, 0]`.
//!
//! ## Triangles
//!
//! Each triangle is rasterized by its three edge functions evaluated at pixel centres with
//! exact orientation predicates (`robust::orient2d`), so the inside test is exact for every
//! finite `f32` position. Either winding is accepted; degenerate (zero-area) triangles draw
//! nothing. A centre exactly on an edge belongs to the triangle only when that edge is a
//! *top* edge (horizontal, the triangle below it) or a *left* edge (the triangle to its
//! right) — the Direct3D / OpenGL top-left rule — so two triangles sharing an edge never
//! both draw a pixel and leave no gap between them. The bounding box is clamped to the
//! canvas first, so what lies off the canvas costs nothing; a triangle costs the pixels of
//! its clamped bounding box, so a long thin sliver across the canvas tests all of them
//! (about a second for a 4096² canvas), as a triangle covering the canvas does.
//!
//! Texture coordinates are interpolated affinely (no perspective) from the barycentric
//! weights, and the texture is sampled bilinearly with texel centres at
//! `((i + 0.5) / width, (j + 0.5) / height)`: a pixel centre whose uv is a texel centre gets
//! that texel exactly. Texels are converted from straight to premultiplied alpha *before*
//! filtering, so the colour of a transparent texel never bleeds into its neighbours (no
//! dark fringes).
//!
//! ## Lines and discs
//!
//! [`Canvas::draw_line`], [`Canvas::draw_wireframe`] and [`Canvas::draw_disc`] are
//! anti-aliased by distance: a pixel's coverage is `clamp(r + 0.5 - d, 0, 1)` for the
//! distance `d` from its centre to the segment (a capsule) or the disc's centre, with `r`
//! half the width or the radius, scaled by `min(2r, 1)` for shapes thinner than a pixel (a
//! line narrower than one, a disc of radius under 0.5; a disc of radius 0 draws nothing).
//! A wireframe takes the largest coverage of all its edges per pixel and blends its colour
//! once, so a translucent wireframe stays even where edges meet.
//!
//! ## Heat maps
//!
//! [`Canvas::draw_heat_mesh`] interpolates a per-vertex scalar in `0..1` over each triangle
//! and colours it with [`heat_color`]'s ramp: dark blue `(0, 0, 128)` at 0, red
//! `(255, 0, 0)` at 0.5, yellow `(255, 255, 0)` at 1, linear in between.
//!
//! ## Errors
//!
//! Every draw call validates all of its input first (lengths, index ranges, finite
//! numbers) and returns a [`RenderError`] with the canvas unchanged; nothing panics.
//!
//! ```
//! use sprite_rig::render::{scale_positions, Canvas};
//! use sprite_rig::RgbaImage;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // A 2x2 texture: red, green / blue, half-transparent white.
//! let texture = RgbaImage::from_rgba(
//!     2,
//!     2,
//!     vec![255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128],
//! )?;
//! // The texture as a quad of two triangles in image pixels, drawn 8x larger at (4, 4).
//! let quad = [0.0, 0.0, 2.0, 0.0, 2.0, 2.0, 0.0, 2.0];
//! let uvs = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0];
//! let triangles = [0, 1, 2, 0, 2, 3];
//! let positions = scale_positions(&quad, 8.0, [4.0, 4.0]);
//!
//! let mut canvas = Canvas::new(24, 24)?;
//! canvas.draw_textured_mesh(&texture, &positions, &uvs, &triangles)?;
//! canvas.draw_wireframe(&positions, &triangles, 1.0, [0, 0, 0, 255])?;
//! assert_eq!(canvas.pixel(5, 7), Some([255, 0, 0, 255])); // the red texel
//! assert_eq!(canvas.pixel(12, 3), Some([0, 0, 0, 128])); // half of the top edge's line
//! assert_eq!(canvas.pixel(0, 0), Some([0, 0, 0, 0])); // untouched
//!
//! // Bad input is a typed error and changes nothing.
//! assert!(canvas.draw_wireframe(&positions, &[0, 1, 9], 1.0, [0; 4]).is_err());
//!
//! let png = canvas.to_png()?;
//! assert_eq!(RgbaImage::from_png(&png)?, canvas.into_image());
//! # Ok(())
//! # }
//! ```

use crate::limits::{self, LimitError};
use crate::mask::RgbaImage;
use std::fmt;

/// Why a canvas could not be made, a draw call was refused or a PNG not written. A refused
/// draw call leaves the canvas unchanged.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RenderError {
    /// Canvas width or height is zero.
    ZeroSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// The canvas is larger than a documented limit.
    Limit(LimitError),
    /// A flat array's length is not a multiple of the numbers per element.
    NotMultiple {
        /// Which argument (`"positions"`, `"triangles"`, ...).
        what: &'static str,
        /// Its length.
        len: usize,
        /// The multiple it must be (2 for positions, 3 for triangles).
        multiple: usize,
    },
    /// A per-vertex array does not match the number of vertices.
    LengthMismatch {
        /// Which argument (`"uvs"`, `"values"`, ...).
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length the positions call for.
        expected: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// Which triangle (index into the triangle list, not into the flat array).
        triangle: usize,
        /// The offending vertex index.
        index: u32,
        /// How many vertices there are.
        vertices: usize,
    },
    /// A number is NaN or infinite.
    NotFinite {
        /// Which argument.
        what: &'static str,
        /// Index of the number in that argument.
        index: usize,
        /// The number.
        value: f32,
    },
    /// A scalar parameter (line width, radius, opacity) is out of its range.
    BadParameter {
        /// Which parameter.
        what: &'static str,
        /// The value given.
        value: f32,
        /// The range it must be in, in words.
        expected: &'static str,
    },
    /// PNG encoding failed.
    Png {
        /// What the encoder said.
        message: String,
    },
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::ZeroSize { width, height } => write!(
                f,
                "canvas size {width}x{height} is empty: width and height must be at least 1"
            ),
            RenderError::Limit(e) => write!(f, "canvas too large: {e}"),
            RenderError::NotMultiple {
                what,
                len,
                multiple,
            } => write!(
                f,
                "{what} has {len} numbers: expected a multiple of {multiple}"
            ),
            RenderError::LengthMismatch {
                what,
                len,
                expected,
            } => write!(
                f,
                "{what} has {len} numbers but the positions call for {expected}"
            ),
            RenderError::IndexOutOfRange {
                triangle,
                index,
                vertices,
            } => write!(
                f,
                "triangle {triangle} refers to vertex {index}, but there are only {vertices} vertices"
            ),
            RenderError::NotFinite { what, index, value } => write!(
                f,
                "{what}[{index}] is {value}: every number must be finite"
            ),
            RenderError::BadParameter {
                what,
                value,
                expected,
            } => write!(f, "{what} is {value}: expected {expected}"),
            RenderError::Png { message } => write!(f, "could not encode the PNG: {message}"),
        }
    }
}

impl std::error::Error for RenderError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RenderError::Limit(e) => Some(e),
            _ => None,
        }
    }
}

impl From<LimitError> for RenderError {
    fn from(e: LimitError) -> Self {
        RenderError::Limit(e)
    }
}

/// Encodes a straight-alpha RGBA8 image as an 8-bit RGBA PNG: signature, `IHDR`, the
/// pixels in `IDAT` chunks (each row with the filter whose bytes have the smallest sum of
/// absolute values, zlib from `fdeflate`, the `png` crate's fast setting), `IEND`.
///
/// Written here rather than through the `png` crate's encoder, which links a second
/// deflate implementation (`flate2` + `miniz_oxide`) into the wasm for its other settings
/// (docs/SIZE.md). `png` decodes the output (tests/render.rs).
///
/// # Errors
/// [`RenderError::Png`] if the image is empty or its data does not fit a PNG (neither
/// happens for an image within the limits).
pub fn encode_png(image: &RgbaImage) -> Result<Vec<u8>, RenderError> {
    let fail = |message: &str| RenderError::Png {
        message: message.to_owned(),
    };
    let stride = usize::try_from(image.width())
        .ok()
        .and_then(|w| w.checked_mul(4))
        .filter(|&s| s > 0)
        .ok_or_else(|| fail("the image is empty"))?;
    let rgba = image.as_rgba();
    let mut filtered = Vec::with_capacity(rgba.len() + rgba.len() / stride);
    let zero_row = vec![0u8; stride];
    let mut prev: &[u8] = &zero_row;
    let (mut candidate, mut best) = (vec![0u8; stride], vec![0u8; stride]);
    for row in rgba.chunks_exact(stride) {
        let mut best_filter = (u8::MAX, u64::MAX);
        for filter in 0..5u8 {
            filter_row(filter, row, prev, &mut candidate);
            let cost = candidate
                .iter()
                .map(|&b| u64::from(i8::from_ne_bytes([b]).unsigned_abs()))
                .sum::<u64>();
            if cost < best_filter.1 {
                best_filter = (filter, cost);
                std::mem::swap(&mut best, &mut candidate);
            }
        }
        filtered.push(best_filter.0);
        filtered.extend_from_slice(&best);
        prev = row;
    }
    let io = |e: std::io::Error| fail(&e.to_string());
    let mut zlib = fdeflate::Compressor::new(Vec::with_capacity(filtered.len() / 4)).map_err(io)?;
    zlib.write_data(&filtered).map_err(io)?;
    let zlib = zlib.finish().map_err(io)?;

    let mut png = vec![0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    let mut header = Vec::with_capacity(13);
    header.extend_from_slice(&image.width().to_be_bytes());
    header.extend_from_slice(&image.height().to_be_bytes());
    // 8 bits, RGBA, deflate, adaptive filtering, no interlace.
    header.extend_from_slice(&[8, 6, 0, 0, 0]);
    png_chunk(&mut png, *b"IHDR", &header)?;
    for part in zlib.chunks(1 << 20) {
        png_chunk(&mut png, *b"IDAT", part)?;
    }
    png_chunk(&mut png, *b"IEND", &[])?;
    Ok(png)
}

/// Appends one PNG chunk: length, type, data, CRC-32 of type and data.
fn png_chunk(png: &mut Vec<u8>, kind: [u8; 4], data: &[u8]) -> Result<(), RenderError> {
    let length = u32::try_from(data.len()).map_err(|_| RenderError::Png {
        message: "a PNG chunk is over 4 GiB".to_owned(),
    })?;
    png.extend_from_slice(&length.to_be_bytes());
    png.extend_from_slice(&kind);
    png.extend_from_slice(data);
    let mut crc = crc32fast::Hasher::new();
    crc.update(&kind);
    crc.update(data);
    png.extend_from_slice(&crc.finalize().to_be_bytes());
    Ok(())
}

/// One row through PNG filter `filter` (0 none, 1 sub, 2 up, 3 average, 4 Paeth) at 4 bytes
/// per pixel; `prev` is the row above (zeros for the first), all three the same length.
///
/// The first pixel (no left neighbour: `a = c = 0`) is done apart, so each filter's loop over
/// the rest is a plain zip of slices that the compiler vectorizes.
fn filter_row(filter: u8, row: &[u8], prev: &[u8], out: &mut [u8]) {
    let first = 4.min(row.len()).min(prev.len()).min(out.len());
    let (out_first, out_rest) = out.split_at_mut(first);
    let (row_first, row_rest) = row.split_at(first);
    let (prev_first, prev_rest) = prev.split_at(first);
    // The left (`a`) and upper-left (`c`) bytes of `row_rest` / `prev_rest`.
    let left = row.get(..row_rest.len()).unwrap_or(&[]);
    let upper_left = prev.get(..prev_rest.len()).unwrap_or(&[]);
    for ((o, &x), &b) in out_first.iter_mut().zip(row_first).zip(prev_first) {
        *o = x.wrapping_sub(match filter {
            2 | 4 => b,
            3 => b / 2,
            _ => 0,
        });
    }
    let rest = out_rest.iter_mut().zip(row_rest).zip(prev_rest);
    match filter {
        1 => {
            for (((o, &x), _), &a) in rest.zip(left) {
                *o = x.wrapping_sub(a);
            }
        }
        2 => {
            for ((o, &x), &b) in rest {
                *o = x.wrapping_sub(b);
            }
        }
        3 => {
            for (((o, &x), &b), &a) in rest.zip(left) {
                *o = x.wrapping_sub(((u16::from(a) + u16::from(b)) / 2) as u8);
            }
        }
        4 => {
            for ((((o, &x), &b), &a), &c) in rest.zip(left).zip(upper_left) {
                *o = x.wrapping_sub(paeth(a, b, c));
            }
        }
        _ => {
            for ((o, &x), _) in rest {
                *o = x;
            }
        }
    }
}

/// The PNG Paeth predictor of a byte from its left `a`, upper `b` and upper-left `c` bytes
/// (branch-free, so loops over it vectorize).
#[inline]
fn paeth(a: u8, b: u8, c: u8) -> u8 {
    let (ia, ib, ic) = (i16::from(a), i16::from(b), i16::from(c));
    // |p - a|, |p - b|, |p - c| for p = a + b - c.
    let (pa, pb, pc) = ((ib - ic).abs(), (ia - ic).abs(), (ia + ib - 2 * ic).abs());
    let b_or_c = if pb <= pc { b } else { c };
    if pa <= pb && pa <= pc {
        a
    } else {
        b_or_c
    }
}

/// Maps flat `[x0, y0, x1, y1, ...]` positions to `[x * scale + offset[0], y * scale +
/// offset[1], ...]`: image pixels to canvas pixels. A trailing odd number is treated as an x.
#[must_use]
pub fn scale_positions(positions: &[f32], scale: f32, offset: [f32; 2]) -> Vec<f32> {
    let [ox, oy] = offset;
    positions
        .iter()
        .enumerate()
        .map(|(i, &p)| p * scale + if i % 2 == 0 { ox } else { oy })
        .collect()
}

/// The heat-map ramp as RGBA8 (alpha 255): dark blue `(0, 0, 128)` at 0, red `(255, 0, 0)`
/// at 0.5, yellow `(255, 255, 0)` at 1, linear in between. Values outside `0..1` are clamped;
/// NaN is treated as 0.
#[must_use]
pub fn heat_color(value: f32) -> [u8; 4] {
    let [r, g, b] = heat_rgb(value);
    [to_byte(r), to_byte(g), to_byte(b), 255]
}

/// [`heat_color`] as straight RGB in `0..1`.
fn heat_rgb(value: f32) -> [f32; 3] {
    let v = if value >= 0.0 { value.min(1.0) } else { 0.0 };
    if v <= 0.5 {
        let t = v * 2.0;
        [t, 0.0, (1.0 - t) * (128.0 / 255.0)]
    } else {
        [1.0, (v - 0.5) * 2.0, 0.0]
    }
}

fn to_byte(c: f32) -> u8 {
    // In 0..=255 after the clamp (NaN becomes 0), so the cast is exact.
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Straight RGBA8 to premultiplied `f32` in `0..1`.
fn premultiply(color: [u8; 4]) -> [f32; 4] {
    let [r, g, b, a] = color.map(|c| f32::from(c) / 255.0);
    [r * a, g * a, b * a, a]
}

/// Premultiplied `f32` to straight RGBA8.
fn unpremultiply(p: [f32; 4]) -> [u8; 4] {
    let [r, g, b, a] = p;
    let alpha = to_byte(a);
    if alpha == 0 {
        return [0; 4];
    }
    let straight = |c: f32| to_byte(c / a);
    [straight(r), straight(g), straight(b), alpha]
}

/// Source-over blending of premultiplied colours.
fn blend(dst: &mut [f32; 4], src: [f32; 4]) {
    let keep = 1.0 - src[3];
    for (d, s) in dst.iter_mut().zip(src) {
        *d = s + *d * keep;
    }
}

fn scaled(color: [f32; 4], k: f32) -> [f32; 4] {
    color.map(|c| c * k)
}

// ---------------------------------------------------------------------------------------
// Validation

fn check_finite(what: &'static str, data: &[f32]) -> Result<(), RenderError> {
    match data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(RenderError::NotFinite { what, index, value }),
        None => Ok(()),
    }
}

/// Checks flat positions and returns the number of vertices.
fn check_positions(positions: &[f32]) -> Result<usize, RenderError> {
    if !positions.len().is_multiple_of(2) {
        return Err(RenderError::NotMultiple {
            what: "positions",
            len: positions.len(),
            multiple: 2,
        });
    }
    check_finite("positions", positions)?;
    Ok(positions.len() / 2)
}

fn check_triangles(triangles: &[u32], vertices: usize) -> Result<(), RenderError> {
    if !triangles.len().is_multiple_of(3) {
        return Err(RenderError::NotMultiple {
            what: "triangles",
            len: triangles.len(),
            multiple: 3,
        });
    }
    for (i, &index) in triangles.iter().enumerate() {
        if usize::try_from(index).map_or(true, |k| k >= vertices) {
            return Err(RenderError::IndexOutOfRange {
                triangle: i / 3,
                index,
                vertices,
            });
        }
    }
    Ok(())
}

/// Checks a per-vertex array of `per_vertex` finite numbers per vertex.
fn check_per_vertex(
    what: &'static str,
    data: &[f32],
    per_vertex: usize,
    vertices: usize,
) -> Result<(), RenderError> {
    let expected = vertices.saturating_mul(per_vertex);
    if data.len() != expected {
        return Err(RenderError::LengthMismatch {
            what,
            len: data.len(),
            expected,
        });
    }
    check_finite(what, data)
}

fn check_point(what: &'static str, p: [f32; 2]) -> Result<(), RenderError> {
    check_finite(what, &p)
}

/// Checks a line width or radius: finite and at least 0.
fn check_size(what: &'static str, value: f32) -> Result<(), RenderError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(RenderError::BadParameter {
            what,
            value,
            expected: "a finite number of pixels, at least 0",
        })
    }
}

// ---------------------------------------------------------------------------------------
// Geometry

type Point = [f64; 2];

/// Vertex `i` of flat positions (or uvs), widened to `f64`.
fn point(flat: &[f32], i: u32) -> Option<Point> {
    let k = usize::try_from(i).ok()?.checked_mul(2)?;
    Some([f64::from(*flat.get(k)?), f64::from(*flat.get(k + 1)?)])
}

/// Twice the signed area of `a, b, c`, with an exact sign (positive when `c` is to the left
/// of `a -> b` with y up, that is to the right on screen with y down).
fn orient(a: Point, b: Point, c: Point) -> f64 {
    let coord = |p: Point| robust::Coord { x: p[0], y: p[1] };
    robust::orient2d(coord(a), coord(b), coord(c))
}

/// Whether the edge `start -> end` of a triangle with positive [`orient`] is a top or left
/// edge. The inside of such a triangle is where `orient(start, end, p) > 0`: to the right of
/// the edge on screen for `end.y < start.y` (a left edge) and below it for a horizontal edge
/// with `end.x > start.x` (a top edge).
fn is_top_left(start: Point, end: Point) -> bool {
    end[1] < start[1] || (end[1] == start[1] && end[0] > start[0])
}

/// Pixels whose centres lie in `[min, max]` along one axis, clamped to `0..size`, as a
/// half-open range (empty when `hi <= lo`).
fn pixel_span(min: f64, max: f64, size: u32) -> (u32, u32) {
    let size_f = f64::from(size);
    let lo = (min - 0.5).ceil().clamp(0.0, size_f);
    let hi = ((max - 0.5).floor() + 1.0).clamp(0.0, size_f);
    // Both are whole numbers in 0..=size after the clamps, so the casts are exact.
    (lo as u32, hi as u32)
}

/// A rectangle of pixels, half-open.
#[derive(Debug, Clone, Copy)]
struct Span {
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
}

impl Span {
    /// The pixels whose centres lie in `[min, max]`, clamped to a `width x height` canvas.
    fn around(min: Point, max: Point, width: u32, height: u32) -> Self {
        let (x0, x1) = pixel_span(min[0], max[0], width);
        let (y0, y1) = pixel_span(min[1], max[1], height);
        Self { x0, x1, y0, y1 }
    }

    fn is_empty(&self) -> bool {
        self.x1 <= self.x0 || self.y1 <= self.y0
    }

    fn width(&self) -> usize {
        self.x1.saturating_sub(self.x0) as usize
    }

    fn height(&self) -> usize {
        self.y1.saturating_sub(self.y0) as usize
    }

    /// Clamps `other` to this span.
    fn clip(&self, other: Span) -> Span {
        Span {
            x0: other.x0.max(self.x0),
            x1: other.x1.min(self.x1),
            y0: other.y0.max(self.y0),
            y1: other.y1.min(self.y1),
        }
    }
}

fn centre(x: u32, y: u32) -> Point {
    [f64::from(x) + 0.5, f64::from(y) + 0.5]
}

/// Calls `visit(x, y, weights)` for every pixel of a `width x height` canvas whose centre the
/// triangle covers under the top-left rule, with the barycentric weights of the centre in the
/// order of `tri` (summing to 1).
fn rasterize(width: u32, height: u32, tri: [Point; 3], mut visit: impl FnMut(u32, u32, [f64; 3])) {
    let area = orient(tri[0], tri[1], tri[2]);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    // Positive orientation; `order[k]` is the original index of the k-th vertex.
    let order = if area > 0.0 { [0, 1, 2] } else { [0, 2, 1] };
    let [a, b, c] = order.map(|i| tri[i]);
    // The edge opposite each vertex: its function is that vertex's barycentric weight.
    let edges = [(b, c), (c, a), (a, b)];
    let top_left = edges.map(|(s, e)| is_top_left(s, e));
    let min = [a[0].min(b[0]).min(c[0]), a[1].min(b[1]).min(c[1])];
    let max = [a[0].max(b[0]).max(c[0]), a[1].max(b[1]).max(c[1])];
    let span = Span::around(min, max, width, height);
    for y in span.y0..span.y1 {
        for x in span.x0..span.x1 {
            let p = centre(x, y);
            let w = edges.map(|(s, e)| orient(s, e, p));
            let inside = w
                .iter()
                .zip(top_left)
                .all(|(&wk, tl)| wk > 0.0 || (wk == 0.0 && tl));
            if !inside {
                continue;
            }
            let sum: f64 = w.iter().sum();
            if !(sum > 0.0 && sum.is_finite()) {
                continue;
            }
            let mut weights = [0.0; 3];
            for (&slot, wk) in order.iter().zip(w) {
                if let Some(out) = weights.get_mut(slot) {
                    *out = wk / sum;
                }
            }
            visit(x, y, weights);
        }
    }
}

fn interpolate(weights: [f64; 3], values: [f64; 3]) -> f64 {
    weights.iter().zip(values).map(|(w, v)| w * v).sum()
}

/// Bilinear sample of `texture` at `(u, v)` as premultiplied `f32`, texel centres at
/// `(i + 0.5) / width`, edge texels repeated outside `0..1`.
fn sample(texture: &RgbaImage, u: f64, v: f64) -> [f32; 4] {
    let (w, h) = (texture.width(), texture.height());
    let axis = |t: f64, size: u32| -> (u32, u32, f32) {
        let size_f = f64::from(size);
        let t = (t * size_f - 0.5).clamp(-1.0, size_f);
        let floor = t.floor();
        let frac = (t - floor) as f32;
        let last = size.saturating_sub(1);
        // `floor` is a whole number in -1..=size, so the casts are exact.
        let i0 = floor.max(0.0) as u32;
        let i1 = (floor + 1.0).max(0.0) as u32;
        (i0.min(last), i1.min(last), frac)
    };
    let (x0, x1, fx) = axis(u, w);
    let (y0, y1, fy) = axis(v, h);
    let rgba = texture.as_rgba();
    let texel = |x: u32, y: u32| -> [f32; 4] {
        let i = (y as usize * w as usize + x as usize) * 4;
        match rgba.get(i..i + 4) {
            Some(&[r, g, b, a]) => premultiply([r, g, b, a]),
            _ => [0.0; 4],
        }
    };
    let lerp = |p: [f32; 4], q: [f32; 4], t: f32| -> [f32; 4] {
        let mut out = p;
        for (o, (a, b)) in out.iter_mut().zip(p.iter().zip(q)) {
            *o = a + (b - a) * t;
        }
        out
    };
    let top = lerp(texel(x0, y0), texel(x1, y0), fx);
    let bottom = lerp(texel(x0, y1), texel(x1, y1), fx);
    lerp(top, bottom, fy)
}

/// Distance from `p` to the segment `a..b`.
fn segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1]];
    d[0].hypot(d[1])
}

/// Coverage of a pixel whose centre is `d` from a shape of half-width `r` (capsule or disc).
fn coverage(d: f64, r: f64) -> f32 {
    let edge = (r + 0.5 - d).clamp(0.0, 1.0);
    let thin = (2.0 * r).min(1.0);
    (edge * thin) as f32
}

/// Calls `visit(x, y, coverage)` for the pixels of `within` the line `a..b` of half-width
/// `r` touches.
fn line_pixels(a: Point, b: Point, r: f64, within: Span, mut visit: impl FnMut(u32, u32, f32)) {
    let reach = r + 1.0;
    let min = [a[0].min(b[0]) - reach, a[1].min(b[1]) - reach];
    let max = [a[0].max(b[0]) + reach, a[1].max(b[1]) + reach];
    let span = within.clip(Span::around(min, max, within.x1, within.y1));
    for y in span.y0..span.y1 {
        for x in span.x0..span.x1 {
            let c = coverage(segment_distance(centre(x, y), a, b), r);
            if c > 0.0 {
                visit(x, y, c);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Canvas

/// A picture being drawn: premultiplied RGBA as `f32` in `0..1` per channel, row-major from
/// the top-left pixel (16 bytes per pixel, so blending many layers loses no precision). See
/// the [module docs](self) for coordinates, the fill rule, sampling and blending.
#[derive(Clone, PartialEq)]
pub struct Canvas {
    width: u32,
    height: u32,
    pixels: Vec<[f32; 4]>,
}

impl fmt::Debug for Canvas {
    /// A short summary instead of every pixel.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Canvas")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

impl Canvas {
    /// A transparent canvas.
    ///
    /// # Errors
    /// [`RenderError::ZeroSize`] or [`RenderError::Limit`] (the image limits of
    /// [`crate::limits`]).
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        Self::filled(width, height, [0; 4])
    }

    /// A canvas filled with one straight-alpha RGBA8 colour.
    ///
    /// # Errors
    /// As [`Canvas::new`].
    pub fn filled(width: u32, height: u32, color: [u8; 4]) -> Result<Self, RenderError> {
        if width == 0 || height == 0 {
            return Err(RenderError::ZeroSize { width, height });
        }
        limits::check_image_size(width, height)?;
        let pixels = vec![premultiply(color); width as usize * height as usize];
        Ok(Self {
            width,
            height,
            pixels,
        })
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Pixel `(x, y)` as straight-alpha RGBA8, `None` outside the canvas.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = y as usize * self.width as usize + x as usize;
        self.pixels.get(i).map(|&p| unpremultiply(p))
    }

    /// The picture as a straight-alpha RGBA8 image.
    #[must_use]
    pub fn to_image(&self) -> RgbaImage {
        let rgba = self.pixels.iter().flat_map(|&p| unpremultiply(p)).collect();
        // The size was validated by `filled` and the buffer has one pixel per position.
        RgbaImage::from_validated_rgba(self.width, self.height, rgba)
    }

    /// Consumes the canvas and returns the picture as a straight-alpha RGBA8 image.
    #[must_use]
    pub fn into_image(self) -> RgbaImage {
        self.to_image()
    }

    /// The picture as an 8-bit RGBA PNG (see [`encode_png`]).
    ///
    /// # Errors
    /// [`RenderError::Png`] if the encoder fails.
    pub fn to_png(&self) -> Result<Vec<u8>, RenderError> {
        encode_png(&self.to_image())
    }

    fn full_span(&self) -> Span {
        Span {
            x0: 0,
            x1: self.width,
            y0: 0,
            y1: self.height,
        }
    }

    fn blend_at(&mut self, x: u32, y: u32, src: [f32; 4]) {
        let i = y as usize * self.width as usize + x as usize;
        if let Some(dst) = self.pixels.get_mut(i) {
            blend(dst, src);
        }
    }

    /// Draws a textured triangle mesh: each triangle filled with `texture` sampled at its
    /// interpolated uvs and blended over the canvas.
    ///
    /// `positions` are flat `[x0, y0, ...]` in canvas pixels, `uvs` flat `[u0, v0, ...]` in
    /// `0..1` of the texture (one pair per vertex), `triangles` flat vertex indices.
    ///
    /// # Errors
    /// [`RenderError::NotMultiple`] (odd positions, triangles not in threes),
    /// [`RenderError::LengthMismatch`] (uvs), [`RenderError::IndexOutOfRange`],
    /// [`RenderError::NotFinite`]. The canvas is then unchanged.
    pub fn draw_textured_mesh(
        &mut self,
        texture: &RgbaImage,
        positions: &[f32],
        uvs: &[f32],
        triangles: &[u32],
    ) -> Result<(), RenderError> {
        let vertices = check_positions(positions)?;
        check_per_vertex("uvs", uvs, 2, vertices)?;
        check_triangles(triangles, vertices)?;
        let (width, height) = (self.width, self.height);
        for t in triangles.chunks_exact(3) {
            let (Some(tri), Some(tex)) = (triangle(positions, t), triangle(uvs, t)) else {
                continue;
            };
            rasterize(width, height, tri, |x, y, w| {
                let u = interpolate(w, tex.map(|p| p[0]));
                let v = interpolate(w, tex.map(|p| p[1]));
                self.blend_at(x, y, sample(texture, u, v));
            });
        }
        Ok(())
    }

    /// Draws a heat map: a per-vertex scalar in `0..1` interpolated over each triangle and
    /// coloured with [`heat_color`]'s ramp, blended with `opacity`.
    ///
    /// With `mask = Some((texture, uvs))` the alpha is also multiplied by the texture's
    /// alpha (sampled bilinearly at the interpolated uvs), so the heat map follows the
    /// sprite's silhouette and stays transparent where the sprite is. Values outside `0..1`
    /// are clamped.
    ///
    /// # Errors
    /// As [`Canvas::draw_textured_mesh`] for `positions`, `triangles`, `values` (one per
    /// vertex) and the mask's uvs; [`RenderError::BadParameter`] for an opacity that is not
    /// a number from 0 to 1. The canvas is then unchanged.
    pub fn draw_heat_mesh(
        &mut self,
        positions: &[f32],
        triangles: &[u32],
        values: &[f32],
        opacity: f32,
        mask: Option<(&RgbaImage, &[f32])>,
    ) -> Result<(), RenderError> {
        let vertices = check_positions(positions)?;
        check_triangles(triangles, vertices)?;
        check_per_vertex("values", values, 1, vertices)?;
        if !(0.0..=1.0).contains(&opacity) {
            return Err(RenderError::BadParameter {
                what: "opacity",
                value: opacity,
                expected: "a number from 0 to 1",
            });
        }
        if let Some((_, uvs)) = mask {
            check_per_vertex("uvs", uvs, 2, vertices)?;
        }
        let (width, height) = (self.width, self.height);
        for t in triangles.chunks_exact(3) {
            let Some(tri) = triangle(positions, t) else {
                continue;
            };
            let Some(vals) = triangle_values(values, t) else {
                continue;
            };
            let masked = match mask {
                Some((texture, uvs)) => match triangle(uvs, t) {
                    Some(tex) => Some((texture, tex)),
                    None => continue,
                },
                None => None,
            };
            rasterize(width, height, tri, |x, y, w| {
                let mut alpha = opacity;
                if let Some((texture, tex)) = masked {
                    let u = interpolate(w, tex.map(|p| p[0]));
                    let v = interpolate(w, tex.map(|p| p[1]));
                    alpha *= sample(texture, u, v)[3];
                }
                if alpha <= 0.0 {
                    return;
                }
                let [r, g, b] = heat_rgb(interpolate(w, vals) as f32);
                self.blend_at(x, y, [r * alpha, g * alpha, b * alpha, alpha]);
            });
        }
        Ok(())
    }

    /// Draws an anti-aliased line from `a` to `b`, `width` pixels wide with round caps (a
    /// capsule), in a straight-alpha RGBA8 colour.
    ///
    /// # Errors
    /// [`RenderError::NotFinite`] for a non-finite end point, [`RenderError::BadParameter`]
    /// for a width that is negative or not finite. The canvas is then unchanged.
    pub fn draw_line(
        &mut self,
        a: [f32; 2],
        b: [f32; 2],
        width: f32,
        color: [u8; 4],
    ) -> Result<(), RenderError> {
        check_point("line start", a)?;
        check_point("line end", b)?;
        check_size("line width", width)?;
        let src = premultiply(color);
        let r = f64::from(width) / 2.0;
        let (a, b) = (a.map(f64::from), b.map(f64::from));
        let full = self.full_span();
        line_pixels(a, b, r, full, |x, y, c| self.blend_at(x, y, scaled(src, c)));
        Ok(())
    }

    /// Draws every edge of a triangle mesh once as an anti-aliased line `width` pixels wide.
    /// Per pixel the largest coverage of any edge is blended, once, so translucent colours
    /// stay even where edges meet.
    ///
    /// # Errors
    /// As [`Canvas::draw_textured_mesh`] for `positions` and `triangles`;
    /// [`RenderError::BadParameter`] for a bad width. The canvas is then unchanged.
    pub fn draw_wireframe(
        &mut self,
        positions: &[f32],
        triangles: &[u32],
        width: f32,
        color: [u8; 4],
    ) -> Result<(), RenderError> {
        let vertices = check_positions(positions)?;
        check_triangles(triangles, vertices)?;
        check_size("line width", width)?;
        // Each edge packed as `low << 32 | high`: sorting the keys sorts the pairs.
        let mut keys: Vec<u64> = triangles
            .chunks_exact(3)
            .filter_map(|t| match *t {
                [a, b, c] => Some([(a, b), (b, c), (c, a)]),
                _ => None,
            })
            .flatten()
            .map(|(a, b)| (u64::from(a.min(b)) << 32) | u64::from(a.max(b)))
            .collect();
        crate::sort::sort_u64(&mut keys);
        keys.dedup();
        let edges: Vec<(u32, u32)> = keys.iter().map(|&k| ((k >> 32) as u32, k as u32)).collect();
        if edges.is_empty() {
            return Ok(());
        }
        let r = f64::from(width) / 2.0;
        // The coverage buffer spans the mesh's bounding box (plus the line width) only.
        let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &(a, b) in &edges {
            for p in [point(positions, a), point(positions, b)]
                .into_iter()
                .flatten()
            {
                min = [min[0].min(p[0]), min[1].min(p[1])];
                max = [max[0].max(p[0]), max[1].max(p[1])];
            }
        }
        let reach = r + 1.0;
        let span = Span::around(
            [min[0] - reach, min[1] - reach],
            [max[0] + reach, max[1] + reach],
            self.width,
            self.height,
        );
        if span.is_empty() {
            return Ok(());
        }
        let stride = span.width();
        let mut cover = vec![0.0f32; stride * span.height()];
        for &(a, b) in &edges {
            let (Some(pa), Some(pb)) = (point(positions, a), point(positions, b)) else {
                continue;
            };
            line_pixels(pa, pb, r, span, |x, y, c| {
                let i = (y - span.y0) as usize * stride + (x - span.x0) as usize;
                if let Some(k) = cover.get_mut(i) {
                    *k = k.max(c);
                }
            });
        }
        let src = premultiply(color);
        for (i, &c) in cover.iter().enumerate() {
            if c > 0.0 {
                // `i / stride < span.height()` and `i % stride < stride`: both fit in u32.
                let x = span.x0 + (i % stride) as u32;
                let y = span.y0 + (i / stride) as u32;
                self.blend_at(x, y, scaled(src, c));
            }
        }
        Ok(())
    }

    /// Draws an anti-aliased filled disc in a straight-alpha RGBA8 colour.
    ///
    /// # Errors
    /// [`RenderError::NotFinite`] for a non-finite centre, [`RenderError::BadParameter`]
    /// for a radius that is negative or not finite. The canvas is then unchanged.
    pub fn draw_disc(
        &mut self,
        centre: [f32; 2],
        radius: f32,
        color: [u8; 4],
    ) -> Result<(), RenderError> {
        check_point("disc centre", centre)?;
        check_size("disc radius", radius)?;
        let c = centre.map(f64::from);
        let r = f64::from(radius);
        let src = premultiply(color);
        let full = self.full_span();
        line_pixels(c, c, r, full, |x, y, k| self.blend_at(x, y, scaled(src, k)));
        Ok(())
    }
}

/// The three vertices of triangle `t` from flat pairs.
fn triangle(flat: &[f32], t: &[u32]) -> Option<[Point; 3]> {
    match *t {
        [a, b, c] => Some([point(flat, a)?, point(flat, b)?, point(flat, c)?]),
        _ => None,
    }
}

/// The three per-vertex scalars of triangle `t`.
fn triangle_values(values: &[f32], t: &[u32]) -> Option<[f64; 3]> {
    let get = |i: u32| -> Option<f64> {
        let k = usize::try_from(i).ok()?;
        values.get(k).map(|&v| f64::from(v))
    };
    match *t {
        [a, b, c] => Some([get(a)?, get(b)?, get(c)?]),
        _ => None,
    }
}
