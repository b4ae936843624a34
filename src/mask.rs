//! Stage 1: an RGBA image and its alpha mask.
//!
//! [`RgbaImage`] is a validated, straight-alpha RGBA8 buffer (from raw bytes or a PNG).
//! [`Mask`] keeps the image's alpha channel and a threshold: a pixel is *opaque* when
//! its alpha is at or above the threshold. Later stages trace the mask's outline at
//! sub-pixel precision from the alpha values, so the mask keeps them rather than bits.
//!
//! Coordinates are image pixels: x to the right, y down, origin at the top-left corner
//! of the image; pixel `(x, y)` covers the square `[x, x+1) x [y, y+1)` and its centre is
//! `(x + 0.5, y + 0.5)`.
//!
//! ## Corner contacts
//!
//! Where two opaque pixels touch only at a corner (the other two pixels at that corner
//! being transparent), one rule, used by every stage, says whether they are connected:
//! **they are, unless both are corners of solid areas**, that is unless each has both of
//! its side neighbours away from that corner opaque. Two bodies that meet at a point (two
//! legs, a foot on its shadow, squares of a coarse checkerboard) are then separate pieces,
//! and the two transparent pixels at the corner are connected instead; a one-pixel
//! diagonal or stair-step stroke, a stroke ending at a body's corner, a one-pixel
//! checkerboard stay one piece. The outline's islands and holes, the mesh, the distance
//! fields (and so the weights) and auto-bones all follow it, so that a bone never reaches
//! across a contact the mesh has cut, and the mesh never welds what the weights keep apart.
//!
//! ```text
//!  # # . .    A and B touch only at a corner. A's left and upper neighbours and B's
//!  # A . .    right and lower ones are opaque: both are solid corners, so A and B are
//!  . . B #    not connected (and the two transparent pixels at that corner are). With
//!  . . # #    any one of those four neighbours transparent, A and B are connected.
//! ```

use crate::limits::{self, LimitError};
use std::fmt;

/// Alpha threshold used when none is given: opaque means alpha >= 128 of 255.
pub const DEFAULT_THRESHOLD: u8 = 128;

/// Why an image or mask could not be made. Nothing was allocated for the pixels.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum MaskError {
    /// Width or height is zero.
    ZeroSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// The image is larger than a documented limit.
    Limit(LimitError),
    /// The buffer is not `4 * width * height` bytes (or `width * height` for alpha).
    BufferLength {
        /// Bytes the size calls for.
        expected: u64,
        /// Bytes given.
        actual: u64,
    },
    /// The threshold is 0, which would make fully transparent pixels opaque.
    BadThreshold,
    /// The bytes are not a PNG sprite-rig can decode.
    Png {
        /// What the decoder said.
        message: String,
    },
}

impl fmt::Display for MaskError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MaskError::ZeroSize { width, height } => {
                write!(
                    f,
                    "image size {width}x{height} is empty: width and height must be at least 1"
                )
            }
            MaskError::Limit(e) => write!(f, "image too large: {e}"),
            MaskError::BufferLength { expected, actual } => write!(
                f,
                "buffer length {actual} does not match the image size: expected {expected} bytes"
            ),
            MaskError::BadThreshold => {
                write!(f, "alpha threshold must be between 1 and 255, got 0")
            }
            MaskError::Png { message } => write!(f, "not a readable PNG: {message}"),
        }
    }
}

impl std::error::Error for MaskError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            MaskError::Limit(e) => Some(e),
            _ => None,
        }
    }
}

impl From<LimitError> for MaskError {
    fn from(e: LimitError) -> Self {
        MaskError::Limit(e)
    }
}

/// Checks a size is non-empty and within the limits, and returns the pixel count.
fn checked_pixels(width: u32, height: u32) -> Result<u64, MaskError> {
    if width == 0 || height == 0 {
        return Err(MaskError::ZeroSize { width, height });
    }
    limits::check_image_size(width, height)?;
    Ok(u64::from(width) * u64::from(height))
}

