// Batch rigging on the command line: `sprite-rig rig --auto-bones` over a hundred sprites
// (the 8 fixtures, 12 copies each, at their own 256² size), one image at a time (--jobs 1)
// against the default (one worker thread per core, at most 4), in alternating rounds; the
// outputs of both must be byte-identical. Wall time of the whole process, medians.
//   node bench/batch.js [--json out.json] [--rounds N]
import { execFileSync } from "node:child_process";
import { copyFileSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { availableParallelism, tmpdir } from "node:os";
import { join } from "node:path";
import { defaultJobs } from "../js/cli.js";
import { SPRITES } from "./lib/scenes.js";

const args = process.argv.slice(2);
const jsonOut = args.includes("--json") ? args[args.indexOf("--json") + 1] : null;
const rounds = args.includes("--rounds") ? Number(args[args.indexOf("--rounds") + 1]) : 3;
const root = new URL("..", import.meta.url).pathname;
const bin = join(root, "bin/sprite-rig.js");
const dir = mkdtempSync(join(tmpdir(), "sprite-rig-batch-"));
const copies = 12;
const images = [];
for (const name of SPRITES) {
  for (let c = 0; c < copies; c++) {
    const file = join(dir, "in", `${name}-${c}.png`);
    mkdirSync(join(dir, "in"), { recursive: true });
    copyFileSync(join(root, "tests/fixtures", `${name}.png`), file);
    images.push(file);
  }
}
// The command line's own rule, so the label says what the default run used.
const defaultJobCount = defaultJobs(images.length);
const median = (xs) => [...xs].sort((a, b) => a - b)[xs.length >> 1];

/** Seconds for one batch run writing into `out` (emptied first). */
function batch(out, jobs) {
  rmSync(out, { recursive: true, force: true });
  const t0 = performance.now();
  execFileSync(process.execPath, [bin, "rig", ...images, "--auto-bones", "--out", `${out}/`, "--quiet", ...(jobs ? ["--jobs", String(jobs)] : [])], { stdio: ["ignore", "ignore", "inherit"] });
  return (performance.now() - t0) / 1000;
}
const files = (out) => readdirSync(out).sort().map((f) => readFileSync(join(out, f)).toString("base64")).join("\n");

const one = [];
const many = [];
for (let r = 0; r < rounds; r++) {
  const order = r % 2 ? ["many", "one"] : ["one", "many"];
  for (const which of order) (which === "one" ? one : many).push(batch(join(dir, which), which === "one" ? 1 : null));
}
if (files(join(dir, "one")) !== files(join(dir, "many"))) throw new Error("--jobs 1 and the default wrote different files");
const ratio = median(one.map((t, i) => t / many[i]));
const result = {
  batch: {
    sprites: images.length,
    size: "256² (the fixtures' own size)",
    cores: availableParallelism(),
    defaultJobs: defaultJobCount,
    rounds,
    jobs1Seconds: median(one),
    defaultSeconds: median(many),
    speedup: ratio,
    spritesPerSecond: images.length / median(many),
  },
};
console.log(`${images.length} sprites, --auto-bones: --jobs 1 ${result.batch.jobs1Seconds.toFixed(2)} s, default (${defaultJobCount} jobs) ${result.batch.defaultSeconds.toFixed(2)} s, ${ratio.toFixed(2)}x faster, ${result.batch.spritesPerSecond.toFixed(0)} sprites/s`);
if (jsonOut) writeFileSync(jsonOut, JSON.stringify(result, null, 2));
rmSync(dir, { recursive: true, force: true });
