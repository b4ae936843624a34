// The timeline: choose a clip, scrub, key the current pose at the playhead with an
// interpolation, list and delete keys. Clips live in the rig (clip JSON); this module edits
// a copy and hands it back with `rig.setClip`, so an invalid edit changes nothing.

const EASE = { bezier: [0.42, 0, 0.58, 1] };
const SAME_TIME = 1e-3;

/** The clip JSON named `name` in the rig, or null. */
export function clipOf(rig, name) {
  return rig.toJSON().clips?.find((c) => c.name === name) ?? null;
}

/** Every key time of the clip, sorted, without duplicates. */
export function keyTimes(clip) {
  const times = [];
  for (const track of Object.values(clip?.bones ?? {})) {
    for (const keys of [track.rotate, track.translate, track.scale]) for (const k of keys ?? []) times.push(k.time);
  }
  times.sort((a, b) => a - b);
  return times.filter((t, i) => i === 0 || t - times[i - 1] > SAME_TIME);
}

function insertKey(keys, time, value, interpolation) {
  const list = (keys ?? []).filter((k) => Math.abs(k.time - time) > SAME_TIME);
  list.push({ time, value, interpolation });
  list.sort((a, b) => a.time - b.time);
  return list;
}

/** The clip with `pose` keyed at `time` for every bone the pose names. */
export function keyPose(clip, pose, time, interpolationName) {
  const interpolation = interpolationName === "ease" ? EASE : interpolationName;
  const out = structuredClone(clip);
  out.bones ??= {};
  for (const [name, t] of Object.entries(pose.bones ?? {})) {
    const track = (out.bones[name] ??= {});
    track.rotate = insertKey(track.rotate, time, t.rotate ?? 0, interpolation);
    if (t.translate) track.translate = insertKey(track.translate, time, t.translate, interpolation);
    if (t.scale) track.scale = insertKey(track.scale, time, t.scale, interpolation);
  }
  return out;
}

/** The clip without any key at `time`. */
export function deleteKeysAt(clip, time) {
  const out = structuredClone(clip);
  for (const track of Object.values(out.bones ?? {})) {
    for (const field of ["rotate", "translate", "scale"]) {
      if (track[field]) track[field] = track[field].filter((k) => Math.abs(k.time - time) > SAME_TIME);
    }
  }
  return out;
}

/** The clip with every key at `from` moved to `to` (replacing keys already there). */
export function moveKeys(clip, from, to) {
  const out = structuredClone(clip);
  const target = Math.min(clip.duration, Math.max(0, to));
  for (const track of Object.values(out.bones ?? {})) {
    for (const field of ["rotate", "translate", "scale"]) {
      const keys = track[field];
      if (!keys) continue;
      const moving = keys.filter((k) => Math.abs(k.time - from) <= SAME_TIME);
      if (!moving.length) continue;
      const kept = keys.filter((k) => Math.abs(k.time - from) > SAME_TIME && Math.abs(k.time - target) > SAME_TIME);
      track[field] = [...kept, ...moving.map((k) => ({ ...k, time: target }))].sort((a, b) => a.time - b.time);
    }
  }
  return out;
}

/** Fills the key list; clicking a time scrubs there, its ⇥ moves its keys to the playhead,
 * its × deletes it. */
export function renderKeys(list, clip, { onScrub, onDelete, onMove }) {
  list.replaceChildren(
    ...keyTimes(clip).map((time) => {
      const li = document.createElement("li");
      const go = Object.assign(document.createElement("button"), { type: "button", textContent: `${time.toFixed(2)} s` });
      go.dataset.time = String(time);
      go.addEventListener("click", () => onScrub(time));
      const del = Object.assign(document.createElement("button"), { type: "button", textContent: "×", title: "delete these keys" });
      del.addEventListener("click", () => onDelete(time));
      const move = Object.assign(document.createElement("button"), { type: "button", textContent: "⇥", title: "move these keys to the playhead" });
      move.dataset.move = String(time);
      move.addEventListener("click", () => onMove?.(time));
      li.append(go, move, del);
      return li;
    }),
  );
}
