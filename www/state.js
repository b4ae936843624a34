// The editor's state: the current sprite and what was computed from it. Views read it and
// subscribe; nothing else mutates it.

const listeners = new Set();

export const state = {
  /** `{ name, width, height, rgba, bitmap }` of the loaded sprite, or null. */
  sprite: null,
  /** Alpha threshold (1..255): a pixel is opaque when alpha >= threshold. */
  threshold: 128,
  /** The mask summary from the wasm core (`MaskInfo`), or null. */
  mask: null,
  showMask: true,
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
