// Starts Vite's dev server on the editor (www/), bound to 127.0.0.1.
import { fileURLToPath } from "node:url";
import { createServer } from "vite";

const configFile = fileURLToPath(new URL("../vite.config.js", import.meta.url));

/** Starts the server on `port` (0 picks a free one) and resolves to `{ server, url }`. */
export async function startEditorServer({ port = 0, strictPort = false, logLevel = "warn" } = {}) {
  const server = await createServer({ configFile, logLevel, server: { port, strictPort } });
  await server.listen();
  const address = server.httpServer.address();
  return { server, url: `http://127.0.0.1:${address.port}/` };
}
