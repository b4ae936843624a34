// `npm run bench`: runs the native criterion benches and the wasm-in-node benchmarks, each
// part timed (wall clock), and writes bench/results.json (every figure) and bench/RESULTS.md
// (with the machine they ran on). Every figure with a baseline is a ratio to that baseline
// timed in the same process: the machines are shared and noisy.
import { execFileSync } from "node:child_process";
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync, statSync, writeFileSync } from "node:fs";
import { cpus, tmpdir, totalmem } from "node:os";
import { join } from "node:path";
import { gzipSync } from "node:zlib";

const here = new URL(".", import.meta.url);
const repo = new URL("..", here).pathname;
const dir = mkdtempSync(join(tmpdir(), "sprite-rig-bench-"));
process.on("exit", () => rmSync(dir, { recursive: true, force: true }));
const runStarted = performance.now();

/** Wall time of each part, in the order run. */
const parts = [];
function part(name, fn) {
  console.log(`\n[bench] ${name} ...`);
  const t0 = performance.now();
  const result = fn();
  const seconds = (performance.now() - t0) / 1000;
  parts.push({ part: name, seconds });
  console.log(`[bench] ${name}: ${seconds.toFixed(1)} s`);
  return result;
}

const run = (script) => {
  const out = join(dir, `${script}.json`);
  execFileSync(process.execPath, [new URL(script, here).pathname, "--json", out], { stdio: ["ignore", "inherit", "inherit"] });
  return JSON.parse(readFileSync(out, "utf8"));
};

/** When `npm run bench` started (epoch ms), read from the parent shell's or npm's start time
 * in /proc, so the total includes setup and build; null when not run that way. */
function npmScriptStartMs() {
  try {
    const cmdline = readFileSync(`/proc/${process.ppid}/cmdline`, "utf8").split("\0").join(" ");
    if (!cmdline.includes("bench/run.js") && !cmdline.includes("scripts/bench.sh") && !/\brun bench\b/.test(cmdline)) return null;
    const stat = readFileSync(`/proc/${process.ppid}/stat`, "utf8");
    const startTicks = Number(stat.slice(stat.lastIndexOf(")") + 2).split(" ")[19]); // field 22
    const hz = Number(execFileSync("getconf", ["CLK_TCK"], { encoding: "utf8" })) || 100;
    const uptimeS = Number(readFileSync("/proc/uptime", "utf8").split(" ")[0]);
    const started = Date.now() - uptimeS * 1000 + (startTicks / hz) * 1000;
    return Number.isFinite(started) && started <= Date.now() ? started : null;
  } catch {
    return null;
  }
}
const scriptStarted = npmScriptStartMs();
const setupAndBuildSeconds = scriptStarted === null ? null : (Date.now() - scriptStarted) / 1000 - (performance.now() - runStarted) / 1000;

// Native criterion benches (mesh, weights, the auto-rig against the reference BFS), their
// medians read back from criterion's own estimates (only those written by this run).
// Their own target directory (as in scripts/bench.sh): cargo locks a target directory while it
// builds, so in `target/` this build would wait for the wasm build instead of running beside it.
const benchTarget = join(repo, "target/bench");
const cargoBench = ["bench", "--bench", "native", "--target-dir", benchTarget];
// Under `npm run bench` (scripts/bench.sh) the build already ran alongside the wasm build, so
// this part only checks it is up to date.
const builtAlongside = process.env.SPRITE_RIG_NATIVE_BUILT === "1";
part(builtAlongside ? "native bench build check (built by scripts/bench.sh alongside the wasm build)" : "native bench build (cargo bench --no-run)", () => execFileSync("cargo", [...cargoBench, "--no-run"], { cwd: repo, stdio: ["ignore", "inherit", "inherit"] }));
const criterionStarted = Date.now();
// Criterion writes under $CRITERION_HOME when set (else $CARGO_TARGET_DIR/criterion, else
// target/criterion), whatever --target-dir says: named here so it is read from where it wrote.
const criterionDir = join(benchTarget, "criterion/");
part("native criterion benches", () => execFileSync("cargo", [...cargoBench, "--", "--noplot"], { cwd: repo, stdio: ["ignore", "inherit", "inherit"], env: { ...process.env, CRITERION_HOME: criterionDir } }));
const criterion = {};
for (const group of readdirSync(criterionDir).filter((g) => g !== "report")) {
  for (const bench of readdirSync(join(criterionDir, group)).filter((b) => b !== "report")) {
    for (const param of [".", ...readdirSync(join(criterionDir, group, bench))]) {
      const file = join(criterionDir, group, bench, param, "new", "estimates.json");
      if (param !== "report" && existsSync(file) && statSync(file).mtimeMs >= criterionStarted - 1000) {
        criterion[[group, bench, param].filter((p) => p !== ".").join("/")] = JSON.parse(readFileSync(file, "utf8")).median.point_estimate / 1e6;
      }
    }
  }
}

