// The Export menu: the rig as Spine (skeleton JSON, atlas and atlas page), glTF or GLB, made by
// the core (Rig.exportSpine / exportGltf / exportGlb) and handed to the browser as downloads
// from blob: URLs (no network).

/** The files of `format` ("spine", "gltf" or "glb") for `rig`, named `name.*`. */
export function exportFiles(rig, format, name) {
  if (format === "spine") {
    const spine = rig.exportSpine(name);
    return [
      { name: `${name}.json`, blob: new Blob([spine.json], { type: "application/json" }) },
      { name: `${name}.atlas`, blob: new Blob([spine.atlas], { type: "text/plain" }) },
      // The page under the name the atlas gives it (the export name made safe for the atlas).
      { name: spine.page, blob: new Blob([spine.png], { type: "image/png" }) },
    ];
  }
  if (format === "gltf") return [{ name: `${name}.gltf`, blob: new Blob([rig.exportGltf(name)], { type: "model/gltf+json" }) }];
  if (format === "glb") return [{ name: `${name}.glb`, blob: new Blob([rig.exportGlb(name)], { type: "model/gltf-binary" }) }];
  throw Object.assign(new Error(`unknown export format "${format}"`), { code: "BAD_ARGUMENT" });
}

/** Starts a download of `blob` as `name`. */
function download({ name, blob }) {
  const link = Object.assign(document.createElement("a"), { href: URL.createObjectURL(blob), download: name });
  document.body.append(link);
  link.click();
  link.remove();
  // Revoked once the browser has taken the file.
  setTimeout(() => URL.revokeObjectURL(link.href), 10_000);
}

/**
 * Wires the export `<select>`: picking a format downloads its files, then the menu resets.
 * `getRig()` gives the current rig (or null), `getName()` the base file name, `onError(e)`
 * reports a failed export.
 */
export function installExportMenu(select, { getRig, getName, onError }) {
  select.addEventListener("change", () => {
    const format = select.value;
    select.value = "";
    const rig = getRig();
    if (!format || !rig) return;
    try {
      for (const file of exportFiles(rig, format, getName())) download(file);
    } catch (error) {
      onError(error);
    }
  });
}
