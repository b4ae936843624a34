// The 2D overlay above the WebGL view: bones, the bone being drawn, and warning marks on
// vertices no bone reaches (the wireframe is drawn by render.js with WebGL lines). Same view mapping as render.js.

const BONE = "rgba(255, 255, 255, 0.9)";
const SELECTED = "#ffca28";

/** Canvas pixels of an image-pixel point. */
export const toCanvas = (view, x, y) => [x * view.scale + view.offsetX, y * view.scale + view.offsetY];

/** Image pixels of a canvas-pixel point. */
export const toImage = (view, x, y) => [(x - view.offsetX) / view.scale, (y - view.offsetY) / view.scale];

export function drawOverlay(ctx, { view, positions, bones, skeleton, selected, draft, unreachable }) {
  ctx.clearRect(0, 0, ctx.canvas.width, ctx.canvas.height);
  if (unreachable?.length && positions) {
    ctx.fillStyle = "#ff5252";
    for (const v of unreachable) {
      const [x, y] = toCanvas(view, positions[2 * v], positions[2 * v + 1]);
      ctx.fillRect(x - 2, y - 2, 4, 4);
    }
  }
  if (bones && skeleton) {
    skeleton.bones.forEach((bone, i) => {
      const [hx, hy] = toCanvas(view, bones[4 * i], bones[4 * i + 1]);
      const [tx, ty] = toCanvas(view, bones[4 * i + 2], bones[4 * i + 3]);
      drawBone(ctx, hx, hy, tx, ty, bone.name === selected ? SELECTED : BONE);
    });
  }
  if (draft) {
    const [hx, hy] = toCanvas(view, draft.head[0], draft.head[1]);
    const [tx, ty] = toCanvas(view, draft.tail[0], draft.tail[1]);
    drawBone(ctx, hx, hy, tx, ty, SELECTED);
  }
}

/** A bone as a slim diamond from head to tail with a round joint at the head. */
function drawBone(ctx, hx, hy, tx, ty, color) {
  const dx = tx - hx;
  const dy = ty - hy;
  const len = Math.hypot(dx, dy);
  ctx.fillStyle = color;
  ctx.strokeStyle = "rgba(0, 0, 0, 0.6)";
  ctx.lineWidth = 1;
  if (len > 1) {
    const w = Math.min(8, len * 0.15);
    const nx = (-dy / len) * w;
    const ny = (dx / len) * w;
    const mx = hx + dx * 0.2;
    const my = hy + dy * 0.2;
    ctx.beginPath();
    ctx.moveTo(hx, hy);
    ctx.lineTo(mx + nx, my + ny);
    ctx.lineTo(tx, ty);
    ctx.lineTo(mx - nx, my - ny);
    ctx.closePath();
    ctx.globalAlpha = 0.75;
    ctx.fill();
    ctx.globalAlpha = 1;
    ctx.stroke();
  }
  ctx.beginPath();
  ctx.arc(hx, hy, 4, 0, Math.PI * 2);
  ctx.fill();
  ctx.stroke();
}

/** Index of the bone whose segment is within `radius` canvas pixels of (x, y), or -1. */
export function hitBone(view, bones, x, y, radius = 8) {
  let best = -1;
  let bestDistance = radius;
  for (let i = 0; i < bones.length / 4; i++) {
    const [hx, hy] = toCanvas(view, bones[4 * i], bones[4 * i + 1]);
    const [tx, ty] = toCanvas(view, bones[4 * i + 2], bones[4 * i + 3]);
    const d = segmentDistance(x, y, hx, hy, tx, ty);
    if (d <= bestDistance) {
      best = i;
      bestDistance = d;
    }
  }
  return best;
}

function segmentDistance(px, py, ax, ay, bx, by) {
  const dx = bx - ax;
  const dy = by - ay;
  const len2 = dx * dx + dy * dy;
  const t = len2 > 0 ? Math.max(0, Math.min(1, ((px - ax) * dx + (py - ay) * dy) / len2)) : 0;
  return Math.hypot(px - (ax + t * dx), py - (ay + t * dy));
}
