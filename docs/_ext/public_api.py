"""``.. public-api:: package``: document every name of a package's ``__all__``, each object once.

The packages re-export their names (``noc.ClosedChain`` is ``noc.model.chain.ClosedChain``,
``psp3_pin.ShapeError`` is ``noc.ShapeError``, ``psp3_pin.Pose`` is
``psp3_pin.kinematics.Pose``). Documenting an object twice would give Sphinx two descriptions
of one canonical name (a warning, and cross-references with two targets). So each class,
function or module is documented once, at its *home*: the first of its public names in the
order of :data:`API_MODULES` (the order of the API pages). Every other public name of it gets an
alias entry: a line that links to the home, registered in the Python domain as an alias, so that
it is in ``objects.inv`` like any documented name (``tests/docs`` checks that every name of every
``__all__`` is there) while a cross-reference still finds one target.
"""

from __future__ import annotations

import importlib
import inspect
import sys
import types

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.errors import PycodeError
from sphinx.pycode import ModuleAnalyzer
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)

#: The modules of the API pages, in the order of the pages (the first public name is the home).
API_MODULES = (
    "noc", "noc.model", "noc.sample", "noc.dynamics", "noc.compiled", "noc.loaders",
    "noc.viewer", "noc.validation", "noc.identification", "noc.cli",
    "psp3_pin", "psp3_pin.model", "psp3_pin.kinematics", "psp3_pin.trajectories",
    "psp3_pin.fast", "psp3_pin.control", "psp3_pin.actuators", "psp3_pin.energy",
    "psp3_pin.checks", "psp3_pin.report", "psp3_pin.workspace", "psp3_pin.optimisation",
    "psp3_pin.identification", "psp3_pin.sweep", "psp3_pin.viz", "psp3_pin.validation",
    "psp3_pin.errors", "psp3_pin.cli",
)


def _key(name: str, obj: object) -> tuple:
    """What makes two public names one object.

    Identity for classes, functions and modules; identity and the same name for data (two
    equal constants may be unrelated).
    """
    if isinstance(obj, type | types.FunctionType | types.ModuleType) or callable(obj):
        return ("object", id(obj))
    return ("data", name, id(obj))


def homes() -> dict[tuple, str]:
    """The home (full public name) of each object of the API modules."""
    found: dict[tuple, str] = {}
    for modname in API_MODULES:
        module = importlib.import_module(modname)
        for name in module.__all__:
            obj = getattr(module, name)
            if isinstance(obj, types.ModuleType):
                found.setdefault(_key(name, obj), obj.__name__)
            else:
                found.setdefault(_key(name, obj), f"{modname}.{name}")
    return found


def _kind(obj: object) -> str:
    """The autodoc directive of an object, and the Python domain's type of it."""
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj):
        return "function"
    return "data"


class PublicApi(SphinxDirective):
    """Document each name of a module's ``__all__``: in full at its home, else as an alias."""

    required_arguments = 1

    def run(self) -> list[nodes.Node]:  # noqa: D102 (docutils' hook)
        modname = self.arguments[0]
        if modname not in API_MODULES:
            raise self.error(f"public-api: {modname} is not in API_MODULES of {__file__}")
        module = importlib.import_module(modname)
        home_of = self.env.app.config._public_api_homes
        lines: list[str] = []
        aliases: list[tuple[str, str, object]] = []
        for name in module.__all__:
            obj = getattr(module, name)
            full = f"{modname}.{name}"
            home = home_of[_key(name, obj)]
            if isinstance(obj, types.ModuleType) or home != full:
                aliases.append((full, home, obj))
                continue
            kind = _kind(obj)
            lines.append(f".. auto{kind}:: {full}")
            if kind in ("class", "exception"):
                lines.append("   :members:")
                if kind == "class" and self._private_bases(obj, home_of):
                    # State's methods live in private mixins (noc.bodies, noc.forces, ...)
                    lines.append("   :inherited-members:")
                elif obj.__bases__ != (object,):
                    lines.append("   :show-inheritance:")    # not "Bases: object"
            lines.append("")
        result: list[nodes.Node] = []
        if aliases:
            result += self._aliases(aliases)
        result += self.parse_text_to_nodes("\n".join(lines))
        return result

    @staticmethod
    def _private_bases(cls: type, home_of: dict[tuple, str]) -> bool:
        """Whether some base of ``cls`` is one of our classes with no public name."""
        return any(base.__module__.split(".")[0] in ("noc", "psp3_pin")
                   and _key(base.__name__, base) not in home_of for base in cls.__mro__[1:])

    def _aliases(self, aliases: list[tuple[str, str, object]]) -> list[nodes.Node]:
        """A list of the names documented elsewhere, each a target in the Python domain."""
        domain = self.env.get_domain("py")
        items = nodes.bullet_list()
        for full, home, obj in aliases:
            kind = "module" if isinstance(obj, types.ModuleType) else _kind(obj)
            node_id = "alias-" + full.replace(".", "-").replace("_", "-")
            item = nodes.list_item(ids=[node_id])
            text = f"``{full}``: the module :py:mod:`{home}`" if kind == "module" else (
                f"``{full}``: the same object as :py:obj:`{home}`")
            item += self.parse_text_to_nodes(text)
            items += item
            # a class's canonical name (its module's) is registered by autodoc at the home
            canonical = f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', '')}"
            if kind != "module" and not (kind in ("class", "exception") and full == canonical):
                domain.note_object(full, kind, node_id, aliased=True, location=self.get_location())
        intro = self.parse_text_to_nodes("Also public here, documented at their home:")
        return [*intro, items]


