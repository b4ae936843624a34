// Rig.distanceField's optional metric (the benchmarks time the 4-neighbour reference pass
// through it): on a plain rectangle the Manhattan field is |dx| + |dy| in pixel steps
// (exactly so along the axes through the bone), chamfer is never longer than Manhattan and
// is close to the Euclidean distance, and an unknown metric is refused with BAD_ARGUMENT.
import assert from "node:assert/strict";
import { describe, test } from "node:test";
import { Rig } from "sprite-rig";

const [width, height] = [64, 48];

/** An opaque 40 x 30 rectangle at (10, 8) with a point bone at pixel (20, 20). */
function rectangleRig() {
  const rgba = new Uint8Array(width * height * 4);
  for (let y = 8; y < 38; y++) for (let x = 10; x < 50; x++) rgba.set([200, 100, 50, 255], (y * width + x) * 4);
  const rig = Rig.fromRgba(rgba, width, height, {});
  rig.setSkeleton({ bones: [{ name: "p", head: [20.5, 20.5], tail: [20.5, 20.5] }] });
  return rig;
}

describe("distanceField metric", () => {
  test("manhattan is the 4-neighbour step count inside a rectangle", () => {
    const rig = rectangleRig();
    const field = rig.distanceField("p", 0, "manhattan");
    assert.equal(field.values.length, width * height);
    let checked = 0;
    for (let y = 8; y < 38; y++) {
      for (let x = 10; x < 50; x++) {
        const [dx, dy] = [Math.abs(x - 20), Math.abs(y - 20)];
        const d = field.values[y * width + x];
        // Pixels within 3 px of the bone start at their exact distance, so off the axes the
        // 4-neighbour count is up to 3 * (2 - sqrt 2) px shorter than |dx| + |dy|.
        const where = `(${x}, ${y}): ${d} vs ${dx + dy}`;
        if (dx === 0 || dy === 0) assert.ok(Math.abs(d - (dx + dy)) < 1e-3, where);
        else assert.ok(d <= dx + dy + 1e-3 && d >= dx + dy - 1.3 && d >= Math.hypot(dx, dy) - 1e-3, where);
        checked++;
      }
    }
    assert.equal(checked, 1200);
    assert.equal(field.values[0], Infinity, "transparent pixels are unreachable");
    rig.free();
  });

  test("chamfer (the default) is no longer than manhattan and near the straight line", () => {
    const rig = rectangleRig();
    const chamfer = rig.distanceField("p").values;
    const named = rig.distanceField("p", undefined, "chamfer").values;
    const manhattan = rig.distanceField("p", 0, "manhattan").values;
    assert.deepEqual(named, chamfer, "the default metric is chamfer");
    let shorter = 0;
    for (let y = 8; y < 38; y++) {
      for (let x = 10; x < 50; x++) {
        const i = y * width + x;
        assert.ok(chamfer[i] <= manhattan[i] + 1e-3, `(${x}, ${y})`);
        const euclid = Math.hypot(x - 20, y - 20);
        assert.ok(Math.abs(chamfer[i] - euclid) <= 0.03 * euclid + 1e-3, `(${x}, ${y}): chamfer ${chamfer[i]} vs ${euclid}`);
        if (chamfer[i] < manhattan[i] - 0.5) shorter++;
      }
    }
    assert.ok(shorter > 500, `chamfer is shorter off the axes (${shorter} pixels)`);
    rig.free();
  });

  test("an unknown metric throws BAD_ARGUMENT and the rig stays usable", () => {
    const rig = rectangleRig();
    assert.throws(() => rig.distanceField("p", 0, "euclid"), (e) => e instanceof Error && e.code === "BAD_ARGUMENT" && /unknown metric "euclid"/.test(e.message));
    assert.equal(rig.distanceField("p", 0, "straightLine").values[20 * width + 23], 3);
    rig.free();
  });
});
