// The playback runtime (`sprite-rig/runtime`, the wasm built without the `authoring` feature):
// a rig made and weighted by the full package plays the same in it, bit for bit (documents,
// sampled clips, IK, skinning, PNG decoding), it has none of the authoring methods, and its
// errors carry the same codes.
import assert from "node:assert/strict";
import { readFileSync, statSync } from "node:fs";
import { describe, test } from "node:test";
import * as full from "sprite-rig";
import * as runtime from "sprite-rig/runtime";
import { pngBytes, root, spriteNames } from "./helpers/fixtures.js";

const bits = (a) => Array.from(new Uint32Array(a.buffer, a.byteOffset, a.length));
const clips = JSON.parse(readFileSync(`${root}www/assets/t-rex.clips.json`, "utf8"));

/** A weighted rig of each fixture from the full package, the t-rex with its clips. */
function made(name) {
  const rig = full.Rig.fromPng(pngBytes(name));
  rig.setSkeleton(readFileSync(`${root}tests/skeletons/${name.replace(".png", ".json")}`, "utf8"));
  rig.computeWeights({});
  if (name === "t-rex.png") for (const clip of clips) rig.setClip(clip);
  return rig;
}

describe("sprite-rig/runtime", () => {
  test("loads every fixture's weighted rig and saves the same bytes, with the same mesh and weights", () => {
    for (const name of spriteNames) {
      const source = made(name);
      const rig = runtime.Rig.fromJSON(source.save());
      assert.equal(rig.save(), source.save(), name);
      assert.deepEqual(bits(rig.mesh().positions), bits(source.mesh().positions), name);
      assert.deepEqual(Array.from(rig.weights().bones), Array.from(source.weights().bones), name);
      assert.deepEqual(bits(rig.weights().values), bits(source.weights().values), name);
      assert.deepEqual(rig.skeleton(), source.skeleton(), name);
      rig.free();
      source.free();
    }
  });

  test("samples clips, solves IK and skins to the same bits as the full package", () => {
    const source = made("t-rex.png");
    const rig = runtime.Rig.fromJSON(source.toJSON());
    assert.deepEqual(rig.clipNames, source.clipNames);
    assert.ok(rig.clipNames.length > 0);
    for (const clip of rig.clipNames) {
      for (const t of [0, 0.13, 0.5, 1.7, 5]) {
        const pose = rig.sampleClip(clip, t);
        assert.deepEqual(pose, source.sampleClip(clip, t), `${clip} at ${t}`);
        assert.deepEqual(bits(rig.skin(pose)), bits(source.skin(pose)), `${clip} at ${t}`);
        assert.deepEqual(bits(rig.skinClip(clip, t)), bits(source.skinClip(clip, t)), `${clip} at ${t}`);
        assert.deepEqual(bits(rig.poseBones(pose)), bits(source.poseBones(pose)), `${clip} at ${t}`);
      }
    }
    const bones = rig.skeleton().bones;
    const chain = bones.filter((b) => b.parent).slice(0, 2).map((b) => b.name);
    const request = { bones: chain, target: [120, 90] };
    assert.deepEqual(rig.solveIk({}, request), source.solveIk({}, request));
    rig.skinning = "dualComplex";
    source.skinning = "dualComplex";
    const pose = rig.sampleClip(rig.clipNames[0], 0.7);
    assert.deepEqual(bits(rig.skin(pose)), bits(source.skin(pose)));
    rig.free();
    source.free();
  });

  test("Skinner and decodePng give the full package's results", () => {
    const png = pngBytes("crab.png");
    const a = runtime.decodePng(png);
    const b = full.decodePng(png);
    assert.equal(a.width, b.width);
    assert.deepEqual(Buffer.from(a.rgba), Buffer.from(b.rgba));
    const rest = new Float32Array([0, 0, 10, 0, 0, 10, 5, 5]);
    const bones = new Uint16Array([0, 1, 0, 1, 1, 0, 0, 1]);
    const values = new Float32Array([0.75, 0.25, 1, 0, 0.5, 0.5, 0.9, 0.1]);
    const transforms = new Float32Array([1, 0, 0, 1, 2, 3, 0, -1, 1, 0, 4, 5]);
    const outs = [runtime, full].map((m) => {
      const skinner = new m.Skinner(rest, 2, bones, values, 2);
      const out = new Float32Array(8);
      skinner.skin(transforms, out);
      skinner.free();
      return bits(out);
    });
    assert.deepEqual(outs[0], outs[1]);
  });

  test("has none of the authoring methods, and no wasm code for them", () => {
    for (const name of ["fromPng", "fromRgba"]) assert.equal(runtime.Rig[name], undefined, name);
    const rig = runtime.Rig.fromJSON(made("cat.png").save());
    for (const name of ["remesh", "computeWeights", "computeLayerWeights", "moveBone", "paintWeights", "suggestSkeleton", "exportSpine", "exportGltf", "exportGlb", "renderPreview", "renderPose", "distanceField", "addLayerPng", "splitIslands", "setLayerBones", "setLockedBones"]) {
      assert.equal(typeof rig[name], "undefined", name);
    }
    assert.equal(runtime.maskFromRgba, undefined);
    const dts = readFileSync(`${root}pkg/runtime/sprite_rig_runtime.d.ts`, "utf8");
    for (const method of ["computeWeights", "exportSpine", "static fromPng", "suggestSkeleton"]) assert.doesNotMatch(dts, new RegExp(`^\\s+${method}\\(`, "m"), method);
    assert.match(dts, /^\s+sampleClip\(/m);
    // The authoring code is not linked: the playback wasm is well under the full one.
    const size = (f) => statSync(`${root}pkg/${f}`).size;
    assert.ok(size("runtime/sprite_rig_runtime_bg.wasm") < 0.6 * size("sprite_rig_bg.wasm"));
    rig.free();
  });

  test("bad input gets the same codes, and the rig stays usable", () => {
    assert.throws(() => runtime.Rig.fromJSON("{"), { code: "BAD_DOCUMENT" });
    assert.throws(() => runtime.Rig.fromJSON({ format: "x" }), { code: "BAD_DOCUMENT" });
    const rig = runtime.Rig.fromJSON(made("t-rex.png").save());
    assert.throws(() => rig.sampleClip("nope", 0), { code: "NOT_FOUND" });
    assert.throws(() => rig.sampleClip(42, 0), { code: "BAD_ARGUMENT" });
    assert.throws(() => rig.skin({ bones: { ghost: { rotate: 1 } } }), { code: "BAD_POSE" });
    assert.throws(() => runtime.decodePng(new Uint8Array([1, 2, 3])), { code: "BAD_IMAGE" });
    assert.throws(() => runtime.__panicForTests("boom"), (e) => e.code === "INTERNAL" && /boom/.test(e.message));
    assert.ok(rig.skinClip(rig.clipNames[0], 0.5).length > 0);
    rig.free();
  });
});
