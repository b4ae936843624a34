// The editor's "Suggest bones" button (issue 10) in headless Chromium: on the default sprite
// it replaces the skeleton by the suggestion (one undoable edit), and a suggested bone can be
// posed, which changes the pixels drawn.
import assert from "node:assert/strict";
import { mkdirSync } from "node:fs";
import { after, before, describe, test } from "node:test";
import { openEditor } from "./editor-page.js";
import { root } from "../js/helpers/fixtures.js";

describe("Suggest bones in the editor", () => {
  let editor;
  let page;

  before(async () => {
    editor = await openEditor();
    page = editor.page;
  });

  after(async () => {
    await editor?.close();
  });

  /** The WebGL canvas's pixels, copied through a 2D canvas. */
  const pixels = () =>
    page.evaluate(() => {
      const gl = document.getElementById("gl");
      const copy = new OffscreenCanvas(gl.width, gl.height);
      const ctx = copy.getContext("2d");
      ctx.drawImage(gl, 0, 0);
      return Array.from(ctx.getImageData(0, 0, gl.width, gl.height).data);
    });

  test("the button replaces the sample skeleton by the suggestion, undoably", async () => {
    const { count, expected } = await page.evaluate(() => {
      const { state } = globalThis.editor;
      // An independent rig from the same pixels gives the expected suggestion.
      const s = state.sprite;
      const fresh = globalThis.spriteRig.Rig.fromRgba(s.rgba, s.width, s.height, state.meshOptions);
      const expected = fresh.suggestSkeleton();
      fresh.free();
      return { count: state.skeleton.bones.length, expected };
    });
    assert.equal(count, 8, "the sample t-rex skeleton");
    assert.notEqual(expected.bones.length, count);
    await page.click("#suggest-bones");
    const after = await page.evaluate(() => {
      const { state } = globalThis.editor;
      return { skeleton: state.skeleton, playing: state.playing, error: state.error?.message ?? null, listed: document.querySelectorAll("#bones li").length, unreachable: state.weights.unreachable.length };
    });
    assert.equal(after.error, null);
    assert.deepEqual(after.skeleton, expected);
    assert.equal(after.listed, expected.bones.length, "the bones panel lists the suggestion");
    assert.equal(after.unreachable, 0, "re-weighted: every vertex reached");
    assert.equal(after.playing, false);
    // The sample clips no longer key bones that are gone.
    const keyed = await page.evaluate(() => globalThis.editor.state.rig.toJSON().clips.flatMap((c) => Object.keys(c.bones ?? {})));
    const names = new Set(expected.bones.map((b) => b.name));
    assert.ok(keyed.every((n) => names.has(n)), keyed.join(","));
    // One undo gives the sample skeleton back; redo the suggestion.
    await page.click("#undo");
    assert.equal(await page.evaluate(() => globalThis.editor.state.skeleton.bones.length), 8);
    await page.click("#redo");
    assert.deepEqual(await page.evaluate(() => globalThis.editor.state.skeleton), expected);
  });

  test("dragging a suggested bone in pose mode rotates it and changes the pixels", async () => {
    await page.check("input[name=mode][value=pose]");
    await page.click("#reset-pose");
    await page.waitForTimeout(100);
    const before = await pixels();
    // The longest suggested bone, grabbed near its tail and turned 30 degrees about its head.
    const { name, from, to } = await page.evaluate(() => {
      const { state, view, getBones } = globalThis.editor;
      const bones = getBones();
      let best = -1;
      let length = 0;
      state.skeleton.bones.forEach((b, i) => {
        const l = Math.hypot(bones[4 * i + 2] - bones[4 * i], bones[4 * i + 3] - bones[4 * i + 1]);
        if (b.name.includes("branch") && l > length) [best, length] = [i, l];
      });
      const v = view();
      const rect = document.getElementById("overlay").getBoundingClientRect();
      const css = (x, y) => [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
      const [hx, hy, tx, ty] = bones.slice(4 * best, 4 * best + 4);
      const mx = hx + (tx - hx) * 0.8;
      const my = hy + (ty - hy) * 0.8;
      const a = Math.PI / 6;
      const rx = hx + (mx - hx) * Math.cos(a) - (my - hy) * Math.sin(a);
      const ry = hy + (mx - hx) * Math.sin(a) + (my - hy) * Math.cos(a);
      return { name: state.skeleton.bones[best].name, from: css(mx, my), to: css(rx, ry) };
    });
    assert.match(name, /^branch\d+\.\d+$/);
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    await page.mouse.move((from[0] + to[0]) / 2, (from[1] + to[1]) / 2);
    await page.mouse.move(to[0], to[1]);
    await page.mouse.up();
    await page.waitForTimeout(150);
    const { selected, rotate } = await page.evaluate((n) => ({ selected: globalThis.editor.state.selected, rotate: globalThis.editor.state.pose.bones[n]?.rotate }), name);
    assert.equal(selected, name);
    // The pose tool reports the angle unwrapped when the drag crosses the -x axis (-330
    // is the same turn as 30), so compare modulo a full turn.
    const off = ((((rotate - 30) % 360) + 540) % 360) - 180;
    assert.ok(Math.abs(off) < 3, `${name} rotated ${rotate} degrees`);
    const after = await pixels();
    let changed = 0;
    for (let i = 0; i < before.length; i += 4) {
      if (Math.abs(before[i + 3] - after[i + 3]) > 32) changed++;
    }
    assert.ok(changed > 200, `only ${changed} pixels changed`);
    mkdirSync(`${root}test-results`, { recursive: true });
    await page.screenshot({ path: `${root}test-results/editor-autobones.png` });
  });

  test("no console errors or page errors", () => {
    assert.deepEqual(editor.errors, []);
  });
});
