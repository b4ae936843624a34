// Editor regressions from the third review, one test per finding: each failed before its
// fix. The tests share one page (one browser and server for the file); before each, the
// autosave is dropped and the page reloaded, so each starts from the sample rig with no
// undo history, locks or settings carried over, and the sample clip paused at rest.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { after, afterEach, before, beforeEach, describe, test } from "node:test";
import { PNG } from "pngjs";
import { root } from "../js/helpers/fixtures.js";
import { dragImage, layeredRigJson, openEditor, paintLegOnBody, setSlider } from "./editor-page.js";

const FIX = `${root}tests/fixtures/`;

/** An n × n PNG of a wavy opaque blob: over 1 << 20 pixels, the editor meshes it in the worker. */
function bigPng(n, k = 7) {
  const png = new PNG({ width: n, height: n });
  const c = n / 2;
  for (let y = 0; y < n; y++) {
    for (let x = 0; x < n; x++) {
      const a = Math.atan2(y - c, x - c);
      const r = c * (0.8 + 0.1 * Math.sin(k * a) + 0.05 * Math.sin(23 * a));
      png.data.set(Math.hypot(x - c, y - c) < r ? [200, 80, 40, 255] : [0, 0, 0, 0], 4 * (n * y + x));
    }
  }
  return PNG.sync.write(png);
}

