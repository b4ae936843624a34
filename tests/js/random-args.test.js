// Every public entry point of the JS API on random arguments (fixed seed): wrong types,
// NaN and huge numbers, holes, typed arrays of the wrong kind or size, objects nested in
// the wrong places, a Proxy and a getter that throw, and near-valid skeletons, poses, clips,
// options and brush strokes. Each call must return or throw an `Error` with one of the
// documented codes — never `INTERNAL` (a wasm panic) or an uncoded error — and a call that
// fails must leave the rig exactly as it was. The bindings read JS values by hand
// (src/wasm), so this is where a forgotten check would show.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { test } from "node:test";
import { Rig, Skinner, decodePng, maskFromPng, maskFromRgba } from "sprite-rig";
import { pngBytes } from "./helpers/fixtures.js";

const CODES = new Set(["BAD_ARGUMENT", "BAD_OPTION", "BAD_POSE", "BAD_IMAGE", "BAD_DOCUMENT", "BAD_SKELETON", "NOT_FOUND", "LIMIT"]);
// The cat at 64x64 (every 4th pixel) and its skeleton scaled to it: each call stays quick.
const SCALE = 4;
const fullSkeleton = JSON.parse(readFileSync(new URL("../skeletons/cat.json", import.meta.url), "utf8"));
const skeletonJson = { bones: fullSkeleton.bones.map((b) => ({ ...b, head: b.head.map((v) => v / SCALE), tail: b.tail.map((v) => v / SCALE), ...(b.smoothness && { smoothness: b.smoothness / SCALE }) })) };
const boneNames = skeletonJson.bones.map((b) => b.name);
const small = (() => {
  const full = decodePng(pngBytes("cat.png"));
  const [w, h] = [full.width / SCALE, full.height / SCALE];
  const rgba = new Uint8Array(w * h * 4);
  for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) rgba.set(full.rgba.subarray(((y * SCALE) * full.width + x * SCALE) * 4, ((y * SCALE) * full.width + x * SCALE) * 4 + 4), (y * w + x) * 4);
  return { rgba, w, h };
})();
/** The small cat as PNG bytes (the image its document embeds). */
const catPng = (() => {
  const rig = Rig.fromRgba(small.rgba, small.w, small.h, {});
  const png = Buffer.from(JSON.parse(rig.save()).images[0].png, "base64");
  rig.free();
  return new Uint8Array(png);
})();

/** splitmix32-style generator, fixed seed. */
function generator(seed) {
  let s = seed >>> 0;
  const next = () => {
    s = (s + 0x9e3779b9) >>> 0;
    let z = s;
    z = Math.imul(z ^ (z >>> 16), 0x85ebca6b) >>> 0;
    z = Math.imul(z ^ (z >>> 13), 0xc2b2ae35) >>> 0;
    return (z ^ (z >>> 16)) >>> 0;
  };
  const below = (n) => next() % n;
  const pick = (xs) => xs[below(xs.length)];
  return { next, below, pick };
}

/** Thrown by the hostile values below; may come back out unchanged. */
class UserError extends Error {}
const hostileProxy = new Proxy({}, { get() { throw new UserError("proxy get"); }, has() { throw new UserError("proxy has"); }, ownKeys() { throw new UserError("proxy keys"); } });
const hostileGetter = Object.defineProperty({}, "bones", { get() { throw new UserError("getter"); }, enumerable: true });

const NUMBERS = [0, -0, 1, -1, 0.5, 3, 7, 255, 256, 1e6, 2 ** 31, 2 ** 32, 2 ** 53, 1e300, -1e300, NaN, Infinity, -Infinity, 1e-320];
const STRINGS = ["", "x", "{", "[]", "null", '{"bones": 5}', '{"bones": [{"name": "a"}]}', ...boneNames, "sprite", "linear", "dualComplex", "chamfer", "a".repeat(5000)];

