// Temporary folders for tests: each one is removed when the test process exits, passing or
// failing (npm test used to leave every run's folders in the system temp folder: 1,900 of them,
// 966 MB, after a few dozen runs). Set SPRITE_RIG_KEEP_TMP=1 to keep them for a look.
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

const made = [];
let hooked = false;

/** Makes a fresh folder named `prefix` + random letters in the system temp folder. */
export function tempDir(prefix) {
  const dir = mkdtempSync(join(tmpdir(), prefix));
  made.push(dir);
  if (!hooked) {
    hooked = true;
    process.on("exit", removeTempDirs);
  }
  return dir;
}

/** Removes every folder `tempDir` made (run at exit; safe to call again). */
export function removeTempDirs() {
  if (process.env.SPRITE_RIG_KEEP_TMP === "1") return;
  while (made.length) rmSync(made.pop(), { recursive: true, force: true });
}
