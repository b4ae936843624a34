// The sprite-rig command line, run as a real process: every command on the fixture sprites,
// and each bad input named in the issue gives exit code 1, one clear line, and no output file.
import assert from "node:assert/strict";
import { spawn, spawnSync } from "node:child_process";
import { closeSync, existsSync, lstatSync, mkdirSync, openSync, readdirSync, readFileSync, statSync, symlinkSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { describe, test } from "node:test";
import { Rig } from "sprite-rig";
import { PNG } from "pngjs";
import { fixturesDir, pngBytes, root, spriteNames } from "./helpers/fixtures.js";
import { tempDir } from "./helpers/tmp.js";

const bin = join(root, "bin/sprite-rig.js");
const skeleton = join(root, "tests/skeletons/t-rex.json");

function run(args, cwd) {
  const r = spawnSync(process.execPath, [bin, ...args], { cwd, encoding: "utf8" });
  return { code: r.status, stdout: r.stdout, stderr: r.stderr };
}

const tmp = () => tempDir("sprite-rig-cli-");

/** Asserts exit 1 with exactly one stderr line matching `pattern`, and nothing written in `dir`. */
function assertBadInput(result, pattern, dir, allowed = []) {
  assert.equal(result.code, 1, `exit code for: ${result.stderr}`);
  const lines = result.stderr.trim().split("\n");
  assert.equal(lines.length, 1, `one line: ${result.stderr}`);
  assert.match(lines[0], pattern);
  assert.deepEqual(readdirSync(dir).filter((f) => !allowed.includes(f)), [], "no output written");
}

/** A folder with the cat sprite, its weighted rig `R.json` with clip `c`, and a pose file. */
function clipRig() {
  const dir = tmp();
  const image = join(dir, "cat.png");
  writeFileSync(image, readFileSync(fixturesDir + "cat.png"));
  const rig = Rig.fromPng(pngBytes("cat.png"));
  rig.setSkeleton(JSON.parse(readFileSync(join(root, "tests/skeletons/cat.json"), "utf8")));
  rig.computeWeights();
  rig.setClip({ name: "c", duration: 1, bones: { tail: { rotate: [{ time: 0, value: 0 }, { time: 1, value: 40 }] } } });
  const rigFile = join(dir, "R.json");
  writeFileSync(rigFile, rig.save());
  rig.free();
  writeFileSync(join(dir, "pose.json"), JSON.stringify({ bones: { tail: { rotate: 20 } } }));
  return { dir, image, rigFile, pose: join(dir, "pose.json"), inputs: ["cat.png", "R.json", "pose.json"] };
}

describe("sprite-rig rig / info / pose", () => {
  test("rig meshes all eight sprites into a folder, each a valid rig document", () => {
    const dir = tmp();
    const r = run(["rig", ...spriteNames.map((n) => fixturesDir + n), "--out", `${dir}/`]);
    assert.equal(r.code, 0, r.stderr);
    assert.deepEqual(readdirSync(dir).sort(), spriteNames.map((n) => n.replace(".png", ".rig.json")).sort());
    for (const n of spriteNames) {
      const rig = Rig.fromJSON(readFileSync(join(dir, n.replace(".png", ".rig.json")), "utf8"));
      assert.ok(rig.mesh().indices.length > 0, n);
      rig.free();
    }
    assert.equal(r.stdout.trim().split("\n").length, 8);
  });

  test("rig --bones weights the mesh; info reports it; --json is machine-readable", () => {
    const dir = tmp();
    const out = join(dir, "t.json");
    assert.equal(run(["rig", fixturesDir + "t-rex.png", "--bones", skeleton, "--out", out, "--tolerance", "1.5", "--influences", "3", "--quiet"]).code, 0);
    const doc = JSON.parse(readFileSync(out, "utf8"));
    assert.equal(doc.layers[0].weights.influences, 3);
    assert.equal(doc.skeleton.bones.length, 8);
    const info = run(["info", out]);
    assert.equal(info.code, 0, info.stderr);
    assert.match(info.stdout, /8 bones, 1 layers/);
    assert.match(info.stdout, /weights: up to 3 influences/);
    assert.match(info.stdout, /mesh: min angle \d+\.\d°, .* 0 opaque px outside, .*loops 1\/1/);
    const json = JSON.parse(run(["info", out, "--json"]).stdout);
    assert.equal(json.layers[0].vertices, doc.layers[0].mesh.vertices.length / 2);
  });

  test("pose writes skinned vertices per layer, from a pose file or a clip", () => {
    const dir = tmp();
    const rig = Rig.fromPng(pngBytes("t-rex.png"));
    rig.setSkeleton(JSON.parse(readFileSync(skeleton, "utf8")));
    rig.computeWeights();
    rig.setClip({ name: "wag", duration: 1, bones: { tail: { rotate: [{ time: 0, value: 0 }, { time: 1, value: 40 }] } } });
    const rigFile = join(dir, "rig.json");
    writeFileSync(rigFile, rig.save());
    writeFileSync(join(dir, "pose.json"), JSON.stringify({ bones: { tail: { rotate: 20 } } }));
    assert.equal(run(["pose", rigFile, "--pose", join(dir, "pose.json"), "--out", join(dir, "a.json")]).code, 0);
    assert.equal(run(["pose", rigFile, "--clip", "wag", "--time", "0.5", "--out", join(dir, "b.json")]).code, 0);
    const a = JSON.parse(readFileSync(join(dir, "a.json"), "utf8"));
    const b = JSON.parse(readFileSync(join(dir, "b.json"), "utf8"));
    assert.equal(a.layers[0].name, "sprite");
    // Written in the shortest decimal form that reads back as the same float32.
    assert.deepEqual(a.layers[0].vertices.map(Math.fround), Array.from(rig.skin({ bones: { tail: { rotate: 20 } } })));
    assert.deepEqual(b.layers[0].vertices, a.layers[0].vertices, "the clip at 0.5 s is the same 20 degree pose");
  });

  test("rig --preview writes a contact sheet: the sprite, then one heat map per bone", () => {
    const dir = tmp();
    const r = run(["rig", fixturesDir + "t-rex.png", "--bones", skeleton, "--out", join(dir, "t.rig.json"), "--preview"]);
    assert.equal(r.code, 0, r.stderr);
    const sheet = PNG.sync.read(readFileSync(join(dir, "t.rig.preview.png")));
    // 1 + 8 tiles of 256 x 256 in a 3 x 3 grid.
    assert.deepEqual([sheet.width, sheet.height], [768, 768]);
  });

  test("pose --png renders the posed sprite: the rotated tail moved, the head did not", () => {
    const dir = tmp();
    const rig = join(dir, "t.rig.json");
    assert.equal(run(["rig", fixturesDir + "t-rex.png", "--bones", skeleton, "--out", rig, "--quiet"]).code, 0);
    writeFileSync(join(dir, "rest.json"), "{}");
    writeFileSync(join(dir, "wag.json"), JSON.stringify({ bones: { tail: { rotate: -40 } } }));
    assert.equal(run(["pose", rig, "--pose", join(dir, "rest.json"), "--png", join(dir, "rest.png")]).code, 0);
    assert.equal(run(["pose", rig, "--pose", join(dir, "wag.json"), "--png", join(dir, "wag.png")]).code, 0);
    const rest = PNG.sync.read(readFileSync(join(dir, "rest.png")));
    const wag = PNG.sync.read(readFileSync(join(dir, "wag.png")));
    const source = PNG.sync.read(readFileSync(fixturesDir + "t-rex.png"));
    const diff = (a, b, x0, y0, x1, y1) => {
      let worst = 0;
      for (let y = y0; y < y1; y++) for (let x = x0; x < x1; x++) for (let c = 0; c < 4; c++) worst = Math.max(worst, Math.abs(a.data[(y * 256 + x) * 4 + c] - b.data[(y * 256 + x) * 4 + c]));
      return worst;
    };
    // At rest the render is the sprite itself wherever the mesh covers it: every pixel at or
    // above the threshold (pixels below it may fall outside the mesh).
    let alphaOff = 0;
    for (let i = 3; i < rest.data.length; i += 4) if (source.data[i] >= 128) alphaOff = Math.max(alphaOff, Math.abs(rest.data[i] - source.data[i]));
    assert.ok(alphaOff <= 2, `rest render alpha differs by ${alphaOff}`);
    assert.ok(diff(rest, wag, 17, 32, 110, 120) <= 2, "head and arm unchanged");
    assert.ok(diff(rest, wag, 200, 60, 245, 150) > 100, "tail moved");
  });

  test("one bad file in a batch does not stop the others, and the summary names it", () => {
    const dir = tmp();
    const r = run(["rig", fixturesDir + "cat.png", join(dir, "missing.png"), fixturesDir + "crab.png", "--out", `${dir}/out/`]);
    assert.equal(r.code, 1);
    assert.deepEqual(readdirSync(join(dir, "out")).sort(), ["cat.rig.json", "crab.rig.json"]);
    assert.match(r.stderr, /missing\.png: no such file/);
    assert.match(r.stderr, /2 of 3 rigged; failed: .*missing\.png/);
  });
});

describe("sprite-rig rig --jobs: images rigged in parallel worker threads", () => {
  /** Every file under `dir`, path relative to it -> bytes. */
  const files = (dir) => Object.fromEntries(readdirSync(dir).sort().map((f) => [f, readFileSync(join(dir, f)).toString("base64")]));

  test("--jobs 1, 3 and the default write the same bytes and print the same lines, in input order", () => {
    const images = spriteNames.map((n) => fixturesDir + n);
    const outs = {};
    for (const jobs of [["--jobs", "1"], ["--jobs", "3"], []]) {
      const dir = tmp();
      const r = run(["rig", ...images, "--auto-bones", "--preview", "--out", `${dir}/`, ...jobs]);
      assert.equal(r.code, 0, r.stderr);
      assert.equal(r.stderr, "");
      outs[jobs.join(" ") || "default"] = { files: files(dir), stdout: r.stdout.replaceAll(dir, "$OUT") };
    }
    const [first, ...rest] = Object.values(outs);
    assert.equal(Object.keys(first.files).length, 16);
    assert.deepEqual(first.stdout.split("\n").filter(Boolean).map((l) => l.split(":")[0].split(",")[0]), spriteNames.map((n) => `$OUT/${n.replace(".png", ".rig.json")}`));
    for (const other of rest) assert.deepEqual(other, first);
  });

  test("a bad image among good ones: the same results and lines as one at a time", () => {
    const dir = tmp();
    writeFileSync(join(dir, "text.png"), "hello");
    const results = [1, 2].map((jobs) => {
      const out = join(dir, `out${jobs}`);
      const r = run(["rig", fixturesDir + "cat.png", join(dir, "text.png"), fixturesDir + "crab.png", "--out", `${out}/`, "--jobs", String(jobs), "--json"]);
      assert.equal(r.code, 1);
      return { json: JSON.parse(r.stdout.replaceAll(out, "$OUT")), written: readdirSync(out).sort() };
    });
    assert.deepEqual(results[0], results[1]);
    assert.deepEqual(results[0].written, ["cat.rig.json", "crab.rig.json"]);
    assert.deepEqual(results[0].json.results.map((r) => r.ok), [true, false, true]);
    assert.match(results[0].json.results[1].error, /text\.png: not a readable PNG/);
  });

  test("a bad --jobs, and two images that would write the same file, are refused before any work", () => {
    const dir = tmp();
    for (const bad of ["0", "1.5", "many", "", "257"]) {
      assertBadInput(run(["rig", fixturesDir + "cat.png", "--jobs", bad, "--out", join(dir, "o.json")]), /--jobs needs a whole number from 1 to 256, got "/, dir);
    }
    const other = join(dir, "other");
    mkdirSync(other);
    writeFileSync(join(other, "cat.png"), readFileSync(fixturesDir + "cat.png"));
    assertBadInput(run(["rig", fixturesDir + "cat.png", join(other, "cat.png"), "--out", `${dir}/out/`]), /cat\.png and .*other\/cat\.png would both write .*out\/cat\.rig\.json$/, dir, ["other"]);
    // The same image twice writes the same bytes twice: allowed.
    assert.equal(run(["rig", fixturesDir + "cat.png", fixturesDir + "cat.png", "--out", `${dir}/out/`, "--quiet"]).code, 0);
  });

  test("an internal error in a worker stops the batch and reaches the caller, with its stack", async () => {
    const { rigInWorkers } = await import("../../js/cli.js");
    // `out: 42` is no path: outputPath throws a TypeError in the worker, which is no input error.
    const plan = { mesh: {}, weights: {}, suggest: {}, skeleton: null, autoBones: false, out: 42, preview: false, count: 2 };
    await assert.rejects(rigInWorkers(plan, [fixturesDir + "cat.png", fixturesDir + "crab.png"], 2, () => {}), (error) => {
      assert.match(error.stack, /^TypeError/);
      assert.match(error.stack, /at outputPath .*\n.*at rigImage .*\n.*cli-worker\.js/);
      return true;
    });
  });
});

describe("sprite-rig: a file system that refuses to write is bad input, not an internal error", () => {
  test("rig, export and pose with --out under a file: exit 1, one line naming the file, nothing written", () => {
    const dir = tmp();
    const file = join(dir, "file");
    writeFileSync(file, "");
    const rigDoc = join(dir, "cat.rig.json");
    assert.equal(run(["rig", fixturesDir + "cat.png", "--out", rigDoc, "--quiet"]).code, 0);
    writeFileSync(join(dir, "pose.json"), JSON.stringify({ bones: {} }));
    const inputs = ["file", "cat.rig.json", "pose.json"];
    for (const jobs of ["1", "2"]) {
      assertBadInput(run(["rig", fixturesDir + "cat.png", "--out", `${file}/x/`, "--jobs", jobs]), /file\/x\/cat\.rig\.json: cannot write: part of the path is a file, not a folder$/, dir, inputs);
    }
    assertBadInput(run(["export", rigDoc, "--format", "spine", "--out", join(file, "e")]), /file\/e\/cat\.json: cannot write: part of the path is a file, not a folder$/, dir, inputs);
    assertBadInput(run(["pose", rigDoc, "--pose", join(dir, "pose.json"), "--png", join(dir, "p.png"), "--out", join(file, "p.json")]), /cannot write: part of the path is a file, not a folder$/, dir, inputs);
    assertBadInput(run(["info", join(file, "x.rig.json")]), /file\/x\.rig\.json: no such file \(part of the path is a file, not a folder\)$/, dir, inputs);
  });
});

describe("sprite-rig writes all of a command's files or none", () => {
  /** A rig document, a pose and, at `busy`, a folder with a file in it, in a new folder. */
  function setup(busy) {
    const dir = tmp();
    const rigDoc = join(dir, "cat.rig.json");
    assert.equal(run(["rig", fixturesDir + "cat.png", "--out", rigDoc, "--quiet"]).code, 0);
    writeFileSync(join(dir, "pose.json"), JSON.stringify({ bones: {} }));
    mkdirSync(join(dir, busy), { recursive: true });
    writeFileSync(join(dir, busy, "keep"), "mine");
    return { dir, rigDoc };
  }

  test("pose --out and --png: the --png a folder, so no skinned.json either, and an existing one keeps its bytes", () => {
    const { dir, rigDoc } = setup("busy.png");
    const pose = ["pose", rigDoc, "--pose", join(dir, "pose.json"), "--out", join(dir, "skinned.json"), "--png", join(dir, "busy.png")];
    assertBadInput(run(pose), /busy\.png: cannot write: is a folder$/, dir, ["cat.rig.json", "pose.json", "busy.png"]);
    writeFileSync(join(dir, "skinned.json"), "old bytes");
    assertBadInput(run(pose), /busy\.png: cannot write: is a folder$/, dir, ["cat.rig.json", "pose.json", "busy.png", "skinned.json"]);
    assert.equal(readFileSync(join(dir, "skinned.json"), "utf8"), "old bytes");
    assert.deepEqual(readdirSync(join(dir, "busy.png")), ["keep"]);
  });

  test("rig --preview and export --format spine: a later file a folder, so none of the earlier ones", () => {
    const { dir } = setup("out/cat.rig.preview.png");
    for (const jobs of ["1", "2"]) {
      const r = run(["rig", fixturesDir + "cat.png", fixturesDir + "crab.png", "--out", `${dir}/out/`, "--preview", "--jobs", jobs]);
      assert.equal(r.code, 1);
      assert.match(r.stderr, /^sprite-rig: .*out\/cat\.rig\.preview\.png: cannot write: is a folder\n/);
      assert.deepEqual(readdirSync(join(dir, "out")).sort(), ["cat.rig.preview.png", "crab.rig.json", "crab.rig.preview.png"]);
    }
    mkdirSync(join(dir, "spine", "cat.png"), { recursive: true });
    writeFileSync(join(dir, "spine", "cat.json"), "old skeleton");
    assertBadInput(run(["export", join(dir, "cat.rig.json"), "--format", "spine", "--out", join(dir, "spine")]), /spine\/cat\.png: cannot write: is a folder$/, join(dir, "spine"), ["cat.png", "cat.json"]);
    assert.equal(readFileSync(join(dir, "spine", "cat.json"), "utf8"), "old skeleton");
  });

  test("a rename that fails after others succeeded puts the earlier files back, with and without hard links", async () => {
    const { writeAll } = await import("../../js/cli.js");
    const fs = (await import("node:fs")).default;
    const { syncBuiltinESMExports } = await import("node:module");
    const [realRename, realLink] = [fs.renameSync, fs.linkSync];
    const refuse = (code, syscall) => Object.assign(new Error(`${code}: refused`), { code, syscall });
    for (const hardLinks of [true, false]) {
      const dir = tmp();
      const [a, b, c] = ["a.json", "b.png", "c.atlas"].map((f) => join(dir, f));
      const files = [[a, "new a"], [b, "new b"], [c, "new c"]];
      // The file system refuses to put the new c.atlas in place (after a.json and b.png are).
      fs.renameSync = (from, to) => {
        if (to === c && from.endsWith(".tmp")) throw refuse("EACCES", "rename");
        return realRename(from, to);
      };
      if (!hardLinks) fs.linkSync = () => { throw refuse("EPERM", "link"); };
      syncBuiltinESMExports();
      try {
        assert.throws(() => writeAll(files), { message: `${c}: cannot write: permission denied` });
        assert.deepEqual(readdirSync(dir), [], "no new file, no temporary one");
        writeFileSync(a, "old a");
        writeFileSync(c, "old c");
        assert.throws(() => writeAll(files), { message: `${c}: cannot write: permission denied` });
        assert.deepEqual(readdirSync(dir).sort(), ["a.json", "c.atlas"], "the old files, no new or kept one");
        assert.deepEqual([a, c].map((f) => readFileSync(f, "utf8")), ["old a", "old c"]);
        fs.renameSync = realRename;
        syncBuiltinESMExports();
        writeAll(files);
        assert.deepEqual(readdirSync(dir).sort(), ["a.json", "b.png", "c.atlas"]);
        assert.deepEqual([a, b, c].map((f) => readFileSync(f, "utf8")), ["new a", "new b", "new c"]);
      } finally {
        fs.renameSync = realRename;
        fs.linkSync = realLink;
        syncBuiltinESMExports();
      }
    }
  });
});

describe("sprite-rig takes back the folders it made when a write fails", () => {
  test("folders made for the outputs of a failed write are removed, folders that were there stay", async () => {
    const { writeAll } = await import("../../js/cli.js");
    const fs = (await import("node:fs")).default;
    const { syncBuiltinESMExports } = await import("node:module");
    const realRename = fs.renameSync;
    const dir = tmp();
    mkdirSync(join(dir, "kept"));
    const [a, b] = [join(dir, "new", "deep", "a.json"), join(dir, "kept", "more", "b.png")];
    fs.renameSync = (from, to) => {
      if (to === b && from.endsWith(".tmp")) throw Object.assign(new Error("EACCES: refused"), { code: "EACCES", syscall: "rename" });
      return realRename(from, to);
    };
    syncBuiltinESMExports();
    try {
      // Before: new/deep and kept/more stayed behind, empty.
      assert.throws(() => writeAll([[a, "a"], [b, "b"]]), { message: `${b}: cannot write: permission denied` });
      assert.deepEqual(readdirSync(dir), ["kept"]);
      assert.deepEqual(readdirSync(join(dir, "kept")), []);
    } finally {
      fs.renameSync = realRename;
      syncBuiltinESMExports();
    }
    writeAll([[a, "a"], [b, "b"]]);
    assert.deepEqual([a, b].map((f) => readFileSync(f, "utf8")), ["a", "b"]);
    // A path through `..` is the path without it: no folder `new2` is made, and the
    // user's empty `kept2` stays. Before, `new2` was made and `kept2` removed.
    mkdirSync(join(dir, "kept2"));
    const c = `${dir}/new2/../kept2/c.json`;
    fs.renameSync = (from, to) => {
      if (to === join(dir, "kept2", "c.json") && from.endsWith(".tmp")) throw Object.assign(new Error("EACCES: refused"), { code: "EACCES", syscall: "rename" });
      return realRename(from, to);
    };
    syncBuiltinESMExports();
    try {
      assert.throws(() => writeAll([[c, "c"]]), { message: `${join(dir, "kept2", "c.json")}: cannot write: permission denied` });
    } finally {
      fs.renameSync = realRename;
      syncBuiltinESMExports();
    }
    assert.deepEqual(readdirSync(dir).sort(), ["kept", "kept2", "new"]);
    writeAll([[c, "c"]]);
    assert.equal(readFileSync(join(dir, "kept2", "c.json"), "utf8"), "c");
  });
});

describe("sprite-rig never writes over one of its input files", () => {
  /** Every entry of `dir` -> its bytes (a file) or its kind. */
  const contents = (dir) => Object.fromEntries(readdirSync(dir, { withFileTypes: true }).map((e) => [e.name, e.isFile() ? readFileSync(join(dir, e.name), "base64") : e.isSymbolicLink() ? "link" : "folder"]));

  /** Asserts the refusal for `output` and that everything in `dir` is as it was. */
  function assertRefused(result, output, input, dir) {
    const before = contents(dir);
    const r = result();
    assert.equal(r.code, 1, r.stderr);
    assert.equal(r.stderr, `sprite-rig: ${output} would overwrite the input ${input}\n`);
    assert.deepEqual(contents(dir), before, "everything as it was");
  }

  test("rig: a bad mesh or weight flag with several images is one line, before any image", () => {
    // Regression: each image failed on its own, one line per image blaming the image.
    const dir = tmp();
    for (const flags of [["--threshold", "0"], ["--influences", "99"], ["--smoothness", "-1"]]) {
      for (const jobs of ["1", "2"]) {
        const r = run(["rig", fixturesDir + "cat.png", fixturesDir + "crab.png", "--out", dir, "--jobs", jobs, ...flags]);
        assert.equal(r.code, 1, r.stderr);
        assert.equal(r.stderr.split("\n").filter(Boolean).length, 1, `${flags}: ${r.stderr}`);
        assert.ok(!r.stderr.includes("cat.png") && !r.stderr.includes("crab.png"), r.stderr);
        assert.deepEqual(readdirSync(dir), [], "nothing written");
      }
    }
  });

  test("rig: --bones with an empty name is an unreadable file, not no skeleton", () => {
    // Regression: the empty string read as no --bones, and the rig was written without bones.
    const dir = tmp();
    for (const extra of [[], ["--auto-bones"]]) {
      const r = run(["rig", fixturesDir + "cat.png", "--bones", "", "--out", join(dir, "cat.json"), ...extra]);
      assert.equal(r.code, 1, r.stderr);
      assert.equal(r.stderr.split("\n").filter(Boolean).length, 1, r.stderr);
      assert.deepEqual(readdirSync(dir), []);
    }
  });

  test("pose: the same file for --out and --png is refused, nothing written", () => {
    // Regression: the PNG replaced the JSON and the command exited 0.
    const dir = tmp();
    const rigFile = join(dir, "t.json");
    assert.equal(run(["rig", fixturesDir + "t-rex.png", "--bones", skeleton, "--out", rigFile, "--quiet"]).code, 0);
    writeFileSync(join(dir, "pose.json"), JSON.stringify({ bones: {} }));
    const before = contents(dir);
    const out = join(dir, "both.png");
    const r = run(["pose", rigFile, "--pose", join(dir, "pose.json"), "--out", out, "--png", join(dir, ".", "both.png")]);
    assert.equal(r.code, 1, r.stderr);
    assert.equal(r.stderr, `sprite-rig: ${join(dir, ".", "both.png")} is given for two outputs of one command\n`);
    assert.deepEqual(contents(dir), before, "nothing written");
  });

  test("export: a rig document named t-rex.json exported to its own folder, also through a symbolic link", () => {
    const dir = tmp();
    assert.equal(run(["rig", fixturesDir + "t-rex.png", "--bones", skeleton, "--out", join(dir, "t-rex.json"), "--quiet"]).code, 0);
    assertRefused(() => run(["export", "t-rex.json", "--format", "spine", "--out", "."], dir), join(dir, "t-rex.json"), "t-rex.json", dir);
    assertRefused(() => run(["export", join(dir, "t-rex.json"), "--format", "spine", "--out", dir]), join(dir, "t-rex.json"), join(dir, "t-rex.json"), dir);
    symlinkSync(dir, join(dir, "link"));
    assertRefused(() => run(["export", join(dir, "t-rex.json"), "--format", "spine", "--out", join(dir, "link")]), join(dir, "link", "t-rex.json"), join(dir, "t-rex.json"), dir);
    // Into another folder it is exported as before.
    assert.equal(run(["export", join(dir, "t-rex.json"), "--format", "spine", "--out", join(dir, "spine"), "--quiet"]).code, 0);
    assert.deepEqual(readdirSync(join(dir, "spine")).sort(), ["t-rex.atlas", "t-rex.json", "t-rex.png"]);
  });

  test("pose: --out onto the rig document, --png onto the pose; rig: --out onto the image or the skeleton, a preview onto an image", () => {
    const dir = tmp();
    const rigDoc = join(dir, "cat.rig.json");
    assert.equal(run(["rig", fixturesDir + "cat.png", "--out", rigDoc, "--quiet"]).code, 0);
    const pose = join(dir, "pose.json");
    writeFileSync(pose, JSON.stringify({ bones: {} }));
    assertRefused(() => run(["pose", rigDoc, "--pose", pose, "--out", rigDoc]), rigDoc, rigDoc, dir);
    assertRefused(() => run(["pose", rigDoc, "--pose", pose, "--out", join(dir, "skinned.json"), "--png", pose]), pose, pose, dir);
    const image = join(dir, "cat.png");
    writeFileSync(image, readFileSync(fixturesDir + "cat.png"));
    const bones = join(dir, "bones.json");
    writeFileSync(bones, readFileSync(join(root, "tests/skeletons/cat.json")));
    assertRefused(() => run(["rig", image, "--out", image]), image, image, dir);
    assertRefused(() => run(["rig", image, "--bones", bones, "--out", bones]), bones, bones, dir);
    const sheet = join(dir, "x.preview.png");
    writeFileSync(sheet, readFileSync(fixturesDir + "cat.png"));
    assertRefused(() => run(["rig", sheet, "--out", join(dir, "x.json"), "--preview"]), sheet, sheet, dir);
    // In a batch: the contact sheet of crab.png would replace another image of the batch.
    const other = join(dir, "crab.rig.preview.png");
    writeFileSync(other, readFileSync(fixturesDir + "cat.png"));
    assertRefused(() => run(["rig", fixturesDir + "crab.png", other, "--out", `${dir}/`, "--preview", "--jobs", "2"]), other, other, dir);
  });
});

describe("sprite-rig: output file names up to the file system's limit", () => {
  test("a 250-byte name is written, also by parallel workers, and no temporary file is left", () => {
    const dir = tmp();
    const long = "b".repeat(245);
    const r = run(["rig", fixturesDir + "cat.png", "--out", join(dir, `${long}.json`), "--quiet"]);
    assert.equal(r.code, 0, r.stderr);
    assert.deepEqual(readdirSync(dir), [`${long}.json`]);
    // Two images whose stems give 249-byte rig documents, rigged on two worker threads.
    const images = join(dir, "in");
    mkdirSync(images);
    for (const c of ["c", "d"]) writeFileSync(join(images, `${c.repeat(240)}.png`), readFileSync(fixturesDir + "cat.png"));
    const out = join(dir, "out");
    const rj = run(["rig", join(images, `${"c".repeat(240)}.png`), join(images, `${"d".repeat(240)}.png`), "--out", `${out}/`, "--jobs", "2", "--quiet"]);
    assert.equal(rj.code, 0, rj.stderr);
    assert.deepEqual(readdirSync(out).sort(), [`${"c".repeat(240)}.rig.json`, `${"d".repeat(240)}.rig.json`]);
  });
});

describe("sprite-rig bad input: exit 1, one line, no partial output", () => {
  const png = readFileSync(fixturesDir + "t-rex.png");

  test("missing file, not a PNG, truncated PNG, PNG claiming 100000x100000", () => {
    const dir = tmp();
    writeFileSync(join(dir, "text.png"), "hello");
    writeFileSync(join(dir, "cut.png"), png.subarray(0, png.length >> 1));
    const huge = Buffer.from(png.subarray(0, 33));
    huge.writeUInt32BE(100000, 16);
    huge.writeUInt32BE(100000, 20);
    writeFileSync(join(dir, "huge.png"), huge);
    const inputs = ["text.png", "cut.png", "huge.png"];
    assertBadInput(run(["rig", join(dir, "nope.png"), "--out", join(dir, "o.json")]), /nope\.png: no such file$/, dir, inputs);
    assertBadInput(run(["rig", join(dir, "text.png"), "--out", join(dir, "o.json")]), /text\.png: not a readable PNG: missing PNG signature$/, dir, inputs);
    assertBadInput(run(["rig", join(dir, "cut.png"), "--out", join(dir, "o.json")]), /cut\.png: not a readable PNG: /, dir, inputs);
    assertBadInput(run(["rig", join(dir, "huge.png"), "--out", join(dir, "o.json")]), /huge\.png: image too large: image side limit exceeded: 100000 is over the maximum of 16384$/, dir, inputs);
  });

  test("skeletons with an unknown parent, a non-finite number, or malformed JSON", () => {
    const dir = tmp();
    writeFileSync(join(dir, "parent.json"), JSON.stringify({ bones: [{ name: "a", parent: "ghost", head: [0, 0], tail: [1, 1] }] }));
    writeFileSync(join(dir, "nan.json"), '{"bones": [{"name": "a", "head": [1e999, 0], "tail": [1, 1]}]}');
    writeFileSync(join(dir, "broken.json"), '{"bones": [');
    const inputs = ["parent.json", "nan.json", "broken.json"];
    const rigWith = (s) => run(["rig", fixturesDir + "t-rex.png", "--bones", join(dir, s), "--out", join(dir, "o.json")]);
    assertBadInput(rigWith("parent.json"), /parent\.json: .*ghost/, dir, inputs);
    assertBadInput(rigWith("nan.json"), /nan\.json: .*(finite|number)/, dir, inputs);
    assertBadInput(rigWith("broken.json"), /broken\.json: malformed JSON/, dir, inputs);
  });

  test("JSON inputs that are not UTF-8 are refused, not decoded with U+FFFD", () => {
    // Before: a Latin-1 "bé" was read as "b\ufffd", rigged, and saved under that name.
    const dir = tmp();
    writeFileSync(join(dir, "latin1.json"), Buffer.concat([Buffer.from('{"bones":[{"name":"b'), Buffer.from([0xe9]), Buffer.from('","head":[10,10],"tail":[20,20]}]}')]));
    const rig = Rig.fromPng(pngBytes("cat.png"));
    const docBytes = Buffer.from(rig.save().replace('"name":"sprite"', '"name":"sprit@"'));
    docBytes[docBytes.indexOf("@")] = 0xe9;
    writeFileSync(join(dir, "latin1.rig.json"), docBytes);
    const inputs = ["latin1.json", "latin1.rig.json"];
    assertBadInput(run(["rig", fixturesDir + "t-rex.png", "--bones", join(dir, "latin1.json"), "--out", join(dir, "o.json")]), /latin1\.json: is not UTF-8 text/, dir, inputs);
    assertBadInput(run(["info", join(dir, "latin1.rig.json")]), /latin1\.rig\.json: is not UTF-8 text/, dir, inputs);
    // UTF-8 names still load.
    writeFileSync(join(dir, "utf8.json"), JSON.stringify({ bones: [{ name: "bé", head: [10, 10], tail: [20, 20] }] }));
    const ok = run(["rig", fixturesDir + "t-rex.png", "--bones", join(dir, "utf8.json"), "--out", join(dir, "o.json")]);
    assert.equal(ok.code, 0, ok.stderr);
    assert.equal(JSON.parse(readFileSync(join(dir, "o.json"), "utf8")).skeleton.bones[0].name, "bé");
  });

  test("a rig document with an out-of-range index, and a pose naming an unknown bone", () => {
    const dir = tmp();
    const rig = Rig.fromPng(pngBytes("cat.png"));
    const doc = rig.toJSON();
    doc.layers[0].mesh.triangles[2] = 99999;
    writeFileSync(join(dir, "bad.rig.json"), JSON.stringify(doc));
    writeFileSync(join(dir, "good.rig.json"), rig.save());
    writeFileSync(join(dir, "pose.json"), JSON.stringify({ bones: { wing: { rotate: 3 } } }));
    const inputs = ["bad.rig.json", "good.rig.json", "pose.json"];
    assertBadInput(run(["info", join(dir, "bad.rig.json")]), /bad\.rig\.json: invalid rig document at layers\[0\]\.mesh\.triangles\[2\]: index 99999 is out of range/, dir, inputs);
    assertBadInput(run(["pose", join(dir, "bad.rig.json"), "--pose", join(dir, "pose.json"), "--out", join(dir, "o.json")]), /bad\.rig\.json: invalid rig document/, dir, inputs);
    assertBadInput(run(["pose", join(dir, "good.rig.json"), "--pose", join(dir, "pose.json"), "--out", join(dir, "o.json")]), /pose\.json: pose names bone "wing"/, dir, inputs);
    assertBadInput(run(["pose", join(dir, "good.rig.json"), "--clip", "walk", "--out", join(dir, "o.json")]), /good\.rig\.json: no clip is named "walk"/, dir, inputs);
  });

  test("usage errors", () => {
    const dir = tmp();
    assertBadInput(run(["dance"], dir), /unknown command "dance"/, dir, []);
    assertBadInput(run(["rig", fixturesDir + "cat.png", "--tolerance", "lots", "--out", join(dir, "o.json")]), /--tolerance needs a number, got "lots"/, dir);
    assertBadInput(run(["rig", fixturesDir + "cat.png", "--bogus"], dir), /Unknown option '--bogus'/, dir);
    // node's own message for a flag missing its value spans three lines: printed as one.
    assertBadInput(run(["rig", fixturesDir + "cat.png", "--threshold", "--min-angle"], dir), /Option '--threshold' argument is ambiguous\. Did you forget .* use '--threshold=-XYZ'\.$/, dir);
    assert.equal(existsSync(join(dir, "o.json")), false);
  });
});

test("a progress bar goes to stderr only when it is a terminal, and never with --quiet", async () => {
  const { main } = await import("../../js/cli.js");
  const sink = (isTTY) => ({ isTTY, text: "", write(s) { this.text += s; } });
  const dir = tmp();
  for (const [isTTY, quiet, expectBar] of [[true, false, true], [false, false, false], [true, true, false]]) {
    const io = { stdout: sink(false), stderr: sink(isTTY) };
    const args = ["rig", fixturesDir + "cat.png", fixturesDir + "crab.png", "--out", `${dir}/`, ...(quiet ? ["--quiet"] : [])];
    assert.equal(await main(args, io), 0);
    assert.equal(/\[#+\.*\] \d+% 2\/2 crab\.png: writing/.test(io.stderr.text), expectBar, io.stderr.text);
  }
});

describe("sprite-rig: empty flag values, --help, one-line errors, --time range", () => {
  /** A folder with cat.png and a rig document of it, R.json, with the clip "c" bending the tail. */

  test("a flag given an empty value is refused naming it, before any file is written: every string flag of every command", async () => {
    // Regression: "" read as "not given": `pose --png ""` wrote no PNG and exited 0, `--pose ""`
    // with --clip posed the clip, `rig --out ""` wrote cat.rig.json beside the image.
    const { OPTION_TABLES } = await import("../../js/cli.js");
    const { dir, image, rigFile, inputs } = clipRig();
    const out = join(dir, "out");
    const bases = {
      rig: ["rig", image, "--out", join(out, "o.json")],
      pose: ["pose", rigFile, "--clip", "c", "--out", join(out, "a.json"), "--png", join(out, "a.png")],
      export: ["export", rigFile, "--format", "spine", "--out", out],
    };
    let checked = 0;
    for (const [command, options] of Object.entries(OPTION_TABLES)) {
      for (const [name, option] of Object.entries(options)) {
        if (option.type !== "string") continue;
        const base = bases[command];
        const at = base.indexOf(`--${name}`);
        const argvs = [at >= 0 ? base.with(at + 1, "") : [...base, `--${name}`, ""], [...base, `--${name}=`]];
        if (option.short) argvs.push([...base, `-${option.short}`, ""]);
        for (const argv of argvs) {
          const r = run(argv);
          assertBadInput(r, new RegExp(`^sprite-rig: .*--${name}(?![\\w-])`), dir, inputs);
          checked++;
        }
      }
    }
    assert.ok(checked >= 40, `${checked} command lines`);
    // The three of the report, with their messages.
    assertBadInput(run(["pose", rigFile, "--clip", "c", "--out", join(dir, "a.json"), "--png", ""]), /^sprite-rig: --png needs a value$/, dir, inputs);
    assertBadInput(run(["pose", rigFile, "--pose", "", "--clip", "c", "--out", join(dir, "b.json")]), /^sprite-rig: --pose needs a value$/, dir, inputs);
    assertBadInput(run(["rig", image, "--out", ""]), /^sprite-rig: --out needs a value$/, dir, inputs);
    assertBadInput(run(["rig", image, "--bones", ""]), /^sprite-rig: --bones needs a value$/, dir, inputs);
  });

  test("--help lists every flag of every command, short forms too; rig --help and -h the same text", async () => {
    const { OPTION_TABLES } = await import("../../js/cli.js");
    const help = run(["--help"]);
    assert.equal(help.code, 0);
    assert.equal(help.stderr, "");
    for (const [command, options] of Object.entries(OPTION_TABLES)) {
      assert.match(help.stdout, new RegExp(`sprite-rig ${command} `), command);
      for (const [name, option] of Object.entries(options)) {
        assert.match(help.stdout, new RegExp(`(?<![\\w-])--${name}(?![\\w-])`), `${command} --${name} in --help`);
        if (option.short) assert.match(help.stdout, new RegExp(`(?<![\\w-])-${option.short}(?![\\w-])`), `${command} -${option.short} in --help`);
      }
    }
    // pose's own line names --scale.
    assert.match(help.stdout.split("\n").find((l) => l.includes("sprite-rig pose ")), /--png [^\]]*\[--scale N\]/);
    for (const argv of [["-h"], ["rig", "--help"], ["pose", "-h"]]) assert.deepEqual(run(argv), help, argv.join(" "));
  });

  test("--scale without --png and --time without --clip are refused, as --bone-count without --auto-bones is", () => {
    // Regression: both were silently ignored.
    const { dir, image, rigFile, pose, inputs } = clipRig();
    assertBadInput(run(["pose", rigFile, "--clip", "c", "--scale", "2", "--out", join(dir, "a.json")]), /^sprite-rig: --scale needs --png \(see sprite-rig --help\)$/, dir, inputs);
    assertBadInput(run(["pose", rigFile, "--pose", pose, "--time", "0.5", "--out", join(dir, "a.json")]), /^sprite-rig: --time needs --clip \(see sprite-rig --help\)$/, dir, inputs);
    assertBadInput(run(["rig", image, "--bone-count", "3", "--out", join(dir, "o.json")]), /^sprite-rig: --bone-count and --bend-angle need --auto-bones \(see sprite-rig --help\)$/, dir, inputs);
    // With --png, --scale sizes the render.
    const r = run(["pose", rigFile, "--clip", "c", "--time", "0.5", "--png", join(dir, "big.png"), "--scale", "2", "--quiet"]);
    assert.equal(r.code, 0, r.stderr);
    assert.equal(PNG.sync.read(readFileSync(join(dir, "big.png"))).width, 2 * PNG.sync.read(readFileSync(image)).width);
  });

  test("a line break in a file name stays on one error line: rig alone and in a batch, pose, info, a write error", () => {
    // Regression: a failed image's message was printed as it was, over two lines.
    const { dir, image, rigFile, inputs } = clipRig();
    const text = join(dir, "text\n.png");
    writeFileSync(text, "hello");
    const all = [...inputs, "text\n.png"];
    assertBadInput(run(["rig", join(dir, "bad\nname.png"), "--out", join(dir, "x.json")]), /^sprite-rig: .*bad name\.png: no such file$/, dir, all);
    assertBadInput(run(["rig", text, "--out", join(dir, "x.json")]), /^sprite-rig: .*text \.png: not a readable PNG/, dir, all);
    assertBadInput(run(["info", join(dir, "bad\nname.json")]), /^sprite-rig: .*bad name\.json: no such file$/, dir, all);
    assertBadInput(run(["pose", rigFile, "--pose", join(dir, "bad\r\nname.json"), "--out", join(dir, "x.json")]), /^sprite-rig: .*bad name\.json: no such file$/, dir, all);
    assertBadInput(run(["rig", image, "--out", join(dir, "cat.png", "a\nb.json")]), /^sprite-rig: .*cat\.png\/a b\.json: cannot write: part of the path is a file, not a folder$/, dir, all);
    for (const jobs of ["1", "2"]) {
      const out = join(dir, `out${jobs}`);
      const r = run(["rig", image, text, "--out", `${out}/`, "--jobs", jobs]);
      assert.equal(r.code, 1, r.stderr);
      const lines = r.stderr.split("\n").filter(Boolean);
      assert.equal(lines.length, 2, r.stderr);
      assert.match(lines[0], /^sprite-rig: .*text \.png: not a readable PNG/);
      assert.match(lines[1], /^sprite-rig: 1 of 2 rigged; failed: .*text \.png$/);
    }
  });

  test("no arguments: one line on stderr and exit 1; --help: the usage on stdout and exit 0", () => {
    // Before, no arguments printed the usage on stdout and nothing on stderr.
    const dir = tmp();
    const r = run([], dir);
    assert.deepEqual(r, { code: 1, stdout: "", stderr: "sprite-rig: no command given; sprite-rig --help lists the commands\n" });
    const help = run(["--help"], dir);
    assert.equal(help.code, 0);
    assert.match(help.stdout, /^usage:\n  sprite-rig rig /);
    assert.equal(help.stderr, "");
    // A command named like a property of every object is unknown too (it threw a TypeError).
    for (const name of ["toString", "constructor", "__proto__", ""]) {
      assertBadInput(run([name], dir), new RegExp(`^sprite-rig: unknown command "${name}" `), dir);
    }
    assert.deepEqual(readdirSync(dir), []);
  });

  test("--time beyond the float32 range is refused as a non-number is; the largest float32 is a time", () => {
    // Regression: 1e39 passed Number.isFinite, overflowed f32 in the core, and posed the rest pose.
    const { dir, rigFile, inputs } = clipRig();
    for (const t of ["1e39", "-1e39", "3.4028235e38", "-3.4028234663852888e38"]) {
      // `--time=T`: a value starting with a dash is taken for a flag otherwise.
      assertBadInput(run(["pose", rigFile, "--clip", "c", `--time=${t}`, "--out", join(dir, "p.json")]), new RegExp(`^sprite-rig: --time .*3\\.4028234663852886e\\+?38.*, got "${t.replace(/[.+]/g, "\\$&")}"$`), dir, inputs);
    }
    assertBadInput(run(["pose", rigFile, "--clip", "c", "--time", "soon", "--out", join(dir, "p.json")]), /^sprite-rig: --time needs a number, got "soon"$/, dir, inputs);
    for (const t of ["3.4028234663852886e38", "-3.4028234663852886e38", "1e38"]) {
      const r = run(["pose", rigFile, "--clip", "c", `--time=${t}`, "--out", join(dir, "p.json"), "--quiet"]);
      assert.equal(r.code, 0, `${t}: ${r.stderr}`);
    }
  });
});

describe("sprite-rig: the tenth session's review", () => {
  const walk = (dir) => readdirSync(dir, { recursive: true }).map(String).sort();

  test("one output inside another's path is refused before anything is written", () => {
    // Regression: `--png y/b.png --out y/b.png/a.json` exited 0 naming both, and a.json ended
    // up in a scratch folder; the other order exited 1 and left files behind.
    const { dir, rigFile, inputs } = clipRig();
    for (const [png, out] of [["y/b.png", "y/b.png/a.json"], ["x/a.json/b.png", "x/a.json"]]) {
      const r = run(["pose", rigFile, "--clip", "c", "--png", join(dir, png), "--out", join(dir, out)]);
      assertBadInput(r, /inside .*another output of this command/, dir, inputs);
    }
  });

  test("a reader that closes stdout early ends the command quietly", () => {
    const { rigFile } = clipRig();
    const r = spawnSync("sh", ["-c", `"${process.execPath}" "${bin}" info "${rigFile}" | head -c 1 > /dev/null; exit \${PIPESTATUS:-0}`], { encoding: "utf8" });
    assert.equal(r.stderr, "", "no stack trace on EPIPE");
  });

  test("weight flags without --bones or --auto-bones are refused, as --bone-count without --auto-bones is", () => {
    const dir = tmp();
    for (const flags of [["--influences", "2"], ["--smoothness", "5"], ["--weights", "smoothed"]]) {
      assertBadInput(run(["rig", fixturesDir + "cat.png", ...flags, "--out", join(dir, "c.json")]), /^sprite-rig: --smoothness, --influences and --weights need --bones or --auto-bones \(see sprite-rig --help\)$/, dir);
    }
  });

  test("a skeleton without bones and a vertex budget over the limit name their flag once, not each image", () => {
    const dir = tmp();
    const empty = join(dir, "empty.json");
    writeFileSync(empty, JSON.stringify({ bones: [] }));
    const r = run(["rig", fixturesDir + "cat.png", fixturesDir + "crab.png", "--bones", empty, "--out", join(dir, "o/")]);
    assertBadInput(r, /^sprite-rig: .*empty\.json: .*no bones/, dir, ["empty.json"]);
    const v = run(["rig", fixturesDir + "cat.png", fixturesDir + "crab.png", "--vertex-budget", "2000000", "--out", join(dir, "v/")]);
    assertBadInput(v, /vertex budget/, dir, ["empty.json"]);
    assert.ok(!v.stderr.includes("cat.png") && !v.stderr.includes("crab.png"), v.stderr);
  });

  test("pose --scale out of range names the flag, not the rig document", () => {
    const { dir, rigFile, inputs } = clipRig();
    for (const scale of ["0", "-1", "1000"]) {
      const r = run(["pose", rigFile, "--clip", "c", "--png", join(dir, "s.png"), `--scale=${scale}`, "--out", join(dir, "s.json")]);
      assertBadInput(r, /^sprite-rig: --scale /, dir, inputs);
    }
  });

  test("--json output is one line for every command", () => {
    const { dir, rigFile } = clipRig();
    const outputs = [
      run(["rig", fixturesDir + "cat.png", "--out", join(dir, "j.json"), "--json"]),
      run(["info", rigFile, "--json"]),
      run(["pose", rigFile, "--clip", "c", "--out", join(dir, "p.json"), "--json"]),
      run(["export", rigFile, "--format", "gltf", "--out", join(dir, "e"), "--json"]),
    ];
    for (const r of outputs) {
      assert.equal(r.code, 0, r.stderr);
      assert.equal(r.stdout.split("\n").filter(Boolean).length, 1, r.stdout);
      JSON.parse(r.stdout);
    }
  });

  test("several images with --out naming a .json file is refused, not made a folder of that name", () => {
    const dir = tmp();
    const r = run(["rig", fixturesDir + "cat.png", fixturesDir + "crab.png", "--out", join(dir, "both.json")]);
    assertBadInput(r, /both\.json.*several images/, dir);
    // A folder name (existing, or ending in /) still takes several.
    assert.equal(run(["rig", fixturesDir + "cat.png", fixturesDir + "crab.png", "--out", join(dir, "many") + "/", "--quiet"]).code, 0);
    assert.deepEqual(walk(join(dir, "many")), ["cat.rig.json", "crab.rig.json"]);
  });
});

describe("sprite-rig: the CLI review (special files, --jobs folders, probes, info, --scale)", () => {
  /** A 90 x 64 PNG with a 56 x 56 island and, when `small`, a 10 x 10 one (100 px) beside it. */
  function twoIslands(file, small = true) {
    const png = new PNG({ width: 90, height: 64 });
    for (let y = 0; y < 64; y++) {
      for (let x = 0; x < 90; x++) {
        const on = (x >= 4 && x < 60 && y >= 4 && y < 60) || (small && x >= 70 && x < 80 && y >= 30 && y < 40);
        png.data.set([200, 100, 50, on ? 255 : 0], 4 * (y * 90 + x));
      }
    }
    writeFileSync(file, PNG.sync.write(png));
  }

  test("--out onto a FIFO, a link to /dev/null or to a descriptor (/dev/stdout) is written in place: the node stays what it was", async () => {
    // Regression: the destination was staged and renamed over, so the FIFO (and, as root,
    // /dev/null itself) became a regular file, and the reader of the FIFO got nothing.
    const { dir, rigFile, pose } = clipRig();
    const expected = join(dir, "expected.json");
    assert.equal(run(["pose", rigFile, "--pose", pose, "--out", expected, "--quiet"]).code, 0);
    const want = readFileSync(expected, "utf8");
    const fifo = join(dir, "fifo.json");
    assert.equal(spawnSync("mkfifo", [fifo]).status, 0);
    const drained = join(dir, "drained");
    const reader = spawn("sh", ["-c", 'cat "$0" > "$1"', fifo, drained], { stdio: "ignore" });
    const exited = new Promise((done) => reader.once("exit", done));
    let r;
    try {
      // With --png: the regular file is staged and put in place, the FIFO written after it.
      r = run(["pose", rigFile, "--pose", pose, "--out", fifo, "--png", join(dir, "p.png"), "--quiet"]);
    } finally {
      // A reader still waiting means the FIFO was never opened: end it (the assertions say why).
      if (!lstatSync(fifo).isFIFO()) reader.kill();
    }
    await exited;
    assert.equal(r.code, 0, r.stderr);
    assert.ok(lstatSync(fifo).isFIFO(), "still a FIFO");
    assert.equal(readFileSync(drained, "utf8"), want, "the reader got the skinned vertices");
    assert.ok(existsSync(join(dir, "p.png")));
    // A symbolic link to /dev/null: the link and /dev/null stay.
    const devNull = join(dir, "null.json");
    symlinkSync("/dev/null", devNull);
    const n = run(["pose", rigFile, "--pose", pose, "--out", devNull, "--quiet"]);
    assert.equal(n.code, 0, n.stderr);
    assert.ok(lstatSync(devNull).isSymbolicLink(), "still a link");
    assert.ok(statSync("/dev/null").isCharacterDevice());
    if (existsSync("/proc/self/fd")) {
      // What /dev/stdout is, in the test's folder: a link to /proc/self/fd/1. Onto a pipe...
      const out = join(dir, "stdout.json");
      symlinkSync("/proc/self/fd/1", out);
      const p = run(["pose", rigFile, "--pose", pose, "--out", out, "--quiet"]);
      assert.equal(p.code, 0, p.stderr);
      assert.equal(p.stdout, want);
      assert.ok(lstatSync(out).isSymbolicLink(), "still a link");
      // Without --quiet the list of files written goes to stderr: stdout holds the data only
      // (it used to be followed by the file's name).
      const loud = run(["pose", rigFile, "--pose", pose, "--out", out]);
      assert.equal(loud.code, 0, loud.stderr);
      assert.equal(loud.stdout, want);
      assert.match(loud.stderr, /stdout\.json/);
      // ... and onto a regular file (`> file`): that file gets it, the link stays.
      const file = join(dir, "redirected.json");
      const fd = openSync(file, "w");
      const f = spawnSync(process.execPath, [bin, "pose", rigFile, "--pose", pose, "--out", out, "--quiet"], { stdio: ["ignore", fd, "pipe"], encoding: "utf8" });
      closeSync(fd);
      assert.equal(f.status, 0, f.stderr);
      assert.equal(readFileSync(file, "utf8"), want);
      assert.ok(lstatSync(out).isSymbolicLink(), "still a link");
    }
    assert.deepEqual(readdirSync(dir).filter((e) => e.startsWith(".sprite-rig-")), [], "no temporary or kept file");
  });

  test("--out onto a link to a folder is refused; the link stays", () => {
    // Before, the link was replaced by a regular file.
    const { dir, rigFile, pose, inputs } = clipRig();
    mkdirSync(join(dir, "folder"));
    symlinkSync(join(dir, "folder"), join(dir, "to-folder"));
    const allowed = [...inputs, "folder", "to-folder"];
    assertBadInput(run(["pose", rigFile, "--pose", pose, "--out", join(dir, "to-folder")]), /to-folder: cannot write: is a folder$/, dir, allowed);
    assert.ok(lstatSync(join(dir, "to-folder")).isSymbolicLink());
    // Block devices are refused too (`checkDestination`), but not tested here: a regression
    // that wrote in place would write over a real disk of the machine running the tests.
  });

  test("rig --jobs: a worker whose write fails does not remove the folder another worker writes in", async () => {
    // Regression (the interleaving forced): worker A makes out/, B finds it there; A's rename
    // fails (a name too long) and its rollback removed out/; B then wrote its temporary file
    // into the removed folder: ENOENT for a good image. Each worker runs rigImage, as
    // js/cli-worker.js does, with fs calls wrapped only to pause at these points.
    const { Worker } = await import("node:worker_threads");
    const dir = tmp();
    const long = join(dir, `${"L".repeat(250)}.png`);
    writeFileSync(long, readFileSync(fixturesDir + "crab.png"));
    writeFileSync(join(dir, "good.png"), readFileSync(fixturesDir + "crab.png"));
    const plan = { mesh: {}, weights: {}, suggest: {}, skeleton: null, autoBones: false, out: `${dir}/out/`, preview: false, count: 2 };
    const flag = new Int32Array(new SharedArrayBuffer(4));
    const code = `
      const { workerData: { role, image, plan, flag, cli }, parentPort } = require("node:worker_threads");
      const fs = require("node:fs");
      const { syncBuiltinESMExports } = require("node:module");
      const signal = (v) => { Atomics.store(flag, 0, v); Atomics.notify(flag, 0); };
      // Waits at most 10 s, so that an interleaving that never comes fails the test, not hangs it.
      const waitFor = (v) => { const end = Date.now() + 10000; while (Atomics.load(flag, 0) < v && Date.now() < end) Atomics.wait(flag, 0, Atomics.load(flag, 0), 50); };
      const { mkdirSync, writeFileSync } = fs;
      if (role === "A") {
        fs.mkdirSync = (...a) => { const r = mkdirSync(...a); signal(1); waitFor(2); return r; };
      } else {
        fs.mkdirSync = (...a) => { waitFor(1); return mkdirSync(...a); };
        fs.writeFileSync = (p, ...a) => { if (String(p).endsWith(".tmp")) { signal(2); waitFor(3); } return writeFileSync(p, ...a); };
      }
      syncBuiltinESMExports();
      import(cli).then(({ rigImage }) => {
        const result = rigImage(plan, image, () => {});
        if (role === "A") signal(3);
        parentPort.postMessage(result);
      });`;
    const cli = new URL("../../js/cli.js", import.meta.url).href;
    const rigIn = (role, image) => new Promise((done, fail) => {
      const w = new Worker(code, { eval: true, workerData: { role, image, plan, flag, cli } });
      w.once("message", done);
      w.once("error", fail);
    });
    const [a, b] = await Promise.all([rigIn("A", long), rigIn("B", join(dir, "good.png"))]);
    assert.equal(a.ok, false);
    assert.match(a.error, /L\.rig\.json: cannot write: file name too long$/);
    assert.equal(b.ok, true, b.error);
    assert.ok(existsSync(join(dir, "out", "good.rig.json")));
  });

  test("a folder removed while writing is one clear line, not node's ENOENT text", async () => {
    const { writeAll } = await import("../../js/cli.js");
    const fs = (await import("node:fs")).default;
    const { syncBuiltinESMExports } = await import("node:module");
    const realMkdir = fs.mkdirSync;
    const dir = tmp();
    const file = join(dir, "gone", "a.json");
    // Another program removes the folder as soon as it is made.
    fs.mkdirSync = (path, options) => {
      const first = realMkdir(path, options);
      fs.rmdirSync(path);
      return first;
    };
    syncBuiltinESMExports();
    try {
      assert.throws(() => writeAll([[file, "a"]]), { message: `${file}: cannot write: no such folder or file (was part of the path removed while writing?)` });
    } finally {
      fs.mkdirSync = realMkdir;
      syncBuiltinESMExports();
    }
    assert.deepEqual(readdirSync(dir), []);
  });

  test("rig in a batch: the main thread makes the output folders and removes only those left empty", () => {
    const dir = tmp();
    const [longL, longM] = ["L", "M"].map((c) => join(dir, `${c.repeat(250)}.png`));
    for (const f of [longL, longM, join(dir, "good.png")]) writeFileSync(f, readFileSync(fixturesDir + "crab.png"));
    const inputs = readdirSync(dir);
    for (const jobs of ["1", "2"]) {
      // One fails after the folder is made, one is written: the folder and the good rig stay.
      const out = join(dir, `mixed${jobs}`, "deep");
      const r = run(["rig", longL, join(dir, "good.png"), "--out", `${out}/`, "--jobs", jobs, "--quiet"]);
      assert.equal(r.code, 1, r.stderr);
      const lines = r.stderr.split("\n").filter(Boolean);
      assert.equal(lines.length, 2, r.stderr);
      assert.match(lines[0], /^sprite-rig: .*\/deep\/L+\.rig\.json: cannot write: file name too long$/);
      assert.match(lines[1], /^sprite-rig: 1 of 2 rigged; failed: .*L\.png$/);
      assert.ok(!r.stderr.includes("good"), r.stderr);
      assert.deepEqual(readdirSync(out), ["good.rig.json"]);
      // All fail: the folders made for them are removed, deepest first; one that was there stays.
      const none = run(["rig", longL, longM, "--out", `${join(dir, `none${jobs}`, "deep")}/`, "--jobs", jobs, "--quiet"]);
      assert.equal(none.code, 1, none.stderr);
      assert.equal(existsSync(join(dir, `none${jobs}`)), false, "no folder left");
      mkdirSync(join(dir, `kept${jobs}`));
      assert.equal(run(["rig", longL, longM, "--out", `${join(dir, `kept${jobs}`, "new")}/`, "--jobs", jobs, "--quiet"]).code, 1);
      assert.deepEqual(readdirSync(join(dir, `kept${jobs}`)), []);
    }
    assert.deepEqual(readdirSync(dir).filter((e) => !inputs.includes(e)).sort(), ["kept1", "kept2", "mixed1", "mixed2"]);
  });

  test("a skeleton that weighting refuses (a bone smoothness over 1e6) is one line naming the skeleton, before any image", () => {
    // Regression: the probe only set the skeleton; each image then failed on its own line.
    const dir = tmp();
    const bones = join(dir, "skel.json");
    writeFileSync(bones, JSON.stringify({ bones: [{ name: "a", head: [10, 30], tail: [50, 30], smoothness: 2000000 }] }));
    for (const jobs of ["1", "2"]) {
      const r = run(["rig", fixturesDir + "crab.png", fixturesDir + "cat.png", fixturesDir + "horse.png", "--bones", bones, "--out", join(dir, "out/"), "--jobs", jobs]);
      assertBadInput(r, /^sprite-rig: .*skel\.json: weight option smoothness of bone "a" must be above 0 and at most 1e6 px, got 2000000$/, dir, ["skel.json"]);
    }
    // With the weight flags: still the skeleton's line.
    assertBadInput(run(["rig", fixturesDir + "crab.png", "--bones", bones, "--weights", "smoothed", "--influences", "2", "--out", join(dir, "o.json")]), /skel\.json: .*smoothness of bone "a"/, dir, ["skel.json"]);
    // A bone smoothness of 1e6 is allowed.
    writeFileSync(bones, JSON.stringify({ bones: [{ name: "a", head: [10, 30], tail: [50, 30], smoothness: 1e6 }] }));
    assert.equal(run(["rig", fixturesDir + "crab.png", "--bones", bones, "--out", join(dir, "o.json"), "--quiet"]).code, 0);
  });

  test("--auto-bones takes --min-island-area: an island the mesh drops gets no bones", () => {
    // Regression: the suggestion used its default (16 px), so the 100 px island the mesh
    // dropped got a root bone that weighted no vertex.
    const dir = tmp();
    const image = join(dir, "two.png");
    twoIslands(image);
    const rigWith = (flags) => {
      const out = join(dir, "two.rig.json");
      const r = run(["rig", image, "--auto-bones", ...flags, "--out", out, "--quiet"]);
      assert.equal(r.code, 0, r.stderr);
      const doc = JSON.parse(readFileSync(out, "utf8"));
      const islands = new Set(doc.layers[0].mesh.loops.map((l) => l.island)).size;
      const { bones, values } = doc.layers[0].weights;
      const used = new Set(Array.from(bones).filter((_, i) => values[i] > 0));
      return { islands, bones: doc.skeleton.bones.length, idle: doc.skeleton.bones.filter((_, b) => !used.has(b)).map((b) => b.name) };
    };
    assert.deepEqual(rigWith(["--min-island-area", "200"]), { islands: 1, bones: 1, idle: [] });
    // Kept by the mesh (the default, and a smaller area): both islands get bones, each used.
    for (const flags of [[], ["--min-island-area", "50"]]) {
      const r = rigWith(flags);
      assert.equal(r.islands, 2);
      assert.ok(r.bones >= 2);
      assert.deepEqual(r.idle, []);
    }
    // A bad value is refused once, with the mesh's words, with or without --auto-bones.
    const lines = [[], ["--auto-bones"]].map((extra) => run(["rig", image, "--min-island-area", "1.5", ...extra, "--out", join(dir, "x.json")]).stderr);
    assert.match(lines[0], /^sprite-rig: bad meshOptions: .*1\.5/);
    assert.equal(lines[1], lines[0]);
  });

  test("info --json: weights.unreached is null for a loaded rig, not a wrong 0", () => {
    // Regression: 0 for a rig whose small island no bone reaches (4 vertices unreached when
    // rigged): a document does not say which vertices no bone reached.
    const dir = tmp();
    const image = join(dir, "two.png");
    twoIslands(image);
    writeFileSync(join(dir, "skel.json"), JSON.stringify({ bones: [{ name: "a", head: [10, 30], tail: [50, 30] }] }));
    const out = join(dir, "two.rig.json");
    assert.equal(run(["rig", image, "--bones", join(dir, "skel.json"), "--out", out, "--quiet"]).code, 0);
    const rig = Rig.fromPng(new Uint8Array(readFileSync(image)));
    rig.setSkeleton(JSON.parse(readFileSync(join(dir, "skel.json"), "utf8")));
    rig.computeWeights();
    assert.ok(rig.weights().unreachable.length > 0, "the small island is out of the bone's reach");
    rig.free();
    const info = run(["info", out, "--json"]);
    assert.equal(info.code, 0, info.stderr);
    const { weights } = JSON.parse(info.stdout).layers[0];
    assert.equal(weights.unreached, null);
    assert.equal(weights.verticesByInfluencesUsed.reduce((a, b) => a + b, 0), JSON.parse(readFileSync(out, "utf8")).layers[0].mesh.vertices.length / 2);
  });

  test("rig reports the vertices no bone reached, in its line and in --json (null without bones)", () => {
    // Known while rigging, lost in the saved document: `rig` is where a user can be told.
    const dir = tmp();
    const image = join(dir, "two.png");
    twoIslands(image);
    writeFileSync(join(dir, "skel.json"), JSON.stringify({ bones: [{ name: "a", head: [10, 30], tail: [50, 30] }] }));
    const json = run(["rig", image, "--bones", join(dir, "skel.json"), "--out", join(dir, "a.rig.json"), "--json"]);
    assert.equal(json.code, 0, json.stderr);
    const [result] = JSON.parse(json.stdout).results;
    assert.ok(result.unreached > 0, JSON.stringify(result));
    const text = run(["rig", image, "--bones", join(dir, "skel.json"), "--out", join(dir, "b.rig.json")]);
    assert.equal(text.code, 0, text.stderr);
    assert.match(text.stdout, new RegExp(`, ${result.unreached} vertices reached by no bone \\(straight-line weights\\)\n$`));
    const bare = run(["rig", image, "--out", join(dir, "c.rig.json"), "--json"]);
    assert.equal(JSON.parse(bare.stdout).results[0].unreached, null);
    // A rig every vertex of which a bone reaches says nothing more.
    const crab = run(["rig", join(fixturesDir, "crab.png"), "--bones", join(root, "tests/skeletons/crab.json"), "--out", join(dir, "crab.rig.json")]);
    assert.equal(crab.code, 0, crab.stderr);
    assert.doesNotMatch(crab.stdout, /reached by no bone/);
  });

  test("rig --preview with an --out that is a FIFO or a device is refused before any image", () => {
    // Its preview, named after the rig document, would have been a new file in /dev.
    const dir = tmp();
    const devNull = join(dir, "null.json");
    symlinkSync("/dev/null", devNull);
    assertBadInput(run(["rig", join(fixturesDir, "crab.png"), "--out", devNull, "--preview"]), /^sprite-rig: --preview needs an --out that is a file or a folder, not .*null\.json/, dir, ["null.json"]);
    // Without --preview it is written in place, as any output.
    const r = run(["rig", join(fixturesDir, "crab.png"), "--out", devNull, "--quiet"]);
    assert.equal(r.code, 0, r.stderr);
    assert.ok(lstatSync(devNull).isSymbolicLink());
  });

  test("pose --scale past the float32 range (or 0 as a float32) names the flag, not the rig document", () => {
    // Regression: 1e40 is infinite as a float32, 1e-50 is 0; both were blamed on R.json.
    const { dir, rigFile, inputs } = clipRig();
    for (const scale of ["1e40", "3.5e38", "1e-50"]) {
      const r = run(["pose", rigFile, "--clip", "c", "--png", join(dir, "s.png"), `--scale=${scale}`]);
      assertBadInput(r, new RegExp(`^sprite-rig: --scale must be a float32 above 0, .*3\\.4028234663852886e\\+?38, got "${scale.replace(".", "\\.")}"$`), dir, inputs);
      assert.ok(!r.stderr.includes("R.json"), r.stderr);
    }
    // A small scale that is a float32 still renders (a canvas of 1 x 1 px).
    const r = run(["pose", rigFile, "--clip", "c", "--png", join(dir, "s.png"), "--scale=1e-40", "--quiet"]);
    assert.equal(r.code, 0, r.stderr);
  });
});
