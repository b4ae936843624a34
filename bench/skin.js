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
  // The same kernel with no copy to a JS array: what a WebGL app uploads from.
  const view = time(() => skinner.skinToView(scene.transforms, "linear"), { inner });
  const dual = time(() => skinner.skin(scene.transforms, out, "dualComplex"), { inner });
  const ns = (ms) => (ms * 1e6) / vertices;
  const row = {
    vertices,
    influences: 4,
    bones: 32,
    nsPerVertex: { memcpyFloor: ns(floor), plainJs: ns(plain), wasmScalar: ns(scalar), wasmSimd: ns(simd), wasmSimdToView: ns(view), wasmDualComplex: ns(dual) },
    simdVsFloor: simd / floor,
    simdToViewVsFloor: view / floor,
    scalarVsFloor: scalar / floor,
    plainJsVsFloor: plain / floor,
    plainJsVsSimd: plain / simd,
    scalarVsSimd: scalar / simd,
  };
  results.push(row);
  skinner.free();
}

// Elbow scene: an arm 100 x 16 px along x, elbow at x = 50, the forearm bent 90 degrees;
// weights ramp from the upper arm to the forearm over 20 px. Area kept by the triangles
// within 20 px of the elbow (1 = no loss), for both skinning modes.
function elbowArea() {
  const cols = 51;
  const rows = 9;
  const rest = new Float32Array(cols * rows * 2);
  for (let r = 0; r < rows; r++) for (let c = 0; c < cols; c++) rest.set([(100 * c) / (cols - 1), -8 + (16 * r) / (rows - 1)], 2 * (r * cols + c));
  const tris = [];
  for (let r = 0; r < rows - 1; r++) {
    for (let c = 0; c < cols - 1; c++) {
      const i = r * cols + c;
      tris.push([i, i + 1, i + cols + 1], [i, i + cols + 1, i + cols]);
    }
  }
  const near = tris.filter((t) => t.every((i) => rest[2 * i] >= 30 && rest[2 * i] <= 70));
  const n = cols * rows;
  const bones = new Uint16Array(n * 2);
  const values = new Float32Array(n * 2);
  for (let v = 0; v < n; v++) {
    const t = Math.min(1, Math.max(0, (rest[2 * v] - 40) / 20));
    bones.set([0, 1], 2 * v);
    values.set([1 - t, t], 2 * v);
  }
  // Bone 1 turns 90 degrees about the elbow (50, 0): canvas-style [a, b, c, d, e, f].
  const transforms = new Float32Array([1, 0, 0, 1, 0, 0, 0, 1, -1, 0, 50, -50]);
  const area = (p) => near.reduce((sum, [a, b, c]) => sum + Math.abs((p[2 * b] - p[2 * a]) * (p[2 * c + 1] - p[2 * a + 1]) - (p[2 * b + 1] - p[2 * a + 1]) * (p[2 * c] - p[2 * a])) / 2, 0);
  const skinner = new Skinner(rest, 2, bones, values, 2);
  const out = new Float32Array(rest.length);
  const kept = {};
  for (const mode of ["linear", "dualComplex"]) {
    skinner.skin(transforms, out, mode);
    kept[mode] = area(out) / area(rest);
  }
  skinner.free();
  return kept;
}
const elbow = elbowArea();

const fmt = (x) => x.toFixed(2);
console.log("| vertices | floor ns/v | plain JS ns/v | wasm scalar ns/v | wasm SIMD ns/v | SIMD to view ns/v | dual-complex ns/v | SIMD / floor | to view / floor | plain JS / SIMD |");
console.log("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
for (const r of results) {
  const n = r.nsPerVertex;
  console.log(`| ${r.vertices} | ${fmt(n.memcpyFloor)} | ${fmt(n.plainJs)} | ${fmt(n.wasmScalar)} | ${fmt(n.wasmSimd)} | ${fmt(n.wasmSimdToView)} | ${fmt(n.wasmDualComplex)} | ${fmt(r.simdVsFloor)} | ${fmt(r.simdToViewVsFloor)} | ${fmt(r.plainJsVsSimd)} |`);
}
console.log(`\nElbow area kept (90-degree bend, 20 px blend): linear blend ${elbow.linear.toFixed(3)}, dual-complex ${elbow.dualComplex.toFixed(3)}`);
const jsonAt = process.argv.indexOf("--json");
if (jsonAt > 0) writeFileSync(process.argv[jsonAt + 1], `${JSON.stringify({ skinning: results, elbowAreaKept: elbow }, null, 2)}\n`);
