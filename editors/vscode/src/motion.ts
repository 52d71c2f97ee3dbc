// The motion commands' contract as the extension sees it (the server's dcml/motion_contract.py and docs/commands.md)
// and the result panel's HTML. No `vscode` import, so that it is unit-tested with plain Node.

/** The server's command ids and their titles (code lenses, palette, panel). */
export const MOTION_COMMANDS: Record<string, string> = {
  "dcml.simulate": "Simulate",
  "dcml.plan": "Plan",
  "dcml.analyze": "Analyze",
};

/** The extension's palette commands (DCML: Simulate / Plan / Analyze) → the server command each one runs. */
export const PALETTE_COMMANDS: Record<string, string> = {
  "dcml.simulateModel": "dcml.simulate",
  "dcml.planModel": "dcml.plan",
  "dcml.analyzeModel": "dcml.analyze",
};

export interface MotionArguments {
  uri: string;
  model: string;
  scenario?: string;
  at?: Record<string, number>;
  outputDir?: string;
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
  return /\.(simulation|plan)\.svg$/.test(uri);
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

/**
 * The panel: the plot (the SVG as a `data:` image, so that no script inside it can run), the summary, the files written
 * and a button to run the command again. Strict CSP: no network, only this nonce's style and script.
 */
export function panelHtml(result: MotionResult, cspSource: string, once: string): string {
  const title = MOTION_COMMANDS[result.command] ?? "Result";
  const again = `${title} again`;
  const csp = [
    "default-src 'none'",
    `img-src ${cspSource} data:`,
    `style-src 'nonce-${once}'`,
    `script-src 'nonce-${once}'`,
  ].join("; ");
  const plot = result.svg
    ? `<img id="plot" alt="${escapeHtml(`${title}: ${result.model}`)}" src="data:image/svg+xml;base64,${Buffer.from(result.svg, "utf-8").toString("base64")}">`
    : "";
  const files = Object.entries(result.files)
    .map(([role, file]) => `<li><code>${escapeHtml(role)}</code> ${escapeHtml(file)}</li>`)
    .join("");
  const note = result.cancelled ? `<p id="cancelled">Stopped early: the best result so far.</p>` : "";
  return `<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="UTF-8">
<meta http-equiv="Content-Security-Policy" content="${csp}">
<meta name="viewport" content="width=device-width, initial-scale=1.0">
<title>${escapeHtml(`DCML ${title}: ${result.model}`)}</title>
<style nonce="${once}">
  body { font-family: var(--vscode-font-family); color: var(--vscode-foreground); }
  #plot { max-width: 100%; background: white; }
  pre { white-space: pre-wrap; font-family: var(--vscode-editor-font-family); }
  button { margin: 0.5em 0; }
</style>
</head>
<body>
<h2>${escapeHtml(`${title}: ${result.model}`)}</h2>
<button id="again" type="button">${escapeHtml(again)}</button>
${note}
${plot}
<pre id="summary">${escapeHtml(result.summary)}</pre>
<ul id="files">${files}</ul>
<script nonce="${once}">
  const vscode = acquireVsCodeApi();
  document.getElementById("again").addEventListener("click", () => vscode.postMessage({ type: "again" }));
</script>
</body>
</html>`;
}
