// Node entry: instantiates the WebAssembly module synchronously from the file beside the
// generated bindings, so `import { maskFromRgba } from "sprite-rig"` works with no init step.
import { readFileSync } from "node:fs";
import { initSync } from "../pkg/sprite_rig.js";

initSync({ module: readFileSync(new URL("../pkg/sprite_rig_bg.wasm", import.meta.url)) });

export * from "../pkg/sprite_rig.js";
