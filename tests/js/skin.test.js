// The Skinner export in node: SIMD, scalar and a plain JS loop agree; dual-complex keeps a
// rigid single-bone motion; bad input throws coded errors and leaves `out` untouched.
import assert from "node:assert/strict";
import { test } from "node:test";
import { Skinner } from "sprite-rig";
import { randomScene, skinLinearPlainJs } from "../../bench/lib/plain-skin.js";

const maxDiff = (a, b) => a.reduce((m, x, i) => Math.max(m, Math.abs(x - b[i])), 0);

test("SIMD, scalar and plain JS linear blending agree within 1e-4 px", () => {
  const scene = randomScene({ vertices: 5000, bones: 32, k: 4 });
  const skinner = new Skinner(scene.rest, scene.k, scene.bones, scene.values, scene.boneCount);
  assert.equal(skinner.vertexCount, 5000);
  const simd = new Float32Array(10000);
  const scalar = new Float32Array(10000);
  const plain = new Float32Array(10000);
  skinner.skin(scene.transforms, simd);
  skinner.skinScalar(scene.transforms, scalar);
  skinLinearPlainJs(scene.rest, scene.k, scene.bones, scene.values, scene.transforms, plain);
  assert.ok(maxDiff(simd, scalar) <= 1e-4, `simd vs scalar ${maxDiff(simd, scalar)}`);
  assert.ok(maxDiff(simd, plain) <= 1e-3, `simd vs plain JS ${maxDiff(simd, plain)}`);
  assert.ok(maxDiff(simd, scene.rest) > 1, "the pose moved the vertices");
  // `using` needs a newer node; the method it calls is there.
  assert.equal(typeof skinner[Symbol.dispose], "function");
  skinner[Symbol.dispose]();
});

test("dual-complex equals linear for vertices with a single rigid influence", () => {
  const rest = new Float32Array([10, 0, 0, 10]);
  const bones = new Uint16Array([0, 0]);
  const values = new Float32Array([1, 1]);
  const s = Math.sin(0.5), c = Math.cos(0.5);
  const transforms = new Float32Array([c, s, -s, c, 3, 4]);
  const skinner = new Skinner(rest, 1, bones, values, 1);
  const linear = new Float32Array(4);
  const dual = new Float32Array(4);
  skinner.skin(transforms, linear, "linear");
  skinner.skin(transforms, dual, "dualComplex");
  assert.ok(maxDiff(linear, dual) < 1e-4, `${linear} vs ${dual}`);
  skinner.free();
});

test("bad input throws coded errors and leaves out untouched", () => {
  const check = (fn, code, message) =>
    assert.throws(fn, (e) => e instanceof Error && e.code === code && e.message === message);
  check(() => new Skinner(new Float32Array(4), 2, new Uint16Array(3), new Float32Array(3), 1), "BAD_ARGUMENT",
    "influence arrays do not fit: 3 bone indices and 3 weights for 2 per vertex");
  check(() => new Skinner(new Float32Array(2), 1, new Uint16Array([5]), new Float32Array([1]), 2), "BAD_ARGUMENT",
    "vertex 0 is influenced by bone 5, but there are only 2 bones");
  check(() => new Skinner(new Float32Array(4), 1, new Uint16Array([0]), new Float32Array([1]), 1), "BAD_ARGUMENT",
    "position array has 4 floats, expected 2 (2 per vertex)");
  check(() => new Skinner([0, 0], 1, new Uint16Array([0]), new Float32Array([1]), 1), "BAD_ARGUMENT", "rest must be a Float32Array");
  const skinner = new Skinner(new Float32Array([1, 2]), 1, new Uint16Array([0]), new Float32Array([1]), 1);
  const out = new Float32Array([7, 7]);
  check(() => skinner.skin(new Float32Array(5), out), "BAD_ARGUMENT", "transforms has 5 floats, expected 6 (6 for each of 1 bones)");
  check(() => skinner.skin(new Float32Array([1, 0, 0, 1, NaN, 0]), out), "BAD_ARGUMENT", "skinning transform of bone 0 is not finite");
  check(() => skinner.skin(new Float32Array([1, 0, 0, 1, 0, 0]), out, "cubic"), "BAD_OPTION",
    'skinning mode must be "linear" or "dualComplex", got "cubic"');
  check(() => skinner.skin(new Float32Array([1, 0, 0, 1, 0, 0]), new Float32Array(3)), "BAD_ARGUMENT", "out has 3 floats, expected 2");
  assert.deepEqual([...out], [7, 7]);
  // Still usable after the errors.
  skinner.skin(new Float32Array([1, 0, 0, 1, 10, 20]), out);
  assert.deepEqual([...out], [11, 22]);
});

const bits = (a) => new Uint32Array(a.buffer, a.byteOffset, a.length);
const sameBits = (a, b) => a.length === b.length && bits(a).every((x, i) => x === bits(b)[i]);

