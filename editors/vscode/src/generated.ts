// Arguments of the server's commands and what their answers look like. No `vscode` import (unit-tested with Node).

export const TARGETS = ["java", "python", "c", "cpp", "casadi"] as const;
export type Target = (typeof TARGETS)[number];

/** The argument object of the server's `dcml.generate` and `dcml.preview` commands. */
export interface GenerateArguments {
  uri: string;
  target: string;
  model?: string;
  outputDir?: string;
}

export function generateArguments(uri: string, target: string, model?: string, outputDir?: string): GenerateArguments {
  const args: GenerateArguments = { uri, target };
  if (model) {
    args.model = model;
  }
  if (outputDir && outputDir.trim() !== "") {
    args.outputDir = outputDir.trim();
  }
  return args;
}

/** The targets to offer: the `dcml.targets` setting, known targets only, in its order; all of them when empty. */
export function offeredTargets(setting: unknown): string[] {
  const wanted = Array.isArray(setting) ? setting.filter((t): t is string => typeof t === "string") : [];
  const known = wanted.filter((t, i) => (TARGETS as readonly string[]).includes(t) && wanted.indexOf(t) === i);
  return known.length > 0 ? known : [...TARGETS];
}

export interface GeneratedFile {
  name: string;
  text: string;
}

/**
 * The files in an answer of `dcml.preview`: a plain text, a `{path: text}` map, a list of `{path, text}`, or any of
 * those under `files`.
 */
export function previewFiles(result: unknown): GeneratedFile[] {
  if (typeof result === "string") {
    return [{ name: "", text: result }];
  }
  if (Array.isArray(result)) {
    return result.flatMap((item) => {
      if (typeof item === "string") {
        return [{ name: "", text: item }];
      }
      if (item && typeof item === "object") {
        const entry = item as Record<string, unknown>;
        const text = entry.text ?? entry.content ?? entry.contents;
        const name = entry.path ?? entry.name ?? entry.file ?? "";
        if (typeof text === "string") {
          return [{ name: String(name), text }];
        }
      }
      return [];
    });
  }
  if (result && typeof result === "object") {
    const object = result as Record<string, unknown>;
    if ("files" in object) {
      return previewFiles(object.files);
    }
    if (typeof object.text === "string") {
      return [{ name: String(object.path ?? object.name ?? ""), text: object.text }];
    }
    return Object.entries(object)
      .filter((entry): entry is [string, string] => typeof entry[1] === "string")
      .map(([name, text]) => ({ name, text }));
  }
  return [];
}

/** The paths in an answer of `dcml.generate`: a list of paths, or one under `paths`/`files`/`written`. */
export function writtenPaths(result: unknown): string[] {
  if (Array.isArray(result)) {
    return result.flatMap((item) => (typeof item === "string" ? [item] : previewFiles([item]).map((f) => f.name)));
  }
  if (result && typeof result === "object") {
    const object = result as Record<string, unknown>;
    for (const key of ["paths", "files", "written"]) {
      if (key in object) {
        const value = object[key];
        return Array.isArray(value) ? writtenPaths(value) : Object.keys(value as object);
      }
    }
  }
  return [];
}

/** The VS Code language id for a generated file. */
export function languageOf(name: string, target: string): string {
  const lower = name.toLowerCase();
  if (lower.endsWith(".java")) return "java";
  if (lower.endsWith(".py")) return "python";
  if (lower.endsWith(".c") || lower.endsWith(".h")) return target === "cpp" ? "cpp" : "c";
  if (/\.(cc|cpp|cxx|hh|hpp|hxx)$/.test(lower)) return "cpp";
  return { java: "java", python: "python", c: "c", cpp: "cpp", casadi: "python" }[target] ?? "plaintext";
}
