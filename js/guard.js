// Turns a Rust panic (a wasm trap, `RuntimeError: unreachable`) into an `Error` with code
// `INTERNAL` and the panic's message, for every export. Panics are bugs: no input should
// reach one. After one, the wasm instance may be inconsistent; reload the module.

function translate(raw, error) {
  if (!(error instanceof WebAssembly.RuntimeError)) return error;
  const message = raw.takePanicMessage() ?? error.message;
  return Object.assign(new Error(`internal error (please report): ${message}`), { code: "INTERNAL", cause: error });
}

function guardFunction(raw, fn) {
  return function guarded(...args) {
    try {
      return fn.apply(this, args);
    } catch (error) {
      throw translate(raw, error);
    }
  };
}

/** Wraps the methods, accessors and static methods of the generated classes in place. */
function guardClass(raw, Class) {
  for (const target of [Class.prototype, Class]) {
    for (const name of Object.getOwnPropertyNames(target)) {
      if (["constructor", "prototype", "length", "name"].includes(name)) continue;
      const d = Object.getOwnPropertyDescriptor(target, name);
      if (typeof d.value === "function") {
        Object.defineProperty(target, name, { ...d, value: guardFunction(raw, d.value) });
      } else if (d.get || d.set) {
        Object.defineProperty(target, name, { ...d, get: d.get && guardFunction(raw, d.get), set: d.set && guardFunction(raw, d.set) });
      }
    }
  }
  return Class;
}

/** The public API of the generated bindings, guarded. */
export function guardedApi(raw) {
  return {
    Rig: guardClass(raw, raw.Rig),
    Skinner: guardClass(raw, raw.Skinner),
    maskFromRgba: guardFunction(raw, raw.maskFromRgba),
    maskFromPng: guardFunction(raw, raw.maskFromPng),
    decodePng: guardFunction(raw, raw.decodePng),
    version: guardFunction(raw, raw.version),
    __panicForTests: guardFunction(raw, raw.__panicForTests),
  };
}
