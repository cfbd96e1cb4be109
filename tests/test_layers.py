"""Dependencies point one way: densetnt_rt <- densetnt <- densetnt_export. Every module of a lower layer imports
in a fresh interpreter without pulling in a higher one."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import pytest

import densetnt
import densetnt_rt

LAYERS = {"densetnt_rt": ("densetnt", "densetnt_export"), "densetnt": ("densetnt_export",)}


def _modules(pkg) -> list[str]:
    """Every module of ``pkg`` but ``__main__`` (which runs the command line)."""
    return sorted(
        m.name for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + ".") if not m.name.endswith("__main__")
    )


@pytest.mark.parametrize("package", [densetnt_rt, densetnt], ids=lambda p: p.__name__)
def test_no_module_imports_a_higher_layer(package):
    forbidden = LAYERS[package.__name__]
    names = _modules(package)
    assert len(names) > 20, names
    code = (
        "import importlib, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module(name)\n"
        f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {forbidden!r})\n"
        "print(' '.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "", f"{package.__name__} pulls in a higher layer: {out}"


def test_the_export_command_reaches_the_cli_through_its_entry_point():
    from importlib.metadata import entry_points

    import click

    from densetnt.cli import PLUGIN_GROUP, main

    eps = {ep.name: ep.value for ep in entry_points(group=PLUGIN_GROUP)}
    assert eps == {"export": "densetnt_export.command:command"}
    ctx = click.Context(main)
    assert "export" in main.list_commands(ctx)
    assert main.get_command(ctx, "export").name == "export"


@pytest.mark.parametrize("package", [densetnt_rt, densetnt], ids=lambda p: p.__name__)
def test_no_source_file_names_a_higher_layer_even_inside_a_function(package):
    """The static check behind the one above: a lazy ``import densetnt_export`` inside a function is a cycle too."""
    import ast
    from pathlib import Path

    forbidden = LAYERS[package.__name__]
    files = sorted(Path(package.__path__[0]).rglob("*.py"))
    bad = []
    for f in files:
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom) and node.level == 0
                else []
            )
            bad += [f"{f.name}:{node.lineno} {n}" for n in names if n.split(".")[0] in forbidden]
    assert len(files) > 20 and not bad, bad
