// Shared by the node and browser tests: the fixture sprites and the native Rust results for
// them (from `cargo run --example mask_stats`), which the wasm builds must reproduce.
import { execFileSync } from "node:child_process";
import { readdirSync, readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { PNG } from "pngjs";

export const root = fileURLToPath(new URL("../../../", import.meta.url));
export const fixturesDir = `${root}tests/fixtures/`;

/** Names of the fixture sprites. */
export const spriteNames = readdirSync(fixturesDir).filter((f) => f.endsWith(".png")).sort();

/** PNG bytes of a fixture. */
export const pngBytes = (name) => new Uint8Array(readFileSync(fixturesDir + name));

/** Decodes a fixture with pngjs, independently of sprite-rig's own decoder. */
export function decodeWithPngjs(name) {
  const png = PNG.sync.read(readFileSync(fixturesDir + name));
  return { width: png.width, height: png.height, rgba: new Uint8Array(png.data.buffer, png.data.byteOffset, png.data.length) };
}

/** Native Rust mask summaries keyed by file name, for the given threshold. */
export function nativeMaskStats(threshold = 128) {
  const files = spriteNames.map((n) => fixturesDir + n);
  const out = execFileSync("cargo", ["run", "--quiet", "--example", "mask_stats", "--", "--threshold", String(threshold), ...files], {
    cwd: root,
    encoding: "utf8",
  });
  const stats = {};
  for (const line of out.trim().split("\n")) {
    const s = JSON.parse(line);
    stats[s.file.slice(fixturesDir.length)] = s;
  }
  return stats;
}

/** Opaque pixels counted in plain JS. */
export function countOpaque(rgba, threshold) {
  let n = 0;
  for (let i = 3; i < rgba.length; i += 4) if (rgba[i] >= threshold) n++;
  return n;
}