test("skin in chunks, skinToView and skinScalar agree bitwise over several chunks", () => {
  // 10001 vertices: four 2048-vertex chunks and a short one.
  const scene = randomScene({ vertices: 10001, bones: 32, k: 4, seed: 777 });
  const skinner = new Skinner(scene.rest, scene.k, scene.bones, scene.values, scene.boneCount);
  const simd = new Float32Array(20002);
  const scalar = new Float32Array(20002);
  const plain = new Float32Array(20002);
  skinner.skin(scene.transforms, simd);
  skinner.skinScalar(scene.transforms, scalar);
  skinLinearPlainJs(scene.rest, scene.k, scene.bones, scene.values, scene.transforms, plain);
  assert.ok(sameBits(simd, scalar), "SIMD and scalar differ");
  assert.ok(maxDiff(simd, plain) <= 1e-3, `simd vs plain JS ${maxDiff(simd, plain)}`);
  assert.ok(maxDiff(simd, scene.rest) > 1, "the pose moved the vertices");
  const view = skinner.skinToView(scene.transforms);
  assert.ok(view instanceof Float32Array && view.length === 20002);
  assert.ok(sameBits(view, simd), "view and skin differ");
  for (const mode of ["linear", "dualComplex"]) {
    const out = new Float32Array(20002);
    skinner.skin(scene.transforms, out, mode);
    assert.ok(sameBits(skinner.skinToView(scene.transforms, mode), out), `${mode}: view and skin differ`);
    assert.ok(sameBits(skinner.outputView(), out), `${mode}: outputView shows another pose`);
  }
  skinner.free();
});

test("skinToView and outputView: the latest pose, kept on errors, invalid once memory grows", () => {
  const rest = new Float32Array([1, 2, 3, 4]);
  const skinner = new Skinner(rest, 1, new Uint16Array([0, 1]), new Float32Array([1, 1]), 2);
  assert.deepEqual([...skinner.outputView()], [1, 2, 3, 4]);
  const shift = new Float32Array([1, 0, 0, 1, 10, 20, 1, 0, 0, 1, -1, -2]);
  const view = skinner.skinToView(shift, "linear");
  assert.deepEqual([...view], [11, 22, 2, 2]);
  const check = (fn, code, message) =>
    assert.throws(fn, (e) => e instanceof Error && e.code === code && e.message === message);
  check(() => skinner.skinToView(new Float32Array(6)), "BAD_ARGUMENT", "transforms has 6 floats, expected 12 (6 for each of 2 bones)");
  check(() => skinner.skinToView(new Float32Array([1, 0, 0, 1, 0, 0, 1, 0, 0, 1, Infinity, 0])), "BAD_ARGUMENT",
    "skinning transform of bone 1 is not finite");
  check(() => skinner.skinToView(shift, "cubic"), "BAD_OPTION", 'skinning mode must be "linear" or "dualComplex", got "cubic"');
  assert.deepEqual([...skinner.outputView()], [11, 22, 2, 2]);
  // `skin` into a caller's array leaves the skinner's own buffer alone.
  const out = new Float32Array(4);
  skinner.skin(new Float32Array([1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0]), out);
  assert.deepEqual([...out], [1, 2, 3, 4]);
  assert.deepEqual([...skinner.outputView()], [11, 22, 2, 2]);
  // Grow wasm memory (big skinners) until the buffer changes: the old view is then empty.
  const big = [];
  const n = 1 << 20;
  while (skinner.outputView().buffer === view.buffer && big.length < 16) {
    big.push(new Skinner(new Float32Array(2 * n), 1, new Uint16Array(n), new Float32Array(n), 1));
  }
  assert.notEqual(skinner.outputView().buffer, view.buffer, "memory did not grow");
  assert.equal(view.length, 0);
  assert.deepEqual([...skinner.outputView()], [11, 22, 2, 2]);
  for (const b of big) b.free();
  skinner.free();
});

test("a vertex without weight stays where it is, in every kernel and mode", () => {
  // Regression: linear blending moved it to the origin (a zero matrix); the Rust docs and
  // dual-complex skinning keep it. Vertices 0, 500 and 2999 of 3000 get no weight.
  for (const k of [4, 2]) {
    const scene = randomScene({ vertices: 3000, bones: 16, k, seed: 99 + k });
    for (const v of [0, 500, 2999]) scene.values.fill(0, v * k, (v + 1) * k);
    const skinner = new Skinner(scene.rest, k, scene.bones, scene.values, scene.boneCount);
    const outs = { plain: new Float32Array(6000), scalar: new Float32Array(6000) };
    skinLinearPlainJs(scene.rest, k, scene.bones, scene.values, scene.transforms, outs.plain);
    skinner.skinScalar(scene.transforms, outs.scalar);
    for (const mode of ["linear", "dualComplex"]) {
      outs[mode] = new Float32Array(6000);
      skinner.skin(scene.transforms, outs[mode], mode);
      outs[`${mode} view`] = skinner.skinToView(scene.transforms, mode).slice();
    }
    for (const [name, out] of Object.entries(outs)) {
      for (const v of [0, 500, 2999]) {
        assert.deepEqual([out[2 * v], out[2 * v + 1]], [scene.rest[2 * v], scene.rest[2 * v + 1]], `k = ${k}, ${name}, vertex ${v}`);
      }
      assert.ok(maxDiff(out, scene.rest) > 1, `${name}: the others move`);
    }
    assert.ok(sameBits(outs.linear, outs.scalar), `k = ${k}: SIMD and scalar differ`);
    skinner.free();
  }
});
