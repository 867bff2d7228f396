"""The XML screening of a robot file, in one streaming pass, before Pinocchio reads it.

The file is parsed by expat through ``defusedxml`` (no entity declarations, no external
references, nothing fetched) into an ``ElementTree`` whose builder counts as it goes: the
nesting depth, the elements, and the elements of each counted tag (a URDF's ``<link>`` and
``<joint>``, an MJCF's ``<body>`` and joints). The first count over its limit stops the parse
at once, so that a hostile file costs no more than its first ``limit`` elements: nothing here
recurses, and no tree deeper or larger than the limits is ever built. The builder also records
the line and the byte offset of each element's start tag, for messages and for
:func:`insert_after_start_tag`.

Every limit is a constant of :mod:`noc.loaders`, read at call time.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from xml.etree.ElementTree import Element, ParseError, TreeBuilder

from defusedxml import DefusedXmlException
from defusedxml.ElementTree import DefusedXMLParser

from ..errors import InvalidFile, bounded
from ._common import settings

__all__ = ["Screened", "insert_after_start_tag", "screen"]


class _Refused(Exception):
    """A count passed its limit while parsing (turned into :class:`InvalidFile`)."""

    def __init__(self, reason: str, line: int | None):
        super().__init__(reason)
        self.reason, self.line = reason, line


@dataclass
class Screened:
    """A parsed, screened XML file.

    Attributes:
        root: the root element.
        lines: the line (1-based) of each element's start tag.
        offsets: the byte offset of each element's start tag in the UTF-8 text.
        depth: the deepest nesting of elements (the root is at depth 1).
        counts: the number of elements of each counted tag.
    """

    root: Element
    lines: dict[Element, int] = field(default_factory=dict)
    offsets: dict[Element, int] = field(default_factory=dict)
    depth: int = 0
    counts: dict[str, int] = field(default_factory=dict)


class _CountingBuilder(TreeBuilder):
    """A tree builder that counts depth and elements and refuses past the limits."""

    def __init__(self, limits: Mapping[str, tuple], max_depth: int,
                 max_elements: int) -> None:
        super().__init__()
        self.parser: object | None = None  # the expat parser, set once it exists
        self.limits = limits
        self.max_depth, self.max_elements = max_depth, max_elements
        self.lines: dict[Element, int] = {}
        self.offsets: dict[Element, int] = {}
        self.counts = dict.fromkeys(limits, 0)
        # a counted tag's deepest level, if given (a URDF's <joint> at level 2, not the
        # <joint> elements inside its <transmission>s)
        self.levels = {tag: v[3] for tag, v in limits.items() if len(v) > 3}
        self.level = self.depth = self.elements = 0

    def start(self, tag: str, attrs: dict[str, str]) -> Element:
        """Start an element: count it, refuse past a limit, record its line and offset."""
        line = getattr(self.parser, "CurrentLineNumber", None)
        self.level += 1
        self.elements += 1
        self.depth = max(self.depth, self.level)
        if self.level > self.max_depth:
            raise _Refused(f"too deep: elements nested more than {self.max_depth} levels "
                           f"(at <{bounded(tag)}>); at most {self.max_depth} are accepted "
                           "(noc.loaders.MAX_DEPTH)", line)
        if self.elements > self.max_elements:
            raise _Refused(f"too large: more than {self.max_elements} XML elements; at most "
                           f"{self.max_elements} are accepted (noc.loaders.MAX_ELEMENTS)", line)
        if tag in self.counts and self.level <= self.levels.get(tag, self.max_depth):
            self.counts[tag] += 1
            limit, limit_name, what = self.limits[tag][:3]
            if self.counts[tag] > limit:
                raise _Refused(f"too large: more than {limit} {what}; at most {limit} are "
                               f"accepted (noc.loaders.{limit_name})", line)
        elem = super().start(tag, attrs)
        if line is not None:
            self.lines[elem] = int(line)
        offset = getattr(self.parser, "CurrentByteIndex", None)
        if offset is not None:
            self.offsets[elem] = int(offset)
        return elem

    def end(self, tag: str) -> Element:
        """End an element."""
        self.level -= 1
        return super().end(tag)


def screen(text: str, name: str, root_tag: str, what: str,
           limits: Mapping[str, tuple] | None = None) -> Screened:
    """Parse XML text safely, within the limits, in one streaming pass.

    Args:
        text: the file's text.
        name: the file's name, for errors.
        root_tag: the root element it must have (``"robot"``, ``"mujoco"``).
        what: what the file should be, for errors (``"a URDF"``).
        limits: tag -> (the most elements of that tag, the name of that limit in
            :mod:`noc.loaders`, what they are in a message[, the deepest level at which they
            count, the root being level 1]), e.g. ``{"link": (1001, "MAX_BODIES", "links")}``.

    Returns:
        the tree with the line and the byte offset of each element, its depth and counts.

    Raises:
        InvalidFile: malformed XML (with line and column), a forbidden construct (entity
            declarations, external references), a root element other than ``root_tag``,
            elements nested deeper than ``MAX_DEPTH``, more than ``MAX_ELEMENTS`` elements,
            or more elements of a counted tag than its limit (with the line where it passed).
    """
    pkg = settings()
    builder = _CountingBuilder(limits or {}, pkg.MAX_DEPTH, pkg.MAX_ELEMENTS)
    try:
        parser = DefusedXMLParser(target=builder, forbid_dtd=False, forbid_entities=True,
                                  forbid_external=True)
        builder.parser = getattr(parser, "parser", None)
        parser.feed(text)
        root = parser.close()
    except _Refused as exc:
        raise InvalidFile(name, exc.reason, exc.line) from None
    except ParseError as exc:
        line, column = exc.position
        raise InvalidFile(name, f"malformed XML: {exc.msg if hasattr(exc, 'msg') else exc}",
                          line, column + 1) from None
    except DefusedXmlException as exc:
        raise InvalidFile(name, f"forbidden XML construct ({type(exc).__name__}): entity "
                          "declarations and external references are not accepted") from None
    if root.tag != root_tag:
        raise InvalidFile(name, f"not {what}: the root element is <{bounded(root.tag)}>, not "
                          f"<{root_tag}>")
    return Screened(root, builder.lines, builder.offsets, builder.depth, builder.counts)


def insert_after_start_tag(data: bytes, offset: int, insert: bytes, tag: str) -> bytes:
    """``data`` with ``insert`` placed just inside the element whose start tag is at ``offset``.

    The start tag is scanned to its closing ``>`` (quoted attribute values skipped); an empty
    element ``<tag .../>`` becomes ``<tag ...>insert</tag>``.

    Args:
        data: the file's UTF-8 bytes.
        offset: the byte offset of the element's ``<`` (:attr:`Screened.offsets`).
        insert: the bytes to insert.
        tag: the element's tag.
    """
    quote = None
    k = offset
    while k < len(data):
        c = data[k:k + 1]
        if quote:
            quote = None if c == quote else quote
        elif c in (b'"', b"'"):
            quote = c
        elif c == b">":
            break
        k += 1
    if data[k - 1:k] == b"/":  # <tag .../>
        return data[:k - 1] + b">" + insert + b"</" + tag.encode() + b">" + data[k + 1:]
    return data[:k + 1] + insert + data[k + 1:]
