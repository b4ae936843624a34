// Vite serves the editor from www/; the wasm package in pkg/ and the JS entries in js/ sit
// beside it, so the dev server may read the project folder.
import { fileURLToPath } from "node:url";
import { defineConfig } from "vite";

const root = fileURLToPath(new URL(".", import.meta.url));

export default defineConfig({
  root: `${root}www`,
  clearScreen: false,
  server: { host: "127.0.0.1", fs: { allow: [root] } },
  preview: { host: "127.0.0.1" },
  build: { outDir: `${root}target/www`, emptyOutDir: true, target: "es2022" },
});
