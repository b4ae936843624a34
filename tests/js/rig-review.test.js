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
