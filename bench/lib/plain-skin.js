// Linear blend skinning in plain JavaScript over typed arrays: the baseline the wasm
// kernels are compared against, and the reference the JS tests check them with.

/**
 * Skins `rest` ([x, y, ...]) with `k` influences per vertex into `out`. `transforms` has 6
 * floats per bone, `[a, b, c, d, e, f]` as in canvas setTransform.
 */
export function skinLinearPlainJs(rest, k, bones, values, transforms, out) {
  const n = rest.length >> 1;
  for (let v = 0; v < n; v++) {
    let a = 0, b = 0, c = 0, d = 0, e = 0, f = 0;
    let weighted = false;
    const base = v * k;
    for (let j = 0; j < k; j++) {
      const w = values[base + j];
      weighted ||= w !== 0;
      const m = bones[base + j] * 6;
      a += w * transforms[m];
      b += w * transforms[m + 1];
      c += w * transforms[m + 2];
      d += w * transforms[m + 3];
      e += w * transforms[m + 4];
      f += w * transforms[m + 5];
    }
    const x = rest[2 * v];
    const y = rest[2 * v + 1];
    if (!weighted) {
      // No weight at all: the vertex stays where it is (as the wasm kernels do).
      out[2 * v] = x;
      out[2 * v + 1] = y;
      continue;
    }
    out[2 * v] = a * x + c * y + e;
    out[2 * v + 1] = b * x + d * y + f;
  }
}

/** A fixed-seed scene: `vertices` in a 1024 px square, `bones` random rigid transforms, `k` normalized influences. */
export function randomScene({ vertices, bones, k = 4, seed = 12345 }) {
  let s = seed >>> 0 || 1;
  const rand = () => {
    s ^= s << 13;
    s >>>= 0;
    s ^= s >>> 17;
    s ^= s << 5;
    s >>>= 0;
    return s / 4294967296;
  };
  const rest = new Float32Array(vertices * 2).map(() => rand() * 1024);
  const boneIdx = new Uint16Array(vertices * k);
  const values = new Float32Array(vertices * k);
  for (let v = 0; v < vertices; v++) {
    let sum = 0;
    for (let j = 0; j < k; j++) {
      boneIdx[v * k + j] = Math.floor(rand() * bones);
      values[v * k + j] = rand();
      sum += values[v * k + j];
    }
    for (let j = 0; j < k; j++) values[v * k + j] /= sum;
  }
  const transforms = new Float32Array(bones * 6);
  for (let i = 0; i < bones; i++) {
    const angle = rand() * Math.PI * 2;
    transforms.set([Math.cos(angle), Math.sin(angle), -Math.sin(angle), Math.cos(angle), rand() * 100, rand() * 100], i * 6);
  }
  return { rest, k, bones: boneIdx, values, transforms, boneCount: bones };
}
