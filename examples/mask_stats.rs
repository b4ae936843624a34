//! Prints the mask summary of each PNG given, one JSON object per line: the native Rust
//! result that the JS and browser tests compare the wasm build against.
//!
//! `cargo run --example mask_stats -- [--threshold N] a.png b.png ...`

use sprite_rig::json::Writer;
use sprite_rig::{Mask, DEFAULT_THRESHOLD};
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut threshold = DEFAULT_THRESHOLD;
    let mut args = std::env::args().skip(1);
    let mut files = Vec::new();
    while let Some(arg) = args.next() {
        if arg == "--threshold" {
            match args.next().and_then(|v| v.parse::<u8>().ok()) {
                Some(t) => threshold = t,
                None => {
                    eprintln!("mask_stats: --threshold needs a number from 1 to 255");
                    return ExitCode::FAILURE;
                }
            }
        } else {
            files.push(arg);
        }
    }
    for file in files {
        let result = std::fs::read(&file)
            .map_err(|e| e.to_string())
            .and_then(|bytes| Mask::from_png(&bytes, threshold).map_err(|e| e.to_string()));
        match result {
            Ok(mask) => {
                let mut w = Writer::new();
                w.object(|o| {
                    o.field("file", &file)
                        .field("width", &mask.width())
                        .field("height", &mask.height())
                        .field("threshold", &mask.threshold())
                        .field("opaqueCount", &mask.opaque_count())
                        .field("bbox", &mask.bounding_box());
                });
                println!("{}", w.finish());
            }
            Err(e) => {
                eprintln!("mask_stats: {file}: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
