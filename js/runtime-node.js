// Node entry of the playback runtime (`sprite-rig/runtime`): the wasm built without the
// `authoring` feature, instantiated synchronously. It loads rig documents, samples clips, solves
// IK, skins and decodes PNGs, with the same classes, methods and error codes as `sprite-rig`,
// less those that make a rig (meshing, weights, painting, bone suggestion, rendering, export).
import { readFileSync } from "node:fs";
import * as raw from "../pkg/runtime/sprite_rig_runtime.js";
import { guardedApi } from "./guard.js";

raw.initSync({ module: readFileSync(new URL("../pkg/runtime/sprite_rig_runtime_bg.wasm", import.meta.url)) });

const api = guardedApi(raw);
export const { Rig, Skinner, decodePng, version, __panicForTests } = api;