/** A random JS value, nested at most `depth` deep. */
function value(g, depth = 2) {
  switch (g.below(depth > 0 ? 12 : 7)) {
    case 0: return g.pick([undefined, null, true, false]);
    case 1: case 2: return g.pick(NUMBERS);
    case 3: return g.pick(STRINGS);
    case 4: return g.pick([new Uint8Array(0), new Uint8Array(7), new Uint8Array(4 * 16), new Float32Array(3), new Float32Array(6 * 4), new Float64Array(2), new Uint8ClampedArray(4), new Uint32Array(3), new Int16Array(2)]);
    case 5: return g.pick([hostileProxy, hostileGetter, Object.create(null), new Date(0), new Map(), () => 1, Symbol("s"), 1n, [, , 1]]);
    case 6: return g.pick([[0, 0], [NaN, 1], [1, 2, 3], [1e39, 0], ["1", "2"], []]);
    case 7: return Array.from({ length: g.below(4) }, () => value(g, depth - 1));
    default: {
      const keys = ["bones", "name", "head", "tail", "parent", "smoothness", "rotate", "translate", "scale", "duration", "time", "value", "interpolation", "target", "center", "radius", "strength", "bone", "mode", "influences", "metric", "tolerance", "minAngle", "vertexBudget", "format", "layers", ...boneNames];
      const o = {};
      for (let i = g.below(4); i >= 0; i--) o[g.pick(keys)] = value(g, depth - 1);
      return o;
    }
  }
}

/** A near-valid argument of each kind, one field or element spoiled now and then. */
function nearValid(g, kind) {
  const v = value(g, 1);
  const bone = g.pick(boneNames);
  const maybe = (good) => (g.below(3) === 0 ? v : good);
  const key = g.below(3) === 0 ? g.pick(STRINGS) : bone; // a property key must be a string
  switch (kind) {
    case "skeleton": {
      const bones = skeletonJson.bones.map((b) => ({ ...b }));
      const b = bones[g.below(bones.length)];
      b[g.pick(["name", "head", "tail", "parent", "smoothness", "extra"])] = v;
      if (g.below(4) === 0) {
        try {
          return JSON.stringify({ bones }); // as text, when it can be written
        } catch {
          return { bones };
        }
      }
      return { bones };
    }
    case "pose": return { bones: { [key]: { [g.pick(["rotate", "translate", "scale", "shear"])]: v } } };
    case "clip": return { name: maybe("c"), duration: maybe(1), bones: { [key]: { rotate: [{ time: maybe(0), value: maybe(10), interpolation: maybe("linear") }] } } };
    case "ik": return { bones: maybe([bone]), target: maybe([10, 10]), [g.pick(["mix", "bendClockwise", "stretch", "maxIterations", "tolerance"])]: v };
    case "brush": return { bone: maybe(bone), mode: maybe(g.pick(["set", "add", "subtract", "smooth"])), center: maybe([25, 25]), radius: maybe(6), strength: maybe(0.5), [g.pick(["value", "extra"])]: v };
    case "meshOptions": return { [g.pick(["tolerance", "minAngle", "vertexBudget", "minIslandArea", "minHoleArea", "keepHoles", "threshold", "maxTriangleArea", "minVertexSpacing", "spacing", "typo"])]: v };
    case "weightOptions": return { [g.pick(["smoothness", "influences", "epsilon", "metric", "mode", "smoothing", "typo"])]: v };
    default: return v;
  }
}

const skinner = new Skinner(new Float32Array([0, 0, 4, 0, 0, 4]), 2, new Uint16Array([0, 1, 0, 1, 1, 0]), new Float32Array([0.5, 0.5, 1, 0, 0.25, 0.75]), 2);
/** Two bones' affine transforms, now and then with a NaN or a huge entry. */
const transforms = (g) => Float32Array.from({ length: 12 }, (_, i) => (g.below(20) === 0 ? g.pick([NaN, 1e30, -Infinity]) : [1, 0, 0, 1, 0, 0][i % 6] + (g.below(100) - 50) / 100));

