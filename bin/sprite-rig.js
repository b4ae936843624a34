#!/usr/bin/env node
// The sprite-rig command line: the same wasm core as the library, run in node.
//   sprite-rig rig IMAGE.png [more.png...] [--bones skeleton.json | --auto-bones] [--out DIR|FILE] [--preview]
//   sprite-rig pose RIG.json (--pose pose.json | --clip NAME --time T) [--out skinned.json] [--png out.png [--scale N]]
//   sprite-rig info RIG.json
//   sprite-rig export RIG.json --format spine|gltf|glb --out DIR
// Every flag: sprite-rig --help.
// Exit codes: 0 success, 1 bad input (one line naming the file and the problem), 2 internal error.
import { main } from "../js/cli.js";

// A reader that stops early (`sprite-rig info x.json | head -1`) closes the pipe: the output
// it wanted was written, so the command ends as it would have, without a stack trace.
process.stdout.on("error", (error) => {
  if (error?.code !== "EPIPE") throw error;
  process.exit(process.exitCode ?? 0);
});

process.exitCode = await main(process.argv.slice(2), { stdout: process.stdout, stderr: process.stderr });
