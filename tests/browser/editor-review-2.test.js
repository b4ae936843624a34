// Editor regressions from the second review (tenth session), each in a fresh page: each
// failed before its fix. The sample clip plays at the start (tests pause it as needed).
import assert from "node:assert/strict";
import { afterEach, beforeEach, describe, test } from "node:test";
import { PNG } from "pngjs";
import { dragImage, openEditor, paintLegOnBody, setSlider } from "./editor-page.js";
import { root } from "../js/helpers/fixtures.js";

const FIX = `${root}tests/fixtures/`;
/** A 64 x 64 PNG of an opaque disc. */
function discPng() {
  const png = new PNG({ width: 64, height: 64 });
  for (let y = 0; y < 64; y++) for (let x = 0; x < 64; x++) png.data.set(Math.hypot(x + 0.5 - 32, y + 0.5 - 32) < 26 ? [200, 80, 40, 255] : [0, 0, 0, 0], 4 * (64 * y + x));
  return PNG.sync.write(png);
}

describe("editor review regressions, second round", () => {
  let editor;
  let page;
  const get = (fn, arg) => page.evaluate(fn, arg);
  const save = () => get(() => globalThis.editor.state.rig.save());
  const slide = (id, value, type = "input") => setSlider(page, id, value, type);
  const layer0Weights = () => get(() => Array.from(globalThis.editor.state.rig.weights(0).values));

  beforeEach(async () => {
    editor = await openEditor({ acceptDownloads: true });
    page = editor.page;
  });
  afterEach(async () => {
    const errors = editor?.errors ?? [];
    await editor?.close();
    assert.deepEqual(errors, []);
  });

  test("pausing keeps the clip's frame at the playhead on screen", async () => {
    await page.waitForTimeout(700);
    await page.click("#play");
    await page.waitForTimeout(100);
    const { diff, time } = await get(() => {
      const { state, getBones } = globalThis.editor;
      const atPlayhead = state.rig.poseBones(state.rig.sampleClip(state.clip, state.time));
      const shown = getBones();
      return { time: document.getElementById("time").value, diff: Math.max(...Array.from(atPlayhead, (v, i) => Math.abs(v - shown[i]))) };
    });
    assert.ok(diff < 0.01, `paused at ${time}, but the bones shown are up to ${diff.toFixed(2)} px from the clip's pose there`);
  });

  test("a reload keeps the mesh sliders of the rig's last meshing", async () => {
    await page.click("#play");
    await slide("threshold", 60);
    assert.equal((await get(() => globalThis.editor.state.rig.toJSON().options.mesh.threshold)), 60);
    await page.waitForTimeout(600);
    await page.reload();
    await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
    const doc = await get(() => globalThis.editor.state.rig.toJSON().options.mesh.threshold);
    const shown = await page.inputValue("#threshold");
    const st = await get(() => globalThis.editor.state.meshOptions.threshold);
    assert.deepEqual([shown, st], [String(doc), doc], `document meshed at threshold ${doc}; slider shows ${shown}, state.meshOptions ${st}`);
    // And moving another slider keeps the rig's threshold.
    await slide("tolerance", 2);
    assert.equal(await get(() => globalThis.editor.state.rig.toJSON().options.mesh.threshold), 60, "moving Tolerance silently re-thresholded the rig");
  });

  test("renaming a bone keeps painted weights", async () => {
    await page.click("#play");
    await paintLegOnBody(page, { stay: true });
    const painted = await layer0Weights();
    await page.click("button[data-bone=arm]");
    await page.fill("#bone-name", "claw");
    await page.press("#bone-name", "Enter");
    assert.ok(await get(() => globalThis.editor.state.skeleton.bones.some((b) => b.name === "claw")));
    const after = await layer0Weights();
    const changed = after.filter((v, i) => Math.abs(v - painted[i]) > 1e-6).length;
    assert.equal(changed, 0, `a rename re-weighted the rig: ${changed} painted weight values changed`);
  });

  test("adding a layer keeps layer 0's painted weights", async () => {
    await page.click("#play");
    await paintLegOnBody(page, { stay: true });
    const painted = await layer0Weights();
    await page.setInputFiles("#add-layer", `${FIX}cat.png`);
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2, null, { timeout: 30_000 });
    const after = await layer0Weights();
    const changed = after.filter((v, i) => Math.abs(v - painted[i]) > 1e-6).length;
    assert.equal(changed, 0, `adding a layer re-weighted layer 0: ${changed} painted weight values changed`);
  });

  test("Ctrl+Z with the smoothness slider focused: the slider shows the rig's smoothness", async () => {
    await page.click("#play");
    await page.click("button[data-bone=arm]");
    const box = await page.locator("#bone-smoothness").boundingBox();
    await page.mouse.click(box.x + box.width * 0.9, box.y + box.height / 2); // user drags/clicks the slider: focus stays there
    const set = await get(() => globalThis.editor.state.skeleton.bones.find((b) => b.name === "arm").smoothness);
    assert.ok(set > 40, `smoothness ${set}`);
    await page.keyboard.press("Control+z");
    const rig = await get(() => globalThis.editor.state.skeleton.bones.find((b) => b.name === "arm").smoothness);
    assert.equal(rig, 8, "undo did not undo the smoothness");
    assert.deepEqual([await page.inputValue("#bone-smoothness"), await get(() => document.getElementById("bone-smoothness-value").value)], ["8", "8 px"]);
  });

  test("dragging a bone while the clip plays starts from the angle shown", async () => {
    await page.waitForFunction(() => {
      const d = 2, t = globalThis.editor.state.time % d;
      return t > 0.8 && t < 1.1; // the arm near 25 degrees
    });
    const { from, to, shown } = await get(() => {
      const { state, view, getBones } = globalThis.editor;
      const i = state.skeleton.bones.findIndex((b) => b.name === "arm");
      const [hx, hy, tx, ty] = getBones().slice(4 * i, 4 * i + 4);
      const v = view();
      const rect = document.getElementById("overlay").getBoundingClientRect();
      const css = (x, y) => [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
      // Press at 80% of the arm, move further out along it: no turn at all.
      return { from: css(hx + (tx - hx) * 0.8, hy + (ty - hy) * 0.8), to: css(hx + (tx - hx) * 0.95, hy + (ty - hy) * 0.95), shown: state.rig.sampleClip(state.clip, state.time).bones.arm.rotate };
    });
    await page.mouse.move(...from);
    await page.mouse.down();
    await page.mouse.move(...to);
    await page.mouse.up();
    const rotate = await get(() => globalThis.editor.state.pose.bones.arm.rotate);
    assert.ok(Math.abs(rotate - shown) < 3, `the arm showed ${shown.toFixed(1)}°, a drag without turning left it at ${rotate.toFixed(1)}°`);
  });
  test("the weight brush paints what is under it on screen while the rig is posed", async () => {
    await page.click("#play");
    await page.click("#reset-pose");
    // Pose mode: drag the tail bone a quarter turn about its head (the tail then hangs down).
    const path = await get(() => {
      const { state, view, getBones } = globalThis.editor;
      const i = state.skeleton.bones.findIndex((b) => b.name === "tail");
      const [hx, hy, tx, ty] = getBones().slice(4 * i, 4 * i + 4);
      const v = view(), rect = document.getElementById("overlay").getBoundingClientRect();
      const css = (x, y) => [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
      const [mx, my] = [hx + (tx - hx) * 0.8, hy + (ty - hy) * 0.8];
      return Array.from({ length: 9 }, (_, s) => { const a = (s / 8) * Math.PI / 2; return css(hx + (mx - hx) * Math.cos(a) - (my - hy) * Math.sin(a), hy + (mx - hx) * Math.sin(a) + (my - hy) * Math.cos(a)); });
    });
    await page.mouse.move(...path[0]);
    await page.mouse.down();
    for (const p of path.slice(1)) await page.mouse.move(...p);
    await page.mouse.up();
    const turned = await get(() => globalThis.editor.state.pose.bones.tail.rotate);
    assert.ok(Math.abs(turned - 90) < 5, `tail turned ${turned}`);
    await page.check("input[name=mode][value=weights]");
    await page.click("button[data-bone=leg_l]");
    await page.selectOption("#brush-op", "set");
    await slide("brush-strength", 1);
    await slide("brush-radius", 10);
    await page.waitForTimeout(100);
    const rest = await get(() => Array.from(globalThis.editor.state.mesh.positions));
    const posed = await get(() => Array.from(globalThis.editor.getPositions()));
    const before = await layer0Weights();
    // Paint where the posed tail is drawn: 40 px along the turned tail from its head.
    const [bx, by] = await get(() => {
      const b = globalThis.editor.getBones(), i = globalThis.editor.state.skeleton.bones.findIndex((x) => x.name === "tail");
      const [hx, hy, tx, ty] = b.slice(4 * i, 4 * i + 4), l = Math.hypot(tx - hx, ty - hy);
      return [hx + ((tx - hx) / l) * 30 + ((ty - hy) / l) * 6, hy + ((ty - hy) / l) * 30 - ((tx - hx) / l) * 6];
    });
    await dragImage(page, [bx, by], [bx + 1, by], 2);
    const after = await layer0Weights();
    const k = 4, n = rest.length / 2;
    let underBrushOnScreen = 0, underBrushAtRest = 0;
    for (let v = 0; v < n; v++) {
      if (!after.slice(v * k, v * k + k).some((w, j) => Math.abs(w - before[v * k + j]) > 1e-6)) continue;
      if (Math.hypot(posed[2 * v] - bx, posed[2 * v + 1] - by) <= 11) underBrushOnScreen++;
      if (Math.hypot(rest[2 * v] - bx, rest[2 * v + 1] - by) <= 11) underBrushAtRest++;
    }
    assert.equal(await get(() => globalThis.editor.state.selected), "leg_l");
    assert.ok(underBrushOnScreen > 0 && underBrushAtRest <= underBrushOnScreen, `painted ${underBrushOnScreen} vertices drawn under the brush, ${underBrushAtRest} that are under it only at rest`);
  });

  test("a layer image added again under the same name shows the new picture", async () => {
    await page.click("#play");
    const spy = () => get(() => {
      const r = globalThis.editor.renderer;
      globalThis.textures = {};
      const set = r.setImage.bind(r);
      r.setImage = (source, i = 0) => { globalThis.textures[i] = [source.width, source.height]; set(source, i); };
    });
    await page.setInputFiles("#add-layer", `${FIX}cat.png`);
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2, null, { timeout: 30_000 });
    await page.click("#undo");
    await spy();
    // Another picture, also called cat.png (e.g. the file edited and added again).
    await page.setInputFiles("#add-layer", { name: "cat.png", mimeType: "image/png", buffer: discPng() });
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2, null, { timeout: 30_000 });
    await page.waitForTimeout(300);
    const image = await get(() => { const i = globalThis.editor.state.rig.toJSON().images.find((x) => x.name === "cat.png"); return [i.width, i.height]; });
    assert.deepEqual(await get(() => globalThis.textures[1]), image, "layer 1 is drawn with the old cat.png bitmap");
  });

  test("undoing a rename keeps the bone's brush lock", async () => {
    await page.click("#play");
    await page.click("button[data-bone=arm]");
    await page.check("#brush-lock");
    assert.deepEqual(await get(() => globalThis.editor.state.locked), ["arm"]);
    await page.fill("#bone-name", "claw");
    await page.press("#bone-name", "Enter");
    assert.deepEqual(await get(() => globalThis.editor.state.locked), ["claw"]);
    await page.click("#undo");
    await page.click("button[data-bone=arm]");
    assert.equal(await page.isChecked("#brush-lock"), true, `after undo the arm is no longer locked (locked: ${JSON.stringify(await get(() => globalThis.editor.state.locked))})`);
  });
  test("Undo after a Key pose that keyed nothing undoes the last real edit", async () => {
    await page.click("#play");
    await page.click("button[data-bone=arm]");
    await page.click("#delete-bone");
    await page.click("#reset-pose");
    await page.keyboard.press("k"); // nothing posed: the clip stays as it is
    await page.click("#undo");
    assert.ok(await get(() => globalThis.editor.state.skeleton.bones.some((b) => b.name === "arm")), "Undo did nothing: the empty key was an undo step");
  });
});

