// The DCML extension: the `dcml` language (grammar and configuration come from package.json) and the dcml-lsp client.
import * as vscode from "vscode";
import {
  ExecuteCommandParams,
  ExecuteCommandRequest,
  LSPErrorCodes,
  LanguageClient,
  LanguageClientOptions,
  ResponseError,
  ServerOptions,
  TransportKind,
} from "vscode-languageclient/node";

import { generateArguments, languageOf, offeredTargets, previewFiles, writtenPaths } from "./generated";
import {
  MOTION_COMMANDS,
  MotionArguments,
  PALETTE_COMMANDS,
  isMotionPlot,
  isMotionResult,
  modelsIn,
  withPanelWidth,
} from "./motion";
import { MotionPanel } from "./panel";
import { MotionProgress, ProgressValue, progressTitle } from "./progress";
import { resolveServer } from "./server";

const LANGUAGE = "dcml";
const SERVER_GENERATE = "dcml.generate";
const SERVER_PREVIEW = "dcml.preview";

const TARGET_LABELS: Record<string, string> = {
  java: "Java — Apache Commons Math 3 (IFirstOrderModel)",
  python: "Python — NumPy / SciPy solve_ivp",
  c: "C99 — header and source",
  cpp: "C++17 — header-only, Boost.Odeint",
  casadi: "CasADi — SX functions and RK4 step for MPC",
};

let client: LanguageClient | undefined;
let output: vscode.LogOutputChannel | undefined;
let missing: string | undefined;
/** The motion runs' progress, shown in their own notifications (see `runMotion`). */
const motionProgress = new MotionProgress();

function workspaceFolderPath(): string | undefined {
  return vscode.workspace.workspaceFolders?.[0]?.uri.fsPath;
}

async function startClient(context: vscode.ExtensionContext): Promise<void> {
  const configured = vscode.workspace.getConfiguration("dcml").get<string>("server.path", "dcml-lsp");
  // A workspace's own .venv is tried only in a trusted workspace: it is a program the workspace brings.
  const venvFolders = vscode.workspace.isTrusted
    ? (vscode.workspace.workspaceFolders ?? []).map((folder) => folder.uri.fsPath)
    : [];
  const resolution = resolveServer(configured, process.env, workspaceFolderPath(), venvFolders);
  if ("error" in resolution) {
    missing = resolution.error;
    output?.appendLine(missing);
    const choice = await vscode.window.showErrorMessage(missing, "Open Settings");
    if (choice === "Open Settings") {
      await vscode.commands.executeCommand("workbench.action.openSettings", "dcml.server.path");
    }
    return;
  }
  missing = undefined;
  const serverOptions: ServerOptions = { command: resolution.command, transport: TransportKind.stdio };
  const clientOptions: LanguageClientOptions = {
    documentSelector: [
      { scheme: "file", language: LANGUAGE },
      { scheme: "untitled", language: LANGUAGE },
    ],
    outputChannel: output,
    synchronize: {
      configurationSection: "dcml",
      // Models changed on disk are re-checked; scenarios (.toml) decide the Simulate, Plan and Track lenses.
      fileEvents: [
        vscode.workspace.createFileSystemWatcher("**/*.dcml"),
        vscode.workspace.createFileSystemWatcher("**/*.toml"),
      ],
    },
    middleware: {
      // A motion run's progress goes to its notification (with Cancel), not to a status-bar spinner; its end still
      // reaches languageclient, which then forgets the token.
      handleWorkDoneProgress: (token, params, next) => {
        if (!motionProgress.handle(token, params as ProgressValue) || params.kind === "end") {
          next(token, params);
        }
      },
      window: {
        // The motion commands' plots are shown in the result panel: not a second time as an editor.
        showDocument: async (params, token, next) => (isMotionPlot(params.uri) ? { success: true } : next(params, token)),
      },
      // The server's code lenses run `dcml.generate` and `dcml.preview` directly: show their answers too.
      executeCommand: async (command, args, next) => {
        if (command in MOTION_COMMANDS) {
          return runMotion(command, args);
        }
        if ((command === SERVER_GENERATE || command === SERVER_PREVIEW) && args.length > 0) {
          const first = args[0] as Record<string, unknown> | undefined;
          // No target, or the server's one "Generate…" lens (its `targets`): the user picks one.
          if (first && typeof first === "object" && (!first.target || Array.isArray(first.targets))) {
            const target = await pickTarget();
            if (!target) {
              return undefined;
            }
            const { targets: _offered, ...rest } = first;
            args = [{ ...rest, target }, ...args.slice(1)];
          }
        }
        const result = await next(command, args);
        if (command === SERVER_GENERATE) {
          await reportWritten(result);
        } else if (command === SERVER_PREVIEW) {
          await showPreview(result, String((args[0] as Record<string, unknown> | undefined)?.target ?? ""));
        }
        return result;
      },
    },
  };
  client = new LanguageClient(LANGUAGE, "DCML Language Server", serverOptions, clientOptions);
  try {
    await client.start();
  } catch (error) {
    const message = `The DCML language server (${resolution.command} --stdio) failed to start: ${error instanceof Error ? error.message : String(error)}`;
    output?.appendLine(message);
    void vscode.window.showErrorMessage(message);
  }
  context.subscriptions.push({ dispose: () => void client?.stop() });
}

