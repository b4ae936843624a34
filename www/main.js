// Editor bootstrap: loads the wasm core and the default sprite (with a sample skeleton and
// a looping clip, so the first visit shows a moving rig) and wires sources, tools, state,
// renderer, overlay and panels together.
import * as spriteRig from "../js/browser.js";
import { decodeBlob, decodeUrl, watchImageSources } from "./loader.js";
import { drawOverlay } from "./overlay.js";
import { loadWork, scheduleSave } from "./autosave.js";
import { installExportMenu } from "./export.js";
import { createHistory } from "./history.js";
import { renderBoneDetails, renderBonePanel, renderLayersPanel, renderMaskPanel, renderMeshPanel, renderStatus } from "./panels.js";
import { SpriteRenderer, boneColor } from "./render.js";
import { state, subscribe, update } from "./state.js";
import { clipOf, deleteKeysAt, keyPose, moveKeys, renderKeys } from "./timeline.js";
import { installTools } from "./tools.js";
import { cancelJob, runJob } from "./jobs.js";

const { Rig, maskFromRgba } = spriteRig;
const asset = (name) => new URL(`./assets/${name}`, import.meta.url);
const $ = (id) => document.getElementById(id);

const glCanvas = $("gl");
const overlay = $("overlay");
const overlayCtx = overlay.getContext("2d");
const renderer = new SpriteRenderer(glCanvas);

let positions = null; // posed vertices of layer 0, reused every frame
let layerPositions = []; // posed vertices per layer (layer 0's is `positions`)
const bitmaps = new Map(); // image name -> { png, bitmap }: decoded layer textures (png undefined for the sprite's own)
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

/** Sprites with more pixels than this are meshed and weighted in a worker. */
const config = { workerPixels: 1 << 20 };
const big = (sprite) => Boolean(sprite) && sprite.width * sprite.height > config.workerPixels;

/** Worker jobs started, to tell the newest. */
let workerJobs = 0;

/** Runs `job` in the worker with progress on the status line; rejects `CANCELLED` when
 * cancelled. A job that newer work replaced leaves the progress (and Cancel) to that. */
async function inWorker(job) {
  const n = ++workerJobs;
  update({ progress: 0, progressStage: "starting", error: null });
  try {
    return await runJob(job, (progress, progressStage) => {
      if (n === workerJobs) update({ progress, progressStage });
    });
  } finally {
    if (n === workerJobs) update({ progress: null, progressStage: null });
  }
}

/** Runs the rig edit `fn` as one undoable step (edits of one `group` in a row, one slider
 * drag, as one step: see history.js); on error shows it and keeps the state. */
