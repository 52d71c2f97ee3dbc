"""`dcml.generate` and `dcml.preview`: code generation from the editor.

`dcml.generate {uri, target, model?, outputDir?}` writes through `dcml.codegen.write` and only
inside a workspace folder: an output directory with `..`, or one that resolves (symlinks followed)
outside every workspace folder, is refused, and so is a generated file name that would land
outside the output directory. The output directory may also be a `file://` URI (what editors
hand over); other URI schemes are refused. `write` itself never overwrites a file without the
generated-code marker. `dcml.preview {uri, target, model?}` returns the generated text without writing.
"""

from __future__ import annotations

import asyncio
import functools
import inspect
import itertools
import posixpath
import re
from collections.abc import Callable, Iterable
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Any
from urllib.parse import unquote, urlsplit

from lsprotocol import types
from pygls.exceptions import JsonRpcException, JsonRpcInvalidParams
from pygls.uris import to_fs_path

from .. import outputs
from ..language import Analyzer, Document, decode
from . import workspace
from .server import DcmlServer, RequestFailed
from .settings import TARGETS

_tokens = itertools.count(1)


def request(args: tuple[Any, ...], command: str) -> dict[str, Any]:
    """The command's one argument object (or the same fields given positionally)."""
    if len(args) == 1 and isinstance(args[0], dict):
        value = args[0]
    elif 1 <= len(args) <= 4 and all(a is None or isinstance(a, str) for a in args):
        value = dict(zip(("uri", "target", "model", "outputDir"), args, strict=False))
    else:
        raise JsonRpcInvalidParams(f"{command} takes one argument: {{uri, target, model?, outputDir?}}")
    for key in ("uri", "target"):
        if not isinstance(value.get(key), str) or not value[key]:
            raise JsonRpcInvalidParams(f"{command}: `{key}` is required (a string)")
    for key in ("model", "outputDir"):
        if value.get(key) is not None and not isinstance(value[key], str):
            raise JsonRpcInvalidParams(f"{command}: `{key}` must be a string")
    if value["target"] not in TARGETS:
        raise JsonRpcInvalidParams(f"{command}: unknown target `{value['target']}`; use one of {', '.join(TARGETS)}")
    return value


def source(ls: DcmlServer, uri: str) -> Document:
    """The checked document: as the editor has it when open, else from disk."""
    doc = ls.document(uri)
    if doc is not None:
        return doc.analysis()
    path = to_fs_path(uri)
    if not path or not Path(path).is_file():
        raise RequestFailed(f"no such document: {uri}")
    text, problems = decode(Path(path).read_bytes())
    if problems:
        raise RequestFailed(problems[0].message)
    return Analyzer().analyze(text)


def checked_model(document: Document, name: str | None) -> None:
    """Refuse to generate from a missing model or from errors (the message names the first)."""
    models = [m for m in document.models if name is None or m.name == name]
    if name is not None and not models:
        names = ", ".join(m.name for m in document.models) or "none"
        raise RequestFailed(f"no model `{name}` in the document (models: {names})")
    if not models:
        raise RequestFailed("the document has no model to generate")
    errors = [d for m in models for d in m.diagnostics if d.is_error]
    if not errors and name is None:
        errors = [d for d in document.diagnostics if d.is_error]
    if errors:
        first = errors[0]
        raise RequestFailed(
            f"fix the errors first: line {first.span.line + 1}: {first.code} {first.message}"
            + (f" (and {len(errors) - 1} more)" if len(errors) > 1 else "")
        )


# A URI scheme has two characters or more, so that `C:\gen` stays a Windows path.
_SCHEME = re.compile(r"^([A-Za-z][A-Za-z0-9+.-]+):")


def local_folder(requested: str) -> str:
    """The output directory as a path: a path as it is, a `file://` URI as the folder it names."""
    match = _SCHEME.match(requested)
    if match is None:
        return requested
    scheme = match.group(1).lower()
    if scheme != "file":
        raise RequestFailed(
            f"refused: the output directory `{requested}` is a {scheme}: URI; give a folder path or a file:// URI"
        )
    parts = urlsplit(requested)
    if parts.netloc.lower() not in ("", "localhost"):
        raise RequestFailed(
            f"refused: the output directory `{requested}` is on another host ({parts.netloc}); give a local folder"
        )
    path = to_fs_path(f"file://{parts.path}") if parts.path.startswith("/") else None
    if not path or not Path(path).is_absolute():
        raise RequestFailed(f"refused: the output directory `{requested}` is a file: URI without an absolute path")
    return path


def output_directory(ls: DcmlServer, uri: str, requested: str) -> tuple[Path, Path]:
    """(workspace folder, resolved output directory), refusing anything outside the folders."""
    roots = workspace.folders(ls)
    if not roots:
        raise RequestFailed("the outputs are written only inside a workspace folder, and none is open")
    requested = local_folder(requested)
    if ".." in PurePosixPath(requested).parts or ".." in PureWindowsPath(requested).parts:
        raise RequestFailed(f"refused: the output directory `{requested}` contains `..`")
    doc_path = to_fs_path(uri)
    here = Path(doc_path).resolve() if doc_path else None
    root = next((r for r in roots if here is not None and here.is_relative_to(r)), roots[0])
    candidate = Path(requested) if Path(requested).is_absolute() else root / requested
    resolved = candidate.resolve()  # follows symbolic links: a link out of the workspace is caught here
    inside = next((r for r in roots if resolved.is_relative_to(r)), None)
    if inside is None:
        raise RequestFailed(f"refused: `{requested}` resolves to {resolved}, outside the workspace folder {root}")
    return inside, resolved


