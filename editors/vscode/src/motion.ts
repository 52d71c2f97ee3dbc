// The motion commands' contract as the extension sees it (the server's dcml/motion_contract.py and docs/commands.md)
// and the result panel's HTML. No `vscode` import, so that it is unit-tested with plain Node.

/** The server's command ids and their titles (code lenses, palette, panel). */
export const MOTION_COMMANDS: Record<string, string> = {
  "dcml.simulate": "Simulate",
  "dcml.plan": "Plan",
  "dcml.track": "Track",
  "dcml.analyze": "Analyze",
};

/** The extension's palette commands (DCML: Simulate / Plan / Track / Analyze) → the server command each one runs. */
export const PALETTE_COMMANDS: Record<string, string> = {
  "dcml.simulateModel": "dcml.simulate",
  "dcml.planModel": "dcml.plan",
  "dcml.trackModel": "dcml.track",
  "dcml.analyzeModel": "dcml.analyze",
};

export interface MotionArguments {
  uri: string;
  model: string;
  scenario?: string;
  at?: Record<string, number>;
  outputDir?: string;
  /** Simulate, Plan, Track: the result panel's width (CSS px): the answer's plot is drawn for it. */
  panelWidth?: number;
}

/** The server's range for `panelWidth` (motion_contract.PANEL_WIDTHS). */
export const PANEL_WIDTHS: [number, number] = [200, 8000];

/** `args` with the panel's width for a command that plots (within the server's range), else as they are. */
export function withPanelWidth(command: string, args: MotionArguments, width: number | undefined): MotionArguments {
  if (command === "dcml.analyze" || width === undefined || !Number.isFinite(width)) {
    return args;
  }
  return { ...args, panelWidth: Math.round(Math.min(PANEL_WIDTHS[1], Math.max(PANEL_WIDTHS[0], width))) };
}

/** A command's answer (the keys of RESULT_KEYS in dcml/motion_contract.py). */
export interface MotionResult {
  command: string;
  model: string;
  uri: string;
  scenario: string | null;
  summary: string;
  details: Record<string, unknown>;
  files: Record<string, string>;
  outputDir: string;
  svg: string | null;
  cancelled: boolean;
}

export function isMotionResult(value: unknown): value is MotionResult {
  if (!value || typeof value !== "object") {
    return false;
  }
  const v = value as Record<string, unknown>;
  return (
    typeof v.command === "string" &&
    v.command in MOTION_COMMANDS &&
    typeof v.model === "string" &&
    typeof v.summary === "string" &&
    typeof v.files === "object" &&
    v.files !== null &&
    (v.svg === null || typeof v.svg === "string")
  );
}

/** The names of the models in a DCML text (`BEGIN Name`), in order. */
export function modelsIn(text: string): string[] {
  const names: string[] = [];
  for (const match of text.matchAll(/^\s*BEGIN\s+([A-Za-z_][A-Za-z0-9_]*)/gm)) {
    if (!names.includes(match[1])) {
      names.push(match[1]);
    }
  }
  return names;
}

/** Whether `uri` names a plot the motion commands wrote (the panel shows it: no second editor for it). */
export function isMotionPlot(uri: string): boolean {
  return /\.(simulation|plan|track)\.svg$/.test(uri);
}

export function escapeHtml(text: string): string {
  return text.replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]!);
}

/** A nonce for the panel's one script and style (the CSP allows nothing else). */
export function nonce(random: () => number = Math.random): string {
  const chars = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  let text = "";
  for (let i = 0; i < 32; i++) {
    text += chars.charAt(Math.floor(random() * chars.length));
  }
  return text;
}

/** The panel's page: strict CSP (no network, only this nonce's style and script), VS Code's colours, `body` below the
 * heading, and buttons that post `{type: <their data-post>}` to the extension. */
