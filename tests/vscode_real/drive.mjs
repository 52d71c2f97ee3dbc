// Drives a running code-server (real VS Code in the browser) with Debian's chromium through puppeteer-core, and
// writes what it saw to <out>/report.json; tests/test_vscode_real.py starts code-server and asserts on the report.
// It opens the workspace's model, reads the diagnostic in the Problems panel, a hover, the completion list, applies
// the quick fix and saves, runs "DCML: Generate code…", and then, when asked, "DCML: Analyze" (its panel), "DCML: Plan"
// on the --plan model (the panel's plot) and "DCML: Simulate" (the plot; "Simulate again" in the same panel).
// With the result panel open it then reads the code lenses of --lenses NAME (where they are, whether each is on
// screen and on top) and clicks its Simulate and Plan lenses; clicks the Plan lens of --cancel NAME (a long plan),
// reads the panel's running state and the notification's progress, and presses the notification's Cancel; clicks
// the Simulate lens of --error NAME (a scenario with a typo) and reads every notification; and asks for the quick
// fixes at --nofix NAME:LINE:COL.
// At the first step that fails it stops, keeps a screenshot <out>/<step>.png and exits 1; on success it keeps
// <out>/success.png (and <out>/<step>.png of the steps that take one). The window is 1280×800.
//   node drive.mjs --url URL --file NAME --puppeteer DIR --chromium PATH --out DIR
//     [--hover LINE:COL] [--completion LINE:COL] [--fix LINE:COL] [--target python] [--analyze] [--plan NAME]
//     [--simulate] [--lenses NAME] [--cancel NAME] [--error NAME] [--nofix NAME:LINE:COL]
// Positions are 1-based, as VS Code's "Go to Line/Column" takes them.
import { createRequire } from "node:module";
import { mkdirSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { parseArgs } from "node:util";

const { values: opts } = parseArgs({
  options: {
    url: { type: "string" },
    file: { type: "string" },
    puppeteer: { type: "string" },
    chromium: { type: "string", default: "/usr/bin/chromium" },
    out: { type: "string" },
    hover: { type: "string" },
    completion: { type: "string" },
    fix: { type: "string" },
    target: { type: "string", default: "python" },
    analyze: { type: "boolean", default: false },
    plan: { type: "string" },
    simulate: { type: "boolean", default: false },
    lenses: { type: "string" },
    cancel: { type: "string" },
    error: { type: "string" },
    nofix: { type: "string" },
    timeout: { type: "string", default: "30000" },
  },
});
for (const name of ["url", "file", "puppeteer", "out"]) {
  if (!opts[name]) {
    console.error(`drive.mjs: --${name} is required`);
    process.exit(2);
  }
}
const TIMEOUT = Number(opts.timeout);
mkdirSync(opts.out, { recursive: true });
// puppeteer-core lives in the install cache, not beside this file: load it from there.
const puppeteer = createRequire(join(opts.puppeteer, "package.json"))("puppeteer-core");

const report = { steps: [], timings: {} };
const save = () => writeFileSync(join(opts.out, "report.json"), JSON.stringify(report, null, 2));
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));
let page;

/** Runs one step, timing it; on failure keeps a screenshot and the error, and stops the run. */
async function step(name, body) {
  const started = Date.now();
  try {
    report[name] = await body();
    report.steps.push(name);
  } catch (error) {
    report.failed = { step: name, error: String(error?.stack ?? error) };
    // What VS Code said (a server that did not start says so in a notification).
    report.failed.notifications = await page
      ?.$$eval(".notification-list-item-message", (items) => items.map((item) => item.textContent))
      .catch(() => []);
    try {
      await page?.screenshot({ path: join(opts.out, `${name}.png`) });
      report.failed.screenshot = join(opts.out, `${name}.png`);
    } catch (shot) {
      report.failed.screenshot_error = String(shot);
    }
    throw error;
  } finally {
    report.timings[name] = Date.now() - started;
    save();
  }
}

/** Waits until `fn` (run in the page) returns something truthy, and returns it. */
async function until(fn, what, ...args) {
  try {
    const handle = await page.waitForFunction(fn, { timeout: TIMEOUT, polling: 100 }, ...args);
    return await handle.jsonValue();
  } catch (error) {
    throw new Error(`timed out after ${TIMEOUT} ms waiting for ${what}: ${error.message}`);
  }
}

