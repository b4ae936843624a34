// The suites' temporary folders are removed when a test process ends, passing or failing.
import assert from "node:assert/strict";
import { spawnSync } from "node:child_process";
import { existsSync, readdirSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { test } from "node:test";
import { pathToFileURL } from "node:url";
import { root } from "./helpers/fixtures.js";

const helper = pathToFileURL(join(root, "tests/js/helpers/tmp.js")).href;

function makeAndExit(ending, env = {}) {
  const script = `import { tempDir } from ${JSON.stringify(helper)};
    import { writeFileSync } from "node:fs";
    const dir = tempDir("sprite-rig-tmp-test-");
    writeFileSync(dir + "/file", "x");
    console.log(dir);
    ${ending}`;
  const r = spawnSync(process.execPath, ["--input-type=module", "-e", script], { encoding: "utf8", env: { ...process.env, ...env } });
  return { dir: r.stdout.trim(), status: r.status };
}

test("a temporary folder is gone after the process exits normally, by an exception or by process.exit", () => {
  for (const ending of ["", "throw new Error('test failed');", "process.exit(3);"]) {
    const { dir, status } = makeAndExit(ending);
    assert.ok(dir.includes("sprite-rig-tmp-test-"), dir);
    assert.ok(status !== null);
    assert.equal(existsSync(dir), false, `${dir} left behind after: ${ending || "a normal end"}`);
  }
});

test("SPRITE_RIG_KEEP_TMP=1 keeps them", () => {
  const { dir } = makeAndExit("", { SPRITE_RIG_KEEP_TMP: "1" });
  assert.equal(existsSync(join(dir, "file")), true);
  spawnSync("rm", ["-rf", dir]);
});

test("no test makes a folder in the system temp folder except through tempDir", () => {
  const offenders = [];
  for (const sub of ["tests/js", "tests/js/helpers", "tests/browser"]) {
    for (const name of readdirSync(join(root, sub)).filter((f) => f.endsWith(".js"))) {
      const text = readFileSync(join(root, sub, name), "utf8");
      if (/mkdtemp(Sync)?\(\s*join\(\s*tmpdir\(\)/.test(text) || /mkdtemp(Sync)?\(\s*tmpdir\(\)/.test(text)) {
        if (!(sub === "tests/js/helpers" && name === "tmp.js")) offenders.push(`${sub}/${name}`);
      }
    }
  }
  assert.deepEqual(offenders, []);
});
