// Skinning benchmark, wasm in node: SIMD, scalar and dual-complex kernels against a plain
// JavaScript loop over the same typed arrays and a memory-copy floor, in one process.
// Reports medians and ratios (the machines are shared and noisy; absolute times drift).
//   node bench/skin.js [--json out.json]
import { writeFileSync } from "node:fs";
import { Skinner } from "sprite-rig";
import { randomScene, skinLinearPlainJs } from "./lib/plain-skin.js";

function median(xs) {
  const s = [...xs].sort((a, b) => a - b);
  return s[s.length >> 1];
}

/** Median ms of `fn` over `runs` timed runs of `inner` calls each, after a warm-up. */
function time(fn, { runs = 25, inner = 1 } = {}) {
  for (let i = 0; i < 5; i++) fn();
  const samples = [];
  for (let r = 0; r < runs; r++) {
    const t0 = performance.now();
    for (let i = 0; i < inner; i++) fn();
    samples.push((performance.now() - t0) / inner);
  }
  return median(samples);
}

const results = [];
for (const vertices of [10_000, 100_000]) {
  const scene = randomScene({ vertices, bones: 32, k: 4 });
  const skinner = new Skinner(scene.rest, scene.k, scene.bones, scene.values, scene.boneCount);
  const out = new Float32Array(vertices * 2);
  const inner = vertices < 50_000 ? 10 : 1;
  // Floor: copying the bytes skinning reads per vertex (positions, bone indices, weights)
  // and writes (positions): 40 bytes per vertex at k = 4.
  const src = new Uint8Array(vertices * 40);
  const dst = new Uint8Array(vertices * 40);
  const floor = time(() => dst.set(src), { inner });
  const plain = time(() => skinLinearPlainJs(scene.rest, scene.k, scene.bones, scene.values, scene.transforms, out), { inner });
  const scalar = time(() => skinner.skinScalar(scene.transforms, out), { inner });
  const simd = time(() => skinner.skin(scene.transforms, out, "linear"), { inner });
  const dual = time(() => skinner.skin(scene.transforms, out, "dualComplex"), { inner });
  const ns = (ms) => (ms * 1e6) / vertices;
  const row = {
    vertices,
    influences: 4,
    bones: 32,
    nsPerVertex: { memcpyFloor: ns(floor), plainJs: ns(plain), wasmScalar: ns(scalar), wasmSimd: ns(simd), wasmDualComplex: ns(dual) },
    simdVsFloor: simd / floor,
    plainJsVsSimd: plain / simd,
    scalarVsSimd: scalar / simd,
  };
  results.push(row);
  skinner.free();
}

const fmt = (x) => x.toFixed(2);
console.log("| vertices | floor ns/v | plain JS ns/v | wasm scalar ns/v | wasm SIMD ns/v | dual-complex ns/v | SIMD / floor | plain JS / SIMD |");
console.log("| --- | --- | --- | --- | --- | --- | --- | --- |");
for (const r of results) {
  const n = r.nsPerVertex;
  console.log(`| ${r.vertices} | ${fmt(n.memcpyFloor)} | ${fmt(n.plainJs)} | ${fmt(n.wasmScalar)} | ${fmt(n.wasmSimd)} | ${fmt(n.wasmDualComplex)} | ${fmt(r.simdVsFloor)} | ${fmt(r.plainJsVsSimd)} |`);
}
const jsonAt = process.argv.indexOf("--json");
if (jsonAt > 0) writeFileSync(process.argv[jsonAt + 1], `${JSON.stringify({ skinning: results }, null, 2)}\n`);
