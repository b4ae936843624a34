// The editor page in headless Chromium (Debian's package, driven by playwright-core): it must
// load with no console error, show the default sprite with the same mask as native Rust, and
// throw coded errors for bad input without breaking the page.
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdirSync, readFileSync } from "node:fs";
import { after, before, describe, test } from "node:test";
import { chromium } from "playwright-core";
import { startEditorServer } from "../../scripts/server.js";
import { decodeWithPngjs, nativeMaskStats, root } from "../js/helpers/fixtures.js";

const chromiumPath = execFileSync("bash", ["-c", "command -v chromium || command -v chromium-browser"], { encoding: "utf8" }).trim();

describe("editor page in Chromium", () => {
  let server;
  let url;
  let browser;
  let page;
  const consoleErrors = [];

  before(async () => {
    ({ server, url } = await startEditorServer({ port: 0 }));
    browser = await chromium.launch({
      executablePath: chromiumPath,
      args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
    });
    page = await browser.newPage({ viewport: { width: 1100, height: 700 } });
    page.on("console", (msg) => {
      if (msg.type() === "error") consoleErrors.push(`console: ${msg.text()}`);
    });
    page.on("pageerror", (error) => consoleErrors.push(`page error: ${error.message}`));
    page.on("requestfailed", (request) => consoleErrors.push(`request failed: ${request.url()}`));
    await page.goto(url);
    await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
  });

  after(async () => {
    await browser?.close();
    await server?.close();
  });

  test("shows the default sprite with the mask native Rust computes", async () => {
    const expected = nativeMaskStats(128)["t-rex.png"];
    const shown = await page.$eval("#mask-info", (dl) => Number(dl.dataset.opaqueCount));
    assert.equal(shown, expected.opaqueCount);
    // The canvas really has the sprite drawn: some pixels are not transparent.
    const painted = await page.$eval("#view", (canvas) => {
      const data = canvas.getContext("2d").getImageData(0, 0, canvas.width, canvas.height).data;
      let n = 0;
      for (let i = 3; i < data.length; i += 4) if (data[i] > 0) n++;
      return n;
    });
    assert.ok(painted > 10_000, `only ${painted} canvas pixels painted`);
    mkdirSync(`${root}test-results`, { recursive: true });
    await page.screenshot({ path: `${root}test-results/editor.png` });
  });

  test("maskFromRgba in the page matches native Rust on a fixture decoded by the test", async () => {
    const expected = nativeMaskStats(128)["flamingo.png"];
    const { width, height, rgba } = decodeWithPngjs("flamingo.png");
    const info = await page.evaluate(
      ({ bytes, width, height }) => globalThis.spriteRig.maskFromRgba(new Uint8Array(bytes), width, height, 128),
      { bytes: [...rgba], width, height },
    );
    assert.equal(info.opaqueCount, expected.opaqueCount);
    assert.deepEqual(info.bbox, expected.bbox);
  });

  test("maskFromPng in the page on the PNG bytes matches native Rust", async () => {
    const expected = nativeMaskStats(128)["cat.png"];
    const bytes = [...readFileSync(`${root}tests/fixtures/cat.png`)];
    const count = await page.evaluate((b) => globalThis.spriteRig.maskFromPng(new Uint8Array(b)).opaqueCount, bytes);
    assert.equal(count, expected.opaqueCount);
  });

  test("bad input throws coded errors in the page and the page keeps working", async () => {
    const errors = await page.evaluate(() => {
      const attempt = (fn) => {
        try {
          fn();
          return null;
        } catch (e) {
          return { isError: e instanceof Error, code: e.code, message: e.message };
        }
      };
      const { maskFromRgba, maskFromPng } = globalThis.spriteRig;
      return [
        attempt(() => maskFromRgba(new Uint8Array(10), 2, 2)),
        attempt(() => maskFromRgba(new Uint8Array(0), 0, 0)),
        attempt(() => maskFromRgba(new Uint8Array(4), 100000, 100000)),
        attempt(() => maskFromPng(new Uint8Array([0x89, 0x50, 0x4e, 0x47]))),
        attempt(() => maskFromRgba(new Uint8Array(4), 1, 1, 0)),
      ];
    });
    assert.deepEqual(errors, [
      { isError: true, code: "BAD_IMAGE", message: "buffer length 10 does not match the image size: expected 16 bytes" },
      { isError: true, code: "BAD_IMAGE", message: "image size 0x0 is empty: width and height must be at least 1" },
      { isError: true, code: "LIMIT", message: "image too large: image side limit exceeded: 100000 is over the maximum of 16384" },
      { isError: true, code: "BAD_IMAGE", message: "not a readable PNG: missing PNG signature" },
      { isError: true, code: "BAD_OPTION", message: "threshold must be a whole number from 1 to 255, got 0" },
    ]);
    // The threshold slider still recomputes through the same wasm instance.
    await page.$eval("#threshold", (input) => {
      input.value = "1";
      input.dispatchEvent(new Event("input"));
    });
    const atOne = await page.$eval("#mask-info", (dl) => Number(dl.dataset.opaqueCount));
    assert.equal(atOne, nativeMaskStats(1)["t-rex.png"].opaqueCount);
  });

  test("no console errors, page errors or failed requests", () => {
    assert.deepEqual(consoleErrors, []);
  });
});
