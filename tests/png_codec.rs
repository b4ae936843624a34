//! Issue 9 (size): PNG decoding goes through the `png` crate directly and encoding is
//! hand-written (src/mask.rs, src/render.rs). The decoder must give the same RGBA8 as the
//! `image` crate (the decoder used before, a dev-dependency here) for every colour type and
//! bit depth, with and without `tRNS`; the encoder's output must decode, in both, to the
//! pixels given, for images that exercise every row filter. Runs natively and on wasm32.

use sprite_rig::both_targets;
use sprite_rig::render::encode_png;
use sprite_rig::RgbaImage;

const FIXTURES: [&[u8]; 3] = [
    include_bytes!("fixtures/t-rex.png"),
    include_bytes!("fixtures/flamingo.png"),
    include_bytes!("fixtures/cat.png"),
];

/// Deterministic bytes (an LCG), so each test image has varied, repeatable samples.
fn bytes(n: usize, seed: u32) -> Vec<u8> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            (s >> 16) as u8
        })
        .collect()
}

/// A PNG written by the `png` crate's own encoder: `width` x `height`, `color` at `depth`,
/// random samples (palette indices kept within the palette), optional palette and tRNS.
fn make_png(
    width: u32,
    height: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    trns: Option<Vec<u8>>,
    seed: u32,
) -> Vec<u8> {
    let bits = depth as usize * color.samples();
    let row = (width as usize * bits).div_ceil(8);
    let mut data = bytes(row * height as usize, seed);
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(color);
    encoder.set_depth(depth);
    if color == png::ColorType::Indexed {
        // 2^depth entries, so every index the random bits make is in the palette.
        let entries = 1usize << (depth as usize);
        encoder.set_palette(bytes(entries * 3, seed ^ 0x55));
        if depth == png::BitDepth::Eight {
            data.iter_mut().for_each(|b| *b %= 200);
        }
    }
    if let Some(t) = trns {
        encoder.set_trns(t);
    }
    let mut writer = encoder.write_header().unwrap();
    writer.write_image_data(&data).unwrap();
    writer.finish().unwrap();
    out
}

/// What `image` 0.25 decoded the same bytes to (its `into_rgba8`).
fn image_crate_rgba(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoded = image::load_from_memory_with_format(png_bytes, image::ImageFormat::Png).unwrap();
    let rgba = decoded.into_rgba8();
    (rgba.width(), rgba.height(), rgba.into_raw())
}

fn assert_same_as_image_crate(png_bytes: &[u8], what: &str) {
    let ours = RgbaImage::from_png(png_bytes).unwrap();
    let (w, h, theirs) = image_crate_rgba(png_bytes);
    assert_eq!((ours.width(), ours.height()), (w, h), "{what}");
    assert!(
        ours.as_rgba() == theirs.as_slice(),
        "{what}: RGBA8 differs from the image crate's"
    );
}

/// A PNG whose header says `width` x `height` RGBA8 and whose image data is `data`
/// (zlib bytes, whole or not), written by the `png` crate's chunk writer.
fn png_with_idat(width: u32, height: u32, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().unwrap();
    writer.write_chunk(png::chunk::IDAT, data).unwrap();
    drop(writer);
    out
}

