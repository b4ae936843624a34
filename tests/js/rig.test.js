// The Rig class in node: a real sprite from PNG and from RGBA to a posed mesh, documents
// that round-trip byte for byte, typed arrays out, and coded errors that leave the rig usable.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { describe, test } from "node:test";
import { Rig, __panicForTests, version } from "sprite-rig";
import { decodeWithPngjs, fixturesDir, pngBytes } from "./helpers/fixtures.js";

const skeleton = JSON.parse(readFileSync(new URL("../skeletons/t-rex.json", import.meta.url), "utf8"));

function rigged() {
  const rig = Rig.fromPng(pngBytes("t-rex.png"));
  rig.setSkeleton(skeleton);
  rig.computeWeights();
  return rig;
}

function assertCode(fn, code, pattern) {
  assert.throws(fn, (e) => {
    assert.ok(e instanceof Error);
    assert.equal(e.code, code, e.message);
    if (pattern) assert.match(e.message, pattern);
    return true;
  });
}

describe("Rig", () => {
  test("mesh, weights and quality come out as typed arrays", () => {
    const rig = rigged();
    const mesh = rig.mesh();
    assert.ok(mesh.positions instanceof Float32Array && mesh.uvs instanceof Float32Array && mesh.indices instanceof Uint32Array);
    assert.equal(mesh.positions.length, mesh.uvs.length);
    assert.equal(mesh.indices.length % 3, 0);
    assert.ok(mesh.indices.every((i) => i < mesh.positions.length / 2));
    assert.ok(mesh.loops.length >= 1 && mesh.loops[0].hole === false);
    const w = rig.weights();
    assert.ok(w.bones instanceof Uint16Array && w.values instanceof Float32Array);
    assert.equal(w.values.length, (mesh.positions.length / 2) * w.influences);
    for (let v = 0; v < mesh.positions.length / 2; v++) {
      let sum = 0;
      for (let j = 0; j < w.influences; j++) sum += w.values[v * w.influences + j];
      assert.ok(Math.abs(sum - 1) < 1e-5, `vertex ${v} sums to ${sum}`);
    }
    const q = rig.quality();
    assert.equal(q.opaquePixelsOutside - q.opaquePixelsDropped, 0);
    assert.equal(q.meshLoops, q.maskLoopsKept);
    assert.equal(q.triangleCount, mesh.indices.length / 3);
  });

  test("PNG and RGBA give the same mesh", () => {
    const { width, height, rgba } = decodeWithPngjs("t-rex.png");
    const a = Rig.fromRgba(rgba, width, height);
    const b = Rig.fromPng(pngBytes("t-rex.png"));
    assert.deepEqual(a.mesh().positions, b.mesh().positions);
    assert.equal(a.width, 256);
  });

  test("skinning rotates the tail and writes into a caller's array", () => {
    const rig = rigged();
    const rest = rig.mesh().positions;
    const out = new Float32Array(rest.length);
    const returned = rig.skin({ bones: { tail: { rotate: 45 } } }, 0, out);
    assert.equal(returned, out);
    let moved = 0;
    for (let i = 0; i < rest.length; i++) moved = Math.max(moved, Math.abs(out[i] - rest[i]));
    assert.ok(moved > 10, `moved ${moved}`);
    const atRest = rig.skin({});
    for (let i = 0; i < rest.length; i++) assert.ok(Math.abs(atRest[i] - rest[i]) < 1e-3);
  });

  test("documents round-trip byte for byte, through save() and JSON.stringify", () => {
    const rig = rigged();
    rig.setClip({ name: "wag", duration: 1, bones: { tail: { rotate: [{ time: 0, value: -20 }, { time: 0.5, value: 20 }] } } });
    rig.skinning = "dualComplex";
    const saved = rig.save();
    const loaded = Rig.fromJSON(saved);
    assert.equal(loaded.save(), saved);
    assert.equal(Rig.fromJSON(JSON.parse(JSON.stringify(rig))).save(), saved);
    assert.deepEqual(loaded.clipNames, ["wag"]);
    assert.equal(loaded.skinning, "dualComplex");
    assert.deepEqual(loaded.skinClip("wag", 0.25), rig.skinClip("wag", 0.25));
    const doc = JSON.parse(saved);
    assert.equal(doc.layers[0].weights.influences, 4);
    assert.equal(doc.layers[0].mesh.vertices.length, rig.mesh().positions.length);
  });

  test("distance fields stay inside the sprite", () => {
    const rig = rigged();
    const field = rig.distanceField("tail");
    assert.equal(field.values.length, field.width * field.height);
    assert.equal(field.values[0], Infinity, "the transparent corner is unreachable");
    const nearest = field.values.reduce((m, d) => Math.min(m, d), Infinity);
    assert.ok(nearest < 1, `pixels on the bone are within a pixel of it, nearest ${nearest}`);
    const finite = field.values.filter(Number.isFinite).length;
    assert.ok(finite > 1000 && finite < field.values.length / 2, `${finite} reachable pixels`);
  });

  test("bad input throws coded errors and the rig stays usable", () => {
    const rig = rigged();
    const before = rig.save();
    assertCode(() => rig.setSkeleton({ bones: [{ name: "a", head: [0, 0], tail: [1, 1] }, { name: "a", head: [0, 0], tail: [1, 1] }] }), "BAD_SKELETON", /two bones are named "a"/);
    assertCode(() => rig.setSkeleton("{"), "BAD_SKELETON");
    assertCode(() => rig.skin({ bones: { wing: { rotate: 3 } } }), "BAD_POSE", /wing/);
    assertCode(() => rig.skin({ bones: { tail: { rotate: "x" } } }), "BAD_POSE");
    assertCode(() => rig.skin({}, 3), "NOT_FOUND", /no layer 3/);
    assertCode(() => rig.skin({}, 0, new Float32Array(3)), "BAD_ARGUMENT", /out has 3 floats/);
    assertCode(() => rig.skinClip("nope", 0), "NOT_FOUND", /no clip is named "nope"/);
    assertCode(() => rig.remesh({ tolerance: -1 }), "BAD_OPTION");
    assertCode(() => rig.remesh({ tolerence: 1 }), "BAD_OPTION", /unknown field `tolerence`/);
    assertCode(() => rig.computeWeights({ influences: 0 }), "BAD_OPTION", /^weight option influences must be 1 to 8, got 0$/);
    assertCode(() => rig.computeWeights({ metric: "taxicab" }), "BAD_OPTION", /unknown variant/);
    assertCode(() => { rig.skinning = "cubic"; }, "BAD_OPTION");
    assertCode(() => rig.setClip({ name: "x", duration: 1, bones: { wing: {} } }), "BAD_DOCUMENT", /wing/);
    assertCode(() => Rig.fromJSON({ format: "sprite-rig", version: 2 }), "BAD_DOCUMENT");
    const broken = JSON.parse(before);
    broken.layers[0].mesh.triangles[0] = 1e6;
    assertCode(() => Rig.fromJSON(broken), "BAD_DOCUMENT", /layers\[0\]\.mesh\.triangles\[0\]: index 1000000 is out of range/);
    assertCode(() => Rig.fromPng(new Uint8Array([1, 2, 3])), "BAD_IMAGE");
    assertCode(() => Rig.fromRgba(new Uint8Array(16), 100000, 100000), "LIMIT");
    assert.equal(rig.save(), before, "nothing changed");
    assert.ok(rig.skin({ bones: { tail: { rotate: 10 } } }).length > 0, "still usable");
  });

  test("free and Symbol.dispose release the rig", () => {
    const rig = Rig.fromPng(pngBytes("cat.png"));
    assert.equal(typeof rig[Symbol.dispose], "function");
    rig[Symbol.dispose]();
    assert.throws(() => rig.mesh());
  });
});

