// Browser and bundler entry: fetches and instantiates the WebAssembly module once (top-level
// await), so importers can call every export straight away. Works in Vite with no plugin.
import * as raw from "../pkg/sprite_rig.js";
import { guardedApi } from "./guard.js";

await raw.default({ module_or_path: new URL("../pkg/sprite_rig_bg.wasm", import.meta.url) });

const api = guardedApi(raw);
export const { Rig, Skinner, maskFromRgba, maskFromPng, decodePng, version, __panicForTests } = api;