describe("editor review regressions, third round", () => {
  let editor;
  let page;
  const get = (fn, arg) => page.evaluate(fn, arg);
  const save = () => get(() => globalThis.editor.state.rig.save());
  const spriteName = () => get(() => globalThis.editor.state.sprite?.name);
  const error = () => get(() => globalThis.editor.state.error?.message ?? null);
  const click = (id) => get((id) => document.getElementById(id).click(), id); // no scrolling
  const slide = (id, value, type = "input") => setSlider(page, id, value, type);
  const idle = () => page.waitForFunction(() => globalThis.editor.state.progress === null, null, { timeout: 60_000 });
  const layerWeights = (i) => get((i) => Array.from(globalThis.editor.state.rig.weights(i).values), i);
  const changed = (a, b) => a.filter((v, i) => Math.abs(v - b[i]) > 1e-6).length;
  /** How far (px) rotating `bone` by 90° moves layer `layer`'s vertices. */
  const moves = (bone, layer) =>
    get(([bone, layer]) => {
      const { rig } = globalThis.editor.state;
      const rest = rig.skin({ bones: {} }, layer);
      const posed = rig.skin({ bones: { [bone]: { rotate: 90 } } }, layer);
      return rest.reduce((m, v, i) => Math.max(m, Math.abs(v - posed[i])), 0);
    }, [bone, layer]);
  async function addCatLayer() {
    await page.setInputFiles("#add-layer", `${FIX}cat.png`);
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2, null, { timeout: 30_000 });
  }
  /** Draws a bone in bones mode (chained from the selected bone) and returns its name. */
  async function drawBone(from, to) {
    await page.check("input[name=mode][value=bones]");
    await page.locator("#overlay").scrollIntoViewIfNeeded();
    await dragImage(page, from, to, 4);
    return get(() => globalThis.editor.state.selected);
  }

  before(async () => {
    editor = await openEditor();
    page = editor.page;
  });
  after(async () => {
    await editor?.close();
  });
  beforeEach(async () => {
    // The delete waits for the page's connection to close, after the reload's pagehide has
    // flushed a pending save: the reload then finds no work and opens the sample.
    await get(() => {
      indexedDB.deleteDatabase("sprite-rig");
    });
    await page.reload();
    await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
    await click("play"); // pause the sample clip
    await click("reset-pose");
    editor.errors.length = 0;
  });
  afterEach(() => {
    assert.deepEqual(editor.errors, []);
  });

  test("an image pasted while typing in a text field stays out of the rig; pasted elsewhere, it opens", async () => {
    await page.click("button[data-bone=arm]");
    await click("delete-bone"); // some work
    await page.click("button[data-bone=tail]");
    await page.click("#bone-name");
    const b64 = readFileSync(`${FIX}cat.png`).toString("base64");
    // What Ctrl+V does with an image (and its text) on the clipboard, in `target`.
    const paste = (target) =>
      get(([b64, target]) => {
        const dt = new DataTransfer();
        dt.items.add(new File([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))], "image.png", { type: "image/png" }));
        dt.setData("text/plain", "claw");
        (target ? document.getElementById(target) : document.body).dispatchEvent(new ClipboardEvent("paste", { clipboardData: dt, bubbles: true, cancelable: true }));
      }, [b64, target]);
    await paste("bone-name");
    await page.waitForTimeout(500); // a load of the small image would be done by now
    const kept = await get(() => ({ sprite: globalThis.editor.state.sprite.name, bones: globalThis.editor.state.skeleton.bones.length, progress: globalThis.editor.state.progress }));
    assert.deepEqual(kept, { sprite: "t-rex.png", bones: 7, progress: null }, "a paste in the bone-name field replaced the rig");
    await click("undo");
    assert.equal(await get(() => globalThis.editor.state.skeleton.bones.length), 8, "the undo history did not survive the paste");
    // The same paste outside a text field opens the image (the event above was a real paste).
    await paste(null);
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "image.png", null, { timeout: 10_000 });
  });

  test("a sprite or rig opened while a large sprite meshes in the worker replaces it for good (the job is cancelled)", async () => {
    // The worker's answers are held until released: the large sprite's result then arrives
    // after the next file has opened, whatever the machine's speed.
    await get(() => {
      globalThis.held = [];
      globalThis.Worker = class extends Worker {
        set onmessage(handler) {
          super.onmessage = (event) => (event.data.done ? globalThis.held.push(() => handler(event)) : handler(event));
        }
      };
    });
    const release = () => get(() => globalThis.held.splice(0).forEach((answer) => answer()));
    const bigSprite = { name: "big.png", mimeType: "image/png", buffer: bigPng(1100) };
    for (const open of [
      () => page.setInputFiles("#file", `${FIX}crab.png`), // the user changes their mind
      async () => page.setInputFiles("#open-rig", { name: "crab.rig.json", mimeType: "application/json", buffer: Buffer.from(await save()) }),
    ]) {
      const name = await spriteName();
      await page.setInputFiles("#file", bigSprite);
      await page.waitForFunction(() => globalThis.held.length === 1, null, { timeout: 30_000 }); // meshed, not yet answered
      await open();
      await page.waitForFunction((name) => globalThis.editor.state.sprite?.name !== name, name);
      const opened = await spriteName();
      const over = await get(() => ({ progress: globalThis.editor.state.progress, cancel: document.getElementById("cancel").hidden }));
      assert.deepEqual(over, { progress: null, cancel: true }, `the large sprite's job still runs over ${opened}`);
      await release();
      await page.waitForTimeout(100);
      assert.equal(await spriteName(), opened, `the large sprite's result replaced ${opened}`);
    }
    assert.equal(await spriteName(), "crab.rig.json");
    assert.equal(await error(), null);
  });

  test("the mesh sliders wait while a large sprite loads: a move does not cancel the load", async () => {
    // Every sprite through the worker: a remesh of the rig on screen would be a worker job.
    await get(() => (globalThis.editor.config.workerPixels = 0));
    await page.setInputFiles("#file", `${FIX}crab.png`);
    // As soon as the load shows, move Tolerance (before the fix: its remesh cancelled the load).
    const moved = await get(
      () =>
        new Promise((resolve) => {
          const poll = () => {
            if (globalThis.editor.state.progress === null) return setTimeout(poll, 0);
            const input = document.getElementById("tolerance");
            const disabled = input.disabled;
            input.value = "2";
            input.dispatchEvent(new Event("input", { bubbles: true }));
            resolve({ disabled, title: input.title, value: input.value });
          };
          poll();
        }),
    );
    await idle();
    assert.deepEqual([await spriteName(), await error()], ["crab.png", null], "the slider move cancelled the load, and nothing said so");
    assert.deepEqual(moved, { disabled: true, title: "waits for crab.png to load", value: "1" }, "the slider took a move during the load");
    assert.deepEqual(await get(() => [document.getElementById("tolerance").disabled, globalThis.editor.state.meshOptions.tolerance]), [false, 1]);
  });

  test("one drag of a mesh slider is one undo step", async () => {
    await page.click("button[data-bone=arm]");
    await click("delete-bone");
    const deleted = await save();
    // A drag sends an input event per value, then a change on release.
    const drag = (values) =>
      get((values) => {
        const input = document.getElementById("threshold");
        for (const v of values) {
          input.value = String(v);
          input.dispatchEvent(new Event("input", { bubbles: true }));
        }
        input.dispatchEvent(new Event("change", { bubbles: true }));
      }, values);
    await drag([120, 100, 80]);
    const first = await save();
    await drag([90, 100]);
    assert.equal(await page.inputValue("#threshold"), "100");
    await click("undo");
    assert.ok((await save()) === first, "one undo did not take back exactly the second drag");
    assert.equal(await page.inputValue("#threshold"), "80");
    await click("undo");
    assert.ok((await save()) === deleted, "one undo did not take back exactly the first drag");
    assert.equal(await page.inputValue("#threshold"), "128");
    await click("undo");
    assert.ok(await get(() => globalThis.editor.state.skeleton.bones.some((b) => b.name === "arm")), "the third undo did not bring the arm back");
    // A drag that ends where it started is no step at all.
    await click("redo");
    await drag([110, 128]);
    await click("undo");
    assert.ok(await get(() => globalThis.editor.state.skeleton.bones.some((b) => b.name === "arm")), "a drag back to the start was an undo step");
  });

  test("changing a bone's parent keeps painted weights", async () => {
    await paintLegOnBody(page);
    const painted = await layerWeights(0);
    await page.click("button[data-bone=arm]");
    await page.selectOption("#bone-parent", "neck");
    assert.equal(await get(() => globalThis.editor.state.skeleton.bones.find((b) => b.name === "arm").parent), "neck");
    const n = changed(await layerWeights(0), painted);
    assert.equal(n, 0, `reparenting the arm re-weighted the rig: ${n} painted weight values reverted`);
    await click("undo");
    assert.equal(await get(() => globalThis.editor.state.skeleton.bones.find((b) => b.name === "arm").parent), "body");
  });

  test("choosing a layer's bones re-weights only that layer: layer 0's painted weights stay", async () => {
    await paintLegOnBody(page);
    const painted = await layerWeights(0);
    await addCatLayer();
    await page.selectOption("#layers li[data-layer='1'] select", "arm");
    assert.deepEqual(await get(() => globalThis.editor.state.layers[1].bones), ["arm"]);
    const n = changed(await layerWeights(0), painted);
    assert.equal(n, 0, `choosing layer 1's bones re-weighted layer 0: ${n} painted weight values reverted`);
    assert.ok((await moves("arm", 1)) > 1 && (await moves("tail", 1)) === 0, "layer 1 is not moved by the arm alone");
  });

  test("Key pose while the clip plays keys the pose on screen, and pauses there", async () => {
    await dragImage(page, [42, 142], [40, 160], 4); // rotate the arm (paused)
    await click("play");
    await page.waitForTimeout(600);
    const r = await get(() => {
      const s = globalThis.editor.state;
      const shown = s.rig.sampleClip(s.clip, s.time).bones.arm.rotate;
      const keysBefore = s.rig.toJSON().clips[0].bones.arm.rotate.map((k) => k.time);
      window.dispatchEvent(new KeyboardEvent("keydown", { key: "k", bubbles: true }));
      const added = s.rig.toJSON().clips[0].bones.arm.rotate.find((k) => !keysBefore.includes(k.time));
      return { shown, added, playing: s.playing, time: s.time, display: document.getElementById("time").value };
    });
    assert.ok(r.added && Math.abs(r.added.value - r.shown) < 1e-3, `K keyed arm ${JSON.stringify(r.added)} while the stage showed ${r.shown}°`);
    assert.equal(r.playing, false);
    assert.ok(Math.abs(r.added.time - r.time) < 1e-3 && r.display === `${r.time.toFixed(2)} s`, JSON.stringify(r));
  });

  test("clicking the key at the clip's end puts the playhead at 2.00 s, and Key pose edits that key", async () => {
    await page.click("button[data-time='2']");
    assert.deepEqual([await page.inputValue("#scrub"), await get(() => document.getElementById("time").value)], ["1", "2.00 s"]);
    await get(() => {
      globalThis.editor.state.pose = { bones: { arm: { rotate: 40 } } };
    });
    await page.click("#key");
    const keys = await get(() => globalThis.editor.state.rig.toJSON().clips[0].bones.arm.rotate.map((k) => [k.time, k.value]));
    assert.deepEqual(keys, [[0, 0], [1, 25], [2, 40]]);
    assert.equal(await get(() => document.getElementById("time").value), "2.00 s");
  });

  test("the Layers panel lists the layers as the stage draws them; a clip's draw-order keys turn up/down off in pose mode", async () => {
    await page.setInputFiles("#open-rig", { name: "layered.rig.json", mimeType: "application/json", buffer: Buffer.from(layeredRigJson()) });
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2);
    const read = () =>
      get(() => ({
        stage: globalThis.editor.getDrawn().reverse().map((i) => globalThis.editor.state.layers[i].name),
        panel: [...document.querySelectorAll("#layers li .name")].map((n) => n.textContent),
        off: [...document.querySelectorAll("#layers li button")].map((b) => b.disabled),
        title: document.querySelector("#layers li button[data-down]").title,
      }));
    // Playing, the panel follows the keys.
    for (const [from, to, front] of [[0.2, 0.8, ["sprite", "cat"]], [1.2, 1.8, ["cat", "sprite"]]]) {
      await page.waitForFunction(([from, to]) => globalThis.editor.state.time > from && globalThis.editor.state.time < to, [from, to]);
      const r = await read();
      assert.deepEqual([r.stage, r.panel], [front, front], JSON.stringify(r));
    }
    await click("play"); // pause
    await page.$eval("#scrub", (input) => {
      input.value = "0.25"; // 0.5 s: "cat" behind
      input.dispatchEvent(new Event("input"));
    });
    await page.waitForTimeout(100);
    const paused = await read();
    assert.deepEqual([paused.stage, paused.panel], [["sprite", "cat"], ["sprite", "cat"]]);
    assert.deepEqual(paused.off, [true, true, true, true], "up/down are on while the clip's draw-order keys decide the order");
    assert.match(paused.title, /draw-order keys decide/);
    const before = await save();
    await get(() => document.querySelector("#layers li[data-layer='1'] button[data-up]").click());
    assert.ok((await save()) === before, "a disabled up/down changed the rig");
    // The setup pose (bones mode) shows the layers' own order, and up/down edit it.
    await page.check("input[name=mode][value=bones]");
    await page.waitForTimeout(100);
    const own = await read();
    assert.deepEqual([own.stage, own.panel, own.off], [["cat", "sprite"], ["cat", "sprite"], [true, false, false, true]]);
    await page.click("#layers li[data-layer='1'] button[data-down]");
    await page.waitForTimeout(100);
    const moved = await read();
    assert.deepEqual([moved.stage, moved.panel], [["sprite", "cat"], ["sprite", "cat"]]);
  });

  test("a bone's weight lock goes with the bone: undo brings it back, a new bone of the same name is not locked", async () => {
    const first = await drawBone([150, 60], [200, 40]);
    await page.check("#brush-lock");
    const locked = () => get(() => globalThis.editor.state.locked);
    assert.deepEqual(await locked(), [first]);
    await click("delete-bone");
    assert.deepEqual(await locked(), [], "the deleted bone's lock stayed");
    await click("undo");
    assert.deepEqual(await locked(), [first], "undoing the delete did not bring the lock back");
    await click("redo");
    assert.deepEqual(await locked(), []);
    const second = await drawBone([150, 70], [190, 60]);
    assert.equal(second, first, "the new bone should reuse the name");
    assert.equal(await page.isChecked("#brush-lock"), false);
    await page.check("input[name=mode][value=weights]");
    await page.locator("#overlay").scrollIntoViewIfNeeded();
    await dragImage(page, [200, 200], [202, 200], 2); // paint the new bone
    assert.equal(await error(), null);
    // Opening a rig starts without locks.
    await page.click("button[data-bone=arm]");
    await page.check("#brush-lock");
    await page.setInputFiles("#open-rig", { name: "again.rig.json", mimeType: "application/json", buffer: Buffer.from(await save()) });
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "again.rig.json");
    assert.deepEqual(await locked(), []);
  });

  test("a layer limited to a bone and below follows the skeleton: a bone drawn below it, and a reparent out", async () => {
    await addCatLayer();
    await page.selectOption("#layers li[data-layer='1'] select", "tail");
    await page.check("input[name=mode][value=bones]");
    await page.click("button[data-bone=tail_tip]");
    const bone = await drawBone([200, 40], [240, 20]); // chained from tail_tip
    assert.deepEqual(await get(() => globalThis.editor.state.layers[1].bones), ["tail", "tail_tip", bone]);
    assert.equal(await page.$eval("#layers li[data-layer='1'] select", (s) => s.selectedOptions[0].textContent), "tail and below");
    assert.ok((await moves(bone, 1)) > 1, `rotating ${bone} (below tail_tip) does not move layer 1`);
    // Hung from the body instead: no longer below the tail. Only layer 1 is weighted again.
    const layer0 = await layerWeights(0);
    await page.selectOption("#bone-parent", "body");
    assert.deepEqual(await get(() => globalThis.editor.state.layers[1].bones), ["tail", "tail_tip"]);
    assert.equal(await moves(bone, 1), 0);
    assert.equal(changed(await layerWeights(0), layer0), 0, "the reparent re-weighted layer 0");
    await click("undo");
    assert.deepEqual(await get(() => globalThis.editor.state.layers[1].bones), ["tail", "tail_tip", bone]);
  });

  test("a worker remesh that changes nothing is no undo step, and Cancel stays up while one job replaces another", async () => {
    await get(() => (globalThis.editor.config.workerPixels = 0)); // the t-rex remeshed in the worker
    await slide("tolerance", 2);
    await page.waitForFunction(() => globalThis.editor.state.progress === null && globalThis.editor.state.meshOptions.tolerance === 2);
    const tol2 = await save();
    await get(() => {
      globalThis.cancelHidden = [];
      new MutationObserver(() => {
        const hidden = document.getElementById("cancel").hidden;
        if (globalThis.cancelHidden.at(-1) !== hidden) globalThis.cancelHidden.push(hidden);
      }).observe(document.getElementById("cancel"), { attributes: true, attributeFilter: ["hidden"] });
      // A quick move there and back: the second job replaces the first.
      for (const value of [3, 2]) {
        const input = document.getElementById("tolerance");
        input.value = String(value);
        input.dispatchEvent(new Event("input", { bubbles: true }));
      }
    });
    // No job for a while (a replaced job used to end the progress before the newer one).
    for (;;) {
      await idle();
      await page.waitForTimeout(700);
      if ((await get(() => globalThis.editor.state.progress)) === null) break;
    }
    const cancelHidden = await get(() => globalThis.cancelHidden);
    const same = (await save()) === tol2;
    await click("undo");
    const undone = await get(() => globalThis.editor.state.meshOptions.tolerance);
    assert.deepEqual({ same, undone, cancelHidden }, { same: true, undone: 1, cancelHidden: [false, true] });
  });

  test("Save rig of an opened dino.rig.json downloads dino.rig.json", async () => {
    await page.setInputFiles("#open-rig", { name: "dino.rig.json", mimeType: "application/json", buffer: Buffer.from(await save()) });
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "dino.rig.json");
    const names = await get(() => {
      const got = [];
      const click = HTMLAnchorElement.prototype.click;
      HTMLAnchorElement.prototype.click = function () {
        got.push(this.download);
      };
      document.getElementById("save-rig").click();
      HTMLAnchorElement.prototype.click = click;
      return got;
    });
    assert.deepEqual(names, ["dino.rig.json"]);
  });
});