def _comment_of(full: str, obj: object) -> list[str] | None:
    """The ``#:`` comment of a public constant, from the module that assigns it."""
    top, attr = full.split(".", 1)[0], full.rsplit(".", 1)[1]
    for modname, module in sorted(sys.modules.items()):
        if (modname == top or modname.startswith(top + ".")) and module is not None \
                and getattr(module, attr, None) is obj:
            try:
                docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
            except PycodeError:
                continue
            if ("", attr) in docs:
                return list(docs[("", attr)])
    return None


def _data_docstring(app: Sphinx, what: str, name: str, obj: object, options: object,
                    lines: list[str]) -> None:
    """A re-exported constant gets its ``#:`` comment, never its type's docstring."""
    if what != "data":
        return
    comment = _comment_of(name, obj)
    type_doc = inspect.getdoc(type(obj)) or ""
    if comment is not None:
        lines[:] = comment
    elif type_doc and "\n".join(lines).strip() == type_doc.strip():
        lines[:] = []


def _napoleon_plain(app: Sphinx, what: str, name: str, obj: object, options: object,
                    lines: list[str]) -> None:
    """Napoleon, reading a property's or a constant's docstring as an ordinary one.

    For those, napoleon takes the first line's ``text: more`` as ``type: description`` and
    drops the text (``"X = Phi_u^+ Phi_a, (nv - na, na): dq_u = -X dq_a"`` would lose its
    formula and shape). Ours are typed by their annotations, and their first lines are prose.
    """
    from sphinx.ext.napoleon import _process_docstring

    plain = "method" if what in ("property", "attribute", "data") else what
    _process_docstring(app, plain, name, obj, options, lines)


def _replace_napoleon(app: Sphinx) -> None:
    from sphinx.ext.napoleon import _process_docstring

    for listener in list(app.events.listeners["autodoc-process-docstring"]):
        if listener.handler is _process_docstring:
            app.disconnect(listener.id)
            # before sphinx-autodoc-typehints (same default priority, connected earlier)
            app.connect("autodoc-process-docstring", _napoleon_plain, listener.priority - 1)


def _narrative_nitpick(app: Sphinx, env: object, node: nodes.Element,
                       contnode: nodes.Node) -> None:
    """A Python reference of a hand-written page that does not resolve is a warning.

    Docstrings may name private modules and third-party types in passing (rendered as text);
    the pages (the equation table, the guides) must name real public objects, so that a
    renamed function breaks the ``-W`` build.
    """
    if node.get("refdomain") != "py" or str(node.get("refdoc", "")).startswith("api/"):
        return
    logger.warning("unresolved reference to %s %r: no such public object in the API pages",
                   node.get("reftype"), node.get("reftarget"), location=node,
                   type="ref", subtype="narrative")


def _skip_tuple_fields(app: Sphinx, what: str, name: str, obj: object, skip: bool,
                       options: object) -> bool | None:
    """Leave out a NamedTuple's field accessors ("Alias for field number 0").

    The class's "Attributes:" section describes each field, once.
    """
    if what == "class" and str(getattr(obj, "__doc__", "")).startswith("Alias for field number"):
        return True
    return None


def _compute_homes(app: Sphinx) -> None:
    app.config._public_api_homes = homes()


def setup(app: Sphinx) -> dict:
    """The Sphinx extension."""
    app.setup_extension("sphinx.ext.napoleon")
    _replace_napoleon(app)
    app.add_directive("public-api", PublicApi)
    app.connect("builder-inited", _compute_homes)
    app.connect("missing-reference", _narrative_nitpick)
    app.connect("autodoc-skip-member", _skip_tuple_fields)
    app.connect("autodoc-process-docstring", _data_docstring, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