/**
 * A motion command (a lens, the palette, the panel's "again"): the panel shows it running at once; a notification shows
 * the server's progress and has Cancel (so has the panel), which sends $/cancelRequest — a plan then answers with its
 * best path so far. Its answer goes to the panel, its failure is said once: the request is sent here rather than
 * through languageclient's executeCommand, whose own error handling shows a second, raw message ("Request
 * workspace/executeCommand failed", the error's data as [object Object]).
 */
async function runMotion(command: string, args: unknown[]): Promise<unknown> {
  const running = requireClient();
  if (!running) {
    return undefined;
  }
  const motionArgs = (args[0] ?? {}) as MotionArguments;
  const title = MOTION_COMMANDS[command];
  const stop = new vscode.CancellationTokenSource();
  const rerun = (again: string, againArgs: MotionArguments) => vscode.commands.executeCommand(again, againArgs);
  const run = MotionPanel.running(command, motionArgs, () => stop.cancel(), rerun);
  // The plot is drawn for the panel's width (a new panel says it within moments).
  const sent = withPanelWidth(command, motionArgs, await MotionPanel.plotWidth(1000));
  const params: ExecuteCommandParams = { command, arguments: [sent, ...args.slice(1)] };
  let result: unknown;
  try {
    result = await vscode.window.withProgress(
      { location: vscode.ProgressLocation.Notification, title: `DCML: ${title} ${motionArgs.model ?? ""}`, cancellable: true },
      async (progress, token) => {
        const cancelled = token.onCancellationRequested(() => stop.cancel());
        const forget = motionProgress.expect(progressTitle(title, String(motionArgs.model)), (step) => progress.report(step));
        try {
          return await running.sendRequest(ExecuteCommandRequest.type, params, stop.token);
        } finally {
          forget();
          cancelled.dispose();
        }
      },
    );
  } catch (error) {
    const cancelledRun = error instanceof ResponseError && error.code === LSPErrorCodes.RequestCancelled;
    const message = error instanceof Error ? error.message : String(error);
    if (cancelledRun || stop.token.isCancellationRequested) {
      MotionPanel.ended(run, command, motionArgs, `${title} was cancelled.`, false);
    } else {
      MotionPanel.ended(run, command, motionArgs, message, true);
      void vscode.window.showErrorMessage(`DCML: ${message}`);
    }
    return undefined;
  } finally {
    stop.dispose();
  }
  if (isMotionResult(result)) {
    MotionPanel.show(result, command, motionArgs, rerun);
  }
  return result;
}

