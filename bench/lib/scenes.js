// Scenes shared by the wasm-in-node benchmarks: the eight test sprites (tests/fixtures) at
// their own size or upscaled into a square canvas, their hand-placed skeletons scaled to
// match and padded with point bones, and a median timer.
import { readFileSync } from "node:fs";
import { PNG } from "pngjs";

const root = new URL("../../", import.meta.url);

/** The eight sprites, in the order of the tables. */
export const SPRITES = ["cat", "crab", "dancer", "fencer", "flamingo", "horse", "lizard", "t-rex"];

/** The mesh options the command line and the package use when given none (the editor's
 * sliders start at the same values: threshold 128, tolerance 1, minimum angle 25). */
export const DEFAULT_MESH_OPTIONS = Object.freeze({});
export const DEFAULT_MESH_OPTIONS_TEXT = "threshold 128, tolerance 1 px, minimum angle 25°, no area limit, vertex budget 20000, islands and holes under 16 px dropped, holes kept, vertices at least 2 px apart";

/** A sprite's straight-alpha RGBA8 pixels: `{ width, height, rgba }`. */
export function loadSprite(name) {
  const png = PNG.sync.read(readFileSync(new URL(`tests/fixtures/${name}.png`, root)));
  return { width: png.width, height: png.height, rgba: new Uint8Array(png.data) }; // own aligned buffer
}

/** The sprite's hand-placed skeleton JSON (image pixels of its own size). */
export function loadSkeleton(name) {
  return JSON.parse(readFileSync(new URL(`tests/skeletons/${name}.json`, root), "utf8"));
}

/**
 * Nearest-neighbour upscale of `sprite` into a `side` x `side` transparent canvas, aspect
 * kept and centred: the scale is `min(side / width, side / height)` and the scaled sprite's
 * top-left corner is at `offset`. Returns `{ width, height, rgba, scale, offset: [x, y] }`.
 */
export function upscaleSquare(sprite, side) {
  const scale = Math.min(side / sprite.width, side / sprite.height);
  const [w, h] = [Math.round(sprite.width * scale), Math.round(sprite.height * scale)];
  const offset = [Math.floor((side - w) / 2), Math.floor((side - h) / 2)];
  const rgba = new Uint8Array(side * side * 4);
  const row = new Uint32Array(w);
  for (let x = 0; x < w; x++) row[x] = Math.min(sprite.width - 1, Math.floor(x / scale));
  const src = new Uint32Array(sprite.rgba.buffer, sprite.rgba.byteOffset, sprite.width * sprite.height);
  const dst = new Uint32Array(rgba.buffer);
  for (let y = 0; y < h; y++) {
    const sy = Math.min(sprite.height - 1, Math.floor(y / scale));
    const from = sy * sprite.width;
    const to = (y + offset[1]) * side + offset[0];
    for (let x = 0; x < w; x++) dst[to + x] = src[from + row[x]];
  }
  return { width: side, height: side, rgba, scale, offset };
}

/**
 * The hand-placed skeleton mapped into an upscaled canvas (`scene` from `upscaleSquare`, or
 * the sprite itself with scale 1), cut or padded to `count` bones: extra bones are point
 * bones (head = tail) on opaque pixels, children of the first bone, drawn by a fixed
 * pseudo-random sequence. Every bone gets smoothness `16 * scale` px.
 */
export function scaledSkeleton(skeleton, scene, count) {
  const k = scene.scale ?? 1;
  const [ox, oy] = scene.offset ?? [0, 0];
  const map = ([x, y]) => [x * k + ox, y * k + oy];
  const bones = skeleton.bones.slice(0, count).map((b) => ({ ...b, head: map(b.head), tail: map(b.tail), smoothness: 16 * k }));
  const parent = bones[0]?.name;
  let seed = 7;
  const { width, height, rgba } = scene;
  for (let tries = 0; bones.length < count && tries < 10_000_000; tries++) {
    seed = (seed * 1103515245 + 12345) % 2147483648;
    const x = seed % width;
    const y = Math.floor(seed / width) % height;
    if (rgba[(y * width + x) * 4 + 3] >= 128) bones.push({ name: `p${bones.length}`, parent, head: [x + 0.5, y + 0.5], tail: [x + 0.5, y + 0.5], smoothness: 16 * k });
  }
  return { bones };
}

export function median(xs) {
  const s = [...xs].sort((a, b) => a - b);
  return s[s.length >> 1];
}

/** Median ms of `runs` timed calls of `fn` after one untimed warm-up call. */
export function time(fn, runs) {
  fn();
  const samples = [];
  for (let i = 0; i < runs; i++) {
    const t0 = performance.now();
    fn();
    samples.push(performance.now() - t0);
  }
  return median(samples);
}

/**
 * Median ms of each function in `fns` (an object of name -> function), the calls
 * interleaved round by round (one untimed warm-up round first), so a change in the shared
 * machine's load hits every figure alike and their ratios stay fair. Returns name -> ms.
 * `warmUp: false` skips the untimed round, for scenes whose code paths (and wasm memory)
 * an earlier scene of the same or larger size has already warmed.
 */
export function timeInterleaved(fns, runs, { warmUp = true } = {}) {
  const entries = Object.entries(fns);
  if (warmUp) for (const [, fn] of entries) fn();
  const samples = Object.fromEntries(entries.map(([name]) => [name, []]));
  for (let i = 0; i < runs; i++) {
    for (const [name, fn] of entries) {
      const t0 = performance.now();
      fn();
      samples[name].push(performance.now() - t0);
    }
  }
  return Object.fromEntries(entries.map(([name]) => [name, median(samples[name])]));
}

/** The file named after `--json` on the command line, or null. */
export function jsonOut() {
  const at = process.argv.indexOf("--json");
  return at > 0 ? process.argv[at + 1] : null;
}
