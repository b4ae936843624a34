// Typed arrays that are not what they claim (a Proxy of one, an own throwing `length`, a
// prototype of the caller's), a view of wasm memory that a call detaches, and calls on freed
// objects: each call throws an Error with a code, and the object stays usable. Before the
// fix, an exception thrown inside the glue skipped the end of the Rust call that held the
// object borrowed, and every later call failed with an uncoded "recursive use of an object".
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { test } from "node:test";
import { Rig, Skinner } from "sprite-rig";
import { pngBytes } from "./helpers/fixtures.js";

const skeleton = JSON.parse(readFileSync(new URL("../skeletons/cat.json", import.meta.url), "utf8"));

function rigged() {
  const rig = Rig.fromPng(pngBytes("cat.png"));
  rig.setSkeleton(skeleton);
  rig.computeWeights();
  rig.setClip({ name: "c", duration: 1, bones: {} });
  return rig;
}

/** Typed arrays of `Kind` holding `values` that lie about themselves. */
function liars(Kind, values) {
  const own = new Kind(values);
  Object.defineProperty(own, "length", { get() { throw new Error("own length"); } });
  const ownSet = new Kind(values);
  Object.defineProperty(ownSet, "set", { value() { throw new Error("own set"); } });
  const proto = new Kind(values);
  Object.setPrototypeOf(proto, Object.create(Kind.prototype, { length: { get() { throw new Error("proto length"); } } }));
  const proxyProto = new Kind(values);
  Object.setPrototypeOf(proxyProto, new Proxy(Kind.prototype, { getPrototypeOf() { throw new Error("trap"); }, getOwnPropertyDescriptor() { throw new Error("trap"); } }));
  // A prototype that lies: its traps pass every check of the chain and throw on use.
  const lyingProto = new Kind(values);
  Object.setPrototypeOf(lyingProto, new Proxy(Kind.prototype, {
    get(target, key, receiver) {
      if (key === "length" || key === "set") throw new Error("trap");
      return Reflect.get(target, key, receiver);
    },
    getPrototypeOf() {
      return Kind.prototype;
    },
  }));
  const foreign = new Kind(values);
  Object.setPrototypeOf(foreign, Object.prototype);
  return { proxy: new Proxy(new Kind(values), {}), trap: new Proxy(new Kind(values), { get() { throw new Error("trap"); } }), own, ownSet, proto, proxyProto, lyingProto, foreign };
}

function throwsCoded(fn, code, label) {
  assert.throws(fn, (e) => e instanceof Error && e.code === code, label);
}

const PROXIES = new Set(["proxy", "trap"]);
const intrinsic = (name) => Object.getOwnPropertyDescriptor(Object.getPrototypeOf(Uint8Array.prototype), name).get;
/** What a typed array holds, read through the intrinsic getters (never its own members). */
function contents(array) {
  const [buffer, offset, length] = ["buffer", "byteOffset", "length"].map((n) => Reflect.apply(intrinsic(n), array, []));
  return [...new Float32Array(buffer, offset, length)];
}

/** A proxy is no typed array: BAD_ARGUMENT. A real one that lies about itself works: nothing is looked up on it. */
function refusedOrRight(name, call, check) {
  if (PROXIES.has(name)) return throwsCoded(call, "BAD_ARGUMENT", name);
  call();
  check?.();
}

test("a rig refuses proxies of typed arrays with BAD_ARGUMENT, reads lying real ones right, and stays usable", () => {
  const rig = rigged();
  const n = rig.mesh().positions.length;
  const rest = [...rig.skin({ bones: {} })];
  const before = rig.save();
  for (const [name, out] of Object.entries(liars(Float32Array, n))) {
    refusedOrRight(name, () => rig.skin({ bones: {} }, 0, out), () => assert.deepEqual(contents(out), rest, name));
    refusedOrRight(name, () => rig.skinClip("c", 0, 0, out));
  }
  assert.equal(rig.save(), before, "nothing changed");
  for (const [name, png] of Object.entries(liars(Uint8Array, pngBytes("crab.png")))) {
    refusedOrRight(name, () => Rig.fromPng(png).free());
    refusedOrRight(name, () => rig.addLayerPng(`x ${name}`, png));
  }
  rig.setSkeleton(skeleton);
  rig.computeWeights();
  rig.lockedBones = [];
  rig.addLayerPng("crab", pngBytes("crab.png"));
  assert.equal(rig.skin({ bones: {} }, 0, new Float32Array(n)).length, n);
  rig.free();
});

