// The editor's Export menu in headless Chromium: each format downloads its files (captured
// through playwright's `download` event) with the right names and contents, and nothing is
// logged as an error.
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { after, before, describe, test } from "node:test";
import { openEditor } from "./editor-page.js";

describe("editor export menu in Chromium", () => {
  let editor;
  let page;

  before(async () => {
    editor = await openEditor({ acceptDownloads: true });
    page = editor.page;
  });

  after(async () => {
    await editor?.close();
  });

  /** Picks `format` in the menu and resolves to the `count` downloads it starts. */
  async function exportAs(format, count) {
    const downloads = [];
    const done = new Promise((resolve) => {
      const onDownload = (d) => {
        downloads.push(d);
        if (downloads.length === count) {
          page.off("download", onDownload);
          resolve();
        }
      };
      page.on("download", onDownload);
    });
    await page.selectOption("#export", format);
    await done;
    const files = {};
    for (const d of downloads) files[d.suggestedFilename()] = readFileSync(await d.path());
    return files;
  }

  test("Export GLB downloads a binary glTF of the rig", async () => {
    const files = await exportAs("glb", 1);
    assert.deepEqual(Object.keys(files), ["t-rex.glb"]);
    const glb = files["t-rex.glb"];
    assert.equal(glb.subarray(0, 4).toString("latin1"), "glTF");
    assert.equal(glb.readUInt32LE(4), 2);
    assert.equal(glb.readUInt32LE(8), glb.length);
    const json = JSON.parse(glb.subarray(20, 20 + glb.readUInt32LE(12)).toString("utf8"));
    const bones = await page.evaluate(() => globalThis.editor.state.skeleton.bones.length);
    assert.equal(json.skins[0].joints.length, bones + 1);
    assert.ok(json.animations.length >= 1, "the sample clips are exported");
    assert.equal(await page.$eval("#export", (s) => s.value), "", "the menu resets");
  });

  test("Export glTF downloads a .gltf with embedded buffers", async () => {
    const files = await exportAs("gltf", 1);
    const gltf = JSON.parse(files["t-rex.gltf"].toString("utf8"));
    assert.equal(gltf.asset.version, "2.0");
    assert.match(gltf.buffers[0].uri, /^data:application\/octet-stream;base64,/);
  });

  test("Export Spine downloads the skeleton JSON, the atlas and its page", async () => {
    const files = await exportAs("spine", 3);
    assert.deepEqual(Object.keys(files).sort(), ["t-rex.atlas", "t-rex.json", "t-rex.png"]);
    assert.equal(files["t-rex.atlas"].toString("utf8").split("\n")[0], "t-rex.png");
    assert.deepEqual([...files["t-rex.png"].subarray(1, 4)], [0x50, 0x4e, 0x47]);
    assert.match(JSON.parse(files["t-rex.json"].toString("utf8")).skeleton.spine, /^4\./);
  });

  test("no console errors", () => {
    assert.deepEqual(editor.errors, []);
  });
});
