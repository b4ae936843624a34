// `npm run bench`: runs the wasm-in-node benchmarks and writes bench/results.json and
// bench/RESULTS.md (with the machine they ran on). Every figure with a baseline is a ratio
// to that baseline timed in the same process: the machines are shared and noisy.
import { execFileSync } from "node:child_process";
import { existsSync, mkdtempSync, readdirSync, readFileSync, statSync, writeFileSync } from "node:fs";
import { cpus, tmpdir, totalmem } from "node:os";
import { join } from "node:path";
import { gzipSync } from "node:zlib";

const here = new URL(".", import.meta.url);
const dir = mkdtempSync(join(tmpdir(), "sprite-rig-bench-"));
const run = (script) => {
  const out = join(dir, `${script}.json`);
  execFileSync(process.execPath, [new URL(script, here).pathname, "--json", out], { stdio: ["ignore", "inherit", "inherit"] });
  return JSON.parse(readFileSync(out, "utf8"));
};

// Native criterion benches (mesh, weights, the auto-rig against the reference BFS), their
// medians read back from criterion's own estimates.
execFileSync("cargo", ["bench", "--bench", "mesh", "--bench", "weights"], { cwd: new URL("..", here).pathname, stdio: ["ignore", "inherit", "inherit"] });
const criterionDir = new URL("../target/criterion/", here).pathname;
const criterion = {};
for (const group of readdirSync(criterionDir).filter((g) => g !== "report")) {
  for (const bench of readdirSync(join(criterionDir, group)).filter((b) => b !== "report")) {
    for (const param of [".", ...readdirSync(join(criterionDir, group, bench))]) {
      const file = join(criterionDir, group, bench, param, "new", "estimates.json");
      if (param !== "report" && existsSync(file)) {
        criterion[[group, bench, param].filter((p) => p !== ".").join("/")] = JSON.parse(readFileSync(file, "utf8")).median.point_estimate / 1e6;
      }
    }
  }
}

const skin = run("skin.js");
const weights = run("weights.js");
const editor = run("editor-fps.js");
const wasmPath = new URL("../pkg/sprite_rig_bg.wasm", here);
const wasm = { rawBytes: statSync(wasmPath).size, gzipBytes: gzipSync(readFileSync(wasmPath), { level: 9 }).length };
const machine = { cpu: cpus()[0]?.model ?? "unknown", cores: cpus().length, memoryGiB: Math.round(totalmem() / 2 ** 30), node: process.version, date: new Date().toISOString() };
const results = { machine, wasm, ...skin, ...weights, ...editor, criterionMedianMs: criterion };
writeFileSync(new URL("results.json", here), `${JSON.stringify(results, null, 2)}\n`);

const f = (x, d = 2) => x.toFixed(d);

