// The command line's logic, separate from process handling so tests can drive it.
import { closeSync, constants as fsConstants, existsSync, linkSync, lstatSync, mkdirSync, openSync, readFileSync, readlinkSync, realpathSync, renameSync, rmdirSync, statSync, unlinkSync, writeFileSync, writeSync } from "node:fs";
import { basename, dirname, extname, join, resolve, sep } from "node:path";
import { availableParallelism } from "node:os";
import { parseArgs } from "node:util";
import { threadId, Worker } from "node:worker_threads";
import * as core from "./node.js";

const USAGE = `usage:
  sprite-rig rig IMAGE.png [more.png...] [--bones skeleton.json | --auto-bones [--bone-count N] [--bend-angle DEG]]
                 [--out DIR|FILE] [--preview]
                 [--threshold N] [--tolerance PX] [--min-angle DEG] [--max-area PX2] [--spacing PX]
                 [--vertex-budget N] [--min-island-area PX] [--min-hole-area PX] [--no-holes]
                 [--smoothness PX] [--influences K] [--weights geodesic|smoothed] [--jobs N] [--quiet] [--json]
  sprite-rig pose RIG.json (--pose pose.json | --clip NAME --time T) [--out skinned.json] [--png out.png [--scale N]]
                 [--quiet] [--json]
  sprite-rig info RIG.json [--json]
  sprite-rig export RIG.json --format spine|gltf|glb --out DIR [--quiet] [--json]
  sprite-rig --help, sprite-rig COMMAND --help: this text; -h is --help, -o is --out, -j is --jobs

defaults: rig writes IMAGE.rig.json beside each image (--out DIR: into DIR; --out FILE.json: one image);
  --threshold 128, --tolerance 1, --min-angle 25, no --max-area or --spacing, --vertex-budget 20000,
  --min-island-area 16, --min-hole-area 16, holes kept; no bones unless --bones or --auto-bones;
  --smoothness 16, --influences 4, --weights geodesic; --jobs: the cores, at most 4;
  --auto-bones: --bend-angle 30, no --bone-count (the bend angle and the shape decide);
  pose: --time 0, --scale 1, the skinned vertices as {"layers": [{"name", "vertices"}]}`;

/** Flags that cannot be used together: bad input like any other (exit code 1), one line with a pointer to --help. */
class UsageError extends Error {}

/** A problem with the user's input: exit code 1, one line. */
class InputError extends Error {
  constructor(file, message) {
    super(file ? `${file}: ${message}` : message);
  }
}

const COMMON = { quiet: { type: "boolean", default: false }, json: { type: "boolean", default: false }, help: { type: "boolean", short: "h", default: false } };

const RIG_OPTIONS = {
  ...COMMON,
  bones: { type: "string" },
  "auto-bones": { type: "boolean", default: false },
  "bone-count": { type: "string" },
  "bend-angle": { type: "string" },
  out: { type: "string", short: "o" },
  preview: { type: "boolean", default: false },
  threshold: { type: "string" },
  tolerance: { type: "string" },
  "min-angle": { type: "string" },
  "max-area": { type: "string" },
  spacing: { type: "string" },
  "vertex-budget": { type: "string" },
  "min-island-area": { type: "string" },
  "min-hole-area": { type: "string" },
  "no-holes": { type: "boolean", default: false },
  smoothness: { type: "string" },
  influences: { type: "string" },
  weights: { type: "string" },
  jobs: { type: "string", short: "j" },
};

const POSE_OPTIONS = { ...COMMON, pose: { type: "string" }, clip: { type: "string" }, time: { type: "string" }, out: { type: "string", short: "o" }, png: { type: "string" }, scale: { type: "string" } };

function numberFlag(values, flag) {
  const raw = values[flag];
  if (raw === undefined) return undefined;
  const n = Number(raw);
  if (raw.trim() === "" || !Number.isFinite(n)) throw new InputError(null, `--${flag} needs a number, got "${raw}"`);
  return n;
}

/** The largest float32: the core keeps times in f32, so a larger --time would overflow there. */
const F32_MAX = 3.4028234663852886e38;

/** The smallest float32 above 0 (2^-149): a smaller --scale would be 0 in the core. */
const F32_MIN = 2 ** -149;

/** The --time flag of `pose --clip`: a number within the float32 range, 0 when not given. */
function timeFlag(values) {
  const t = numberFlag(values, "time") ?? 0;
  if (Math.abs(t) > F32_MAX) throw new InputError(null, `--time needs a number from -${F32_MAX} to ${F32_MAX} (the float32 range), got "${values.time}"`);
  return t;
}

/**
 * String flags that a command reads with its own check of the value, which refuses an empty
 * one with a line naming the flag (`--threshold needs a number, got ""`). Every other string
 * flag (a file, a folder, a clip's name) given an empty value is refused by `refuseEmpty`.
 */
const CHECKED_VALUES = new Set(["threshold", "tolerance", "min-angle", "max-area", "spacing", "vertex-budget", "min-island-area", "min-hole-area", "smoothness", "influences", "bone-count", "bend-angle", "jobs", "weights", "time", "scale", "format"]);

/**
 * Refuses, before any work, a string flag given an empty value (`--out ""`, `--png=`): it is
 * given, so it must not read as "not given" (which wrote the rig beside the image, or no PNG).
 */
function refuseEmpty(values, options) {
  for (const [name, option] of Object.entries(options)) {
    if (option.type === "string" && values[name] === "" && !CHECKED_VALUES.has(name)) throw new InputError(null, `--${name} needs a value`);
  }
}

