// Packs sprite-rig with `npm pack` and installs the tarball into a fresh project, as a user would.
import { execFileSync } from "node:child_process";
import { mkdirSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { root } from "./fixtures.js";
import { tempDir } from "./tmp.js";

/** Packs the package and installs it into a fresh project; returns the project folder. */
export function installPackedPackage() {
  const dir = tempDir("sprite-rig-pack-");
  const [info] = JSON.parse(execFileSync("npm", ["pack", "--json", "--pack-destination", dir], { cwd: root, encoding: "utf8" }));
  const project = join(dir, "app");
  mkdirSync(project, { recursive: true });
  writeFileSync(join(project, "package.json"), JSON.stringify({ name: "app", private: true, type: "module" }));
  execFileSync("npm", ["install", "--no-audit", "--no-fund", "--offline", join(dir, info.filename)], { cwd: project, stdio: "pipe" });
  return { project, files: info.files.map((f) => f.path) };
}