test("saved rig documents validate against docs/rig.schema.json", async () => {
  const { default: Ajv2020 } = await import("ajv/dist/2020.js");
  const schema = JSON.parse(readFileSync(new URL("../../docs/rig.schema.json", import.meta.url), "utf8"));
  const validate = new Ajv2020({ allErrors: true }).compile(schema);
  const rig = rigged();
  rig.setClip({ name: "wag", duration: 1, bones: { tail: { rotate: [{ time: 0, value: 0, interpolation: { bezier: [0.25, 0.1, 0.25, 1] } }] } }, drawOrder: [{ time: 0, order: ["sprite"] }] });
  const doc = JSON.parse(rig.save());
  assert.ok(validate(doc), JSON.stringify(validate.errors));
  // The options the rig was built with are in it, and checked too.
  assert.equal(doc.options.weights.smoothness, 16);
  assert.equal(doc.options.mesh.minAngle, 25);
  doc.options.weights.smoothnes = 3;
  assert.equal(validate(doc), false);
  delete doc.options.weights.smoothnes;
  // The schema has teeth: a renamed field fails it.
  doc.layers[0].mesh.verts = doc.layers[0].mesh.vertices;
  delete doc.layers[0].mesh.vertices;
  assert.equal(validate(doc), false);
  // Layers split into islands (their `island`), hidden, with allowed bones and draw order.
  const rgba = new Uint8Array(64 * 32 * 4);
  for (let y = 4; y < 28; y++) for (let x = 0; x < 64; x++) if ((x >= 4 && x < 28) || (x >= 36 && x < 60)) rgba[(y * 64 + x) * 4 + 3] = 255;
  const split = Rig.fromRgba(rgba, 64, 32);
  assert.equal(split.splitIslands(0), 2);
  split.setSkeleton({ bones: [{ name: "left", head: [8, 16], tail: [24, 16] }] });
  split.setLayerBones(1, ["left"]);
  split.setLayerDisplay(1, -3, false);
  split.computeWeights();
  const parts = JSON.parse(split.save());
  assert.deepEqual(parts.layers.map((l) => l.island), [0, 1]);
  assert.ok(validate(parts), JSON.stringify(validate.errors));
  parts.layers[0].island = -1;
  assert.equal(validate(parts), false);
});

