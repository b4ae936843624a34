// Undo and redo for every edit of the rig: a snapshot of the rig document (its exact JSON)
// is taken before each edit; undo and redo swap snapshots. Snapshots are whole documents,
// so restoring one goes through the core's validation like any opened file.

const LIMIT = 50;

export function createHistory() {
  const undo = [];
  const redo = [];
  /** The group of the newest step, while edits of that group follow it directly. */
  let group = null;
  return {
    /** Makes `before` undoable after an edit that ran and changed the document. Edits of
     * one `group` in a row (the input events of one slider drag) are one step, which undoes
     * to the document before the first of them; when one brings the document back to that
     * (`current`), the step goes. */
    push(before, inGroup = null, current = null) {
      if (inGroup !== null && inGroup === group && undo.length) {
        if (current !== null && undo.at(-1) === current) {
          undo.pop();
          group = null;
        }
        return;
      }
      group = inGroup;
      undo.push(before);
      if (undo.length > LIMIT) undo.shift();
      redo.length = 0;
    },
    /** The document to restore for undo, given the current one; null when nothing to undo. */
    undo(current) {
      group = null;
      if (!undo.length) return null;
      redo.push(current);
      return undo.pop();
    },
    redo(current) {
      group = null;
      if (!redo.length) return null;
      undo.push(current);
      return redo.pop();
    },
    clear() {
      group = null;
      undo.length = 0;
      redo.length = 0;
    },
    /** The document the next undo would restore (null when none). */
    get lastUndo() {
      return undo.at(-1) ?? null;
    },
    get canUndo() {
      return undo.length > 0;
    },
    get canRedo() {
      return redo.length > 0;
    },
  };
}