/** [name, whether it may change the rig, the call on an argument list, valid arguments]. */
const CALLS = [
  ["remesh", true, (r, a) => r.remesh(...a), (g) => [nearValid(g, "meshOptions")]],
  ["setSkeleton", true, (r, a) => r.setSkeleton(...a), (g) => [nearValid(g, "skeleton")]],
  ["computeWeights", true, (r, a) => r.computeWeights(...a), (g) => [nearValid(g, "weightOptions")]],
  ["computeLayerWeights", true, (r, a) => r.computeLayerWeights(...a), (g) => [g.below(4) ? [0] : [g.below(3), 0], g.below(2) ? {} : nearValid(g, "weightOptions")]],
  ["setClip", true, (r, a) => r.setClip(...a), (g) => [nearValid(g, "clip")]],
  ["addLayerPng", true, (r, a) => r.addLayerPng(...a), (g) => [`layer${g.below(1000)}`, catPng]],
  ["splitIslands", true, (r, a) => r.splitIslands(...a), (g) => [g.below(2)]],
  ["setLayerBones", true, (r, a) => r.setLayerBones(...a), (g) => [0, g.below(2) ? [g.pick(boneNames)] : null]],
  ["setLayerDisplay", true, (r, a) => r.setLayerDisplay(...a), (g) => [0, g.below(5), g.below(2) === 0]],
  ["moveBone", true, (r, a) => r.moveBone(...a), (g) => [g.pick(boneNames), [20 + g.below(10), 25], [32, 28 + g.below(10)]]],
  ["paintWeights", true, (r, a) => r.paintWeights(...a), (g) => [nearValid(g, "brush"), 0]],
  ["lockedBones", true, (r, a) => { r.lockedBones = a[0]; }, (g) => [g.below(2) ? [g.pick(boneNames)] : []]],
  ["skinning", true, (r, a) => { r.skinning = a[0]; }, (g) => [g.pick(["linear", "dualComplex"])]],
  ["skin", false, (r, a) => r.skin(...a), (g) => [nearValid(g, "pose"), 0, null]],
  ["skinClip", false, (r, a) => r.skinClip(...a), (g) => ["wag", g.below(100) / 50, 0, null]],
  ["sampleClip", false, (r, a) => r.sampleClip(...a), (g) => ["wag", g.below(100) / 50]],
  ["poseBones", false, (r, a) => r.poseBones(...a), (g) => [nearValid(g, "pose")]],
  ["solveIk", false, (r, a) => r.solveIk(...a), (g) => [nearValid(g, "pose"), nearValid(g, "ik")]],
  ["mesh", false, (r, a) => r.mesh(...a), () => [0]],
  ["weights", false, (r, a) => r.weights(...a), () => [0]],
  ["quality", false, (r, a) => r.quality(...a), () => [0]],
  ["distanceField", false, (r, a) => r.distanceField(...a), (g) => [g.pick(boneNames), 0, g.pick(["chamfer", "manhattan", "straightLine"])]],
  ["renderPose", false, (r, a) => r.renderPose(...a), (g) => [nearValid(g, "pose"), g.pick([0.1, 0.25, 0.5])]],
  ["suggestSkeleton", false, (r, a) => r.suggestSkeleton(...a), (g) => [{ boneCount: 1 + g.below(8) }]],
  ["exportSpine", false, (r, a) => r.exportSpine(...a), () => ["cat"]],
  ["exportGltf", false, (r, a) => r.exportGltf(...a), () => ["cat"]],
  ["fromJSON", false, (r, a) => Rig.fromJSON(...a).free(), (g, r) => [g.below(2) ? r.save() : { ...JSON.parse(r.save()), [g.pick(["width", "layers", "skeleton", "clips", "options", "version", "skinning"])]: value(g) }]],
  ["fromPng", false, (r, a) => Rig.fromPng(...a).free(), (g) => [catPng, nearValid(g, "meshOptions")]],
  ["fromRgba", false, (r, a) => Rig.fromRgba(...a).free(), () => [new Uint8Array(16 * 16 * 4).fill(255), 16, 16, {}]],
  ["maskFromRgba", false, (r, a) => maskFromRgba(...a), () => [new Uint8Array(64).fill(255), 4, 4, 128]],
  ["maskFromPng", false, (r, a) => maskFromPng(...a), () => [catPng, 128]],
  ["decodePng", false, (r, a) => decodePng(...a), () => [catPng]],
  ["Skinner", false, (r, a) => new Skinner(...a).free(), () => [new Float32Array([0, 0, 4, 0, 0, 4]), 1, new Uint16Array(3), new Float32Array([1, 1, 1]), 1]],
  // A three-vertex, two-bone skinner; transforms are 6 floats per bone.
  ["Skinner.skin", false, (r, a) => skinner.skin(...a), (g) => [transforms(g), new Float32Array(6), g.pick(["linear", "dualComplex", undefined])]],
  ["Skinner.skinToView", false, (r, a) => skinner.skinToView(...a), (g) => [transforms(g), g.pick(["linear", "dualComplex", undefined])]],
  ["Skinner.skinScalar", false, (r, a) => skinner.skinScalar(...a), (g) => [transforms(g), new Float32Array(6)]],
];

