// Weights benchmark, wasm in node. Every weighting is shown as a multiple of baselines timed
// in the same run:
// - the seed's reference algorithm: one full-image 4-neighbour breadth-first pass per bone
//   (`distanceField(bone, 0, "manhattan")` for each bone in turn; each call also copies its
//   field out to JS, timed separately as `fieldCopyMs`),
// - one bone's full-image chamfer pass (`distanceField(bone)`),
// - the same rig weighted with one bone.
// Scenes: the t-rex upscaled to 256², 1024² (32 and 64 bones) and 2048² with its 8
// hand-placed bones padded with point bones (mesh spacing side / 32), plus moving one bone;
// and each of the eight sprites at 1024² with its own skeleton padded to 32 bones (default
// mesh options; the mesh timed too, for the full auto-rig). One smoothness for all bones
// (16 px at 256², scaled). Medians; the figures of one scene are timed round by round
// (interleaved), so load changes on the shared machine hit them alike.
//   node bench/weights.js [--json out.json]
import { writeFileSync } from "node:fs";
import { Rig } from "sprite-rig";
import { SPRITES, jsonOut, loadSkeleton, loadSprite, scaledSkeleton, time, timeInterleaved, upscaleSquare } from "./lib/scenes.js";

/**
 * The reference weighting: one Manhattan pass per bone of the rig's skeleton. Returns the
 * function to time and the factor its time is multiplied by: with `every` > 1 only every
 * `every`-th bone's pass is run (each pass covers the whole image, so passes cost alike)
 * and the time is scaled to all bones, to keep the 2048² scene's 64 passes short.
 */
function referencePasses(rig, every = 1) {
  const names = rig.skeleton().bones.map((b) => b.name).filter((_, i) => i % every === 0);
  const scale = rig.skeleton().bones.length / names.length;
  return {
    scale,
    timed: names.length,
    run: () => {
      for (const name of names) rig.distanceField(name, 0, "manhattan");
    },
  };
}

/** ms to copy one w x h field in JS (the copy-out each `distanceField` call includes). */
function fieldCopyMs(side, runs) {
  const field = new Float32Array(side * side);
  return time(() => field.slice(), Math.max(runs, 5));
}

// The t-rex table.
const trex = loadSprite("t-rex");
const trexBones = loadSkeleton("t-rex");
const rows = [];
// [side, bones, timed rounds, more bones timed in the same rounds on a second rig (0: none),
// an untimed warm-up round first, every how many bones a reference pass is timed]
for (const [side, count, runs, more, warmUp, every] of [[256, 12, 15, 0, true, 1], [1024, 32, 5, 64, true, 1], [1024, 64, 3, 0, false, 1], [2048, 64, 1, 0, true, 4]]) {
  const scene = upscaleSquare(trex, side);
  const smoothness = 16 * scene.scale;
  const rig = Rig.fromRgba(scene.rgba, side, side, { spacing: side / 32 });
  const vertices = rig.mesh().positions.length / 2;
  rig.setSkeleton(scaledSkeleton(trexBones, scene, count));
  // The one-bone baseline on its own rig (same image and mesh), so all figures can be
  // timed round by round.
  const single = Rig.fromRgba(scene.rgba, side, side, { spacing: side / 32 });
  single.setSkeleton(scaledSkeleton(trexBones, scene, 1));
  // Live re-weighting: right after each full weighting, move one bone (a leg) by a few
  // pixels, back and forth from round to round; only what it changes is recomputed.
  const leg = rig.skeleton().bones.find((b) => b.name === "leg_l") ?? rig.skeleton().bones[1];
  let flip = 1;
  // The bone-count comparison: the same image and mesh with `more` bones, in the same rounds.
  const bigger = more ? Rig.fromRgba(scene.rgba, side, side, { spacing: side / 32 }) : null;
  bigger?.setSkeleton(scaledSkeleton(trexBones, scene, more));
  const reference = referencePasses(rig, every);
  const t = timeInterleaved({
    ...(bigger ? { more: () => bigger.computeWeights({ smoothness }) } : {}),
    pass: () => rig.distanceField("body"),
    one: () => single.computeWeights({ smoothness }),
    all: () => rig.computeWeights({ smoothness }),
    move: () => {
      flip = -flip;
      const d = flip * 3 * scene.scale;
      rig.moveBone(leg.name, [leg.head[0] + d, leg.head[1]], [leg.tail[0] + d, leg.tail[1]]);
    },
    reference: reference.run,
  }, runs, { warmUp });
  const referenceMs = t.reference * reference.scale;
  rows.push({ size: side, bones: count, vertices, runs, warmUp, onePassMs: t.pass, oneBoneWeightsMs: t.one, allBonesMs: t.all, referenceMs, referencePassesTimed: reference.timed, fieldCopyMs: fieldCopyMs(side, runs), moveOneBoneMs: t.move, ratioToPass: t.all / t.pass, ratioToOneBone: t.all / t.one, ratioToReference: t.all / referenceMs, moveVsFull: t.move / t.all, ...(bigger ? { moreBones: more, moreBonesMs: t.more, moreBonesVsAll: t.more / t.all } : {}) });
  bigger?.free();
  single.free();
  rig.free();
}