function page(heading: string, body: string, cspSource: string, once: string): string {
  const csp = [
    "default-src 'none'",
    `img-src ${cspSource} data:`,
    `style-src 'nonce-${once}'`,
    `script-src 'nonce-${once}'`,
  ].join("; ");
  return `<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="UTF-8">
<meta http-equiv="Content-Security-Policy" content="${csp}">
<meta name="viewport" content="width=device-width, initial-scale=1.0">
<title>${escapeHtml(`DCML ${heading}`)}</title>
<style nonce="${once}">
  body { font-family: var(--vscode-font-family); color: var(--vscode-foreground); }
  #plot { width: 100%; height: auto; background: white; cursor: zoom-in; }
  #plot.full { width: auto; max-width: none; cursor: zoom-out; }
  /* A dark theme (the webview's body says which): the white figure inverted, its colours' hues kept. */
  body.vscode-dark #plot, body.vscode-high-contrast:not(.vscode-high-contrast-light) #plot {
    filter: invert(0.9) hue-rotate(180deg);
  }
  #figure { overflow: auto; }
  pre { white-space: pre-wrap; font-family: var(--vscode-editor-font-family); }
  button { margin: 0.5em 0.5em 0.5em 0; }
  #failed { color: var(--vscode-errorForeground); }
</style>
</head>
<body>
<h2>${escapeHtml(heading)}</h2>
<div id="measure"></div>
${body}
<script nonce="${once}">
  const vscode = acquireVsCodeApi();
  // The width a plot has here: the server draws the next one for it (its labels keep their size).
  const measure = document.getElementById("measure");
  const size = () => vscode.postMessage({ type: "size", width: measure.clientWidth });
  size();
  let resized;
  window.addEventListener("resize", () => {
    clearTimeout(resized);
    resized = setTimeout(size, 200);
  });
  for (const button of document.querySelectorAll("button[data-post]")) {
    button.addEventListener("click", () => vscode.postMessage({ type: button.dataset.post }));
  }
  const plot = document.getElementById("plot");
  if (plot) plot.addEventListener("click", () => plot.classList.toggle("full"));
</script>
</body>
</html>`;
}

function headingOf(command: string, model: string): string {
  return `${MOTION_COMMANDS[command] ?? "Result"}: ${model}`;
}

/**
 * The panel: the plot (the SVG as a `data:` image, so that no script inside it can run; as wide as the panel, at its
 * own size on a click, "Open full size" in an editor of its own), the summary, the files written and a button to run
 * the command again.
 */
export function panelHtml(result: MotionResult, cspSource: string, once: string): string {
  const title = MOTION_COMMANDS[result.command] ?? "Result";
  const again = `${title} again`;
  const plot = result.svg
    ? `<div id="figure"><img id="plot" alt="${escapeHtml(`${title}: ${result.model}`)}" title="Click: the plot at its own size" src="data:image/svg+xml;base64,${Buffer.from(result.svg, "utf-8").toString("base64")}"></div>`
    : "";
  const full = result.svg && result.files.plot ? `<button id="full" type="button" data-post="open">Open full size</button>` : "";
  const files = Object.entries(result.files)
    .map(([role, file]) => `<li><code>${escapeHtml(role)}</code> ${escapeHtml(file)}</li>`)
    .join("");
  const note = result.cancelled ? `<p id="cancelled">Stopped early: the best result so far.</p>` : "";
  const body = `<button id="again" type="button" data-post="again">${escapeHtml(again)}</button>${full}
${note}
${plot}
<pre id="summary">${escapeHtml(result.summary)}</pre>
<ul id="files">${files}</ul>`;
  return page(headingOf(result.command, result.model), body, cspSource, once);
}

/** The panel while a run is under way (it replaces the previous result at once), with a Cancel button. */
export function runningHtml(command: string, model: string, cspSource: string, once: string): string {
  const stop = command === "dcml.plan" ? "Cancel (keeps the best path so far)" : "Cancel";
  const body = `<p id="running">Running ${escapeHtml(MOTION_COMMANDS[command] ?? command)} on ${escapeHtml(model)}…</p>
<button id="cancel" type="button" data-post="cancel">${escapeHtml(stop)}</button>`;
  return page(headingOf(command, model), body, cspSource, once);
}

/** The panel after a run that failed or was cancelled: what happened (the one line a notification also says). */
export function endedHtml(command: string, model: string, text: string, failed: boolean, cspSource: string, once: string): string {
  const again = `${MOTION_COMMANDS[command] ?? "Run"} again`;
  const body = `<p id="${failed ? "failed" : "stopped"}">${escapeHtml(text)}</p>
<button id="again" type="button" data-post="again">${escapeHtml(again)}</button>`;
  return page(headingOf(command, model), body, cspSource, once);
}
