// Side panels: mask and mesh quality numbers, the bone list, and the status line.

function rows(dl, entries) {
  dl.replaceChildren(
    ...entries.flatMap(([term, value]) => {
      const dt = document.createElement("dt");
      dt.textContent = term;
      const dd = document.createElement("dd");
      dd.textContent = value;
      return [dt, dd];
    }),
  );
}

const number = (x, digits = 0) => (Number.isFinite(x) ? x.toLocaleString("en", { maximumFractionDigits: digits }) : String(x));

/** The mask summary. */
export function renderMaskPanel(dl, state) {
  const mask = state.mask;
  rows(
    dl,
    mask
      ? [
          ["Sprite", state.sprite?.name ?? ""],
          ["Size", `${mask.width} × ${mask.height}`],
          ["Opaque pixels", number(mask.opaqueCount)],
          ["Bounding box", mask.bbox ? `${mask.bbox.x}, ${mask.bbox.y}, ${mask.bbox.width} × ${mask.bbox.height}` : "none"],
        ]
      : [],
  );
  if (mask) {
    dl.dataset.opaqueCount = String(mask.opaqueCount);
    dl.dataset.threshold = String(mask.threshold);
  }
}

/** The mesh quality report and its warnings. */
export function renderMeshPanel(dl, warnings, state) {
  const q = state.quality;
  rows(
    dl,
    q
      ? [
          ["Vertices", number(q.vertexCount)],
          ["Triangles", number(q.triangleCount)],
          ["Min angle", `${number(q.minAngle, 1)}°`],
          ["Under 20°", `${number(q.shareUnder20Deg * 100, 1)}%`],
          ["Opaque px outside", number(q.opaquePixelsOutside - q.opaquePixelsDropped)],
          ["Transparent px inside", number(q.transparentPixelsInside)],
          ["IoU", number(q.iou, 4)],
          ["Outline error", `${number(q.outlineMaxDistance, 2)} px`],
          ["Loops (mesh / mask)", `${q.meshLoops} / ${q.maskLoopsKept}`],
          ["Dropped specks", number(q.dropped.length)],
        ]
      : [],
  );
  if (q) {
    dl.dataset.triangles = String(q.triangleCount);
    dl.dataset.outside = String(q.opaquePixelsOutside - q.opaquePixelsDropped);
  }
  const notes = [...(q?.warnings ?? [])];
  const unreachable = state.weights?.unreachable?.length ?? 0;
  if (unreachable) notes.push(`${unreachable} vertices are reached by no bone (marked red); they use straight-line distance`);
  warnings.replaceChildren(...notes.map((w) => Object.assign(document.createElement("li"), { textContent: w })));
}

/** The bone list; clicking a name selects it. */
export function renderBonePanel(list, state, onSelect) {
  list.replaceChildren(
    ...state.skeleton.bones.map((bone) => {
      const li = document.createElement("li");
      const button = document.createElement("button");
      button.type = "button";
      button.textContent = bone.parent ? `${bone.name} ← ${bone.parent}` : bone.name;
      button.className = bone.name === state.selected ? "selected" : "";
      button.dataset.bone = bone.name;
      button.addEventListener("click", () => onSelect(bone.name));
      li.append(button);
      return li;
    }),
  );
}