/** DCML: Simulate / Plan / Track / Analyze from the palette: the model (asked for when the file has several) and its scenario. */
async function motionFromPalette(command: string, uriArg?: unknown, model?: unknown): Promise<void> {
  const uri = documentUri(uriArg);
  if (!uri || !requireClient()) {
    return;
  }
  const document = await vscode.workspace.openTextDocument(uri);
  const models = modelsIn(document.getText());
  let name = typeof model === "string" ? model : models.length === 1 ? models[0] : undefined;
  if (!name) {
    if (models.length === 0) {
      void vscode.window.showErrorMessage("DCML: this file has no model (BEGIN Name … END;).");
      return;
    }
    name = await vscode.window.showQuickPick(models, { placeHolder: `${MOTION_COMMANDS[command]} which model?` });
    if (!name) {
      return;
    }
  }
  const args: MotionArguments = { uri: uri.toString(), model: name };
  const outputDir = vscode.workspace.getConfiguration("dcml", uri).get<string>("outputDirectory", "");
  if (outputDir.trim() !== "") {
    args.outputDir = outputDir.trim();
  }
  if (command !== "dcml.analyze") {
    // The server's Simulate/Plan/Track lenses carry the scenario it found for the model.
    const lenses = (await vscode.commands.executeCommand<vscode.CodeLens[]>("vscode.executeCodeLensProvider", uri)) ?? [];
    const lens = lenses.find((l) => l.command?.command === command && l.command.arguments?.[0]?.model === name);
    const scenario = lens?.command?.arguments?.[0]?.scenario;
    if (typeof scenario === "string") {
      args.scenario = scenario;
    } else if (command === "dcml.plan" || command === "dcml.track") {
      const picked = await vscode.window.showOpenDialog({
        canSelectMany: false,
        filters: { Scenario: ["toml"] },
        openLabel: `${MOTION_COMMANDS[command]} with this scenario`,
      });
      if (!picked?.[0]) {
        return;
      }
      args.scenario = picked[0].fsPath;
    }
  }
  await vscode.commands.executeCommand(command, args);
}

async function stopClient(): Promise<void> {
  const running = client;
  client = undefined;
  if (running) {
    await running.stop();
  }
}

function requireClient(): LanguageClient | undefined {
  if (client && client.isRunning()) {
    return client;
  }
  void vscode.window.showErrorMessage(missing ?? "The DCML language server is not running (see the \"DCML\" output).");
  return undefined;
}

async function pickTarget(): Promise<string | undefined> {
  const targets = offeredTargets(vscode.workspace.getConfiguration("dcml").get("targets"));
  if (targets.length === 1) {
    return targets[0];
  }
  const picked = await vscode.window.showQuickPick(
    targets.map((target) => ({ label: target, description: TARGET_LABELS[target] })),
    { placeHolder: "Generate code for which target?" },
  );
  return picked?.label;
}

/** The DCML document a command works on: its argument (a Uri or a string) or the active editor's. */
function documentUri(arg: unknown): vscode.Uri | undefined {
  if (arg instanceof vscode.Uri) {
    return arg;
  }
  if (typeof arg === "string" && arg !== "") {
    return vscode.Uri.parse(arg);
  }
  const editor = vscode.window.activeTextEditor;
  if (editor && editor.document.languageId === LANGUAGE) {
    return editor.document.uri;
  }
  void vscode.window.showErrorMessage("Open a .dcml file first.");
  return undefined;
}

async function run(command: string, args: object): Promise<unknown> {
  const running = requireClient();
  if (!running) {
    return undefined;
  }
  const params: ExecuteCommandParams = { command, arguments: [args] };
  try {
    return await running.sendRequest(ExecuteCommandRequest.type, params);
  } catch (error) {
    void vscode.window.showErrorMessage(`DCML: ${error instanceof Error ? error.message : String(error)}`);
    return undefined;
  }
}

