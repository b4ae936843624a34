// The editor under fixed-seed random use: buttons, sliders, selects, check boxes, mode
// switches, drags and clicks on the stage in every mode, the bone name field, undo/redo and
// the keyboard shortcuts, in random order. No console error or page error may appear, and
// at the end the rig must still save a document that loads, with weights that sum to 1.
import assert from "node:assert/strict";
import { after, before, test } from "node:test";
import { dragImage, openEditor, pagePoint } from "./editor-page.js";
import { Rig } from "../../js/node.js";

let editor;
before(async () => {
  editor = await openEditor();
});
after(async () => {
  await editor?.close();
});

test("random use of the editor raises no error and leaves a valid rig", async () => {
  const { page, errors } = editor;
  let s = Number(process.env.SPRITE_RIG_MONKEY_SEED ?? 0x2026_1214);
  const below = (n) => {
    s = (Math.imul(s, 1103515245) + 12345) >>> 0;
    return (s >>> 8) % n;
  };
  const pick = (a) => a[below(a.length)];
  // The t-rex is 256 px; points a little outside it too.
  const point = () => [below(300) - 20, below(300) - 20];
  const buttons = ["#undo", "#redo", "#play", "#reset-pose", "#key", "#delete-bone", "#suggest-bones"];
  const ranges = ["#threshold", "#tolerance", "#min-angle", "#spacing", "#bone-smoothness", "#brush-radius", "#brush-strength", "#scrub"];
  const selects = ["#skinning", "#interpolation", "#weight-mode", "#heat-view", "#brush-op", "#bone-parent", "#clip"];
  const checks = ["#wireframe", "#brush-lock"];
  const keys = ["Delete", "Backspace", "Control+z", "Control+Shift+Z", " ", "Escape", "1", "2", "3", "ArrowLeft", "ArrowRight"];
  const done = [];
  const start = await page.evaluate(() => globalThis.editor.state.rig.save());

  const steps = Number(process.env.SPRITE_RIG_MONKEY_STEPS ?? 100);
  for (let step = 0; step < steps; step++) {
    const kind = below(9);
    if (kind === 0) {
      const sel = pick(buttons);
      done.push(`click ${sel}`);
      if (await page.$eval(sel, (b) => !b.disabled && b.offsetParent !== null).catch(() => false)) await page.click(sel);
    } else if (kind === 1) {
      const sel = pick(ranges);
      const fraction = below(101) / 100;
      done.push(`range ${sel} ${fraction}`);
      await page.$eval(sel, (input, f) => {
        const [min, max, stepSize] = [Number(input.min), Number(input.max), Number(input.step) || 1];
        input.value = String(min + Math.round(((max - min) * f) / stepSize) * stepSize);
        input.dispatchEvent(new Event("input", { bubbles: true }));
        input.dispatchEvent(new Event("change", { bubbles: true }));
      }, fraction);
    } else if (kind === 2) {
      const sel = pick(selects);
      const i = below(8);
      done.push(`select ${sel} ${i}`);
      await page.$eval(sel, (select, i) => {
        if (select.options.length === 0) return;
        select.selectedIndex = i % select.options.length;
        select.dispatchEvent(new Event("change", { bubbles: true }));
      }, i);
    } else if (kind === 3) {
      const sel = pick(checks);
      done.push(`toggle ${sel}`);
      await page.$eval(sel, (box) => {
        box.checked = !box.checked;
        box.dispatchEvent(new Event("change", { bubbles: true }));
      });
    } else if (kind === 4) {
      const mode = pick(["pose", "bones", "weights"]);
      done.push(`mode ${mode}`);
      await page.check(`input[name=mode][value=${mode}]`);
    } else if (kind === 5 || kind === 6) {
      const [from, to] = [point(), point()];
      done.push(`drag ${from} -> ${to}`);
      await dragImage(page, from, to, 1 + below(4));
    } else if (kind === 7) {
      const [x, y] = await pagePoint(page, ...point());
      done.push(`click stage ${x},${y}`);
      await page.mouse.click(x, y);
    } else {
      const key = pick(keys);
      done.push(`key ${key}`);
      if (below(3) === 0 && (await page.$eval("#bone-name", (i) => i.offsetParent !== null && !i.disabled).catch(() => false))) {
        await page.fill("#bone-name", pick(["", "tail", "new bone", "x".repeat(64), "ü"]));
        await page.$eval("#bone-name", (i) => i.dispatchEvent(new Event("change", { bubbles: true })));
      } else {
        await page.keyboard.press(key);
      }
    }
    await page.waitForTimeout(below(3) === 0 ? 120 : 20);
    assert.deepEqual(errors, [], `after: ${done.slice(-5).join("; ")}`);
  }

  // Let running work finish, then check what the page holds.
  await page.waitForTimeout(1500);
  assert.deepEqual(errors, [], `after: ${done.slice(-5).join("; ")}`);
  const saved = await page.evaluate(() => globalThis.editor.state.rig.save());
  assert.notEqual(saved, start, "the random use changed the rig");
  const rig = Rig.fromJSON(saved);
  console.log(`monkey: ${rig.skeleton().bones.length} bones, ${rig.layerCount} layers, weights ${rig.weights() ? "yes" : "no"}, ${done.length} actions`);
  assert.equal(rig.save(), saved, "the editor's rig saves a document that loads back the same");
  for (let layer = 0; layer < rig.layerCount; layer++) {
    const w = rig.weights(layer);
    if (!w) continue;
    for (let v = 0; v < w.values.length; v += w.influences) {
      const sum = w.values.subarray(v, v + w.influences).reduce((a, b) => a + b, 0);
      assert.ok(sum === 0 || Math.abs(sum - 1) < 1e-4, `layer ${layer} vertex ${v / w.influences} sums to ${sum}`);
    }
  }
  rig.free();
});
