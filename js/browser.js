// Browser and bundler entry: fetches and instantiates the WebAssembly module once (top-level
// await), so importers can call every export straight away. Works in Vite with no plugin.
import init from "../pkg/sprite_rig.js";

await init({ module_or_path: new URL("../pkg/sprite_rig_bg.wasm", import.meta.url) });

export * from "../pkg/sprite_rig.js";