function meshOptions(values) {
  const o = {
    threshold: numberFlag(values, "threshold"),
    tolerance: numberFlag(values, "tolerance"),
    minAngle: numberFlag(values, "min-angle"),
    maxArea: numberFlag(values, "max-area"),
    spacing: numberFlag(values, "spacing"),
    vertexBudget: numberFlag(values, "vertex-budget"),
    minIslandArea: numberFlag(values, "min-island-area"),
    minHoleArea: numberFlag(values, "min-hole-area"),
    keepHoles: values["no-holes"] ? false : undefined,
  };
  return Object.fromEntries(Object.entries(o).filter(([, v]) => v !== undefined));
}

function weightOptions(values) {
  const mode = values.weights;
  if (mode !== undefined && mode !== "geodesic" && mode !== "smoothed") {
    throw new InputError(null, `--weights must be "geodesic" or "smoothed", got "${mode}"`);
  }
  const o = { smoothness: numberFlag(values, "smoothness"), influences: numberFlag(values, "influences"), mode };
  return Object.fromEntries(Object.entries(o).filter(([, v]) => v !== undefined));
}

/** Options of the suggested skeleton (`--auto-bones`). */
function suggestOptions(values) {
  if (!values["auto-bones"] && (values["bone-count"] !== undefined || values["bend-angle"] !== undefined)) {
    throw new UsageError("--bone-count and --bend-angle need --auto-bones");
  }
  // The mesh's --min-island-area too: an island the mesh drops must get no bones (they would
  // weight no vertex), and one it keeps must get them (the suggestion's default is the mesh's).
  const o = { boneCount: numberFlag(values, "bone-count"), bendAngle: numberFlag(values, "bend-angle"), minIslandArea: numberFlag(values, "min-island-area") };
  return Object.fromEntries(Object.entries(o).filter(([, v]) => v !== undefined));
}

function readInput(file) {
  try {
    return readFileSync(file);
  } catch (error) {
    const reasons = { ENOENT: "no such file", EISDIR: "is a directory", ENOTDIR: "no such file (part of the path is a file, not a folder)", EACCES: "permission denied", EPERM: "permission denied" };
    throw new InputError(file, reasons[error.code] ?? error.message);
  }
}

/** A JSON input as text: bytes that are not UTF-8 are refused (JSON is UTF-8; decoding
 * would put U+FFFD in names and save them). */
function readText(file) {
  try {
    return new TextDecoder("utf-8", { fatal: true }).decode(readInput(file));
  } catch (error) {
    if (error instanceof InputError) throw error;
    throw new InputError(file, "is not UTF-8 text (JSON must be UTF-8)");
  }
}

function readJson(file) {
  const text = readText(file);
  try {
    JSON.parse(text);
  } catch (error) {
    throw new InputError(file, `malformed JSON: ${error.message}`);
  }
  return text;
}

/** Why the file system refused to write: a short reason for the one error line. */
const WRITE_ERRORS = {
  ENOTDIR: "part of the path is a file, not a folder",
  EISDIR: "is a folder",
  EACCES: "permission denied",
  EPERM: "permission denied",
  EROFS: "read-only file system",
  ENOSPC: "no space left on the device",
  EDQUOT: "disk quota exceeded",
  ENAMETOOLONG: "file name too long",
  EEXIST: "part of the path is a file, not a folder",
  // A folder of the path removed while the command ran (by another program), or a FIFO or
  // device (`writeInPlace`) gone before it was opened.
  ENOENT: "no such folder or file (was part of the path removed while writing?)",
  // A FIFO whose reader stopped reading before the end.
  EPIPE: "the reader of the pipe closed it before the end",
};

let scratchCount = 0;

/**
 * A name in `dir` for a file of this run: as short whatever the destination's name (which may
 * itself be as long as the file system allows), and unique across processes, worker threads
 * (--jobs) and the files of one thread.
 */
function scratchName(dir, suffix) {
  return join(dir, `.sprite-rig-${process.pid}-${threadId}-${scratchCount++}.${suffix}`);
}

/** Writes `data` to a new scratch file next to `path` and returns its name; never replaces a file. */
function writeTemp(path, data) {
  for (;;) {
    const temp = scratchName(dirname(path), "tmp");
    try {
      writeFileSync(temp, data, { flag: "wx" });
      return temp;
    } catch (error) {
      // A file left by an earlier run that had the same process id: take the next name.
      if (error?.code === "EEXIST") continue;
      if (existsSync(temp)) unlinkSync(temp);
      throw error;
    }
  }
}

/**
 * Refuses a destination that cannot take a file before any file is put in place, and says how
 * the file goes there: "staged" (a temporary file beside it, renamed over it) or "direct"
 * (`writeInPlace`). Refused: a folder there (EISDIR), also through a symbolic link; from lstat
 * a file where a folder of the path should be (ENOTDIR) or a name too long; a block device
 * (a disk: a rig document written over its first bytes would be no output but a broken disk)
 * and a socket file, which cannot be opened. A folder missing from the path is made later.
 */
function checkDestination(path) {
  const link = lstatSync(path, { throwIfNoEntry: false });
  if (!link) return "staged";
  let stat = link;
  if (link.isSymbolicLink()) {
    try {
      stat = statSync(path);
    } catch {
      return "staged"; // a link to nothing (or a loop of links): the link is replaced, as a file is
    }
  }
  if (stat.isDirectory()) throw Object.assign(new Error(`EISDIR: ${path} is a folder`), { code: "EISDIR", syscall: "rename" });
  if (stat.isBlockDevice()) throw Object.assign(new Error("is a block device (a disk), not a file"), { code: "EBLOCKDEVICE", syscall: "open" });
  if (link.isSymbolicLink() && descriptorOf(path) !== null) return "direct";
  if (stat.isSocket()) throw Object.assign(new Error("is a socket, not a file"), { code: "ESOCKET", syscall: "open" });
  return stat.isFile() ? "staged" : "direct";
}