async function press(...keys) {
  for (const key of keys.slice(0, -1)) await page.keyboard.down(key);
  await page.keyboard.press(keys[keys.length - 1]);
  for (const key of keys.slice(0, -1).reverse()) await page.keyboard.up(key);
}

/** The quick input (palette, quick open, pickers): waits until it shows, types `text`, waits for the focused row
 * to contain `expect` (or any row when none is given) and returns its label without accepting it. */
async function quickInput(text, expect) {
  await page.waitForSelector(".quick-input-widget .quick-input-box input", { visible: true, timeout: TIMEOUT });
  await page.keyboard.type(text);
  return await until(
    (expect) => {
      const row = document.querySelector(".quick-input-widget .quick-input-list .monaco-list-row.focused");
      const label = row?.getAttribute("aria-label") ?? row?.textContent ?? "";
      return (expect ? label.includes(expect) : label !== "") && label;
    },
    `a quick-input row ${expect ? `with "${expect}"` : ""} after typing "${text}"`,
    expect ?? "",
  );
}

async function quickInputClosed() {
  await until(() => {
    const widget = document.querySelector(".quick-input-widget");
    return !widget || widget.style.display === "none" || widget.offsetParent === null;
  }, "the quick input to close");
}

/** Runs a command from the palette (F1) by its title; `asks`: the command opens a picker of its own. */
async function palette(title, asks = false) {
  await press("F1");
  await quickInput(title, title);
  await press("Enter");
  if (!asks) await quickInputClosed();
}

/** Whether the palette has a command with this title (the palette is closed again). */
async function hasCommand(title) {
  await press("F1");
  await page.waitForSelector(".quick-input-widget .quick-input-box input", { visible: true, timeout: TIMEOUT });
  await page.keyboard.type(title);
  await sleep(500);
  const labels = await page.$$eval(".quick-input-widget .quick-input-list .monaco-list-row", (rows) =>
    rows.map((row) => row.getAttribute("aria-label") ?? row.textContent ?? ""),
  );
  await press("Escape");
  await quickInputClosed();
  return labels.some((label) => label.includes(title));
}

/** Moves the cursor with "Go to Line/Column" (Ctrl+G), 1-based "line:column". */
async function goTo(position) {
  await press("Control", "g");
  await page.waitForSelector(".quick-input-widget .quick-input-box input", { visible: true, timeout: TIMEOUT });
  await page.keyboard.type(position);
  await press("Enter");
  await quickInputClosed();
  const [line, column] = position.split(":").map(Number);
  await until(
    ([line, column]) => {
      const status = document.querySelector("#status\\.editor\\.selection")?.textContent ?? "";
      return status.includes(`Ln ${line}, Col ${column}`);
    },
    `the cursor at ${position} (status bar)`,
    [line, column],
  );
}

/** The active editor's visible lines, in order, with Monaco's non-breaking spaces as spaces. */
async function editorLines() {
  return await page.$$eval(".editor-group-container.active .monaco-editor .view-lines .view-line", (lines) =>
    lines
      .map((line) => [parseFloat(line.style.top) || 0, line.textContent.replace(/\u00a0/g, " ")])
      .sort((a, b) => a[0] - b[0])
      .map(([, text]) => text),
  );
}

/** `fn` run in a frame, or null when the frame cannot run it (gone: webviews replace theirs; not ready). */
async function inFrame(frame, fn, ...args) {
  try {
    return await frame.evaluate(fn, ...args);
  } catch {
    return null;
  }
}

/** The motion commands' webview panel (its page is in nested iframes): waits for a frame with the heading
 * "<title>: …" that was not there before `mark()`, and with a plot (an SVG, inline or as an image) when `plot`.
 * Returns what it shows and the frame. */
