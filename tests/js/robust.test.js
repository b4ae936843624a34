// Issue 11: a failed call leaves the Rig as it was. For every Rig method and each error code
// it can throw, the document, mesh, weights and a skinned pose are snapshotted before, the
// call is made to fail, the code is checked, the snapshot compared and the rig used again.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { describe, test } from "node:test";
import { Rig } from "sprite-rig";
import { pngBytes } from "./helpers/fixtures.js";

const skeleton = JSON.parse(readFileSync(new URL("../skeletons/t-rex.json", import.meta.url), "utf8"));
const wag = { name: "wag", duration: 1, bones: { tail: { rotate: [{ time: 0, value: -20 }, { time: 0.5, value: 20 }] } } };
const pose = { bones: { tail: { rotate: 25 }, neck: { rotate: -10 } } };

/** The t-rex with skeleton, weights, a clip and a second layer. */
function rigged() {
  const rig = Rig.fromPng(pngBytes("t-rex.png"));
  rig.setSkeleton(skeleton);
  rig.computeWeights();
  rig.setClip(wag);
  rig.addLayerPng("copy", pngBytes("t-rex.png"));
  return rig;
}

/** A PNG whose header claims `width` x `height` RGBA8 and nothing after it. */
function pngHeader(width, height) {
  const bytes = new Uint8Array(33);
  bytes.set([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0, 13, 0x49, 0x48, 0x44, 0x52]);
  const view = new DataView(bytes.buffer);
  view.setUint32(16, width);
  view.setUint32(20, height);
  bytes.set([8, 6, 0, 0, 0], 24);
  return bytes;
}

/** Everything observable about the rig. */
function snapshot(rig) {
  const layers = [];
  for (let i = 0; i < rig.layerCount; i++) {
    const w = rig.weights(i);
    layers.push({
      mesh: rig.mesh(i),
      weights: w && { influences: w.influences, bones: Array.from(w.bones), values: Array.from(w.values) },
      quality: rig.quality(i),
      posed: Array.from(rig.skin(pose, i)),
    });
  }
  return {
    json: JSON.stringify(rig.toJSON()),
    saved: rig.save(),
    width: rig.width,
    height: rig.height,
    layerNames: rig.layerNames,
    clipNames: rig.clipNames,
    skinning: rig.skinning,
    drawOrder: Array.from(rig.drawOrder()),
    skeleton: rig.skeleton(),
    bones: Array.from(rig.poseBones(pose)),
    layers,
  };
}

const many = (n, f) => Array.from({ length: n }, (_, i) => f(i));

