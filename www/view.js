// The canvas view: draws the sprite scaled to fit, and the opaque mask as a tint over it.

/** Draws `state.sprite` (and its mask when `state.showMask`) into `canvas`. */
export function drawView(canvas, state) {
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const sprite = state.sprite;
  if (!sprite) return;
  const scale = Math.min(canvas.width / sprite.width, canvas.height / sprite.height);
  const w = sprite.width * scale;
  const h = sprite.height * scale;
  const x = (canvas.width - w) / 2;
  const y = (canvas.height - h) / 2;
  ctx.imageSmoothingEnabled = scale < 1;
  ctx.drawImage(sprite.bitmap, x, y, w, h);
  if (state.showMask) {
    ctx.drawImage(maskOverlay(sprite, state.threshold), x, y, w, h);
  }
}

/** A canvas the sprite's size, tinted where alpha >= threshold. */
function maskOverlay(sprite, threshold) {
  const overlay = new OffscreenCanvas(sprite.width, sprite.height);
  const ctx = overlay.getContext("2d");
  const image = ctx.createImageData(sprite.width, sprite.height);
  const src = sprite.rgba;
  const dst = image.data;
  for (let i = 3; i < src.length; i += 4) {
    if (src[i] >= threshold) {
      dst[i - 3] = 79;
      dst[i - 2] = 195;
      dst[i - 1] = 247;
      dst[i] = 110;
    }
  }
  ctx.putImageData(image, 0, 0);
  return overlay;
}
