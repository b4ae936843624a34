// Shared by the browser tests: the editor served by Vite on a free port, opened in Debian's
// chromium headless (playwright-core), with every console error, page error and failed
// request collected; and a helper that maps image pixels to page coordinates.
import { execFileSync } from "node:child_process";
import { readFileSync } from "node:fs";
import { chromium } from "playwright-core";
import { Rig } from "../../js/node.js";
import { startEditorServer } from "../../scripts/server.js";
import { root } from "../js/helpers/fixtures.js";

export const chromiumPath = execFileSync("bash", ["-c", "command -v chromium || command -v chromium-browser"], { encoding: "utf8" }).trim();

/** Starts the server and the browser and opens the editor once it is ready. */
export async function openEditor({ acceptDownloads = false } = {}) {
  const { server, url } = await startEditorServer({ port: 0 });
  const browser = await chromium.launch({
    executablePath: chromiumPath,
    args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
  });
  const context = await browser.newContext({ acceptDownloads, viewport: { width: 1100, height: 700 } });
  const page = await context.newPage();
  const errors = [];
  page.on("console", (msg) => {
    if (msg.type() === "error") errors.push(`console: ${msg.text()}`);
  });
  page.on("pageerror", (error) => errors.push(`page error: ${error.message}`));
  page.on("requestfailed", (request) => errors.push(`request failed: ${request.url()}`));
  await page.goto(url);
  await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
  return {
    page,
    url,
    errors,
    async close() {
      await browser.close();
      await server.close();
    },
  };
}

/** Page (CSS) coordinates of image pixel `(x, y)` on the editor's stage. */
export function pagePoint(page, x, y) {
  return page.evaluate(
    ([x, y]) => {
      const v = globalThis.editor.view();
      const rect = document.getElementById("overlay").getBoundingClientRect();
      return [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
    },
    [x, y],
  );
}

/** Drags the mouse from image pixel `from` to `to` in `steps` moves. */
export async function dragImage(page, from, to, steps = 2) {
  const [a, b] = [await pagePoint(page, ...from), await pagePoint(page, ...to)];
  await page.mouse.move(a[0], a[1]);
  await page.mouse.down();
  for (let t = 1; t <= steps; t++) await page.mouse.move(a[0] + ((b[0] - a[0]) * t) / steps, a[1] + ((b[1] - a[1]) * t) / steps);
  await page.mouse.up();
}

/** Sets range input `id` to `value` and sends one `type` event ("input" or "change"), as a
 * drag of the slider does, without moving the mouse. */
export function setSlider(page, id, value, type = "input") {
  return page.evaluate(
    ([id, value, type]) => {
      const input = document.getElementById(id);
      input.value = String(value);
      input.dispatchEvent(new Event(type, { bubbles: true }));
    },
    [id, value, type],
  );
}

/** The sample t-rex with a second layer "cat" (drawn in front by the rig's own order) and a
 * clip "swap" whose draw-order keys put "cat" behind from 0 s and in front again from 1 s;
 * the saved document. */
export function layeredRigJson() {
  const rig = Rig.fromPng(readFileSync(`${root}www/assets/t-rex.png`));
  rig.setSkeleton(JSON.parse(readFileSync(`${root}www/assets/t-rex.skeleton.json`, "utf8")));
  rig.addLayerPng("cat", readFileSync(`${root}tests/fixtures/cat.png`));
  rig.computeWeights();
  rig.setClip({
    name: "swap",
    duration: 2,
    bones: { arm: { rotate: [{ time: 0, value: 0 }, { time: 1, value: 30 }] } },
    drawOrder: [
      { time: 0, order: ["cat", "sprite"] },
      { time: 1, order: ["sprite", "cat"] },
    ],
  });
  const json = rig.save();
  rig.free();
  return json;
}

/** Weights mode, leg_l selected, brush "set to 1" at full strength and radius 20, one dab on
 * the body at image pixel (150, 150); back in pose mode unless `stay`. */
export async function paintLegOnBody(page, { stay = false } = {}) {
  await page.check("input[name=mode][value=weights]");
  await page.click("button[data-bone=leg_l]");
  await page.selectOption("#brush-op", "set");
  await setSlider(page, "brush-strength", 1);
  await setSlider(page, "brush-radius", 20);
  await page.locator("#overlay").scrollIntoViewIfNeeded();
  await dragImage(page, [150, 150], [152, 150], 2);
  if (!stay) await page.check("input[name=mode][value=pose]");
}
