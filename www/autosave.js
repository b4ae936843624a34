// Autosave: the rig document is kept in IndexedDB after every edit, and a reload restores
// it exactly (it goes through the core's validation like an opened file).

const DB = "sprite-rig";
const STORE = "autosave";

/** The database, opened once: a save when the page is left must start at once. */
let opened = null;
function openDb() {
  opened ??= new Promise((resolve, reject) => {
    const request = indexedDB.open(DB, 1);
    request.onupgradeneeded = () => request.result.createObjectStore(STORE);
    request.onsuccess = () => resolve(request.result);
    request.onerror = () => {
      opened = null;
      reject(request.error);
    };
  });
  return opened;
}

function run(mode, fn) {
  return openDb().then(
    (db) =>
      new Promise((resolve, reject) => {
        const tx = db.transaction(STORE, mode);
        const request = fn(tx.objectStore(STORE));
        tx.oncomplete = () => resolve(request.result);
        tx.onerror = () => reject(tx.error);
        tx.commit?.();
      }),
  );
}

/** Stores `{ name, json }` as the current work. */
export const saveWork = (name, json) => run("readwrite", (store) => store.put({ name, json, savedAt: Date.now() }, "current"));

/** The stored work `{ name, json }`, or undefined. */
export const loadWork = () => run("readonly", (store) => store.get("current"));

let timer = null;
let pending = null;
/** Saves `get()` (which returns `{ name, json }`) once edits pause for `delay` ms, or
 * sooner when the page is hidden or left (a reload right after an edit keeps it). */
export function scheduleSave(get, delay = 250) {
  clearTimeout(timer);
  pending = get;
  timer = setTimeout(flushSave, delay);
}

/** Writes the pending save now, if there is one. */
export function flushSave() {
  clearTimeout(timer);
  const get = pending;
  pending = null;
  const work = get?.();
  if (work) saveWork(work.name, work.json).catch((error) => console.warn("autosave failed", error));
}

addEventListener("pagehide", flushSave);
document.addEventListener("visibilitychange", () => {
  if (document.visibilityState === "hidden") flushSave();
});
