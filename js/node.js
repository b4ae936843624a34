// Node entry: instantiates the WebAssembly module synchronously from the file beside the
// generated bindings, so `import { Rig } from "sprite-rig"` (or `require`) works with no
// init step.
import { readFileSync } from "node:fs";
import * as raw from "../pkg/sprite_rig.js";
import { guardedApi } from "./guard.js";

raw.initSync({ module: readFileSync(new URL("../pkg/sprite_rig_bg.wasm", import.meta.url)) });

const api = guardedApi(raw);
export const { Rig, Skinner, maskFromRgba, maskFromPng, decodePng, version, __panicForTests } = api;
