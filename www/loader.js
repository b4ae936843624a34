// Turning files, drops, pastes and URLs into straight-alpha RGBA pixels through a canvas,
// so anything the browser can decode (PNG, WebP, GIF, ...) becomes a sprite.

/** Decodes an image Blob into `{ width, height, rgba: Uint8ClampedArray, bitmap }`. */
export async function decodeBlob(blob) {
  const bitmap = await createImageBitmap(blob, { premultiplyAlpha: "none", colorSpaceConversion: "none" });
  const canvas = new OffscreenCanvas(bitmap.width, bitmap.height);
  const ctx = canvas.getContext("2d", { willReadFrequently: true });
  ctx.drawImage(bitmap, 0, 0);
  const { data } = ctx.getImageData(0, 0, bitmap.width, bitmap.height);
  return { width: bitmap.width, height: bitmap.height, rgba: data, bitmap };
}

/** Fetches and decodes an image by URL. */
export async function decodeUrl(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`could not load ${url}: HTTP ${response.status}`);
  return decodeBlob(await response.blob());
}

/** Inputs that take no typed text: a paste while one of them has the focus is the page's. */
const NOT_TEXT = new Set(["checkbox", "radio", "range", "button", "submit", "reset", "file", "color", "image"]);

/** Whether `target` takes typed text (a paste there is the field's, not a new sprite). */
function isTextField(target) {
  if (!(target instanceof Element)) return false;
  if (target instanceof HTMLInputElement) return !NOT_TEXT.has(target.type);
  return target instanceof HTMLTextAreaElement || (target instanceof HTMLElement && target.isContentEditable);
}

/** Calls `onImage(file)` for images chosen in `input`, dropped on `zone`, or pasted (except
 * into a text field: an image on the clipboard with its text must not replace the rig). */
export function watchImageSources({ input, zone, onImage }) {
  const first = (files) => [...(files ?? [])].find((f) => f.type.startsWith("image/"));
  input.addEventListener("change", () => {
    const file = first(input.files);
    if (file) onImage(file);
    input.value = "";
  });
  zone.addEventListener("dragover", (event) => {
    event.preventDefault();
    zone.classList.add("dragging");
  });
  zone.addEventListener("dragleave", () => zone.classList.remove("dragging"));
  zone.addEventListener("drop", (event) => {
    event.preventDefault();
    zone.classList.remove("dragging");
    const file = first(event.dataTransfer?.files);
    if (file) onImage(file);
  });
  window.addEventListener("paste", (event) => {
    if (isTextField(event.target)) return;
    const file = first(event.clipboardData?.files);
    if (file) onImage(file);
  });
}