async function panel(title, plot) {
  const deadline = Date.now() + 3 * TIMEOUT;
  while (Date.now() < deadline) {
    for (const frame of page.frames()) {
      const shown = await inFrame(frame, (title) => {
        const heading = document.querySelector("h1, h2")?.textContent ?? "";
        if (window.dcmlBefore || !heading.startsWith(`${title}:`)) return null;
        if (document.querySelector("#running, #failed, #stopped")) return null; // not a result (see `panelState`)
        const image = document.querySelector('img[src^="data:image/svg+xml"]');
        const svg = image ?? document.querySelector("svg");
        const loaded = svg && (!image || (image.complete && image.naturalWidth > 0));
        const source = !loaded ? "" : image ? atob(image.src.split(",")[1]) : svg.outerHTML;
        const box = loaded ? svg.getBoundingClientRect() : { width: 0, height: 0 };
        return {
          heading,
          plot: loaded && {
            kind: image ? "img" : "svg",
            width: box.width,
            height: box.height,
            // the size the picture was drawn at, and the theme's filter on it
            natural: image ? image.naturalWidth : box.width,
            filter: getComputedStyle(svg).filter,
            theme: document.body.className,
            lines: (source.match(/<(path|polyline)\b/g) ?? []).length,
          },
          summary: document.querySelector("pre")?.textContent ?? document.body.innerText,
          cancelled: document.querySelector("#cancelled")?.textContent ?? null,
          buttons: [...document.querySelectorAll("button")].map((b) => b.textContent.trim()),
        };
      }, title);
      if (shown && (!plot || shown.plot?.width > 0)) return { ...shown, frame };
    }
    await sleep(250);
  }
  throw new Error(`no panel "${title}: …"${plot ? " with a plot" : ""} appeared in ${(3 * TIMEOUT) / 1000} s`);
}

/** The panel's page with the heading "<title>: …" and the element `selector` (its running state: #running; a failed
 * run: #failed), waited for; what it says and its buttons. */
async function panelState(title, selector, timeout = TIMEOUT) {
  const deadline = Date.now() + timeout;
  while (Date.now() < deadline) {
    for (const frame of page.frames()) {
      const shown = await inFrame(
        frame,
        (title, selector) => {
          const heading = document.querySelector("h2")?.textContent ?? "";
          const element = heading.startsWith(`${title}:`) && document.querySelector(selector);
          return element
            ? {
                heading,
                text: element.textContent,
                plot: Boolean(document.querySelector("#plot")),
                buttons: [...document.querySelectorAll("button")].map((b) => b.textContent.trim()),
              }
            : null;
        },
        title,
        selector,
      );
      if (shown) return shown;
    }
    await sleep(100);
  }
  throw new Error(`no panel "${title}: …" with ${selector} in ${timeout / 1000} s`);
}

/** The code lenses of the active editor: text, box, whether a command (a link) and whether it is on screen: inside
 * the editor's visible part (not under its scrollbar or the panel beside) and the topmost element at its centre. */
async function lenses() {
  return await page.$$eval(".editor-group-container.active .monaco-editor .codelens-decoration", (decorations) => {
    const editor = document
      .querySelector(".editor-group-container.active .monaco-editor .monaco-scrollable-element")
      .getBoundingClientRect();
    const scrollbar = document.querySelector(".editor-group-container.active .monaco-editor .scrollbar.vertical");
    const right = Math.min(editor.right, scrollbar ? scrollbar.getBoundingClientRect().left : editor.right);
    return decorations.flatMap((decoration) =>
      [...decoration.querySelectorAll(":scope > a, :scope > span")].filter((item) => item.textContent.trim() !== "|").map((item) => {
        const box = item.getBoundingClientRect();
        const x = box.left + box.width / 2, y = box.top + box.height / 2;
        const top = document.elementFromPoint(x, y);
        return {
          text: item.textContent.trim(),
          command: item.tagName === "A",
          left: box.left,
          right: box.right,
          top: box.top,
          x,
          y,
          editorRight: right,
          onScreen: box.width > 0 && box.left >= editor.left && box.right <= right && (top === item || item.contains(top)),
        };
      }),
    );
  });
}

/** The active editor's lens line, once it has settled: `title` is there, and the verdict no longer says
 * "analysing…" (its lens line is drawn again when it ends, and a click meanwhile can miss). */
