// Weights benchmark, wasm in node: computeWeights for 12, 32 and 64 bones on the t-rex
// upscaled to 256, 1024 and 2048 px, as a multiple of two baselines timed in the same run:
// one bone's full-image distance pass (`distanceField`), and the same rig weighted with one
// bone. Medians.
//   node bench/weights.js [--json out.json]
import { readFileSync, writeFileSync } from "node:fs";
import { PNG } from "pngjs";
import { Rig } from "sprite-rig";

const source = PNG.sync.read(readFileSync(new URL("../tests/fixtures/t-rex.png", import.meta.url)));
const bones8 = JSON.parse(readFileSync(new URL("../tests/skeletons/t-rex.json", import.meta.url), "utf8")).bones;

function upscale(size) {
  const rgba = new Uint8Array(size * size * 4);
  for (let y = 0; y < size; y++) {
    for (let x = 0; x < size; x++) {
      const sx = Math.floor((x * source.width) / size);
      const sy = Math.floor((y * source.height) / size);
      rgba.set(source.data.subarray((sy * source.width + sx) * 4, (sy * source.width + sx) * 4 + 4), (y * size + x) * 4);
    }
  }
  return rgba;
}

/** The 8 hand-placed bones scaled to `size`, plus point bones on opaque pixels up to `count`;
 * one smoothness for all (16 px at 256), the condition for re-weighting one moved bone fast. */
function skeleton(size, count, rgba) {
  const k = size / 256;
  const bones = bones8.slice(0, count).map((b) => ({ ...b, head: b.head.map((v) => v * k), tail: b.tail.map((v) => v * k), smoothness: 16 * k }));
  let seed = 7;
  while (bones.length < count) {
    seed = (seed * 1103515245 + 12345) % 2147483648;
    const x = seed % size;
    const y = Math.floor(seed / size) % size;
    if (rgba[(y * size + x) * 4 + 3] >= 128) bones.push({ name: `p${bones.length}`, parent: "body", head: [x + 0.5, y + 0.5], tail: [x + 0.5, y + 0.5], smoothness: 16 * k });
  }
  return { bones };
}

function median(xs) {
  const s = [...xs].sort((a, b) => a - b);
  return s[s.length >> 1];
}

function time(fn, runs) {
  fn();
  const samples = [];
  for (let i = 0; i < runs; i++) {
    const t0 = performance.now();
    fn();
    samples.push(performance.now() - t0);
  }
  return median(samples);
}

const rows = [];
for (const [size, count, runs] of [[256, 12, 7], [1024, 32, 3], [2048, 64, 1]]) {
  const rgba = upscale(size);
  const rig = Rig.fromRgba(rgba, size, size, { spacing: size / 32 });
  const vertices = rig.mesh().positions.length / 2;
  rig.setSkeleton(skeleton(size, 1, rgba));
  const pass = time(() => rig.distanceField("body"), runs);
  const one = time(() => rig.computeWeights({ smoothness: 16 * (size / 256) }), runs);
  rig.setSkeleton(skeleton(size, count, rgba));
  const all = time(() => rig.computeWeights({ smoothness: 16 * (size / 256) }), runs);
  // Live re-weighting: move one bone (a leg) back and forth by a few pixels after a full
  // weighting; only what it changes is recomputed.
  rig.computeWeights({ smoothness: 16 * (size / 256) });
  const leg = rig.skeleton().bones.find((b) => b.name === "leg_l") ?? rig.skeleton().bones[1];
  let flip = 1;
  const move = time(() => {
    flip = -flip;
    const d = flip * 3 * (size / 256);
    rig.moveBone(leg.name, [leg.head[0] + d, leg.head[1]], [leg.tail[0] + d, leg.tail[1]]);
  }, Math.max(runs, 5));
  rows.push({ size, bones: count, vertices, onePassMs: pass, oneBoneWeightsMs: one, allBonesMs: all, moveOneBoneMs: move, ratioToPass: all / pass, ratioToOneBone: all / one, moveVsFull: move / all });
  rig.free();
}
console.log("| image | bones | vertices | one pass ms | one-bone weights ms | all bones ms | / one pass | / one-bone weights | move one bone ms | move / all |");
console.log("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
for (const r of rows) {
  console.log(`| ${r.size}² | ${r.bones} | ${r.vertices} | ${r.onePassMs.toFixed(1)} | ${r.oneBoneWeightsMs.toFixed(1)} | ${r.allBonesMs.toFixed(1)} | ${r.ratioToPass.toFixed(1)}x | ${r.ratioToOneBone.toFixed(1)}x | ${r.moveOneBoneMs.toFixed(1)} | ${r.moveVsFull.toFixed(3)} |`);
}
const jsonAt = process.argv.indexOf("--json");
if (jsonAt > 0) writeFileSync(process.argv[jsonAt + 1], `${JSON.stringify({ weights: rows }, null, 2)}\n`);
