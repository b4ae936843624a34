// Heavy work off the page's thread: meshing and weighting a large sprite, or remeshing a
// rig document, in a module worker that reports progress by stage. The page cancels a job
// by terminating the worker; nothing it holds changes until a job's result arrives.
import { Rig } from "../js/browser.js";

self.onmessage = ({ data }) => {
  const { id, kind } = data;
  const progress = (value, stage) => self.postMessage({ id, progress: value, stage });
  let rig;
  try {
    if (kind === "load") {
      progress(0.1, "meshing");
      rig = Rig.fromRgba(data.rgba, data.width, data.height, data.meshOptions);
    } else if (kind === "remesh") {
      progress(0.1, "reading the rig");
      rig = Rig.fromJSON(data.json);
      progress(0.2, "meshing");
      rig.remesh(data.meshOptions);
    } else {
      throw Object.assign(new Error(`unknown job "${kind}"`), { code: "BAD_ARGUMENT" });
    }
    if (data.skeleton) rig.setSkeleton(data.skeleton);
    if (rig.skeleton().bones.length) {
      progress(0.55, "weighting");
      rig.computeWeights(data.weightOptions ?? {});
    }
    progress(0.95, "finishing");
    self.postMessage({ id, done: true, json: rig.save() });
  } catch (error) {
    self.postMessage({ id, error: { message: error.message, code: error.code ?? "INTERNAL" } });
  } finally {
    rig?.free();
  }
};
self.postMessage({ ready: true });