async function settledLens(title) {
  let last = "";
  for (const deadline = Date.now() + TIMEOUT; Date.now() < deadline; ) {
    const line = await page.$$eval(".editor-group-container.active .monaco-editor .codelens-decoration", (items) =>
      items.map((item) => item.textContent).join("\n"),
    );
    if (line === last && line.includes(title) && !/analysing/.test(line)) return;
    last = line;
    await sleep(500);
  }
  throw new Error(`the lens line never settled with "${title}": ${last}`);
}

/** Clicks the active editor's lens `title` (the mouse, where it is drawn). */
async function clickLens(title) {
  await settledLens(title);
  const lens = await until(
    (title) => {
      const links = [...document.querySelectorAll(".editor-group-container.active .monaco-editor .codelens-decoration a")];
      const link = links.find((a) => a.textContent.trim() === title);
      if (!link) return null;
      const box = link.getBoundingClientRect();
      return { x: box.left + box.width / 2, y: box.top + box.height / 2 };
    },
    `the code lens "${title}"`,
    title,
  );
  await page.mouse.click(lens.x, lens.y);
  return lens;
}

/** The notifications' texts: the toasts shown now, or, with `center`, every one of the session's (the centre). */
async function notifications(center = false) {
  if (center) {
    await palette("Notifications: Show Notifications");
    await sleep(500);
  }
  const texts = await page.$$eval(
    center ? ".notifications-center .notification-list-item" : ".notification-toast .notification-list-item",
    (items) =>
      items.map((item) => ({
        message: item.querySelector(".notification-list-item-message")?.textContent ?? "",
        buttons: [...item.querySelectorAll(".monaco-button")].map((b) => b.textContent.trim()),
      })),
  );
  if (center) {
    await palette("Notifications: Hide Notifications");
  }
  return texts;
}

/** Marks every page shown now, so that `panel` waits for a new one. */
async function mark() {
  await Promise.all(page.frames().map((frame) => inFrame(frame, () => (window.dcmlBefore = true))));
}

/** Runs "DCML: <title>" from the palette on the active editor and returns the panel it shows. */
async function motion(title, plot) {
  if (!(await hasCommand(`DCML: ${title}`))) throw new Error(`the palette has no "DCML: ${title}"`);
  await mark();
  await palette(`DCML: ${title}`, true);
  // A picker (a model, a scenario) when there is a choice: take the first.
  await sleep(1500);
  const picker = await page.evaluate(() => {
    const input = document.querySelector(".quick-input-widget .quick-input-box input");
    return Boolean(input?.offsetParent) && input.placeholder;
  });
  if (picker) await press("Enter");
  const shown = await panel(title, plot);
  const tabs = await page.$$eval(".tabs-container .tab", (tabs) => tabs.map((tab) => tab.getAttribute("aria-label")));
  return { ...shown, picker, tabs };
}

/** Opens a workspace file with Quick Open (Ctrl+P) and waits for its editor. */
async function openFile(name) {
  await press("Control", "p");
  await quickInput(name, name);
  await press("Enter");
  await quickInputClosed();
  await until(
    (name) => document.querySelector(".tabs-container .tab.active")?.getAttribute("aria-label")?.includes(name),
    `an editor tab for ${name}`,
    name,
  );
  await page.waitForSelector(".editor-group-container.active .monaco-editor .view-line", { timeout: TIMEOUT });
}