/**
 * The descriptor of this process that `path` leads to through symbolic links, when it does:
 * `/dev/stdout` is `/proc/self/fd/1`, `/dev/fd/N` is `/proc/self/fd/N`. Else null.
 */
function descriptorOf(path) {
  const self = realPath("/proc/self");
  if (self === null) return null;
  let p = path;
  for (let hops = 0; hops < 40; hops++) {
    const dir = realPath(dirname(p));
    if (dir === null) return null;
    if (/^\/proc\/\d+(?:\/task\/\d+)?\/fd$/.test(dir)) return dir.startsWith(`${self}/`) && /^\d+$/.test(basename(p)) ? Number(basename(p)) : null;
    const at = join(dir, basename(p));
    if (!lstatSync(at, { throwIfNoEntry: false })?.isSymbolicLink()) return null;
    p = resolve(dir, readlinkSync(at));
  }
  return null;
}

/**
 * Writes `data` in place at an existing destination that is no regular file once symbolic
 * links are followed (a FIFO, a character device such as /dev/null or a terminal), or that is
 * one of this process's descriptors (`/dev/stdout`, whatever the shell opened there: a pipe,
 * a socket, `> out.json`): as a shell's `>` would, without a temporary file, a rename or a
 * file kept aside. Staged and renamed like a regular file, such a node was replaced by a
 * regular file (as root, /dev/null itself; /dev/stdout by a file in /dev), or the command was
 * refused (no room for temporary files in /dev). A descriptor is written itself, at its
 * offset (a socket, as node's pipes to a child are, cannot be opened again, and a file opened
 * again would start at 0); anything else is opened for writing, never created. What such a
 * write put there cannot be taken back, so `writeAll` does these last, after every regular
 * file is in place, and takes those back when one of these fails.
 */
function writeInPlace(path, data) {
  const bytes = typeof data === "string" ? Buffer.from(data) : data;
  const own = descriptorOf(path);
  const fd = own ?? openSync(path, fsConstants.O_WRONLY | (fsConstants.O_NOCTTY ?? 0));
  try {
    const pause = new Int32Array(new SharedArrayBuffer(4));
    for (let at = 0; at < bytes.length; ) {
      try {
        at += writeSync(fd, bytes, at, bytes.length - at);
      } catch (error) {
        // node makes its own stdout, a pipe or socket, non-blocking: wait for the reader.
        if (error?.code !== "EAGAIN") throw error;
        Atomics.wait(pause, 0, 0, 5);
      }
    }
  } finally {
    if (own === null) closeSync(fd);
  }
}

/**
 * Keeps the file at `path`, if there is one, under a scratch name next to it so that a failed
 * command can put it back; returns that name, or null when there is none. A second hard link
 * where the file system has them, so that `path` is never missing; else the file is moved
 * aside (also a symbolic link, which link() follows on some systems).
 */
function keepOld(path) {
  const stat = lstatSync(path, { throwIfNoEntry: false });
  if (!stat) return null;
  // A folder there (one this command made for another output, past checkDestination) is never
  // moved aside: the files in it would go with it.
  if (stat.isDirectory()) throw Object.assign(new Error(`EISDIR: ${path} is a folder`), { code: "EISDIR", syscall: "rename" });
  for (;;) {
    const old = scratchName(dirname(path), "old");
    if (lstatSync(old, { throwIfNoEntry: false })) continue;
    if (!stat.isSymbolicLink()) {
      try {
        linkSync(path, old);
        return old;
      } catch (error) {
        if (error?.code === "EEXIST") continue;
      }
    }
    renameSync(path, old);
    return old;
  }
}

/**
 * Writes all files or none: every destination is checked, each file goes to a temporary name
 * next to it, then all are renamed into place, keeping the files they replace until the last
 * is in place; when one fails, the ones already renamed are taken back and the old files put
 * back. A destination that is no regular file (a FIFO, /dev/null, /dev/stdout: `writeInPlace`)
 * is written in place, after all the others are in place: when that write fails, they are
 * taken back too (what the FIFO or device already took cannot be). A refusal of the file
 * system (a bad --out, permissions, a full disk) is bad input: one line naming the file and
 * why, no new file or folder left behind and the existing ones as they were.
 *
 * `options.takeBackFolders` (default true): remove the folders this call made when it fails.
 * `rig` passes false: its main thread makes the output folders before any image and removes
 * those left empty at the end, because a worker of `--jobs` that removed "its" folder on
 * failure took it from under another worker writing there. Exported for the tests.
 */
export function writeAll(files, { takeBackFolders = true } = {}) {
  // Normalized (`a/new/../b` is `a/b`), so the folders made are the ones the files go in.
  files = files.map(([path, data]) => [resolve(path), data]);
  const temps = [];
  const placed = [];
  const direct = [];
  // Folders this call created, each parent before its children, to take back on failure.
  const made = [];
  let current = null;
  try {
    const kinds = files.map(([path]) => {
      current = path;
      return checkDestination(path);
    });
    for (const [i, [path, data]] of files.entries()) {
      current = path;
      if (kinds[i] === "direct") {
        direct.push([path, data]);
        continue;
      }
      const first = mkdirSync(dirname(path), { recursive: true });
      if (first !== undefined && takeBackFolders) made.push(...foldersFrom(first, dirname(path)));
      temps.push([writeTemp(path, data), path]);
    }
    for (const [temp, path] of temps) {
      current = path;
      const entry = { path, old: keepOld(path), renamed: false };
      placed.push(entry);
      renameSync(temp, path);
      entry.renamed = true;
    }
    for (const [path, data] of direct) {
      current = path;
      writeInPlace(path, data);
    }
  } catch (error) {
    for (const { path, old, renamed } of placed.reverse()) {
      try {
        if (old) {
          renameSync(old, path);
          // When the new file never got there, `old` may be a second link to the file at `path`.
          if (lstatSync(old, { throwIfNoEntry: false })) unlinkSync(old);
        } else if (renamed) {
          unlinkSync(path);
        }
      } catch {
        // Best effort: the error to report is the one that stopped the command.
      }
    }
    for (const [temp] of temps) if (existsSync(temp)) unlinkSync(temp);
    for (const folder of made.reverse()) {
      try {
        rmdirSync(folder); // empty by now; one that is not stays
      } catch {
        // Best effort, as above.
      }
    }
    if (typeof error?.code === "string" && typeof error?.syscall === "string") {
      throw new InputError(current, `cannot write: ${WRITE_ERRORS[error.code] ?? error.message}`);
    }
    throw error;
  }
  for (const { old } of placed) {
    try {
      if (old) unlinkSync(old);
    } catch {
      // Every file is in place; a kept old one that cannot be removed does not undo that.
    }
  }
}