function attempt(fn, group = null) {
  const before = state.rig?.save();
  try {
    fn();
    // An edit that changed nothing (a key of an unposed pose) is no undo step.
    const after = before === undefined ? undefined : state.rig.save();
    if (after !== before) {
      history.push(before, group, after);
      dropGoneLocks(before);
    }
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

/** The mesh options of the newest worker remesh still running (a slider moved meanwhile
 * builds on them, not on the rig's, or a quick second move would undo the first), and a
 * count of the jobs started, to tell the newest. */
let pendingMeshOptions = null;
let remeshJobs = 0;

/** No remesh pending: the sliders show the options the rig is meshed with. */
function settleMeshSliders() {
  pendingMeshOptions = null;
  showMeshOptions(state.meshOptions);
}

/** Remeshes (and re-weights) a large sprite's rig in the worker; a newer slider move
 * cancels an older job, and a result for a rig edited meanwhile is dropped. */
async function remeshInWorker(meshOptions, group) {
  const job = ++remeshJobs;
  pendingMeshOptions = meshOptions;
  const before = state.rig.save();
  let json;
  try {
    json = await inWorker({ kind: "remesh", json: before, meshOptions, weightOptions: state.weightOptions });
  } catch (error) {
    // Cancelled by the user, or failed: the sliders go back to the rig's mesh options (a
    // job a newer slider move cancelled leaves them to that move).
    if (job === remeshJobs) settleMeshSliders();
    if (error.code !== "CANCELLED") update({ error });
    return;
  }
  if (job === remeshJobs) pendingMeshOptions = null;
  // Edited meanwhile (the result is dropped), or a remesh that changed nothing (a slider
  // moved there and back): no undo step.
  if (state.rig.save() !== before || json === before) {
    if (job === remeshJobs) showMeshOptions(state.meshOptions);
    return;
  }
  rememberMeshOptions(before, state.meshOptions);
  rememberMeshOptions(json, meshOptions);
  history.push(before, group, json);
  const s = state.sprite;
  update({ meshOptions, mask: maskFromRgba(s.rgba, s.width, s.height, meshOptions.threshold) });
  restore(json);
  autosave();
}

/** The mesh options each recent document was meshed with (documents do not record them),
 * so undo and redo put the sliders back too. */
const meshOptionsOf = new Map();
function rememberMeshOptions(json, meshOptions) {
  meshOptionsOf.delete(json);
  meshOptionsOf.set(json, meshOptions);
  while (meshOptionsOf.size > 120) meshOptionsOf.delete(meshOptionsOf.keys().next().value);
}

/** The editor's mesh options for a rig document: its stored `options.mesh`, with the
 * largest triangle area as the spacing slider's interior spacing (area = spacing² √3 / 4). */
function meshOptionsOfDocument(doc) {
  const { maxArea, ...stored } = doc.options?.mesh ?? {};
  const options = { threshold: 128, tolerance: 1, minAngle: 25, ...stored };
  if (maxArea > 0) options.spacing = Math.sqrt((4 * maxArea) / Math.sqrt(3));
  return options;
}

/** Moves the mesh sliders to `meshOptions`. */
function showMeshOptions(meshOptions) {
  for (const [id, key, fallback] of [["threshold", "threshold", 128], ["tolerance", "tolerance", 1], ["min-angle", "minAngle", 25], ["spacing", "spacing", 0]]) {
    const value = meshOptions[key] ?? fallback;
    $(id).value = String(value);
    $(`${id}-value`).value = id === "spacing" ? (value > 0 ? `${value} px` : "auto") : String(value);
  }
}

/** Renames of locked bones to apply when a document is restored: undoing a rename (or
 * redoing it) moves its lock with it, as locks are not in documents. */
const lockRenames = new Map();
/** Locks to give back when a document is restored: those of its bones that went (deleted,
 * replaced, or undone) while they were locked. */
const lockReturns = new Map();

/** Drops the locks of bones the rig no longer has (a new bone of the same name is not
 * locked); coming back to the document `left` (by undo or redo) locks them again. */
function dropGoneLocks(left) {
  if (!state.locked.length || !state.rig) return;
  const names = new Set(state.rig.skeleton().bones.map((b) => b.name));
  const gone = state.locked.filter((b) => !names.has(b));
  if (!gone.length) return;
  lockReturns.delete(left);
  lockReturns.set(left, gone);
  while (lockReturns.size > 240) lockReturns.delete(lockReturns.keys().next().value);
  update({ locked: state.locked.filter((b) => names.has(b)) });
}

/** A new sprite or rig: no locks, and none to give back. */
function resetLocks() {
  lockRenames.clear();
  lockReturns.clear();
  update({ locked: [] });
}

/** Replaces the rig by the document `json` (an undo or redo snapshot; `left`, the document
 * it replaces, gets the locks of bones that `json` does not have when it comes back). */
function restore(json, left = null) {
  const rename = lockRenames.get(json);
  if (rename) update({ locked: state.locked.map((b) => (b === rename[0] ? rename[1] : b)) });
  const rig = Rig.fromJSON(json);
  const previous = state.rig;
  const meshOptions = meshOptionsOf.get(json);
  if (meshOptions && state.sprite) {
    const s = state.sprite;
    update({ meshOptions, mask: maskFromRgba(s.rgba, s.width, s.height, meshOptions.threshold) });
    showMeshOptions(meshOptions);
  }
  update({ rig, playing: false });
  refreshRig(rig);
  if (left !== null) dropGoneLocks(left);
  // Used once: a later return to this document (the user unlocked the bone since) must not
  // lock it again; going away from it again records what to give back anew (dropGoneLocks).
  const returns = lockReturns.get(json);
  lockReturns.delete(json);
  const returning = returns?.filter((b) => state.skeleton.bones.some((bone) => bone.name === b) && !state.locked.includes(b));
  if (returning?.length) update({ locked: [...state.locked, ...returning] });
  // A bone renamed or deleted by the step undone is no longer there to stay selected.
  if (state.selected && !state.skeleton.bones.some((b) => b.name === state.selected)) update({ selected: null });
  previous?.free();
}

function undoRedo(direction) {
  if (!state.rig) return;
  // A focused slider is not refreshed by the panels (not to fight a drag): let go of it.
  if (document.activeElement?.type === "range") document.activeElement.blur();
  const current = state.rig.save();
  const json = direction === "undo" ? history.undo(current) : history.redo(current);
  if (json) {
    restore(json, current);
    autosave();
  }
}

/** Reads mesh, weights and quality back from the rig after it changed. */
function refreshRig(rig) {
  const mesh = rig.mesh();
  positions = new Float32Array(mesh.positions);
  renderer.setMesh(mesh);
  // Every other layer: its mesh, and its image as a texture (decoded once per image).
  const doc = rig.toJSON();
  renderer.setLayerCount(doc.layers.length);
  layerPositions = doc.layers.map((layer, i) => {
    if (i === 0) return positions;
    const m = rig.mesh(i);
    renderer.setMesh(m, i);
    textureFor(doc, layer.image, i);
    return new Float32Array(m.positions);
  });
  if (doc.layers[0]?.image && state.sprite?.bitmap) bitmaps.set(doc.layers[0].image, { png: undefined, bitmap: state.sprite.bitmap });
  // The document leaves out defaults (visible, draw order 0).
  update({ layers: doc.layers.map(({ name, visible, drawOrder, bones }) => ({ name, visible: visible !== false, drawOrder: drawOrder ?? 0, bones: bones ?? null })) });
  // The weighting mode the document was last weighted with (undo brings it back too).
  const mode = doc.options?.weights?.mode;
  if (mode && mode !== state.weightOptions.mode) update({ weightOptions: { ...state.weightOptions, mode } });
  const skeleton = rig.skeleton();
  update({ rig, mesh, quality: rig.quality(), weights: rig.weights(), skeleton, pose: poseFor(state.pose, skeleton), clip: clipFor(rig), error: null });
  refreshHeat();
}

/** The selected clip while the rig still has it, else the rig's first clip (or null). */
const clipFor = (rig) => (rig.clipNames.includes(state.clip) ? state.clip : (rig.clipNames[0] ?? null));

/** `pose` without the bones `skeleton` no longer has (deleted, or renamed by an undo). */
function poseFor(pose, skeleton) {
  const names = new Set(skeleton.bones.map((b) => b.name));
  const kept = Object.entries(pose.bones ?? {}).filter(([name]) => names.has(name));
  return kept.length === Object.keys(pose.bones ?? {}).length ? pose : { ...pose, bones: Object.fromEntries(kept) };
}

/** Puts the bitmap of image `name` on layer `i` (decoding the document's PNG once). */
function textureFor(doc, name, i) {
  const png = doc.images?.find((img) => img.name === name)?.png;
  // By content too: an undo and a new image under the same name must not show the old one.
  const known = bitmaps.get(name);
  if (known && (known.png === undefined || known.png === png)) {
    renderer.setImage(known.bitmap, i);
    return;
  }
  if (!png) return;
  const bytes = Uint8Array.from(atob(png), (c) => c.charCodeAt(0));
  createImageBitmap(new Blob([bytes], { type: "image/png" }), { premultiplyAlpha: "none", colorSpaceConversion: "none" })
    .then((bitmap) => {
      bitmaps.set(name, { png, bitmap });
      if (renderer.layers.length > i) renderer.setImage(bitmap, i);
    })
    .catch((error) => update({ error }));
}

/** Hands the rig the locked bones that still exist: re-weighting keeps their (painted)
 * weights. */
function syncLocks(rig) {
  const names = new Set(rig.skeleton().bones.map((b) => b.name));
  rig.lockedBones = state.locked.filter((b) => names.has(b));
}

/** Recomputes weights when there are bones (automatic after every bone change). */
function reweight(rig) {
  syncLocks(rig);
  if (rig.skeleton().bones.length) rig.computeWeights(state.weightOptions);
}

function refreshHeat() {
  for (let i = 0; i < renderer.layers.length; i++) {
    const n = (layerPositions[i]?.length ?? 0) / 2;
    let weights = null;
    if (state.mode === "weights" && state.rig) {
      try {
        weights = i === 0 ? state.weights : state.rig.weights(i);
      } catch {
        weights = null; // a layer without weights yet shows no colours
      }
    }
    layerHeat(i, weights, n);
  }
}

/** Colours of layer `i` in weights mode: the selected bone's heat, or every bone's colour. */
function layerHeat(i, weights, n) {
  if (!weights || !n) {
    renderer.setHeat(null, n, i);
    return;
  }
  const { selected } = state;
  const k = weights.influences;
  if (state.heatView === "all") {
    // Every bone's colour, mixed by its weight.
    const palette = state.skeleton.bones.map((_, b) => boneColor(b));
    const colors = new Float32Array(n * 3);
    for (let v = 0; v < n; v++) {
      for (let j = 0; j < k; j++) {
        const w = weights.values[v * k + j];
        const c = palette[weights.bones[v * k + j]];
        if (!w || !c) continue;
        colors[3 * v] += w * c[0];
        colors[3 * v + 1] += w * c[1];
        colors[3 * v + 2] += w * c[2];
      }
    }
    renderer.setColors(colors, n, i);
    return;
  }
  const index = state.skeleton.bones.findIndex((b) => b.name === selected);
  const heat = new Float32Array(n);
  for (let v = 0; v < n; v++) {
    for (let j = 0; j < k; j++) if (weights.bones[v * k + j] === index) heat[v] += weights.values[v * k + j];
  }
  renderer.setHeat(heat, n, i);
}

/** A bone end being dragged in bones mode: the document and skeleton before the drag. */
let moving = null;
/** How long the last live re-weighting took, ms. */
let reweightMs = 0;

/** A brush stroke: the document before it (one undo step for the whole stroke). */
let stroke = null;

function paintAt([x, y]) {
  const name = state.selected;
  if (!name || !state.rig || !state.weights) return;
  if (state.locked.includes(name)) {
    update({ error: Object.assign(new Error(`the weights of "${name}" are locked`), { code: "LOCKED" }) });
    return;
  }
  const { op, radius, strength } = state.brush;
  const request = { bone: name, x, y, radius, strength, locked: state.locked.filter((b) => b !== name) };
  if (op === "set" || op === "clear") Object.assign(request, { op: "set", value: op === "set" ? 1 : 0 });
  else request.op = op;
  try {
    state.rig.paintWeights(request);
    update({ weights: state.rig.weights(), error: null });
    refreshHeat();
  } catch (error) {
    update({ error });
  }
}

/** Loads (sprites and rig documents) asked for and begun: the newest one asked for wins,
 * and one that a newer load overtook while it awaited something is dropped. */
let loadsAsked = 0;
let loadsBegun = 0;
const askLoad = () => ++loadsAsked;

/** Begins the load asked for as `asked` once its input is read: 0 when a newer load was
 * asked for meanwhile, else its number. Work still running for the rig it replaces (a
 * large sprite meshing, a remesh) is cancelled, and the mesh sliders settle. */
function beginLoad(asked) {
  if (asked !== loadsAsked) return 0;
  cancelJob({ superseded: true });
  remeshJobs++; // a remesh cancelled here leaves the sliders alone
  settleMeshSliders();
  update({ loading: null });
  return ++loadsBegun;
}
/** Whether a newer load has begun since `load`. */
const overtaken = (load) => load !== loadsBegun;
/** Whether load ticket `ticket` is still the newest asked for. */
const isNewest = (ticket) => ticket === loadsAsked;

/** Loads a sprite as load `load` (see beginLoad); false when a newer load overtook it. */
async function loadSprite(name, decoded, { sample = false, load = beginLoad(askLoad()) } = {}) {
  const sprite = { name, ...decoded };
  if (overtaken(load)) return false;
  // A large sprite is meshed in the worker; the page keeps drawing meanwhile (the mesh
  // sliders wait: a remesh of the rig on screen would cancel the load).
  let rig;
  if (big(sprite)) {
    update({ loading: name });
    let json;
    try {
      json = await inWorker({ kind: "load", rgba: sprite.rgba, width: sprite.width, height: sprite.height, meshOptions: state.meshOptions });
    } finally {
      if (!overtaken(load)) update({ loading: null });
    }
    if (overtaken(load)) return false;
    rig = Rig.fromJSON(json);
  } else rig = Rig.fromRgba(sprite.rgba, sprite.width, sprite.height, state.meshOptions);
  if (sample) {
    rig.setSkeleton(await (await fetch(asset("t-rex.skeleton.json"))).json());
    for (const clip of await (await fetch(asset("t-rex.clips.json"))).json()) rig.setClip(clip);
    if (overtaken(load)) {
      rig.free();
      return false;
    }
  }
  resetLocks();
  reweight(rig);
  history.clear();
  const previous = state.rig;
  bitmaps.clear();
  renderer.setImage(sprite.bitmap);
  update({ rig, sprite, mask: maskFromRgba(sprite.rgba, sprite.width, sprite.height, state.meshOptions.threshold), pose: { bones: {} }, selected: null, clip: null, time: 0, playing: sample });
  refreshRig(rig);
  // Freed only once nothing refers to it any more.
  previous?.free();
  autosave();
  return "opened";
}

/** Remeshes with the mesh options `changes`; the edits of one `group` (a slider drag) in a
 * row are one undo step. */
function remesh(changes, group = null) {
  // A large sprite still loading replaces this rig: the move would only cancel the load.
  if (state.loading) {
    showMeshOptions(pendingMeshOptions ?? state.meshOptions);
    return;
  }
  const meshOptions = { ...(pendingMeshOptions ?? state.meshOptions), ...changes };
  if (big(state.sprite)) {
    remeshInWorker(meshOptions, group);
    return;
  }
  rememberMeshOptions(state.rig.save(), state.meshOptions);
  const done = attempt(() => {
    state.rig.remesh(meshOptions);
    reweight(state.rig);
    const s = state.sprite;
    update({ meshOptions, mask: maskFromRgba(s.rgba, s.width, s.height, meshOptions.threshold) });
    refreshRig(state.rig);
  }, group);
  if (done) rememberMeshOptions(state.rig.save(), meshOptions);
  else showMeshOptions(state.meshOptions); // refused (e.g. too many vertices): as before
}

function setSkeleton(skeleton) {
  attempt(() => {
    const limits = subtreeLimits(skeleton);
    state.rig.setSkeleton(skeleton);
    for (const [i, bones] of limits) state.rig.setLayerBones(i, bones);
    reweight(state.rig);
    refreshRig(state.rig);
  });
}

/** The layers limited to one bone and below (the Layers panel's choice: the bone first,
 * as boneAndBelow lists them) whose bones differ under `skeleton`, each as
 * `[layer, bones]`: a bone added below that bone, or moved in or out by a new parent,
 * moves the layer or stops moving it as the panel says. */
function subtreeLimits(skeleton) {
  const same = (a, b) => a.length === b.length && a.every((n) => b.includes(n));
  const out = [];
  state.layers.forEach((layer, i) => {
    const root = layer.bones?.[0];
    if (!root || !skeleton.bones.some((b) => b.name === root) || !same(layer.bones, boneAndBelow(root))) return;
    const bones = boneAndBelow(root, skeleton);
    if (!same(bones, layer.bones)) out.push([i, bones]);
  });
  return out;
}

/** Re-weights the layers `layers` (indices) of the rig; every other layer keeps its weights,
 * painted ones included. */
function reweightLayers(layers) {
  const rig = state.rig;
  syncLocks(rig);
  if (!rig.skeleton().bones.length) return;
  // The core weights these layers only: the others keep their weights, painted ones
  // included, with their vertices no bone reaches. Layers without weights yet are weighted
  // too, as a full weighting would.
  const chosen = [];
  for (let i = 0; i < rig.layerCount; i++) if (layers.includes(i) || !rig.weights(i)) chosen.push(i);
  rig.computeLayerWeights(chosen, state.weightOptions);
}

/** The pose on screen: the clip at the playhead, or the edited pose. */
function currentPose() {
  // Bones mode edits the skeleton itself, and weights mode paints the rest mesh (the brush
  // works in rest positions): both shown at rest (Spine's setup mode).
  if (state.mode === "bones" || state.mode === "weights") return { bones: {} };
  if (state.playing && state.clip) return state.rig.sampleClip(state.clip, state.time);
  return state.pose;
}

function frame(now) {
  const dt = frame.last === undefined ? 0 : (now - frame.last) / 1000;
  frame.last = now;
  if (state.rig && state.mesh) {
    if (state.playing && state.clip) {
      // Playing loops: the time stays in [0, duration), so a pause keeps it as shown.
      const d = duration();
      state.time = (((state.time + dt) % d) + d) % d;
      $("scrub").value = String(state.time / d);
      $("time").value = `${state.time.toFixed(2)} s`;
    }
    const pose = currentPose();
    try {
      const visible = [];
      const order = stageOrder();
      // While the clip plays its draw-order keys reorder the layers: the panel follows, but
      // not while one of its controls has the focus (a rebuild would take it away, and close
      // an open bones list); it catches up on the first frame after.
      if (order.join() !== renderLayers.shown && !$("layers").contains(document.activeElement)) renderLayers(state);
      for (const i of order) {
        if (state.layers?.[i]?.visible === false || !layerPositions[i]) continue;
        state.rig.skin(pose, i, layerPositions[i]);
        visible.push({ index: i, positions: layerPositions[i] });
      }
      frame.visible = visible;
      bones = state.rig.poseBones(pose);
    } catch (error) {
      update({ error, playing: false });
    }
    const v = view();
    renderer.wireframe = state.showWireframe;
    renderer.drawLayers(frame.visible ?? [], v);
    drawOverlay(overlayCtx, {
      view: v,
      positions,
      bones,
      skeleton: state.skeleton,
      selected: state.selected,
      draft,
      unreachable: state.weights?.unreachable,
    });
  }
  requestAnimationFrame(frame);
}

/**
 * Layer indices back to front as the stage draws them: in pose mode with a clip chosen, the
 * clip's draw order at the playhead (its draw-order keys, as the Spine export plays them);
 * otherwise, and in bones and weights mode (the setup pose), the rig's own.
 */
function stageOrder() {
  if (clipOrders()) return state.rig.clipDrawOrder(state.clip, playhead(), state.playing);
  return state.rig.drawOrder();
}

/** Whether the stage draws the clip's draw order (pose mode with a clip chosen). */
const clipOrders = () => state.mode !== "bones" && state.mode !== "weights" && Boolean(state.clip) && state.rig.clipNames.includes(state.clip);

/** Duration of the current clip in seconds (1 when there is none). The rig's own count, not
 * the clip JSON: the stage asks every frame, and the document is large. */
const duration = () => (state.clip && state.rig.clipNames.includes(state.clip) && state.rig.clipDuration(state.clip)) || 1;

/** The playhead in [0, duration]: playing, the clip loops; paused, it stays where it was
 * put (clamped: the key at the clip's end is at its end, not at its start). */
/** The playhead rounded to the millisecond keys are written at, never past the clip's end:
 * the duration the core reports is an f32 (2.0006 rounds up to 2.001, which the clip refuses
 * as a key time), so the clip document's own duration bounds it. */
function keyTime() {
  const t = Number(playhead().toFixed(3));
  const end = clipOf(state.rig, state.clip)?.duration;
  return Number.isFinite(end) ? Math.min(end, t) : t;
}

function playhead() {
  const d = duration();
  return state.playing ? ((state.time % d) + d) % d : Math.min(d, Math.max(0, state.time));
}

/** Pauses at `time` with the clip's pose there, ready to edit and key. */
function scrub(time) {
  const pose = state.clip ? state.rig.sampleClip(state.clip, time, false) : state.pose;
  update({ time, pose, playing: false });
}

/** Pauses with the frame on screen as the pose edits (and keys) build on. */
function pause() {
  if (!state.playing || !state.clip) return;
  const time = playhead();
  update({ playing: false, time, pose: state.rig.sampleClip(state.clip, time) });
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
  // With no clip chosen, a placeholder is: choosing "+ new clip" is then a change.
  const wanted = [...(s.clip ? [] : [""]), ...names, "+ new clip"];
  if (select.options.length !== wanted.length || [...select.options].some((o, i) => o.value !== wanted[i])) {
    select.replaceChildren(...wanted.map((n) => Object.assign(document.createElement("option"), { value: n, textContent: n || "no clip", disabled: !n })));
  }
  select.value = s.clip ?? "";
  const t = s.rig ? playhead() : 0;
  if (document.activeElement !== $("scrub")) $("scrub").value = String(t / duration());
  $("time").value = `${t.toFixed(2)} s`;
  if (s.rig && s.clip) renderKeys($("keys"), clipOf(s.rig, s.clip), {
      onScrub: scrub,
      onDelete: (time) => replaceClip(deleteKeysAt(clipOf(state.rig, state.clip), time)),
      onMove: (time) => replaceClip(moveKeys(clipOf(state.rig, state.clip), time, keyTime())),
    });
  else $("keys").replaceChildren();
}

/** A bone and every bone below it in `skeleton`, by name. */
function boneAndBelow(name, skeleton = state.skeleton) {
  const out = [name];
  // Each bone once: a parent loop in a skeleton the core has not checked yet ends here.
  const seen = new Set(out);
  for (let i = 0; i < out.length; i++) {
    for (const b of skeleton.bones) {
      if (b.parent === out[i] && !seen.has(b.name)) {
        seen.add(b.name);
        out.push(b.name);
      }
    }
  }
  return out;
}

const layerHandlers = {
  onVisible: (i, visible) =>
    attempt(() => {
      state.rig.setLayerDisplay(i, state.layers[i].drawOrder, visible);
      refreshRig(state.rig);
    }),
  onMove: (i, direction) => {
    // The panel disables this while the clip's draw-order keys decide the order.
    if (clipKeysOrder()) return;
    attempt(() => {
      // Draw order back to front; swap the layer with its neighbour, then number them.
      const order = Array.from(state.rig.drawOrder());
      const p = order.indexOf(i);
      const q = p + direction;
      if (q < 0 || q >= order.length) return;
      [order[p], order[q]] = [order[q], order[p]];
      order.forEach((layer, rank) => state.rig.setLayerDisplay(layer, rank, state.layers[layer].visible));
      refreshRig(state.rig);
    });
  },
  onBones: (i, bone) =>
    attempt(() => {
      state.rig.setLayerBones(i, bone ? boneAndBelow(bone) : null);
      // Only this layer needs weights: the others keep theirs, painted ones included.
      reweightLayers([i]);
      refreshRig(state.rig);
    }),
};

/** Whether the stage draws a clip with draw-order keys: they, not the layers' own order,
 * decide the order (pose mode). Read once per rig, clip and clip edit (documents are large). */
function clipKeysOrder() {
  if (!clipOrders()) return false;
  const at = [state.rig, state.clip, state.clipVersion];
  const known = clipKeysOrder.known;
  if (!known || at.some((v, i) => v !== known.at[i])) clipKeysOrder.known = { at, keyed: (clipOf(state.rig, state.clip)?.drawOrder?.length ?? 0) > 0 };
  return clipKeysOrder.known.keyed;
}

/** The Layers panel, in the order the stage draws (see stageOrder). */
function renderLayers(s) {
  const order = s.rig ? Array.from(stageOrder()) : [];
  renderLayersPanel($("layers"), s, { order, keyed: s.rig ? clipKeysOrder() : false }, layerHandlers);
  renderLayers.shown = order.join();
}

const MESH_SLIDERS = ["threshold", "tolerance", "min-angle", "spacing"];

subscribe((s) => {
  renderTimeline(s);
  renderMaskPanel($("mask-info"), s);
  renderMeshPanel($("mesh-info"), $("warnings"), s);
  renderBonePanel($("bones"), s, (name) => select(name));
  renderLayers(s);
  for (const id of MESH_SLIDERS) {
    $(id).disabled = Boolean(s.loading);
    if (s.loading) $(id).title = `waits for ${s.loading} to load`;
    else $(id).removeAttribute("title");
  }
  renderBoneDetails({ box: $("bone-details"), name: $("bone-name"), parent: $("bone-parent"), smoothness: $("bone-smoothness"), smoothnessValue: $("bone-smoothness-value"), lock: $("brush-lock") }, s);
  renderStatus($("status"), s);
  $("play").textContent = s.playing ? "Pause" : "Play";
  $("cancel").hidden = s.progress === null;
  $("play").disabled = !s.clip;
  if (s.rig) $("skinning").value = s.rig.skinning;
  $("weight-mode").value = s.weightOptions.mode ?? "geodesic";
});

function select(name) {
  update({ selected: name });
  refreshHeat();
}

installTools(overlay, {
  getState: () => state,
  getView: view,
  getBones: () => bones,
  getPose: () => currentPose(),
  onSelect: select,
  onPose: (name, change) => {
    const base = state.playing ? currentPose() : state.pose;
    const pose = { bones: { ...base.bones, [name]: { ...(base.bones[name] ?? {}), ...change } } };
    update({ pose, playing: false });
  },
  onDraft: (d) => {
    draft = d;
  },
  onPaintStart: () => {
    stroke = state.rig?.save() ?? null;
  },
  onPaint: paintAt,
  onPaintEnd: () => {
    if (stroke !== null && state.rig && state.rig.save() !== stroke) {
      history.push(stroke);
      autosave();
    }
    stroke = null;
  },
  onMoveEnd: (name, which, point, done) => {
    // Moving a bone's head or tail (bones mode): the weights follow live while that is
    // fast (the last update under 30 ms), else once on release; one undo step.
    if (!state.rig) return;
    // A drag left unfinished (or of a bone gone since) is no base for this one.
    if (moving !== null && !moving.skeleton.bones.some((b) => b.name === name)) moving = null;
    if (moving === null) moving = { before: state.rig.save(), skeleton: structuredClone(state.skeleton) };
    const skeleton = { bones: moving.skeleton.bones.map((b) => (b.name === name ? { ...b, [which]: point.map((v) => Math.round(v * 100) / 100) } : b)) };
    const bone = skeleton.bones.find((b) => b.name === name);
    if (done || reweightMs < 30) {
      try {
        const t0 = performance.now();
        // moveBone re-weights only what the bone changes when it can (same result).
        syncLocks(state.rig);
        if (state.rig.skeleton().bones.length && state.weights) state.rig.moveBone(name, bone.head, bone.tail);
        else {
          state.rig.setSkeleton(skeleton);
          reweight(state.rig);
        }
        refreshRig(state.rig);
        // The whole update counts (refreshRig reads the document back), not only the weights.
        reweightMs = performance.now() - t0;
        draft = null;
      } catch (error) {
        update({ error });
      }
    } else {
      draft = { head: bone.head, tail: bone.tail };
    }
    if (done) {
      if (state.rig.save() !== moving.before) {
        history.push(moving.before);
        autosave();
      }
      moving = null;
      draft = null;
    }
  },
  onIk: (name, target) => {
    // Alt-drag: the bone and its parent (when there is one) reach for the pointer.
    const bone = state.skeleton.bones.find((b) => b.name === name);
    const chain = bone?.parent ? [bone.parent, name] : [name];
    try {
      const pose = state.rig.solveIk(state.playing ? currentPose() : state.pose, { bones: chain, target });
      update({ pose, playing: false, error: null });
    } catch (error) {
      update({ error });
    }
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
    const asked = askLoad();
    let load = 0;
    try {
      const decoded = await decodeBlob(file);
      load = beginLoad(asked);
      if (load) await loadSprite(file.name, decoded, { load });
    } catch (error) {
      // A newer sprite or rig was asked for (or replaced this one): its outcome is what counts.
      if (asked !== loadsAsked || (load && overtaken(load))) return;
      if (error.code === "CANCELLED" && !error.superseded) return; // the user's Cancel: the previous rig stays
      update({ error: error.code ? error : Object.assign(new Error(`could not open ${file.name}: ${error.message}`), { code: "BAD_IMAGE" }) });
    }
  },
});

/** Mesh slider gestures (a change event ends one, a pointer or key press starts one): the
 * input events of one drag share a number, and so make one undo step. */
let sliderDrags = 0;
const dragGroup = (id) => `${id}#${sliderDrags}`;
// A gesture's start opens a group too: a drag that ends where it began fires no change, and
// its steps would otherwise merge with the next drag's.
for (const id of MESH_SLIDERS) {
  for (const type of ["change", "pointerdown", "keydown"]) $(id).addEventListener(type, () => sliderDrags++);
}

for (const [id, key, parse] of [
  ["threshold", "threshold", Number],
  ["tolerance", "tolerance", Number],
  ["min-angle", "minAngle", Number],
]) {
  $(id).addEventListener("input", (event) => {
    $(`${id}-value`).value = event.target.value;
    if (state.rig) remesh({ [key]: parse(event.target.value) }, dragGroup(id));
  });
}

$("add-layer").addEventListener("change", async (e) => {
  const file = e.target.files?.[0];
  e.target.value = "";
  if (!file || !state.rig) return;
  // A sprite or rig opened while the file is read replaces the rig the layer was asked for:
  // the layer is not added to that one (an undo meanwhile is the same work: it is).
  const load = loadsBegun;
  try {
    // PNG bytes as they are; anything else the browser decodes is re-encoded as PNG.
    let bytes = new Uint8Array(await file.arrayBuffer());
    const isPng = bytes[0] === 0x89 && bytes[1] === 0x50 && bytes[2] === 0x4e && bytes[3] === 0x47;
    if (!isPng) {
      const { bitmap } = await decodeBlob(file);
      const canvas = Object.assign(document.createElement("canvas"), { width: bitmap.width, height: bitmap.height });
      canvas.getContext("2d").drawImage(bitmap, 0, 0);
      bytes = new Uint8Array(await (await new Promise((done) => canvas.toBlob(done, "image/png"))).arrayBuffer());
    }
    if (overtaken(load)) return;
    const taken = new Set(state.layers.map((l) => l.name));
    let name = file.name;
    for (let n = 2; taken.has(name); n++) name = `${file.name} (${n})`;
    attempt(() => {
      // Only the new layer needs weights: the others keep theirs, painted ones included.
      reweightLayers([state.rig.addLayerPng(name, bytes)]);
      refreshRig(state.rig);
    });
  } catch (error) {
    if (overtaken(load)) return;
    update({ error: error.code ? error : Object.assign(new Error(`could not open ${file.name}: ${error.message}`), { code: "BAD_IMAGE" }) });
  }
});

$("spacing").addEventListener("input", (event) => {
  const value = Number(event.target.value);
  $("spacing-value").value = value > 0 ? `${value} px` : "auto";
  // 0 means automatic interior spacing (the core's default).
  if (state.rig) remesh({ spacing: value > 0 ? value : undefined }, dragGroup("spacing"));
});

$("wireframe").addEventListener("change", (e) => update({ showWireframe: e.target.checked }));
for (const radio of document.querySelectorAll("input[name=mode]")) {
  radio.addEventListener("change", (e) => {
    update({ mode: e.target.value });
    refreshHeat();
  });
}
$("undo").addEventListener("click", () => undoRedo("undo"));
$("redo").addEventListener("click", () => undoRedo("redo"));
/** Fields whose own Ctrl+Z undoes their text (the browser's), not the rig. */
const TEXT_FIELDS = "input[type=text], input[type=number], input[type=search], textarea";

window.addEventListener("keydown", (event) => {
  if ((event.ctrlKey || event.metaKey) && event.key.toLowerCase() === "z" && !event.target.closest?.(TEXT_FIELDS)) {
    event.preventDefault();
    undoRedo(event.shiftKey ? "redo" : "undo");
    return;
  }
  // Single keys, except while typing in a field.
  if (event.ctrlKey || event.metaKey || event.altKey || event.target.closest?.("input[type=text], select, textarea")) return;
  const setMode = (mode) => {
    document.querySelector(`input[name=mode][value=${mode}]`).checked = true;
    update({ mode });
    refreshHeat();
  };
  const actions = {
    1: () => setMode("pose"),
    2: () => setMode("bones"),
    3: () => setMode("weights"),
    " ": () => $("play").click(),
    k: () => $("key").click(),
    Delete: () => $("delete-bone").click(),
    Backspace: () => $("delete-bone").click(),
    w: () => $("wireframe").click(),
    r: () => $("reset-pose").click(),
    "?": () => ($("help").open ? $("help").close() : $("help").showModal()),
  };
  const action = actions[event.key] ?? actions[event.key.toLowerCase()];
  if (action) {
    event.preventDefault();
    action();
  }
});
$("help-button").addEventListener("click", () => $("help").showModal());
$("cancel").addEventListener("click", () => cancelJob());

// Weights view and brush.
$("heat-view").addEventListener("change", (e) => {
  update({ heatView: e.target.value });
  refreshHeat();
});
$("brush-op").addEventListener("change", (e) => update({ brush: { ...state.brush, op: e.target.value } }));
for (const [id, key] of [["brush-radius", "radius"], ["brush-strength", "strength"]]) {
  $(id).addEventListener("input", (e) => {
    $(`${id}-value`).value = e.target.value;
    update({ brush: { ...state.brush, [key]: Number(e.target.value) } });
  });
}
$("brush-lock").addEventListener("change", (e) => {
  const name = state.selected;
  if (!name) return;
  const locked = state.locked.filter((b) => b !== name);
  if (e.target.checked) locked.push(name);
  update({ locked });
});

// The selected bone: rename, reparent, smoothness. Renaming rewrites the document (clips
// and layers name bones) and goes through the core's validation like an opened file.
function editDocument(change) {
  const before = state.rig.save();
  let rig;
  try {
    const doc = JSON.parse(before);
    change(doc);
    rig = Rig.fromJSON(JSON.stringify(doc));
  } catch (error) {
    update({ error });
    return false;
  }
  history.push(before);
  const previous = state.rig;
  update({ rig });
  // Names only changed: the weights (stored by bone index) stay, painted ones included.
  refreshRig(rig);
  previous.free();
  autosave();
  return true;
}
$("bone-name").addEventListener("change", (e) => {
  const from = state.selected;
  const to = e.target.value.trim();
  if (!from || !to || to === from) return;
  if (state.skeleton.bones.some((b) => b.name === to)) {
    update({ error: Object.assign(new Error(`a bone named "${to}" already exists`), { code: "BAD_SKELETON" }) });
    e.target.value = from;
    return;
  }
  const posed = state.pose; // the refresh drops the old name's pose; it is carried over below
  const renamed = editDocument((doc) => {
    for (const b of doc.skeleton.bones) {
      if (b.name === from) b.name = to;
      if (b.parent === from) b.parent = to;
    }
    for (const clip of doc.clips ?? []) {
      if (clip.bones?.[from]) {
        clip.bones[to] = clip.bones[from];
        delete clip.bones[from];
      }
    }
    for (const layer of doc.layers ?? []) if (layer.bones) layer.bones = layer.bones.map((b) => (b === from ? to : b));
  });
  if (renamed) {
    lockRenames.set(history.lastUndo, [to, from]);
    lockRenames.set(state.rig.save(), [from, to]);
    while (lockRenames.size > 240) lockRenames.delete(lockRenames.keys().next().value);
    const pose = posed.bones[from] ? { bones: Object.fromEntries(Object.entries(posed.bones).map(([k, v]) => [k === from ? to : k, v])) } : posed;
    update({ pose, locked: state.locked.map((b) => (b === from ? to : b)) });
    select(to);
  } else e.target.value = from;
});
$("bone-parent").addEventListener("change", (e) => {
  const name = state.selected;
  if (!name) return;
  const parent = e.target.value;
  const skeleton = { bones: state.skeleton.bones.map((b) => (b.name !== name ? b : parent ? { ...b, parent } : (({ parent: _, ...rest }) => rest)(b))) };
  // Weights do not depend on parents: the core keeps them when only a parent changes,
  // painted ones included, with the vertices no bone reaches and the cache that moves a bone.
  // Only a layer limited to a bone and below whose bones the new parent changes is weighted
  // again.
  attempt(() => {
    const limits = subtreeLimits(skeleton);
    state.rig.setSkeleton(skeleton);
    for (const [i, bones] of limits) state.rig.setLayerBones(i, bones);
    if (limits.length) reweightLayers(limits.map(([i]) => i));
    refreshRig(state.rig);
  });
});
$("bone-smoothness").addEventListener("change", (e) => {
  const name = state.selected;
  if (!name) return;
  const value = Number(e.target.value);
  setSkeleton({ bones: state.skeleton.bones.map((b) => (b.name !== name ? b : value > 0 ? { ...b, smoothness: value } : (({ smoothness: _, ...rest }) => rest)(b))) });
});
$("bone-smoothness").addEventListener("input", (e) => {
  $("bone-smoothness-value").value = Number(e.target.value) > 0 ? `${e.target.value} px` : "default";
});

/** The name of the work without its extension: `dino.png` and `dino.rig.json` are `dino`. */
const baseName = () => (state.sprite?.name ?? "sprite").replace(/\.[^.]*$/, "").replace(/\.rig$/, "");

$("save-rig").addEventListener("click", () => {
  if (!state.rig) return;
  const blob = new Blob([state.rig.save()], { type: "application/json" });
  const link = Object.assign(document.createElement("a"), { href: URL.createObjectURL(blob), download: `${baseName()}.rig.json` });
  link.click();
  URL.revokeObjectURL(link.href);
});

installExportMenu($("export"), {
  getRig: () => state.rig,
  getName: baseName,
  onError: (error) => update({ error }),
});

/** Opens a rig document: validated by the core first; on any error nothing changes. */
async function openRig(file) {
  const asked = askLoad();
  return openRigText(file.name, await file.text(), asked);
}

/** Opens the rig document `text` (load `asked`, see beginLoad): "opened", "refused" (shown
 * as the error; nothing changes) or "overtaken" (a newer load was asked for: silently
 * dropped, its refusal too). */
async function openRigText(name, text, asked = askLoad()) {
  const file = { name };
  const refuse = (error) => {
    if (asked !== loadsAsked) return "overtaken";
    update({ error });
    return "refused";
  };
  let rig;
  try {
    rig = Rig.fromJSON(text);
  } catch (error) {
    return refuse(error);
  }
  const doc = rig.toJSON();
  const image = doc.images?.find((i) => i.name === doc.layers[0]?.image);
  if (!image?.png) {
    rig.free();
    return refuse(Object.assign(new Error(`${file.name}: the rig has no embedded image to show`), { code: "BAD_DOCUMENT" }));
  }
  const load = beginLoad(asked);
  const bytes = Uint8Array.from(atob(image.png), (c) => c.charCodeAt(0));
  let decoded = null;
  try {
    decoded = load ? await decodeBlob(new Blob([bytes], { type: "image/png" })) : null;
  } catch (error) {
    rig.free();
    return load && !overtaken(load) ? refuse(Object.assign(new Error(`${file.name}: its image cannot be shown: ${error.message}`), { code: "BAD_IMAGE" })) : "overtaken";
  }
  if (!load || overtaken(load)) {
    rig.free();
    return "overtaken";
  }
  history.clear();
  resetLocks();
  const previous = state.rig;
  bitmaps.clear();
  renderer.setImage(decoded.bitmap);
  // The options it was meshed with, so the sliders show them and the next move builds on them.
  const meshOptions = meshOptionsOfDocument(doc);
  showMeshOptions(meshOptions);
  rememberMeshOptions(rig.save(), meshOptions);
  update({ rig, sprite: { name: file.name, ...decoded }, meshOptions, mask: maskFromRgba(decoded.rgba, decoded.width, decoded.height, meshOptions.threshold), pose: { bones: {} }, selected: null, clip: null, time: 0, playing: rig.clipNames.length > 0 });
  refreshRig(rig);
  previous?.free();
  autosave();
  return "opened";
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
  // While playing, the pose on screen is keyed (and stays, paused, as Pause leaves it).
  pause();
  replaceClip(keyPose(clipOf(state.rig, state.clip), state.pose, keyTime(), $("interpolation").value));
});
$("play").addEventListener("click", () => {
  // Paused, the frame at the playhead stays on screen and is the pose edits build on.
  if (state.playing && state.clip) pause();
  else update({ playing: Boolean(state.clip) });
});
$("reset-pose").addEventListener("click", () => update({ pose: { bones: {} }, playing: false }));
$("skinning").addEventListener("change", (e) => attempt(() => {
  state.rig.skinning = e.target.value;
}));
$("weight-mode").addEventListener("change", (e) => {
  const weightOptions = { ...state.weightOptions, mode: e.target.value };
  attempt(() => {
    syncLocks(state.rig);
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
    unlimitLayers((b) => b !== name);
    state.rig.setSkeleton({ bones: remaining });
    reweight(state.rig);
    refreshRig(state.rig);
  });
  select(null);
});

/** Drops the bones `keep` rejects from the layers limited to some bones (before those bones
 * go); a layer left with none is moved by all bones again, as a new layer is. */
function unlimitLayers(keep) {
  state.layers.forEach((layer, i) => {
    const bones = layer.bones?.filter(keep);
    if (bones && bones.length !== layer.bones.length) state.rig.setLayerBones(i, bones.length ? bones : null);
  });
}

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
    unlimitLayers((b) => names.has(b));
    state.rig.setSkeleton(skeleton);
    reweight(state.rig);
    update({ pose: { bones: {} }, playing: false });
    refreshRig(state.rig);
  });
  select(null);
});

// A reload restores the autosaved work; the first visit opens the sample rig.
// Its load ticket is taken first: a file the user opens while these load is newer and wins.
const startup = askLoad();
const saved = await loadWork().catch(() => undefined);
const restored = saved && isNewest(startup) ? await openRigText(saved.name, saved.json, startup) : "refused";
if (restored === "refused" && isNewest(startup)) {
  const sample = await decodeUrl(asset("t-rex.png"));
  const load = beginLoad(startup);
  if (load) {
    await loadSprite("t-rex.png", sample, { sample: true, load });
    update({ error: null });
  }
}
requestAnimationFrame(frame);
// For tests and the console: the loaded core and the editor state.
globalThis.spriteRig = spriteRig;
globalThis.editor = { state, config, renderer, view, getBones: () => bones, getPositions: () => positions, getLayerPositions: () => layerPositions, getDrawn: () => (frame.visible ?? []).map((v) => v.index) };
document.body.dataset.ready = "true";
