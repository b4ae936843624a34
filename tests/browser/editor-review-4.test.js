// A review of the third round's editor fixes (editor-review-3.test.js) found these; each test
// failed before its fix: a reparent losing the vertices no bone reaches, a lock given back
// twice, a slider drag merged with the next, a key time rounded past the clip's end, the
// Layers panel taking the focus while a clip plays, a layer added to a sprite opened while its
// file was read, and the sample replacing a sprite opened while the page started.
import assert from "node:assert/strict";
import { after, before, beforeEach, describe, test } from "node:test";
import { chromium } from "playwright-core";
import { PNG } from "pngjs";
import { startEditorServer } from "../../scripts/server.js";
import { root } from "../js/helpers/fixtures.js";
import { chromiumPath, dragImage, layeredRigJson, openEditor, paintLegOnBody, setSlider } from "./editor-page.js";

describe("editor review regressions, fourth round", () => {
  let editor;
  let page;
  const get = (fn, arg) => page.evaluate(fn, arg);
  const save = () => get(() => globalThis.editor.state.rig.save());
  const click = (id) => get((id) => document.getElementById(id).click(), id);
  const locked = () => get(() => globalThis.editor.state.locked.slice());

  before(async () => {
    editor = await openEditor();
    page = editor.page;
  });
  after(async () => {
    assert.deepEqual(editor.errors, [], "no console or page errors");
    await editor?.close();
  });
  beforeEach(async () => {
    await get(() => indexedDB.deleteDatabase("sprite-rig"));
    await page.reload();
    await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
    await click("play");
    await click("reset-pose");
  });

  /** Page coordinates of slider `id`'s thumb at value `v`. */
  const thumb = (id, v) =>
    get(([id, v]) => {
      const el = document.getElementById(id);
      const r = el.getBoundingClientRect();
      const [min, max, size] = [Number(el.min), Number(el.max), 16];
      return { x: r.left + size / 2 + ((r.width - size) * (v - min)) / (max - min), y: r.top + r.height / 2 };
    }, [id, v]);

  /** Drags slider `id`'s thumb with the mouse through the values `path`. */
  async function dragSlider(id, path) {
    await page.locator(`#${id}`).scrollIntoViewIfNeeded();
    const points = [];
    for (const v of path) points.push(await thumb(id, v));
    await page.mouse.move(points[0].x, points[0].y);
    await page.mouse.down();
    for (let k = 1; k < points.length; k++) {
      for (let i = 1; i <= 6; i++) await page.mouse.move(points[k - 1].x + ((points[k].x - points[k - 1].x) * i) / 6, points[k].y);
    }
    await page.mouse.up();
  }

  test("reparenting keeps the vertices no bone reaches (and their warning)", async () => {
    // Two squares, bones in the left one only: the right one's vertices are unreachable. The
    // reparent went through a document round trip, which lost them.
    const png = new PNG({ width: 128, height: 128 });
    for (let y = 40; y < 88; y++) {
      for (const x0 of [8, 72]) {
        for (let x = x0; x < x0 + 48; x++) png.data.set([200, 120, 60, 255], (y * 128 + x) * 4);
      }
    }
    await page.setInputFiles("#file", { name: "twoblobs.png", mimeType: "image/png", buffer: PNG.sync.write(png) });
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "twoblobs.png");
    await page.check("input[name=mode][value=bones]");
    await page.locator("#overlay").scrollIntoViewIfNeeded();
    await dragImage(page, [20, 64], [44, 64], 4);
    await dragImage(page, [32, 56], [32, 44], 4);
    const read = () => get(() => ({ parents: globalThis.editor.state.skeleton.bones.map((b) => b.parent ?? null), unreachable: globalThis.editor.state.weights?.unreachable?.length ?? 0, warning: document.getElementById("warnings").textContent }));
    const before = await read();
    assert.equal(before.parents.length, 2, JSON.stringify(before));
    assert.ok(before.unreachable > 0, JSON.stringify(before));
    const child = before.parents[1] === null ? 0 : 1;
    await page.click(`button[data-bone=${await get((i) => globalThis.editor.state.skeleton.bones[i].name, child)}]`);
    await page.selectOption("#bone-parent", "");
    const after = await read();
    assert.deepEqual(after.parents, [null, null]);
    assert.equal(after.unreachable, before.unreachable);
    assert.match(after.warning, /reached by no bone/);
  });

  test("a layer added while another sprite opens is not added to that sprite", async () => {
    // Add layer read its file, then added it to whatever rig was current by then.
    await get(() => {
      const read = Blob.prototype.arrayBuffer;
      globalThis.releaseLayer = null;
      Blob.prototype.arrayBuffer = function () {
        if (this.name !== "cat.png") return read.call(this);
        return new Promise((done) => (globalThis.releaseLayer = () => done(read.call(this))));
      };
    });
    await page.setInputFiles("#add-layer", `${root}tests/fixtures/cat.png`);
    await page.waitForFunction(() => globalThis.releaseLayer !== null);
    await page.setInputFiles("#file", `${root}tests/fixtures/crab.png`);
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "crab.png");
    await get(() => globalThis.releaseLayer());
    await page.waitForTimeout(500);
    assert.equal(await get(() => globalThis.editor.state.layers.length), 1);
    assert.equal(await get(() => globalThis.editor.state.error?.message ?? null), null);
    // Without a load between, the layer is added.
    await get(() => (globalThis.releaseLayer = null));
    await page.setInputFiles("#add-layer", `${root}tests/fixtures/cat.png`);
    await page.waitForFunction(() => globalThis.releaseLayer !== null);
    await get(() => globalThis.releaseLayer());
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2);
  });

  test("a lock given back by undo is given once: unlocked since, a redo and undo leave it unlocked", async () => {
    await page.click("button[data-bone=arm]");
    await page.check("#brush-lock");
    await click("delete-bone");
    await click("undo");
    assert.deepEqual(await locked(), ["arm"], "undo gives the deleted bone's lock back");
    await page.click("button[data-bone=arm]");
    await page.uncheck("#brush-lock");
    assert.deepEqual(await locked(), []);
    await click("redo");
    await click("undo");
    assert.deepEqual(await locked(), [], "the user's unlock stays");
  });

  test("a slider drag that ends where it began is its own undo step, not merged with the next drag", async () => {
    // Paint, so that a drag out and back (no change event) still changes the document: the
    // remesh drops the painted weights.
    await paintLegOnBody(page);
    const painted = await save();
    await dragSlider("threshold", [128, 170, 128]);
    await page.waitForFunction(() => globalThis.editor.state.progress === null);
    const unpainted = await save();
    assert.notEqual(unpainted, painted);
    await dragSlider("threshold", [Number(await get(() => document.getElementById("threshold").value)), 150]);
    await page.waitForFunction(() => globalThis.editor.state.progress === null);
    await click("undo");
    assert.equal(await save(), unpainted, "one undo goes back to before the second drag only");
    await click("undo");
    assert.equal(await save(), painted);
  });

  test("Key pose at the end of a clip whose duration is no whole millisecond keys its end", async () => {
    const doc = JSON.parse(await save());
    doc.clips[0].duration = 2.0006;
    await page.setInputFiles("#open-rig", { name: "odd.rig.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(doc)) });
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "odd.rig.json");
    await click("play");
    await setSlider(page, "scrub", 1);
    await click("key");
    assert.equal(await get(() => globalThis.editor.state.error?.message ?? null), null);
    const clip = JSON.parse(await save()).clips[0];
    const times = Object.values(clip.bones).flatMap((t) => Object.values(t).flatMap((keys) => (Array.isArray(keys) ? keys.map((k) => k.time) : [])));
    assert.ok(times.includes(2.0006), `a key at the clip's end: ${times}`);
  });

  test("a control of the Layers panel keeps the focus while a clip's draw-order keys reorder the layers", async () => {
    await page.setInputFiles("#open-rig", { name: "layered.rig.json", mimeType: "application/json", buffer: Buffer.from(layeredRigJson()) });
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2 && globalThis.editor.state.playing);
    await page.focus("#layers li[data-layer='1'] select");
    await page.waitForTimeout(1300); // past the key at 1 s
    assert.equal(await get(() => document.activeElement?.tagName), "SELECT");
    // Once the focus leaves, the panel catches up with the order drawn.
    await get(() => document.activeElement.blur());
    await page.waitForFunction(() => {
      const shown = [...document.querySelectorAll("#layers li[data-layer]")].map((li) => Number(li.dataset.layer));
      const drawn = globalThis.editor.getDrawn();
      return shown.length === 2 && shown.join() === [...drawn].reverse().join();
    }, null, { timeout: 5000 });
  });
});

test("a sprite opened while the page starts is kept: the sample loading meanwhile does not replace it", async () => {
  const { server, url } = await startEditorServer({ port: 0 });
  const browser = await chromium.launch({ executablePath: chromiumPath, args: ["--no-sandbox", "--disable-gpu"] });
  try {
    const page = await (await browser.newContext({ viewport: { width: 1100, height: 700 } })).newPage();
    let release;
    const held = new Promise((r) => (release = r));
    let asked = false;
    await page.route("**/assets/t-rex.png", async (route) => {
      asked = true;
      await held;
      await route.continue();
    });
    await page.goto(url);
    for (let i = 0; i < 300 && !asked; i++) await new Promise((r) => setTimeout(r, 50));
    assert.ok(asked, "the sample was fetched");
    // The file is asked for after the page's start, so it is the newest load whatever
    // finishes first; the sample is let through right after.
    await page.setInputFiles("#file", `${root}tests/fixtures/cat.png`);
    release();
    await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "cat.png", null, { timeout: 20_000 });
    await page.waitForTimeout(500);
    assert.equal(await page.evaluate(() => globalThis.editor.state.sprite?.name), "cat.png");
  } finally {
    await browser.close();
    await server.close();
  }
});