/**
 * Makes the folders `dirs` (absolute) and their missing parents before `rig` writes into them;
 * returns the folders made, for `removeEmptyFolders`. One that cannot be made is left to the
 * images that write there: each one's own write then fails, with its line naming its file and
 * why (as without this step).
 */
function makeFolders(dirs) {
  const made = [];
  for (const dir of new Set(dirs)) {
    try {
      const first = mkdirSync(dir, { recursive: true });
      if (first !== undefined) made.push(...foldersFrom(first, dir));
    } catch {
      // Reported by the images, as above.
    }
  }
  return made;
}

/**
 * Removes those of the folders `made` (by `makeFolders`) that are empty, deepest first so a
 * parent made for them goes once they have: one where anything was written stays.
 */
function removeEmptyFolders(made) {
  const depth = (p) => p.split(sep).length;
  for (const folder of [...made].sort((a, b) => depth(b) - depth(a))) {
    try {
      rmdirSync(folder);
    } catch {
      // Not empty (an output, or a file someone else put there), or already gone: it stays.
    }
  }
}

/**
 * Where a command's summary (the files written, or `--json`'s line) goes: standard error when
 * one of the outputs is this process's standard output (`--out /dev/stdout`), so the data
 * piped on is not followed by the list of files; else standard output.
 */
function summaryTo(io, paths) {
  return paths.some((p) => descriptorOf(p) === 1) ? io.stderr : io.stdout;
}

/** The folders from `first` down to `last` (one inside the other), `first` first. */
function foldersFrom(first, last) {
  const out = [];
  for (let p = last; ; p = dirname(p)) {
    out.unshift(p);
    if (p === first || dirname(p) === p) return out;
  }
}

/** The real path of `path` (symbolic links resolved) when it exists, else null. */
function realPath(path) {
  try {
    return realpathSync(path);
  } catch {
    return null;
  }
}

/**
 * Refuses, before any work, an output that is one of the command's input files (the same real
 * path): writing it would replace the input, e.g. `export t-rex.json --out .` with the Spine
 * skeleton `t-rex.json`. An output that does not exist yet is no input.
 */
function refuseOverwritingInputs(inputs, outputs) {
  // Nor may two outputs be one file (`pose --out a.png --png a.png`): the second would
  // replace the first.
  const seen = new Set();
  for (const out of outputs) {
    const key = realPath(dirname(resolve(out))) ?? dirname(resolve(out));
    const full = `${key}/${basename(out)}`;
    if (seen.has(full)) throw new InputError(null, `${out} is given for two outputs of one command`);
    seen.add(full);
  }
  // Nor may one output be inside another's path (`--png y/b.png --out y/b.png/a.json`): one
  // would need to be a file and a folder.
  for (const a of outputs) {
    for (const b of outputs) {
      const [ra, rb] = [resolve(a), resolve(b)];
      if (rb.startsWith(ra.endsWith(sep) ? ra : ra + sep)) throw new InputError(null, `${b} would be inside ${a}, another output of this command`);
    }
  }
  const real = new Map();
  for (const input of inputs) {
    const r = realPath(input);
    if (r !== null && !real.has(r)) real.set(r, input);
  }
  for (const out of outputs) {
    const input = real.get(realPath(out));
    if (input !== undefined) throw new InputError(null, `${out} would overwrite the input ${input}`);
  }
}

/** Turns a core error (with a `code`) into an input error for `file`. */
function wrap(file, fn) {
  try {
    return fn();
  } catch (error) {
    throw wrapped(file, error);
  }
}

/** What `wrap` throws for `error`: a coded error of the core becomes bad input naming `file`. */
function wrapped(file, error) {
  if (error instanceof InputError) return error;
  if (error && typeof error.code === "string" && error.code !== "INTERNAL") return new InputError(file, error.message);
  return error;
}

/** A progress bar on stderr, only when it is a terminal and not --quiet; `fraction` 0..1. */
function progress(io, quiet, fraction, text) {
  if (quiet || !io.stderr.isTTY) return;
  if (fraction === null) {
    io.stderr.write("\r\x1b[K");
    return;
  }
  const width = 24;
  const filled = Math.round(Math.min(1, Math.max(0, fraction)) * width);
  io.stderr.write(`\r\x1b[K[${"#".repeat(filled)}${".".repeat(width - filled)}] ${Math.round(fraction * 100)}% ${text}`);
}

/** The contact sheet of `rig --preview` next to the rig document `out`. */
function previewPath(out) {
  return out.replace(/\.json$/, "") + ".preview.png";
}

