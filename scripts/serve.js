// `npm start`: serves the editor on 127.0.0.1 and prints its address. PORT=N insists on a
// port; otherwise 5173 or the next free one.
import { startEditorServer } from "./server.js";

const port = Number(process.env.PORT ?? 5173);
const { url } = await startEditorServer({ port, strictPort: process.env.PORT !== undefined, logLevel: "info" });
console.log(`sprite-rig editor: ${url}  (Ctrl+C to stop)`);
