// Regressions from the tenth session's review of the rig and its JS methods: each failed
// before its fix.
import assert from "node:assert/strict";
import { test } from "node:test";
import { Rig } from "sprite-rig";

test("setLayerDisplay takes every draw order a document holds, -2147483648 included", () => {
  const rig = Rig.fromRgba(new Uint8Array(16 * 16 * 4).fill(255), 16, 16);
  for (const order of [-2147483648, 2147483647, 0, -1]) {
    rig.setLayerDisplay(0, order, true);
    assert.equal(JSON.parse(rig.save()).layers[0].drawOrder, order);
  }
  const before = rig.save();
  for (const bad of [-2147483649, 2147483648, 0.5, Infinity]) {
    assert.throws(() => rig.setLayerDisplay(0, bad, true), (e) => e.code === "BAD_ARGUMENT" && /from -2147483648 to 2147483647/.test(e.message));
  }
  assert.equal(rig.save(), before);
});

// Eleventh session's review.

test("remesh() without options keeps the rig's own, and a split rig keeps its threshold", () => {
  // Before: remesh() meshed with the defaults (a loaded rig's tolerance 3 became 1), and a
  // rig split at threshold 100 refused remesh() and remesh({ tolerance: 2 }) alike.
  const w = 64, h = 32;
  const square = new Uint8Array(w * h * 4);
  for (let y = 4; y < 28; y++) for (let x = 4; x < 60; x++) square[(y * w + x) * 4 + 3] = 255;
  const rig = Rig.fromRgba(square, w, h, { tolerance: 3, minAngle: 15, spacing: 6 });
  const loaded = Rig.fromJSON(rig.save());
  loaded.remesh();
  assert.deepEqual(loaded.mesh(0).positions, rig.mesh(0).positions);
  assert.deepEqual(JSON.parse(loaded.save()).options.mesh, JSON.parse(rig.save()).options.mesh);
  loaded.remesh({ tolerance: 3 });
  assert.equal(JSON.parse(loaded.save()).options.mesh.minAngle, 25, "given options replace the rig's whole");

  const bars = new Uint8Array(w * h * 4);
  for (let y = 4; y < 28; y++) for (let x = 0; x < w; x++) if ((x >= 4 && x < 26) || (x >= 36 && x < 60)) bars[(y * w + x) * 4 + 3] = 200;
  const split = Rig.fromRgba(bars, w, h, { threshold: 100 });
  assert.equal(split.splitIslands(0), 2);
  split.remesh();
  split.remesh({ tolerance: 2 });
  assert.equal(JSON.parse(split.save()).options.mesh.threshold, 100);
  assert.equal(split.layerCount, 2);
  assert.throws(() => split.remesh({ threshold: 128 }), (e) => e.code === "BAD_ARGUMENT");
  for (const r of [rig, loaded, split]) r.free();
});

test("range messages name the range that is checked, and Infinity as JavaScript writes it", async () => {
  // Before: boneCount 1025 said "from 0 to 1024" though 0 is refused, new Skinner(..., 9)
  // "from 0 to 8", and an infinite time "got inf".
  const { Skinner } = await import("sprite-rig");
  const rig = Rig.fromRgba(new Uint8Array(16 * 16 * 4).fill(255), 16, 16);
  assert.throws(() => rig.suggestSkeleton({ boneCount: 1025 }), (e) => /from 1 to 1024, got 1025/.test(e.message));
  assert.throws(() => new Skinner(new Float32Array(2), 9, new Uint16Array(9), new Float32Array(9), 1), (e) => /influences must be a whole number from 1 to 8, got 9/.test(e.message));
  rig.setSkeleton({ bones: [{ name: "a", head: [2, 8], tail: [12, 8] }] });
  rig.setClip({ name: "c", duration: 1, bones: { a: { rotate: [{ time: 0, value: 0 }] } } });
  assert.throws(() => rig.sampleClip("c", Infinity), (e) => /got Infinity$/.test(e.message));
  assert.throws(() => rig.mesh(Infinity), (e) => e.code === "BAD_ARGUMENT" && /got Infinity$/.test(e.message));
  rig.free();
});