function outputPath(image, out, count) {
  const stem = basename(image, extname(image));
  if (!out) return join(dirname(image), `${stem}.rig.json`);
  if (count > 1 && /\.json$/i.test(out) && !out.endsWith("/") && !(existsSync(out) && statSync(out).isDirectory())) {
    throw new InputError(null, `--out ${out} names one file, but rig was given several images: give a folder`);
  }
  const isDir = (existsSync(out) && statSync(out).isDirectory()) || count > 1 || out.endsWith("/");
  return isDir ? join(out, `${stem}.rig.json`) : out;
}

/** How many images `rig` works on at once without --jobs: one per core, at most 4 and at most the images. */
export function defaultJobs(count) {
  return Math.max(1, Math.min(availableParallelism(), 4, count));
}

/** The --jobs flag: how many images are rigged at once (default: `defaultJobs`). */
function jobsFlag(values, count) {
  if (values.jobs === undefined) return defaultJobs(count);
  const n = Number(values.jobs);
  if (values.jobs.trim() === "" || !Number.isInteger(n) || n < 1 || n > 256) {
    throw new InputError(null, `--jobs needs a whole number from 1 to 256, got "${values.jobs}"`);
  }
  return Math.min(n, count);
}

/**
 * Rigs one image as `plan` says (plain data: it also crosses to the worker threads of
 * --jobs) and writes its files; `stage(k, what)` reports stage k of 3. Returns the image's
 * result line; a problem with the input is a result with `ok: false`, anything else throws.
 */
export function rigImage(plan, image, stage) {
  stage(0, "meshing");
  try {
    const png = readInput(image);
    const rig = wrap(image, () => core.Rig.fromPng(new Uint8Array(png.buffer, png.byteOffset, png.length), plan.mesh));
    try {
      if (plan.skeleton) {
        stage(1, "weighting");
        wrap(image, () => rig.setSkeleton(plan.skeleton));
        wrap(image, () => rig.computeWeights(plan.weights));
      } else if (plan.autoBones) {
        stage(1, "suggesting bones and weighting");
        wrap(image, () => rig.setSkeleton(rig.suggestSkeleton(plan.suggest)));
        wrap(image, () => rig.computeWeights(plan.weights));
      }
      stage(2, "writing");
      const out = resolve(outputPath(image, plan.out, plan.count));
      const files = [[out, rig.save()]];
      if (plan.preview) {
        files.push([previewPath(out), wrap(image, () => rig.renderPreview())]);
      }
      // The output folders are the main thread's (rigCommand makes them and removes those
      // left empty): an image whose write fails takes back its files, never a folder.
      writeAll(files, { takeBackFolders: false });
      const q = rig.quality();
      // Vertices no bone reached (they take straight-line weights): known here, where the
      // rig was weighted; a saved document does not record them (`info` reports null).
      const weighted = rig.skeleton().bones.length > 0;
      const unreached = weighted ? Array.from({ length: rig.layerCount }, (_, i) => rig.weights(i)?.unreachable.length ?? 0).reduce((a, b) => a + b, 0) : null;
      return { image, ok: true, out: files.map(([p]) => p), vertices: q.vertexCount, triangles: q.triangleCount, minAngle: q.minAngle, bones: rig.skeleton().bones.length, unreached };
    } finally {
      rig.free();
    }
  } catch (error) {
    if (!(error instanceof InputError)) throw error;
    return { image, ok: false, error: error.message };
  }
}

/**
 * Rigs `images` on `jobs` worker threads (js/cli-worker.js), each taking the next image when
 * it is done; resolves to the results in the order of `images`. An internal error in any
 * image stops them all and rejects with that error. Exported for the tests.
 */
export function rigInWorkers(plan, images, jobs, stage) {
  const results = new Array(images.length);
  return new Promise((resolveAll, rejectAll) => {
    let next = 0;
    let live = 0;
    let failed = false;
    const workers = [];
    const fail = (error) => {
      if (failed) return;
      failed = true;
      for (const w of workers) w.terminate();
      rejectAll(error);
    };
    const give = (worker) => {
      if (failed) return;
      if (next < images.length) {
        const i = next++;
        worker.postMessage({ i, image: images[i] });
        return;
      }
      worker.done = true;
      worker.terminate();
      if (--live === 0) resolveAll(results);
    };
    for (let j = 0; j < jobs; j++) {
      const worker = new Worker(new URL("./cli-worker.js", import.meta.url), { workerData: plan });
      worker.done = false;
      workers.push(worker);
      live++;
      worker.on("message", (m) => {
        if (m.stage !== undefined) {
          stage(m.i, m.stage, m.what);
        } else if (m.internal) {
          const error = new Error(m.message);
          error.stack = m.stack;
          fail(error);
        } else {
          results[m.i] = m.result;
          stage(m.i, 3, "done");
          give(worker);
        }
      });
      worker.on("error", fail);
      worker.on("exit", (code) => {
        if (!worker.done) fail(new Error(`a worker thread stopped (exit code ${code}) before its image was rigged`));
      });
      give(worker);
    }
  });
}

