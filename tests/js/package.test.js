// The packed npm package: `npm pack` holds only what users need, and the tarball installed
// into an empty project works from node ESM, from CommonJS and through its `sprite-rig` bin.
// (The Vite-built page is checked by tests/browser/package.test.js.)
import assert from "node:assert/strict";
import { execFileSync, spawnSync } from "node:child_process";
import { readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { before, describe, test } from "node:test";
import { fixturesDir } from "./helpers/fixtures.js";
import { installPackedPackage } from "./helpers/pack.js";

describe("npm package", () => {
  let project;
  let files;
  before(() => {
    ({ project, files } = installPackedPackage());
  });

  test("the tarball holds the bindings, wasm, entries, bin and docs, and no sources or tests", () => {
    for (const needed of ["package.json", "README.md", "LICENSE", "js/node.js", "js/browser.js", "js/cli.js", "bin/sprite-rig.js", "pkg/sprite_rig.js", "pkg/sprite_rig.d.ts", "pkg/index.d.ts", "pkg/runtime/index.d.ts", "pkg/sprite_rig_bg.wasm", "js/cli-worker.js", "js/runtime-node.js", "js/runtime-browser.js", "pkg/runtime/sprite_rig_runtime.js", "pkg/runtime/sprite_rig_runtime.d.ts", "pkg/runtime/sprite_rig_runtime_bg.wasm"]) {
      assert.ok(files.includes(needed), `${needed} is packed`);
    }
    // What the README and the .d.ts point to (they named docs the tarball lacked).
    for (const doc of ["ARCHITECTURE.md", "docs/FORMAT.md", "docs/LIMITS.md", "docs/SIZE.md", "docs/rig.schema.json"]) assert.ok(files.includes(doc), `${doc} is packed`);
    for (const f of files) assert.ok(!/^(src|tests|www|target|scripts|bench)\//.test(f) && !f.endsWith(".rs"), `${f} should not be packed`);
  });

  test("the .d.ts files reference esnext.disposable, and node10 resolution finds the runtime's", () => {
    // Before: under lib ES2022 `Symbol.dispose` was unknown (TS2550), and moduleResolution
    // node10, which ignores "exports", found no types for sprite-rig/runtime.
    for (const dts of ["pkg/index.d.ts", "pkg/runtime/index.d.ts"]) {
      const text = readFileSync(join(project, "node_modules/sprite-rig", dts), "utf8");
      assert.ok(text.includes('/// <reference lib="esnext.disposable" />'), dts);
      if (text.includes("Symbol.dispose")) assert.ok(text.indexOf("reference lib") < text.indexOf("Symbol.dispose"), dts);
    }
    const pkg = JSON.parse(readFileSync(join(project, "node_modules/sprite-rig/package.json"), "utf8"));
    for (const target of pkg.typesVersions["*"].runtime) assert.ok(files.includes(target.replace(/^\.\//, "")), target);
  });

  test("works from node ESM", () => {
    const script = `import { readFileSync } from "node:fs";
import { Rig } from "sprite-rig";
const rig = Rig.fromPng(readFileSync(${JSON.stringify(fixturesDir + "cat.png")}));
console.log(rig.mesh().indices.length > 0 ? "ok" : "empty");`;
    writeFileSync(join(project, "esm.mjs"), script);
    assert.equal(execFileSync(process.execPath, ["esm.mjs"], { cwd: project, encoding: "utf8" }).trim(), "ok");
  });

  test("works from CommonJS require", () => {
    writeFileSync(join(project, "cjs.cjs"), `const { maskFromPng } = require("sprite-rig");
const fs = require("node:fs");
console.log(maskFromPng(fs.readFileSync(${JSON.stringify(fixturesDir + "cat.png")})).opaqueCount);`);
    const count = Number(execFileSync(process.execPath, ["cjs.cjs"], { cwd: project, encoding: "utf8" }).trim());
    assert.ok(count > 10_000, `count ${count}`);
  });

  test("sprite-rig/runtime plays a rig the full package made", () => {
    const script = `import { readFileSync } from "node:fs";
import { Rig as Full } from "sprite-rig";
import { Rig } from "sprite-rig/runtime";
const made = Full.fromPng(readFileSync(${JSON.stringify(fixturesDir + "cat.png")}));
const rig = Rig.fromJSON(made.save());
console.log(rig.save() === made.save() && typeof Rig.fromPng === "undefined" ? "ok" : "differs");`;
    writeFileSync(join(project, "runtime.mjs"), script);
    assert.equal(execFileSync(process.execPath, ["runtime.mjs"], { cwd: project, encoding: "utf8" }).trim(), "ok");
  });

  test("the installed bin runs", () => {
    const r = spawnSync(join(project, "node_modules/.bin/sprite-rig"), ["rig", fixturesDir + "crab.png", "--out", join(project, "crab.json")], { encoding: "utf8" });
    assert.equal(r.status, 0, r.stderr);
  });
});