describe("editor review regressions, eleventh session", () => {
  let editor;
  let page;
  beforeEach(async () => {
    editor = await openEditor();
    page = editor.page;
  });
  afterEach(async () => {
    const errors = editor?.errors ?? [];
    await editor?.close();
    assert.deepEqual(errors, []);
  });

  test("a clip's draw-order keys reorder the layers on the stage at the playhead", async () => {
    // Before: the stage always drew the rig's own order; draw-order keys only reached the
    // Spine export.
    await page.setInputFiles("#add-layer", `${FIX}cat.png`);
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2, null, { timeout: 30_000 });
    const drawnAt = (time, mode = "pose") =>
      page.evaluate(
        async ([time, mode]) => {
          const { state, getDrawn } = globalThis.editor;
          state.playing = false;
          state.mode = mode;
          state.clip = "swap";
          state.time = time;
          await new Promise((resolve) => setTimeout(resolve, 150));
          return getDrawn();
        },
        [time, mode],
      );
    await page.evaluate(() => globalThis.editor.state.rig.setClip({ name: "swap", duration: 1, drawOrder: [{ time: 0.5, order: ["cat.png", "sprite"] }] }));
    assert.deepEqual(await drawnAt(0.25), [0, 1]);
    assert.deepEqual(await drawnAt(0.75), [1, 0]);
    assert.deepEqual(await drawnAt(1.75), [1, 0]);
    // The setup pose (weights mode) keeps the rig's own order.
    assert.deepEqual(await drawnAt(0.75, "weights"), [0, 1]);
  });
});
