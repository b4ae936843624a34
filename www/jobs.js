// Runs one heavy job in a fresh module worker (www/worker.js): a promise for the resulting
// rig document, progress callbacks, and cancel(), which terminates the worker at once.

let current = null;

/** Starts `job` (see worker.js); a job still running is cancelled first (superseded). */
export function runJob(job, onProgress) {
  cancelJob({ superseded: true });
  const worker = new Worker(new URL("./worker.js", import.meta.url), { type: "module" });
  let settle;
  const promise = new Promise((resolve, reject) => {
    settle = { resolve, reject };
  });
  const id = Math.random();
  worker.onmessage = ({ data }) => {
    if (data.ready) {
      worker.postMessage({ ...job, id });
      return;
    }
    if (data.id !== id) return;
    if (data.progress !== undefined) onProgress?.(data.progress, data.stage);
    if (data.done || data.error) {
      worker.terminate();
      if (current?.worker === worker) current = null;
      if (data.done) settle.resolve(data.json);
      else settle.reject(Object.assign(new Error(data.error.message), { code: data.error.code }));
    }
  };
  worker.onerror = (event) => {
    event.preventDefault();
    worker.terminate();
    if (current?.worker === worker) current = null;
    settle.reject(Object.assign(new Error(`the worker failed: ${event.message}`), { code: "INTERNAL" }));
  };
  current = { worker, reject: settle.reject };
  return promise;
}

/** Cancels the running job, if any: its promise rejects with code `CANCELLED`, and with
 * `superseded: true` when newer work replaced it (not the user's Cancel). */
export function cancelJob({ superseded = false } = {}) {
  if (!current) return false;
  current.worker.terminate();
  current.reject(Object.assign(new Error(superseded ? "replaced by newer work" : "cancelled"), { code: "CANCELLED", superseded }));
  current = null;
  return true;
}
