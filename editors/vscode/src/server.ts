// Finding the language server's executable. No `vscode` import here, so that it is unit-tested with plain Node.
import * as fs from "fs";
import * as os from "os";
import * as path from "path";

export const DEFAULT_SERVER = "dcml-lsp";

/** How to install the language server (the same words as dcml/lsp/install.py; dcml is not on PyPI). */
export const INSTALL_HINT =
  "pip install -e '.[lsp]' in a clone of the dcml repository; or pip install '<dcml wheel file>[lsp]'; or pip install 'dcml[lsp] @ git+<repository URL>'";

export type Resolution = { command: string } | { error: string };

function isExecutableFile(file: string): boolean {
  try {
    if (!fs.statSync(file).isFile()) {
      return false;
    }
    if (process.platform !== "win32") {
      fs.accessSync(file, fs.constants.X_OK);
    }
    return true;
  } catch {
    return false;
  }
}

/** `~`, `${userHome}` and `${workspaceFolder}` expanded in a configured server path. */
export function expand(configured: string, workspaceFolder?: string): string {
  let value = configured.trim();
  value = value.replace(/\$\{userHome\}/g, os.homedir());
  if (workspaceFolder !== undefined) {
    value = value.replace(/\$\{workspaceFolder\}/g, workspaceFolder);
  }
  if (value === "~" || value.startsWith("~/")) {
    value = path.join(os.homedir(), value.slice(1));
  }
  return value;
}

/** The server in a workspace folder's virtual environment: `.venv/bin/dcml-lsp` (`.venv\\Scripts\\dcml-lsp.exe`). */
export function venvServer(folder: string, name: string = DEFAULT_SERVER): string {
  return process.platform === "win32"
    ? path.join(folder, ".venv", "Scripts", `${name}.exe`)
    : path.join(folder, ".venv", "bin", name);
}

/**
 * The command that starts the server: `configured` (the `dcml.server.path` setting) as a path when it contains a
 * separator, else looked up on `PATH` (the extension host's: the login shell's, not that of a terminal where a venv
 * was activated), then in each of `venvFolders`' `.venv`. An `error` says what is missing and how to fix it.
 */
export function resolveServer(
  configured: string | undefined,
  env: NodeJS.ProcessEnv = process.env,
  workspaceFolder?: string,
  venvFolders: string[] = [],
): Resolution {
  const wanted = expand(configured && configured.trim() !== "" ? configured : DEFAULT_SERVER, workspaceFolder);
  const hint =
    `Install the DCML language server in the environment you use (${INSTALL_HINT}), which provides ` +
    "`dcml-lsp`, or set `dcml.server.path` to its full path.";
  if (wanted.includes("/") || (process.platform === "win32" && wanted.includes("\\"))) {
    const file = path.resolve(workspaceFolder ?? process.cwd(), wanted);
    if (isExecutableFile(file)) {
      return { command: file };
    }
    return { error: `The DCML language server \`${file}\` (setting dcml.server.path) does not exist or is not executable. ${hint}` };
  }
  const extensions = process.platform === "win32" ? (env.PATHEXT ?? ".EXE;.CMD;.BAT").split(";") : [""];
  for (const folder of (env.PATH ?? "").split(path.delimiter)) {
    if (folder === "" || !path.isAbsolute(folder)) {
      continue; // an empty or relative entry would find a `dcml-lsp` in whatever folder is current
    }
    for (const extension of extensions) {
      const file = path.join(folder, wanted + extension);
      if (isExecutableFile(file)) {
        return { command: file };
      }
    }
  }
  for (const folder of venvFolders) {
    const file = venvServer(folder, wanted);
    if (isExecutableFile(file)) {
      return { command: file };
    }
  }
  const venv = venvFolders.length > 0 ? " nor in the workspace's .venv" : "";
  return { error: `The DCML language server \`${wanted}\` was not found on PATH${venv}. ${hint}` };
}