// [method, code, the failing call]. Each row is one method and error kind.
const failures = [
  ["remesh", "BAD_OPTION", (r) => r.remesh({ minAngle: 40 })],
  ["remesh", "BAD_OPTION", (r) => r.remesh({ tolerence: 1 })],
  ["remesh", "LIMIT", (r) => r.remesh({ vertexBudget: 2_000_000 })],
  ["remesh", "BAD_ARGUMENT", (r) => r.remesh(42)],
  ["setSkeleton", "BAD_SKELETON", (r) => r.setSkeleton({ bones: [{ name: "a", head: [0, 0], tail: [1, 1] }, { name: "a", head: [0, 0], tail: [1, 1] }] })],
  ["setSkeleton", "BAD_SKELETON", (r) => r.setSkeleton("{")],
  ["setSkeleton", "LIMIT", (r) => r.setSkeleton({ bones: many(1025, (i) => ({ name: `b${i}`, head: [0, 0], tail: [1, 0] })) })],
  ["setSkeleton", "BAD_ARGUMENT", (r) => r.setSkeleton({ bones: [{ name: "body", head: [0, 0], tail: [1, 0] }] })], // drops "tail", which "wag" keys
  ["setSkeleton", "BAD_ARGUMENT", (r) => r.setSkeleton(7)],
  ["computeWeights", "BAD_OPTION", (r) => r.computeWeights({ influences: 0 })],
  ["computeWeights", "BAD_OPTION", (r) => r.computeWeights({ metric: "taxicab" })],
  ["computeWeights", "BAD_OPTION", (r) => r.computeWeights({ smoothness: -1 })],
  ["setClip", "BAD_DOCUMENT", (r) => r.setClip({ name: "x", duration: 1, bones: { wing: {} } })],
  ["setClip", "BAD_DOCUMENT", (r) => r.setClip({ name: "wag", duration: -1 })],
  ["setClip", "BAD_DOCUMENT", (r) => r.setClip("not json")],
  ["setClip", "LIMIT", (r) => r.setClip({ name: "long", duration: 200, bones: { tail: { rotate: many(100_001, (i) => ({ time: i * 0.001, value: 0 })) } } })],
  ["addLayerPng", "BAD_ARGUMENT", (r) => r.addLayerPng("", pngBytes("cat.png"))],
  ["addLayerPng", "BAD_ARGUMENT", (r) => r.addLayerPng("copy", pngBytes("cat.png"))],
  ["addLayerPng", "BAD_ARGUMENT", (r) => r.addLayerPng("x", "not bytes")],
  ["addLayerPng", "BAD_IMAGE", (r) => r.addLayerPng("x", new Uint8Array([1, 2, 3]))],
  ["addLayerPng", "LIMIT", (r) => r.addLayerPng("x", pngHeader(100_000, 100_000))],
  ["splitIslands", "NOT_FOUND", (r) => r.splitIslands(9)],
  ["splitIslands", "BAD_ARGUMENT", (r) => r.splitIslands(-1)],
  ["setLayerBones", "NOT_FOUND", (r) => r.setLayerBones(0, ["wing"])],
  ["setLayerBones", "NOT_FOUND", (r) => r.setLayerBones(9, null)],
  ["setLayerBones", "BAD_ARGUMENT", (r) => r.setLayerBones(0, 5)],
  ["setLayerDisplay", "BAD_ARGUMENT", (r) => r.setLayerDisplay(0, 1.5, true)],
  ["setLayerDisplay", "NOT_FOUND", (r) => r.setLayerDisplay(9, 0, true)],
  ["skinning", "BAD_OPTION", (r) => { r.skinning = "cubic"; }],
  ["skin", "BAD_POSE", (r) => r.skin({ bones: { wing: { rotate: 3 } } })],
  ["skin", "BAD_POSE", (r) => r.skin({ bones: { tail: { rotate: 1e39 } } })],
  ["skin", "NOT_FOUND", (r) => r.skin({}, 9)],
  ["skin", "BAD_ARGUMENT", (r) => r.skin({}, 0, new Float32Array(3))],
  ["skinClip", "NOT_FOUND", (r) => r.skinClip("nope", 0)],
  ["sampleClip", "NOT_FOUND", (r) => r.sampleClip("nope", 0)],
  ["poseBones", "BAD_POSE", (r) => r.poseBones({ bones: { wing: {} } })],
  ["solveIk", "NOT_FOUND", (r) => r.solveIk({}, { bones: ["wing"], target: [0, 0] })],
  ["solveIk", "BAD_ARGUMENT", (r) => r.solveIk({}, { bones: ["tail"] })],
  ["solveIk", "BAD_POSE", (r) => r.solveIk({ bones: { wing: {} } }, { bones: ["tail"], target: [0, 0] })],
  ["mesh", "NOT_FOUND", (r) => r.mesh(9)],
  ["weights", "NOT_FOUND", (r) => r.weights(9)],
  ["quality", "NOT_FOUND", (r) => r.quality(9)],
  ["distanceField", "NOT_FOUND", (r) => r.distanceField("wing")],
  ["renderPose", "LIMIT", (r) => r.renderPose({}, 1000)],
  ["renderPose", "BAD_ARGUMENT", (r) => r.renderPose({}, -1)],
  ["renderPose", "BAD_POSE", (r) => r.renderPose({ bones: { wing: {} } })],
];

