"""sphinx-argparse, with the parsers' help strings shown as the plain text they are.

sphinx-argparse parses every help string as reStructuredText, but ours are written for
``--help``: ``|F_i|`` would be a substitution and ``closing_<name>_1`` a link target (both
errors under ``-W``), and the command's epilog (examples laid out in columns, kept by
``RawDescriptionHelpFormatter``) would be reflowed. Here a help string becomes a paragraph of
its text, and a description or epilog of several lines a literal block, as ``--help`` prints
them.
"""

from __future__ import annotations

from docutils import nodes
from sphinx.application import Sphinx


def _plain(items: list, markdown_help: bool, settings: object = None) -> list[nodes.Node]:
    """``sphinxarg.ext.render_list`` for plain-text help strings."""
    out: list[nodes.Node] = []
    for item in items:
        if isinstance(item, str) and item.startswith("Default: ``") and item.endswith("``"):
            value = item[len("Default: ``"):-2]         # sphinx-argparse's own line
            out.append(nodes.paragraph("", "Default: ", nodes.literal(value, value)))
        elif isinstance(item, str) and "\n" in item.strip("\n"):
            out.append(nodes.literal_block(item.strip("\n"), item.strip("\n")))
        elif isinstance(item, str):
            out.append(nodes.paragraph(item, item))
        elif isinstance(item, nodes.definition):
            out += item.children
    return out


def _paragraph(self: object, text: str) -> nodes.Node:
    """``ArgParseDirective._nested_parse_paragraph`` for a description or an epilog."""
    text = text.strip("\n")
    if "\n" in text:
        return nodes.literal_block(text, text)
    return nodes.paragraph(text, text)


def setup(app: Sphinx) -> dict:
    """The Sphinx extension (after ``sphinxarg.ext``)."""
    import sphinxarg.ext

    app.setup_extension("sphinxarg.ext")
    sphinxarg.ext.render_list = _plain
    sphinxarg.ext.ArgParseDirective._nested_parse_paragraph = _paragraph
    return {"parallel_read_safe": True, "parallel_write_safe": True}