/** The cat with its skeleton, weights and a clip. */
function rigged() {
  const rig = Rig.fromPng(catPng, {});
  rig.setSkeleton(skeletonJson);
  rig.computeWeights({});
  rig.setClip({ name: "wag", duration: 1, bones: { [boneNames[0]]: { rotate: [{ time: 0, value: -20 }, { time: 0.5, value: 20 }] } } });
  return rig;
}

/** After a change: every layer's weights are finite, in 0..1 and sum to 1 (0 for a vertex
 * no bone reaches), and save, load, save gives the same text. */
function checkRig(rig, what) {
  for (let layer = 0; layer < rig.layerCount; layer++) {
    const w = rig.weights(layer);
    if (!w) continue;
    const k = w.influences;
    assert.equal(w.values.length, k * (rig.mesh(layer).positions.length / 2), `${what}: weights per vertex`);
    for (let v = 0; v < w.values.length; v += k) {
      let sum = 0;
      for (let j = v; j < v + k; j++) {
        assert.ok(w.values[j] >= 0 && w.values[j] <= 1 + 1e-6, `${what}: weight ${w.values[j]}`);
        sum += w.values[j];
      }
      assert.ok(sum === 0 || Math.abs(sum - 1) < 1e-4, `${what}: layer ${layer} vertex ${v / k} sums to ${sum}`);
    }
  }
  const saved = rig.save();
  const again = Rig.fromJSON(saved);
  assert.equal(again.save(), saved, `${what}: save, load, save differs`);
  again.free();
}

const state = (rig) => JSON.stringify([rig.save(), rig.layerNames, rig.lockedBones, rig.skinning, Array.from(rig.drawOrder())]);

test("random arguments to every entry point give a result or a coded error, and a failure changes nothing", () => {
  const g = generator(0x5eed2026);
  let rig = rigged();
  let before = state(rig);
  const seen = new Map();
  for (let i = 0; i < 3000; i++) {
    const [name, changes, call, valid] = g.pick(CALLS);
    // Valid arguments, or with one of them replaced by a random value, or cut short.
    const args = valid(g, rig);
    const spoil = g.below(4);
    if (spoil === 1 || spoil === 2) args[g.below(args.length)] = value(g);
    if (spoil === 3) args.length = g.below(args.length);
    const tally = seen.get(name) ?? { ok: 0, failed: 0 };
    seen.set(name, tally);
    try {
      call(rig, args);
      tally.ok++;
      if (changes) {
        before = state(rig);
        checkRig(rig, `call ${i} (${name})`);
      }
    } catch (e) {
      tally.failed++;
      if (!(e instanceof UserError)) {
        assert.ok(e instanceof Error, `call ${i} (${name}) threw a non-Error: ${String(e)}`);
        assert.notEqual(e.code, "INTERNAL", `call ${i} (${name}) reached a panic: ${e.message}`);
        assert.ok(CODES.has(e.code), `call ${i} (${name}) threw ${e.name} without a documented code: ${e.message}`);
        assert.ok(e.message.length > 0);
      }
      assert.equal(state(rig), before, `call ${i} (${name}) failed and changed the rig`);
    }
    // Now and then start again from the full rig, so calls keep meeting weights and clips.
    if (i % 250 === 249) {
      rig.free();
      rig = rigged();
      before = state(rig);
    }
  }
  // Every entry point was reached, and the near-valid arguments got some calls through: a
  // floor for the generator. About a quarter of the calls succeed (826 of 3000 before
  // computeLayerWeights, 791 with it): which ones moves with the random stream, by dozens
  // per entry point.
  for (const [name] of CALLS) assert.ok(seen.has(name), name);
  const ok = [...seen.values()].reduce((a, t) => a + t.ok, 0);
  assert.ok(ok > 600, `only ${ok} calls succeeded`);
});

