// Suggested skeletons (issue 10) through the JS API and the command line: the wasm build
// gives the same skeleton as the native core, the suggestion weights every vertex, bad
// options are coded errors, and `sprite-rig rig --auto-bones` writes a weighted rig.
import assert from "node:assert/strict";
import { execFileSync, spawnSync } from "node:child_process";
import { readdirSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { describe, test } from "node:test";
import { Rig } from "sprite-rig";
import { fixturesDir, pngBytes, root, spriteNames } from "./helpers/fixtures.js";
import { tempDir } from "./helpers/tmp.js";

const bin = join(root, "bin/sprite-rig.js");
const run = (args) => {
  const r = spawnSync(process.execPath, [bin, ...args], { encoding: "utf8" });
  return { code: r.status, stdout: r.stdout, stderr: r.stderr };
};
const tmp = () => tempDir("sprite-rig-autobones-");

/** Native suggestions keyed by sprite name, from `cargo run --example autobones -- --bones`. */
function nativeSuggestions() {
  const out = execFileSync("cargo", ["run", "--quiet", "--example", "autobones", "--", "--bones"], { cwd: root, encoding: "utf8" });
  const lines = out.trim().split("\n");
  const result = {};
  for (let i = 0; i + 1 < lines.length; i += 2) result[lines[i].split(":")[0]] = JSON.parse(lines[i + 1]);
  return result;
}

function assertCode(fn, code, pattern) {
  assert.throws(fn, (e) => {
    assert.ok(e instanceof Error);
    assert.equal(e.code, code, e.message);
    if (pattern) assert.match(e.message, pattern);
    return true;
  });
}

describe("suggestSkeleton", () => {
  test("matches the native core on every fixture and weights every vertex", () => {
    const native = nativeSuggestions();
    assert.equal(Object.keys(native).length, spriteNames.length);
    for (const file of spriteNames) {
      const rig = Rig.fromPng(pngBytes(file));
      const before = rig.skeleton();
      const skeleton = rig.suggestSkeleton();
      assert.deepEqual(rig.skeleton(), before, `${file}: suggesting does not change the rig`);
      assert.deepEqual(skeleton, native[file.replace(".png", "")], file);
      assert.ok(skeleton.bones.some((b) => b.name === "root" && b.parent === undefined), file);
      for (const b of skeleton.bones) assert.match(b.name, /^(island\d+\.)?(root|branch\d+\.\d+)$/, file);
      rig.setSkeleton(skeleton);
      rig.computeWeights();
      assert.equal(rig.weights().unreachable.length, 0, `${file}: every vertex reached`);
      rig.free();
    }
  });

  test("options: boneCount steers the count; bad values are BAD_ARGUMENT and leave the rig usable", () => {
    const rig = Rig.fromPng(pngBytes("horse.png"));
    const few = rig.suggestSkeleton({ boneCount: 12 }).bones.length;
    const many = rig.suggestSkeleton({ boneCount: 40 }).bones.length;
    assert.ok(many > few, `${many} > ${few}`);
    assert.ok(Math.abs(many - 40) <= 8, `about 40: ${many}`);
    const stiff = rig.suggestSkeleton({ bendAngle: 90, maxBoneLength: 1000 }).bones.length;
    const supple = rig.suggestSkeleton({ bendAngle: 10, maxBoneLength: 1000 }).bones.length;
    assert.ok(supple > stiff, `${supple} > ${stiff}`);
    assert.deepEqual(rig.suggestSkeleton({}), rig.suggestSkeleton(), "empty options are the defaults");
    assertCode(() => rig.suggestSkeleton({ bendAngle: NaN }), "BAD_ARGUMENT", /bendAngle/);
    assertCode(() => rig.suggestSkeleton({ minBranchLength: -1 }), "BAD_ARGUMENT", /minBranchLength/);
    assertCode(() => rig.suggestSkeleton({ maxBoneLength: Infinity }), "BAD_ARGUMENT", /maxBoneLength/);
    assertCode(() => rig.suggestSkeleton({ boneCount: 2.5 }), "BAD_ARGUMENT", /boneCount/);
    assertCode(() => rig.suggestSkeleton({ boneCount: 0 }), "BAD_ARGUMENT", /^option boneCount must be a whole number from 1 to 1024, got 0$/);
    assertCode(() => rig.suggestSkeleton({ bendAngle: 270 }), "BAD_ARGUMENT", /^option bendAngle must be a number from 0 to 180, got 270$/);
    assertCode(() => rig.suggestSkeleton({ maxBoneLength: 0.5 }), "BAD_ARGUMENT", /^option maxBoneLength must be a finite number >= 1, got 0.5$/);
    assertCode(() => rig.suggestSkeleton({ bendAngle: "30" }), "BAD_ARGUMENT", /bendAngle must be a number/);
    assertCode(() => rig.suggestSkeleton({ bones: 3 }), "BAD_ARGUMENT", /unknown option bones/);
    assertCode(() => rig.suggestSkeleton([1]), "BAD_ARGUMENT", /must be an object/);
    assertCode(() => rig.suggestSkeleton({ minIslandArea: 1e9 }), "BAD_IMAGE", /no opaque island/);
    assert.ok(rig.suggestSkeleton().bones.length > 3, "still usable");
    rig.free();
  });
});

describe("sprite-rig rig --auto-bones", () => {
  test("writes a rig with the suggested skeleton and weights", () => {
    const dir = tmp();
    const out = join(dir, "horse.rig.json");
    const r = run(["rig", `${fixturesDir}horse.png`, "--auto-bones", "--bone-count", "20", "--out", out]);
    assert.equal(r.code, 0, r.stderr);
    const doc = JSON.parse(readFileSync(out, "utf8"));
    const rig = Rig.fromPng(pngBytes("horse.png"));
    assert.deepEqual(doc.skeleton, rig.suggestSkeleton({ boneCount: 20 }));
    assert.match(r.stdout, new RegExp(`, ${doc.skeleton.bones.length} suggested bones`));
    assert.ok(doc.layers[0].weights, "weighted");
    const loaded = Rig.fromJSON(readFileSync(out, "utf8"));
    assert.equal(loaded.weights().values.length, (loaded.mesh().positions.length / 2) * loaded.weights().influences);
    rig.free();
    loaded.free();
  });

  test("--bones with --auto-bones, or its options without it, and bad options are bad input (exit 1)", () => {
    const dir = tmp();
    const image = `${fixturesDir}t-rex.png`;
    const cases = [
      [["rig", image, "--auto-bones", "--bones", join(root, "tests/skeletons/t-rex.json"), "--out", join(dir, "a.json")], 1, /--bones or --auto-bones, not both/],
      [["rig", image, "--bone-count", "9", "--out", join(dir, "b.json")], 1, /need --auto-bones/],
      [["rig", image, "--auto-bones", "--bend-angle=-5", "--out", join(dir, "c.json")], 1, /bendAngle must be a finite number >= 0, got -5/],
      [["rig", image, "--auto-bones", "--bone-count", "x", "--out", join(dir, "d.json")], 1, /--bone-count needs a number/],
    ];
    for (const [args, code, pattern] of cases) {
      const r = run(args);
      assert.equal(r.code, code, r.stderr);
      const lines = r.stderr.trim().split("\n");
      assert.equal(lines.length, 1, r.stderr);
      assert.match(lines[0], pattern);
    }
    assert.deepEqual(readdirSync(dir), [], "nothing written");
  });
});