async function rigCommand(positionals, values, io) {
  if (positionals.length === 0) throw new InputError(null, "rig needs at least one image");
  // `--bones ""` is refused before (refuseEmpty), not read as "no skeleton".
  const hasBones = values.bones !== undefined;
  if (hasBones && values["auto-bones"]) throw new UsageError("give --bones or --auto-bones, not both");
  const mesh = meshOptions(values);
  const weights = weightOptions(values);
  // Without bones nothing is weighted, and the flags would be lost without a word.
  if (!hasBones && !values["auto-bones"] && Object.keys(weights).length) throw new UsageError("--smoothness, --influences and --weights need --bones or --auto-bones");
  const suggest = suggestOptions(values);
  const jobs = jobsFlag(values, positionals.length);
  {
    // Checked once up front on a small square, so a bad mesh or weight flag is one line (not
    // one per image, each blaming the image). Only option errors count here: what else the
    // probe runs into is the probe's, not the images'.
    const probe = core.Rig.fromRgba(new Uint8Array(16 * 16 * 4).fill(255), 16, 16);
    const optionError = (error) => {
      if (error?.code === "BAD_OPTION" || error?.code === "BAD_ARGUMENT") throw new InputError(null, error.message);
    };
    try {
      try {
        probe.remesh(mesh);
      } catch (error) {
        optionError(error);
        // On a 16 x 16 square only an option (a vertex budget over the maximum) hits a limit.
        if (error?.code === "LIMIT") throw new InputError(null, error.message);
      }
      probe.setSkeleton({ bones: [{ name: "probe", head: [2, 8], tail: [14, 8] }] });
      try {
        probe.computeWeights(weights);
      } catch (error) {
        optionError(error);
      }
    } finally {
      probe.free();
    }
  }
  if (values["auto-bones"]) {
    // Checked once up front so bad suggestion options fail before any image is read; after
    // the mesh flags, so a bad --min-island-area (which the suggestion takes too) is refused
    // with the mesh's words whether or not --auto-bones is given.
    const probe = core.Rig.fromRgba(new Uint8Array([0, 0, 0, 255]), 1, 1);
    try {
      probe.suggestSkeleton(suggest);
    } catch (error) {
      // The probe's one pixel is too small to get bones; only option errors matter here.
      if (error?.code === "BAD_ARGUMENT") throw new InputError(null, error.message);
      if (error?.code !== "BAD_IMAGE") throw error;
    } finally {
      probe.free();
    }
  }
  const skeleton = hasBones ? readJson(values.bones) : null;
  if (skeleton) {
    // Checked once up front so a bad skeleton names its own file.
    const probe = wrap(values.bones, () => core.Rig.fromRgba(new Uint8Array(16 * 16 * 4).fill(255), 16, 16));
    try {
      wrap(values.bones, () => probe.setSkeleton(skeleton));
      // Valid, but nothing to weight with: every image would fail on its own line.
      if (probe.skeleton().bones.length === 0) throw new InputError(values.bones, "the skeleton has no bones to weight with");
      // What weighting refuses in a skeleton that setSkeleton takes (a bone's smoothness past
      // 1e6): weighted once here, with the weight flags, so it is one line naming the
      // skeleton, not one per image blaming the image. The flags passed the probe above, so
      // an option error here is the skeleton's; anything else is the probe's own (a 16 x 16
      // square, bones anywhere), for the images to meet or not.
      try {
        probe.computeWeights(weights);
      } catch (error) {
        if (["BAD_OPTION", "BAD_ARGUMENT", "LIMIT"].includes(error?.code)) throw new InputError(values.bones, error.message);
      }
    } finally {
      probe.free();
    }
  }
  // Two different images must not write the same file: the later would silently replace the
  // earlier (and with --jobs, which one wins would depend on timing).
  const writers = new Map();
  for (const image of positionals) {
    const out = resolve(outputPath(image, values.out, positionals.length));
    const other = writers.get(out);
    if (other !== undefined && resolve(other) !== resolve(image)) throw new InputError(null, `${other} and ${image} would both write ${out}`);
    writers.set(out, image);
  }
  if (values.preview) {
    // The preview is named after the rig document: beside a FIFO or a device (`--out
    // /dev/stdout`) that would be a new file in /dev.
    for (const out of writers.keys()) {
      let kind = "staged";
      try {
        kind = checkDestination(out);
      } catch {
        // A destination that cannot take a file is reported by its image.
      }
      if (kind === "direct") throw new InputError(null, `--preview needs an --out that is a file or a folder, not ${out} (its preview would be ${previewPath(out)})`);
    }
  }
  const outputs = [...writers.keys()].flatMap((out) => (values.preview ? [out, previewPath(out)] : [out]));
  refuseOverwritingInputs(hasBones ? [...positionals, values.bones] : positionals, outputs);
  const plan = { mesh, weights, suggest, skeleton, autoBones: values["auto-bones"], out: values.out, preview: values.preview, count: positionals.length };
  // Three stages per image: decode and mesh, weights, write.
  const stages = new Array(positionals.length).fill(0);
  let stagesDone = 0;
  const stage = (i, k, what) => {
    stagesDone += k - stages[i];
    stages[i] = k;
    progress(io, values.quiet, stagesDone / (3 * positionals.length), `${i + 1}/${positionals.length} ${basename(positionals[i])}: ${what}`);
  };
  // The output folders are made here, before any image, and only here are they removed: at
  // the end, those left empty. A worker of --jobs that made a folder and removed it when its
  // own write failed took it from under another worker writing there (ENOENT, a good image
  // failed and the folder was gone). Workers make none that this did not (mkdir -p is a no-op
  // then), and take back only their own files.
  const made = makeFolders(outputs.map((out) => dirname(out)));
  let results;
  try {
    results =
      jobs > 1
        ? await rigInWorkers(plan, positionals, jobs, stage)
        : positionals.map((image, i) => {
            const result = rigImage(plan, image, (k, what) => stage(i, k, what));
            stage(i, 3, "done");
            return result;
          });
  } finally {
    removeEmptyFolders(made);
  }
  progress(io, values.quiet, null, "");
  const failed = results.filter((r) => !r.ok);
  const report = summaryTo(io, results.flatMap((r) => r.out ?? []));
  if (values.json) {
    report.write(`${JSON.stringify({ results })}\n`);
  } else {
    for (const r of results) {
      if (r.ok && !values.quiet) report.write(`${r.out.join(", ")}: ${r.vertices} vertices, ${r.triangles} triangles, min angle ${r.minAngle.toFixed(1)}°${values["auto-bones"] ? `, ${r.bones} suggested bones` : ""}${r.unreached ? `, ${r.unreached} vertices reached by no bone (straight-line weights)` : ""}\n`);
    }
    for (const r of failed) errorLine(io, r.error);
    if (positionals.length > 1 && failed.length) {
      errorLine(io, `${results.length - failed.length} of ${results.length} rigged; failed: ${failed.map((r) => r.image).join(", ")}`);
    }
  }
  return failed.length ? 1 : 0;
}

