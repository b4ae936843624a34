// Editor bootstrap: loads the wasm core and the default sprite (with a sample skeleton and
// a looping clip, so the first visit shows a moving rig) and wires sources, tools, state,
// renderer, overlay and panels together.
import * as spriteRig from "../js/browser.js";
import { decodeBlob, decodeUrl, watchImageSources } from "./loader.js";
import { drawOverlay } from "./overlay.js";
import { loadWork, scheduleSave } from "./autosave.js";
import { createHistory } from "./history.js";
import { renderBonePanel, renderMaskPanel, renderMeshPanel, renderStatus } from "./panels.js";
import { SpriteRenderer } from "./render.js";
import { state, subscribe, update } from "./state.js";
import { clipOf, deleteKeysAt, keyPose, renderKeys } from "./timeline.js";
import { installTools } from "./tools.js";

const { Rig, maskFromRgba } = spriteRig;
const asset = (name) => new URL(`./assets/${name}`, import.meta.url);
const $ = (id) => document.getElementById(id);

const glCanvas = $("gl");
const overlay = $("overlay");
const overlayCtx = overlay.getContext("2d");
const renderer = new SpriteRenderer(glCanvas);

let positions = null; // posed vertices of layer 0, reused every frame
let bones = null; // posed bones [hx, hy, tx, ty] per bone
let draft = null; // the bone being drawn

/** Fits the sprite into the stage with a margin. */
function view() {
  const s = state.sprite;
  if (!s) return { scale: 1, offsetX: 0, offsetY: 0 };
  const scale = Math.min((glCanvas.width * 0.9) / s.width, (glCanvas.height * 0.9) / s.height);
  return { scale, offsetX: (glCanvas.width - s.width * scale) / 2, offsetY: (glCanvas.height - s.height * scale) / 2 };
}

const history = createHistory();

/** Runs the rig edit `fn` as one undoable step; on error shows it and keeps the state. */
function attempt(fn) {
  const before = state.rig?.save();
  try {
    if (before === undefined) fn();
    else history.record(before, fn);
    autosave();
    return true;
  } catch (error) {
    console.warn(error);
    // A failed edit may have half-run in JS; put the document back exactly.
    if (before !== undefined && state.rig.save() !== before) restore(before);
    update({ error });
    return false;
  }
}

function autosave() {
  scheduleSave(() => (state.rig ? { name: state.sprite?.name ?? "sprite", json: state.rig.save() } : null));
}

/** Replaces the rig by the document `json` (an undo or redo snapshot). */
function restore(json) {
  const rig = Rig.fromJSON(json);
  const previous = state.rig;
  update({ rig, playing: false });
  refreshRig(rig);
  previous?.free();
}

function undoRedo(direction) {
  if (!state.rig) return;
  const json = direction === "undo" ? history.undo(state.rig.save()) : history.redo(state.rig.save());
  if (json) {
    restore(json);
    autosave();
  }
}

/** Reads mesh, weights and quality back from the rig after it changed. */
function refreshRig(rig) {
  const mesh = rig.mesh();
  positions = new Float32Array(mesh.positions);
  renderer.setMesh(mesh);
  update({ rig, mesh, quality: rig.quality(), weights: rig.weights(), skeleton: rig.skeleton(), clip: rig.clipNames[0] ?? null, error: null });
  refreshHeat();
}

/** Recomputes weights when there are bones (automatic after every bone change). */
function reweight(rig) {
  if (rig.skeleton().bones.length) rig.computeWeights(state.weightOptions);
}

function refreshHeat() {
  const { mode, selected, weights, mesh } = state;
  if (mode !== "weights" || !weights || !mesh) {
    renderer.setHeat(null, mesh ? mesh.positions.length / 2 : 0);
    return;
  }
  const index = state.skeleton.bones.findIndex((b) => b.name === selected);
  const n = mesh.positions.length / 2;
  const heat = new Float32Array(n);
  const k = weights.influences;
  for (let v = 0; v < n; v++) {
    for (let j = 0; j < k; j++) if (weights.bones[v * k + j] === index) heat[v] += weights.values[v * k + j];
  }
  renderer.setHeat(heat, n);
}

