// Browser and bundler entry of the playback runtime (`sprite-rig/runtime`): fetches and
// instantiates its WebAssembly module once (top-level await). See js/runtime-node.js for what
// it has; the wasm is about half the size of the full package's (docs/SIZE.md).
import * as raw from "../pkg/runtime/sprite_rig_runtime.js";
import { guardedApi } from "./guard.js";

await raw.default({ module_or_path: new URL("../pkg/runtime/sprite_rig_runtime_bg.wasm", import.meta.url) });

const api = guardedApi(raw);
export const { Rig, Skinner, decodePng, version, __panicForTests } = api;