both_targets! {
    fn decodes_every_colour_type_and_depth_as_the_image_crate() {
        use png::{BitDepth as D, ColorType as C};
        let cases: Vec<(C, D, Option<Vec<u8>>)> = vec![
            (C::Grayscale, D::One, None),
            (C::Grayscale, D::Two, None),
            (C::Grayscale, D::Four, None),
            (C::Grayscale, D::Eight, None),
            (C::Grayscale, D::Eight, Some(vec![0, 77])),
            (C::Grayscale, D::Sixteen, None),
            (C::Grayscale, D::Sixteen, Some(vec![0x12, 0x34])),
            (C::GrayscaleAlpha, D::Eight, None),
            (C::GrayscaleAlpha, D::Sixteen, None),
            (C::Rgb, D::Eight, None),
            (C::Rgb, D::Eight, Some(vec![0, 10, 0, 20, 0, 30])),
            (C::Rgb, D::Sixteen, None),
            (C::Rgba, D::Eight, None),
            (C::Rgba, D::Sixteen, None),
            (C::Indexed, D::One, None),
            (C::Indexed, D::Two, Some(vec![0, 128])),
            (C::Indexed, D::Four, None),
            (C::Indexed, D::Eight, None),
            (C::Indexed, D::Eight, Some(vec![0, 50, 100, 150, 200])),
        ];
        for (i, (color, depth, trns)) in cases.into_iter().enumerate() {
            // Odd sizes: rows that end inside a byte at depths below 8.
            let png_bytes = make_png(13, 7, color, depth, trns, 1 + i as u32);
            assert_same_as_image_crate(&png_bytes, &format!("case {i}: {color:?} {depth:?}"));
        }
    }

    fn decodes_the_fixtures_as_the_image_crate() {
        for (i, f) in FIXTURES.iter().enumerate() {
            assert_same_as_image_crate(f, &format!("fixture {i}"));
        }
    }

    fn sixteen_bit_samples_round_to_nearest() {
        // Gray 16-bit samples at the rounding edges: v -> (v + 128) / 257.
        let samples: [u16; 6] = [0, 128, 129, 385, 65_406, 65_535];
        let mut data = Vec::new();
        for s in samples {
            data.extend_from_slice(&s.to_be_bytes());
        }
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, samples.len() as u32, 1);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Sixteen);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(&data).unwrap();
        writer.finish().unwrap();
        let decoded = RgbaImage::from_png(&out).unwrap();
        let gray: Vec<u8> = decoded.as_rgba().chunks_exact(4).map(|p| p[0]).collect();
        let expected: Vec<u8> = samples.iter().map(|&v| ((u32::from(v) + 128) / 257) as u8).collect();
        assert_eq!(gray, expected);
        assert_eq!(gray, [0, 0, 1, 1, 254, 255]);
        assert!(decoded.as_rgba().chunks_exact(4).all(|p| p[0] == p[1] && p[1] == p[2] && p[3] == 255));
    }

    fn encoded_png_decodes_to_the_same_pixels_in_both_decoders() {
        // Noise (no filter helps), smooth gradients (sub / up / average / Paeth win), a flat
        // area, and a 1x1 image.
        let noise = (41, 23, bytes(41 * 23 * 4, 9));
        let mut gradient = Vec::new();
        for y in 0..37u32 {
            for x in 0..29u32 {
                gradient.extend_from_slice(&[(x * 7) as u8, (y * 5) as u8, ((x + y) * 3) as u8, (255 - x * 2) as u8]);
            }
        }
        let flat = (64, 64, [10u8, 20, 30, 255].repeat(64 * 64));
        for (i, (w, h, rgba)) in [noise, (29, 37, gradient), flat, (1, 1, vec![1, 2, 3, 4])].into_iter().enumerate() {
            let image = RgbaImage::from_rgba(w, h, rgba.clone()).unwrap();
            let png_bytes = encode_png(&image).unwrap();
            assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n");
            assert_eq!(RgbaImage::from_png(&png_bytes).unwrap(), image, "image {i}");
            let (dw, dh, theirs) = image_crate_rgba(&png_bytes);
            assert_eq!((dw, dh), (w, h), "image {i}");
            assert!(theirs == rgba, "image {i}: the image crate decodes other pixels");
        }
    }

    fn encoder_compresses_a_gradient() {
        // A smooth gradient: with the sub/up filters its rows become runs of equal bytes,
        // so the PNG is well under half the 16 KiB of pixels.
        let (w, h) = (64u32, 64u32);
        let mut rgba = Vec::new();
        for y in 0..h {
            for x in 0..w {
                rgba.extend_from_slice(&[(x * 4) as u8, (y * 4) as u8, (x * 2 + y * 2) as u8, 255]);
            }
        }
        let image = RgbaImage::from_rgba(w, h, rgba).unwrap();
        let png_bytes = encode_png(&image).unwrap();
        assert!(png_bytes.len() < (w * h * 4 / 2) as usize, "{} bytes", png_bytes.len());
    }

    fn a_palette_that_is_not_whole_rgb_entries_is_refused_not_a_panic() {
        // png 0.18.1 panics expanding a PLTE whose length is not a multiple of 3
        // (image-rs/image-png#694); RgbaImage::from_png refuses it first.
        let png = make_png(4, 4, png::ColorType::Indexed, png::BitDepth::Eight, None, 7);
        let plte = png.windows(4).position(|w| w == b"PLTE").unwrap() - 4;
        let len = u32::from_be_bytes(png[plte..plte + 4].try_into().unwrap()) as usize;
        for new_len in [4usize, 5, 305, 0, 771] {
            let mut data: Vec<u8> = png[plte + 8..plte + 8 + len].to_vec();
            data.resize(new_len, 7);
            let mut chunk = (new_len as u32).to_be_bytes().to_vec();
            chunk.extend_from_slice(b"PLTE");
            chunk.extend_from_slice(&data);
            chunk.extend_from_slice(&crc32fast::hash(&chunk[4..]).to_be_bytes());
            let mut bad = png[..plte].to_vec();
            bad.extend_from_slice(&chunk);
            bad.extend_from_slice(&png[plte + 12 + len..]);
            let err = RgbaImage::from_png(&bad).unwrap_err().to_string();
            assert!(err.contains("PLTE chunk of"), "{new_len}: {err}");
        }
        // Whole entries still decode.
        assert!(RgbaImage::from_png(&png).is_ok());
    }

    fn png_messages_name_chunks_by_their_type() {
        // png's message for an IHDR of the wrong length names the chunk by its Debug form.
        let png = make_png(2, 2, png::ColorType::Rgba, png::BitDepth::Eight, None, 3);
        let mut bad = png.clone();
        bad[8..12].copy_from_slice(&14u32.to_be_bytes());
        let err = RgbaImage::from_png(&bad).unwrap_err().to_string();
        assert!(err.ends_with("Chunk length wrong: IHDR"), "{err}");
    }

    fn crc32_stand_in_matches_the_definition_streamed_and_combined() {
        // vendor/crc32fast replaces crates.io's crc32fast (docs/SIZE.md): the bit-by-bit
        // definition, every split of a stream, and zlib-style combination must agree.
        fn reference(buf: &[u8]) -> u32 {
            let mut c = !0u32;
            for &b in buf {
                c ^= u32::from(b);
                for _ in 0..8 {
                    c = if c & 1 != 0 { (c >> 1) ^ 0xEDB8_8320 } else { c >> 1 };
                }
            }
            !c
        }
        let data = bytes(5000, 77);
        for len in [0, 1, 7, 8, 9, 15, 16, 17, 63, 64, 1000, 4999, 5000] {
            assert_eq!(crc32fast::hash(&data[..len]), reference(&data[..len]), "{len}");
        }
        for split in [0, 1, 8, 333, 4096, 5000] {
            let (a, b) = data.split_at(split);
            let mut h = crc32fast::Hasher::new();
            h.update(a);
            let mut tail = crc32fast::Hasher::new();
            tail.update(b);
            let mut streamed = h.clone();
            streamed.update(b);
            h.combine(&tail);
            assert_eq!(h.finalize(), reference(&data), "combined at {split}");
            assert_eq!(streamed.finalize(), reference(&data), "streamed at {split}");
        }
        assert_eq!(crc32fast::hash(b"123456789"), 0xCBF4_3926);
    }

    fn image_data_too_short_for_its_size_is_refused_before_decoding() {
        // A 69-byte PNG saying 8192x8192 took 313 MB (268 MB of output buffer) before its
        // truncated data was refused, and wasm memory never shrinks. Deflate cannot expand
        // more than 1032 times, so such data cannot hold the image: refused from the chunks.
        for data in [&[][..], &[0x78, 0x9c, 0x03, 0x00][..], &[0x78, 0x01, 0xed, 0xc1, 0x01, 0x01][..]] {
            let png = png_with_idat(8192, 8192, data);
            assert!(png.len() < 100);
            let e = RgbaImage::from_png(&png).unwrap_err().to_string();
            assert!(e.contains("cannot hold") && e.contains("8192x8192"), "{e}");
        }
        // The most compressible image there is still decodes: all zeros, at the best
        // compression of the png crate's encoder.
        let (w, h) = (1024u32, 1024u32);
        let mut png = Vec::new();
        let mut encoder = png::Encoder::new(&mut png, w, h);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::High);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(&vec![0u8; (w * h * 4) as usize]).unwrap();
        writer.finish().unwrap();
        let image = RgbaImage::from_png(&png).unwrap();
        assert_eq!((image.width(), image.height()), (w, h));
        // So does every fixture and every encoder output above (the other tests).
        for bytes in FIXTURES {
            RgbaImage::from_png(bytes).unwrap();
        }
    }
}
