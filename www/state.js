// The editor's state: the loaded sprite, its rig, and what the views show. Views read it
// and subscribe; changes go through `update` so every view redraws from one place.

const listeners = new Set();

export const state = {
  /** `{ name, width, height, rgba, bitmap }` of the loaded sprite, or null. */
  sprite: null,
  /** The wasm `Rig`, or null. */
  rig: null,
  /** The mask summary (`MaskInfo`) of the sprite at the current threshold. */
  mask: null,
  /** Layer 0's mesh `{ positions, uvs, indices, loops }`, quality report and weights. */
  mesh: null,
  quality: null,
  weights: null,
  /** Skeleton JSON of the rig. */
  skeleton: { bones: [] },
  /** Every layer's `{ name, visible, drawOrder, bones }` (bones: allowed names or null). */
  layers: [],
  meshOptions: { threshold: 128, tolerance: 1, minAngle: 25 },
  weightOptions: { mode: "geodesic" },
  /** "pose" (drag bones to rotate), "bones" (drag to draw), "weights" (heat map). */
  mode: "pose",
  /** Name of the selected bone, or null. */
  selected: null,
  /** The pose shown while not playing (pose JSON). */
  pose: { bones: {} },
  playing: true,
  clip: null,
  time: 0,
  showWireframe: true,
  /** Weights mode: "selected" (heat map of the selected bone) or "all" (a colour per bone). */
  heatView: "selected",
  /** The weight brush: operation, radius in image pixels, strength 0..1. */
  brush: { op: "add", radius: 12, strength: 0.3 },
  /** Bones whose weights the brush leaves alone. */
  locked: [],
  /** Progress of long work, 0..1, or null when idle. */
  progress: null,
  /** What the long work is doing ("meshing", "weighting", ...). */
  progressStage: null,
  /** The name of the sprite being meshed in the worker, or null: the mesh sliders wait. */
  loading: null,
  /** The last error shown to the user, or null. */
  error: null,
};

/** Merges `changes` into the state and notifies subscribers. */
export function update(changes) {
  Object.assign(state, changes);
  for (const listener of listeners) listener(state);
}

/** Calls `listener(state)` after every update. */
export function subscribe(listener) {
  listeners.add(listener);
  return () => listeners.delete(listener);
}
