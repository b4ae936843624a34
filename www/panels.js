// Side panels: the mask summary and the status line.

/** Fills the `<dl>` with the mask summary. */
export function renderMaskPanel(dl, state) {
  const mask = state.mask;
  const rows = mask
    ? [
        ["Sprite", state.sprite?.name ?? ""],
        ["Size", `${mask.width} × ${mask.height}`],
        ["Threshold", String(mask.threshold)],
        ["Opaque pixels", mask.opaqueCount.toLocaleString("en")],
        ["Bounding box", mask.bbox ? `${mask.bbox.x}, ${mask.bbox.y}, ${mask.bbox.width} × ${mask.bbox.height}` : "none"],
      ]
    : [];
  dl.replaceChildren(
    ...rows.flatMap(([term, value]) => {
      const dt = document.createElement("dt");
      dt.textContent = term;
      const dd = document.createElement("dd");
      dd.textContent = value;
      return [dt, dd];
    }),
  );
  if (mask) {
    dl.dataset.opaqueCount = String(mask.opaqueCount);
    dl.dataset.threshold = String(mask.threshold);
  }
}

/** Shows the last error, or a ready message. */
export function renderStatus(p, state) {
  p.classList.toggle("error", Boolean(state.error));
  p.textContent = state.error ? `${state.error.code ?? "ERROR"}: ${state.error.message}` : state.mask ? "Ready." : "Loading…";
}
