import * as assert from "node:assert/strict";
import { test } from "node:test";

import { generateArguments, languageOf, offeredTargets, previewFiles, writtenPaths } from "../generated";

test("dcml.generate arguments: {uri, target, model?, outputDir?}", () => {
  assert.deepEqual(generateArguments("file:///w/a.dcml", "java"), { uri: "file:///w/a.dcml", target: "java" });
  assert.deepEqual(generateArguments("file:///w/a.dcml", "c", "Bart", " gen "), {
    uri: "file:///w/a.dcml",
    target: "c",
    model: "Bart",
    outputDir: "gen",
  });
  assert.deepEqual(generateArguments("u", "python", undefined, ""), { uri: "u", target: "python" });
});

test("targets offered: the setting's known targets, else all of them", () => {
  assert.deepEqual(offeredTargets(undefined), ["java", "python", "c", "cpp", "casadi"]);
  assert.deepEqual(offeredTargets([]), ["java", "python", "c", "cpp", "casadi"]);
  assert.deepEqual(offeredTargets(["cpp", "python", "cpp", "rust"]), ["cpp", "python"]);
});

test("preview answers in every plausible shape become files", () => {
  assert.deepEqual(previewFiles("int x;"), [{ name: "", text: "int x;" }]);
  assert.deepEqual(previewFiles({ "a.h": "h", "a.c": "c" }), [
    { name: "a.h", text: "h" },
    { name: "a.c", text: "c" },
  ]);
  assert.deepEqual(previewFiles({ files: [{ path: "M.java", text: "class M {}" }] }), [
    { name: "M.java", text: "class M {}" },
  ]);
  assert.deepEqual(previewFiles({ files: { "m.py": "pass" } }), [{ name: "m.py", text: "pass" }]);
  assert.deepEqual(previewFiles(null), []);
});

test("the answers of dcml-lsp: preview {target, files: {path: text}}, generate {files: [path], outputDir}", () => {
  assert.deepEqual(previewFiles({ target: "c", files: { "unicycle.h": "/* h */", "unicycle.c": "/* c */" } }), [
    { name: "unicycle.h", text: "/* h */" },
    { name: "unicycle.c", text: "/* c */" },
  ]);
  assert.deepEqual(writtenPaths({ files: ["/w/generated/Unicycle.py"], outputDir: "/w/generated" }), [
    "/w/generated/Unicycle.py",
  ]);
});

test("generate answers: the written paths", () => {
  assert.deepEqual(writtenPaths(["gen/a.c", "gen/a.h"]), ["gen/a.c", "gen/a.h"]);
  assert.deepEqual(writtenPaths({ paths: ["x.py"] }), ["x.py"]);
  assert.deepEqual(writtenPaths({ files: { "x.py": "…" } }), ["x.py"]);
  assert.deepEqual(writtenPaths(null), []);
});

test("generated files open in their language", () => {
  assert.equal(languageOf("robotics/models/Bart.java", "java"), "java");
  assert.equal(languageOf("bart.h", "c"), "c");
  assert.equal(languageOf("bart.h", "cpp"), "cpp");
  assert.equal(languageOf("bart.hpp", "cpp"), "cpp");
  assert.equal(languageOf("", "python"), "python");
});