// Each sprite at 1024², its own skeleton padded to 32 bones. No warm-up round: the t-rex
// scenes above ran the same code at 1024² and larger.
const perSprite = [];
for (const name of SPRITES) {
  const scene = upscaleSquare(loadSprite(name), 1024);
  const smoothness = 16 * scene.scale;
  const rig = Rig.fromRgba(scene.rgba, 1024, 1024, {});
  const vertices = rig.mesh().positions.length / 2;
  const skeleton = scaledSkeleton(loadSkeleton(name), scene, 32);
  rig.setSkeleton(skeleton);
  const first = skeleton.bones[0].name;
  // Remeshing drops the weights; the weighting after it in each round computes them again.
  const t = timeInterleaved({
    mesh: () => rig.remesh({}),
    pass: () => rig.distanceField(first),
    all: () => rig.computeWeights({ smoothness }),
    reference: referencePasses(rig).run,
  }, 3, { warmUp: false });
  const [mesh, pass, all, reference] = [t.mesh, t.pass, t.all, t.reference];
  perSprite.push({ sprite: name, size: 1024, bones: 32, handPlacedBones: loadSkeleton(name).bones.length, vertices, meshMs: mesh, onePassMs: pass, weightsMs: all, referenceMs: reference, ratioToPass: all / pass, ratioToReference: all / reference, autoRigVsReference: (mesh + all) / reference });
  rig.free();
}

const f = (x, d = 1) => x.toFixed(d);
console.log("| image | bones | vertices | one pass ms | one-bone weights ms | all bones ms | reference ms | / one pass | / one-bone weights | / reference | move one bone ms | move / all |");
console.log("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
for (const r of rows) {
  if (r.moreBones) console.log(`(${r.size}²: ${r.moreBones} bones in the same rounds ${f(r.moreBonesMs)} ms, ${f(r.moreBonesVsAll, 2)}x the ${r.bones}-bone time)`);
  console.log(`| ${r.size}² | ${r.bones} | ${r.vertices} | ${f(r.onePassMs)} | ${f(r.oneBoneWeightsMs)} | ${f(r.allBonesMs)} | ${f(r.referenceMs)} | ${f(r.ratioToPass)}x | ${f(r.ratioToOneBone)}x | ${f(r.ratioToReference, 2)}x | ${f(r.moveOneBoneMs)} | ${f(r.moveVsFull, 3)} |`);
}
console.log("\n| sprite (1024², 32 bones) | vertices | mesh ms | one pass ms | weights ms | reference ms | / one pass | / reference | (mesh + weights) / reference |");
console.log("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
for (const r of perSprite) console.log(`| ${r.sprite} | ${r.vertices} | ${f(r.meshMs)} | ${f(r.onePassMs)} | ${f(r.weightsMs)} | ${f(r.referenceMs)} | ${f(r.ratioToPass)}x | ${f(r.ratioToReference, 2)}x | ${f(r.autoRigVsReference, 2)}x |`);
const out = jsonOut();
if (out) writeFileSync(out, `${JSON.stringify({ weights: rows, weightsPerSprite: perSprite }, null, 2)}\n`);
