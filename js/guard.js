// Turns a Rust panic (a wasm trap, `RuntimeError: unreachable`) into an `Error` with code
// `INTERNAL` and the panic's message, for every export, and gives the glue's own TypeErrors
// (an argument that cannot be converted) the code `BAD_ARGUMENT`, and a call on a freed object
// the code `FREED`; a method called on another kind of object, or re-entered from one of its
// own arguments, is `BAD_ARGUMENT`. Panics are bugs: no input should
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

/** The objects with a guarded method call in progress (see `guardMethod`). */
const busy = new WeakSet();

/**
 * A method or accessor of `Class.prototype`, guarded as `guardFunction`, and also refused
 * (`BAD_ARGUMENT`) on an object the glue did not make as a `Class` (`genuine`; it would take any
 * object's `__wbg_ptr`: `Rig.prototype.save.call(skinner)` read a Skinner as a Rig) and on an
 * object that one of its own calls is still running on: a getter, `toJSON` or `valueOf` of
 * an argument that calls back into the same object (the glue's "recursive use of an object",
 * uncoded, or a `free()` that marked the object freed while Rust still held it).
 */
function guardMethod(raw, Class, genuine, fn, name) {
  return function guarded(...args) {
    if (!genuine.has(this)) {
      throw Object.assign(new TypeError(`${Class.name}.${name} called on something that is not a ${Class.name}`), { code: "BAD_ARGUMENT" });
    }
    if (busy.has(this)) {
      throw Object.assign(new Error(`${Class.name}.${name} called while another call on the same object is running (from a getter, toJSON or valueOf of an argument)`), { code: "BAD_ARGUMENT" });
    }
    busy.add(this);
    try {
      return fn.apply(this, args);
    } catch (error) {
      throw translate(raw, error);
    } finally {
      busy.delete(this);
    }
  };
}

/** Wraps the methods, accessors and static methods of the generated classes in place, and
 * `new Class(...)` through a proxy (`instanceof`, statics and the prototype are the class's).
 * The objects the glue really made (`new`, and its `__wrap` for those a static method or
 * another object returns) are recorded, and a method runs only on one of them: `instanceof`
 * only reads the prototype chain, so a Skinner given `Rig.prototype` passed it, and the glue
 * read its pointer as a Rig's ("memory access out of bounds"). */
function guardClass(raw, Class) {
  const genuine = new WeakSet();
  const wrap = Object.getOwnPropertyDescriptor(Class, "__wrap");
  if (typeof wrap?.value === "function") {
    const made = wrap.value;
    Object.defineProperty(Class, "__wrap", {
      ...wrap,
      value(ptr) {
        const object = made.call(this, ptr);
        genuine.add(object);
        return object;
      },
    });
  }
  for (const target of [Class.prototype, Class]) {
    // Symbol keys too: `[Symbol.dispose]` is the glue's `free`, which `using` calls.
    for (const key of Reflect.ownKeys(target)) {
      if (["constructor", "prototype", "length", "name"].includes(key)) continue;
      const name = typeof key === "symbol" ? `[${key.description}]` : key;
      // The glue's own helpers (`__destroy_into_raw`, which `free` calls) are not checked.
      const internal = typeof key === "string" && key.startsWith("__");
      const guard = target === Class || internal ? (fn) => guardFunction(raw, fn) : (fn) => guardMethod(raw, Class, genuine, fn, name);
      const d = Object.getOwnPropertyDescriptor(target, key);
      if (typeof d.value === "function") {
        Object.defineProperty(target, key, { ...d, value: guard(d.value) });
      } else if (d.get || d.set) {
        Object.defineProperty(target, key, { ...d, get: d.get && guard(d.get), set: d.set && guard(d.set) });
      }
    }
  }
  return new Proxy(Class, {
    construct(target, args, newTarget) {
      try {
        const object = Reflect.construct(target, args, newTarget);
        genuine.add(object);
        return object;
      } catch (error) {
        throw translate(raw, error);
      }
    },
    apply(target) {
      throw Object.assign(new TypeError(`${target.name} is a class: call it with new`), { code: "BAD_ARGUMENT" });
    },
  });
}

/** The replacer the bindings turn object arguments into JSON with: a NaN or ±Infinity, which
 * JSON would write as null (read as "absent"), is refused with its key. Plain JS, so no call
 * crosses into wasm per value. */
function finiteOnly(key, value) {
  let number = value;
  // A boxed number (`new Number(NaN)`), which JSON.stringify unboxes after this call.
  if (value instanceof Number) {
    try {
      number = numberValueOf.call(value);
    } catch {
      return value; // Number.prototype without a number inside: JSON writes it as an object
    }
  }
  if (typeof number === "number" && !Number.isFinite(number)) throw { nonFiniteKey: key, nonFiniteValue: number };
  return value;
}
const numberValueOf = Number.prototype.valueOf;

/** The public API of the generated bindings, guarded: the classes and functions `raw` has (the
 * playback runtime's bindings have no `maskFromRgba` or `maskFromPng`). */
export function guardedApi(raw) {
  raw.__setJsonReplacer?.(finiteOnly);
  const api = { Rig: guardClass(raw, raw.Rig), Skinner: guardClass(raw, raw.Skinner) };
  for (const name of ["maskFromRgba", "maskFromPng", "decodePng", "version", "__panicForTests"]) {
    if (typeof raw[name] === "function") api[name] = guardFunction(raw, raw[name]);
  }
  return api;
}