function loadRig(file) {
  const text = readText(file);
  return wrap(file, () => core.Rig.fromJSON(text));
}

function poseCommand(positionals, values, io) {
  if (positionals.length !== 1) throw new InputError(null, "pose needs exactly one rig document");
  const [file] = positionals;
  // Empty values were refused before (refuseEmpty): a flag here is given or undefined.
  if (values.pose !== undefined && values.clip !== undefined) throw new InputError(null, "give --pose or --clip, not both");
  if (values.pose === undefined && values.clip === undefined) throw new InputError(null, "pose needs --pose FILE or --clip NAME --time T");
  if (values.out === undefined && values.png === undefined) throw new InputError(null, "pose needs --out FILE and/or --png FILE");
  if (values.time !== undefined && values.clip === undefined) throw new UsageError("--time needs --clip");
  if (values.scale !== undefined && values.png === undefined) throw new UsageError("--scale needs --png");
  const time = values.clip !== undefined ? timeFlag(values) : 0;
  const scale = numberFlag(values, "scale") ?? 1;
  if (!(scale > 0)) throw new InputError(null, `--scale must be above 0, got ${values.scale}`);
  // The core takes the scale as a float32: past the largest one it is infinite there, below
  // the smallest it is 0, and either was refused as the rig document's fault.
  if (scale > F32_MAX || scale < F32_MIN) throw new InputError(null, `--scale must be a float32 above 0, from ${F32_MIN} to ${F32_MAX}, got "${values.scale}"`);
  const out = values.out && resolve(values.out);
  const png = values.png && resolve(values.png);
  refuseOverwritingInputs(values.pose ? [file, values.pose] : [file], [out, png].filter(Boolean));
  const pose = values.pose ? readJson(values.pose) : null;
  const rig = loadRig(file);
  try {
    const sample = pose ?? wrap(file, () => rig.sampleClip(values.clip, time));
    const doc = rig.toJSON();
    const layers = doc.layers.map((layer, i) => ({ name: layer.name, vertices: Array.from(wrap(values.pose ?? file, () => rig.skin(sample, i)), shortestFloat32) }));
    const files = [];
    if (out) files.push([out, `${JSON.stringify({ layers })}\n`]);
    if (png) {
      let bytes;
      try {
        bytes = rig.renderPose(sample, scale);
      } catch (error) {
        // A canvas too large for the render is the scale's doing, not the document's.
        if (error?.code === "LIMIT" && values.scale !== undefined) throw new InputError(null, `--scale ${values.scale}: ${error.message}`);
        throw wrapped(file, error);
      }
      files.push([png, bytes]);
    }
    writeAll(files);
    const report = summaryTo(io, files.map(([p]) => p));
    if (values.json) report.write(`${JSON.stringify({ written: files.map(([p]) => p) })}\n`);
    else if (!values.quiet) report.write(`${files.map(([p]) => p).join(", ")}\n`);
  } finally {
    rig.free();
  }
  return 0;
}

const EXPORT_OPTIONS = { ...COMMON, format: { type: "string" }, out: { type: "string", short: "o" } };

/** The file stem of a rig document: `t-rex.rig.json` and `t-rex.json` give `t-rex`. */
function rigStem(file) {
  return basename(file).replace(/\.json$/i, "").replace(/\.rig$/i, "") || "skeleton";
}

function exportCommand(positionals, values, io) {
  if (positionals.length !== 1) throw new InputError(null, "export needs exactly one rig document");
  const [file] = positionals;
  const format = values.format;
  if (!["spine", "gltf", "glb"].includes(format)) throw new InputError(null, `--format must be spine, gltf or glb, got "${format ?? ""}"`);
  if (!values.out) throw new InputError(null, "export needs --out DIR");
  const name = rigStem(file);
  const dir = resolve(values.out);
  if (existsSync(dir) && !statSync(dir).isDirectory()) throw new InputError(values.out, "is not a directory");
  // The atlas page's name comes from the export (which makes the name safe for the atlas);
  // the other names are known before: refuse those early, all of them again before writing.
  const named = (format === "spine" ? ["json", "atlas"] : [format]).map((ext) => join(dir, `${name}.${ext}`));
  refuseOverwritingInputs([file], named);
  const rig = loadRig(file);
  try {
    let files;
    if (format === "spine") {
      const spine = wrap(file, () => rig.exportSpine(name));
      files = [[named[0], spine.json], [named[1], spine.atlas], [join(dir, spine.page), spine.png]];
    } else if (format === "gltf") {
      files = [[named[0], wrap(file, () => rig.exportGltf(name))]];
    } else {
      files = [[named[0], wrap(file, () => rig.exportGlb(name))]];
    }
    refuseOverwritingInputs([file], files.map(([path]) => path));
    writeAll(files);
    const report = summaryTo(io, files.map(([p]) => p));
    if (values.json) report.write(`${JSON.stringify({ written: files.map(([p]) => p) })}\n`);
    else if (!values.quiet) report.write(`${files.map(([p]) => p).join(", ")}\n`);
  } finally {
    rig.free();
  }
  return 0;
}

