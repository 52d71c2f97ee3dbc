import * as assert from "node:assert/strict";
import * as fs from "node:fs";
import * as os from "node:os";
import * as path from "node:path";
import { test } from "node:test";

import { INSTALL_HINT, expand, resolveServer } from "../server";

function tempDir(): string {
  return fs.mkdtempSync(path.join(os.tmpdir(), "dcml-vscode-"));
}

function executable(folder: string, name: string): string {
  const file = path.join(folder, name);
  fs.writeFileSync(file, "#!/bin/sh\n");
  fs.chmodSync(file, 0o755);
  return file;
}

test("the default server is found on PATH", () => {
  const folder = tempDir();
  const file = executable(folder, "dcml-lsp");
  assert.deepEqual(resolveServer(undefined, { PATH: ["/nonexistent", folder].join(path.delimiter) }), { command: file });
  assert.deepEqual(resolveServer("", { PATH: folder }), { command: file });
});

test("a relative PATH entry never finds a server in the current folder (a cloned workspace's own)", () => {
  const folder = tempDir();
  executable(folder, "dcml-lsp");
  const before = process.cwd();
  process.chdir(folder);
  try {
    for (const entry of [".", "bin/..", ""]) {
      assert.ok("error" in resolveServer("dcml-lsp", { PATH: entry }), `PATH=${entry}`);
    }
  } finally {
    process.chdir(before);
  }
});

test("a missing server gives a message that names it and says how to fix it", () => {
  const result = resolveServer("dcml-lsp", { PATH: tempDir() });
  assert.ok("error" in result);
  assert.match(result.error, /`dcml-lsp` was not found on PATH/);
  assert.ok(result.error.includes(`(${INSTALL_HINT})`), result.error);
  assert.doesNotMatch(result.error, /pip install 'dcml\[lsp\]'/);
  assert.match(result.error, /dcml\.server\.path/);
});

test("a path is used as it is, relative to the workspace folder", () => {
  const folder = tempDir();
  fs.mkdirSync(path.join(folder, ".venv", "bin"), { recursive: true });
  const file = executable(path.join(folder, ".venv", "bin"), "dcml-lsp");
  assert.deepEqual(resolveServer(".venv/bin/dcml-lsp", { PATH: "" }, folder), { command: file });
  assert.deepEqual(resolveServer("${workspaceFolder}/.venv/bin/dcml-lsp", { PATH: "" }, folder), { command: file });
  assert.deepEqual(resolveServer(file, { PATH: "" }), { command: file });
});

test("a path that is not an executable file is refused", () => {
  const folder = tempDir();
  const plain = path.join(folder, "dcml-lsp");
  fs.writeFileSync(plain, "not executable");
  fs.chmodSync(plain, 0o644);
  const result = resolveServer(plain, { PATH: "" });
  assert.ok("error" in result && result.error.includes("does not exist or is not executable"));
  assert.ok("error" in resolveServer(folder, { PATH: "" }), "a folder is not a server");
});

test("~ and ${userHome} expand to the home folder", () => {
  assert.equal(expand("~/bin/dcml-lsp"), path.join(os.homedir(), "bin", "dcml-lsp"));
  assert.equal(expand("${userHome}/x"), `${os.homedir()}/x`);
});

test("not on PATH, the server is found in a workspace folder's .venv", () => {
  const empty = tempDir();
  const folder = tempDir();
  fs.mkdirSync(path.join(folder, ".venv", "bin"), { recursive: true });
  const file = executable(path.join(folder, ".venv", "bin"), "dcml-lsp");
  assert.deepEqual(resolveServer("dcml-lsp", { PATH: "" }, empty, [empty, folder]), { command: file });
  const onPath = executable(tempDir(), "dcml-lsp");
  assert.deepEqual(resolveServer("dcml-lsp", { PATH: path.dirname(onPath) }, empty, [folder]), { command: onPath });
  const none = resolveServer("dcml-lsp", { PATH: "" }, empty, [empty]);
  assert.ok("error" in none && /not found on PATH nor in the workspace's \.venv/.test(none.error));
});
