// Skinning A/B in one node process: a baseline build of the package (another checkout's pkg/,
// e.g. main's) against this checkout's, interleaved round by round (order alternating), with
// the memory-copy floor and plain JS timed in the same rounds. Checks both give the same bits.
//   node bench/skin-ab.js BASELINE_PKG_DIR [rounds]
// The floor here is timed between the other runs, so its buffers are colder than in
// bench/skin.js (which times it back to back); compare ratios within one tool.
import { readFileSync } from "node:fs";
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";
import * as head from "../pkg/sprite_rig.js";
import { randomScene, skinLinearPlainJs } from "./lib/plain-skin.js";

const baseDir = process.argv[2];
if (!baseDir) {
  console.error("usage: node bench/skin-ab.js BASELINE_PKG_DIR [rounds]");
  process.exit(2);
}
const base = await import(pathToFileURL(resolve(baseDir, "sprite_rig.js")).href);
base.initSync({ module: readFileSync(resolve(baseDir, "sprite_rig_bg.wasm")) });
head.initSync({ module: readFileSync(new URL("../pkg/sprite_rig_bg.wasm", import.meta.url)) });
const rounds = Number(process.argv[3] ?? 40);
const median = (xs) => [...xs].sort((a, b) => a - b)[xs.length >> 1];
const bits = (a) => new Uint32Array(a.buffer, a.byteOffset, a.length);

for (const vertices of [10_000, 100_000]) {
  const s = randomScene({ vertices, bones: 32, k: 4 });
  const b = new base.Skinner(s.rest, 4, s.bones, s.values, 32);
  const h = new head.Skinner(s.rest, 4, s.bones, s.values, 32);
  const out = new Float32Array(vertices * 2);
  const check = new Float32Array(vertices * 2);
  b.skin(s.transforms, out);
  h.skin(s.transforms, check);
  if (!bits(out).every((x, i) => x === bits(check)[i])) throw new Error("baseline and this build differ");
  const fns = {
    floor: (() => {
      const src = new Uint8Array(vertices * 40);
      const dst = new Uint8Array(vertices * 40);
      return () => dst.set(src);
    })(),
    baseSimd: () => b.skin(s.transforms, out, "linear"),
    headSimd: () => h.skin(s.transforms, out, "linear"),
    ...(typeof h.skinToView === "function" ? { headView: () => h.skinToView(s.transforms, "linear") } : {}),
    plainJs: () => skinLinearPlainJs(s.rest, 4, s.bones, s.values, s.transforms, out),
    baseDual: () => b.skin(s.transforms, out, "dualComplex"),
    headDual: () => h.skin(s.transforms, out, "dualComplex"),
  };
  const keys = Object.keys(fns);
  const inner = vertices < 50_000 ? 10 : 1;
  for (const f of Object.values(fns)) for (let i = 0; i < 5; i++) f();
  const samples = Object.fromEntries(keys.map((k) => [k, []]));
  for (let r = 0; r < rounds; r++) {
    for (const k of r % 2 ? keys : [...keys].reverse()) {
      const t0 = performance.now();
      for (let i = 0; i < inner; i++) fns[k]();
      samples[k].push((performance.now() - t0) / inner);
    }
  }
  const m = Object.fromEntries(keys.map((k) => [k, median(samples[k])]));
  const ns = (k) => ((m[k] * 1e6) / vertices).toFixed(2);
  console.log(`${vertices} vertices, ns/vertex: ${keys.map((k) => `${k} ${ns(k)}`).join(", ")}`);
  const ratio = (a, c) => (m[a] / m[c]).toFixed(2);
  const view = m.headView ? `, view / floor ${ratio("headView", "floor")}, plain JS / view ${ratio("plainJs", "headView")}` : "";
  console.log(`  SIMD / floor: baseline ${ratio("baseSimd", "floor")}, this ${ratio("headSimd", "floor")}; plain JS / SIMD: baseline ${ratio("plainJs", "baseSimd")}, this ${ratio("plainJs", "headSimd")}${view}; this / baseline ${(m.headSimd / m.baseSimd).toFixed(3)}`);
  b.free();
  h.free();
}