const browser = await puppeteer.launch({
  executablePath: opts.chromium,
  headless: true,
  // Root in a container: no sandbox; no GPU; a fixed size for the screenshots.
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1280,800", "--lang=en-US"],
  defaultViewport: { width: 1280, height: 800 },
});
try {
  page = await browser.newPage();
  const consoleErrors = [];
  page.on("pageerror", (error) => consoleErrors.push(String(error)));
  report.console_errors = consoleErrors;

  await step("workbench", async () => {
    await page.goto(opts.url, { waitUntil: "domcontentloaded", timeout: TIMEOUT });
    await page.waitForSelector(".monaco-workbench .part.editor", { visible: true, timeout: TIMEOUT });
    // The explorer shows the workspace folder once the remote file system is connected.
    await page.waitForSelector(".explorer-folders-view .monaco-list-row", { visible: true, timeout: TIMEOUT });
    return { title: await page.title() };
  });

  await step("open", async () => {
    await openFile(opts.file);
    // The language mode in the status bar: the extension's `dcml` language is known to VS Code.
    const mode = await until(
      () => document.querySelector("#status\\.editor\\.mode")?.textContent?.trim(),
      "the language mode in the status bar",
    );
    return { mode, lines: await editorLines() };
  });

  await step("diagnostics", async () => {
    // The server's diagnostics arrive as squiggles once it has started; then the Problems panel lists them.
    await page.waitForSelector(".editor-group-container.active .monaco-editor .squiggly-error", {
      timeout: TIMEOUT,
    });
    await press("Control", "Shift", "M");
    const rows = await until(() => {
      const rows = [...document.querySelectorAll(".markers-panel .monaco-list-row")];
      const labels = rows.map((row) => row.getAttribute("aria-label") ?? row.textContent);
      return labels.some((label) => /error/i.test(label)) && labels;
    }, "an error in the Problems panel");
    const texts = await page.$$eval(".markers-panel .monaco-list-row", (rows) =>
      rows.map((row) => row.textContent.replace(/\u00a0/g, " ")),
    );
    const badge = await page.$eval(".markers-panel", () => {
      const tab = [...document.querySelectorAll(".panel .composite.title .action-item")].find((item) =>
        /problems/i.test(item.textContent ?? ""),
      );
      return tab?.textContent ?? "";
    });
    // Back to the editor for the next steps.
    await palette("View: Focus Active Editor Group");
    return { rows, texts, badge };
  });

  if (opts.hover) {
    await step("hover", async () => {
      await goTo(opts.hover);
      await palette("Show or Focus Hover");
      const text = await until(() => {
        const hovers = [...document.querySelectorAll(".monaco-hover")].filter(
          (hover) => hover.offsetParent !== null && !hover.classList.contains("hidden"),
        );
        const text = hovers.map((hover) => hover.innerText).join("\n").trim();
        return text !== "" && !/^loading/i.test(text) && text;
      }, "a hover");
      await press("Escape");
      return { text };
    });
  }

  if (opts.completion) {
    await step("completion", async () => {
      await goTo(opts.completion);
      await press("Control", " ");
      const size = await until(() => {
        const row = document.querySelector(".editor-widget.suggest-widget.visible .monaco-list-row");
        return row && Number(row.getAttribute("aria-setsize") || 0);
      }, "the suggest widget");
      // The list is virtual: page through it to read every label.
      const labels = new Set();
      for (let i = 0; i < 50 && labels.size < size; i++) {
        const seen = await page.$$eval(".editor-widget.suggest-widget.visible .monaco-list-row", (rows) =>
          rows.map((row) => row.querySelector(".label-name")?.textContent?.trim() ?? ""),
        );
        seen.filter(Boolean).forEach((label) => labels.add(label));
        await press("PageDown");
        await sleep(50);
      }
      await press("Escape");
      return { size, labels: [...labels].sort() };
    });
  }

  if (opts.fix) {
    await step("quickfix", async () => {
      await goTo(opts.fix);
      // Ctrl+. before the server's code actions for the new cursor position are in shows "no code
      // actions" (seen on a loaded machine): press it again, as a person would, until the menu opens.
      const menu = () => {
        const rows = [...document.querySelectorAll(".action-widget .monaco-list-row.action")];
        return rows.length > 0 && rows.map((row) => row.getAttribute("aria-label") ?? row.textContent);
      };
      let titles = null;
      for (const deadline = Date.now() + TIMEOUT; !titles && Date.now() < deadline; ) {
        await press("Control", ".");
        titles = await page
          .waitForFunction(menu, { timeout: 5000, polling: 100 })
          .then((handle) => handle.jsonValue())
          .catch(() => null);
        if (!titles) await press("Escape");
      }
      if (!titles) titles = await until(menu, "the quick fix menu");
      const before = await editorLines();
      // The first action is the preferred fix; it is focused: accept it.
      await press("Enter");
      const after = await until(
        (before) => {
          const lines = [...document.querySelectorAll(".editor-group-container.active .monaco-editor .view-line")]
            .map((line) => [parseFloat(line.style.top) || 0, line.textContent.replace(/\u00a0/g, " ")])
            .sort((a, b) => a[0] - b[0])
            .map(([, text]) => text);
          return JSON.stringify(lines) !== JSON.stringify(before) && lines;
        },
        "the text to change",
        before,
      );
      // The fixed model has no error: the squiggle goes away. Save, so the file on disk shows the fix.
      await until(
        () => !document.querySelector(".editor-group-container.active .monaco-editor .squiggly-error"),
        "the error squiggle to go",
      );
      await press("Control", "s");
      await until(
        () => !document.querySelector(".tabs-container .tab.active.dirty"),
        "the editor to be saved",
      );
      return { titles, before, after };
    });
  }

  await step("generate", async () => {
    await palette("DCML: Generate code", true);
    // The target picker: the palette's input is replaced by it.
    await until(
      () => {
        const input = document.querySelector(".quick-input-widget .quick-input-box input");
        return input?.offsetParent && input.value === "" && /target/i.test(input.placeholder);
      },
      "the target picker",
    );
    const picked = await quickInput(opts.target, opts.target);
    await press("Enter");
    const message = await until(() => {
      const toasts = [...document.querySelectorAll(".notification-toast .notification-list-item-message")];
      return toasts.map((toast) => toast.textContent).find((text) => /^DCML: (wrote|nothing)/.test(text ?? ""));
    }, "the generation's notification");
    return { picked, message };
  });

  const plain = ({ frame, ...shown }) => shown;
  if (opts.analyze) {
    await step("analyze", async () => plain(await motion("Analyze", false)));
  }

  if (opts.plan) {
    await step("plan", async () => {
      await openFile(opts.plan);
      return plain(await motion("Plan", true));
    });
    await openFile(opts.file);
  }

  if (opts.simulate) {
    await step("simulate", async () => {
      const first = await motion("Simulate", true);
      // "Simulate again" runs it again in the same panel: a new page in the same tab.
      const again = first.buttons.find((label) => / again$/.test(label));
      let rerun = null;
      if (again) {
        await mark();
        await first.frame.evaluate(() =>
          [...document.querySelectorAll("button")].find((b) => / again$/.test(b.textContent.trim())).click(),
        );
        rerun = plain(await panel("Simulate", true));
      }
      const tabs = await page.$$eval(".tabs-container .tab", (tabs) => tabs.map((tab) => tab.getAttribute("aria-label")));
      await sleep(500); // let the plot paint before the screenshot
      return { ...plain(first), again, rerun, tabs };
    });
  }

  // The rest runs with the result panel beside the editor, as a user has it after a first run.
  if (opts.lenses) {
    await step("lenses", async () => {
      await openFile(opts.lenses);
      await until(
        () => document.querySelectorAll(".editor-group-container.active .monaco-editor .codelens-decoration a").length >= 2,
        "the code lenses",
      );
      await settledLens("Plan"); // the verdict replaces "analysing…" when the analysis ends: the line as it then is
      const before = await lenses();
      await mark();
      await clickLens("Simulate");
      const simulated = plain(await panel("Simulate", true));
      await openFile(opts.lenses);
      const after = await lenses();
      await mark();
      await clickLens("Plan");
      const shownPlan = await panel("Plan", true);
      const planned = plain(shownPlan);
      // "Open full size": the plot file in an editor of its own (VS Code's image preview), then closed again.
      const tabs = () => [...document.querySelectorAll(".tabs-container .tab")].map((t) => t.getAttribute("aria-label") ?? "");
      await shownPlan.frame.evaluate(() => document.getElementById("full").click());
      const full = await until(
        (tabs) => eval(tabs)().find((label) => label.includes(".plan.svg")),
        "the plot opened full size",
        `(${tabs})`,
      );
      // Closed with its tab's close button (the palette ranks "Close All Editor Groups" first).
      await page.evaluate(() =>
        [...document.querySelectorAll(".tabs-container .tab")]
          .find((t) => (t.getAttribute("aria-label") ?? "").includes(".plan.svg"))
          .querySelector(".tab-actions .action-label")
          .click(),
      );
      await until(
        (tabs) => !eval(tabs)().some((label) => label.includes(".plan.svg")),
        "the full-size plot closed",
        `(${tabs})`,
      );
      await openFile(opts.lenses);
      if (await page.$(".part.panel:not(.hidden)")) {
        await press("Control", "j"); // the bottom panel closed for the picture (docs/images/vscode.png)
        await sleep(300);
      }
      await page.screenshot({ path: join(opts.out, "lenses.png") });
      return { before, after, simulated, planned, full };
    });
  }

  if (opts.cancel) {
    await step("cancel", async () => {
      await openFile(opts.cancel);
      await mark();
      await clickLens("Plan");
      // At once: the panel says the plan runs (the previous result is gone), with a Cancel button.
      const running = await panelState("Plan", "#running");
      // The notification: the run's title, a Cancel button, the server's progress.
      const toast = await until(
        () => {
          const items = [...document.querySelectorAll(".notification-toast .notification-list-item")];
          const item = items.find((i) => /^DCML: Plan /.test(i.querySelector(".notification-list-item-message")?.textContent ?? ""));
          return item && {
            message: item.querySelector(".notification-list-item-message").textContent,
            buttons: [...item.querySelectorAll(".monaco-button")].map((b) => b.textContent.trim()),
            progress: item.innerText,
          };
        },
        "the plan's notification",
      );
      // The server's progress arrives in it (its propagation count), then Cancel is pressed.
      const progress = await until(
        () => {
          const item = [...document.querySelectorAll(".notification-toast .notification-list-item")].find((i) =>
            /^DCML: Plan /.test(i.querySelector(".notification-list-item-message")?.textContent ?? ""),
          );
          const text = item?.querySelector(".notification-list-item-message")?.textContent ?? "";
          return /\d+ propagations/.test(text) && text;
        },
        "the server's progress in the notification",
      );
      await page.screenshot({ path: join(opts.out, "running.png") });
      const cancel = await page.evaluateHandle(() =>
        [...document.querySelectorAll(".notification-toast .notification-list-item")]
          .find((i) => /^DCML: Plan /.test(i.querySelector(".notification-list-item-message")?.textContent ?? ""))
          ?.querySelector(".monaco-button"),
      );
      await cancel.asElement().click();
      // The plan stops and shows its best path so far.
      const stopped = plain(await panel("Plan", true));
      return { running, toast, progress, stopped };
    });
  }

  if (opts.error) {
    await step("error", async () => {
      await openFile(opts.error);
      await clickLens("Simulate");
      const failed = await panelState("Simulate", "#failed");
      await until(
        () => [...document.querySelectorAll(".notification-toast .notification-list-item-message")].some((m) =>
          /omegaa/.test(m.textContent ?? ""),
        ),
        "the failure's notification",
      );
      await sleep(2000); // a second message would come now
      const toasts = await notifications();
      const all = await notifications(true);
      return { failed, toasts, all };
    });
  }

  if (opts.nofix) {
    await step("nofix", async () => {
      const [name, line, column] = opts.nofix.split(":");
      await openFile(name);
      await until(
        () => document.querySelectorAll(".editor-group-container.active .monaco-editor .codelens-decoration a").length > 0,
        "the code lenses (the server has checked the file)",
      );
      await goTo(`${line}:${column}`);
      await press("Control", ".");
      // The menu of actions, or VS Code's "No code actions available".
      const shown = await until(() => {
        const rows = [...document.querySelectorAll(".action-widget .monaco-list-row.action")];
        const none = document.querySelector(".monaco-editor-overlaymessage")?.textContent ?? "";
        return (rows.length > 0 || none !== "") && { titles: rows.map((r) => r.getAttribute("aria-label") ?? r.textContent), none };
      }, "the code action menu or its absence");
      await press("Escape");
      return shown;
    });
  }

  // The bottom panel closed (Ctrl+J) for the picture: the editor and the result panel get the height.
  if (await page.$(".part.panel:not(.hidden)")) {
    await press("Control", "j");
    await sleep(300);
  }
  await page.screenshot({ path: join(opts.out, "success.png") });
  report.ok = true;
  save();
} catch (error) {
  console.error(String(error?.stack ?? error));
  process.exitCode = 1;
} finally {
  await browser.close();
}