/** The selected bone's name, parent and smoothness fields, and its brush lock. */
export function renderBoneDetails({ box, name, parent, smoothness, smoothnessValue, lock }, state) {
  const bone = state.skeleton.bones.find((b) => b.name === state.selected);
  box.hidden = !bone;
  lock.disabled = !bone;
  lock.checked = Boolean(bone && state.locked.includes(bone.name));
  if (!bone) return;
  if (document.activeElement !== name) name.value = bone.name;
  // A bone cannot hang from itself or from one of its descendants.
  const below = new Set([bone.name]);
  for (let grew = true; grew; ) {
    grew = false;
    for (const b of state.skeleton.bones) {
      if (b.parent && below.has(b.parent) && !below.has(b.name)) {
        below.add(b.name);
        grew = true;
      }
    }
  }
  const options = ["", ...state.skeleton.bones.map((b) => b.name).filter((n) => !below.has(n))];
  if (parent.options.length !== options.length || [...parent.options].some((o, i) => o.value !== options[i])) {
    parent.replaceChildren(...options.map((n) => Object.assign(document.createElement("option"), { value: n, textContent: n || "(none: a root)" })));
  }
  parent.value = bone.parent ?? "";
  if (document.activeElement !== smoothness) {
    smoothness.value = String(bone.smoothness ?? 0);
    smoothnessValue.value = bone.smoothness ? `${bone.smoothness} px` : "default";
  }
}

/** The layers, front first in `drawn` (layer indices back to front, as the stage draws
 * them): visibility, name (as text), draw order up/down, and which bones may move the layer
 * (all, or one bone and its descendants). When `keyed` (a clip's draw-order keys decide the
 * order on the stage), up and down are off: they edit the layers' own order. */
export function renderLayersPanel(list, state, { order: drawn, keyed }, { onVisible, onMove, onBones }) {
  const layers = state.layers ?? [];
  // Between a new rig and its refresh, the layer list may lag behind: show what both know.
  const order = [...drawn].reverse().filter((i) => layers[i]);
  const why = "this clip's draw-order keys decide the order here; the layers' own order is changed in Bones or Weights mode";
  list.replaceChildren(
    ...order.map((i, rank) => {
      const layer = layers[i];
      const li = document.createElement("li");
      li.dataset.layer = String(i);
      const visible = Object.assign(document.createElement("input"), { type: "checkbox", checked: layer.visible, title: "visible" });
      visible.addEventListener("change", () => onVisible(i, visible.checked));
      const name = Object.assign(document.createElement("span"), { className: "name", textContent: layer.name, title: layer.name });
      const up = Object.assign(document.createElement("button"), { type: "button", textContent: "↑", title: keyed ? why : "draw in front of the next layer", disabled: keyed || rank === 0 });
      up.dataset.up = String(i);
      up.addEventListener("click", () => onMove(i, 1));
      const down = Object.assign(document.createElement("button"), { type: "button", textContent: "↓", title: keyed ? why : "draw behind the next layer", disabled: keyed || rank === order.length - 1 });
      down.dataset.down = String(i);
      down.addEventListener("click", () => onMove(i, -1));
      const bones = document.createElement("select");
      bones.title = "bones that move this layer";
      bones.append(Object.assign(document.createElement("option"), { value: "", textContent: "all bones" }));
      for (const b of state.skeleton.bones) bones.append(Object.assign(document.createElement("option"), { value: b.name, textContent: `${b.name} and below` }));
      bones.value = layer.bones?.[0] ?? "";
      bones.addEventListener("change", () => onBones(i, bones.value || null));
      li.append(visible, name, up, down, bones);
      return li;
    }),
  );
}

/** The last error, progress, or what the current mode does. */
export function renderStatus(p, state) {
  p.classList.toggle("error", Boolean(state.error));
  if (state.error) {
    p.textContent = `${state.error.code ?? "ERROR"}: ${state.error.message}`;
  } else if (state.progress !== null) {
    p.textContent = `Working… ${state.progressStage ? `${state.progressStage} ` : ""}${Math.round(state.progress * 100)}%`;
  } else if (!state.rig) {
    p.textContent = "Loading…";
  } else {
    p.textContent = {
      pose: "Pose: drag a bone to rotate it (Shift-drag a root bone to move it, Alt-drag for IK). ? for shortcuts.",
      bones: "Bones: drag to draw a bone; select a bone first to chain from it.",
      weights: "Weights: click a bone to see its weights; drag on the sprite to paint them with the brush.",
    }[state.mode];
  }
}
