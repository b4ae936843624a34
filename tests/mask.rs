//! Mask and image decoding: results on the real sprites, and every bad input named in the
//! foundation issue, each asserting its message. Runs natively and on wasm32 (node).

use sprite_rig::{both_targets, Limit, LimitError, Mask, MaskError, RgbaImage, DEFAULT_THRESHOLD};

const T_REX: &[u8] = include_bytes!("fixtures/t-rex.png");
const FLAMINGO: &[u8] = include_bytes!("fixtures/flamingo.png");

/// Counts opaque pixels straight from the RGBA bytes, independently of `Mask`.
fn count_alpha(rgba: &[u8], threshold: u8) -> u64 {
    rgba.chunks_exact(4).filter(|p| p[3] >= threshold).count() as u64
}

/// A minimal PNG: signature plus an IHDR chunk that claims `width x height`, then nothing.
fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    let mut png = vec![0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    png.extend_from_slice(&13u32.to_be_bytes());
    png.extend_from_slice(b"IHDR");
    png.extend_from_slice(&width.to_be_bytes());
    png.extend_from_slice(&height.to_be_bytes());
    png.extend_from_slice(&[8, 6, 0, 0, 0]); // 8-bit RGBA, no interlace
    png.extend_from_slice(&[0, 0, 0, 0]); // CRC (not checked before the size)
    png
}

both_targets! {
    fn png_and_rgba_masks_agree_on_a_real_sprite() {
        let image = RgbaImage::from_png(T_REX).unwrap();
        assert_eq!((image.width(), image.height()), (256, 256));
        let from_png = Mask::from_png(T_REX, DEFAULT_THRESHOLD).unwrap();
        let from_rgba = Mask::from_rgba(256, 256, image.as_rgba(), DEFAULT_THRESHOLD).unwrap();
        assert_eq!(from_png, from_rgba);
        let expected = count_alpha(image.as_rgba(), DEFAULT_THRESHOLD);
        assert!(expected > 10_000, "t-rex has a sizeable opaque area, got {expected}");
        assert_eq!(from_png.opaque_count(), expected);
    }

    fn bounding_box_holds_every_opaque_pixel_and_touches_each_side() {
        let mask = Mask::from_png(FLAMINGO, DEFAULT_THRESHOLD).unwrap();
        let b = mask.bounding_box().unwrap();
        let inside = |x: u32, y: u32| x >= b.x && x < b.x + b.width && y >= b.y && y < b.y + b.height;
        let (mut left, mut right, mut top, mut bottom) = (false, false, false, false);
        for y in 0..mask.height() {
            for x in 0..mask.width() {
                if mask.is_opaque(i64::from(x), i64::from(y)) {
                    assert!(inside(x, y), "opaque pixel ({x}, {y}) outside {b:?}");
                    left |= x == b.x;
                    right |= x == b.x + b.width - 1;
                    top |= y == b.y;
                    bottom |= y == b.y + b.height - 1;
                }
            }
        }
        assert!(left && right && top && bottom, "box is not tight: {b:?}");
    }

    fn threshold_is_inclusive() {
        let rgba = [0, 0, 0, 127, 0, 0, 0, 128, 0, 0, 0, 255, 0, 0, 0, 0];
        assert_eq!(Mask::from_rgba(4, 1, &rgba, 128).unwrap().opaque_count(), 2);
        assert_eq!(Mask::from_rgba(4, 1, &rgba, 1).unwrap().opaque_count(), 3);
        assert_eq!(Mask::from_rgba(4, 1, &rgba, 255).unwrap().opaque_count(), 1);
    }

    fn fully_transparent_image_has_no_bounding_box() {
        let mask = Mask::from_rgba(3, 3, &[0; 36], DEFAULT_THRESHOLD).unwrap();
        assert_eq!(mask.opaque_count(), 0);
        assert_eq!(mask.bounding_box(), None);
        assert!(!mask.is_opaque(-1, 0) && !mask.is_opaque(0, 3), "outside the image is transparent");
    }

    fn wrong_buffer_length_is_an_error() {
        let err = Mask::from_rgba(4, 4, &[0; 63], DEFAULT_THRESHOLD).unwrap_err();
        assert_eq!(err, MaskError::BufferLength { expected: 64, actual: 63 });
        assert_eq!(
            err.to_string(),
            "buffer length 63 does not match the image size: expected 64 bytes"
        );
        assert!(RgbaImage::from_rgba(2, 2, vec![0; 17]).is_err());
    }

    fn zero_sizes_are_errors() {
        for (w, h) in [(0, 4), (4, 0), (0, 0)] {
            let err = Mask::from_rgba(w, h, &[], DEFAULT_THRESHOLD).unwrap_err();
            assert_eq!(err, MaskError::ZeroSize { width: w, height: h });
            assert_eq!(
                err.to_string(),
                format!("image size {w}x{h} is empty: width and height must be at least 1")
            );
        }
    }

    fn huge_sizes_are_refused_before_allocating() {
        let err = Mask::from_rgba(100_000, 100_000, &[], DEFAULT_THRESHOLD).unwrap_err();
        assert_eq!(
            err,
            MaskError::Limit(LimitError { limit: Limit::ImageSide, value: 100_000, max: 16_384 })
        );
        assert_eq!(
            err.to_string(),
            "image too large: image side limit exceeded: 100000 is over the maximum of 16384"
        );
        // Each side is allowed but the area is not.
        let err = Mask::from_rgba(16_384, 16_384, &[], DEFAULT_THRESHOLD).unwrap_err();
        assert!(matches!(err, MaskError::Limit(LimitError { limit: Limit::ImagePixels, .. })));
        assert_eq!(
            err.to_string(),
            "image too large: image pixels limit exceeded: 268435456 is over the maximum of 67108864"
        );
    }

    fn zero_threshold_is_an_error() {
        let err = Mask::from_rgba(1, 1, &[0; 4], 0).unwrap_err();
        assert_eq!(err, MaskError::BadThreshold);
        assert_eq!(err.to_string(), "alpha threshold must be between 1 and 255, got 0");
    }

    fn png_claiming_100000_square_is_refused_from_its_header() {
        let err = Mask::from_png(&png_header_only(100_000, 100_000), DEFAULT_THRESHOLD).unwrap_err();
        assert!(matches!(err, MaskError::Limit(LimitError { limit: Limit::ImageSide, value: 100_000, .. })));
        assert_eq!(
            err.to_string(),
            "image too large: image side limit exceeded: 100000 is over the maximum of 16384"
        );
    }

    fn truncated_png_is_an_error_at_every_length() {
        // Every prefix that cuts into the pixel data fails cleanly; none panics. (A file
        // missing only its 12-byte IEND trailer still holds every pixel and decodes.)
        let end_of_pixels = T_REX.len() - 12;
        let step = (end_of_pixels / 97).max(1);
        for len in (0..end_of_pixels).step_by(step).chain([7, 8, 23, 24, 33, end_of_pixels - 1]) {
            let err = Mask::from_png(&T_REX[..len], DEFAULT_THRESHOLD).unwrap_err();
            assert!(matches!(err, MaskError::Png { .. }), "prefix of {len} bytes gave {err:?}");
            assert!(err.to_string().starts_with("not a readable PNG: "), "{err}");
        }
        let err = Mask::from_png(&T_REX[..16], DEFAULT_THRESHOLD).unwrap_err();
        assert_eq!(err.to_string(), "not a readable PNG: file ends inside the IHDR header");
        let err = Mask::from_png(b"GIF89a not a png", DEFAULT_THRESHOLD).unwrap_err();
        assert_eq!(err.to_string(), "not a readable PNG: missing PNG signature");
    }

    fn png_with_zero_size_header_is_an_error() {
        let err = Mask::from_png(&png_header_only(0, 5), DEFAULT_THRESHOLD).unwrap_err();
        assert_eq!(err, MaskError::ZeroSize { width: 0, height: 5 });
    }
}