def check_names(names: Iterable[str], out_dir: Path) -> None:
    """Refuse file names (relative to `out_dir`) that leave it, and any name that is a symbolic link
    or a file with other hard links (`dcml.outputs`, the editor's rules): nothing is written through one."""
    for name in names:
        pure = PurePosixPath(name)
        if pure.is_absolute() or ".." in pure.parts or ".." in PureWindowsPath(name).parts:
            raise RequestFailed(f"refused: generated file name `{name}` would leave the output directory")
        try:
            outputs.check(out_dir / name, strict=True)
        except OSError as e:
            raise RequestFailed(f"refused: {out_dir / name}: {e.strerror or e}") from None
        if not (out_dir / name).resolve().is_relative_to(out_dir):
            raise RequestFailed(f"refused: `{name}` resolves outside the output directory {out_dir}")


def _generator(codegen, uri: str):
    """`codegen.generate` with the source file's name for the generated files' marker header."""
    name = unquote(posixpath.basename(uri.split("?")[0])) or None  # as the CLI writes it
    if "source" in inspect.signature(codegen.generate).parameters:
        return functools.partial(codegen.generate, source=name)
    return codegen.generate


def _reason(e: Exception) -> str:
    """The exception's message, with the first diagnostic it carries (codegen's GenerationError)."""
    first = next(iter(getattr(e, "diagnostics", None) or []), None)
    if first is None:
        return str(e)
    return f"{e}: line {first.span.line + 1}: {first.code} {first.message}"


def _codegen():
    try:
        from .. import codegen

        codegen.generate  # noqa: B018 - the API, not just the package, must be there
        codegen.write  # noqa: B018
    except (ImportError, AttributeError):
        raise RequestFailed("code generation is not available in this installation of dcml") from None
    return codegen


class Progress:
    """Work-done progress for one command, when the client shows it; `on_cancel` runs when the
    user cancels it (then it is offered as cancellable)."""

    def __init__(self, ls: DcmlServer, title: str, on_cancel: Callable[[], None] | None = None) -> None:
        self.ls, self.title, self.token, self.on_cancel = ls, title, None, on_cancel

    async def __aenter__(self) -> Progress:
        if self.ls.capability("window.work_done_progress", False):
            token = f"dcml-{next(_tokens)}"
            try:
                await asyncio.wait_for(self.ls.work_done_progress.create_async(token), 5)
                self.token = token
                begin = types.WorkDoneProgressBegin(
                    title=self.title, percentage=0, cancellable=self.on_cancel is not None
                )
                self.ls.work_done_progress.begin(token, begin)
                if self.on_cancel is not None:
                    on_cancel = self.on_cancel
                    self.ls.work_done_progress.tokens[token].add_done_callback(
                        lambda done: on_cancel() if done.cancelled() else None
                    )
            except Exception:  # the client refused or did not answer: work without progress
                self.token = None
        return self

    def report(self, message: str, percentage: int) -> None:
        if self.token is not None:
            value = types.WorkDoneProgressReport(message=message, percentage=percentage)
            self.ls.work_done_progress.report(self.token, value)

    async def __aexit__(self, kind, exc, tb) -> None:
        if self.token is not None:
            message = "done" if exc is None else "failed"
            self.ls.work_done_progress.end(self.token, types.WorkDoneProgressEnd(message=message))
            self.ls.work_done_progress.tokens.pop(self.token, None)


async def _run(ls: DcmlServer, fn, *args):
    """Run blocking work (SymPy, file writes) off the event loop, so edits are still answered."""
    return await asyncio.get_running_loop().run_in_executor(ls.thread_pool, fn, *args)


def register(server: DcmlServer) -> None:
    @server.command("dcml.generate")
    async def generate(ls: DcmlServer, *args: Any) -> dict[str, Any]:
        try:
            value = request(args, "dcml.generate")
            document = source(ls, value["uri"])
            checked_model(document, value.get("model"))
            requested = value.get("outputDir") or ls.settings.output_directory
            _, out_dir = output_directory(ls, value["uri"], requested)
            codegen = _codegen()
            async with Progress(ls, f"Generating {value['target']} code") as progress:
                generate = _generator(codegen, value["uri"])
                files = await _run(ls, generate, document, value["target"], value.get("model"))
                check_names(files, out_dir)
                progress.report(f"writing {len(files)} file{'s' if len(files) != 1 else ''}", 70)
                written = await _run(ls, codegen.write, files, out_dir, False)
            return {"files": [str(p) for p in written], "outputDir": str(out_dir)}
        except JsonRpcException:
            raise
        except Exception as e:  # generation or writing refused (e.g. an unmarked file in the way)
            ls.log(f"dcml-lsp: dcml.generate failed: {_reason(e)}", types.MessageType.Warning)
            raise RequestFailed(f"dcml.generate failed: {_reason(e)}") from None

    @server.command("dcml.preview")
    async def preview(ls: DcmlServer, *args: Any) -> dict[str, Any]:
        try:
            value = request(args, "dcml.preview")
            document = source(ls, value["uri"])
            checked_model(document, value.get("model"))
            codegen = _codegen()
            generate = _generator(codegen, value["uri"])
            files = await _run(ls, generate, document, value["target"], value.get("model"))
            return {"target": value["target"], "files": dict(files)}
        except JsonRpcException:
            raise
        except Exception as e:
            ls.log(f"dcml-lsp: dcml.preview failed: {_reason(e)}", types.MessageType.Warning)
            raise RequestFailed(f"dcml.preview failed: {_reason(e)}") from None
