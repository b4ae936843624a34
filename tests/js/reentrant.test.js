// Arguments that run code (valueOf, toJSON, getters), methods called on the wrong object,
// `using` after free, and numbers JSON cannot hold: each found by the ninth session's review,
// each failed before its fix. Every call throws an Error with a code, and no other rig changes.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { test } from "node:test";
import { Rig, Skinner } from "sprite-rig";
import { pngBytes } from "./helpers/fixtures.js";

const skeleton = JSON.parse(readFileSync(new URL("../skeletons/cat.json", import.meta.url), "utf8"));
const square = () => Rig.fromRgba(new Uint8Array(16 * 16 * 4).fill(255), 16, 16);

function assertCode(fn, code, pattern) {
  assert.throws(fn, (e) => {
    assert.ok(e instanceof Error, String(e));
    assert.equal(e.code, code, e.message);
    if (pattern) assert.match(e.message, pattern);
    return true;
  });
}

test("a number argument whose valueOf frees the rig does not reach freed memory", () => {
  // Before: the glue read the rig's pointer, then converted the argument (calling valueOf),
  // so the call went on with freed memory: here it set drawOrder 7 and visible false on
  // another rig that had taken the freed memory.
  const victim = square();
  let other = null;
  const freeing = (rig, value) => ({ valueOf() { rig.free(); other = square(); return value; } });
  assertCode(() => victim.setLayerDisplay(0, freeing(victim, 7), false), "BAD_ARGUMENT", /drawOrder must be a number/);
  victim.free();
  assert.equal(other, null, "valueOf was never called");
  const calls = [
    (r) => r.mesh(freeing(r, 0)),
    (r) => r.weights(freeing(r, 0)),
    (r) => r.quality(freeing(r, 0)),
    (r) => r.splitIslands(freeing(r, 0)),
    (r) => r.sampleClip("c", freeing(r, 0)),
    (r) => r.skinClip("c", freeing(r, 0)),
    (r) => r.setLayerBones(freeing(r, 0), null),
    (r) => r.renderPose({}, freeing(r, 1)),
    (r) => r.skin({}, freeing(r, 0)),
    (r) => r.setLayerDisplay(freeing(r, 0), 0, true),
  ];
  for (const call of calls) {
    const rig = square();
    rig.setClip({ name: "c", duration: 1, bones: {} });
    const before = rig.save();
    assertCode(() => call(rig), "BAD_ARGUMENT", /must be a number|whole number/);
    assert.equal(rig.save(), before, "the rig is not freed and unchanged");
    rig.free();
  }
  assert.equal(other, null, "no valueOf ran");
  // Numbers still work, and so do absent optional ones.
  const rig = square();
  assert.equal(rig.mesh(0).positions.length, rig.mesh().positions.length);
  assertCode(() => rig.mesh("0"), "BAD_ARGUMENT", /layer must be a number/);
  rig.free();
});

test("setLayerDisplay's visible must be a boolean", () => {
  const rig = square();
  const before = rig.save();
  assertCode(() => rig.setLayerDisplay(0, 0, "true"), "BAD_ARGUMENT", /visible must be true or false/);
  assertCode(() => rig.setLayerDisplay(0, 1), "BAD_ARGUMENT", /visible/);
  assert.equal(rig.save(), before);
  rig.setLayerDisplay(0, 2, false);
  assert.deepEqual([JSON.parse(rig.save()).layers[0].drawOrder, JSON.parse(rig.save()).layers[0].visible], [2, false]);
  rig.free();
});

test("clip times must be finite numbers within f32", () => {
  const rig = square();
  rig.setSkeleton({ bones: [{ name: "a", head: [0, 8], tail: [16, 8] }] });
  rig.computeWeights();
  rig.setClip({ name: "c", duration: 1, bones: { a: { rotate: [{ time: 0, value: 0 }, { time: 1, value: 90 }] } } });
  for (const t of [NaN, Infinity, -Infinity, 1e39]) {
    assertCode(() => rig.sampleClip("c", t), "BAD_ARGUMENT", /time must be a finite number/);
    assertCode(() => rig.skinClip("c", t), "BAD_ARGUMENT", /time must be a finite number/);
  }
  assert.ok(Math.abs(rig.sampleClip("c", 0.5).bones.a.rotate - 45) < 1e-4);
  rig.free();
});

