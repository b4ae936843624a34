// Regressions from the eleventh session's review of playback (clips, IK, Skinner), in both
// `sprite-rig` and `sprite-rig/runtime`: each failed before its fix.
import assert from "node:assert/strict";
import { test } from "node:test";
import * as full from "sprite-rig";
import * as runtime from "sprite-rig/runtime";

// Two opaque 12x12 squares on a 40x16 canvas, split into layers "sprite.1" and "sprite.2";
// a chain a -> b -> c along +x (10 px each) and d, a second child of a; three clips.
function document() {
  const w = 40, h = 16;
  const rgba = new Uint8Array(w * h * 4);
  for (let y = 2; y < 14; y++) {
    for (let x = 0; x < w; x++) if ((x >= 2 && x < 14) || (x >= 26 && x < 38)) rgba.set([200, 100, 50, 255], (y * w + x) * 4);
  }
  const rig = full.Rig.fromRgba(rgba, w, h);
  rig.splitIslands(0);
  rig.setSkeleton({
    bones: [
      { name: "a", head: [0, 8], tail: [10, 8] },
      { name: "b", parent: "a", head: [10, 8], tail: [20, 8] },
      { name: "c", parent: "b", head: [20, 8], tail: [30, 8] },
      { name: "d", parent: "a", head: [10, 8], tail: [10, 14] },
    ],
  });
  rig.computeWeights();
  rig.setClip({ name: "turn", duration: 1, bones: { a: { rotate: [{ time: 0, value: 0 }, { time: 1, value: 90 }] } } });
  rig.setClip({
    name: "spin",
    duration: 1,
    bones: { a: { rotate: [{ time: 0, value: 0 }, { time: 1, value: 360 }], shortestRotation: false } },
  });
  rig.setClip({ name: "swap", duration: 1, drawOrder: [{ time: 0.5, order: ["sprite.2", "sprite.1"] }] });
  const text = rig.save();
  rig.free();
  return text;
}

const text = document();
const packages = { "sprite-rig": full, "sprite-rig/runtime": runtime };
const rotation = (pose, bone) => pose.bones[bone]?.rotate ?? 0;
const badArgument = (e) => e.code === "BAD_ARGUMENT";