test("layers: split by island, add another PNG, allowed bones and draw order", () => {
  // Two blobs on one 64x32 image.
  const rgba = new Uint8Array(64 * 32 * 4);
  for (let y = 4; y < 28; y++) for (let x = 0; x < 64; x++) if ((x >= 4 && x < 28) || (x >= 36 && x < 60)) rgba[(y * 64 + x) * 4 + 3] = 255;
  const rig = Rig.fromRgba(rgba, 64, 32);
  assert.equal(rig.splitIslands(0), 2);
  assert.deepEqual(rig.layerNames, ["sprite.1", "sprite.2"]);
  rig.setSkeleton({ bones: [{ name: "left", head: [8, 16], tail: [24, 16] }, { name: "right", head: [40, 16], tail: [56, 16] }] });
  rig.setLayerBones(1, ["left"]);
  rig.computeWeights();
  const w = rig.weights(1);
  for (let i = 0; i < w.values.length; i++) assert.ok(w.bones[i] === 0 || w.values[i] === 0);
  assert.equal(rig.addLayerPng("cat", pngBytes("cat.png")), 2);
  rig.setLayerDisplay(0, 9, true);
  assert.deepEqual(Array.from(rig.drawOrder()), [1, 2, 0]);
  assertCode(() => rig.setLayerBones(0, ["wing"]), "NOT_FOUND", /wing/);
  assertCode(() => rig.addLayerPng("cat", pngBytes("cat.png")), "BAD_ARGUMENT", /already used/);
  assertCode(() => rig.setLayerDisplay(0, 1.5, true), "BAD_ARGUMENT");
  assert.equal(Rig.fromJSON(rig.save()).save(), rig.save());
});