test("a method called on another kind of object is BAD_ARGUMENT, not a read of its memory", () => {
  const skinner = new Skinner(new Float32Array(2), 1, new Uint16Array(1), new Float32Array([1]), 1);
  assertCode(() => Rig.prototype.save.call(skinner), "BAD_ARGUMENT", /not a Rig/);
  assertCode(() => Object.getOwnPropertyDescriptor(Rig.prototype, "width").get.call({ __wbg_ptr: 8 }), "BAD_ARGUMENT", /not a Rig/);
  assertCode(() => Skinner.prototype.skinToView.call(square(), new Float32Array(6)), "BAD_ARGUMENT", /not a Skinner/);
  assert.equal(skinner.vertexCount, 1, "the skinner still works");
  skinner.free();
});

test("[Symbol.dispose] after free() is FREED, as a second free() is", () => {
  const rig = square();
  rig.free();
  assertCode(() => rig[Symbol.dispose](), "FREED");
  const skinner = new Skinner(new Float32Array(2), 1, new Uint16Array(1), new Float32Array([1]), 1);
  skinner[Symbol.dispose]();
  assertCode(() => skinner.free(), "FREED");
  assertCode(() => skinner[Symbol.dispose](), "FREED");
  // What a `using` block does at its end (node 20 has no `using` syntax yet).
  const scoped = square();
  scoped[Symbol.dispose]();
  assertCode(() => scoped.width, "FREED");
});

test("calling back into the rig from an argument's getter or toJSON is BAD_ARGUMENT and frees nothing", () => {
  const rig = Rig.fromPng(pngBytes("cat.png"));
  const before = rig.save();
  assertCode(() => rig.setSkeleton({ toJSON() { rig.save(); return skeleton; } }), "BAD_ARGUMENT", /another call on the same object/);
  assertCode(() => rig.suggestSkeleton({ get boneCount() { rig.free(); return 2; } }), "BAD_ARGUMENT", /another call on the same object/);
  assert.equal(rig.save(), before, "not freed (its memory not leaked) and unchanged");
  // Another rig may be used from inside a call.
  const other = square();
  rig.setSkeleton({ toJSON() { other.save(); return skeleton; } });
  assert.equal(rig.skeleton().bones.length, skeleton.bones.length);
  other.free();
  rig.free();
});

test("NaN and Infinity in an object argument are refused, not read as the default", () => {
  // JSON.stringify writes them as null, which optional fields read as absent: NaN painted
  // with the default value, a NaN threshold meshed with the default one.
  const rig = Rig.fromPng(pngBytes("cat.png"));
  rig.setSkeleton(skeleton);
  rig.computeWeights();
  const before = rig.save();
  const bone = skeleton.bones[0].name;
  assertCode(() => rig.paintWeights({ bone, op: "set", value: NaN, x: 100, y: 100, radius: 50 }), "BAD_OPTION", /stroke has NaN at `value`/);
  assertCode(() => rig.paintWeights({ bone, op: "add", strength: NaN, x: 100, y: 100, radius: 50 }), "BAD_OPTION", /NaN at `strength`/);
  assertCode(() => rig.remesh({ threshold: NaN }), "BAD_OPTION", /meshOptions has NaN at `threshold`/);
  assertCode(() => rig.computeWeights({ smoothness: NaN }), "BAD_OPTION", /NaN at `smoothness`/);
  assertCode(() => rig.computeWeights({ epsilon: Infinity }), "BAD_OPTION", /Infinity at `epsilon`/);
  assertCode(() => rig.solveIk({}, { bones: [bone], target: [0, 0], mix: NaN }), "BAD_ARGUMENT", /request has NaN at `mix`/);
  assertCode(() => rig.skin({ bones: { [bone]: { rotate: -Infinity } } }), "BAD_POSE", /pose has -Infinity at `rotate`/);
  assertCode(() => rig.setSkeleton({ bones: [{ ...skeleton.bones[0], smoothness: NaN }] }), "BAD_SKELETON", /NaN at `smoothness`/);
  assertCode(() => Rig.fromPng(pngBytes("cat.png"), { minAngle: Infinity }), "BAD_OPTION", /Infinity at `minAngle`/);
  assert.equal(rig.save(), before, "the rig is unchanged");
  rig.free();
});