for (const [label, pkg] of Object.entries(packages)) {
  test(`${label}: sampleClip and skinClip take loop = false, which holds the last pose`, () => {
    // Before: every clip looped, so time = duration gave the first pose and a one-shot clip
    // could not hold its end.
    const rig = pkg.Rig.fromJSON(text);
    assert.equal(rotation(rig.sampleClip("turn", 1), "a"), 0);
    assert.equal(rotation(rig.sampleClip("turn", 1, true), "a"), 0);
    assert.equal(rotation(rig.sampleClip("turn", 1, false), "a"), 90);
    assert.equal(rotation(rig.sampleClip("turn", 5, false), "a"), 90);
    assert.equal(rotation(rig.sampleClip("turn", -1, false), "a"), 0);
    assert.equal(rotation(rig.sampleClip("turn", 0.5, null), "a"), 45);
    assert.deepEqual(rig.skinClip("turn", 7, 0, null, false), rig.skin(rig.sampleClip("turn", 1, false), 0));
    assert.notDeepEqual(rig.skinClip("turn", 7, 0, null, false), rig.skinClip("turn", 7, 0));
    for (const bad of ["yes", 1, {}]) {
      assert.throws(() => rig.sampleClip("turn", 0.5, bad), badArgument);
      assert.throws(() => rig.skinClip("turn", 0.5, 0, null, bad), badArgument);
    }
    assert.equal(rig.clipDuration("turn"), 1);
    assert.throws(() => rig.clipDuration("none"), (e) => e.code === "NOT_FOUND");
    rig.free();
  });

  test(`${label}: clip times loop in f64, so a clock of days or Unix seconds still animates`, () => {
    // Before: the time was cut to f32 first; after a day frames repeated, at 1.7e9 s every
    // clip sat at its first pose.
    const rig = pkg.Rig.fromJSON(text);
    for (const base of [86400, 1e6, 1.7e9]) {
      const steps = [0, 1, 2, 3, 4, 5].map((f) => rotation(rig.sampleClip("spin", base + 0.25 + f / 60), "a"));
      for (let i = 1; i < steps.length; i++) assert.ok(Math.abs(steps[i] - steps[i - 1] - 6) < 0.01, `${base}: ${steps}`);
    }
    assert.deepEqual(rig.sampleClip("spin", 1.7e9 + 0.25), rig.sampleClip("spin", 0.25));
    rig.free();
  });

  test(`${label}: clipDrawOrder plays a clip's draw-order keys`, () => {
    // Before: the keys were stored, but no method gave the order at a time.
    const rig = pkg.Rig.fromJSON(text);
    assert.deepEqual([...rig.drawOrder()], [0, 1]);
    assert.deepEqual([...rig.clipDrawOrder("swap", 0.1)], [0, 1]);
    assert.deepEqual([...rig.clipDrawOrder("swap", 0.6)], [1, 0]);
    assert.deepEqual([...rig.clipDrawOrder("swap", 1.1)], [0, 1]);
    assert.deepEqual([...rig.clipDrawOrder("swap", 1.1, false)], [1, 0]);
    assert.deepEqual([...rig.clipDrawOrder("turn", 0.6)], [0, 1]);
    assert.throws(() => rig.clipDrawOrder("none", 0), (e) => e.code === "NOT_FOUND");
    assert.throws(() => rig.clipDrawOrder("swap", NaN), badArgument);
    rig.free();
  });

  test(`${label}: chain IK blends the short way and refuses bones that are not a chain`, () => {
    // Before: CCD's turns past 180 degrees were blended as they were (mix 0.5 swung a bone
    // the long way), and a bone off the chain was spun more the more passes ran.
    const rig = pkg.Rig.fromJSON(text);
    const request = { bones: ["a", "b", "c"], target: [-12, 11] };
    const whole = rig.solveIk({}, request);
    const half = rig.solveIk({}, { ...request, mix: 0.5 });
    for (const bone of ["a", "b", "c"]) {
      const f = rotation(whole, bone);
      assert.ok(f > -180 && f <= 180, `${bone}: ${f}`);
      assert.ok(Math.abs(rotation(half, bone) - f / 2) < 1e-3, `${bone}: ${rotation(half, bone)} against ${f}`);
    }
    for (const bones of [["d", "b", "c"], ["c", "b", "a"], ["b", "d"]]) {
      assert.throws(() => rig.solveIk({}, { bones, target: [5, 20] }), (e) => badArgument(e) && /does not descend/.test(e.message));
    }
    rig.free();
  });

  test(`${label}: a pose whose world transforms overflow is BAD_POSE everywhere`, () => {
    // Before: poseBones returned NaN and chain IK returned the pose unchanged, while skin
    // threw BAD_POSE.
    const rig = pkg.Rig.fromJSON(text);
    const huge = { bones: { a: { scale: [1e20, 1e20] }, b: { scale: [1e20, 1e20] } } };
    const badPose = (e) => e.code === "BAD_POSE";
    assert.throws(() => rig.poseBones(huge), badPose);
    assert.throws(() => rig.skin(huge, 0), badPose);
    assert.throws(() => rig.solveIk(huge, { bones: ["a", "b", "c"], target: [1, 1] }), badPose);
    rig.free();
  });

  test(`${label}: new Skinner reads its numbers without converting them and refuses NaN rest positions`, () => {
    // Before: "1", [1], true and { valueOf } were converted, and a NaN rest position skinned
    // to NaN without an error.
    const { Skinner } = pkg;
    const rest = new Float32Array([0, 0, 10, 0]);
    const bones = new Uint16Array([0, 0]);
    const values = new Float32Array([1, 1]);
    for (const bad of ["1", [1], true, { valueOf: () => 1 }, undefined]) {
      assert.throws(() => new Skinner(rest, bad, bones, values, 1), badArgument);
      assert.throws(() => new Skinner(rest, 1, bones, values, bad), badArgument);
    }
    for (const bad of [NaN, Infinity]) {
      assert.throws(() => new Skinner(new Float32Array([bad, 0, 10, 0]), 1, bones, values, 1), (e) => badArgument(e) && /rest position of vertex 0/.test(e.message));
    }
    const skinner = new Skinner(rest, 1, bones, values, 1);
    assert.deepEqual([...skinner.skinToView(new Float32Array([1, 0, 0, 1, 2, 3]))], [2, 3, 12, 3]);
    skinner.free();
  });
}
