// The thirteenth session's review of the package API: inputs that left an object borrowed for
// good (a detached or out-of-bounds typed array, a revoked proxy), poses whose finite bone
// transforms still carry vertices past the float range, numbers coerced by the glue, and a
// class check that a prototype swap fooled. Each test failed before its fix.
import assert from "node:assert/strict";
import { spawnSync } from "node:child_process";
import { existsSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { test } from "node:test";
import * as full from "sprite-rig";
import * as runtime from "sprite-rig/runtime";
import { pngBytes, root } from "./helpers/fixtures.js";
import { tempDir } from "./helpers/tmp.js";

const { Rig, decodePng, maskFromPng, maskFromRgba } = full;

/** A typed array of `Kind` whose buffer was transferred away (detached: length 0). */
function detached(Kind, n) {
  const a = new Kind(n);
  structuredClone(a.buffer, { transfer: [a.buffer] });
  return a;
}

/** A fixed-length view of `Kind` out of bounds of its shrunk resizable buffer. */
function outOfBounds(Kind, n) {
  const buffer = new ArrayBuffer(n * Kind.BYTES_PER_ELEMENT, { maxByteLength: 2 * n * Kind.BYTES_PER_ELEMENT });
  const view = new Kind(buffer, 0, n);
  buffer.resize(0);
  return view;
}

function revoked(target = []) {
  const p = Proxy.revocable(target, {});
  p.revoke();
  return p.proxy;
}

function coded(fn, code) {
  assert.throws(fn, (e) => e instanceof Error && e.code === code, `expected ${code}`);
}

const square = () => Rig.fromRgba(new Uint8Array(32 * 32 * 4).fill(255), 32, 32);

test("a detached or out-of-bounds typed array is an empty array: a coded error, and the object stays usable", () => {
  for (const make of [detached, outOfBounds]) {
    const rig = square();
    const before = rig.save();
    coded(() => rig.addLayerPng("x", make(Uint8Array, 8)), "BAD_IMAGE");
    assert.equal(rig.save(), before);
    assert.equal(rig.width, 32);
    rig.free();
    for (const pkg of [full, runtime]) {
      const skinner = new pkg.Skinner(new Float32Array([0, 0, 1, 1]), 1, new Uint16Array([0, 0]), new Float32Array([1, 1]), 1);
      coded(() => skinner.skinToView(make(Float32Array, 6)), "BAD_ARGUMENT");
      coded(() => skinner.skinScalar(make(Float32Array, 6)), "BAD_ARGUMENT");
      assert.deepEqual([...skinner.skinToView(new Float32Array([1, 0, 0, 1, 2, 3]))], [2, 3, 3, 4]);
      coded(() => new pkg.Skinner(make(Float32Array, 4), 1, new Uint16Array([0, 0]), new Float32Array([1, 1]), 1), "BAD_ARGUMENT");
      skinner.free();
    }
  }
});

test("a thousand detached arrays leak nothing: the module keeps working", () => {
  // Each one used to leave its externref slots taken; at call 1,024 the table was full and
  // every later call, valid ones too, failed with INTERNAL "table index is out of bounds".
  for (let i = 0; i < 1100; i++) coded(() => decodePng(detached(Uint8Array, 8)), "BAD_IMAGE");
  assert.equal(decodePng(pngBytes("crab.png")).width > 0, true);
  square().free();
});

test("a revoked proxy where a point or an options object goes is BAD_ARGUMENT, and the rig stays usable", () => {
  const rig = square();
  rig.setSkeleton({ bones: [{ name: "a", head: [2, 16], tail: [30, 16] }] });
  rig.computeWeights();
  const before = rig.save();
  coded(() => rig.moveBone("a", revoked(), [1, 1]), "BAD_ARGUMENT");
  coded(() => rig.moveBone("a", [1, 1], revoked()), "BAD_ARGUMENT");
  coded(() => rig.suggestSkeleton(revoked({})), "BAD_ARGUMENT");
  assert.equal(rig.save(), before);
  rig.moveBone("a", [2, 10], [30, 10]);
  rig.computeWeights();
  rig.free();
});

test("a pose whose finite bone transforms carry vertices past the float range is BAD_POSE everywhere", () => {
  // A root bone at the image origin scaled by 3e38: its matrix is finite, the crab's
  // vertices at x ~ 200 skin to 6e40. skin returned Infinity, `pose --out` wrote nulls.
  const rig = Rig.fromPng(pngBytes("crab.png"));
  rig.setSkeleton({ bones: [{ name: "root", head: [0, 0], tail: [10, 0] }] });
  rig.computeWeights();
  const pose = { bones: { root: { scale: [3e38, 3e38] } } };
  for (const mode of ["linear", "dualComplex"]) {
    rig.skinning = mode;
    coded(() => rig.skin(pose), "BAD_POSE");
    coded(() => rig.skin(pose, 0, new Float32Array(rig.mesh(0).positions.length)), "BAD_POSE");
    coded(() => rig.renderPose(pose), "BAD_POSE");
  }
  rig.skinning = "linear";
  // A bone whose tail alone leaves the range.
  const long = Rig.fromRgba(new Uint8Array(8 * 8 * 4).fill(255), 8, 8);
  long.setSkeleton({ bones: [{ name: "b", head: [0, 0], tail: [8, 0] }] });
  coded(() => long.poseBones({ bones: { b: { scale: [1e38, 1] } } }), "BAD_POSE");
  assert.equal(long.poseBones({ bones: { b: { scale: [1e30, 1] } } }).every(Number.isFinite), true);
  long.free();
  // The same pose moderately scaled still skins.
  assert.equal(rig.skin({ bones: { root: { scale: [2, 2] } } }).every(Number.isFinite), true);
  // The command line: exit 1, one line, no output file.
  const dir = tempDir("sprite-rig-review13-");
  writeFileSync(join(dir, "r.rig.json"), rig.save());
  writeFileSync(join(dir, "pose.json"), JSON.stringify(pose));
  const r = spawnSync(process.execPath, [join(root, "bin/sprite-rig.js"), "pose", join(dir, "r.rig.json"), "--pose", join(dir, "pose.json"), "--out", join(dir, "skinned.json")], { encoding: "utf8" });
  assert.equal(r.status, 1, r.stderr);
  assert.equal(r.stderr.trim().split("\n").length, 1);
  assert.match(r.stderr, /not finite/);
  assert.equal(existsSync(join(dir, "skinned.json")), false);
  rig.free();
});

test("number arguments are never coerced: strings, booleans, arrays and valueOf are BAD_ARGUMENT", () => {
  const rgba = new Uint8Array(16 * 16 * 4).fill(255);
  const png = pngBytes("crab.png");
  let calls = 0;
  const sneaky = { valueOf: () => (calls++, 16) };
  for (const [w, h] of [["16", "16"], [[16], 16], [16, sneaky], [true, 16]]) {
    coded(() => Rig.fromRgba(rgba, w, h), "BAD_ARGUMENT");
    coded(() => maskFromRgba(rgba, w, h), "BAD_ARGUMENT");
  }
  for (const t of ["200", true, [200], sneaky]) {
    coded(() => maskFromPng(png, t), "BAD_ARGUMENT");
    coded(() => maskFromRgba(rgba, 16, 16, t), "BAD_ARGUMENT");
  }
  assert.equal(calls, 0, "valueOf ran");
  // The numbers themselves still work, and a missing threshold is the default.
  assert.equal(maskFromRgba(rgba, 16, 16, 200).threshold, 200);
  assert.equal(maskFromPng(png).threshold, 128);
  assert.equal(maskFromPng(png, null).threshold, 128);
  coded(() => maskFromPng(png, 0), "BAD_OPTION");
  Rig.fromRgba(rgba, 16, 16).free();
});

test("a boxed NaN or Infinity in an options object is refused like a plain one", () => {
  const rgba = new Uint8Array(16 * 16 * 4).fill(255);
  coded(() => Rig.fromRgba(rgba, 16, 16, { threshold: new Number(NaN) }), "BAD_OPTION");
  const rig = square();
  rig.setSkeleton({ bones: [{ name: "a", head: [2, 16], tail: [30, 16] }] });
  coded(() => rig.computeWeights({ smoothness: new Number(Infinity) }), "BAD_OPTION");
  coded(() => rig.skin({ bones: { a: { rotate: new Number(NaN) } } }), "BAD_POSE");
  // A finite boxed number is read as the number, as JSON.stringify reads it.
  rig.computeWeights({ smoothness: new Number(8) });
  assert.equal(JSON.parse(rig.save()).options.weights.smoothness, 8);
  rig.free();
});

test("a method runs only on an object the bindings made as its class, whatever its prototype", () => {
  for (const pkg of [full, runtime]) {
    const skinner = new pkg.Skinner(new Float32Array([0, 0, 1, 1]), 1, new Uint16Array([0, 0]), new Float32Array([1, 1]), 1);
    Object.setPrototypeOf(skinner, pkg.Rig.prototype);
    assert.equal(skinner instanceof pkg.Rig, true);
    coded(() => skinner.layerCount, "BAD_ARGUMENT");
    coded(() => skinner.save(), "BAD_ARGUMENT");
    coded(() => skinner.setSkeleton({ bones: [{ name: "a", head: [0, 0], tail: [1, 0] }] }), "BAD_ARGUMENT");
    Object.setPrototypeOf(skinner, pkg.Skinner.prototype);
    assert.equal(skinner.vertexCount, 2);
    skinner.free();
    // Every way the package makes a rig gives one its methods accept.
    const saved = Rig.fromPng(pngBytes("crab.png")).save();
    const loaded = pkg.Rig.fromJSON(saved);
    assert.equal(loaded.save(), saved);
    loaded.free();
  }
  const made = [Rig.fromPng(pngBytes("crab.png")), Rig.fromRgba(new Uint8Array(4).fill(255), 1, 1)];
  for (const rig of made) {
    assert.equal(rig.layerCount, 1);
    rig.free();
  }
});

test("remesh refuses a rig with a layer whose image is only a uri, and changes nothing", () => {
  // Before, it remeshed the other layers and dropped their weights, which computeWeights then
  // refused to compute again (that layer has no pixels): the rig could never be weighted again.
  const rig = Rig.fromPng(pngBytes("crab.png"));
  rig.setSkeleton({ bones: [{ name: "a", head: [40, 100], tail: [200, 100] }] });
  rig.addLayerPng("cat", pngBytes("cat.png"));
  rig.computeWeights();
  const doc = JSON.parse(rig.save());
  rig.free();
  delete doc.images[1].png;
  doc.images[1].uri = "cat.png";
  const loaded = Rig.fromJSON(doc);
  const before = loaded.save();
  coded(() => loaded.remesh({ tolerance: 2 }), "NOT_FOUND");
  coded(() => loaded.remesh(), "NOT_FOUND");
  assert.equal(loaded.save(), before);
  assert.ok(loaded.weights(0), "layer 0 keeps its weights");
  loaded.free();
});

test("suggestSkeleton gives no bones to islands the mesh dropped, unless told otherwise", () => {
  // A 56x56 body and a 10x10 speck: meshed with minIslandArea 200, the speck has no mesh, yet
  // the suggestion used its own default of 16 and gave it a bone that weighted nothing.
  const w = 80, h = 64;
  const rgba = new Uint8Array(w * h * 4);
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const body = x >= 2 && x < 58 && y >= 4 && y < 60;
      const speck = x >= 66 && x < 76 && y >= 20 && y < 30;
      if (body || speck) rgba.fill(255, (y * w + x) * 4, (y * w + x) * 4 + 4);
    }
  }
  const islands = (skeleton) => new Set(skeleton.bones.map((b) => b.name.split(".")[0].startsWith("island") ? b.name.split(".")[0] : "first"));
  const dropping = Rig.fromRgba(rgba, w, h, { minIslandArea: 200 });
  assert.deepEqual([...islands(dropping.suggestSkeleton())], ["first"]);
  assert.deepEqual([...islands(dropping.suggestSkeleton({ minIslandArea: 16 }))].sort(), ["first", "island2"]);
  dropping.free();
  const keeping = Rig.fromRgba(rgba, w, h);
  assert.deepEqual([...islands(keeping.suggestSkeleton())].sort(), ["first", "island2"]);
  keeping.free();
});