/// A 4x4 RGBA PNG (every pixel different, alpha 0 to 255) written by the `png` crate, with
/// the metadata `encoder_extra` adds to the encoder and `header_extra` writes after the
/// header; and its pixels.
fn png_4x4_with(
    encoder_extra: impl FnOnce(&mut png::Encoder<'_, &mut Vec<u8>>),
    header_extra: impl FnOnce(&mut png::Writer<&mut Vec<u8>>),
) -> (Vec<u8>, Vec<u8>) {
    let rgba: Vec<u8> = (0..16u8)
        .flat_map(|i| [i * 16, 255 - i * 16, i, i * 17])
        .collect();
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, 4, 4);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder_extra(&mut encoder);
    let mut writer = encoder.write_header().unwrap();
    header_extra(&mut writer);
    writer.write_image_data(&rgba).unwrap();
    writer.finish().unwrap();
    (bytes, rgba)
}

both_targets! {
    fn large_text_and_icc_metadata_does_not_count_against_the_memory_limit() {
        // The limit for a 4x4 image is 12 B/px + 1 MiB; each chunk below is larger.
        let text = "x".repeat(1_100_000);
        let (bytes, rgba) = png_4x4_with(|e| e.add_text_chunk("Comment".into(), text.clone()).unwrap(), |_| {});
        assert!(bytes.len() > 1_100_000);
        let image = RgbaImage::from_png(&bytes).unwrap();
        assert_eq!((image.width(), image.height()), (4, 4));
        assert_eq!(image.as_rgba(), &rgba[..]);
        // Several uncompressed international text chunks adding up past the limit.
        let (bytes, rgba) = png_4x4_with(
            |e| {
                for k in 0..3 {
                    e.add_itxt_chunk(format!("Note{k}"), "y".repeat(400_000)).unwrap();
                }
            },
            |_| {},
        );
        assert_eq!(RgbaImage::from_png(&bytes).unwrap().as_rgba(), &rgba[..]);
        // An embedded ICC profile of 1.1 MB (incompressible, so the chunk is that large).
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let profile: Vec<u8> = (0..1_100_000)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 24) as u8
            })
            .collect();
        let mut iccp = b"profile\0\0".to_vec();
        iccp.extend_from_slice(&fdeflate::compress_to_vec(&profile));
        assert!(iccp.len() > 1_100_000);
        let (bytes, rgba) = png_4x4_with(|_| {}, |w| w.write_chunk(png::chunk::ChunkType(*b"iCCP"), &iccp).unwrap());
        assert_eq!(RgbaImage::from_png(&bytes).unwrap().as_rgba(), &rgba[..]);
        assert_eq!(Mask::from_png(&bytes, 1).unwrap().opaque_count(), 15);
    }
}