function infoCommand(positionals, values, io) {
  if (positionals.length !== 1) throw new InputError(null, "info needs exactly one rig document");
  const [file] = positionals;
  const rig = loadRig(file);
  try {
    const doc = rig.toJSON();
    const layers = doc.layers.map((layer, i) => {
      const vertices = layer.mesh.vertices.length / 2;
      const w = layer.weights;
      const used = w ? countInfluences(w) : null;
      return {
        name: layer.name,
        vertices,
        triangles: layer.mesh.triangles.length / 3,
        loops: layer.mesh.loops?.length ?? 0,
        quality: rig.quality(i),
        // `unreached` (the vertices no bone reached, which weighting gives straight-line
        // weights) is null: a document does not store which they are, and their weights,
        // like every vertex's, sum to 1, so nothing in it tells them apart (and on a rig
        // loaded from one, weights().unreachable is empty, which read as a wrong 0). The field
        // stays: the JSON's fields are a contract.
        weights: w ? { influences: w.influences, verticesByInfluencesUsed: used, unreached: null } : null,
      };
    });
    const info = { file, width: doc.width, height: doc.height, bones: doc.skeleton.bones.length, clips: (doc.clips ?? []).map((c) => c.name), skinning: doc.skinning, layers };
    if (values.json) {
      io.stdout.write(`${JSON.stringify(info)}\n`);
    } else {
      io.stdout.write(`${file}: ${info.width}x${info.height}, ${info.bones} bones, ${info.layers.length} layers, clips: ${info.clips.join(", ") || "none"}, skinning ${info.skinning}\n`);
      for (const l of layers) {
        io.stdout.write(`  layer ${l.name}: ${l.vertices} vertices, ${l.triangles} triangles, ${l.loops} boundary loops\n`);
        const q = l.quality;
        if (q) {
          io.stdout.write(
            `    mesh: min angle ${q.minAngle.toFixed(1)}°, ${(q.shareUnder20Deg * 100).toFixed(1)}% under 20°, ` +
              `${q.opaquePixelsOutside - q.opaquePixelsDropped} opaque px outside, ${q.transparentPixelsInside} transparent px inside, ` +
              `IoU ${q.iou.toFixed(4)}, outline error ${q.outlineMaxDistance.toFixed(2)} px, loops ${q.meshLoops}/${q.maskLoopsKept}` +
              `${q.dropped.length ? `, ${q.dropped.length} specks dropped` : ""}${q.warnings.length ? `; warnings: ${q.warnings.join("; ")}` : ""}\n`,
          );
        }
        if (l.weights) {
          const byK = l.weights.verticesByInfluencesUsed.map((n, k) => `${k}: ${n}`).join(", ");
          io.stdout.write(`    weights: up to ${l.weights.influences} influences; vertices by influences used {${byK}}\n`);
        } else {
          io.stdout.write("    weights: none\n");
        }
      }
    }
  } finally {
    rig.free();
  }
  return 0;
}

/** The shortest decimal that reads back as the same float32 (as the rig document writes them). */
function shortestFloat32(x) {
  for (let p = 1; p < 9; p++) {
    const y = Number(x.toPrecision(p));
    if (Math.fround(y) === x) return y;
  }
  return Number(x.toPrecision(9));
}

/** How many vertices use 0, 1, ... K influences (non-zero weights). */
function countInfluences(w) {
  const k = w.influences;
  const counts = new Array(k + 1).fill(0);
  for (let v = 0; v < w.values.length / k; v++) {
    let used = 0;
    for (let j = 0; j < k; j++) if (w.values[v * k + j] > 0) used++;
    counts[used]++;
  }
  return counts;
}

/** Each command's flags, as parseArgs takes them. Exported for the tests (--help lists them all). */
export const OPTION_TABLES = { rig: RIG_OPTIONS, pose: POSE_OPTIONS, info: COMMON, export: EXPORT_OPTIONS };

/**
 * Writes one `sprite-rig: ` line to stderr: the one place that does, so that each is one line
 * whatever it quotes (a file name with a line break, node's parseArgs messages that span
 * several lines): line breaks, and the blanks around them, become one space.
 */
function errorLine(io, message) {
  const line = String(message).split(/\r\n|[\n\r\v\f\u0085\u2028\u2029]/).map((l) => l.trim()).filter(Boolean).join(" ");
  io.stderr.write(`sprite-rig: ${line}\n`);
}

/** Runs the command line; resolves to the exit code. */
export async function main(argv, io) {
  const [command, ...rest] = argv;
  const runs = { rig: rigCommand, pose: poseCommand, info: infoCommand, export: exportCommand };
  const commands = Object.fromEntries(Object.entries(runs).map(([name, run]) => [name, [run, OPTION_TABLES[name]]]));
  if (argv.length === 0) {
    errorLine(io, "no command given; sprite-rig --help lists the commands");
    return 1;
  }
  if (command === "--help" || command === "-h") {
    io.stdout.write(`${USAGE}\n`);
    return 0;
  }
  const entry = Object.hasOwn(commands, command) ? commands[command] : undefined;
  if (!entry) {
    errorLine(io, `unknown command "${command}" (commands: rig, pose, info, export; see sprite-rig --help)`);
    return 1;
  }
  const [run, options] = entry;
  try {
    const { values, positionals } = parseArgs({ args: rest, options, allowPositionals: true, strict: true });
    if (values.help) {
      io.stdout.write(`${USAGE}\n`);
      return 0;
    }
    refuseEmpty(values, options);
    return await run(positionals, values, io);
  } catch (error) {
    if (error instanceof UsageError) {
      errorLine(io, `${error.message} (see sprite-rig --help)`);
      return 1;
    }
    if (error instanceof InputError || error?.code?.startsWith?.("ERR_PARSE_ARGS")) {
      errorLine(io, error.message);
      return 1;
    }
    io.stderr.write(`sprite-rig: internal error: ${error?.stack ?? error}\n`);
    return 2;
  }
}
