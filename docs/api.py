"""Write docs/api.md, the public API of psng, from the package itself.

Run from the repository root (with this checkout's ``src`` on the path)::

    PYTHONPATH=src python docs/api.py > docs/api.md

Every module of the package is imported (the compiled ``_moments`` extension and other private
modules aside) and listed with the first line of its docstring and, for each name of its
``__all__``: the signature and the one-line summary of its docstring; a class also lists its public
methods and properties, a constant the ``#:`` comment above its assignment.  Nothing is typed
here that the package does not say itself: ``tests/test_api_docs.py`` fails when docs/api.md
differs from a fresh run.
"""

from __future__ import annotations

import ast
import functools
import importlib
import inspect
import pkgutil
import sys
import textwrap

HEADER = """# The public API of psng

Generated from the package by `docs/api.py`: do not edit this page by hand.  After a change to
the package, regenerate it from the repository root with

    PYTHONPATH=src python docs/api.py > docs/api.md

(`tests/test_api_docs.py` fails while it is out of date).  Per module: the first line of its
docstring, then each name of its `__all__` with its signature and the first line of its
docstring; the full docstrings (numpydoc: parameters and returns with their units) are in the
code.  The picture of how the modules fit together: [architecture.md](architecture.md).
"""


class _Text:
    """Text shown as it is in a signature (an annotation or a default as the source writes it)."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


def module_names(package: str = "psng") -> list[str]:
    """The names of the package's modules, itself first, the private ones left out."""
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, prefix=f"{package}."):
        parts = info.name.split(".")
        if any(p.startswith("_") and p != "__main__" for p in parts):
            continue
        names.append(info.name)
    return sorted(names)


def summary(obj) -> str:
    """The summary of an object's own docstring (not one it inherits): its first paragraph on
    one line, which in a numpydoc docstring is the one-line summary."""
    doc = getattr(obj, "__doc__", None)
    if isinstance(obj, (property, functools.cached_property)):
        doc = obj.__doc__
    if not isinstance(doc, str) or not doc.strip():
        return "*(no docstring)*"
    paragraph = inspect.cleandoc(doc).split("\n\n")[0]
    return " ".join(line.strip() for line in paragraph.splitlines())


def _value_text(value) -> str:
    """A default value as text that does not depend on the machine (no paths, no addresses)."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return repr(value)
    if isinstance(value, tuple) and all(v is None or isinstance(v, (bool, int, float, str)) for v in value):
        return repr(value)
    if inspect.isclass(value) or inspect.isfunction(value):
        return f"{value.__module__}.{value.__qualname__}"
    if repr(value) == "<factory>":  # a dataclass field's default_factory
        return "<factory>"
    return f"<{type(value).__name__}>"


def _source_defaults(func) -> dict:
    """Parameter name -> the source text of its default, for a function whose source is readable."""
    try:
        source = textwrap.dedent(inspect.getsource(func))
        node = ast.parse(source).body[0]
    except (OSError, TypeError, SyntaxError, IndexError):
        return {}
    if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
        return {}
    args = node.args
    positional = args.posonlyargs + args.args
    pairs = list(zip(positional[len(positional) - len(args.defaults) :], args.defaults, strict=True))
    pairs += [(a, d) for a, d in zip(args.kwonlyargs, args.kw_defaults, strict=True) if d is not None]
    return {a.arg: ast.get_source_segment(source, d) for a, d in pairs}


def signature(obj, drop_first: bool = False) -> str:
    """The call signature of a function or class, annotations and defaults as the source writes
    them (a class: its constructor's, without ``-> None``); '' where it has none."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return ""
    written = {} if inspect.isclass(obj) else _source_defaults(inspect.unwrap(obj))
    params = []
    for p in sig.parameters.values():
        if isinstance(p.annotation, str):
            p = p.replace(annotation=_Text(p.annotation))
        if p.default is not inspect.Parameter.empty:
            p = p.replace(default=_Text(written.get(p.name) or _value_text(p.default)))
        params.append(p)
    if drop_first:
        params = params[1:]
    ret = sig.return_annotation
    if inspect.isclass(obj):
        ret = inspect.Signature.empty
    elif isinstance(ret, str):
        ret = _Text(ret)
    return str(sig.replace(parameters=params, return_annotation=ret))


def constant_comment(module, name: str) -> str:
    """The ``#:`` comment lines just above ``name = ...`` in the module's source, joined."""
    try:
        lines = inspect.getsource(module).splitlines()
    except (OSError, TypeError):
        return ""
    for i, line in enumerate(lines):
        if line.startswith((f"{name} =", f"{name}: ")):
            comment = []
            j = i - 1
            while j >= 0 and lines[j].startswith("#:"):
                comment.insert(0, lines[j][2:].strip())
                j -= 1
            return " ".join(comment)
    return ""


def class_members(cls) -> list[str]:
    """One line per public method and property defined by ``cls`` itself (``__call__`` included)."""
    out = []
    for name, member in vars(cls).items():
        if name.startswith("_") and name != "__call__":
            continue
        if isinstance(member, (property, functools.cached_property)):
            out.append(f"  - `.{name}` (property): {summary(member)}")
        elif isinstance(member, (classmethod, staticmethod)):
            out.append(f"  - `.{name}{signature(getattr(cls, name))}`: {summary(member.__func__)}")
        elif inspect.isfunction(member):
            out.append(f"  - `.{name}{signature(member, drop_first=True)}`: {summary(member)}")
    return out


def module_section(name: str) -> list[str]:
    """The Markdown lines of one module."""
    module = importlib.import_module(name)
    lines = [f"## `{name}`", "", summary(module), ""]
    public = getattr(module, "__all__", None)
    if public is None:
        return lines + ["No `__all__`.", ""]
    for item in public:
        obj = getattr(module, item)
        if inspect.isclass(obj):
            lines.append(f"- class `{item}{signature(obj)}`: {summary(obj)}")
            lines += class_members(obj)
        elif callable(obj):
            lines.append(f"- `{item}{signature(obj)}`: {summary(obj)}")
        else:
            comment = constant_comment(module, item)
            lines.append(f"- `{item}` ({type(obj).__name__}){': ' + comment if comment else ''}")
    return lines + [""]


def api_markdown(package: str = "psng") -> str:
    """docs/api.md: the header and one section per module of ``package``."""
    lines = [HEADER]
    for name in module_names(package):
        lines += module_section(name)
    return "\n".join(lines).rstrip("\n") + "\n"


if __name__ == "__main__":
    sys.stdout.write(api_markdown())