async function loadSprite(name, decoded, { sample = false } = {}) {
  const sprite = { name, ...decoded };
  const rig = Rig.fromRgba(sprite.rgba, sprite.width, sprite.height, state.meshOptions);
  if (sample) {
    rig.setSkeleton(await (await fetch(asset("t-rex.skeleton.json"))).json());
    for (const clip of await (await fetch(asset("t-rex.clips.json"))).json()) rig.setClip(clip);
  }
  reweight(rig);
  history.clear();
  const previous = state.rig;
  renderer.setImage(sprite.bitmap);
  update({ rig, sprite, mask: maskFromRgba(sprite.rgba, sprite.width, sprite.height, state.meshOptions.threshold), pose: { bones: {} }, selected: null, time: 0, playing: sample });
  refreshRig(rig);
  // Freed only once nothing refers to it any more.
  previous?.free();
  autosave();
}

function remesh(changes) {
  const meshOptions = { ...state.meshOptions, ...changes };
  attempt(() => {
    state.rig.remesh(meshOptions);
    reweight(state.rig);
    const s = state.sprite;
    update({ meshOptions, mask: maskFromRgba(s.rgba, s.width, s.height, meshOptions.threshold) });
    refreshRig(state.rig);
  });
}

function setSkeleton(skeleton) {
  attempt(() => {
    state.rig.setSkeleton(skeleton);
    reweight(state.rig);
    refreshRig(state.rig);
  });
}

/** The pose on screen: the clip at the playhead, or the edited pose. */
function currentPose() {
  if (state.playing && state.clip) return state.rig.sampleClip(state.clip, state.time);
  return state.pose;
}

function frame(now) {
  const dt = frame.last === undefined ? 0 : (now - frame.last) / 1000;
  frame.last = now;
  if (state.rig && state.mesh) {
    if (state.playing && state.clip) {
      state.time += dt;
      const d = duration();
      const t = ((state.time % d) + d) % d;
      $("scrub").value = String(t / d);
      $("time").value = `${t.toFixed(2)} s`;
    }
    const pose = currentPose();
    try {
      state.rig.skin(pose, 0, positions);
      bones = state.rig.poseBones(pose);
    } catch (error) {
      update({ error, playing: false });
    }
    const v = view();
    renderer.draw(positions, v);
    drawOverlay(overlayCtx, {
      view: v,
      positions,
      indices: state.mesh.indices,
      showWireframe: state.showWireframe,
      bones,
      skeleton: state.skeleton,
      selected: state.selected,
      draft,
      unreachable: state.weights?.unreachable,
    });
  }
  requestAnimationFrame(frame);
}

/** Duration of the current clip in seconds (1 when there is none). */
const duration = () => (state.clip && clipOf(state.rig, state.clip)?.duration) || 1;

/** Pauses at `time` with the clip's pose there, ready to edit and key. */
function scrub(time) {
  const pose = state.clip ? state.rig.sampleClip(state.clip, time) : state.pose;
  update({ time, pose, playing: false });
}

function replaceClip(clip) {
  attempt(() => {
    state.rig.setClip(clip);
    update({ clipVersion: (state.clipVersion ?? 0) + 1 });
  });
}

function renderTimeline(s) {
  const select = $("clip");
  const names = s.rig?.clipNames ?? [];
  const wanted = [...names, "+ new clip"];
  if (select.options.length !== wanted.length || [...select.options].some((o, i) => o.value !== wanted[i])) {
    select.replaceChildren(...wanted.map((n) => Object.assign(document.createElement("option"), { value: n, textContent: n })));
  }
  select.value = s.clip ?? "+ new clip";
  const d = duration();
  const t = ((s.time % d) + d) % d;
  if (document.activeElement !== $("scrub")) $("scrub").value = String(t / d);
  $("time").value = `${t.toFixed(2)} s`;
  if (s.rig && s.clip) renderKeys($("keys"), clipOf(s.rig, s.clip), { onScrub: scrub, onDelete: (time) => replaceClip(deleteKeysAt(clipOf(state.rig, state.clip), time)) });
  else $("keys").replaceChildren();
}

