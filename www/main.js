// Editor bootstrap: loads the wasm core and the default sprite, and wires sources, state,
// view and panels together.
import * as spriteRig from "../js/browser.js";
import { decodeBlob, decodeUrl, watchImageSources } from "./loader.js";
import { renderMaskPanel, renderStatus } from "./panels.js";
import { state, subscribe, update } from "./state.js";
import { drawView } from "./view.js";

const DEFAULT_SPRITE = new URL("./assets/t-rex.png", import.meta.url);

const $ = (id) => document.getElementById(id);
const canvas = $("view");

subscribe((s) => {
  drawView(canvas, s);
  renderMaskPanel($("mask-info"), s);
  renderStatus($("status"), s);
});

/** Recomputes the mask summary; on error the previous sprite and mask stay. */
function computeMask(sprite, threshold) {
  return spriteRig.maskFromRgba(sprite.rgba, sprite.width, sprite.height, threshold);
}

async function loadSprite(name, decoded) {
  try {
    const sprite = { name, ...decoded };
    const mask = computeMask(sprite, state.threshold);
    update({ sprite, mask, error: null });
  } catch (error) {
    update({ error });
  }
}

watchImageSources({
  input: $("file"),
  zone: $("drop-zone"),
  onImage: async (file) => {
    try {
      await loadSprite(file.name, await decodeBlob(file));
    } catch (error) {
      update({ error: Object.assign(new Error(`could not decode ${file.name}`), { code: "BAD_IMAGE", cause: error }) });
    }
  },
});

$("threshold").addEventListener("input", (event) => {
  const threshold = Number(event.target.value);
  $("threshold-value").value = String(threshold);
  if (!state.sprite) return;
  try {
    update({ threshold, mask: computeMask(state.sprite, threshold), error: null });
  } catch (error) {
    update({ error });
  }
});

$("show-mask").addEventListener("change", (event) => update({ showMask: event.target.checked }));

await loadSprite("t-rex.png", await decodeUrl(DEFAULT_SPRITE));
// For tests and the console: the loaded core.
globalThis.spriteRig = spriteRig;
document.body.dataset.ready = "true";
