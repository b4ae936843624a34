// Exports (issue 8): every fixture sprite, rigged with its hand-placed skeleton and a test clip
// that uses every kind of key, exported to glTF and Spine and checked independently:
// - the Khronos glTF validator reports no error and no warning (.glb and .gltf);
// - three.js's GLTFLoader (in node, textures stubbed) poses the glTF from the exported clip and
//   its skinned vertices match sprite-rig's skinning within 0.01 px;
// - the Spine JSON, read back with Spine's documented formulas (bone world transforms, weighted
//   vertices, timelines with Spine's Bezier evaluation), matches within 0.01 px, and follows
//   the structural rules (parent-first bones, hull, index ranges, weight sums);
// - the command line `sprite-rig export` writes the files, all or nothing.
import assert from "node:assert/strict";
import { spawnSync } from "node:child_process";
import { existsSync, readdirSync, readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { describe, test } from "node:test";
import { Rig } from "sprite-rig";
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import validator from "gltf-validator";
import { PNG } from "pngjs";
import { fixturesDir, pngBytes, root, spriteNames } from "./helpers/fixtures.js";
import { tempDir } from "./helpers/tmp.js";

const TOLERANCE_PX = 0.01;
const DURATION = 2;
const TIMES = [0, 0.05, 0.13, 0.37, 0.5, 0.64, 0.71, 0.9, 1.0, 1.23, 1.5, 1.77, 1.99];

/** A clip over every bone: Bezier (easing and overshoot), linear, stepped, short-way
 * rotation across 180 degrees, a 400-degree turn without the short way, translate, scale. */
function testClip(bones) {
  const tracks = {};
  bones.forEach((b, i) => {
    const s = i % 2 ? -1 : 1;
    const track = {
      rotate: [
        { time: 0.1 * (i % 3), value: 8 * s, interpolation: { bezier: [0.42, 0, 0.58, 1] } },
        { time: 0.6, value: -14 * s, interpolation: "stepped" },
        { time: 0.8, value: 170 * s },
        { time: 1.1, value: -170 * s, interpolation: { bezier: [0.25, 0.1, 0.25, 1] } },
        { time: 1.6, value: 5 * s },
      ],
    };
    if (i % 3 === 1) {
      track.translate = [
        { time: 0, value: [0, 0], interpolation: { bezier: [0.3, -0.5, 0.7, 1.5] } },
        { time: 0.9, value: [6 * s, -4], interpolation: "stepped" },
        { time: 1.4, value: [-3, 2] },
      ];
    }
    if (i % 3 === 0 && i > 0) {
      // Only stepped keys: a STEP sampler in glTF.
      track.translate = [
        { time: 0.3, value: [3 * s, 2], interpolation: "stepped" },
        { time: 1.2, value: [-2, -3 * s], interpolation: "stepped" },
      ];
    }
    if (i % 3 === 2) {
      track.scale = [
        { time: 0.2, value: [1, 1], interpolation: { bezier: [0.1, 0.7, 0.3, 1] } },
        { time: 1.0, value: [1.2, 0.85] },
        { time: 1.8, value: [0.9, 1.1] },
      ];
    }
    if (i === bones.length - 1 && bones.length > 2) {
      track.rotate = [
        { time: 0, value: 0 },
        { time: 1.5, value: 400, interpolation: { bezier: [0.5, 0, 0.5, 1] } },
        { time: 2, value: 380 },
      ];
      track.shortestRotation = false;
    }
    tracks[b.name] = track;
  });
  return { name: "test", duration: DURATION, bones: tracks };
}

const rigs = new Map();
/** The fixture `name` rigged with its skeleton and the test clip (cached). */
function rigged(name) {
  if (!rigs.has(name)) {
    const rig = Rig.fromPng(pngBytes(name));
    const skeleton = JSON.parse(readFileSync(join(root, "tests/skeletons", name.replace(".png", ".json")), "utf8"));
    rig.setSkeleton(skeleton);
    rig.computeWeights();
    rig.setClip(testClip(skeleton.bones));
    rigs.set(name, rig);
  }
  return rigs.get(name);
}

/** Largest distance between two flat [x, y, ...] arrays. */
function maxDistance(a, b) {
  assert.equal(a.length, b.length);
  let worst = 0;
  for (let i = 0; i < a.length; i += 2) worst = Math.max(worst, Math.hypot(a[i] - b[i], a[i + 1] - b[i + 1]));
  return worst;
}

/** Vertex order of the exports: outer-loop vertices first (loop order), then the rest. */
function exportOrder(mesh) {
  const n = mesh.vertices.length / 2;
  const order = [];
  const seen = new Set();
  for (const loop of mesh.loops ?? []) {
    if (loop.hole) continue;
    for (const v of loop.vertices) if (!seen.has(v)) order.push(v), seen.add(v);
  }
  const hull = order.length;
  for (let v = 0; v < n; v++) if (!seen.has(v)) order.push(v);
  return { order, hull };
}

const results = { validator: {}, three: 0, spine: 0, sizes: {} };

describe("glTF export", () => {
  test("the Khronos validator finds no error and no warning in any fixture's .glb or .gltf", async () => {
    for (const name of spriteNames) {
      const rig = rigged(name);
      const glb = rig.exportGlb();
      const gltf = rig.exportGltf();
      assert.deepEqual([...glb.subarray(0, 4)], [0x67, 0x6c, 0x54, 0x46], "starts with glTF");
      results.sizes[name] = { glb: glb.length, gltf: gltf.length };
      for (const [kind, report] of [
        ["glb", await validator.validateBytes(glb, { uri: name, maxIssues: 50 })],
        ["gltf", await validator.validateString(gltf, { uri: name, maxIssues: 50 })],
      ]) {
        const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
        const serious = messages.filter((m) => m.severity <= 1).map((m) => `${m.code} ${m.pointer ?? ""}: ${m.message}`);
        assert.equal(numErrors + numWarnings, 0, `${name} ${kind}: ${serious.join("; ")}`);
        results.validator[`${name} ${kind}`] = { errors: numErrors, warnings: numWarnings, infos: numInfos, hints: numHints, codes: [...new Set(messages.map((m) => m.code))] };
      }
    }
  });

  test("three.js poses the glTF from the clip like sprite-rig, within 0.01 px", async () => {
    let worst = 0;
    for (const name of spriteNames) {
      let moved = 0;
      const rig = rigged(name);
      const glb = rig.exportGlb();
      const loader = new GLTFLoader();
      // Node has no image decoding: the textures are stubbed (geometry and animation only).
      loader.register(() => ({ name: "stub-textures", loadTexture: () => Promise.resolve(new THREE.Texture()) }));
      const buffer = glb.buffer.slice(glb.byteOffset, glb.byteOffset + glb.byteLength);
      const gltf = await new Promise((resolve, reject) => loader.parse(buffer, "", resolve, reject));
      const meshes = [];
      gltf.scene.traverse((o) => o.isSkinnedMesh && meshes.push(o));
      assert.equal(meshes.length, rig.layerCount);
      const clip = gltf.animations.find((a) => a.name === "test");
      assert.ok(clip, "the clip is exported");
      assert.ok(Math.abs(clip.duration - DURATION) < 1e-6, `duration ${clip.duration}`);
      const mixer = new THREE.AnimationMixer(gltf.scene);
      mixer.clipAction(clip).play();
      const doc = rig.toJSON();
      const height = rig.height;
      const v = new THREE.Vector3();
      for (const t of TIMES) {
        mixer.setTime(t);
        gltf.scene.updateMatrixWorld(true);
        const pose = rig.sampleClip("test", t);
        for (const mesh of meshes) {
          const layer = doc.layers.findIndex((l) => l.name === (mesh.userData.name ?? mesh.name));
          assert.ok(layer >= 0);
          const { order } = exportOrder(doc.layers[layer].mesh);
          const expected = rig.skin(pose, layer);
          const got = new Float32Array(expected.length);
          order.forEach((source, i) => {
            mesh.getVertexPosition(i, v);
            assert.equal(v.z, 0);
            got[2 * source] = v.x;
            got[2 * source + 1] = height - v.y;
          });
          const d = maxDistance(got, expected);
          worst = Math.max(worst, d);
          assert.ok(d <= TOLERANCE_PX, `${name} at ${t} s: ${d} px`);
          moved = Math.max(moved, maxDistance(expected, doc.layers[layer].mesh.vertices));
        }
      }
      assert.ok(moved > 20, `${name}: the clip moves vertices (${moved} px)`);
    }
    results.three = worst;
  });
});

// Spine's runtime formulas (spine-runtimes 4.x: Bone.updateWorldTransform, timelines'
// getCurveValue / getBezierValue, VertexAttachment.computeWorldVertices), written out here.
const cosDeg = (d) => Math.cos((d * Math.PI) / 180);
const sinDeg = (d) => Math.sin((d * Math.PI) / 180);
const f32 = Math.fround;

/** Spine's 9 inner Bezier points (forward differences, stored as float32). */
function bezierPoints(time1, value1, cx1, cy1, cx2, cy2, time2, value2) {
  const tmpx = (time1 - cx1 * 2 + cx2) * 0.03;
  const tmpy = (value1 - cy1 * 2 + cy2) * 0.03;
  const dddx = ((cx1 - cx2) * 3 - time1 + time2) * 0.006;
  const dddy = ((cy1 - cy2) * 3 - value1 + value2) * 0.006;
  let ddx = tmpx * 2 + dddx;
  let ddy = tmpy * 2 + dddy;
  let dx = (cx1 - time1) * 0.3 + tmpx + dddx * 0.16666667;
  let dy = (cy1 - value1) * 0.3 + tmpy + dddy * 0.16666667;
  let x = time1 + dx;
  let y = value1 + dy;
  const points = [];
  for (let i = 0; i < 9; i++) {
    points.push([f32(x), f32(y)]);
    dx += ddx;
    dy += ddy;
    ddx += dddx;
    ddy += dddy;
    x += dx;
    y += dy;
  }
  return points;
}

/** A timeline's values at `time` (null before its first key: the setup pose applies). */
function timelineValue(keys, fields, defaults, time) {
  const at = (k, f, j) => k[f] ?? defaults[j];
  const t0 = keys[0].time ?? 0;
  if (time < t0) return null;
  let i = 0;
  while (i + 1 < keys.length && (keys[i + 1].time ?? 0) <= time) i++;
  const key = keys[i];
  const next = keys[i + 1];
  const values = fields.map((f, j) => at(key, f, j));
  if (!next || key.curve === "stepped") return values;
  const time1 = key.time ?? 0;
  const time2 = next.time ?? 0;
  return fields.map((f, j) => {
    const value1 = values[j];
    const value2 = at(next, f, j);
    if (!Array.isArray(key.curve)) return value1 + ((time - time1) / (time2 - time1)) * (value2 - value1);
    const [cx1, cy1, cx2, cy2] = key.curve.slice(4 * j, 4 * j + 4);
    const points = bezierPoints(time1, value1, cx1, cy1, cx2, cy2, time2, value2);
    if (points[0][0] > time) return value1 + ((time - time1) / (points[0][0] - time1)) * (points[0][1] - value1);
    for (let p = 1; p < 9; p++) {
      if (points[p][0] >= time) {
        const [x, y] = points[p - 1];
        return y + ((time - x) / (points[p][0] - x)) * (points[p][1] - y);
      }
    }
    const [x, y] = points[8];
    return y + ((time - x) / (time2 - x)) * (value2 - y);
  });
}

/** World transforms [a, b, c, d, worldX, worldY] of every bone at `time` of `animation`. */
function spineWorld(skeleton, animation, time) {
  const byName = new Map(skeleton.bones.map((b, i) => [b.name, i]));
  const world = [];
  skeleton.bones.forEach((bone) => {
    const local = { x: bone.x ?? 0, y: bone.y ?? 0, rotation: bone.rotation ?? 0, scaleX: bone.scaleX ?? 1, scaleY: bone.scaleY ?? 1 };
    const timelines = animation?.bones?.[bone.name] ?? {};
    if (timelines.rotate) {
      const r = timelineValue(timelines.rotate, ["value"], [0], time);
      if (r) local.rotation += r[0];
    }
    if (timelines.translate) {
      const t = timelineValue(timelines.translate, ["x", "y"], [0, 0], time);
      if (t) (local.x += t[0]), (local.y += t[1]);
    }
    if (timelines.scale) {
      const s = timelineValue(timelines.scale, ["x", "y"], [1, 1], time);
      if (s) (local.scaleX *= s[0]), (local.scaleY *= s[1]);
    }
    const la = cosDeg(local.rotation) * local.scaleX;
    const lb = cosDeg(local.rotation + 90) * local.scaleY;
    const lc = sinDeg(local.rotation) * local.scaleX;
    const ld = sinDeg(local.rotation + 90) * local.scaleY;
    if (bone.parent === undefined) {
      world.push([la, lb, lc, ld, local.x, local.y]);
      return;
    }
    const [pa, pb, pc, pd, px, py] = world[byName.get(bone.parent)];
    world.push([pa * la + pb * lc, pa * lb + pb * ld, pc * la + pd * lc, pc * lb + pd * ld, pa * local.x + pb * local.y + px, pc * local.x + pd * local.y + py]);
  });
  return world;
}

/** Weighted mesh vertices in world space: sum of (bx * a + by * b + worldX) * weight. */
function spineVertices(vertices, world) {
  const out = [];
  for (let i = 0; i < vertices.length; ) {
    const count = vertices[i++];
    let x = 0;
    let y = 0;
    for (let k = 0; k < count; k++, i += 4) {
      const [a, b, c, d, wx, wy] = world[vertices[i]];
      const [bx, by, w] = [vertices[i + 1], vertices[i + 2], vertices[i + 3]];
      x += (bx * a + by * b + wx) * w;
      y += (bx * c + by * d + wy) * w;
    }
    out.push([x, y]);
  }
  return out;
}

describe("Spine export", () => {
  test("read back with Spine's formulas it matches sprite-rig at rest and along the clip", () => {
    let worst = 0;
    for (const name of spriteNames) {
      const rig = rigged(name);
      const exported = rig.exportSpine("sprite");
      assert.ok(exported.png instanceof Uint8Array);
      results.sizes[name].spine = exported.json.length + exported.atlas.length + exported.png.length;
      const skeleton = JSON.parse(exported.json);
      const doc = rig.toJSON();
      // Structure: version, one root, parents first.
      assert.match(skeleton.skeleton.spine, /^4\./);
      assert.equal(skeleton.skeleton.width, rig.width);
      assert.equal(skeleton.bones.filter((b) => b.parent === undefined).length, 1);
      skeleton.bones.forEach((b, i) => {
        if (b.parent !== undefined) assert.ok(skeleton.bones.slice(0, i).some((p) => p.name === b.parent), `${b.name} after its parent`);
        for (const field of ["x", "y", "rotation", "length", "scaleX", "scaleY"]) assert.equal(typeof b[field], "number", `${b.name}.${field}`);
      });
      assert.equal(skeleton.bones.length, doc.skeleton.bones.length + 1);
      assert.deepEqual(skeleton.slots.map((s) => s.name), Array.from(rig.drawOrder(), (i) => doc.layers[i].name));
      const skin = skeleton.skins.find((s) => s.name === "default");
      // The atlas names the page and a region for every mesh path.
      const atlasLines = exported.atlas.split("\n");
      assert.equal(atlasLines[0], "sprite.png");
      const page = PNG.sync.read(Buffer.from(exported.png));
      assert.ok(exported.atlas.includes(`size: ${page.width},${page.height}`));
      const cases = [[null, 0], ...TIMES.map((t) => ["test", t])];
      doc.layers.forEach((layer, li) => {
        const mesh = skin.attachments[layer.name][layer.name];
        assert.equal(mesh.type, "mesh");
        assert.ok(atlasLines.includes(mesh.path ?? layer.name), "region in the atlas");
        const n = mesh.uvs.length / 2;
        assert.equal(n, layer.mesh.vertices.length / 2);
        const { order, hull } = exportOrder(layer.mesh);
        assert.equal(mesh.hull, hull);
        assert.ok(mesh.hull >= 3);
        assert.ok(mesh.triangles.every((v) => Number.isInteger(v) && v >= 0 && v < n), "triangle indices < vertex count");
        assert.equal(mesh.triangles.length, layer.mesh.triangles.length);
        assert.ok(mesh.edges.every((e) => e % 2 === 0 && e / 2 < n), "edges are vertex indices times 2");
        order.forEach((source, i) => {
          assert.equal(f32(mesh.uvs[2 * i]), f32(layer.mesh.uvs[2 * source]));
          assert.equal(f32(mesh.uvs[2 * i + 1]), f32(layer.mesh.uvs[2 * source + 1]));
        });
        // Weights: in range, summing to 1 per vertex.
        let vertexCount = 0;
        for (let i = 0; i < mesh.vertices.length; vertexCount++) {
          const count = mesh.vertices[i++];
          let sum = 0;
          for (let k = 0; k < count; k++, i += 4) {
            assert.ok(mesh.vertices[i] >= 0 && mesh.vertices[i] < skeleton.bones.length);
            sum += mesh.vertices[i + 3];
          }
          assert.ok(Math.abs(sum - 1) < 1e-5, `weights sum to ${sum}`);
        }
        assert.equal(vertexCount, n);
        for (const [clip, t] of cases) {
          const pose = clip ? rig.sampleClip(clip, t) : { bones: {} };
          const expected = rig.skin(pose, li);
          const world = spineWorld(skeleton, clip ? skeleton.animations[clip] : null, t);
          const got = new Float32Array(expected.length);
          spineVertices(mesh.vertices, world).forEach(([x, y], i) => {
            got[2 * order[i]] = x;
            got[2 * order[i] + 1] = rig.height - y;
          });
          const d = maxDistance(got, expected);
          worst = Math.max(worst, d);
          assert.ok(d <= TOLERANCE_PX, `${name} ${clip ?? "rest"} at ${t} s: ${d} px`);
        }
      });
    }
    results.spine = worst;
    console.log(`export results: ${JSON.stringify(results)}`);
  });
});

describe("export errors", () => {
  test("a rig whose image is only a uri cannot be exported: BAD_DOCUMENT, the rig unchanged", () => {
    const doc = rigged("cat.png").toJSON();
    doc.images[0] = { name: doc.images[0].name, uri: "cat.png", width: doc.images[0].width, height: doc.images[0].height };
    const rig = Rig.fromJSON(doc);
    const before = rig.save();
    for (const fn of [() => rig.exportSpine(), () => rig.exportGltf(), () => rig.exportGlb("x")]) {
      assert.throws(fn, (e) => e instanceof Error && e.code === "BAD_DOCUMENT" && /image "sprite" is not embedded/.test(e.message));
    }
    assert.equal(rig.save(), before);
    rig.free();
  });

  test("the base name names the atlas page; the default is skeleton", () => {
    const rig = rigged("cat.png");
    assert.equal(rig.exportSpine().atlas.split("\n")[0], "skeleton.png");
    assert.equal(rig.exportSpine("cat").atlas.split("\n")[0], "cat.png");
    assert.equal(JSON.parse(rig.exportGltf("cat")).scenes[0].name, "cat");
  });
});

const bin = join(root, "bin/sprite-rig.js");
const run = (args) => spawnSync(process.execPath, [bin, ...args], { encoding: "utf8" });

describe("sprite-rig export", () => {
  const dir = tempDir("sprite-rig-export-");
  const rigFile = join(dir, "t-rex.rig.json");
  writeFileSync(rigFile, rigged("t-rex.png").save());

  test("writes NAME.json, NAME.atlas and NAME.png for spine, NAME.gltf and NAME.glb", () => {
    const out = join(dir, "out");
    for (const format of ["spine", "gltf", "glb"]) {
      const r = run(["export", rigFile, "--format", format, "--out", out]);
      assert.equal(r.status, 0, r.stderr);
    }
    assert.deepEqual(readdirSync(out).sort(), ["t-rex.atlas", "t-rex.glb", "t-rex.gltf", "t-rex.json", "t-rex.png"]);
    assert.equal(readFileSync(join(out, "t-rex.atlas"), "utf8").split("\n")[0], "t-rex.png");
    assert.equal(readFileSync(join(out, "t-rex.glb")).subarray(0, 4).toString(), "glTF");
    assert.equal(JSON.parse(readFileSync(join(out, "t-rex.gltf"), "utf8")).asset.version, "2.0");
    assert.ok(JSON.parse(readFileSync(join(out, "t-rex.json"), "utf8")).skins);
    assert.ok(PNG.sync.read(readFileSync(join(out, "t-rex.png"))).width > 0);
  });

  test("bad input: exit 1, one line, nothing written", () => {
    const out = join(dir, "bad");
    const cases = [
      [["export", rigFile, "--format", "fbx", "--out", out], /--format must be spine, gltf or glb/],
      [["export", rigFile, "--format", "glb"], /export needs --out DIR/],
      [["export", join(dir, "missing.json"), "--format", "glb", "--out", out], /missing\.json: no such file/],
      [["export", join(fixturesDir, "cat.png"), "--format", "spine", "--out", out], /cat\.png: .*/],
    ];
    for (const [args, pattern] of cases) {
      const r = run(args);
      assert.equal(r.status, 1, r.stderr);
      const lines = r.stderr.trim().split("\n");
      assert.equal(lines.length, 1, r.stderr);
      assert.match(lines[0], pattern);
      assert.equal(existsSync(out), false, "no output directory or file");
    }
    // --out naming a file is refused and the file is left alone.
    const file = join(dir, "a-file");
    writeFileSync(file, "keep");
    const r = run(["export", rigFile, "--format", "glb", "--out", file]);
    assert.equal(r.status, 1);
    assert.match(r.stderr, /a-file: is not a directory/);
    assert.equal(readFileSync(file, "utf8"), "keep");
  });

  test("--json lists the files written", () => {
    const out = join(dir, "json");
    const r = run(["export", rigFile, "--format", "spine", "--out", out, "--json"]);
    assert.equal(r.status, 0, r.stderr);
    assert.deepEqual(JSON.parse(r.stdout).written.map((p) => p.slice(out.length + 1)), ["t-rex.json", "t-rex.atlas", "t-rex.png"]);
  });
});

describe("export limits and atlas-safe names (review regressions)", () => {
  const skeleton = JSON.parse(readFileSync(join(root, "tests/skeletons/cat.json"), "utf8"));
  const rigged = () => {
    const rig = Rig.fromPng(pngBytes("cat.png"));
    rig.setSkeleton(skeleton);
    rig.computeWeights();
    return rig;
  };

  test("a rotation too large to cut into 90-degree glTF steps is LIMIT, not an internal error", () => {
    // Regression: 1e12 degrees between two keys tried to allocate ~4e9 pieces and panicked.
    const rig = rigged();
    const bone = skeleton.bones[0].name;
    rig.setClip({ name: "spin", duration: 1, bones: { [bone]: { shortestRotation: false, rotate: [{ time: 0, value: 0 }, { time: 1, value: 1e12 }] } } });
    for (const call of [() => rig.exportGlb(), () => rig.exportGltf()]) {
      assert.throws(call, (e) => e.code === "LIMIT" && /rotat/i.test(e.message), "LIMIT");
    }
    assert.ok(rig.exportSpine().json.length > 0, "Spine interpolates the angle itself");
    rig.free();
  });

  test("names with a colon: the atlas page and regions Spine can read, the PNG under the page's name", () => {
    // Regression: "arm: left" lost its region and "hero:v2" the whole page.
    const rig = rigged();
    rig.addLayerPng("arm: left", pngBytes("crab.png"));
    rig.computeWeights();
    const spine = rig.exportSpine("hero:v2");
    assert.equal(spine.page, "hero_v2.png");
    const lines = spine.atlas.split("\n");
    assert.ok(lines.includes("hero_v2.png"), spine.atlas);
    assert.ok(!lines.some((l) => l.trim() && !l.includes(": ") && l.includes(":")), "no name with a colon");
    const mesh = JSON.parse(spine.json).skins[0].attachments["arm: left"]["arm: left"];
    assert.ok(lines.includes(mesh.path), `the attachment's path ${mesh.path} is a region`);
    rig.free();
    // The command line writes the page under that name.
    const dir = tempDir("sprite-rig-colon-");
    const file = join(dir, "hero:v2.rig.json");
    const again = rigged();
    writeFileSync(file, again.save());
    again.free();
    const r = spawnSync(process.execPath, [join(root, "bin/sprite-rig.js"), "export", file, "--format", "spine", "--out", join(dir, "out"), "--quiet"], { encoding: "utf8" });
    assert.equal(r.status, 0, r.stderr);
    assert.deepEqual(readdirSync(join(dir, "out")).sort(), ["hero:v2.atlas", "hero:v2.json", "hero_v2.png"]);
    assert.ok(readFileSync(join(dir, "out", "hero:v2.atlas"), "utf8").split("\n").includes("hero_v2.png"));
  });
});
