// A worker thread of `sprite-rig rig --jobs N`: rigs the images the main thread hands it, one
// at a time, with the plan (options, skeleton) it was started with, and reports each image's
// stages and result back. Its own instance of the wasm core, so images rig in parallel.
import { parentPort, workerData } from "node:worker_threads";
import { rigImage } from "./cli.js";

parentPort.on("message", ({ i, image }) => {
  try {
    const result = rigImage(workerData, image, (stage, what) => parentPort.postMessage({ i, stage, what }));
    parentPort.postMessage({ i, result });
  } catch (error) {
    parentPort.postMessage({ i, internal: true, message: String(error?.message ?? error), stack: String(error?.stack ?? error) });
  }
});