fn check_len(expected: u64, actual: usize) -> Result<(), MaskError> {
    let actual = actual as u64;
    if expected != actual {
        return Err(MaskError::BufferLength { expected, actual });
    }
    Ok(())
}

/// A rectangle of whole pixels, in image pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PixelRect {
    /// Left column (inclusive).
    pub x: u32,
    /// Top row (inclusive).
    pub y: u32,
    /// Number of columns, at least 1.
    pub width: u32,
    /// Number of rows, at least 1.
    pub height: u32,
}

/// A straight (not premultiplied) RGBA8 image, row-major from the top-left pixel.
#[derive(Clone, PartialEq, Eq)]
pub struct RgbaImage {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl RgbaImage {
    /// Wraps an RGBA8 buffer of `4 * width * height` bytes.
    ///
    /// # Errors
    /// [`MaskError::ZeroSize`], [`MaskError::Limit`] or [`MaskError::BufferLength`].
    pub fn from_rgba(width: u32, height: u32, rgba: Vec<u8>) -> Result<Self, MaskError> {
        let pixels = checked_pixels(width, height)?;
        check_len(pixels * 4, rgba.len())?;
        Ok(Self {
            width,
            height,
            rgba,
        })
    }

    /// Wraps a buffer whose size the caller has already validated (for the render stage,
    /// whose canvases are checked when made): `width` and `height` within the limits and
    /// non-zero, `rgba.len() == 4 * width * height`.
    pub(crate) fn from_validated_rgba(width: u32, height: u32, rgba: Vec<u8>) -> Self {
        Self {
            width,
            height,
            rgba,
        }
    }

