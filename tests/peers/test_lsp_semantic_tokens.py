"""Semantic tokens of `imp lsp` under pytest-lsp, with the capabilities real editors send.

Run by tests/lsp_pygls.rs: IMP_BINARY is the server, IMP_SCRIPT a script that includes its setup
(tasks/shoeshine.imp). For each editor whose capabilities pytest-lsp ships (Neovim, Emacs'
lsp-mode, VS Code), the client initializes with them, opens the script with its include written
in place, asks for `textDocument/semanticTokens/full` and `/range`, decodes the tokens with the
legend the server advertised, and checks given tokens at given positions. pytest-lsp also checks
each reply against the capabilities the client declared.
"""

import os
import pathlib
import re

import pytest
import pytest_lsp
from lsprotocol import types as t
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities

IMP = os.environ["IMP_BINARY"]
SCRIPT = pathlib.Path(os.environ["IMP_SCRIPT"]).resolve()
EDITORS = ["neovim@v0.10.0", "emacs@v29.1", "visual_studio_code@v1.65.2"]


def inline_includes(path):
    out = []
    for line in path.read_text().splitlines(keepends=True):
        m = re.fullmatch(r'include "([^"]+)"\s*', line)
        out.append((path.parent / m.group(1)).read_text() if m else line)
    return "".join(out)


TEXT = inline_includes(SCRIPT)
URI = SCRIPT.as_uri()


def position(needle, offset=0):
    at = TEXT.index(needle) + offset
    line = TEXT.count("\n", 0, at)
    start = TEXT.rfind("\n", 0, at) + 1
    return line, len(TEXT[start:at].encode("utf-16-le")) // 2


def decode(data, legend):
    """(line, character) -> (text, type, modifiers) of every token."""
    lines = TEXT.split("\n")
    out = {}
    line = col = 0
    for i in range(0, len(data), 5):
        dl, dc, length, ty, mods = data[i : i + 5]
        col = col + dc if dl == 0 else dc
        line += dl
        units = lines[line].encode("utf-16-le")
        text = units[2 * col : 2 * (col + length)].decode("utf-16-le")
        names = {m for b, m in enumerate(legend.token_modifiers) if mods & (1 << b)}
        out[(line, col)] = (text, legend.token_types[ty], names)
    return out


@pytest_lsp.fixture(
    params=EDITORS, config=ClientServerConfig(server_command=[IMP, "lsp"])
)
async def client(request, lsp_client: LanguageClient):
    caps = client_capabilities(request.param)
    result = await lsp_client.initialize_session(
        t.InitializeParams(capabilities=caps, root_uri=SCRIPT.parent.as_uri())
    )
    lsp_client.imp_legend = result.capabilities.semantic_tokens_provider.legend
    lsp_client.text_document_did_open(
        t.DidOpenTextDocumentParams(
            text_document=t.TextDocumentItem(uri=URI, language_id="imp", version=1, text=TEXT)
        )
    )
    yield
    await lsp_client.shutdown_session()


DECL = {"declaration", "definition"}
EXPECTED = [
    # (needle, offset into it, token text, type, modifiers)
    ("phase buff", 0, "phase", "keyword", set()),
    ("phase buff", 6, "buff", "enumMember", DECL),
    ("element hold_l", 8, "hold_l", "variable", DECL),
    ("oscillate hold_l", 10, "hold_l", "variable", set()),
    ("oscillate hold_l", 0, "oscillate", "keyword", set()),
    ("sequence prepare", 0, "sequence", "keyword", set()),
    ("sequence prepare", 9, "prepare", "function", DECL),
    ("run prepare", 4, "prepare", "function", set()),
    ("stiffness 40 N/m", 0, "stiffness", "property", set()),
    ("stiffness 40 N/m", 10, "40", "number", set()),
    ("stiffness 40 N/m", 13, "N/m", "unit", set()),
    ("= cartesian(", 2, "cartesian", "class", {"defaultLibrary"}),
    ("# Two-arm", 0, "# Two-arm shoe shining with a cloth (thesis Ch. 5.2).", "comment", set()),
    ("task shoeshine", 5, "shoeshine", "namespace", DECL),
    ("amplitude 7 cm", 12, "cm", "unit", set()),
]


@pytest.mark.asyncio
async def test_semantic_tokens_full(client: LanguageClient):
    legend = client.imp_legend
    result = await client.text_document_semantic_tokens_full_async(
        t.SemanticTokensParams(text_document=t.TextDocumentIdentifier(uri=URI))
    )
    tokens = decode(result.data, legend)
    assert len(tokens) > 500, len(tokens)
    for needle, offset, text, ty, mods in EXPECTED:
        at = position(needle, offset)
        assert tokens.get(at) == (text, ty, mods), (needle, at, tokens.get(at))


@pytest.mark.asyncio
async def test_semantic_tokens_range(client: LanguageClient):
    declared = client.capabilities.text_document.semantic_tokens
    if declared is None or not declared.requests.range:
        pytest.skip("this editor does not ask for ranges")
    legend = client.imp_legend
    line, col = position("oscillate hold_l")
    end = len(TEXT.split("\n")[line].encode("utf-16-le")) // 2
    result = await client.text_document_semantic_tokens_range_async(
        t.SemanticTokensRangeParams(
            text_document=t.TextDocumentIdentifier(uri=URI),
            range=t.Range(start=t.Position(line, col), end=t.Position(line, end)),
        )
    )
    tokens = decode(result.data, legend)
    words = [tokens[k][0] for k in sorted(tokens)]
    assert words == [
        "oscillate", "hold_l", "reference", "hold_r", "reference",
        "amplitude", "7", "cm", "at", "1.25", "Hz",
    ], words


@pytest.mark.asyncio
async def test_the_editor_knows_every_standard_type(client: LanguageClient):
    """Each token type but imp's own `unit` is one the editor declares it understands."""
    declared = client.capabilities.text_document.semantic_tokens
    if declared is None:
        pytest.skip("this editor declares no semantic tokens")
    wanted = set(client.imp_legend.token_types) - {"unit"}
    known = set(declared.token_types)
    assert wanted <= known, wanted - known
