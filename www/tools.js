// Pointer tools on the stage: select and rotate bones (pose mode, Shift drags a root bone,
// Alt drags a chain's end by IK), draw new bones (bones mode, chained from the selected
// bone), pick a bone for the heat map and paint its weights (weights mode).
import { hitBone, toCanvas, toImage } from "./overlay.js";

export function installTools(canvas, { getState, getView, getBones, getPose, onSelect, onPose, onDraft, onBone, onPaintStart, onPaint, onPaintEnd, onIk, onMoveEnd }) {
  let drag = null;
  const point = (event) => {
    const rect = canvas.getBoundingClientRect();
    return [((event.clientX - rect.left) * canvas.width) / rect.width, ((event.clientY - rect.top) * canvas.height) / rect.height];
  };

  canvas.addEventListener("pointerdown", (event) => {
    const state = getState();
    if (!state.rig) return;
    const [x, y] = point(event);
    const view = getView();
    const bones = getBones();
    const hit = bones ? hitBone(view, bones, x, y) : -1;
    canvas.setPointerCapture(event.pointerId);
    // Bones mode: a press on a bone's head or tail moves that end once the pointer moves
    // (a click without moving only selects the bone).
    const end = state.mode === "bones" && bones ? hitEnd(view, bones, x, y) : null;
    if (end) {
      const name = state.skeleton.bones[end.bone].name;
      onSelect(name);
      drag = { kind: "end", name, which: end.which };
      return;
    }
    if (state.mode === "bones" && hit < 0) {
      const head = toImage(view, x, y);
      drag = { kind: "draw", head, tail: head };
      onDraft({ head, tail: head });
      return;
    }
    if (state.mode === "weights" && hit < 0 && state.selected) {
      drag = { kind: "paint" };
      onPaintStart();
      onPaint(toImage(view, x, y));
      return;
    }
    if (hit < 0) {
      onSelect(null);
      return;
    }
    const name = state.skeleton.bones[hit].name;
    onSelect(name);
    if (state.mode !== "pose") return;
    const [hx, hy] = toImage(view, x, y);
    const head = [bones[4 * hit], bones[4 * hit + 1]];
    // The pose on screen (the clip's while it plays), which the drag builds on.
    const current = getPose().bones[name] ?? {};
    if (event.altKey) {
      drag = { kind: "ik", name };
      return;
    }
    drag = {
      kind: event.shiftKey && !state.skeleton.bones[hit].parent ? "translate" : "rotate",
      name,
      head,
      start: [hx, hy],
      startAngle: Math.atan2(hy - head[1], hx - head[0]),
      rotate: current.rotate ?? 0,
      translate: current.translate ?? [0, 0],
    };
  });

  canvas.addEventListener("pointermove", (event) => {
    if (!drag) return;
    const [x, y] = toImage(getView(), ...point(event));
    if (drag.kind === "draw") {
      drag.tail = [x, y];
      onDraft({ head: drag.head, tail: drag.tail });
    } else if (drag.kind === "rotate") {
      // Image axes are y-down, so atan2 grows clockwise on screen, as bone rotation does.
      // Unwrapped: each move adds its change in (-180, 180], so crossing the -x axis
      // does not jump by 360 degrees.
      const angle = Math.atan2(y - drag.head[1], x - drag.head[0]);
      let step = angle - (drag.lastAngle ?? drag.startAngle);
      step -= 2 * Math.PI * Math.round(step / (2 * Math.PI));
      drag.lastAngle = angle;
      drag.turned = (drag.turned ?? 0) + step;
      onPose(drag.name, { rotate: drag.rotate + (drag.turned * 180) / Math.PI });
    } else if (drag.kind === "end") {
      onMoveEnd?.(drag.name, drag.which, [x, y], false);
      drag.last = [x, y];
    } else if (drag.kind === "paint") {
      onPaint([x, y]);
    } else if (drag.kind === "ik") {
      onIk(drag.name, [x, y]);
    } else if (drag.kind === "translate") {
      onPose(drag.name, { translate: [drag.translate[0] + x - drag.start[0], drag.translate[1] + y - drag.start[1]] });
    }
  });

  const end = () => {
    if (drag?.kind === "draw") {
      const length = Math.hypot(drag.tail[0] - drag.head[0], drag.tail[1] - drag.head[1]);
      onDraft(null);
      if (length >= 3) onBone(drag.head, drag.tail);
    }
    if (drag?.kind === "paint") onPaintEnd();
    if (drag?.kind === "end" && drag.last) onMoveEnd?.(drag.name, drag.which, drag.last, true);
    drag = null;
  };
  canvas.addEventListener("pointerup", end);
  canvas.addEventListener("pointercancel", end);
}

/** The bone end (head or tail) within `radius` canvas pixels of `(x, y)`, or null. */
function hitEnd(view, bones, x, y, radius = 7) {
  let best = null;
  let bestDistance = radius;
  for (let i = 0; i < bones.length / 4; i++) {
    for (const [which, at] of [["head", 0], ["tail", 2]]) {
      const [cx, cy] = toCanvas(view, bones[4 * i + at], bones[4 * i + at + 1]);
      const d = Math.hypot(x - cx, y - cy);
      if (d <= bestDistance) {
        best = { bone: i, which };
        bestDistance = d;
      }
    }
  }
  return best;
}