/** Each issue-9 target with its measured value from this run and whether it is met. */
function targets() {
  const big = skin.skinning.find((r) => r.vertices === 100000);
  const w32 = weights.weights.find((r) => r.bones === 32);
  const yes = (ok) => (ok ? "yes" : "no");
  return [
    ["SIMD skinning at most 2.5x the memory-copy floor (100k vertices)", `${f(big.simdVsFloor)}x`, yes(big.simdVsFloor <= 2.5)],
    ["SIMD skinning at least 4x faster than plain JS (100k vertices)", `${f(big.plainJsVsSimd)}x`, yes(big.plainJsVsSimd >= 4)],
    ["weights for 32 bones at most 8x one bone's full pass (1024²)", `${f(w32.ratioToPass, 1)}x`, yes(w32.ratioToPass <= 8)],
    ["re-weight after moving one of 32 bones at most 1/10 of the full weighting (1024²)", f(w32.moveVsFull, 3), yes(w32.moveVsFull <= 0.1)],
    ["wasm at most 250 KB gzipped", `${Math.round(wasm.gzipBytes / 1000)} KB`, yes(wasm.gzipBytes <= 250_000)],
    (() => {
      const [a, b] = [criterion["bone_count_1024/32"], criterion["bone_count_1024/64"]];
      return ["weights for 64 bones at most 1.6x the 32-bone time (native, same 1024² mask)", a && b ? `${f(b / a)}x` : "not run", a && b ? yes(b / a <= 1.6) : "—"];
    })(),
    (() => {
      const [rig, ref] = [criterion["auto_rig_1024/full_auto_rig"], criterion["auto_rig_1024/reference_bfs_per_bone"]];
      return ["full auto-rig (mesh + 32-bone weights) of 1024² faster than the reference BFS per bone alone (native)", rig && ref ? `${f(rig, 0)} ms vs ${f(ref, 0)} ms (${f(rig / ref)}x)` : "not run", rig && ref ? yes(rig < ref) : "—"];
    })(),
  ];
}
const md = [
  "# Benchmark results",
  "",
  `Written by \`npm run bench\` on ${machine.cpu} (${machine.cores} cores, ${machine.memoryGiB} GiB), node ${machine.node}, ${machine.date.slice(0, 10)}.`,
  "Times are medians; ratios are against baselines timed in the same process.",
  "",
  `wasm: ${wasm.rawBytes} bytes, ${wasm.gzipBytes} gzipped.`,
  "",
  "## Skinning (wasm in node, 4 influences, 32 bones)",
  "",
  "| vertices | memcpy floor ns/v | plain JS ns/v | wasm scalar ns/v | wasm SIMD ns/v | dual-complex ns/v | SIMD / floor | plain JS / SIMD |",
  "| --- | --- | --- | --- | --- | --- | --- | --- |",
  ...skin.skinning.map((r) => {
    const n = r.nsPerVertex;
    return `| ${r.vertices} | ${f(n.memcpyFloor)} | ${f(n.plainJs)} | ${f(n.wasmScalar)} | ${f(n.wasmSimd)} | ${f(n.wasmDualComplex)} | ${f(r.simdVsFloor)} | ${f(r.plainJsVsSimd)} |`;
  }),
  "",
  `Elbow area kept (90-degree bend): linear blend ${f(skin.elbowAreaKept.linear, 3)}, dual-complex ${f(skin.elbowAreaKept.dualComplex, 3)}.`,
  "",
  "## Weights (wasm in node, t-rex upscaled)",
  "",
  "| image | bones | vertices | one distance pass ms | one-bone weights ms | all bones ms | / one pass | / one-bone weights | move one bone ms | move / all |",
  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
  ...weights.weights.map((r) => `| ${r.size}² | ${r.bones} | ${r.vertices} | ${f(r.onePassMs, 1)} | ${f(r.oneBoneWeightsMs, 1)} | ${f(r.allBonesMs, 1)} | ${f(r.ratioToPass, 1)}x | ${f(r.ratioToOneBone, 1)}x | ${f(r.moveOneBoneMs, 1)} | ${f(r.moveVsFull, 3)} |`),
  "",
  "## Editor frame rate (headless Chromium, WebGL2 through SwiftShader: software rendering, no GPU)",
  "",
  `${editor.editor.vertices} vertices (t-rex at 512 px, its skeleton and looping clip): median frame ${f(editor.editor.medianFrameMs, 1)} ms (${f(editor.editor.fps, 0)} fps), 95th percentile ${f(editor.editor.p95FrameMs, 1)} ms; with the wireframe ${f(editor.editor.wireframeMedianFrameMs, 1)} ms. The page's own work per frame (sample the clip, skin in wasm, posed bones) is ${f(editor.editor.skinWorkMedianMs, 2)} ms; the rest is SwiftShader rasterizing on the CPU. Baseline in the same page: ${editor.editor.baselineVertices} vertices, ${f(editor.editor.baselineMedianFrameMs, 1)} ms.`,
  "",
  "## Targets (issue 9)",
  "",
  "| target | measured | met |",
  "| --- | --- | --- |",
  ...targets().map(([what, value, met]) => `| ${what} | ${value} | ${met} |`),
  "",
  "What limits the ones not met: SIMD skinning stays just above 2.5x the copy floor because each vertex reads 4 bone indices and 4 weights and gathers 4 matrices (the floor only streams the positions); the all-bones weighting settles about 4 labels (K) per pixel and each offer costs more than the one-bone pass's compare, so it stays near 10x one pass (against a one-bone pass that also got 2.7x faster this round); the full auto-rig loses to the reference because the 4-neighbour BFS pass is very cheap per pixel while the all-bones weighting settles about 4 labels per pixel with a 32-step stencil (2% accurate instead of 41%); the wasm holds the whole core (PNG decode and encode, spade, serde_json, exports, auto-bones) at opt-level 3, which skinning needs (at s or z it is 2-10x slower; dependencies at z saved only 10 KB gzipped).",
  "",
  "## Native criterion benches (medians, ms)",
  "",
  "| benchmark | ms |",
  "| --- | --- |",
  ...Object.entries(criterion).sort(([a], [b]) => a.localeCompare(b)).map(([name, ms]) => `| ${name} | ${f(ms, 2)} |`),
  "",
  "Meshing against Shewchuk's Triangle is summarised in `bench/MESH.md`.",
  "",
];
writeFileSync(new URL("RESULTS.md", here), md.join("\n"));
console.log("wrote bench/results.json and bench/RESULTS.md");
