// Whole-package A/B in one node process: two builds of pkg/ (e.g. main's and an experiment's),
// each workload timed for both in every round, rounds alternating the order. Prints each
// workload's median ms per build and the median of the rounds' ratios B / A. First checks that
// both builds save the same documents, skin to the same bits and export the same bytes.
//   node bench/ab.js PKG_A PKG_B [rounds]
import { readFileSync } from "node:fs";
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";
import { SPRITES, loadSprite, loadSkeleton, upscaleSquare, scaledSkeleton } from "./lib/scenes.js";
import { randomScene } from "./lib/plain-skin.js";

const [dirA, dirB] = process.argv.slice(2, 4);
if (!dirA || !dirB) {
  console.error("usage: node bench/ab.js PKG_A PKG_B [rounds]");
  process.exit(2);
}
const rounds = Number(process.argv[4] ?? 9);
async function load(dir) {
  const m = await import(pathToFileURL(resolve(dir, "sprite_rig.js")).href);
  m.initSync({ module: readFileSync(resolve(dir, "sprite_rig_bg.wasm")) });
  return m;
}
const builds = { A: await load(dirA), B: await load(dirB) };
const median = (xs) => [...xs].sort((a, b) => a - b)[xs.length >> 1];

const trex = loadSprite("t-rex");
const trex1024 = upscaleSquare(trex, 1024);
const trexBones = scaledSkeleton(loadSkeleton("t-rex"), trex1024, 32);
const sprites = SPRITES.map((n) => ({ n, s: loadSprite(n), png: readFileSync(new URL(`../tests/fixtures/${n}.png`, import.meta.url)) }));
const skin = randomScene({ vertices: 100_000, bones: 32, k: 4 });

function workloads(m) {
  const rig = m.Rig.fromRgba(trex1024.rgba, 1024, 1024, { spacing: 32 });
  rig.setSkeleton(trexBones);
  const docs = sprites.map(({ png }) => m.Rig.fromPng(png, {}).save());
  const sugg = sprites.map(({ png }) => m.Rig.fromPng(png, {}));
  const leg = trexBones.bones[1];
  let d = 0;
  const sk = new m.Skinner(skin.rest, 4, skin.bones, skin.values, 32);
  const out = new Float32Array(200_000);
  return {
    skin100k: () => sk.skin(skin.transforms, out, "linear"),
    weights1024x32: () => rig.computeWeights({ smoothness: 32 }),
    moveBone: () => {
      d = d ? 0 : 3;
      rig.moveBone(leg.name, [leg.head[0] + d, leg.head[1]], [leg.tail[0] + d, leg.tail[1]]);
    },
    remesh1024: () => rig.remesh({}),
    fromPng8: () => sprites.forEach(({ png }) => m.Rig.fromPng(png, {}).free()),
    json8: () => docs.forEach((doc) => { const r = m.Rig.fromJSON(doc); r.save(); r.free(); }),
    suggest8: () => sugg.forEach((r) => r.suggestSkeleton({})),
    export8: () => docs.forEach((doc) => { const r = m.Rig.fromJSON(doc); r.exportSpine(); r.exportGlb(); r.free(); }),
  };
}
// Same results first: a build that is faster because it computes something else is no result.
{
  const outputs = (m) => {
    const hash = [];
    for (const { png } of sprites) {
      const r = m.Rig.fromPng(png, {});
      r.setSkeleton(r.suggestSkeleton({}));
      r.computeWeights({});
      hash.push(r.save(), Buffer.from(r.exportGlb()).toString("base64"), r.exportSpine().json);
      r.free();
    }
    const sk = new m.Skinner(skin.rest, 4, skin.bones, skin.values, 32);
    const out = new Float32Array(200_000);
    sk.skin(skin.transforms, out, "linear");
    sk.free();
    hash.push(Buffer.from(out.buffer).toString("base64"));
    return hash;
  };
  const [a, b] = [outputs(builds.A), outputs(builds.B)];
  const differ = a.findIndex((x, i) => x !== b[i]);
  if (differ >= 0) throw new Error(`the two builds give different results (output ${differ})`);
}
const w = { A: workloads(builds.A), B: workloads(builds.B) };
const keys = Object.keys(w.A);
const samples = Object.fromEntries(keys.map((k) => [k, { A: [], B: [] }]));
for (const k of keys) for (const b of ["A", "B"]) w[b][k]();
for (let r = 0; r < rounds; r++) {
  for (const k of keys) {
    for (const b of r % 2 ? ["A", "B"] : ["B", "A"]) {
      const t0 = performance.now();
      w[b][k]();
      samples[k][b].push(performance.now() - t0);
    }
  }
}
for (const k of keys) {
  const a = median(samples[k].A);
  const b = median(samples[k].B);
  const ratios = samples[k].A.map((x, i) => samples[k].B[i] / x);
  console.log(`${k.padEnd(16)} A ${a.toFixed(2).padStart(9)} ms  B ${b.toFixed(2).padStart(9)} ms  B/A ${median(ratios).toFixed(3)}`);
}