// The native ratios the targets use, timed interleaved round by round (benches/native/ratios.rs):
// criterion times each benchmark in its own window, so load between windows skews a ratio.
const nativeRatios = part("native interleaved ratios (benches/native/ratios.rs)", () => {
  const out = join(dir, "ratios.json");
  execFileSync("cargo", [...cargoBench, "--", "--ratios"], { cwd: repo, stdio: ["ignore", "inherit", "inherit"], env: { ...process.env, SPRITE_RIG_RATIOS_JSON: out } });
  return JSON.parse(readFileSync(out, "utf8"));
});

const skin = part("skinning (bench/skin.js)", () => run("skin.js"));
const mesh = part("meshing (bench/mesh.js)", () => run("mesh.js"));
const weights = part("weights (bench/weights.js)", () => run("weights.js"));
const scene = part("4096² scene and peak memory (bench/scene4096.js)", () => run("scene4096.js"));
const editor = part("editor frame rate (bench/editor-fps.js)", () => run("editor-fps.js"));
const batch = part("batch rigging on the command line (bench/batch.js)", () => run("batch.js"));
const wasmPath = new URL("../pkg/sprite_rig_bg.wasm", here);
const runtimePath = new URL("../pkg/runtime/sprite_rig_runtime_bg.wasm", here);
const sizes = (path) => ({ rawBytes: statSync(path).size, gzipBytes: gzipSync(readFileSync(path), { level: 9 }).length });
const wasm = { ...sizes(wasmPath), runtime: sizes(runtimePath) };
const machine = { cpu: cpus()[0]?.model ?? "unknown", cores: cpus().length, memoryGiB: Math.round(totalmem() / 2 ** 30), node: process.version, date: new Date().toISOString() };
const runSeconds = (performance.now() - runStarted) / 1000;
const nativeBuildSeconds = parts[0].seconds;
const wallTime = { parts, runJsSeconds: runSeconds, runJsWithoutNativeBuildSeconds: runSeconds - nativeBuildSeconds, setupAndBuildSeconds, npmRunBenchSeconds: setupAndBuildSeconds === null ? null : setupAndBuildSeconds + runSeconds };
const results = { machine, wallTime, wasm, ...skin, ...mesh, ...weights, ...scene, ...editor, ...batch, nativeRatios, criterionMedianMs: criterion };
writeFileSync(new URL("results.json", here), `${JSON.stringify(results, null, 2)}\n`);

const f = (x, d = 2) => (x === null || x === undefined ? "—" : x.toFixed(d));
const mib = (b) => (b === null ? "not reachable" : `${f(b / 2 ** 20, 0)} MiB`);
const yes = (ok) => (ok ? "yes" : "no");
const trex = (size, bones) => weights.weights.find((r) => r.size === size && r.bones === bones);

