// Editor frame rate, headless Chromium (playwright-core, Debian's chromium, WebGL2 through
// SwiftShader): the t-rex scaled to 512 px and meshed to about 10,000 vertices, with its
// skeleton and looping clip, opened in the editor and played; every frame samples the clip,
// skins the mesh in wasm and draws it with WebGL2. Reports the frame interval (median and
// 95th percentile) over 3 s and the share of each frame spent in the editor's own work.
//   node bench/editor-fps.js [--json out.json]
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { chromium } from "playwright-core";
import { PNG } from "pngjs";
import { Rig } from "sprite-rig";
import { startEditorServer } from "../scripts/server.js";

const root = new URL("../", import.meta.url);
const source = PNG.sync.read(readFileSync(new URL("tests/fixtures/t-rex.png", root)));
const side = 512;
const k = side / source.width;
const rgba = new Uint8Array(side * side * 4);
for (let y = 0; y < side; y++) {
  for (let x = 0; x < side; x++) {
    const from = (Math.floor(y / k) * source.width + Math.floor(x / k)) * 4;
    rgba.set(source.data.subarray(from, from + 4), (y * side + x) * 4);
  }
}
// Interior spacing for about 10,000 vertices.
let rig = null;
for (const spacing of [4.4, 4.2, 4, 3.8, 3.6, 3.4, 3.2]) {
  rig?.free();
  rig = Rig.fromRgba(rgba, side, side, { spacing });
  if (rig.mesh().positions.length / 2 >= 10_000) break;
}
const vertices = rig.mesh().positions.length / 2;
const skeleton = JSON.parse(readFileSync(new URL("www/assets/t-rex.skeleton.json", root), "utf8"));
for (const b of skeleton.bones) {
  b.head = b.head.map((v) => v * k);
  b.tail = b.tail.map((v) => v * k);
  if (b.smoothness) b.smoothness *= k;
}
rig.setSkeleton(skeleton);
for (const clip of JSON.parse(readFileSync(new URL("www/assets/t-rex.clips.json", root), "utf8"))) rig.setClip(clip);
rig.computeWeights({ smoothness: 16 * k });
const dir = mkdtempSync(join(tmpdir(), "sprite-rig-fps-"));
process.on("exit", () => rmSync(dir, { recursive: true, force: true }));
const file = join(dir, "t-rex-10k.rig.json");
writeFileSync(file, rig.save());
rig.free();

function measureFrames(page) {
  return page.evaluate(
    () =>
      new Promise((resolve) => {
        const intervals = [];
        let last = null;
        const start = performance.now();
        const tick = (now) => {
          if (last !== null) intervals.push(now - last);
          last = now;
          if (now - start < 3000) requestAnimationFrame(tick);
          else resolve(intervals);
        };
        requestAnimationFrame(tick);
      }),
  );
}

const chromiumPath = execFileSync("bash", ["-c", "command -v chromium || command -v chromium-browser"], { encoding: "utf8" }).trim();
const { server, url } = await startEditorServer({ port: 0 });
const browser = await chromium.launch({ executablePath: chromiumPath, args: ["--no-sandbox", "--disable-gpu"] });
let result;
try {
  const page = await browser.newPage({ viewport: { width: 1100, height: 700 } });
  await page.goto(url);
  await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
  // Baseline in the same page: the default sprite (a few hundred vertices), wireframe off.
  await page.uncheck("#wireframe");
  await page.waitForTimeout(300);
  const baseline = await measureFrames(page);
  const baselineVertices = await page.evaluate(() => globalThis.editor.state.mesh.positions.length / 2);
  await page.check("#wireframe");
  await page.setInputFiles("#open-rig", file);
  await page.waitForFunction((n) => globalThis.editor.state.mesh?.positions.length / 2 === n && globalThis.editor.state.playing, vertices, { timeout: 60_000 });
  await page.waitForTimeout(500);
  const measure = () => measureFrames(page);
  const withWireframe = await measure();
  await page.uncheck("#wireframe");
  await page.waitForTimeout(300);
  result = await measure();
  // The editor's own work per frame: sample, skin (wasm) and posed bones, timed in the page.
  const work = await page.evaluate(() => {
    const { state, getPositions } = globalThis.editor;
    const out = getPositions();
    const times = [];
    for (let i = 0; i < 200; i++) {
      const t0 = performance.now();
      const pose = state.rig.sampleClip(state.clip, (i / 200) * 2);
      state.rig.skin(pose, 0, out);
      state.rig.poseBones(pose);
      times.push(performance.now() - t0);
    }
    return times;
  });
  const sorted = [...result].sort((a, b) => a - b);
  const w = [...work].sort((a, b) => a - b);
  result = {
    vertices,
    frames: result.length,
    medianFrameMs: sorted[sorted.length >> 1],
    p95FrameMs: sorted[Math.floor(sorted.length * 0.95)],
    fps: 1000 / sorted[sorted.length >> 1],
    skinWorkMedianMs: w[w.length >> 1],
    baselineVertices,
    baselineMedianFrameMs: [...baseline].sort((a, b) => a - b)[baseline.length >> 1],
    wireframeMedianFrameMs: [...withWireframe].sort((a, b) => a - b)[withWireframe.length >> 1],
  };
} finally {
  await browser.close();
  await server.close();
}
console.log(`editor, ${result.vertices} vertices: median frame ${result.medianFrameMs.toFixed(1)} ms (${result.fps.toFixed(0)} fps), p95 ${result.p95FrameMs.toFixed(1)} ms; sample + skin + bones ${result.skinWorkMedianMs.toFixed(2)} ms per frame; with the wireframe on: median frame ${result.wireframeMedianFrameMs.toFixed(1)} ms; baseline (${result.baselineVertices} vertices, wireframe off) ${result.baselineMedianFrameMs.toFixed(1)} ms`);
const jsonAt = process.argv.indexOf("--json");
if (jsonAt > 0) writeFileSync(process.argv[jsonAt + 1], `${JSON.stringify({ editor: result }, null, 2)}\n`);
