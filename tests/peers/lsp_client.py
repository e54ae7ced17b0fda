"""An editor-like LSP client for `imp lsp`, built on pygls' LanguageClient and lsprotocol.

Usage: lsp_client.py IMP_BINARY SCRIPT.imp
Drives the server over stdio the way an editor does: initialize; open the script; introduce an
unknown element in an `add` and expect `imp::unknown-name` on exactly that word; fix it and
expect the errors cleared; hover a stiffness and expect its SI value; go to an element's
definition; complete after `goto`; shut down. Prints one JSON line with what it saw and exits
non-zero on the first failed expectation.
"""

import asyncio
import json
import pathlib
import re
import sys

from lsprotocol import types as t
from pygls.lsp.client import LanguageClient


def position(text, needle, offset=0):
    at = text.index(needle) + offset
    line = text.count("\n", 0, at)
    start = text.rfind("\n", 0, at) + 1
    return t.Position(line=line, character=len(text[start:at].encode("utf-16-le")) // 2)


def inline_includes(path):
    """The script with each `include "FILE"` line replaced by that file's text (the session
    edits and hovers the robot, elements and phases, which shoeshine keeps in its included
    setup file)."""
    out = []
    for line in path.read_text().splitlines(keepends=True):
        m = re.fullmatch(r'include "([^"]+)"\s*', line)
        out.append((path.parent / m.group(1)).read_text() if m else line)
    return "".join(out)


async def main(binary, script):
    path = pathlib.Path(script).resolve()
    text = inline_includes(path)
    uri = path.as_uri()
    client = LanguageClient("imp-test-peer", "1")
    published = asyncio.Queue()

    @client.feature(t.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
    def on_diagnostics(params):
        published.put_nowait(params)

    async def diagnostics(version):
        while True:
            p = await asyncio.wait_for(published.get(), 30)
            if p.uri == uri and p.version == version:
                return p.diagnostics

    seen = {}
    await client.start_io(binary, "lsp")
    init = await client.initialize_async(
        t.InitializeParams(capabilities=t.ClientCapabilities(), process_id=None, root_uri=None)
    )
    assert init.capabilities.hover_provider, init
    client.initialized(t.InitializedParams())
    client.text_document_did_open(
        t.DidOpenTextDocumentParams(
            text_document=t.TextDocumentItem(uri=uri, language_id="imp", version=1, text=text)
        )
    )
    first = await diagnostics(1)
    errors = [d for d in first if d.severity == t.DiagnosticSeverity.Error]
    assert not errors, errors
    seen["initial"] = len(first)

    # Introduce an error: `add tension_l, tension_r` -> `tension_x`.
    add = "add tension_l, tension_r"
    start = position(text, add, len(add) - len("tension_r"))
    end = position(text, add, len(add))
    def change(version, rng, new_text):
        client.text_document_did_change(
            t.DidChangeTextDocumentParams(
                text_document=t.VersionedTextDocumentIdentifier(uri=uri, version=version),
                content_changes=[t.TextDocumentContentChangePartial(range=rng, text=new_text)],
            )
        )
    change(2, t.Range(start=start, end=end), "tension_x")
    broken = [d for d in await diagnostics(2) if d.severity == t.DiagnosticSeverity.Error]
    assert len(broken) == 1, broken
    assert broken[0].code == "imp::unknown-name", broken[0]
    assert broken[0].range == t.Range(start=start, end=end), broken[0].range
    seen["error"] = {"code": broken[0].code, "line": start.line, "character": start.character}

    # Fix it: the errors are gone.
    change(3, t.Range(start=start, end=end), "tension_r")
    fixed = await diagnostics(3)
    assert not [d for d in fixed if d.severity == t.DiagnosticSeverity.Error], fixed
    assert len(fixed) == len(first), fixed
    seen["fixed"] = len(fixed)

    # Hover the stiffness of `tension_l`.
    hover = await client.text_document_hover_async(
        t.HoverParams(
            text_document=t.TextDocumentIdentifier(uri=uri),
            position=position(text, "stiffness 40 N/m", len("stiffness ")),
        )
    )
    assert hover is not None and "**40 N/m**" in hover.contents.value, hover
    seen["hover"] = hover.contents.value

    # Go to `hold_l`'s definition from `add hold_l`.
    defs = await client.text_document_definition_async(
        t.DefinitionParams(
            text_document=t.TextDocumentIdentifier(uri=uri),
            position=position(text, "add hold_l", len("add ")),
        )
    )
    target = position(text, "element hold_l", len("element "))
    assert defs and defs[0].range.start == target, defs
    seen["definition"] = {"line": target.line, "character": target.character}

    # Complete after `goto`: the phases.
    buff = "phase buff for 20 s {"
    after = position(text, buff, len(buff))
    typed = " when stroke > 1 m goto "
    change(4, t.Range(start=after, end=after), typed)
    await diagnostics(4)
    completion = await client.text_document_completion_async(
        t.CompletionParams(
            text_document=t.TextDocumentIdentifier(uri=uri),
            position=t.Position(line=after.line, character=after.character + len(typed)),
        )
    )
    items = completion if isinstance(completion, list) else completion.items
    labels = sorted(i.label for i in items)
    assert "home" in labels and "buff" in labels and "hold_l" not in labels, labels
    seen["goto_completion"] = labels

    await client.shutdown_async(None)
    client.exit(None)
    await client.stop()
    print(json.dumps(seen))


if __name__ == "__main__":
    asyncio.run(main(sys.argv[1], sys.argv[2]))