subscribe((s) => {
  renderTimeline(s);
  renderMaskPanel($("mask-info"), s);
  renderMeshPanel($("mesh-info"), $("warnings"), s);
  renderBonePanel($("bones"), s, (name) => select(name));
  renderStatus($("status"), s);
  $("play").textContent = s.playing ? "Pause" : "Play";
  $("play").disabled = !s.clip;
});

function select(name) {
  update({ selected: name });
  refreshHeat();
}

installTools(overlay, {
  getState: () => state,
  getView: view,
  getBones: () => bones,
  onSelect: select,
  onPose: (name, change) => {
    const base = state.playing ? currentPose() : state.pose;
    const pose = { bones: { ...base.bones, [name]: { ...(base.bones[name] ?? {}), ...change } } };
    update({ pose, playing: false });
  },
  onDraft: (d) => {
    draft = d;
  },
  onBone: (head, tail) => {
    const existing = state.skeleton.bones;
    let n = existing.length + 1;
    while (existing.some((b) => b.name === `bone${n}`)) n++;
    const bone = { name: `bone${n}`, head, tail };
    if (state.selected) bone.parent = state.selected;
    setSkeleton({ bones: [...existing, bone] });
    select(bone.name);
  },
});

watchImageSources({
  input: $("file"),
  zone: $("drop-zone"),
  onImage: async (file) => {
    try {
      await loadSprite(file.name, await decodeBlob(file));
    } catch (error) {
      update({ error: error.code ? error : Object.assign(new Error(`could not open ${file.name}: ${error.message}`), { code: "BAD_IMAGE" }) });
    }
  },
});

for (const [id, key, parse] of [
  ["threshold", "threshold", Number],
  ["tolerance", "tolerance", Number],
  ["min-angle", "minAngle", Number],
]) {
  $(id).addEventListener("input", (event) => {
    $(`${id}-value`).value = event.target.value;
    if (state.rig) remesh({ [key]: parse(event.target.value) });
  });
}

$("wireframe").addEventListener("change", (e) => update({ showWireframe: e.target.checked }));
for (const radio of document.querySelectorAll("input[name=mode]")) {
  radio.addEventListener("change", (e) => {
    update({ mode: e.target.value });
    refreshHeat();
  });
}
$("undo").addEventListener("click", () => undoRedo("undo"));
$("redo").addEventListener("click", () => undoRedo("redo"));
window.addEventListener("keydown", (event) => {
  if (!(event.ctrlKey || event.metaKey) || event.key.toLowerCase() !== "z") return;
  event.preventDefault();
  undoRedo(event.shiftKey ? "redo" : "undo");
});

$("save-rig").addEventListener("click", () => {
  if (!state.rig) return;
  const blob = new Blob([state.rig.save()], { type: "application/json" });
  const link = Object.assign(document.createElement("a"), { href: URL.createObjectURL(blob), download: `${(state.sprite?.name ?? "sprite").replace(/\.[^.]*$/, "")}.rig.json` });
  link.click();
  URL.revokeObjectURL(link.href);
});

/** Opens a rig document: validated by the core first; on any error nothing changes. */
async function openRig(file) {
  return openRigText(file.name, await file.text());
}

async function openRigText(name, text) {
  const file = { name };
  let rig;
  try {
    rig = Rig.fromJSON(text);
  } catch (error) {
    update({ error });
    return false;
  }
  const doc = rig.toJSON();
  const image = doc.images?.find((i) => i.name === doc.layers[0]?.image);
  if (!image?.png) {
    rig.free();
    update({ error: Object.assign(new Error(`${file.name}: the rig has no embedded image to show`), { code: "BAD_DOCUMENT" }) });
    return false;
  }
  history.clear();
  const bytes = Uint8Array.from(atob(image.png), (c) => c.charCodeAt(0));
  const decoded = await decodeBlob(new Blob([bytes], { type: "image/png" }));
  const previous = state.rig;
  renderer.setImage(decoded.bitmap);
  update({ rig, sprite: { name: file.name, ...decoded }, mask: maskFromRgba(decoded.rgba, decoded.width, decoded.height, state.meshOptions.threshold), pose: { bones: {} }, selected: null, time: 0, playing: rig.clipNames.length > 0 });
  refreshRig(rig);
  previous?.free();
  autosave();
  return true;
}
$("open-rig").addEventListener("change", async (e) => {
  const file = e.target.files?.[0];
  e.target.value = "";
  if (file) await openRig(file);
});

