// The command line on fixed-seed random argument lists: commands, flags with and without
// values (numbers, NaN, words), good and bad input files, output paths that exist, nest or
// cannot be made. Every run must exit 0 or 1 (2 is an internal error), print no stack
// trace, put "sprite-rig: " before each line it writes to stderr, give one line for a
// failure with a single input, and write nothing into the output folder when it fails.
import assert from "node:assert/strict";
import { spawnSync } from "node:child_process";
import { mkdirSync, mkdtempSync, readdirSync, readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { test } from "node:test";
import { root } from "./helpers/fixtures.js";
import { tempDir } from "./helpers/tmp.js";

const bin = join(root, "bin/sprite-rig.js");
const run = (args) => spawnSync(process.execPath, [bin, ...args], { encoding: "utf8", timeout: 120_000 });

test("random argument lists exit 0 or 1 with clear lines and no partial output", () => {
  const base = tempDir("sprite-rig-cli-random-");
  const inputs = join(base, "in");
  mkdirSync(inputs);
  const cat = readFileSync(join(root, "tests/fixtures/cat.png"));
  const write = (name, data) => writeFileSync(join(inputs, name), data);
  write("cat.png", cat);
  write("cut.png", cat.subarray(0, 500));
  write("empty.png", "");
  write("skeleton.json", readFileSync(join(root, "tests/skeletons/cat.json")));
  write("cycle.json", '{"bones": [{"name": "a", "parent": "a", "head": [0, 0], "tail": [1, 1]}]}');
  write("broken.json", "{{{");
  write("pose.json", '{"bones": {"tail": {"rotate": 30}}}');
  write("huge-pose.json", '{"bones": {"tail": {"rotate": 1e999}}}');
  const made = run(["rig", join(inputs, "cat.png"), "--bones", join(inputs, "skeleton.json"), "--out", join(inputs, "cat.rig.json"), "--quiet"]);
  assert.equal(made.status, 0, made.stderr);
  const doc = JSON.parse(readFileSync(join(inputs, "cat.rig.json"), "utf8"));
  doc.clips = [{ name: "wag", duration: 1, bones: { tail: { rotate: [{ time: 0, value: -20 }, { time: 0.5, value: 20 }] } } }];
  write("clip.rig.json", JSON.stringify(doc));
  write("bad.rig.json", JSON.stringify({ ...doc, width: -1 }));
  const files = [...readdirSync(inputs).map((f) => join(inputs, f)), inputs, join(inputs, "missing.png")];
  const flags = ["--bones", "--auto-bones", "--bone-count", "--out", "--preview", "--threshold", "--tolerance", "--min-angle", "--vertex-budget", "--no-holes", "--smoothness", "--influences", "--weights", "--quiet", "--pose", "--clip", "--time", "--png", "--format", "--jobs", "--bogus"];
  const values = ["0", "-1", "1", "2.5", "NaN", "1e9", "abc", "", "smoothed", "spine", "gltf", "glb", "wag", "tail", "8"];

  let s = 20261214;
  const below = (n) => {
    s = (Math.imul(s, 1103515245) + 12345) >>> 0;
    return (s >>> 8) % n;
  };
  const pick = (a) => a[below(a.length)];
  for (let i = 0; i < 40; i++) {
    const out = mkdtempSync(join(base, "out-"));
    const args = [pick(["rig", "pose", "info", "export", "rig", "pose"])];
    args.push(pick(files));
    for (let k = below(5); k >= 0; k--) {
      const c = below(8);
      if (c < 2) args.push(pick(flags), pick(values));
      else if (c < 4) args.push(pick(flags), pick(files));
      else if (c < 5) args.push(pick(flags));
      else if (c < 7) args.push("--out", pick([out, join(out, "x.json"), `${join(out, "sub")}/`, join(out, "a/b/x.json"), join(inputs, "empty.png", "x.json")]));
      else args.push("--png", join(out, "p.png"));
    }
    const r = run(args);
    const what = `sprite-rig ${args.join(" ").replaceAll(base, "$TMP")}:\n${r.stderr}`;
    assert.ok(r.status === 0 || r.status === 1, `exit ${r.status} for ${what}`);
    assert.doesNotMatch(r.stderr, /\n\s+at .*:\d+:\d+/, `stack trace for ${what}`);
    const lines = r.stderr.split("\n").filter(Boolean);
    for (const line of lines) assert.match(line, /^sprite-rig: /, what);
    if (r.status === 1 && !args.includes("--json")) {
      const inputsGiven = args.filter((a) => files.includes(a)).length;
      if (args[0] !== "rig" || inputsGiven === 1) assert.equal(lines.length, 1, `one line for ${what}`);
      assert.deepEqual(readdirSync(out, { recursive: true }), [], `output written on failure: ${what}`);
    }
  }
});
