// Turns a Rust panic (a wasm trap, `RuntimeError: unreachable`) into an `Error` with code
// `INTERNAL` and the panic's message, for every export, and gives the glue's own TypeErrors
// (an argument that cannot be converted) the code `BAD_ARGUMENT`, and a call on a freed object
// the code `FREED`. Panics are bugs: no input should
// reach one. After one, the wasm instance may be inconsistent; reload the module.

function translate(raw, error) {
  // The generated glue converts numbers and strings itself (`x >>> 0`, TextEncoder) and
  // throws a TypeError for a value that cannot be one (a Symbol, a BigInt, an object
  // without a primitive value): still a TypeError, now with the code every other bad
  // argument has.
  if (error instanceof TypeError && error.code === undefined) return Object.assign(error, { code: "BAD_ARGUMENT" });
  // The glue's check on every method of a freed object (after `free()` or `using`).
  if (error instanceof Error && error.code === undefined && error.message === "null pointer passed to rust") {
    return Object.assign(new Error("this object was freed (free() or the end of a using block): it cannot be used any more"), { code: "FREED", cause: error });
  }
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

/** Wraps the methods, accessors and static methods of the generated classes in place, and
 * `new Class(...)` through a proxy (`instanceof`, statics and the prototype are the class's). */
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
  return new Proxy(Class, {
    construct(target, args, newTarget) {
      try {
        return Reflect.construct(target, args, newTarget);
      } catch (error) {
        throw translate(raw, error);
      }
    },
    apply(target) {
      throw Object.assign(new TypeError(`${target.name} is a class: call it with new`), { code: "BAD_ARGUMENT" });
    },
  });
}

/** The public API of the generated bindings, guarded: the classes and functions `raw` has (the
 * playback runtime's bindings have no `maskFromRgba` or `maskFromPng`). */
export function guardedApi(raw) {
  const api = { Rig: guardClass(raw, raw.Rig), Skinner: guardClass(raw, raw.Skinner) };
  for (const name of ["maskFromRgba", "maskFromPng", "decodePng", "version", "__panicForTests"]) {
    if (typeof raw[name] === "function") api[name] = guardFunction(raw, raw[name]);
  }
  return api;
}
