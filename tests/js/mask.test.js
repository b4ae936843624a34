// The npm package in node: maskFromRgba / maskFromPng / decodePng against the native Rust
// results, and every bad input named in the foundation issue with its message and code.
import assert from "node:assert/strict";
import { describe, test } from "node:test";
import { decodePng, maskFromPng, maskFromRgba, version } from "sprite-rig";
import { countOpaque, decodeWithPngjs, nativeMaskStats, pngBytes, spriteNames } from "./helpers/fixtures.js";

const native = nativeMaskStats(128);

/** A PNG signature and an IHDR chunk claiming `width x height`, and nothing after. */
function headerOnlyPng(width, height) {
  const b = Buffer.alloc(33);
  Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]).copy(b, 0);
  b.writeUInt32BE(13, 8);
  b.write("IHDR", 12, "latin1");
  b.writeUInt32BE(width, 16);
  b.writeUInt32BE(height, 20);
  b.set([8, 6, 0, 0, 0], 24);
  return new Uint8Array(b);
}

/** Asserts `fn` throws an Error with `code` and a message matching `message`. */
function assertThrowsCode(fn, code, message) {
  assert.throws(fn, (error) => {
    assert.ok(error instanceof Error, `expected an Error, got ${error}`);
    assert.equal(error.code, code, `code of "${error.message}"`);
    if (message instanceof RegExp) assert.match(error.message, message);
    else assert.equal(error.message, message);
    return true;
  });
}

describe("maskFromRgba on the fixture sprites", () => {
  test("package loads in node with no init step", () => {
    assert.match(version(), /^\d+\.\d+\.\d+/);
  });

  for (const name of spriteNames) {
    test(`${name}: count and box match native Rust and a plain JS count`, () => {
      const { width, height, rgba } = decodeWithPngjs(name);
      const info = maskFromRgba(rgba, width, height, 128);
      const expected = native[name];
      assert.equal(info.opaqueCount, expected.opaqueCount);
      assert.equal(info.opaqueCount, countOpaque(rgba, 128));
      assert.deepEqual(info.bbox, expected.bbox);
      assert.deepEqual([info.width, info.height, info.threshold], [width, height, 128]);
    });
  }

  test("Uint8ClampedArray (ImageData.data) works and equals Uint8Array", () => {
    const { width, height, rgba } = decodeWithPngjs("t-rex.png");
    const clamped = new Uint8ClampedArray(rgba);
    assert.deepEqual(maskFromRgba(clamped, width, height, 128), maskFromRgba(rgba, width, height, 128));
  });

  test("threshold defaults to 128 and changes the count", () => {
    const { width, height, rgba } = decodeWithPngjs("cat.png");
    assert.equal(maskFromRgba(rgba, width, height).opaqueCount, native["cat.png"].opaqueCount);
    assert.equal(maskFromRgba(rgba, width, height, 1).opaqueCount, countOpaque(rgba, 1));
    assert.ok(countOpaque(rgba, 1) > countOpaque(rgba, 128));
  });

  test("maskFromPng and decodePng agree with pngjs", () => {
    for (const name of spriteNames) {
      assert.equal(maskFromPng(pngBytes(name), 128).opaqueCount, native[name].opaqueCount);
      const ours = decodePng(pngBytes(name));
      const theirs = decodeWithPngjs(name);
      assert.equal(ours.width, theirs.width);
      assert.equal(ours.height, theirs.height);
      assert.ok(ours.rgba instanceof Uint8Array);
      assert.ok(Buffer.from(ours.rgba).equals(Buffer.from(theirs.rgba)), `${name}: pixels differ`);
    }
  });
});

describe("bad input throws an Error with a code and leaves the module usable", () => {
  const rgba4x4 = new Uint8Array(64);

  test("buffer length not 4*w*h", () => {
    assertThrowsCode(() => maskFromRgba(rgba4x4, 4, 5), "BAD_IMAGE", "buffer length 64 does not match the image size: expected 80 bytes");
    assertThrowsCode(() => maskFromRgba(new Uint8Array(63), 4, 4), "BAD_IMAGE", "buffer length 63 does not match the image size: expected 64 bytes");
  });

  test("zero sizes", () => {
    assertThrowsCode(() => maskFromRgba(new Uint8Array(0), 0, 4), "BAD_IMAGE", "image size 0x4 is empty: width and height must be at least 1");
    assertThrowsCode(() => maskFromRgba(new Uint8Array(0), 4, 0), "BAD_IMAGE", "image size 4x0 is empty: width and height must be at least 1");
  });

  test("huge sizes", () => {
    assertThrowsCode(
      () => maskFromRgba(rgba4x4, 100000, 100000),
      "LIMIT",
      "image too large: image side limit exceeded: 100000 is over the maximum of 16384",
    );
    assertThrowsCode(
      () => maskFromRgba(rgba4x4, 16384, 16384),
      "LIMIT",
      "image too large: image pixels limit exceeded: 268435456 is over the maximum of 67108864",
    );
  });

  test("sizes that are not whole non-negative numbers", () => {
    assertThrowsCode(() => maskFromRgba(rgba4x4, -4, 4), "BAD_ARGUMENT", "width must be a whole number from 0 to 4294967295, got -4");
    assertThrowsCode(() => maskFromRgba(rgba4x4, 4, 1.5), "BAD_ARGUMENT", "height must be a whole number from 0 to 4294967295, got 1.5");
    assertThrowsCode(() => maskFromRgba(rgba4x4, NaN, 4), "BAD_ARGUMENT", "width must be a whole number from 0 to 4294967295, got NaN");
  });

  test("rgba that is not a byte array", () => {
    assertThrowsCode(() => maskFromRgba([0, 0, 0, 255], 1, 1), "BAD_ARGUMENT", "rgba must be a Uint8Array or Uint8ClampedArray");
    assertThrowsCode(() => maskFromRgba(new Float32Array(4), 1, 1), "BAD_ARGUMENT", "rgba must be a Uint8Array or Uint8ClampedArray");
  });

  test("threshold out of range", () => {
    for (const t of [0, 256, 1.5, -1, NaN]) {
      assertThrowsCode(() => maskFromRgba(rgba4x4, 4, 4, t), "BAD_OPTION", `threshold must be a whole number from 1 to 255, got ${t}`);
    }
  });

  test("truncated PNG", () => {
    const png = pngBytes("t-rex.png");
    assertThrowsCode(() => maskFromPng(png.subarray(0, png.length / 2)), "BAD_IMAGE", /^not a readable PNG: /);
    assertThrowsCode(() => maskFromPng(png.subarray(0, 16)), "BAD_IMAGE", "not a readable PNG: file ends inside the IHDR header");
    assertThrowsCode(() => decodePng(new Uint8Array([1, 2, 3])), "BAD_IMAGE", "not a readable PNG: missing PNG signature");
  });

  test("PNG header claiming 100000x100000 pixels is refused at once", () => {
    assertThrowsCode(
      () => maskFromPng(headerOnlyPng(100000, 100000)),
      "LIMIT",
      "image too large: image side limit exceeded: 100000 is over the maximum of 16384",
    );
    assertThrowsCode(() => decodePng(headerOnlyPng(100000, 100000)), "LIMIT", /image side limit exceeded/);
  });

  test("after every error above, the module still computes correct results", () => {
    const { width, height, rgba } = decodeWithPngjs("horse.png");
    assert.equal(maskFromRgba(rgba, width, height, 128).opaqueCount, native["horse.png"].opaqueCount);
  });
});