test("a skinner refuses proxies of typed arrays with BAD_ARGUMENT, reads lying real ones right, and stays usable", () => {
  const identity = new Float32Array([1, 0, 0, 1, 0, 0]);
  const skinner = new Skinner(new Float32Array([3, 4]), 1, new Uint16Array([0]), new Float32Array([1]), 1);
  for (const [name, out] of Object.entries(liars(Float32Array, 2))) {
    refusedOrRight(name, () => skinner.skin(identity, out), () => assert.deepEqual(contents(out), [3, 4], name));
    refusedOrRight(name, () => skinner.skinScalar(identity, out), () => assert.deepEqual(contents(out), [3, 4], name));
  }
  for (const [name, transforms] of Object.entries(liars(Float32Array, [1, 0, 0, 1, 5, 6]))) {
    refusedOrRight(name, () => skinner.skinToView(transforms), () => assert.deepEqual([...skinner.outputView()], [8, 10], name));
    refusedOrRight(name, () => new Skinner(transforms, 1, new Uint16Array([0, 0, 0]), new Float32Array([1, 1, 1]), 1).free());
  }
  for (const [name, bones] of Object.entries(liars(Uint16Array, [0]))) {
    refusedOrRight(name, () => new Skinner(new Float32Array(2), 1, bones, new Float32Array([1]), 1).free());
  }
  const out = new Float32Array(2);
  skinner.skin(new Float32Array([1, 0, 0, 1, 10, 20]), out);
  assert.deepEqual([...out], [13, 24]);
  assert.deepEqual([...skinner.skinToView(identity)], [3, 4]);
  skinner.free();
});

test("skinning into a view of wasm memory that the call detaches is a coded error, not a stuck skinner", () => {
  // 65,536 bones: the call's own allocations grow wasm memory, which detaches `out`.
  const boneCount = 65536;
  const skinner = new Skinner(new Float32Array(8).fill(1), 1, new Uint16Array(4), new Float32Array(4).fill(1), boneCount);
  const transforms = new Float32Array(6 * boneCount);
  for (let b = 0; b < boneCount; b++) transforms.set([1, 0, 0, 1, 2, 3], 6 * b);
  for (const mode of ["linear", "dualComplex"]) {
    const view = skinner.outputView();
    try {
      skinner.skin(transforms, view, mode);
    } catch (e) {
      assert.equal(e.code, "BAD_ARGUMENT", `${mode}: ${e.message}`);
    }
    const fresh = new Float32Array(8);
    skinner.skin(transforms, fresh, mode);
    assert.deepEqual([...fresh], [3, 4, 3, 4, 3, 4, 3, 4], mode);
    assert.equal(skinner.vertexCount, 4);
  }
  const rig = rigged();
  const n = rig.mesh().positions.length;
  const copy = new Skinner(new Float32Array(n), 1, new Uint16Array(n / 2), new Float32Array(n / 2).fill(1), 1);
  const view = copy.outputView();
  try {
    rig.skin({ bones: {} }, 0, view);
  } catch (e) {
    assert.equal(e.code, "BAD_ARGUMENT", e.message);
  }
  assert.equal(rig.skin({ bones: {} }).length, n, "the rig still answers");
  copy.free();
  rig.free();
  skinner.free();
});

test("calls on a freed rig or skinner throw FREED", () => {
  const rig = Rig.fromRgba(new Uint8Array(16 * 16 * 4).fill(255), 16, 16);
  rig.free();
  throwsCoded(() => rig.save(), "FREED", "save");
  throwsCoded(() => rig.width, "FREED", "width");
  throwsCoded(() => rig.mesh(), "FREED", "mesh");
  const skinner = new Skinner(new Float32Array(2), 1, new Uint16Array(1), new Float32Array([1]), 1);
  skinner.free();
  throwsCoded(() => skinner.skinToView(new Float32Array(6)), "FREED", "skinToView");
  throwsCoded(() => skinner.vertexCount, "FREED", "vertexCount");
});

test("a class called without new throws BAD_ARGUMENT", () => {
  // Regression: a bare TypeError without a code.
  throwsCoded(() => Skinner(new Float32Array(2), 1, new Uint16Array(1), new Float32Array([1]), 1), "BAD_ARGUMENT", "Skinner()");
  throwsCoded(() => Rig(), "BAD_ARGUMENT", "Rig()");
});

test("a finite pose whose transforms overflow is BAD_POSE, as documented", () => {
  // Regression: BAD_ARGUMENT ("skinning transform ... is not finite").
  const rig = rigged();
  const bone = skeleton.bones[0].name;
  throwsCoded(() => rig.skin({ bones: { [bone]: { scale: [3e38, 3e38] } } }), "BAD_POSE", "scale 3e38");
  assert.equal(rig.skin({ bones: {} }).length, rig.mesh().positions.length, "the rig still answers");
  rig.free();
});

test("subclasses of the typed arrays are accepted: node's Buffer, a class of the caller's", () => {
  // Regression of the check above: a Buffer (readFileSync's result) was refused.
  const rig = Rig.fromPng(readFileSync(new URL("../fixtures/cat.png", import.meta.url)));
  class Positions extends Float32Array {}
  const n = rig.mesh().positions.length;
  const out = new Positions(n);
  assert.equal(rig.skin({ bones: {} }, 0, out), out);
  assert.deepEqual([...out], [...rig.mesh().positions]);
  rig.addLayerPng("crab", readFileSync(new URL("../fixtures/crab.png", import.meta.url)));
  rig.free();
});
