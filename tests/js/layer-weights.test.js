// `rig.computeLayerWeights(layers, options)`: weighting some layers keeps the others' weights
// (painted ones included) and their `unreachable` lists; bad lists are coded errors that
// change nothing. Before it, the editor weighted every layer and put the others' weights back
// through a document round trip, which lost their unreachable vertices.
import assert from "node:assert/strict";
import { test } from "node:test";
import { PNG } from "pngjs";
import { Rig } from "sprite-rig";

/** 60x16: three opaque 12x12 squares; two layers of it; bone `a` in the first square, `b` in
 * the second, none in the third (whose vertices no bone reaches). */
function twoLayers() {
  const [w, h] = [60, 16];
  const rgba = new Uint8Array(w * h * 4);
  for (let y = 2; y < 14; y++) {
    for (const x0 of [2, 24, 46]) for (let x = x0; x < x0 + 12; x++) rgba.set([200, 100, 50, 255], (y * w + x) * 4);
  }
  const rig = Rig.fromRgba(rgba, w, h);
  const png = new PNG({ width: w, height: h });
  png.data.set(rgba);
  rig.addLayerPng("copy", new Uint8Array(PNG.sync.write(png)));
  rig.setSkeleton({ bones: [{ name: "a", head: [4, 8], tail: [12, 8] }, { name: "b", head: [26, 8], tail: [34, 8] }] });
  return rig;
}

function coded(fn, code) {
  assert.throws(fn, (e) => e instanceof Error && e.code === code, `expected ${code}`);
}

test("weighting one layer keeps the other's painted weights and unreachable vertices", () => {
  const rig = twoLayers();
  rig.computeWeights();
  assert.ok(rig.paintWeights({ bone: "b", op: "set", value: 0.5, x: 8, y: 8, radius: 40, strength: 1 }, 0) > 0);
  const painted = rig.weights(0);
  assert.ok(painted.unreachable.length > 0, "no bone reaches the third square");
  rig.setLayerBones(1, ["b"]);
  rig.computeLayerWeights([1]);
  const after = rig.weights(0);
  assert.deepEqual(after.values, painted.values);
  assert.deepEqual(after.unreachable, painted.unreachable);
  // Layer 1 now allows `b` only.
  const w1 = rig.weights(1);
  assert.ok(w1.values.some((v) => v > 0));
  w1.values.forEach((v, i) => v > 0 && assert.equal(w1.bones[i], 1, `slot ${i}`));
  rig.free();
});

test("bad layer lists are coded errors and change nothing", () => {
  const rig = twoLayers();
  rig.computeWeights();
  const before = rig.save();
  coded(() => rig.computeLayerWeights([2]), "NOT_FOUND");
  coded(() => rig.computeLayerWeights([0.5]), "BAD_ARGUMENT");
  coded(() => rig.computeLayerWeights(1), "BAD_ARGUMENT");
  coded(() => rig.computeLayerWeights("[1]"), "BAD_ARGUMENT");
  coded(() => rig.computeLayerWeights(new Uint32Array([1])), "BAD_ARGUMENT");
  coded(() => rig.computeLayerWeights([-1]), "BAD_ARGUMENT");
  coded(() => rig.computeLayerWeights([1], { smoothness: NaN }), "BAD_OPTION");
  assert.equal(rig.save(), before);
  rig.computeLayerWeights([]);
  assert.equal(rig.save(), before);
  rig.free();
});
