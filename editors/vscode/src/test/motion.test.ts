import * as assert from "node:assert/strict";
import { test } from "node:test";

import {
  MOTION_COMMANDS,
  MotionResult,
  PALETTE_COMMANDS,
  endedHtml,
  isMotionPlot,
  isMotionResult,
  modelsIn,
  panelHtml,
  runningHtml,
  withPanelWidth,
} from "../motion";

const result: MotionResult = {
  command: "dcml.simulate",
  model: "Bart",
  uri: "file:///w/bart.dcml",
  scenario: "/w/bart.toml",
  summary: "Bart: simulated to t = 10 s\n  final configuration: x = <1>",
  details: {},
  files: { csv: "/w/generated/Bart.simulation.csv", plot: "/w/generated/Bart.simulation.svg" },
  outputDir: "/w/generated",
  svg: '<?xml version="1.0"?><svg xmlns="http://www.w3.org/2000/svg"><script>alert(1)</script></svg>',
  cancelled: false,
};

test("the command ids and titles are the server's contract", () => {
  assert.deepEqual(MOTION_COMMANDS, {
    "dcml.simulate": "Simulate",
    "dcml.plan": "Plan",
    "dcml.track": "Track",
    "dcml.analyze": "Analyze",
  });
  assert.deepEqual(Object.values(PALETTE_COMMANDS).sort(), Object.keys(MOTION_COMMANDS).sort());
});

test("a result is recognised by its shape", () => {
  assert.ok(isMotionResult(result));
  assert.ok(isMotionResult({ ...result, command: "dcml.analyze", svg: null }));
  assert.ok(!isMotionResult({ ...result, command: "dcml.generate" }));
  assert.ok(!isMotionResult({ files: [] }));
  assert.ok(!isMotionResult(undefined));
});

test("the panel: strict CSP, the SVG as an image (its script never runs), the summary escaped, a button", () => {
  const html = panelHtml(result, "vscode-webview://abc", "N0NCE");
  const csp = /http-equiv="Content-Security-Policy" content="([^"]*)"/.exec(html)![1];
  assert.equal(csp, "default-src 'none'; img-src vscode-webview://abc data:; style-src 'nonce-N0NCE'; script-src 'nonce-N0NCE'");
  assert.ok(!html.includes("<svg"), "the SVG is not inlined");
  const src = /<img id="plot" [^>]*src="data:image\/svg\+xml;base64,([^"]+)"/.exec(html)![1];
  assert.equal(Buffer.from(src, "base64").toString("utf-8"), result.svg);
  assert.ok(html.includes("x = &lt;1&gt;"));
  assert.ok(html.includes('<button id="again" type="button" data-post="again">Simulate again</button>'));
  assert.ok(html.includes('<button id="full" type="button" data-post="open">Open full size</button>'));
  assert.equal((html.match(/<script/g) ?? []).length, 1);
  assert.ok(html.includes('<script nonce="N0NCE">'));
  const analysis = panelHtml({ ...result, command: "dcml.analyze", svg: null }, "x", "n");
  assert.ok(!analysis.includes("<img") && analysis.includes("Analyze again"));
  assert.ok(panelHtml({ ...result, command: "dcml.plan", cancelled: true }, "x", "n").includes("Stopped early"));
  const track = panelHtml({ ...result, command: "dcml.track", files: { plot: "/w/generated/Bart.track.svg" } }, "x", "n");
  assert.ok(track.includes("<h2>Track: Bart</h2>") && track.includes("Track again") && track.includes('<img id="plot"'));
});

test("models of a file, and the plots the panel shows", () => {
  assert.deepEqual(modelsIn("BEGIN A\nEND;\n  BEGIN B_2\nEND;\n// BEGIN C\nBEGIN A\n"), ["A", "B_2"]);
  assert.ok(isMotionPlot("file:///w/generated/Bart.simulation.svg"));
  assert.ok(isMotionPlot("file:///w/generated/Bart.plan.svg"));
  assert.ok(isMotionPlot("file:///w/generated/Bart.track.svg"));
  assert.ok(!isMotionPlot("file:///w/picture.svg"));
});

test("a run shows at once as running, with Cancel; then its failure in place of the old result", () => {
  const html = runningHtml("dcml.plan", "Car", "x", "N");
  assert.match(html, /<h2>Plan: Car<\/h2>/);
  assert.match(html, /<p id="running">Running Plan on Car…<\/p>/);
  assert.match(html, /<button id="cancel" type="button" data-post="cancel">Cancel \(keeps the best path so far\)<\/button>/);
  assert.ok(!html.includes("<img"), "no old plot");
  const failed = endedHtml("dcml.simulate", "Car", "dcml.simulate failed: <x>", true, "x", "N");
  assert.match(failed, /<p id="failed">dcml.simulate failed: &lt;x&gt;<\/p>/);
  assert.ok(failed.includes('data-post="again">Simulate again</button>') && !failed.includes('id="running"'));
  assert.match(endedHtml("dcml.plan", "Car", "Plan was cancelled.", false, "x", "N"), /<p id="stopped">/);
});

test("the plot follows a dark theme and fills the panel's width (its own size on a click)", () => {
  const html = panelHtml(result, "x", "N");
  assert.match(html, /body\.vscode-dark #plot[^{]*\{\s*filter: invert/);
  assert.match(html, /#plot \{ width: 100%;/);
  assert.match(html, /classList\.toggle\("full"\)/);
});

test("the panel's width goes to the commands that plot, within the server's range", () => {
  const args = { uri: "file:///w/a.dcml", model: "A" };
  assert.deepEqual(withPanelWidth("dcml.simulate", args, 512.4), { ...args, panelWidth: 512 });
  assert.deepEqual(withPanelWidth("dcml.plan", args, 90), { ...args, panelWidth: 200 });
  assert.deepEqual(withPanelWidth("dcml.track", args, 640), { ...args, panelWidth: 640 });
  assert.deepEqual(withPanelWidth("dcml.analyze", args, 512), args);
  assert.deepEqual(withPanelWidth("dcml.simulate", args, undefined), args);
  assert.match(panelHtml(result, "x", "N"), /postMessage\(\{ type: "size", width: measure\.clientWidth \}\)/);
});
