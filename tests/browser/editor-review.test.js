// Editor regressions found in review, each in a fresh page (its own browser context, so
// no autosaved work and no undo history carries over from another test).
import assert from "node:assert/strict";
import { afterEach, beforeEach, describe, test } from "node:test";
import { PNG } from "pngjs";
import { dragImage, openEditor, pagePoint } from "./editor-page.js";
import { root } from "../js/helpers/fixtures.js";

/** A 64 × 64 PNG of an opaque disc (a sprite with no bones and no clips). */
function discPng() {
  const png = new PNG({ width: 64, height: 64 });
  for (let y = 0; y < 64; y++) {
    for (let x = 0; x < 64; x++) {
      const i = 4 * (64 * y + x);
      const inside = Math.hypot(x + 0.5 - 32, y + 0.5 - 32) < 26;
      png.data.set(inside ? [200, 80, 40, 255] : [0, 0, 0, 0], i);
    }
  }
  return PNG.sync.write(png);
}

describe("editor review regressions", () => {
  let editor;
  let page;
  const get = (fn, arg) => page.evaluate(fn, arg);
  const save = () => get(() => globalThis.editor.state.rig.save());
  const bone = (name) => get((n) => globalThis.editor.state.skeleton.bones.find((b) => b.name === n) ?? null, name);
  const error = () => get(() => globalThis.editor.state.error?.message ?? null);

  beforeEach(async () => {
    editor = await openEditor();
    page = editor.page;
    await page.click("#play"); // pause the sample clip
    await page.click("#reset-pose"); // and start from the rest pose (pausing keeps the clip's frame)
  });

  afterEach(async () => {
    const errors = editor?.errors ?? [];
    await editor?.close();
    assert.deepEqual(errors, []);
  });

  test("a click on a bone end without moving changes nothing and leaves no drag behind", async () => {
    await page.check("input[name=mode][value=bones]");
    const start = await save();
    const arm = await bone("arm");
    // Press and release 1.5 px off the arm's tail, without moving.
    const p = await pagePoint(page, arm.tail[0] + 1.5, arm.tail[1]);
    await page.mouse.move(p[0], p[1]);
    await page.mouse.down();
    await page.mouse.up();
    assert.ok((await save()) === start, "a click moved the bone end");
    // A bone drawn next, then its tail dragged: the drag moves it, as one undo step.
    await page.click("button[data-bone=arm]");
    await dragImage(page, [150, 60], [200, 40], 4);
    const drawn = await save();
    const name = await get(() => globalThis.editor.state.skeleton.bones.find((b) => b.parent === "arm")?.name);
    assert.ok(name, "no bone was drawn");
    await dragImage(page, [200, 40], [210, 60], 4);
    assert.deepEqual((await bone(name)).tail, [210, 60]);
    assert.equal(await error(), null);
    await page.click("#undo");
    assert.ok((await save()) === drawn, "undo did not take back exactly the drag");
    await page.click("#undo");
    assert.ok((await save()) === start, "undo did not give back the start");
  });

  test("deleting a posed bone, or undoing a rename while posed, keeps posing working", async () => {
    await dragImage(page, [42, 142], [40, 160], 4); // rotate the arm
    assert.ok(await get(() => globalThis.editor.state.pose.bones.arm));
    await page.click("button[data-bone=arm]");
    await page.click("#delete-bone");
    await page.waitForTimeout(100); // a few frames skin the pose
    assert.equal(await error(), null);
    assert.equal(await get(() => globalThis.editor.state.pose.bones.arm), undefined);
    await page.click("#undo");
    // A rename carries the bone's pose over; undoing it drops the renamed bone's pose.
    await dragImage(page, [42, 142], [40, 160], 4);
    await page.click("button[data-bone=arm]");
    await page.fill("#bone-name", "claw");
    await page.press("#bone-name", "Enter");
    assert.ok(await get(() => globalThis.editor.state.pose.bones.claw), "the rename dropped the bone's pose");
    assert.equal(await get(() => globalThis.editor.state.pose.bones.arm), undefined);
    await page.click("#undo");
    await page.waitForTimeout(100);
    assert.equal(await error(), null);
    assert.deepEqual(await get(() => Object.keys(globalThis.editor.state.pose.bones)), []);
    await dragImage(page, [228, 100], [240, 130], 4);
    await page.waitForTimeout(100);
    assert.equal(await error(), null);
    assert.equal(await get(() => Object.keys(globalThis.editor.state.pose.bones).length), 1);
  });

  test("deleting a bone or suggesting bones drops them from the layers limited to them, undoably", async () => {
    await page.setInputFiles("#add-layer", `${root}tests/fixtures/cat.png`);
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2, null, { timeout: 30_000 });
    const layerBones = () => get(() => globalThis.editor.state.layers[1].bones);
    // Limited to the arm alone: deleting the arm leaves the layer to all bones.
    await page.selectOption("#layers li[data-layer='1'] select", "arm");
    assert.deepEqual(await layerBones(), ["arm"]);
    await page.click("button[data-bone=arm]");
    await page.click("#delete-bone");
    assert.equal(await error(), null);
    assert.equal(await bone("arm"), null);
    assert.equal(await layerBones(), null);
    await page.click("#undo");
    assert.deepEqual(await layerBones(), ["arm"]);
    // Limited to the tail and below: deleting the tail's tip keeps the tail.
    await page.selectOption("#layers li[data-layer='1'] select", "tail");
    assert.deepEqual(await layerBones(), ["tail", "tail_tip"]);
    await page.click("button[data-bone=tail_tip]");
    await page.click("#delete-bone");
    assert.equal(await error(), null);
    assert.deepEqual(await layerBones(), ["tail"]);
    // Suggested bones replace every bone: the layer keeps those of its bones still there.
    const before = await save();
    await page.click("#suggest-bones");
    assert.equal(await error(), null);
    const names = await get(() => globalThis.editor.state.skeleton.bones.map((b) => b.name));
    assert.ok(names.length > 0 && !names.includes("arm"), names.join());
    const limited = await layerBones();
    assert.ok(limited === null || limited.every((b) => names.includes(b)), JSON.stringify(limited));
    await page.click("#undo");
    assert.ok((await save()) === before, "undo did not give back the skeleton before the suggestion");
  });

  test("edits and undo keep the selected clip while it exists", async () => {
    const shown = () => get(() => [globalThis.editor.state.clip, document.getElementById("clip").value]);
    await page.selectOption("#clip", "+ new clip");
    assert.deepEqual(await shown(), ["clip1", "clip1"]);
    await page.click("button[data-bone=arm]");
    await page.$eval("#bone-smoothness", (input) => {
      input.value = "20";
      input.dispatchEvent(new Event("change"));
    });
    assert.equal((await bone("arm")).smoothness, 20);
    assert.deepEqual(await shown(), ["clip1", "clip1"]);
    await page.selectOption("#weight-mode", "smoothed");
    assert.deepEqual(await shown(), ["clip1", "clip1"]);
    await page.click("#undo");
    await page.click("#undo");
    assert.deepEqual(await shown(), ["clip1", "clip1"]);
    // Undoing the new clip itself: back to the first clip.
    await page.click("#undo");
    assert.deepEqual(await shown(), ["idle", "idle"]);
  });

  test("a fresh sprite with no clips gets a clip from the clip list and keys a pose in it", async () => {
    await page.setInputFiles("#file", { name: "disc.png", mimeType: "image/png", buffer: discPng() });
    await page.waitForFunction(() => globalThis.editor.state.sprite.name === "disc.png");
    assert.deepEqual(await get(() => globalThis.editor.state.rig.clipNames), []);
    await page.check("input[name=mode][value=bones]");
    await dragImage(page, [20, 32], [44, 32], 4);
    const name = await get(() => globalThis.editor.state.skeleton.bones[0]?.name);
    assert.ok(name, "no bone was drawn");
    await page.check("input[name=mode][value=pose]");
    await dragImage(page, [44, 32], [44, 44], 4);
    assert.ok(await get((n) => globalThis.editor.state.pose.bones[n], name), "the bone was not posed");
    // "+ new clip" is not already chosen, so choosing it (here with the keyboard) is a change.
    assert.notEqual(await page.$eval("#clip", (s) => s.value), "+ new clip");
    await page.focus("#clip");
    await page.keyboard.press("ArrowDown");
    assert.equal(await get(() => globalThis.editor.state.clip), "clip1");
    await page.click("#key");
    const keys = await get((n) => globalThis.editor.state.rig.toJSON().clips.find((c) => c.name === "clip1").bones[n]?.rotate, name);
    assert.equal(keys?.length, 1, JSON.stringify(keys));
    assert.equal(await page.$eval("#play", (b) => b.disabled), false);
  });

  test("the skinning select shows the rig's skinning after undo, redo and a reload", async () => {
    const shown = () => get(() => [globalThis.editor.state.rig.skinning, document.getElementById("skinning").value]);
    await page.selectOption("#skinning", "dualComplex");
    assert.deepEqual(await shown(), ["dualComplex", "dualComplex"]);
    await page.click("#undo");
    assert.deepEqual(await shown(), ["linear", "linear"]);
    await page.click("#redo");
    assert.deepEqual(await shown(), ["dualComplex", "dualComplex"]);
    await page.waitForTimeout(600);
    await page.reload();
    await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
    assert.deepEqual(await shown(), ["dualComplex", "dualComplex"]);
  });

  test("undoing a weights mode change puts the mode back with the weights", async () => {
    const mode = () => get(() => [globalThis.editor.state.weightOptions.mode, document.getElementById("weight-mode").value]);
    const weights = () => get(() => Array.from(globalThis.editor.state.weights.values));
    const geodesic = await weights();
    await page.selectOption("#weight-mode", "smoothed");
    assert.deepEqual(await mode(), ["smoothed", "smoothed"]);
    assert.notDeepEqual(await weights(), geodesic);
    await page.click("#undo");
    assert.deepEqual(await weights(), geodesic);
    assert.deepEqual(await mode(), ["geodesic", "geodesic"]);
    await page.click("#redo");
    assert.deepEqual(await mode(), ["smoothed", "smoothed"]);
  });

  test("an edit right before a reload or hiding the page is autosaved", async () => {
    await page.click("button[data-bone=arm]");
    await page.click("#delete-bone");
    const deleted = await save();
    await page.reload();
    await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
    assert.ok((await save()) === deleted, "the reload lost the last edit");
    // Hidden (a tab switch, or a phone's app switch) before the save was due: written now.
    const stored = await get(async () => {
      document.querySelector("button[data-bone=neck]").click();
      document.getElementById("delete-bone").click();
      const json = globalThis.editor.state.rig.save();
      Object.defineProperty(document, "visibilityState", { value: "hidden", configurable: true });
      document.dispatchEvent(new Event("visibilitychange"));
      await new Promise((done) => setTimeout(done, 100));
      const db = await new Promise((done) => Object.assign(indexedDB.open("sprite-rig"), { onsuccess: (e) => done(e.target.result) }));
      const work = await new Promise((done) => Object.assign(db.transaction("autosave").objectStore("autosave").get("current"), { onsuccess: (e) => done(e.target.result) }));
      db.close();
      return work.json === json;
    });
    assert.ok(stored, "hiding the page did not write the pending save");
  });

  test("worker remeshes: a cancelled one puts the sliders back, and quick moves of two sliders both count", async () => {
    await get(() => (globalThis.editor.config.workerPixels = 0)); // every sprite through the worker
    const start = await save();
    const startOptions = await get(() => globalThis.editor.state.meshOptions);
    const slide = (id, value) =>
      get(
        ([id, value]) => {
          const input = document.getElementById(id);
          input.value = String(value);
          input.dispatchEvent(new Event("input", { bubbles: true }));
        },
        [id, value],
      );
    // A move, cancelled while the worker runs: the rig and the sliders stay as they were.
    await get(() => {
      const input = document.getElementById("threshold");
      input.value = "60";
      input.dispatchEvent(new Event("input", { bubbles: true }));
      document.getElementById("cancel").click(); // before the worker can answer
    });
    await page.waitForFunction(() => globalThis.editor.state.progress === null);
    assert.ok((await save()) === start, "a cancelled remesh changed the rig");
    assert.equal(await page.inputValue("#threshold"), String(startOptions.threshold));
    assert.equal(await page.inputValue("#threshold-value"), String(startOptions.threshold));
    // Two sliders moved one right after the other: the second job keeps the first's change.
    await slide("threshold", 60);
    await slide("tolerance", 2);
    await page.waitForFunction(() => globalThis.editor.state.progress === null && globalThis.editor.state.meshOptions.tolerance === 2);
    const options = await get(() => globalThis.editor.state.meshOptions);
    assert.equal(options.threshold, 60, "the threshold moved first was lost");
    assert.equal(await page.inputValue("#threshold"), "60");
    assert.equal(await error(), null);
  });

  test("Ctrl+Z while typing a bone name undoes the text, not the rig", async () => {
    await page.check("input[name=mode][value=bones]");
    await page.click("button[data-bone=arm]");
    await page.fill("#bone-name", "claw");
    await page.press("#bone-name", "Enter"); // one undo step
    const renamed = await save();
    assert.ok(await bone("claw"));
    await page.focus("#bone-name");
    await page.keyboard.type("xy");
    await page.keyboard.press("Control+z");
    assert.ok((await save()) === renamed, "Ctrl+Z in the name field undid the rename");
    assert.ok(await bone("claw"));
    // Outside a text field it is the rig's undo.
    await page.locator("#bone-name").blur();
    await page.evaluate(() => document.activeElement?.blur());
    await page.keyboard.press("Control+z");
    assert.ok(await bone("arm"), "Ctrl+Z outside a field did not undo the rename");
  });
});
