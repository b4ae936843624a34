// The packed npm package in a page built by Vite (no plugin): a user's app imports
// "sprite-rig" and "sprite-rig/runtime", Vite bundles both with their wasm, and the built page
// rigs a sprite and plays it back in Chromium.
import assert from "node:assert/strict";
import { chromiumPath } from "./editor-page.js";
import { copyFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { after, before, test } from "node:test";
import { chromium } from "playwright-core";
import { build, preview } from "vite";
import { fixturesDir, nativeMaskStats } from "../js/helpers/fixtures.js";
import { installPackedPackage } from "../js/helpers/pack.js";

let server;
let browser;

before(async () => {
  const { project } = installPackedPackage();
  copyFileSync(fixturesDir + "horse.png", join(project, "horse.png"));
  writeFileSync(join(project, "index.html"), `<!doctype html><html><head><link rel="icon" href="data:,"></head><body><script type="module" src="./main.js"></script></body></html>`);
  writeFileSync(
    join(project, "main.js"),
    `import { Rig, maskFromPng } from "sprite-rig";
import { Rig as Player } from "sprite-rig/runtime";
import spriteUrl from "./horse.png?url";
const png = new Uint8Array(await (await fetch(spriteUrl)).arrayBuffer());
const rig = Rig.fromPng(png);
document.body.dataset.opaque = String(maskFromPng(png).opaqueCount);
document.body.dataset.triangles = String(rig.mesh().indices.length / 3);
// The playback runtime, bundled beside the full package: it loads the rig and saves it unchanged.
document.body.dataset.runtimeSame = String(Player.fromJSON(rig.save()).save() === rig.save());
document.body.dataset.ready = "true";`,
  );
  await build({ root: project, logLevel: "warn", build: { outDir: join(project, "dist"), target: "es2022" } });
  server = await preview({ root: project, logLevel: "warn", build: { outDir: join(project, "dist") }, preview: { port: 0, host: "127.0.0.1" } });
  browser = await chromium.launch({ executablePath: chromiumPath, args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking"] });
});

after(async () => {
  await browser?.close();
  await server?.close();
});

test("a Vite-built page using the packed package rigs a sprite and loads it in the runtime", async () => {
  const page = await browser.newPage();
  const errors = [];
  page.on("console", (m) => m.type() === "error" && errors.push(m.text()));
  page.on("pageerror", (e) => errors.push(e.message));
  page.on("requestfailed", (r) => errors.push(`failed ${r.url()}`));
  page.on("response", (r) => r.status() >= 400 && errors.push(`${r.status()} ${r.url()}`));
  await page.goto(server.resolvedUrls.local[0]);
  // The page has no visible content: wait for the attribute, not for visibility.
  await page.waitForSelector("body[data-ready=true]", { state: "attached", timeout: 60_000 }).catch((e) => {
    throw new Error(`${e.message}; page errors: ${errors.join(" | ")}`);
  });
  const data = await page.evaluate(() => ({ ...document.body.dataset }));
  assert.equal(Number(data.opaque), nativeMaskStats(128)["horse.png"].opaqueCount);
  assert.ok(Number(data.triangles) > 100, `triangles ${data.triangles}`);
  assert.equal(data.runtimeSame, "true");
  assert.deepEqual(errors, []);
});