test("a number or an object where a string goes is BAD_ARGUMENT, and wasm memory stays sound", () => {
  // wasm-bindgen's glue for a string parameter copied such a value unchecked and corrupted
  // memory ("memory access out of bounds" from then on, on every object).
  const rig = rigged();
  const saved = rig.save();
  for (const bad of [42, {}, true, [1], Symbol("s")]) {
    for (const call of [
      () => rig.sampleClip(bad, 0),
      () => rig.skinClip(bad, 0),
      () => rig.moveBone(bad, [1, 1], [2, 2]),
      () => rig.distanceField(bad),
      () => rig.distanceField(boneNames[0], 0, bad),
      () => rig.addLayerPng(bad, catPng),
      () => rig.exportGltf(bad),
      () => { rig.skinning = bad; },
    ]) {
      assert.throws(call, (e) => e instanceof Error && (e.code === "BAD_ARGUMENT" || e.code === "BAD_OPTION"));
    }
  }
  assert.equal(rig.save(), saved);
  assert.ok(Rig.fromJSON(saved).mesh().positions.length > 0, "the module still works");
});

test("a proxy or getter that throws inside a call leaves the rig usable", () => {
  // An exception thrown through a Rust method (Object.keys on a proxy, `length` of a fake
  // Float32Array) left the rig borrowed: "recursive use of an object" on every later call.
  const rig = rigged();
  const fakeOut = Object.defineProperty({}, "length", { get() { throw new UserError("length"); } });
  const calls = [
    () => rig.suggestSkeleton(hostileProxy),
    () => rig.skin({}, 0, fakeOut),
    () => rig.skinClip("wag", 0, 0, fakeOut),
    () => rig.moveBone(boneNames[0], new Proxy([1, 2], { get() { throw new UserError("get"); } }), [3, 4]),
  ];
  for (const call of calls) {
    assert.throws(call);
    assert.equal(rig.skin({}).length, rig.mesh().positions.length, "the rig still answers");
    rig.skinning = "dualComplex"; // a method that borrows the rig mutably still can
    rig.skinning = "linear";
  }
});

test("the .d.ts ErrorCode type names every code the bindings and the guard throw", () => {
  const read = (path) => readFileSync(new URL(`../../${path}`, import.meta.url), "utf8");
  const thrown = new Set();
  for (const file of ["src/wasm/mod.rs", "src/wasm/rig.rs", "src/wasm/skin.rs", "src/wasm/image.rs", "js/guard.js"]) {
    for (const [, code] of read(file).matchAll(/"((?:BAD|NOT|LIMIT|FREED|INTERNAL)[A-Z_]*)"/g)) thrown.add(code);
  }
  const union = read("pkg/sprite_rig.d.ts").match(/export type ErrorCode = ([^;]+);/)[1];
  const declared = new Set([...union.matchAll(/"([A-Z_]+)"/g)].map((m) => m[1]));
  assert.deepEqual([...thrown].sort(), [...declared].sort());
  for (const code of CODES) assert.ok(declared.has(code), code);
});

test("the entries' .d.ts declare exactly what they export, with every options argument optional", async () => {
  // Regression: "types" pointed at the raw bindings' declarations, which also declare the
  // init functions the entries call themselves (default, initSync, start, takePanicMessage),
  // and declared the options of fromPng, fromRgba, remesh, computeWeights and
  // suggestSkeleton as required.
  const pkg = JSON.parse(readFileSync(new URL("../../package.json", import.meta.url), "utf8"));
  const entries = [
    [".", await import("sprite-rig")],
    ["./runtime", await import("sprite-rig/runtime")],
  ];
  for (const [entry, module] of entries) {
    const dts = readFileSync(new URL(`../../${pkg.exports[entry].types}`, import.meta.url), "utf8");
    const declared = [...dts.matchAll(/^export (?:declare )?(?:default )?(?:function|class|const)\s+(\w+)/gm)].map((m) => m[1]);
    assert.ok(!/^export default/m.test(dts), `${entry}: no default export`);
    assert.deepEqual(declared.sort(), Object.keys(module).sort(), entry);
  }
  const full = readFileSync(new URL(`../../${pkg.exports["."].types}`, import.meta.url), "utf8");
  for (const signature of ["static fromPng(png: Uint8Array, meshOptions?: MeshOptions)", "static fromRgba(rgba: Uint8Array | Uint8ClampedArray, width: number, height: number, meshOptions?: MeshOptions)", "remesh(meshOptions?: MeshOptions | null)", "computeWeights(weightOptions?: WeightOptions)", "suggestSkeleton(options?: SuggestOptions)"]) {
    assert.ok(full.includes(signature), signature);
  }
});