describe("a failed call leaves the rig as it was", () => {
  const rig = rigged();
  const before = snapshot(rig);
  const methods = new Set();
  for (const [method, code, call] of failures) {
    methods.add(method);
    test(`${method} → ${code}`, () => {
      assert.throws(() => call(rig), (e) => {
        assert.ok(e instanceof Error, "an Error");
        assert.equal(e.code, code, e.message);
        assert.ok(e.message.length > 0);
        return true;
      });
      assert.deepEqual(snapshot(rig), before, `${method} changed the rig`);
    });
  }

  test("every state-changing method and the static constructors are covered", () => {
    for (const m of ["remesh", "setSkeleton", "computeWeights", "setClip", "addLayerPng", "splitIslands", "setLayerBones", "setLayerDisplay", "skinning"]) {
      assert.ok(methods.has(m), m);
    }
  });

  test("after every failure the rig still works", () => {
    // Successful calls of each kind still work on the same object.
    assert.equal(rig.skin(pose).length, before.layers[0].posed.length);
    assert.ok(rig.sampleClip("wag", 0.1).bones.tail.rotate < 0);
    rig.setClip({ name: "nod", duration: 1, bones: { neck: { rotate: [{ time: 0, value: 5 }] } } });
    assert.deepEqual(rig.clipNames, ["wag", "nod"]);
    rig.setLayerDisplay(0, 5, true);
    assert.deepEqual(Array.from(rig.drawOrder()), [1, 0]);
    rig.remesh({ tolerance: 1.5 });
    assert.equal(rig.weights(), null, "remesh drops weights");
    rig.computeWeights();
    assert.ok(rig.weights().values.length > 0);
    const again = Rig.fromJSON(rig.save());
    assert.equal(again.save(), rig.save());
  });
});

describe("static constructors throw coded errors", () => {
  const cases = [
    ["fromPng", "BAD_IMAGE", () => Rig.fromPng(new Uint8Array([1, 2, 3]))],
    ["fromPng", "LIMIT", () => Rig.fromPng(pngHeader(100_000, 100_000))],
    ["fromPng", "LIMIT", () => Rig.fromPng(pngHeader(10_000, 10_000))],
    ["fromPng", "BAD_OPTION", () => Rig.fromPng(pngBytes("cat.png"), { minAngle: -1 })],
    ["fromPng", "LIMIT", () => Rig.fromPng(pngBytes("cat.png"), { vertexBudget: 1_000_001 })],
    ["fromPng", "BAD_ARGUMENT", () => Rig.fromPng([1, 2, 3])],
    ["fromRgba", "BAD_IMAGE", () => Rig.fromRgba(new Uint8Array(15), 2, 2)],
    ["fromRgba", "LIMIT", () => Rig.fromRgba(new Uint8Array(16), 100_000, 100_000)],
    ["fromRgba", "BAD_ARGUMENT", () => Rig.fromRgba(new Uint8Array(16), 2.5, 2)],
    ["fromJSON", "BAD_DOCUMENT", () => Rig.fromJSON({ format: "sprite-rig", version: 2 })],
    ["fromJSON", "BAD_DOCUMENT", () => Rig.fromJSON("{")],
    ["fromJSON", "BAD_ARGUMENT", () => Rig.fromJSON(12)],
  ];
  for (const [method, code, call] of cases) {
    test(`${method} → ${code}`, () => {
      assert.throws(call, (e) => e instanceof Error && e.code === code);
    });
  }

  test("document limits are LIMIT with the limit named", () => {
    const doc = JSON.parse(Rig.fromPng(pngBytes("cat.png")).save());
    doc.layers[0].mesh.triangles = new Array(3 * 2_000_001).fill(0);
    assert.throws(() => Rig.fromJSON(doc), (e) => e.code === "LIMIT" && /triangles limit exceeded: 2000001 is over the maximum of 2000000/.test(e.message));
  });
});
