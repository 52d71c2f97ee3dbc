"""`outputDir` (the `dcml.generate` argument) and `outputDirectory` (the setting) given as a
`file://` URI: taken as the folder it names, still only inside the workspace; other schemes are
refused with a message. (It used to create a folder literally named `file:`.)"""

from __future__ import annotations

import itertools

import pytest
import pytest_lsp
from pygls.exceptions import JsonRpcException
from pytest_lsp import LanguageClient

from .conftest import BART, CONFIG, open_doc, start
from .test_commands import needs_codegen, run

pytestmark = pytest.mark.asyncio(loop_scope="module")
_dirs = itertools.count(1)


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return tmp_path_factory.mktemp("uri-workspace").resolve()


@pytest_lsp.fixture(config=CONFIG, scope="module")
async def uri_client(lsp_client: LanguageClient, root):
    # the setting as a URI too, for the generate calls without outputDir
    await start(
        lsp_client,
        "visual-studio-code",
        root,
        initialization_options={"outputDirectory": (root / "from-setting").as_uri()},
    )
    yield
    await lsp_client.shutdown_session()


def no_file_folder(root) -> None:
    assert not any(p.name.startswith("file:") for p in root.rglob("*")), sorted(root.rglob("*"))


@needs_codegen
async def test_a_file_uri_is_a_folder(uri_client, root):
    doc = open_doc(uri_client, BART, "uri")
    out = root / "gen space" / f"u{next(_dirs)}"
    result = await run(uri_client, "dcml.generate", {"uri": doc.uri, "target": "python", "outputDir": out.as_uri()})
    assert result["outputDir"] == str(out) and all(str(p).startswith(str(out)) for p in result["files"])
    assert any(out.iterdir())
    no_file_folder(root)
    doc.close()


@needs_codegen
async def test_the_setting_as_a_file_uri(uri_client, root):
    doc = open_doc(uri_client, BART, "setting")
    result = await run(uri_client, "dcml.generate", {"uri": doc.uri, "target": "python"})
    assert result["outputDir"] == str(root / "from-setting") and any((root / "from-setting").iterdir())
    no_file_folder(root)
    doc.close()


async def test_a_file_uri_outside_the_workspace_is_refused(uri_client, root, tmp_path):
    doc = open_doc(uri_client, BART, "outside")
    with pytest.raises(JsonRpcException, match="outside the workspace"):
        await run(uri_client, "dcml.generate", {"uri": doc.uri, "target": "python", "outputDir": tmp_path.as_uri()})
    with pytest.raises(JsonRpcException, match=r"refused.*\.\."):
        await run(
            uri_client, "dcml.generate", {"uri": doc.uri, "target": "python", "outputDir": root.as_uri() + "/a/../../x"}
        )
    assert list(tmp_path.iterdir()) == []
    no_file_folder(root)
    doc.close()


@pytest.mark.parametrize(
    ("out", "reason"),
    [
        ("https://example.com/gen", r"https: URI.*a folder path or a file:// URI"),
        ("untitled:gen", r"untitled: URI"),
        ("file://fileserver/share/gen", r"another host \(fileserver\)"),
        ("file:gen", r"file: URI.*absolute"),
    ],
)
async def test_other_uris_are_refused(uri_client, root, out, reason):
    doc = open_doc(uri_client, BART, "scheme")
    with pytest.raises(JsonRpcException, match=reason):
        await run(uri_client, "dcml.generate", {"uri": doc.uri, "target": "python", "outputDir": out})
    no_file_folder(root)
    assert not (root / "https:").exists() and not (root / "untitled:gen").exists()
    doc.close()