test("IK: a two-bone leg and a longer chain reach their targets", () => {
  const rig = Rig.fromRgba(new Uint8Array(200 * 200 * 4).fill(255), 200, 200);
  rig.setSkeleton({ bones: [
    { name: "upper", head: [20, 100], tail: [60, 100] },
    { name: "fore", parent: "upper", head: [60, 100], tail: [90, 100] },
    { name: "hand", parent: "fore", head: [90, 100], tail: [100, 100] },
  ] });
  const tipOf = (pose, i) => {
    const b = rig.poseBones(pose);
    return [b[4 * i + 2], b[4 * i + 3]];
  };
  const pose = rig.solveIk({}, { bones: ["upper", "fore"], target: [50, 140] });
  const [x, y] = tipOf(pose, 1);
  assert.ok(Math.hypot(x - 50, y - 140) < 0.01, `two-bone end at ${x}, ${y}`);
  const chain = rig.solveIk({}, { bones: ["upper", "fore", "hand"], target: [40, 150], iterations: 200 });
  const [cx, cy] = tipOf(chain, 2);
  assert.ok(Math.hypot(cx - 40, cy - 150) < 0.01, `chain end at ${cx}, ${cy}`);
  const half = rig.solveIk({}, { bones: ["upper", "fore"], target: [50, 140], mix: 0.5 });
  assert.ok(Math.abs(half.bones.upper.rotate - pose.bones.upper.rotate / 2) < 1e-3);
  assertCode(() => rig.solveIk({}, { bones: ["upper", "wing"], target: [0, 0] }), "NOT_FOUND", /wing/);
  assertCode(() => rig.solveIk({}, { bones: ["upper"], target: [0, 0], mix: 3 }), "BAD_ARGUMENT", /mix/);
  // 2^32 - 1 passes at an unreachable target would never return; at most 10000.
  assertCode(() => rig.solveIk({}, { bones: ["upper", "fore", "hand"], target: [9e6, 0], iterations: 4294967295 }), "BAD_ARGUMENT", /IK iterations/);
  assert.ok(rig.solveIk({}, { bones: ["upper", "fore", "hand"], target: [40, 150], iterations: 10000 }).bones.upper);
  assertCode(() => rig.solveIk({}, { bones: ["upper"] }), "BAD_ARGUMENT", /missing field `target`/);
});

test("a Rust panic reaches JS as an Error with code INTERNAL and its message", () => {
  assertCode(() => __panicForTests("deliberate"), "INTERNAL", /internal error \(please report\): panicked at .*deliberate/s);
  assert.match(version(), /^\d/);
});

test("locked bones keep their painted weights when the rest is recomputed or a bone moves", () => {
  const rig = rigged();
  const t = rig.skeleton().bones.findIndex((b) => b.name === "tail");
  // Where the tail shares its vertices with the body.
  assert.ok(rig.paintWeights({ bone: "tail", op: "add", x: 200, y: 150, radius: 20, strength: 0.5 }) > 0);
  const tailWeights = (w) => {
    const k = w.influences, out = new Float32Array(w.bones.length / k);
    for (let i = 0; i < w.bones.length; i++) if (w.bones[i] === t) out[Math.floor(i / k)] += w.values[i];
    return out;
  };
  const painted = tailWeights(rig.weights());
  assert.deepEqual(rig.lockedBones, []);
  rig.lockedBones = ["tail"];
  assert.deepEqual(rig.lockedBones, ["tail"]);
  rig.computeWeights();
  const neck = rig.skeleton().bones.find((b) => b.name === "neck");
  rig.moveBone("neck", [neck.head[0] + 2, neck.head[1]], [neck.tail[0] + 2, neck.tail[1]]);
  const kept = tailWeights(rig.weights());
  for (let v = 0; v < painted.length; v++) assert.ok(Math.abs(painted[v] - kept[v]) < 1e-6, `vertex ${v}`);
  // Without the lock a recompute undoes the painting.
  rig.lockedBones = [];
  rig.computeWeights();
  assert.ok(tailWeights(rig.weights()).some((w, v) => Math.abs(w - painted[v]) > 1e-3));
  assertCode(() => { rig.lockedBones = ["wing"]; }, "NOT_FOUND", /wing/);
  assertCode(() => { rig.lockedBones = "tail"; }, "BAD_ARGUMENT");
  assert.deepEqual(rig.lockedBones, []);
});