    /// Decodes a PNG (any bit depth or colour type) into RGBA8.
    ///
    /// The size is read from the PNG header and checked against the limits before
    /// anything is decoded, so a header that claims 100000x100000 pixels is refused at
    /// once whatever follows it, and so is one whose image data is too short to hold its
    /// pixels (under 1/1032 of them, deflate's largest expansion), before the decoder
    /// allocates them. The decoder may use 12 bytes per pixel plus 1 MiB. Text
    /// chunks (`tEXt`, `zTXt`, `iTXt`) and ICC profiles (`iCCP`) are skipped unread, so
    /// metadata of any size neither counts against that nor changes the pixels (no colour
    /// management is done).
    ///
    /// # Errors
    /// [`MaskError::Png`] for bytes that are not a complete PNG, or the size errors of
    /// [`RgbaImage::from_rgba`].
    pub fn from_png(bytes: &[u8]) -> Result<Self, MaskError> {
        let (width, height) = png_header_size(bytes)?;
        let pixels = checked_pixels(width, height)?;
        check_chunks(bytes, width, height)?;
        // Room for a 16-bit RGBA decode of the largest image plus the RGBA8 copy.
        let max_bytes = usize::try_from(pixels.saturating_mul(8 + 4).saturating_add(1 << 20))
            .unwrap_or(usize::MAX);
        let mut decoder = png::Decoder::new_with_limits(
            std::io::Cursor::new(bytes),
            png::Limits { bytes: max_bytes },
        );
        // Metadata the pixels do not need: `png` would otherwise charge these chunks
        // against the limit above, refusing a small sprite with a large comment or profile.
        decoder.set_ignore_text_chunk(true);
        decoder.set_ignore_iccp_chunk(true);
        // Palettes, tRNS and bit depths under 8 expand to 8-bit gray/RGB(A); 16-bit stays
        // 16-bit and is rounded below as the `image` crate does.
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().map_err(png_error)?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| png_message("decoded image does not fit in memory"))?;
        let mut decoded = vec![0u8; size];
        let frame = reader.next_frame(&mut decoded).map_err(png_error)?;
        if (frame.width, frame.height) != (width, height) {
            return Err(png_message(&format!(
                "decoded size {}x{} differs from the header's {width}x{height}",
                frame.width, frame.height
            )));
        }
        let samples = decoded.get(..frame.buffer_size()).unwrap_or(&decoded);
        let rgba = to_rgba8(samples, frame.color_type, frame.bit_depth)
            .ok_or_else(|| png_message("unsupported PNG colour type or bit depth"))?;
        check_len(pixels * 4, rgba.len())?;
        Ok(Self {
            width,
            height,
            rgba,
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

    /// The RGBA8 bytes, row-major from the top-left pixel.
    #[must_use]
    pub fn as_rgba(&self) -> &[u8] {
        &self.rgba
    }

    /// Consumes the image and returns its RGBA8 bytes.
    #[must_use]
    pub fn into_rgba(self) -> Vec<u8> {
        self.rgba
    }

    /// The alpha channel, one byte per pixel.
    #[must_use]
    pub fn alpha_channel(&self) -> Vec<u8> {
        self.rgba.chunks_exact(4).map(|p| p[3]).collect()
    }
}

impl fmt::Debug for RgbaImage {
    /// A short summary instead of every byte.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RgbaImage")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

fn png_error(e: png::DecodingError) -> MaskError {
    png_message(&chunk_names(&e.to_string()))
}

/// `png` names chunks in its messages by their `Debug` form, `ChunkType { type: IHDR,
/// critical: true, private: false, reserved: false, safecopy: false }`: shown as `IHDR`.
/// Searched byte by byte: `str::find` with a string pattern links core's two-way searcher,
/// 2 KB of gzipped wasm for an error message.
fn chunk_names(message: &str) -> String {
    const START: &[u8] = b"ChunkType { type: ";
    let find = |hay: &[u8], needle: &[u8]| hay.windows(needle.len()).position(|w| w == needle);
    let bytes = message.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut rest = bytes;
    while let Some(at) = find(rest, START) {
        out.extend_from_slice(&rest[..at]);
        let after = &rest[at + START.len()..];
        let Some(end) = find(after, b" }") else {
            out.extend_from_slice(&rest[at..]);
            rest = &[];
            break;
        };
        let inner = &after[..end];
        let name_end = inner.iter().position(|&b| b == b',').unwrap_or(inner.len());
        out.extend_from_slice(&inner[..name_end]);
        rest = &after[end + 2..];
    }
    out.extend_from_slice(rest);
    // Only ASCII runs were cut out of valid UTF-8, at ASCII bytes: still valid.
    String::from_utf8(out).unwrap_or_else(|_| message.to_owned())
}

fn png_message(message: &str) -> MaskError {
    MaskError::Png {
        message: message.to_owned(),
    }
}

/// One 16-bit sample (big-endian) to 8 bits, rounded to nearest as the `image` crate does.
fn sample16_to_8(hi: u8, lo: u8) -> u8 {
    let v = u32::from(u16::from_be_bytes([hi, lo]));
    // (v + 128) / 257 is at most 255 for any u16.
    u8::try_from((v + 128) / 257).unwrap_or(u8::MAX)
}

/// Decoded PNG samples (after `Transformations::EXPAND`: gray, gray + alpha, RGB or RGBA at
/// 8 or 16 bits) as straight RGBA8: gray is copied to R, G and B, a missing alpha is 255.
/// `None` for any other layout (EXPAND leaves none).
fn to_rgba8(samples: &[u8], color: png::ColorType, depth: png::BitDepth) -> Option<Vec<u8>> {
    let channels = match color {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return None,
    };
    let eight: Vec<u8> = match depth {
        png::BitDepth::Eight => samples.to_vec(),
        png::BitDepth::Sixteen => samples
            .chunks_exact(2)
            .map(|s| sample16_to_8(s[0], s[1]))
            .collect(),
        _ => return None,
    };
    if channels == 4 {
        return Some(eight);
    }
    let mut rgba = Vec::with_capacity(eight.len() / channels * 4);
    for px in eight.chunks_exact(channels) {
        match *px {
            [g] => rgba.extend_from_slice(&[g, g, g, u8::MAX]),
            [g, a] => rgba.extend_from_slice(&[g, g, g, a]),
            [r, g, b] => rgba.extend_from_slice(&[r, g, b, u8::MAX]),
            _ => return None,
        }
    }
    Some(rgba)
}

/// Reads width and height from a PNG's signature and IHDR chunk, without decoding.
fn png_header_size(bytes: &[u8]) -> Result<(u32, u32), MaskError> {
    const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    let bad = |message: &str| MaskError::Png {
        message: message.to_owned(),
    };
    if bytes.len() < 8 || bytes[..8] != SIGNATURE {
        return Err(bad("missing PNG signature"));
    }
    // Signature, then chunk length (4), "IHDR" (4), width (4), height (4).
    let header = bytes
        .get(8..24)
        .ok_or_else(|| bad("file ends inside the IHDR header"))?;
    if &header[4..8] != b"IHDR" {
        return Err(bad("first chunk is not IHDR"));
    }
    let be = |s: &[u8]| u32::from_be_bytes([s[0], s[1], s[2], s[3]]);
    Ok((be(&header[8..12]), be(&header[12..16])))
}

/// Most bytes deflate can expand one byte of its stream to: a length-258 match in 2 bits.
const DEFLATE_MAX_RATIO: u64 = 1032;

/// Walks the chunk headers before any decoding (a file cut short is left for the decoder
/// to report) and refuses:
/// - a `PLTE` chunk that is not 1 to 256 RGB triples. `png` 0.18.1 checks only that its
///   length is 3 to 768 and then panics expanding one whose length is not a multiple of 3
///   (image-rs/image-png#694, found here by `tests/mutations.rs`); the PNG standard allows
///   only whole triples;
/// - image data (`IDAT`) too short to hold the header's pixels even at deflate's largest
///   expansion ([`DEFLATE_MAX_RATIO`]). The decoder allocates the whole image before it
///   reads the data: a 69-byte file saying 8192x8192 took 313 MB, which wasm memory keeps.
fn check_chunks(bytes: &[u8], width: u32, height: u32) -> Result<(), MaskError> {
    let mut at = 8usize;
    let mut idat = 0u64;
    while let Some(header) = bytes.get(at..at.saturating_add(8)) {
        let len = u32::from_be_bytes([header[0], header[1], header[2], header[3]]);
        if &header[4..8] == b"PLTE" && (len == 0 || len % 3 != 0 || len > 768) {
            return Err(MaskError::Png {
                message: format!("PLTE chunk of {len} bytes is not 1 to 256 RGB entries"),
            });
        }
        if &header[4..8] == b"IDAT" {
            let present = bytes.len().saturating_sub(at + 8) as u64;
            idat = idat.saturating_add(u64::from(len).min(present));
        }
        let Some(next) = usize::try_from(len)
            .ok()
            .and_then(|l| at.checked_add(12)?.checked_add(l))
        else {
            break;
        };
        at = next;
    }
    // IHDR's bit depth and colour type follow the width and height.
    let channels = match bytes.get(25) {
        Some(0 | 3) => 1,
        Some(4) => 2,
        Some(2) => 3,
        Some(6) => 4,
        _ => return Ok(()), // the decoder names what is wrong
    };
    let depth = u64::from(bytes.get(24).copied().unwrap_or(8));
    // The pixel bits without the rows' filter bytes: less than any layout holds.
    let least = u64::from(height).saturating_mul((u64::from(width) * channels * depth).div_ceil(8));
    if idat
        .saturating_mul(DEFLATE_MAX_RATIO)
        .saturating_add(1 << 16)
        < least
    {
        return Err(MaskError::Png {
            message: format!(
                "image data of {idat} bytes cannot hold {width}x{height} pixels (deflate expands at most {DEFLATE_MAX_RATIO} times)"
            ),
        });
    }
    Ok(())
}

/// Whether the opaque pixels meeting only at the corner point `(x, y)` (the top-left
/// corner of pixel `(x, y)`) are connected there: the rule of the module docs. `opaque`
/// reads a pixel, `false` outside the image. Meant for a corner where exactly two diagonal
/// pixels are opaque; which diagonal it is is read from the pixel at `(x - 1, y - 1)`.
#[must_use]
pub(crate) fn corner_joins(opaque: impl Fn(i64, i64) -> bool, x: i64, y: i64) -> bool {
    // The side neighbours away from the corner of each opaque pixel of the pair.
    let away = if opaque(x - 1, y - 1) {
        // Top-left and bottom-right: left and up of the first, right and down of the second.
        [(x - 2, y - 1), (x - 1, y - 2), (x + 1, y), (x, y + 1)]
    } else {
        // Top-right and bottom-left: right and up of the first, left and down of the second.
        [(x + 1, y - 1), (x, y - 2), (x - 2, y), (x - 1, y + 1)]
    };
    !away.iter().all(|&(px, py)| opaque(px, py))
}

/// An alpha mask: the alpha channel of an image plus the threshold that makes a pixel opaque.
///
/// ```
/// use sprite_rig::Mask;
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// // A 3x2 image whose middle column is opaque.
/// let mut rgba = vec![0u8; 3 * 2 * 4];
/// for y in 0..2 {
///     rgba[(y * 3 + 1) * 4 + 3] = 255;
/// }
/// let mask = Mask::from_rgba(3, 2, &rgba, 128)?;
/// assert_eq!(mask.opaque_count(), 2);
/// let bbox = mask.bounding_box().ok_or("empty")?;
/// assert_eq!((bbox.x, bbox.y, bbox.width, bbox.height), (1, 0, 1, 2));
/// # Ok(())
/// # }
/// ```
#[derive(Clone, PartialEq, Eq)]
pub struct Mask {
    width: u32,
    height: u32,
    threshold: u8,
    alpha: Vec<u8>,
}

impl Mask {
    /// Makes the mask of an RGBA8 buffer of `4 * width * height` bytes.
    ///
    /// A pixel is opaque when its alpha is at or above `threshold` (1..=255; the usual
    /// value is [`DEFAULT_THRESHOLD`]).
    ///
    /// # Errors
    /// [`MaskError::ZeroSize`], [`MaskError::Limit`], [`MaskError::BufferLength`] or
    /// [`MaskError::BadThreshold`].
    pub fn from_rgba(
        width: u32,
        height: u32,
        rgba: &[u8],
        threshold: u8,
    ) -> Result<Self, MaskError> {
        let pixels = checked_pixels(width, height)?;
        check_len(pixels * 4, rgba.len())?;
        check_threshold(threshold)?;
        let alpha = rgba.chunks_exact(4).map(|p| p[3]).collect();
        Ok(Self {
            width,
            height,
            threshold,
            alpha,
        })
    }

    /// Decodes a PNG and makes its mask; see [`RgbaImage::from_png`] and [`Mask::from_rgba`].
    ///
    /// # Errors
    /// As [`RgbaImage::from_png`], or [`MaskError::BadThreshold`].
    pub fn from_png(bytes: &[u8], threshold: u8) -> Result<Self, MaskError> {
        check_threshold(threshold)?;
        Self::from_image(&RgbaImage::from_png(bytes)?, threshold)
    }

    /// Makes the mask of an already validated image.
    ///
    /// # Errors
    /// [`MaskError::BadThreshold`].
    pub fn from_image(image: &RgbaImage, threshold: u8) -> Result<Self, MaskError> {
        check_threshold(threshold)?;
        Ok(Self {
            width: image.width,
            height: image.height,
            threshold,
            alpha: image.alpha_channel(),
        })
    }

    /// Makes a mask from one alpha byte per pixel (handy for synthetic shapes).
    ///
    /// # Errors
    /// As [`Mask::from_rgba`], with `width * height` bytes expected.
    pub fn from_alpha(
        width: u32,
        height: u32,
        alpha: Vec<u8>,
        threshold: u8,
    ) -> Result<Self, MaskError> {
        let pixels = checked_pixels(width, height)?;
        check_len(pixels, alpha.len())?;
        check_threshold(threshold)?;
        Ok(Self {
            width,
            height,
            threshold,
            alpha,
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

    /// The threshold: a pixel is opaque when its alpha is at or above it.
    #[must_use]
    pub fn threshold(&self) -> u8 {
        self.threshold
    }

    /// One alpha byte per pixel, row-major from the top-left pixel.
    #[must_use]
    pub fn alpha(&self) -> &[u8] {
        &self.alpha
    }

    /// Alpha of pixel `(x, y)`; 0 outside the image, so callers may probe past the edges.
    #[must_use]
    pub fn alpha_at(&self, x: i64, y: i64) -> u8 {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return 0;
        }
        // In bounds: x < width and y < height, so the index is below width * height.
        self.alpha
            .get(y as usize * self.width as usize + x as usize)
            .copied()
            .unwrap_or(0)
    }

    /// Whether pixel `(x, y)` is opaque; `false` outside the image.
    #[must_use]
    pub fn is_opaque(&self, x: i64, y: i64) -> bool {
        self.alpha_at(x, y) >= self.threshold
    }

    /// Number of opaque pixels.
    #[must_use]
    pub fn opaque_count(&self) -> u64 {
        self.alpha.iter().filter(|&&a| a >= self.threshold).count() as u64
    }

    /// The smallest rectangle holding every opaque pixel, or `None` if there is none.
    #[must_use]
    pub fn bounding_box(&self) -> Option<PixelRect> {
        let w = self.width as usize;
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
        for (row_index, row) in self.alpha.chunks_exact(w).enumerate() {
            let first = row.iter().position(|&a| a >= self.threshold);
            let last = row.iter().rposition(|&a| a >= self.threshold);
            if let (Some(first), Some(last)) = (first, last) {
                x0 = x0.min(first);
                x1 = x1.max(last);
                y0 = y0.min(row_index);
                y1 = row_index;
            }
        }
        (x0 != usize::MAX).then(|| PixelRect {
            x: x0 as u32,
            y: y0 as u32,
            width: (x1 - x0 + 1) as u32,
            height: (y1 - y0 + 1) as u32,
        })
    }
}

impl fmt::Debug for Mask {
    /// A short summary: the alpha bytes of a real image would fill a screen.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Mask")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("threshold", &self.threshold)
            .field("opaque_count", &self.opaque_count())
            .finish_non_exhaustive()
    }
}

fn check_threshold(threshold: u8) -> Result<(), MaskError> {
    if threshold == 0 {
        return Err(MaskError::BadThreshold);
    }
    Ok(())
}

impl crate::json::FromJson for PixelRect {
    fn from_json(r: &mut crate::json::Reader<'_>) -> Result<Self, crate::json::JsonError> {
        crate::json::read_fields!(r, "struct PixelRect", {
            x: "x", y: "y", width: "width", height: "height",
        });
        Ok(Self {
            x: r.required(x, "x")?,
            y: r.required(y, "y")?,
            width: r.required(width, "width")?,
            height: r.required(height, "height")?,
        })
    }
}

impl crate::json::ToJson for PixelRect {
    fn to_json(&self, w: &mut crate::json::Writer) {
        w.object(|o| {
            o.field("x", &self.x)
                .field("y", &self.y)
                .field("width", &self.width)
                .field("height", &self.height);
        });
    }
}
