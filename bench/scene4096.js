// The 4096² scene, wasm in node: the t-rex upscaled to 4096² (nearest neighbour, aspect
// kept, centred), meshed with the default options and weighted with 64 bones (its 8
// hand-placed bones scaled, padded with point bones), one run each, then the reference
// (one 4-neighbour pass per bone; every 8th bone's pass timed and scaled to 64) for the ratio. Peak memory is measured in child
// processes: the scene's peak RSS (`process.resourceUsage().maxRSS`) minus that of a
// baseline child that only loads the wasm and builds the same 4096² image, and the wasm
// linear memory's size (it only grows, so its size after the weighting is its peak).
//   node bench/scene4096.js [--json out.json]      (runs both children)
//   node bench/scene4096.js --child baseline|scene (one child; prints one JSON line)
import { execFileSync } from "node:child_process";
import { writeFileSync } from "node:fs";
import { Rig } from "sprite-rig";
import * as generated from "../pkg/sprite_rig.js";
import { jsonOut, loadSkeleton, loadSprite, scaledSkeleton, upscaleSquare } from "./lib/scenes.js";

const SIDE = 4096;
const BONES = 64;
/** The reference's passes timed: every this many bones (scaled to all). */
const REFERENCE_EVERY = 8;

/** The wasm instance's linear memory in bytes: `initSync` returns the instance the package
 * entry already created (it only instantiates once). */
function wasmMemoryBytes() {
  const memory = generated.initSync()?.memory;
  return memory instanceof WebAssembly.Memory ? memory.buffer.byteLength : null;
}

const ms = (fn) => {
  const t0 = performance.now();
  fn();
  return performance.now() - t0;
};

function child(kind) {
  const scene = upscaleSquare(loadSprite("t-rex"), SIDE);
  const out = { kind };
  if (kind === "scene") {
    let rig = null;
    out.fromRgbaMs = ms(() => {
      rig = Rig.fromRgba(scene.rgba, SIDE, SIDE, {});
    });
    out.meshMs = ms(() => rig.remesh({}));
    const q = rig.quality();
    Object.assign(out, { vertices: q.vertexCount, triangles: q.triangleCount });
    rig.setSkeleton(scaledSkeleton(loadSkeleton("t-rex"), scene, BONES));
    const smoothness = 16 * scene.scale;
    out.weightsMs = ms(() => rig.computeWeights({ smoothness }));
    out.maxRssBytes = process.resourceUsage().maxRSS * 1024;
    out.wasmMemoryBytes = wasmMemoryBytes();
    // Every 8th bone's pass, scaled to all 64: each pass covers the whole image, so passes
    // cost alike, and all 64 took 66 s of the benchmark's 10 minutes on a slow host.
    const names = rig.skeleton().bones.map((b) => b.name).filter((_, i) => i % REFERENCE_EVERY === 0);
    out.referencePassesTimed = names.length;
    out.referenceMs = ms(() => {
      for (const name of names) rig.distanceField(name, 0, "manhattan");
    }) * (BONES / names.length);
    rig.free();
  } else {
    out.maxRssBytes = process.resourceUsage().maxRSS * 1024;
    out.wasmMemoryBytes = wasmMemoryBytes();
  }
  out.imageBytes = scene.rgba.length;
  console.log(JSON.stringify(out));
}

const childAt = process.argv.indexOf("--child");
if (childAt > 0) {
  child(process.argv[childAt + 1]);
} else {
  const runChild = (kind) => {
    const text = execFileSync(process.execPath, [new URL(import.meta.url).pathname, "--child", kind], { encoding: "utf8", stdio: ["ignore", "pipe", "inherit"] });
    return JSON.parse(text.trim().split("\n").at(-1));
  };
  const baseline = runChild("baseline");
  const scene = runChild("scene");
  const result = {
    side: SIDE,
    bones: BONES,
    sprite: "t-rex",
    vertices: scene.vertices,
    triangles: scene.triangles,
    fromRgbaMs: scene.fromRgbaMs,
    meshMs: scene.meshMs,
    weightsMs: scene.weightsMs,
    referenceMs: scene.referenceMs,
    referencePassesTimed: scene.referencePassesTimed,
    ratioToReference: scene.weightsMs / scene.referenceMs,
    peakRssBytes: scene.maxRssBytes,
    baselineRssBytes: baseline.maxRssBytes,
    peakRssOverBaselineBytes: scene.maxRssBytes - baseline.maxRssBytes,
    wasmMemoryBytes: scene.wasmMemoryBytes,
    baselineWasmMemoryBytes: baseline.wasmMemoryBytes,
    imageBytes: scene.imageBytes,
  };
  const mib = (b) => (b === null ? "n/a" : `${(b / 2 ** 20).toFixed(0)} MiB`);
  console.log(`4096² t-rex, ${BONES} bones: ${result.vertices} vertices, ${result.triangles} triangles; fromRgba ${result.fromRgbaMs.toFixed(0)} ms, mesh ${result.meshMs.toFixed(0)} ms, weights ${result.weightsMs.toFixed(0)} ms, reference ${result.referenceMs.toFixed(0)} ms (${result.ratioToReference.toFixed(2)}x)`);
  console.log(`peak RSS ${mib(result.peakRssBytes)} (baseline child ${mib(result.baselineRssBytes)}, difference ${mib(result.peakRssOverBaselineBytes)}); wasm memory ${mib(result.wasmMemoryBytes)} (baseline ${mib(result.baselineWasmMemoryBytes)})`);
  const out = jsonOut();
  if (out) writeFileSync(out, `${JSON.stringify({ scene4096: result }, null, 2)}\n`);
}
