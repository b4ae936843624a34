// The editor page in headless Chromium (Debian's package, driven by playwright-core): it must
// load with no console error, show the default sprite with the same mask as native Rust, and
// throw coded errors for bad input without breaking the page.
import assert from "node:assert/strict";
import { mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { after, before, describe, test } from "node:test";
import { PNG } from "pngjs";
import { dragImage, openEditor } from "./editor-page.js";
import { Rig } from "../../js/node.js";
import { decodeWithPngjs, nativeMaskStats, pngBytes, root } from "../js/helpers/fixtures.js";

/** Weights mode, bone leg_l selected, brush "set to 1" at full strength, radius 20 px. */
async function setBrushOnLeftLeg(page) {
  await page.check("input[name=mode][value=weights]");
  await page.click("button[data-bone=leg_l]");
  await page.selectOption("#brush-op", "set");
  for (const [id, value] of [["#brush-strength", "1"], ["#brush-radius", "20"]]) {
    await page.$eval(id, (input, v) => {
      input.value = v;
      input.dispatchEvent(new Event("input"));
    }, value);
  }
}

describe("editor page in Chromium", () => {
  let editor;
  let page;

  before(async () => {
    editor = await openEditor();
    page = editor.page;
  });

  after(async () => {
    await editor?.close();
  });

  test("shows the default sprite with the mask native Rust computes", async () => {
    const expected = nativeMaskStats(128)["t-rex.png"];
    const shown = await page.$eval("#mask-info", (dl) => Number(dl.dataset.opaqueCount));
    assert.equal(shown, expected.opaqueCount);
    // The WebGL canvas really has the sprite drawn: count its non-transparent pixels.
    const painted = await page.evaluate(() => {
      const gl = document.getElementById("gl");
      const copy = new OffscreenCanvas(gl.width, gl.height);
      const ctx = copy.getContext("2d");
      ctx.drawImage(gl, 0, 0);
      const data = ctx.getImageData(0, 0, gl.width, gl.height).data;
      let n = 0;
      for (let i = 3; i < data.length; i += 4) if (data[i] > 0) n++;
      return n;
    });
    assert.ok(painted > 50_000, `only ${painted} canvas pixels painted`);
    // The mesh covers every opaque pixel.
    assert.equal(await page.$eval("#mesh-info", (dl) => dl.dataset.outside), "0");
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
    await page.$eval("#threshold", (input) => {
      input.value = "128";
      input.dispatchEvent(new Event("input"));
    });
  });

  test("the first visit plays a looping clip: vertices move over time", async () => {
    const sample = () => page.evaluate(() => Array.from(globalThis.editor.getPositions()));
    const a = await sample();
    await page.waitForTimeout(300);
    const b = await sample();
    const moved = a.reduce((m, x, i) => Math.max(m, Math.abs(x - b[i])), 0);
    assert.ok(moved > 0.5, `vertices moved only ${moved} px in 300 ms`);
    // And the picture on screen changes: two screenshots of the stage differ.
    const first = await page.locator("#gl").screenshot();
    await page.waitForTimeout(300);
    const second = await page.locator("#gl").screenshot();
    assert.notDeepEqual(first, second, "two screenshots 300 ms apart are identical");
    assert.equal(await page.evaluate(() => globalThis.editor.state.clip), "idle");
  });

  test("dragging a bone in pose mode rotates it and bends the mesh", async () => {
    await page.click("#reset-pose");
    // Drag the tail bone from near its tail, a quarter turn around its head.
    const { from, to, before } = await page.evaluate(() => {
      const { state, view, getBones, getPositions } = globalThis.editor;
      const i = state.skeleton.bones.findIndex((b) => b.name === "tail");
      const bones = getBones();
      const v = view();
      const rect = document.getElementById("overlay").getBoundingClientRect();
      const css = (x, y) => [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
      const [hx, hy, tx, ty] = bones.slice(4 * i, 4 * i + 4);
      const mx = hx + (tx - hx) * 0.8;
      const my = hy + (ty - hy) * 0.8;
      // Rotate the grab point 30 degrees clockwise about the head.
      const a = Math.PI / 6;
      const rx = hx + (mx - hx) * Math.cos(a) - (my - hy) * Math.sin(a);
      const ry = hy + (mx - hx) * Math.sin(a) + (my - hy) * Math.cos(a);
      return { from: css(mx, my), to: css(rx, ry), before: Array.from(getPositions()) };
    });
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    await page.mouse.move((from[0] + to[0]) / 2, (from[1] + to[1]) / 2);
    await page.mouse.move(to[0], to[1]);
    await page.mouse.up();
    await page.waitForTimeout(100);
    const { rotate, selected, playing, after } = await page.evaluate(() => ({
      rotate: globalThis.editor.state.pose.bones.tail?.rotate,
      selected: globalThis.editor.state.selected,
      playing: globalThis.editor.state.playing,
      after: Array.from(globalThis.editor.getPositions()),
    }));
    assert.equal(selected, "tail");
    assert.equal(playing, false, "posing pauses playback");
    assert.ok(Math.abs(rotate - 30) < 3, `tail rotated ${rotate} degrees`);
    const moved = before.reduce((m, x, i) => Math.max(m, Math.abs(x - after[i])), 0);
    assert.ok(moved > 5, `mesh moved ${moved} px`);
    await page.screenshot({ path: `${root}test-results/editor-posed.png` });
  });

  test("a rotation drag across the -x axis turns by the angle dragged, not 360 degrees off", async () => {
    await page.click("#reset-pose");
    // The arm points left, just below the -x axis; drag its end 40 degrees clockwise (up),
    // across that axis.
    const { from, to } = await page.evaluate(() => {
      const { state, view, getBones } = globalThis.editor;
      const i = state.skeleton.bones.findIndex((b) => b.name === "arm");
      const [hx, hy, tx, ty] = getBones().slice(4 * i, 4 * i + 4);
      const v = view();
      const rect = document.getElementById("overlay").getBoundingClientRect();
      const css = (x, y) => [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
      const [mx, my] = [hx + (tx - hx) * 0.8, hy + (ty - hy) * 0.8];
      const a = (40 * Math.PI) / 180;
      return { from: css(mx, my), to: css(hx + (mx - hx) * Math.cos(a) - (my - hy) * Math.sin(a), hy + (mx - hx) * Math.sin(a) + (my - hy) * Math.cos(a)) };
    });
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    for (let t = 1; t <= 4; t++) await page.mouse.move(from[0] + ((to[0] - from[0]) * t) / 4, from[1] + ((to[1] - from[1]) * t) / 4);
    await page.mouse.up();
    const rotate = await page.evaluate(() => globalThis.editor.state.pose.bones.arm?.rotate);
    assert.ok(Math.abs(rotate - 40) < 4, `the arm turned ${rotate} degrees`);
    await page.click("#reset-pose");
  });

  test("weights mode shows the selected bone's heat map", async () => {
    await page.check("input[name=mode][value=weights]");
    await page.click("button[data-bone=leg_l]");
    assert.equal(await page.evaluate(() => globalThis.editor.state.selected), "leg_l");
    await page.waitForTimeout(100);
    await page.screenshot({ path: `${root}test-results/editor-weights.png` });
    // The all-bones view colours every bone: the picture changes.
    const selectedView = await page.locator("#gl").screenshot();
    await page.selectOption("#heat-view", "all");
    await page.waitForTimeout(100);
    assert.notDeepEqual(await page.locator("#gl").screenshot(), selectedView, "the all-bones view looks like the selected-bone view");
    await page.screenshot({ path: `${root}test-results/editor-weights-all.png` });
    await page.selectOption("#heat-view", "selected");
    await page.check("input[name=mode][value=pose]");
  });

  test("the weight brush paints the selected bone's weight, keeps sums at 1, and undoes as one step", async () => {
    await setBrushOnLeftLeg(page);
    const before = await page.evaluate(() => globalThis.editor.state.rig.save());
    // A stroke on the tail, far from the leg (so the leg's weight there is about 0).
    await dragImage(page, [170, 150], [174, 146], 1);
    const result = await page.evaluate(() => {
      const { state } = globalThis.editor;
      const { weights, mesh, skeleton } = state;
      const leg = skeleton.bones.findIndex((bone) => bone.name === "leg_l");
      const k = weights.influences;
      let painted = 0;
      let worstSum = 0;
      for (let v = 0; v < mesh.positions.length / 2; v++) {
        let sum = 0;
        let w = 0;
        for (let j = 0; j < k; j++) {
          sum += weights.values[v * k + j];
          if (weights.bones[v * k + j] === leg) w += weights.values[v * k + j];
        }
        worstSum = Math.max(worstSum, Math.abs(sum - 1));
        const [x, y] = [mesh.positions[2 * v], mesh.positions[2 * v + 1]];
        // Smooth falloff: at 8 of 20 px the stroke sets at least 0.64 of the way to 1.
        if (Math.hypot(x - 170, y - 150) < 8 && w > 0.6) painted++;
      }
      return { painted, worstSum };
    });
    assert.ok(result.painted > 0, "no vertex under the brush got the leg's weight");
    assert.ok(result.worstSum < 1e-4, `a vertex's weights sum to 1 ± ${result.worstSum}`);
    // One undo takes the whole stroke back.
    await page.keyboard.press("Control+z");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), before);
    await page.selectOption("#brush-op", "add");
    await page.check("input[name=mode][value=pose]");
  });

  test("Alt-drag in pose mode pulls a bone's tail to the pointer by IK", async () => {
    await page.click("#reset-pose");
    const { from, target, to } = await page.evaluate(() => {
      const { state, view, getBones } = globalThis.editor;
      const i = state.skeleton.bones.findIndex((b) => b.name === "head");
      const bones = getBones();
      const v = view();
      const rect = document.getElementById("overlay").getBoundingClientRect();
      const css = (x, y) => [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
      const [hx, hy, tx, ty] = bones.slice(4 * i, 4 * i + 4);
      const target = [tx - 12, ty + 10];
      return { from: css(hx + (tx - hx) * 0.7, hy + (ty - hy) * 0.7), target, to: css(...target) };
    });
    await page.keyboard.down("Alt");
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    await page.mouse.move((from[0] + to[0]) / 2, (from[1] + to[1]) / 2);
    await page.mouse.move(to[0], to[1]);
    await page.mouse.up();
    await page.keyboard.up("Alt");
    await page.waitForTimeout(100);
    const tail = await page.evaluate(() => {
      const { state, getBones } = globalThis.editor;
      const i = state.skeleton.bones.findIndex((b) => b.name === "head");
      return getBones().slice(4 * i + 2, 4 * i + 4);
    });
    const miss = Math.hypot(tail[0] - target[0], tail[1] - target[1]);
    assert.ok(miss < 1.5, `the head's tail is ${miss} px from the IK target (status: ${await page.textContent("#status")})`);
    const pose = await page.evaluate(() => globalThis.editor.state.pose);
    assert.ok(pose.bones.neck?.rotate || pose.bones.head?.rotate, JSON.stringify(pose));
    await page.click("#reset-pose");
  });

  test("renaming and reparenting the selected bone edit the skeleton and clips; undo restores", async () => {
    const before = await page.evaluate(() => globalThis.editor.state.rig.save());
    await page.click("button[data-bone=tail_tip]");
    await page.fill("#bone-name", "tip");
    await page.press("#bone-name", "Enter");
    const renamed = await page.evaluate(() => globalThis.editor.state.rig.toJSON());
    assert.ok(renamed.skeleton.bones.some((b) => b.name === "tip") && !renamed.skeleton.bones.some((b) => b.name === "tail_tip"));
    assert.equal(await page.evaluate(() => globalThis.editor.state.selected), "tip");
    await page.selectOption("#bone-parent", "body");
    const reparented = await page.evaluate(() => globalThis.editor.state.skeleton.bones.find((b) => b.name === "tip"));
    assert.equal(reparented.parent, "body");
    // A name already taken is refused with a message, and nothing changes.
    const current = await page.evaluate(() => globalThis.editor.state.rig.save());
    await page.fill("#bone-name", "neck");
    await page.press("#bone-name", "Enter");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), current);
    assert.match(await page.textContent("#status"), /already exists/);
    await page.click("#undo");
    await page.click("#undo");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), before);
  });

  test("layers: add an image as a layer, hide it, reorder it, and let one bone move it", async () => {
    await page.click("#reset-pose"); // paused at rest, so screenshots only differ by layers
    const before = await page.evaluate(() => globalThis.editor.state.rig.save());
    const stage = async () => {
      await page.waitForTimeout(50);
      return page.locator("#gl").screenshot();
    };
    const alone = await stage();
    await page.setInputFiles("#add-layer", `${root}tests/fixtures/cat.png`);
    await page.waitForFunction(() => globalThis.editor.state.layers.length === 2, null, { timeout: 30_000 });
    await page.waitForTimeout(300); // the layer's texture decodes asynchronously
    const layers = await page.evaluate(() => globalThis.editor.state.layers.map((l) => l.name));
    assert.deepEqual(layers, ["sprite", "cat.png"].slice(0, 1).concat(layers.slice(1)));
    assert.equal(layers[1], "cat.png");
    const withCat = await stage();
    assert.notDeepEqual(withCat, alone, "the added layer does not show");
    // The new layer is drawn in front; moving it down puts it behind.
    assert.deepEqual(await page.evaluate(() => Array.from(globalThis.editor.state.rig.drawOrder())), [0, 1]);
    await page.click("#layers button[data-down='1']");
    assert.deepEqual(await page.evaluate(() => Array.from(globalThis.editor.state.rig.drawOrder())), [1, 0]);
    // Hidden, it is not drawn.
    await page.click("#layers button[data-up='1']");
    await page.uncheck("#layers li[data-layer='1'] input[type=checkbox]");
    await page.waitForTimeout(100);
    assert.equal(await page.evaluate(() => globalThis.editor.state.layers[1].visible), false);
    const hidden = await stage();
    writeFileSync(`${root}test-results/layers-alone.png`, alone);
    writeFileSync(`${root}test-results/layers-hidden.png`, hidden);
    assert.deepEqual(hidden, alone, "a hidden layer still shows");
    await page.check("#layers li[data-layer='1'] input[type=checkbox]");
    // Only the arm moves the cat layer: its weights name no other bone.
    await page.selectOption("#layers li[data-layer='1'] select", "arm");
    const used = await page.evaluate(() => {
      const { state } = globalThis.editor;
      const w = state.rig.weights(1);
      return [...new Set(Array.from(w.bones).filter((_, j) => w.values[j] > 0))].map((b) => state.skeleton.bones[b].name);
    });
    assert.deepEqual(used, ["arm"]);
    await page.screenshot({ path: `${root}test-results/editor-layers.png` });
    // Undo takes every step back, to the one-layer rig.
    for (let i = 0; i < 8 && (await page.evaluate(() => globalThis.editor.state.layers.length)) > 1; i++) await page.click("#undo");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), before);
  });

  test("? opens the keyboard shortcuts and Escape closes them; number keys switch modes", async () => {
    await page.click("#overlay", { position: { x: 5, y: 5 } });
    await page.keyboard.press("?");
    assert.equal(await page.evaluate(() => document.getElementById("help").open), true);
    assert.match(await page.textContent("#help"), /undo/);
    await page.keyboard.press("Escape");
    assert.equal(await page.evaluate(() => document.getElementById("help").open), false);
    await page.keyboard.press("2");
    assert.equal(await page.evaluate(() => globalThis.editor.state.mode), "bones");
    await page.keyboard.press("1");
    assert.equal(await page.evaluate(() => globalThis.editor.state.mode), "pose");
  });

  test("drawing a bone in bones mode adds it and re-weights", async () => {
    await page.check("input[name=mode][value=bones]");
    await page.click("button[data-bone=head]");
    const [from, to] = await page.evaluate(() => {
      const { view } = globalThis.editor;
      const v = view();
      const rect = document.getElementById("overlay").getBoundingClientRect();
      const css = (x, y) => [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
      return [css(60, 62), css(40, 62)];
    });
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    await page.mouse.move(to[0], to[1]);
    await page.mouse.up();
    const skeleton = await page.evaluate(() => globalThis.editor.state.skeleton);
    assert.equal(skeleton.bones.length, 9);
    const added = skeleton.bones[8];
    assert.equal(added.parent, "head");
    assert.ok(Math.abs(added.head[0] - 60) < 1 && Math.abs(added.tail[0] - 40) < 1, JSON.stringify(added));
    const weights = await page.evaluate(() => globalThis.editor.state.weights.bones.some((b) => b === 8));
    assert.ok(weights, "the new bone has weights");
    await page.check("input[name=mode][value=pose]");
  });

  test("a locked bone keeps its painted weights when another bone is moved and the rig re-weights", async () => {
    await setBrushOnLeftLeg(page);
    const before = await page.evaluate(() => globalThis.editor.state.rig.save());
    // Paint the leg's weight onto the tail, far from the leg, then lock the leg.
    await dragImage(page, [170, 150], [174, 146], 1);
    const legWeights = () => page.evaluate(() => {
      const { weights, skeleton } = globalThis.editor.state;
      const leg = skeleton.bones.findIndex((bone) => bone.name === "leg_l");
      const k = weights.influences;
      const out = [];
      for (let v = 0; v < weights.values.length / k; v++) {
        let w = 0;
        for (let j = 0; j < k; j++) if (weights.bones[v * k + j] === leg) w += weights.values[v * k + j];
        out.push(w);
      }
      return out;
    });
    const painted = await legWeights();
    assert.ok(painted.filter((w) => w > 0.6).length > 0, "the stroke painted nothing");
    await page.check("#brush-lock");
    assert.deepEqual(await page.evaluate(() => globalThis.editor.state.locked), ["leg_l"]);
    // Moving the arm re-weights the rig; the leg's painted weights stay where they are.
    await page.check("input[name=mode][value=bones]");
    await dragImage(page, [42, 142], [38, 156]);
    assert.deepEqual(await page.evaluate(() => globalThis.editor.state.rig.lockedBones), ["leg_l"]);
    const after = await legWeights();
    const worst = Math.max(...after.map((w, v) => Math.abs(w - painted[v])));
    assert.ok(worst < 1e-5, `the locked leg's weights moved by ${worst}`);
    // Undo takes back the move and the stroke; unlock for the next tests.
    await page.click("#undo");
    await page.click("#undo");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), before);
    await page.check("input[name=mode][value=weights]");
    await page.uncheck("#brush-lock");
    await page.selectOption("#brush-op", "add");
    await page.check("input[name=mode][value=pose]");
  });

  test("bones mode: dragging a bone's tail moves it, re-weights, and undoes as one step", async () => {
    await page.check("input[name=mode][value=bones]");
    const before = await page.evaluate(() => ({ json: globalThis.editor.state.rig.save(), weights: Array.from(globalThis.editor.state.weights.values), count: globalThis.editor.state.skeleton.bones.length }));
    await dragImage(page, [42, 142], [38, 156]);
    const after = await page.evaluate(() => ({ arm: globalThis.editor.state.skeleton.bones.find((x) => x.name === "arm"), weights: Array.from(globalThis.editor.state.weights.values), count: globalThis.editor.state.skeleton.bones.length }));
    assert.equal(after.count, before.count, "a bone was drawn instead of moved");
    assert.ok(Math.abs(after.arm.tail[0] - 38) < 1 && Math.abs(after.arm.tail[1] - 156) < 1, JSON.stringify(after.arm));
    assert.notDeepEqual(after.weights, before.weights, "the weights did not follow the bone");
    await page.click("#undo");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), before.json);
    await page.check("input[name=mode][value=pose]");
  });

  test("the density slider remeshes with a chosen interior spacing", async () => {
    const before = await page.evaluate(() => globalThis.editor.state.mesh.positions.length / 2);
    await page.$eval("#spacing", (input) => {
      input.value = "6";
      input.dispatchEvent(new Event("input"));
    });
    const dense = await page.evaluate(() => globalThis.editor.state.mesh.positions.length / 2);
    assert.ok(dense > before * 1.3, `${before} -> ${dense} vertices at 6 px spacing`);
    await page.click("#undo");
    assert.equal(await page.evaluate(() => globalThis.editor.state.mesh.positions.length / 2), before);
    // Undo puts the mesh options and the slider back too; redo brings them again.
    assert.equal(await page.evaluate(() => globalThis.editor.state.meshOptions.spacing), undefined);
    assert.equal(await page.$eval("#spacing", (input) => input.value), "0");
    await page.click("#redo");
    assert.equal(await page.evaluate(() => globalThis.editor.state.meshOptions.spacing), 6);
    assert.equal(await page.$eval("#spacing", (input) => input.value), "6");
    await page.click("#undo");
  });

  test("the timeline keys the edited pose at the playhead and deletes keys", async () => {
    await page.click("#reset-pose");
    await page.selectOption("#clip", "idle");
    // Scrub to the middle of the 2 s clip (pauses there with the clip's pose).
    await page.$eval("#scrub", (input) => {
      input.value = "0.25";
      input.dispatchEvent(new Event("input"));
    });
    const scrubbed = await page.evaluate(() => ({ time: globalThis.editor.state.time, playing: globalThis.editor.state.playing }));
    assert.ok(Math.abs(scrubbed.time - 0.5) < 1e-6 && !scrubbed.playing, JSON.stringify(scrubbed));
    // Edit the pose at the playhead: the leg this time.
    await page.evaluate(() => {
      const { state } = globalThis.editor;
      state.pose = { bones: { ...state.pose.bones, leg_l: { rotate: 25 } } };
    });
    await page.selectOption("#interpolation", "ease");
    await page.click("#key");
    const key = await page.evaluate(() => {
      const clip = globalThis.editor.state.rig.toJSON().clips.find((c) => c.name === "idle");
      return clip.bones.leg_l?.rotate?.find((k) => Math.abs(k.time - 0.5) < 1e-3);
    });
    assert.ok(key && Math.abs(key.value - 25) < 1e-4, JSON.stringify(key));
    assert.deepEqual(key.interpolation, { bezier: [0.42, 0, 0.58, 1] });
    // Sampling the clip there now gives the keyed pose.
    const sampled = await page.evaluate(() => globalThis.editor.state.rig.sampleClip("idle", 0.5).bones.leg_l.rotate);
    assert.ok(Math.abs(sampled - 25) < 1e-3, `sampled ${sampled}`);
    // Scrubbed to 0.3 s, the mesh on screen is the core's skinning of its sampling there
    // (the saved document, loaded by the core in node).
    await page.$eval("#scrub", (input) => {
      input.value = "0.15";
      input.dispatchEvent(new Event("input"));
    });
    await page.waitForTimeout(100);
    const { json, shown, time } = await page.evaluate(() => ({ json: globalThis.editor.state.rig.save(), shown: Array.from(globalThis.editor.getPositions()), time: globalThis.editor.state.time }));
    const core = Rig.fromJSON(json);
    const expected = core.skin(core.sampleClip("idle", time));
    core.free();
    assert.ok(Math.abs(time - 0.3) < 1e-6, `time ${time}`);
    const worst = shown.reduce((m, x, i) => Math.max(m, Math.abs(x - expected[i])), 0);
    assert.ok(worst < 1e-4, `the page's pose differs from the core's by ${worst} px`);
    // Playing from there moves on in time.
    await page.click("#play");
    await page.waitForTimeout(200);
    assert.ok(await page.evaluate((t) => globalThis.editor.state.time > t, time), "playing did not advance time");
    await page.click("#play");
    // Move the keys at 0.5 s to the playhead (0.3 s) with the key list's ⇥ button, and back.
    const keysAt = (t) =>
      page.evaluate((t) => {
        const clip = globalThis.editor.state.rig.toJSON().clips.find((c) => c.name === "idle");
        return (clip.bones.leg_l?.rotate ?? []).filter((k) => Math.abs(k.time - t) < 1e-3).map((k) => k.value);
      }, t);
    await page.$eval("#scrub", (input) => {
      input.value = "0.15";
      input.dispatchEvent(new Event("input"));
    });
    await page.click("#keys button[data-move='0.5']");
    assert.deepEqual(await keysAt(0.5), []);
    assert.equal((await keysAt(0.3))[0], 25);
    await page.$eval("#scrub", (input) => {
      input.value = "0.25";
      input.dispatchEvent(new Event("input"));
    });
    await page.click("#keys button[data-move='0.3']");
    assert.equal((await keysAt(0.5))[0], 25);
    // Delete the keys at 0.5 s with the key list's × button.
    await page.click("#keys li:has(button[data-time='0.5']) button:last-child");
    const left = await page.evaluate(() => {
      const clip = globalThis.editor.state.rig.toJSON().clips.find((c) => c.name === "idle");
      return (clip.bones.leg_l?.rotate ?? []).length;
    });
    assert.equal(left, 0);
    await page.click("#play");
  });

  test("undo and redo (Ctrl+Z, Ctrl+Shift+Z) restore the rig exactly", async () => {
    const before = await page.evaluate(() => globalThis.editor.state.rig.save());
    const count = await page.evaluate(() => globalThis.editor.state.skeleton.bones.length);
    await page.click("button[data-bone=arm]");
    await page.click("#delete-bone");
    assert.equal(await page.evaluate(() => globalThis.editor.state.skeleton.bones.length), count - 1);
    const edited = await page.evaluate(() => globalThis.editor.state.rig.save());
    await page.keyboard.press("Control+z");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), before, "undo gives back the exact document");
    await page.keyboard.press("Control+Shift+z");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), edited, "redo repeats the edit");
    await page.click("#undo");
    assert.equal(await page.evaluate(() => globalThis.editor.state.skeleton.bones.length), count);
  });

  test("opening another sprite with the file picker meshes it, with no bones yet", async () => {
    await page.setInputFiles("#file", `${root}tests/fixtures/crab.png`);
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "crab.png", null, { timeout: 30_000 });
    const { bones, triangles, outside } = await page.evaluate(() => ({
      bones: globalThis.editor.state.skeleton.bones.length,
      triangles: globalThis.editor.state.mesh.indices.length / 3,
      outside: document.getElementById("mesh-info").dataset.outside,
    }));
    assert.equal(bones, 0);
    assert.ok(triangles > 100, `${triangles} triangles`);
    assert.equal(outside, "0");
    assert.equal(await page.$eval("#mask-info", (dl) => Number(dl.dataset.opaqueCount)), nativeMaskStats(128)["crab.png"].opaqueCount);
    // The same options in the core (node, from the PNG bytes) give the same mesh.
    const options = await page.evaluate(() => globalThis.editor.state.meshOptions);
    const core = Rig.fromPng(pngBytes("crab.png"), options);
    assert.equal(triangles, core.quality().triangleCount, "triangle count differs from the core's");
    assert.equal(await page.$eval("#mesh-info", (dl) => Number(dl.dataset.triangles)), core.quality().triangleCount);
    core.free();
  });

  test("two bones drawn with the mouse; rotating one changes pixels in its limb and not far away", async () => {
    // On the crab (no bones yet): a body bone, then a left-claw bone chained from it.
    const drag = (from, to) => dragImage(page, from, to);
    await page.check("input[name=mode][value=bones]");
    await drag([80, 150], [225, 172]);
    await drag([70, 120], [80, 55]);
    const skeleton = await page.evaluate(() => globalThis.editor.state.skeleton);
    assert.equal(skeleton.bones.length, 2, JSON.stringify(skeleton));
    assert.equal(skeleton.bones[1].parent, skeleton.bones[0].name);
    await page.check("input[name=mode][value=pose]");
    await page.waitForTimeout(100);
    // Pixels of the stage in image-pixel boxes: [x0, y0, x1, y1].
    const pixels = (boxes) =>
      page.evaluate((boxes) => {
        const gl = document.getElementById("gl");
        const c = Object.assign(document.createElement("canvas"), { width: gl.width, height: gl.height });
        const ctx = c.getContext("2d");
        ctx.drawImage(gl, 0, 0);
        const v = globalThis.editor.view();
        return boxes.map(([x0, y0, x1, y1]) => {
          const [cx, cy] = [Math.floor(x0 * v.scale + v.offsetX), Math.floor(y0 * v.scale + v.offsetY)];
          const [w, h] = [Math.ceil((x1 - x0) * v.scale), Math.ceil((y1 - y0) * v.scale)];
          return Array.from(ctx.getImageData(cx, cy, w, h).data);
        });
      }, boxes);
    // The sprite's own pixels: wireframe lines would flicker with sub-pixel moves.
    await page.uncheck("#wireframe");
    await page.waitForTimeout(100);
    const claw = [55, 45, 100, 100];
    const far = [200, 150, 250, 190]; // the right legs
    const [clawBefore, farBefore] = await pixels([claw, far]);
    // Rotate the claw bone 40 degrees about its head by dragging near its tail.
    const a = (40 * Math.PI) / 180;
    const grab = [70 + (80 - 70) * 0.8, 120 + (55 - 120) * 0.8];
    const turned = [70 + (grab[0] - 70) * Math.cos(a) - (grab[1] - 120) * Math.sin(a), 120 + (grab[0] - 70) * Math.sin(a) + (grab[1] - 120) * Math.cos(a)];
    await drag(grab, turned);
    await page.waitForTimeout(100);
    const rotate = await page.evaluate((name) => globalThis.editor.state.pose.bones[name]?.rotate, skeleton.bones[1].name);
    assert.ok(Math.abs(rotate - 40) < 4, `claw rotated ${rotate} degrees`);
    const [clawAfter, farAfter] = await pixels([claw, far]);
    const changed = (p, q) => {
      let n = 0;
      for (let i = 0; i < p.length; i += 4) if (Math.max(...[0, 1, 2, 3].map((c) => Math.abs(p[i + c] - q[i + c]))) > 24) n++;
      return n / (p.length / 4);
    };
    const clawChanged = changed(clawBefore, clawAfter);
    const farChanged = changed(farBefore, farAfter);
    assert.ok(clawChanged > 0.1, `only ${(clawChanged * 100).toFixed(1)}% of the claw's pixels changed`);
    assert.ok(farChanged < 0.005, `${(farChanged * 100).toFixed(2)}% of the far legs' pixels changed`);
    await page.check("#wireframe");
    await page.waitForTimeout(100);
    await page.screenshot({ path: `${root}test-results/editor-two-bones.png` });
    await page.click("#reset-pose");
  });

  test("a rig document with a bad index shows an error and changes nothing; a good one opens", async () => {
    const saved = await page.evaluate(() => globalThis.editor.state.rig.save());
    const before = await page.evaluate(() => ({ name: globalThis.editor.state.sprite.name, triangles: globalThis.editor.state.mesh.indices.length }));
    const bad = JSON.parse(saved);
    bad.layers[0].mesh.triangles[0] = 123456;
    await page.setInputFiles("#open-rig", { name: "bad.rig.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(bad)) });
    await page.waitForFunction(() => globalThis.editor.state.error !== null);
    const status = await page.$eval("#status", (p) => p.textContent);
    assert.match(status, /^BAD_DOCUMENT: invalid rig document at layers\[0\]\.mesh\.triangles\[0\]: index 123456 is out of range/);
    const after = await page.evaluate(() => ({ name: globalThis.editor.state.sprite.name, triangles: globalThis.editor.state.mesh.indices.length }));
    assert.deepEqual(after, before);
    // A good document (the saved one) opens, with its skeleton.
    await page.setInputFiles("#open-rig", { name: "good.rig.json", mimeType: "application/json", buffer: Buffer.from(saved) });
    await page.waitForFunction(() => globalThis.editor.state.sprite.name === "good.rig.json");
    assert.equal(await page.evaluate(() => globalThis.editor.state.error), null);
    const reopened = await page.evaluate(() => globalThis.editor.state.rig.save());
    const at = [...reopened].findIndex((c, i) => c !== saved[i]);
    assert.ok(reopened === saved, `reopened document differs at ${at}: ${reopened.slice(Math.max(0, at - 60), at + 60)} vs ${saved.slice(Math.max(0, at - 60), at + 60)}`);
  });

  test("a reload restores the autosaved work exactly", async () => {
    // An edit: the crab gets a bone (drawn in bones mode).
    const bonesBefore = await page.evaluate(() => globalThis.editor.state.skeleton.bones.length);
    await page.check("input[name=mode][value=bones]");
    const [from, to] = await page.evaluate(() => {
      const v = globalThis.editor.view();
      const rect = document.getElementById("overlay").getBoundingClientRect();
      const css = (x, y) => [rect.left + (x * v.scale + v.offsetX) * (rect.width / 640), rect.top + (y * v.scale + v.offsetY) * (rect.height / 640)];
      return [css(100, 128), css(156, 128)];
    });
    await page.mouse.move(from[0], from[1]);
    await page.mouse.down();
    await page.mouse.move(to[0], to[1]);
    await page.mouse.up();
    const before = await page.evaluate(() => globalThis.editor.state.rig.save());
    await page.waitForTimeout(600);
    await page.reload();
    await page.waitForSelector("body[data-ready=true]", { timeout: 60_000 });
    const after = await page.evaluate(() => globalThis.editor.state.rig.save());
    assert.equal(after.length, before.length);
    assert.ok(after === before, "the restored document is byte-identical");
    assert.equal(JSON.parse(after).skeleton.bones.length, bonesBefore + 1);
  });

  test("a large sprite is meshed in a worker with progress while the page keeps drawing; cancel keeps the rig", async () => {
    // The t-rex scaled to 1536 x 1536 (2.4 megapixels, over the worker threshold).
    const source = decodeWithPngjs("t-rex.png");
    const side = 1536;
    const png = new PNG({ width: side, height: side });
    for (let y = 0; y < side; y++) {
      for (let x = 0; x < side; x++) {
        const from = (Math.floor((y * source.height) / side) * source.width + Math.floor((x * source.width) / side)) * 4;
        png.data.set(source.rgba.subarray(from, from + 4), (y * side + x) * 4);
      }
    }
    const bytes = PNG.sync.write(png);
    writeFileSync(`${root}test-results/big.png`, bytes);
    await page.evaluate(() => {
      globalThis.__busyFrames = 0;
      globalThis.__stages = new Set();
      const tick = () => {
        const { progress, progressStage } = globalThis.editor.state;
        if (progress !== null) {
          globalThis.__busyFrames++;
          globalThis.__stages.add(progressStage);
        }
        requestAnimationFrame(tick);
      };
      tick();
    });
    await page.setInputFiles("#file", `${root}test-results/big.png`);
    await page.waitForFunction(() => globalThis.editor.state.sprite?.name === "big.png" && globalThis.editor.state.progress === null, null, { timeout: 120_000 });
    const { frames, stages, triangles } = await page.evaluate(() => ({
      frames: globalThis.__busyFrames,
      stages: [...globalThis.__stages],
      triangles: globalThis.editor.state.mesh.indices.length / 3,
    }));
    assert.ok(frames >= 5, `only ${frames} frames were drawn while the worker meshed`);
    assert.ok(stages.includes("meshing"), JSON.stringify(stages));
    const options = await page.evaluate(() => globalThis.editor.state.meshOptions);
    const core = Rig.fromPng(bytes, options);
    assert.equal(triangles, core.quality().triangleCount, "the worker's mesh differs from the core's");
    core.free();
    // A second large load, cancelled while it runs: the rig on screen stays.
    const before = await page.evaluate(() => globalThis.editor.state.rig.save());
    writeFileSync(`${root}test-results/big2.png`, bytes);
    await page.setInputFiles("#file", `${root}test-results/big2.png`);
    // Click Cancel as soon as the work shows (the job itself takes a fraction of a second).
    const shown = await page.evaluate(
      () =>
        new Promise((resolve) => {
          const poll = () => {
            if (globalThis.editor.state.progress === null) return setTimeout(poll, 0);
            const button = document.getElementById("cancel");
            const visible = !button.hidden;
            button.click();
            resolve(visible);
          };
          poll();
        }),
    );
    assert.equal(shown, true, "no Cancel button while working");
    await page.waitForFunction(() => globalThis.editor.state.progress === null);
    await page.waitForTimeout(200);
    assert.equal(await page.evaluate(() => globalThis.editor.state.sprite.name), "big.png");
    assert.equal(await page.evaluate(() => globalThis.editor.state.rig.save()), before);
    assert.equal(await page.isVisible("#cancel"), false);
  });

  test("no console errors, page errors or failed requests", () => {
    assert.deepEqual(editor.errors, []);
  });
});
