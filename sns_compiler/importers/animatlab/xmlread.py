"""Safe XML reading for AnimatLab files: a small element tree with line and column numbers.

The file is parsed with ``defusedxml``'s SAX parser, which refuses entity declarations (the
"billion laughs" entity bomb) and external entities or DTDs (which could read local files or the
network). Any problem is one :class:`sns_compiler.errors.SNSError` at its file position.
"""

from __future__ import annotations

import xml.sax
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from defusedxml import DefusedXmlException, DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden
from defusedxml import sax as dsax

from ... import fileio
from ...errors import Loc, SNSError


@dataclass
class XNode:
    """One XML element: tag, attributes, text (stripped), children, and its 1-based position."""

    tag: str
    attrib: dict[str, str]
    line: int
    col: int
    children: list[XNode] = field(default_factory=list)
    text: str = ""

    def child(self, tag: str) -> XNode | None:
        """The first child element named ``tag``, or None."""
        for c in self.children:
            if c.tag == tag:
                return c
        return None

    def all(self, tag: str) -> list[XNode]:
        """All child elements named ``tag``."""
        return [c for c in self.children if c.tag == tag]

    def text_of(self, tag: str, default: str | None = None) -> str | None:
        """The stripped text of the first child ``tag``, or ``default`` when there is none."""
        c = self.child(tag)
        return c.text if c is not None else default

    def iter(self, tag: str | None = None) -> Iterator[XNode]:
        """This element and all its descendants (depth first, document order), optionally by tag."""
        stack = [self]
        while stack:
            node = stack.pop()
            if tag is None or node.tag == tag:
                yield node
            stack.extend(reversed(node.children))


class _Builder(xml.sax.handler.ContentHandler):
    def __init__(self) -> None:
        super().__init__()
        self.root: XNode | None = None
        self.stack: list[XNode] = []
        self.parts: list[list[str]] = []
        self.locator: xml.sax.xmlreader.Locator | None = None

    def setDocumentLocator(self, locator: xml.sax.xmlreader.Locator) -> None:  # noqa: N802 (SAX API)
        self.locator = locator

    def startElement(self, name: str, attrs: xml.sax.xmlreader.AttributesImpl) -> None:  # noqa: N802
        line = self.locator.getLineNumber() if self.locator else 0
        col = (self.locator.getColumnNumber() + 1) if self.locator else 0
        node = XNode(name, dict(attrs.items()), line, col)
        if self.stack:
            self.stack[-1].children.append(node)
        else:
            self.root = node
        self.stack.append(node)
        self.parts.append([])

    def endElement(self, name: str) -> None:  # noqa: N802
        node = self.stack.pop()
        node.text = "".join(self.parts.pop()).strip()

    def characters(self, content: str) -> None:
        if self.parts:
            self.parts[-1].append(content)


def parse_bytes(data: bytes, filename: str) -> XNode:
    """Parse ``data`` (the content of ``filename``) into an :class:`XNode` tree, safely."""
    handler = _Builder()
    parser = dsax.make_parser()
    parser.setFeature(xml.sax.handler.feature_external_ges, False)
    parser.setFeature(xml.sax.handler.feature_external_pes, False)
    parser.setContentHandler(handler)
    # defusedxml's defaults: entity declarations and external references are refused (a DOCTYPE
    # without either is harmless and passes)

    def where() -> Loc:
        try:
            return Loc(filename, parser.getLineNumber(), parser.getColumnNumber() + 1)
        except Exception:  # noqa: BLE001 (the parser may not have started)
            return Loc(filename)

    try:
        import io

        source = xml.sax.xmlreader.InputSource(filename)
        source.setByteStream(io.BytesIO(data))
        parser.parse(source)
    except EntitiesForbidden as exc:
        if exc.sysid or exc.pubid:
            raise SNSError.at(
                where(),
                f"the file declares the external XML entity '{exc.name}' ({exc.sysid or exc.pubid}); "
                "external entities are never followed (they can read local files or the network); "
                "nothing was imported",
                "an AnimatLab file without entity declarations",
            ) from None
        raise SNSError.at(
            where(),
            f"the file declares the XML entity '{exc.name}' (entity declarations can expand to "
            "gigabytes, the 'billion laughs' bomb, and AnimatLab never writes them); nothing was imported",
            "an AnimatLab file without entity declarations",
        ) from None
    except ExternalReferenceForbidden as exc:
        raise SNSError.at(
            where(),
            f"the file refers to an external resource ({exc.sysid or exc.pubid!s}); external DTDs "
            "and entities are never followed; nothing was imported",
            "an AnimatLab file without a DOCTYPE",
        ) from None
    except DTDForbidden:
        raise SNSError.at(
            where(),
            "the file has a DOCTYPE declaration, which AnimatLab never writes (it can declare "
            "entity bombs or external entities); nothing was imported",
            "an AnimatLab file without a DOCTYPE",
        ) from None
    except DefusedXmlException as exc:  # pragma: no cover (other defusedxml refusals)
        raise SNSError.at(where(), f"unsafe XML refused ({type(exc).__name__})", "plain XML") from None
    except xml.sax.SAXParseException as exc:
        msg = exc.getMessage()
        raise SNSError.at(
            Loc(filename, exc.getLineNumber(), (exc.getColumnNumber() or 0) + 1),
            f"malformed XML: {msg}",
            "a well-formed AnimatLab XML file",
        ) from None
    if handler.root is None:  # pragma: no cover (expat reports 'no element found' first)
        raise SNSError.at(Loc(filename, 1, 1), "the file has no XML element", "an AnimatLab file")
    return handler.root


def read_xml(path: str | Path) -> XNode:
    """Read ``path`` through the project's input checks (regular file, size limit) and parse it."""
    data = fileio.read_input_bytes(path, Loc(str(path)), "AnimatLab file")
    return parse_bytes(data, str(path))
