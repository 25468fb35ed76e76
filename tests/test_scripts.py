"""The scripts of workflow/scripts are thin adapters (docs/architecture.md, "No science in
scripts"): each is ``main(snakemake)``, called under ``if __name__ == "__main__"``, that unpacks
the job's inputs, params and wildcards, calls the package and writes.  The rule checked here,
on each script's syntax tree: no loop or comprehension (a loop over data), no arithmetic
operator and no float literal (a formula), no number formatting in an f-string (a table's
layout), no ``snakemake.config`` (a script reads only its params), and nothing at module level
but the docstring, imports, ``main`` and the call.  The checker is also run on a made-up script
that breaks each part of the rule."""

import ast
import importlib.util
from pathlib import Path
from types import SimpleNamespace

import pytest

from .conftest import REPO

SCRIPTS = sorted((REPO / "workflow" / "scripts").glob("*.py"))
LOOPS = (ast.For, ast.AsyncFor, ast.While, ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp)


def violations(source: str) -> list[str]:
    """What in ``source`` breaks the rule of the module docstring, one line each (empty: thin)."""
    tree = ast.parse(source)
    out = []
    body = list(tree.body)
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
        body = body[1:]
    else:
        out.append("no module docstring")
    mains = [n for n in body if isinstance(n, ast.FunctionDef) and n.name == "main"]
    for node in body:
        if isinstance(node, ast.Import | ast.ImportFrom) or node in mains:
            continue
        if isinstance(node, ast.If) and ast.unparse(node) == "if __name__ == '__main__':\n    main(snakemake)":
            continue
        out.append(f"line {node.lineno}: module-level {type(node).__name__} (only imports, main and its call)")
    if len(mains) != 1 or [a.arg for a in mains[0].args.args] != ["snakemake"]:
        out.append("no def main(snakemake)")
    if not any(isinstance(n, ast.If) and "main(snakemake)" in ast.unparse(n) for n in body):
        out.append('no `if __name__ == "__main__": main(snakemake)`')
    for node in ast.walk(tree):
        where = f"line {getattr(node, 'lineno', '?')}"
        if isinstance(node, LOOPS):
            out.append(f"{where}: a loop ({type(node).__name__})")
        elif isinstance(node, ast.BinOp | ast.AugAssign):
            out.append(f"{where}: arithmetic ({ast.unparse(node)})")
        elif isinstance(node, ast.Constant) and isinstance(node.value, float):
            out.append(f"{where}: a float literal ({node.value!r})")
        elif isinstance(node, ast.FormattedValue) and node.format_spec is not None:
            out.append(f"{where}: number formatting ({ast.unparse(node)})")
        elif isinstance(node, ast.Attribute) and node.attr == "config" and ast.unparse(node.value) in ("snakemake", "sm"):
            out.append(f"{where}: {ast.unparse(node)} (pass the slice through params)")
    return out


def test_the_checker_flags_each_part_of_the_rule():
    thick = (
        '"""doc"""\nimport numpy as np\nTOTAL = 0\n'
        "def main(snakemake):\n"
        "    x = [v for v in snakemake.input]\n"
        "    for f in x:\n        pass\n"
        "    y = 1.4142 * len(x)\n"
        '    print(f"{y:.2f}", snakemake.config)\n'
        "main(snakemake)\n"
    )
    found = "\n".join(violations(thick))
    for part in ("module-level Assign", "ListComp", "(For)", "arithmetic", "float literal", "number formatting", "snakemake.config"):
        assert part in found, part
    thin = (
        '"""doc"""\nfrom x import f\n\n\ndef main(snakemake):\n    f(snakemake.input[0])\n\n\n'
        'if __name__ == "__main__":\n    main(snakemake)\n'
    )
    assert violations(thin) == []


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_each_script_is_a_thin_adapter(script):
    assert violations(script.read_text()) == []


def load_script(name: str):
    """A workflow script as a module, without running it (its ``main`` is then callable)."""
    spec = importlib.util.spec_from_file_location(f"script_{name}", REPO / "workflow" / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_script_runs_as_a_function_of_a_snakemake_object(tmp_path, paper_config):
    """cmb_spectrum's main, given a stand-in for the snakemake object, writes the C_l file that
    psng.sky.spectra.read_cl reads back (l = 0 ... the patch grid's corner + 10, C_0 = C_1 = 0)."""
    from psng.flatsky import FlatPatch
    from psng.sky.spectra import read_cl

    patch = {"npix": 32, "pixel_arcmin": 3.0}
    out = tmp_path / "cl.txt"
    sm = SimpleNamespace(
        log=[str(tmp_path / "log.txt")], output=[str(out)], params=SimpleNamespace(patch=patch, cosmology=paper_config["cosmology"])
    )
    load_script("cmb_spectrum").main(sm)
    cl = read_cl(out)
    assert cl.size == int(FlatPatch.from_config(patch).ell_max) + 12 and cl[0] == cl[1] == 0 and (cl[2:] > 0).all()
    assert Path(sm.log[0]).exists()