/** What bounds the weights' ratio to one bone's pass. */
const LIMITS_8X = "the all-bones weighting settles about 4 labels (K) per pixel (1.45M for 362k opaque pixels at 1024²), the one-bone pass one. Since the fourteenth session a label settled at a deep pixel (opaque 9 px around) spreads along 3 steps (the one it came by and the two neighbouring directions) instead of 32, in the weighting and in the one-bone chamfer pass alike (`distance::Forward`; the fields are the same to the bit): native A/B, the 32-bone weighting took 0.60x the time and the pass 0.87x, since offers were most of the weighting's cost and little of the pass's. What is left is per label: a settle reads a 24-byte pixel header and a 32-byte block of label slots, where the pass reads a 4-byte distance that mostly stays in the L2 cache, and the queue carries 4 times the entries. The ratio moves with the machine: the weighting code before the forward steps measured 6.8x (wasm) and 8.1x (native) on the machine of the eighth session (a Xeon @ 2.60GHz), 8.8x and 9.7x on that of the twelfth";

/** Each issue-9 target: [what, measured value, met, what limits it when not met]. */
function targets() {
  const big = skin.skinning.find((r) => r.vertices === 100000);
  const w32 = trex(1024, 32);
  const rexRig = weights.weightsPerSprite.find((r) => r.sprite === "t-rex");
  const fasterRigs = weights.weightsPerSprite.filter((r) => r.autoRigVsReference < 1).length;
  const within8 = weights.weightsPerSprite.filter((r) => r.ratioToPass <= 8).length;
  const nr = nativeRatios.medianRatio;
  return [
    ["SIMD skinning at most 2.5x the memory-copy floor (100k vertices)", `${f(big.simdVsFloor)}x into a JS array (${f(big.simdToViewVsFloor)}x through \`skinToView\`, no copy out)`, yes(big.simdVsFloor <= 2.5), "each vertex reads 4 weights and 4 matrix addresses and gathers 4 matrices; the floor only streams the bytes. Since the eighth session a skinner keeps its own matrix table and each vertex as one 40-byte record (weights, the matrices' addresses, rest position): V8's machine code for the kernel (node --print-wasm-code) is now 48.5 instructions a vertex (56 before; 5-6% less time): 15 loads and a store, 9 multiplies, 8 adds, 6 shuffles, 7 address and pointer additions (LLVM leaves the records' field offsets as adds that V8 cannot fold into the loads), 3 of loop counting and interrupt check. The 23 vector operations share 3 execution ports, at least 7.7 cycles, against about 9 measured: the kernel is bound by its arithmetic, the floor by cache bandwidth. Tried and dropped (docs/SIZE.md): two vertices a step (V8 spills registers), weights stored pre-splatted (88-byte records: 20% slower at 10k, 40% at 100k), the position stored as [x, x, y, y] (48-byte records: 1.5% faster at 10k, 10% slower at 100k), 32-byte records with 16-bit offsets (4% slower). The ratio moves with the machine: this code measured 2.0-2.55x on the machine of the fourth session and 2.6-3.1x on that of the sixth to eighth, where the floor ran faster"],
    ["SIMD skinning at least 4x faster than plain JS (100k vertices)", `${f(big.plainJsVsSimd)}x`, yes(big.plainJsVsSimd >= 4), ""],
    ["weights for 32 bones at most 8x one bone's full pass (1024², t-rex, wasm)", `${f(w32.ratioToPass, 1)}x`, yes(w32.ratioToPass <= 8), LIMITS_8X],
    ["the same natively (1024², 32 short bones spread over the t-rex, no mesh; interleaved rounds)", `${f(nr.bones32VsOnePass, 1)}x`, yes(nr.bones32VsOnePass <= 8), `${LIMITS_8X}; natively the one-bone pass gains more over wasm than the weighting does (about 1.8x against 1.25x), so the ratio is higher than in wasm`],
    ["the same, each of the 8 sprites at 1024² with its own skeleton padded to 32 bones (wasm)", `${within8} of 8 (${f(Math.min(...weights.weightsPerSprite.map((r) => r.ratioToPass)), 1)}x to ${f(Math.max(...weights.weightsPerSprite.map((r) => r.ratioToPass)), 1)}x)`, yes(within8 === 8), LIMITS_8X],
    ["re-weight after moving one of 32 bones at most 1/10 of the full weighting (1024²)", f(w32.moveVsFull, 3), yes(w32.moveVsFull <= 0.1), "a move drops the bone's labels in one pass over every pixel's header, refills the pixels it held from their neighbours' labels and re-propagates from there; measured natively at 1024² with 32 bones (the native benches' scene): the pass about 7 ms, the refill about 12 ms (65k of the 1.06M pixels held the bone; three quarters of them are skipped because their whole stencil square holds their own bones), the propagation about 10 ms, about 30 ms in all against 400-480 ms for the full weighting"],
    ["wasm at most 250 KB gzipped", `${Math.round(wasm.gzipBytes / 1000)} KB`, yes(wasm.gzipBytes <= 250_000), `settings cannot get there without slowing the product (the crate at opt-level s is 346 KB with meshing and auto-bones 35% slower, at z 322 KB with meshing and skinning about twice as slow; every dependency at z saves 4 KB; lower inlining thresholds save 18 KB for 6-17% slower weights, loading and export); serde is gone (its own JSON reader and writer, 439 -> 397 KB) and so is the stored crc32 table (-> 381 KB; the locked-bones feature and the binding fixes of the third session added 6 KB, the eighth session's skinner records, faster dual-complex skinning and about 30 fixes from a review 7.6 KB; node's zlib at level 9 reads about 2 KB more than gzip -9); what is left is the product's code, measured by throwaway stubs (docs/SIZE.md): export and auto-bones are 60 KB gzipped (a second wasm loaded on demand would leave about 321 KB), and the rest is mesh, weights, skin, document, render, PNG decoding and spade. The playback runtime (\`sprite-rig/runtime\`: rig documents, clips, IK, skinning and PNG decoding, without meshing, weights, auto-bones, rendering or export) is ${Math.round(wasm.runtime.gzipBytes / 1000)} KB`],
    ["weights for 64 bones at most 1.6x the 32-bone time (native, same 1024² mask, interleaved rounds)", `${f(nr.bones64VsBones32)}x`, yes(nr.bones64VsBones32 <= 1.6), ""],
    ["weights for 64 bones at most 1.6x the 32-bone time (wasm, t-rex 1024², timed in the same rounds)", `${f(w32.moreBonesVsAll)}x`, yes(w32.moreBonesVsAll <= 1.6), ""],
    ["full auto-rig (mesh + 32-bone weights) of 1024² faster than the reference BFS per bone alone (native, interleaved rounds)", `${f(nativeRatios.medianMs.autoRig, 0)} ms vs ${f(nativeRatios.medianMs.reference, 0)} ms (${f(nr.autoRigVsReference)}x)`, yes(nr.autoRigVsReference < 1), "the 4-neighbour BFS pass is very cheap per pixel, while the all-bones weighting settles about 4 labels per pixel with a 32-step stencil (2% accurate instead of 41%)"],
    ["the same in wasm, t-rex at 1024² (default mesh options)", `${f(rexRig.meshMs + rexRig.weightsMs, 0)} ms vs ${f(rexRig.referenceMs, 0)} ms (${f(rexRig.autoRigVsReference)}x)`, yes(rexRig.autoRigVsReference < 1), "as above"],
    ["the same in wasm, each of the 8 sprites at 1024²", `${fasterRigs} of 8 faster`, yes(fasterRigs === 8), "as above"],
  ];
}
const rows = targets();
const spriteNames = [...new Set(mesh.mesh.rows.map((r) => r.sprite))];
const meshCell = (sprite, side) => {
  const r = mesh.mesh.rows.find((m) => m.sprite === sprite && m.width === side);
  return r ? `${f(r.meshMs, 1)} | ${r.vertices} | ${r.triangles}` : "— | — | —";
};
const md = [
  "# Benchmark results",
  "",
  `Written by \`npm run bench\` on ${machine.cpu} (${machine.cores} cores, ${machine.memoryGiB} GiB), node ${machine.node}, ${machine.date.slice(0, 10)}.`,
  "Times are medians unless said otherwise; ratios are against baselines timed in the same process. The machine is shared with other work, so absolute times are noisy; the ratios matter.",
  "",
  `wasm: ${wasm.rawBytes} bytes, ${wasm.gzipBytes} gzipped (gzip -9). The playback runtime's (\`sprite-rig/runtime\`, \`pkg/runtime/\`): ${wasm.runtime.rawBytes} bytes, ${wasm.runtime.gzipBytes} gzipped.`,
  "",
  "## Targets (issue 9)",
  "",
  "| target | measured | met |",
  "| --- | --- | --- |",
  ...rows.map(([what, value, met]) => `| ${what} | ${value} | ${met} |`),
  "",
  ...(rows.some(([, , met, why]) => met === "no" && why) ? ["What limits the ones not met:", "", ...rows.filter(([, , met, why]) => met === "no" && why).map(([what, , , why]) => `- ${what}: ${why}.`), ""] : []),
  "## Run time",
  "",
  "| part | wall time s |",
  "| --- | --- |",
  ...parts.map((p) => `| ${p.part} | ${f(p.seconds, 1)} |`),
  `| **bench/run.js total** | **${f(runSeconds, 1)}** |`,
  `| bench/run.js without the native bench build | ${f(wallTime.runJsWithoutNativeBuildSeconds, 1)} |`,
  ...(setupAndBuildSeconds === null ? [] : [`| setup and build before it (\`scripts/setup.sh\`, then \`scripts/build.sh\`${builtAlongside ? " and the native benches side by side" : ""}) | ${f(setupAndBuildSeconds, 1)} |`, `| **\`npm run bench\` total** | **${f(wallTime.npmRunBenchSeconds, 1)}** |`]),
  "",
  "## Meshing (wasm in node, each sprite at its size and upscaled)",
  "",
  `Default mesh options (those of the command line and the package when given none; the editor's sliders start at the same values): ${mesh.mesh.options}. Upscaled: ${mesh.mesh.upscale} (the sprites are square, so each fills the canvas). Timed: \`rig.remesh\` (mask, outline, triangulation, refinement; not \`Rig.fromRgba\`'s PNG encoding).`,
  "",
  "| sprite | 256² ms | vertices | triangles | 1024² ms | vertices | triangles | 4096² ms | vertices | triangles |",
  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
  ...spriteNames.map((s) => `| ${s} | ${meshCell(s, 256)} | ${meshCell(s, 1024)} | ${meshCell(s, 4096)} |`),
  "",
  "## Skinning (wasm in node, 4 influences, 32 bones)",
  "",
  "SIMD: `Skinner.skin` into a JS `Float32Array` (the kernel, then a copy out per 2048-vertex chunk); to view: `Skinner.skinToView`, the same kernel into the skinner's own buffer, read through a view of wasm memory.",
  "",
  "| vertices | memcpy floor ns/v | plain JS ns/v | wasm scalar ns/v | wasm SIMD ns/v | SIMD to view ns/v | dual-complex ns/v | SIMD / floor | to view / floor | scalar / floor | plain JS / floor | plain JS / SIMD |",
  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
  ...skin.skinning.map((r) => {
    const n = r.nsPerVertex;
    return `| ${r.vertices} | ${f(n.memcpyFloor)} | ${f(n.plainJs)} | ${f(n.wasmScalar)} | ${f(n.wasmSimd)} | ${f(n.wasmSimdToView)} | ${f(n.wasmDualComplex)} | ${f(r.simdVsFloor)} | ${f(r.simdToViewVsFloor)} | ${f(r.scalarVsFloor)} | ${f(r.plainJsVsFloor)} | ${f(r.plainJsVsSimd)} |`;
  }),
  "",
  `Elbow area kept (90-degree bend): linear blend ${f(skin.elbowAreaKept.linear, 3)}, dual-complex ${f(skin.elbowAreaKept.dualComplex, 3)}.`,
  "",
  "## Weights (wasm in node, t-rex upscaled)",
  "",
  "The t-rex's 8 hand-placed bones scaled, padded with point bones on opaque pixels; mesh spacing side / 32; one smoothness for all bones (16 px at 256², scaled). Baselines: one bone's full chamfer pass (`distanceField`), the same rig weighted with one bone, and the seed's reference algorithm: one full-image 4-neighbour breadth-first pass per bone (`distanceField(bone, 0, \"manhattan\")` for every bone; each call also copies its field to JS, a copy that alone takes the *field copy* time).",
  "",
  "| image | bones | vertices | one pass ms | one-bone weights ms | all bones ms | reference ms | field copy ms | / one pass | / one-bone weights | / reference | move one bone ms | move / all |",
  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
  ...weights.weights.map((r) => `| ${r.size}² | ${r.bones} | ${r.vertices} | ${f(r.onePassMs, 1)} | ${f(r.oneBoneWeightsMs, 1)} | ${f(r.allBonesMs, 1)} | ${f(r.referenceMs, 1)} | ${f(r.fieldCopyMs, 2)} | ${f(r.ratioToPass, 1)}x | ${f(r.ratioToOneBone, 1)}x | ${f(r.ratioToReference)}x | ${f(r.moveOneBoneMs, 1)} | ${f(r.moveVsFull, 3)} |`),
  "",
  `64 bones against 32 on the same 1024² mask and mesh, timed in the same rounds as the 32-bone row: ${f(trex(1024, 32).moreBonesMs, 1)} ms, ${f(trex(1024, 32).moreBonesVsAll)}x (the 64-bone row is a separate scene, timed later).`,
  "",
  `Rounds per scene: ${weights.weights.map((r) => `${r.size}² ${r.bones} bones ${r.runs}${r.warmUp ? " after an untimed one" : " (no warm-up: the scenes before ran the same code)"}`).join("; ")}. ${weights.weights.filter((r) => r.referencePassesTimed < r.bones).map((r) => `At ${r.size}² the reference is ${r.referencePassesTimed} of the ${r.bones} passes timed (every ${r.bones / r.referencePassesTimed}th bone's) and scaled to all: each pass covers the whole image, so passes cost alike.`).join(" ")}`,
  "",
  "## Weights per sprite (wasm in node, 1024², 32 bones)",
  "",
  "Each sprite upscaled to 1024² (nearest neighbour), meshed with the default options, its hand-placed skeleton (tests/skeletons) scaled and padded with point bones to 32; one smoothness for all bones (64 px). Same baselines as above. Three rounds, no warm-up round (the t-rex scenes before ran the same code).",
  "",
  "| sprite | hand-placed bones | vertices | mesh ms | one pass ms | weights ms | reference ms | / one pass | / reference | (mesh + weights) / reference |",
  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
  ...weights.weightsPerSprite.map((r) => `| ${r.sprite} | ${r.handPlacedBones} | ${r.vertices} | ${f(r.meshMs, 1)} | ${f(r.onePassMs, 1)} | ${f(r.weightsMs, 1)} | ${f(r.referenceMs, 1)} | ${f(r.ratioToPass, 1)}x | ${f(r.ratioToReference)}x | ${f(r.autoRigVsReference)}x |`),
  "",
  "## The 4096² scene and peak memory (wasm in node)",
  "",
  `The t-rex upscaled to 4096² (nearest neighbour), default mesh options, its skeleton padded to ${scene.scene4096.bones} bones; one run each, in a child process. Peak memory: that child's peak RSS (\`process.resourceUsage().maxRSS\`, taken right after the weighting) minus that of a baseline child that only loads the wasm and builds the same image; the wasm linear memory only grows, so its size after the weighting is its peak.`,
  "",
  "| figure | value |",
  "| --- | --- |",
  `| vertices / triangles | ${scene.scene4096.vertices} / ${scene.scene4096.triangles} |`,
  `| \`Rig.fromRgba\` (PNG encoding + mesh) ms | ${f(scene.scene4096.fromRgbaMs, 0)} |`,
  `| mesh (\`remesh\`) ms | ${f(scene.scene4096.meshMs, 0)} |`,
  `| weights, ${scene.scene4096.bones} bones ms | ${f(scene.scene4096.weightsMs, 0)} |`,
  `| reference (one 4-neighbour pass per bone; ${scene.scene4096.referencePassesTimed} of the ${scene.scene4096.bones} passes timed, scaled to all) ms | ${f(scene.scene4096.referenceMs, 0)} |`,
  `| weights / reference | ${f(scene.scene4096.ratioToReference)}x |`,
  `| peak RSS, scene child | ${mib(scene.scene4096.peakRssBytes)} |`,
  `| peak RSS, baseline child (wasm loaded, ${f(scene.scene4096.imageBytes / 2 ** 20, 0)} MiB image built) | ${mib(scene.scene4096.baselineRssBytes)} |`,
  `| **peak RSS of the scene over the baseline** | **${mib(scene.scene4096.peakRssOverBaselineBytes)}** |`,
  `| wasm linear memory after the weighting | ${mib(scene.scene4096.wasmMemoryBytes)} (baseline child: ${mib(scene.scene4096.baselineWasmMemoryBytes)}) |`,
  "",
  "## Editor frame rate (headless Chromium, WebGL2 through SwiftShader: software rendering, no GPU)",
  "",
  `${editor.editor.vertices} vertices (t-rex at 512 px, its skeleton and looping clip): median frame ${f(editor.editor.medianFrameMs, 1)} ms (${f(editor.editor.fps, 0)} fps), 95th percentile ${f(editor.editor.p95FrameMs, 1)} ms; with the wireframe ${f(editor.editor.wireframeMedianFrameMs, 1)} ms. The page's own work per frame (sample the clip, skin in wasm, posed bones) is ${f(editor.editor.skinWorkMedianMs, 2)} ms; the rest is SwiftShader rasterizing on the CPU. Baseline in the same page: ${editor.editor.baselineVertices} vertices, ${f(editor.editor.baselineMedianFrameMs, 1)} ms.`,
  "",
  "## Batch rigging (command line)",
  "",
  `\`sprite-rig rig --auto-bones\` over ${batch.batch.sprites} sprites (the 8 fixtures, 12 copies each, ${batch.batch.size}), the whole process timed, ${batch.batch.rounds} alternating rounds, medians; both wrote the same bytes. ${batch.batch.cores} cores.`,
  "",
  "| run | s | sprites/s |",
  "| --- | --- | --- |",
  `| one image at a time (\`--jobs 1\`) | ${f(batch.batch.jobs1Seconds, 2)} | ${f(batch.batch.sprites / batch.batch.jobs1Seconds, 0)} |`,
  `| default (\`--jobs ${batch.batch.defaultJobs}\`: a worker thread per core, at most 4) | ${f(batch.batch.defaultSeconds, 2)} | ${f(batch.batch.spritesPerSecond, 0)} |`,
  `| speed-up | ${f(batch.batch.speedup, 2)}x | |`,
  "",
  `## Native ratios, interleaved (benches/native/ratios.rs: ${nativeRatios.rounds} rounds, medians; the targets above use these)`,
  "",
  `1024² t-rex, ${nativeRatios.vertices} vertices, smoothness 64 px. Each round times every figure once, alternating forward and backward; a ratio is the median of the rounds' ratios.`,
  "",
  "| figure | ms |",
  "| --- | --- |",
  ...Object.entries(nativeRatios.medianMs).map(([name, ms]) => `| ${name} | ${f(ms, 2)} |`),
  ...Object.entries(nativeRatios.medianRatio).map(([name, r]) => `| ${name} | ${f(r, 3)}x |`),
  "",
  "## Native criterion benches (medians, ms)",
  "",
  "10 samples (criterion's smallest), 0.2 s warm-up, 0.5 s (mesh) or 1 s (weights) measurement; a benchmark slower than that still takes its 10 runs.",
  "",
  "| benchmark | ms |",
  "| --- | --- |",
  ...Object.entries(criterion).sort(([a], [b]) => a.localeCompare(b)).map(([name, ms]) => `| ${name} | ${f(ms, 2)} |`),
  "",
  "Meshing against Shewchuk's Triangle is summarised in `bench/MESH.md`.",
  "",
];
writeFileSync(new URL("RESULTS.md", here), md.join("\n"));
console.log(`\n[bench] total ${runSeconds.toFixed(1)} s in bench/run.js${wallTime.npmRunBenchSeconds === null ? "" : `, ${wallTime.npmRunBenchSeconds.toFixed(1)} s for npm run bench`}`);
console.log("wrote bench/results.json and bench/RESULTS.md");