async function reportWritten(result: unknown): Promise<void> {
  const paths = writtenPaths(result);
  if (paths.length === 0) {
    return;
  }
  const open = "Open";
  const choice = await vscode.window.showInformationMessage(
    `DCML: wrote ${paths.length} file${paths.length === 1 ? "" : "s"}: ${paths.join(", ")}`,
    open,
  );
  if (choice === open) {
    const base = vscode.workspace.workspaceFolders?.[0]?.uri;
    const first = paths[0];
    const uri = first.includes("://")
      ? vscode.Uri.parse(first)
      : first.startsWith("/") || !base
        ? vscode.Uri.file(first)
        : vscode.Uri.joinPath(base, first);
    await vscode.window.showTextDocument(uri);
  }
}

async function showPreview(result: unknown, target: string): Promise<void> {
  const files = previewFiles(result);
  if (files.length === 0) {
    void vscode.window.showWarningMessage("DCML: the server generated no code.");
    return;
  }
  for (const file of files) {
    const header = files.length > 1 && file.name ? `${commentFor(file.name, target)} ${file.name}\n` : "";
    const document = await vscode.workspace.openTextDocument({
      content: header + file.text,
      language: languageOf(file.name, target),
    });
    await vscode.window.showTextDocument(document, { viewColumn: vscode.ViewColumn.Beside, preview: false });
  }
}

function commentFor(name: string, target: string): string {
  return languageOf(name, target) === "python" ? "#" : "//";
}

async function generateCode(uriArg?: unknown, model?: unknown): Promise<void> {
  const uri = documentUri(uriArg);
  if (!uri || !requireClient()) {
    return;
  }
  const target = await pickTarget();
  if (!target) {
    return;
  }
  const outputDir = vscode.workspace.getConfiguration("dcml", uri).get<string>("outputDirectory", "");
  const args = generateArguments(uri.toString(), target, typeof model === "string" ? model : undefined, outputDir);
  const result = await vscode.window.withProgress(
    { location: vscode.ProgressLocation.Notification, title: `DCML: generating ${target} code…` },
    () => run(SERVER_GENERATE, args),
  );
  if (result !== undefined) {
    if (writtenPaths(result).length === 0) {
      void vscode.window.showInformationMessage("DCML: nothing was written.");
    } else {
      await reportWritten(result);
    }
  }
}

async function showGeneratedCode(uriArg?: unknown, model?: unknown): Promise<void> {
  const uri = documentUri(uriArg);
  if (!uri || !requireClient()) {
    return;
  }
  const target = await pickTarget();
  if (!target) {
    return;
  }
  const args = generateArguments(uri.toString(), target, typeof model === "string" ? model : undefined);
  const result = await run(SERVER_PREVIEW, args);
  if (result !== undefined) {
    await showPreview(result, target);
  }
}

export async function activate(context: vscode.ExtensionContext): Promise<void> {
  output = vscode.window.createOutputChannel("DCML", { log: true });
  context.subscriptions.push(
    output,
    vscode.commands.registerCommand("dcml.generateCode", generateCode),
    vscode.commands.registerCommand("dcml.showGeneratedCode", showGeneratedCode),
    ...Object.entries(PALETTE_COMMANDS).map(([id, command]) =>
      vscode.commands.registerCommand(id, (uri?: unknown, model?: unknown) => motionFromPalette(command, uri, model)),
    ),
    vscode.commands.registerCommand("dcml.restartServer", async () => {
      await stopClient();
      await startClient(context);
    }),
    vscode.workspace.onDidChangeConfiguration(async (event) => {
      if (event.affectsConfiguration("dcml.server.path")) {
        await stopClient();
        await startClient(context);
      }
    }),
  );
  await startClient(context);
}

export async function deactivate(): Promise<void> {
  await stopClient();
}