$("clip").addEventListener("change", (e) => {
  if (e.target.value !== "+ new clip") {
    update({ clip: e.target.value, time: 0 });
    return;
  }
  let n = 1;
  while (state.rig.clipNames.includes(`clip${n}`)) n++;
  replaceClip({ name: `clip${n}`, duration: 2, bones: {} });
  update({ clip: `clip${n}`, time: 0, playing: false });
});
$("scrub").addEventListener("input", (e) => scrub(Number(e.target.value) * duration()));
$("key").addEventListener("click", () => {
  if (!state.clip) return;
  const d = duration();
  const time = Math.min(d, ((state.time % d) + d) % d);
  replaceClip(keyPose(clipOf(state.rig, state.clip), state.pose, Number(time.toFixed(3)), $("interpolation").value));
});
$("play").addEventListener("click", () => update({ playing: !state.playing && Boolean(state.clip) }));
$("reset-pose").addEventListener("click", () => update({ pose: { bones: {} }, playing: false }));
$("skinning").addEventListener("change", (e) => attempt(() => {
  state.rig.skinning = e.target.value;
}));
$("weight-mode").addEventListener("change", (e) => {
  const weightOptions = { ...state.weightOptions, mode: e.target.value };
  attempt(() => {
    state.rig.computeWeights(weightOptions);
    update({ weightOptions });
    refreshRig(state.rig);
  });
});
$("delete-bone").addEventListener("click", () => {
  const name = state.selected;
  if (!name) return;
  const doomed = state.skeleton.bones.find((b) => b.name === name);
  const remaining = state.skeleton.bones
    .filter((b) => b.name !== name)
    .map((b) => (b.parent === name ? { ...b, parent: doomed.parent } : b))
    .map((b) => (b.parent === undefined ? (({ parent, ...rest }) => rest)(b) : b));
  // One undoable edit: drop the bone's keys from every clip, then the bone itself.
  attempt(() => {
    for (const clip of state.rig.toJSON().clips ?? []) {
      if (clip.bones?.[name]) {
        delete clip.bones[name];
        state.rig.setClip(clip);
      }
    }
    state.rig.setSkeleton({ bones: remaining });
    reweight(state.rig);
    refreshRig(state.rig);
  });
  select(null);
});

$("suggest-bones").addEventListener("click", () => {
  if (!state.rig) return;
  // One undoable edit: the suggested skeleton replaces the bones; clip keys of bones it
  // does not have are dropped (as deleting those bones would), and the pose is reset.
  attempt(() => {
    const skeleton = state.rig.suggestSkeleton();
    const names = new Set(skeleton.bones.map((b) => b.name));
    for (const clip of state.rig.toJSON().clips ?? []) {
      const bones = Object.fromEntries(Object.entries(clip.bones ?? {}).filter(([name]) => names.has(name)));
      state.rig.setClip({ ...clip, bones });
    }
    state.rig.setSkeleton(skeleton);
    reweight(state.rig);
    update({ pose: { bones: {} }, playing: false });
    refreshRig(state.rig);
  });
  select(null);
});

// A reload restores the autosaved work; the first visit opens the sample rig.
const saved = await loadWork().catch(() => undefined);
if (!saved || !(await openRigText(saved.name, saved.json))) {
  await loadSprite("t-rex.png", await decodeUrl(asset("t-rex.png")), { sample: true });
  update({ error: null });
}
requestAnimationFrame(frame);
// For tests and the console: the loaded core and the editor state.
globalThis.spriteRig = spriteRig;
globalThis.editor = { state, view, getBones: () => bones, getPositions: () => positions };
document.body.dataset.ready = "true";
