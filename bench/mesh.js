// Meshing benchmark, wasm in node: the eight test sprites at their own size (256²) and
// upscaled (nearest neighbour, aspect kept, centred in a square canvas) to 1024² and 4096²,
// meshed with the default options (those of the command line and package with none given).
// Times `rig.remesh(defaultOptions)` (mask, outline, triangulation and refinement of the one
// layer; not the PNG encoding `Rig.fromRgba` also does). Medians.
//   node bench/mesh.js [--json out.json]
import { writeFileSync } from "node:fs";
import { Rig } from "sprite-rig";
import { DEFAULT_MESH_OPTIONS, DEFAULT_MESH_OPTIONS_TEXT, SPRITES, jsonOut, loadSprite, time, upscaleSquare } from "./lib/scenes.js";

const SIDES = [null, 1024, 4096]; // null: the sprite's own size
const RUNS = { null: 9, 1024: 5, 4096: 3 };

// Warm-up so the first row does not pay for compiling the JS and wasm paths.
{
  const sprite = loadSprite(SPRITES[0]);
  const rig = Rig.fromRgba(sprite.rgba, sprite.width, sprite.height, DEFAULT_MESH_OPTIONS);
  time(() => rig.remesh(DEFAULT_MESH_OPTIONS), 5);
  rig.free();
}

const rows = [];
for (const name of SPRITES) {
  const sprite = loadSprite(name);
  for (const side of SIDES) {
    const scene = side ? upscaleSquare(sprite, side) : sprite;
    const rig = Rig.fromRgba(scene.rgba, scene.width, scene.height, DEFAULT_MESH_OPTIONS);
    const ms = time(() => rig.remesh(DEFAULT_MESH_OPTIONS), RUNS[side]);
    const q = rig.quality();
    rows.push({ sprite: name, width: scene.width, height: scene.height, upscaled: side !== null, meshMs: ms, vertices: q.vertexCount, triangles: q.triangleCount, outlineVertices: q.outlineVertexCount, minAngle: q.minAngle, refinementComplete: q.refinementComplete, warnings: q.warnings.length });
    rig.free();
  }
}

console.log(`Mesh options: defaults (${DEFAULT_MESH_OPTIONS_TEXT}).`);
console.log("| sprite | image | mesh ms | vertices | triangles | outline vertices | min angle |");
console.log("| --- | --- | --- | --- | --- | --- | --- |");
for (const r of rows) console.log(`| ${r.sprite} | ${r.width}² | ${r.meshMs.toFixed(1)} | ${r.vertices} | ${r.triangles} | ${r.outlineVertices} | ${r.minAngle.toFixed(1)} |`);
const out = jsonOut();
if (out) writeFileSync(out, `${JSON.stringify({ mesh: { options: DEFAULT_MESH_OPTIONS_TEXT, upscale: "nearest neighbour, aspect kept, centred in a square canvas", rows } }, null, 2)}\n`);
