// activate() against a stand-in for the `vscode` module (no VS Code binary can run here): the commands are registered
// and a missing server gives one clear error message, also when a command is used.
import * as assert from "node:assert/strict";
import { test } from "node:test";

// eslint-disable-next-line @typescript-eslint/no-require-imports
const Module = require("node:module") as { _load: (request: string, parent: unknown, isMain: boolean) => unknown };

const errors: string[] = [];
const commands = new Map<string, (...args: unknown[]) => unknown>();
const settings: Record<string, unknown> = { "server.path": "/nonexistent/bin/dcml-lsp" };

class Uri {
  constructor(readonly value: string) {}
  static parse(value: string): Uri {
    return new Uri(value);
  }
  toString(): string {
    return this.value;
  }
}

const stub = {
  Uri,
  window: {
    activeTextEditor: undefined,
    createOutputChannel: () => ({ appendLine: () => undefined, dispose: () => undefined }),
    showErrorMessage: async (message: string) => {
      errors.push(message);
      return undefined;
    },
    showInformationMessage: async () => undefined,
    showWarningMessage: async () => undefined,
  },
  commands: {
    registerCommand: (id: string, fn: (...args: unknown[]) => unknown) => {
      commands.set(id, fn);
      return { dispose: () => commands.delete(id) };
    },
    executeCommand: async () => undefined,
  },
  workspace: {
    workspaceFolders: undefined,
    isTrusted: true,
    getConfiguration: () => ({ get: (key: string, fallback?: unknown) => settings[key] ?? fallback }),
    onDidChangeConfiguration: () => ({ dispose: () => undefined }),
  },
};
// Anything else the language client touches while loading is a placeholder class.
const vscode = new Proxy(stub as Record<string | symbol, unknown>, {
  get: (target, key) => (key in target ? target[key] : (target[key] = class {})),
});

const load = Module._load;
Module._load = function (request: string, parent: unknown, isMain: boolean) {
  return request === "vscode" ? vscode : load.call(this, request, parent, isMain);
};

test("activate registers the commands and reports a missing server clearly", async () => {
  // eslint-disable-next-line @typescript-eslint/no-require-imports
  const extension = require("../extension") as { activate(context: unknown): Promise<void> };
  const context = { subscriptions: [] as unknown[] };
  await extension.activate(context);
  assert.deepEqual([...commands.keys()].sort(), [
    "dcml.analyzeModel",
    "dcml.generateCode",
    "dcml.planModel",
    "dcml.restartServer",
    "dcml.showGeneratedCode",
    "dcml.simulateModel",
    "dcml.trackModel",
  ]);
  assert.equal(errors.length, 1, JSON.stringify(errors));
  assert.match(errors[0], /\/nonexistent\/bin\/dcml-lsp.*does not exist or is not executable/);
  assert.match(errors[0], /dcml\.server\.path/);

  // A command without a DCML editor asks for one; with a file but no server it repeats why.
  await commands.get("dcml.generateCode")!();
  assert.equal(errors[1], "Open a .dcml file first.");
  await commands.get("dcml.showGeneratedCode")!("file:///w/a.dcml");
  assert.equal(errors[2], errors[0]);
  // So do the motion commands.
  await commands.get("dcml.simulateModel")!("file:///w/a.dcml");
  assert.equal(errors[3], errors[0]);
  assert.ok(context.subscriptions.length >= 4);
});
