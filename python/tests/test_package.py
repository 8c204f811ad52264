"""The package's metadata: one version (the CMake project's), and type stubs that match the module."""

import ast
import os
import re

import pytest

import hourglass

core = pytest.importorskip("hourglass._core")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STUB = os.path.join(ROOT, "python", "hourglass", "_core.pyi")


def test_one_version_everywhere():
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        cmake = re.search(r"project\(\s*hourglass\s+VERSION\s+([0-9.]+)", f.read()).group(1)
    assert hourglass.__version__ == cmake
    assert core.__version__ == cmake


def split_params(text):
    """Top-level comma-separated items of a signature's parameter list."""
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "[(" and 1 or (ch in "])" and -1 or 0)
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if cur.strip():
        out.append(cur.strip())
    return out


def runtime_signature(obj):
    """[(name, default or <required>), ...] from a pybind11 docstring's first line, self dropped."""
    first = obj.__doc__.splitlines()[0]
    params = split_params(first[first.index("(") + 1 : first.rindex(") ->")])
    out = []
    for p in params:
        if p == "*":
            out.append(("*", None))
            continue
        name, _, rest = p.partition(":")
        if name == "self":
            continue
        default = rest.split(" = ", 1)[1] if " = " in rest else "<required>"
        out.append((name.strip(), default if default == "<required>" else ast.literal_eval(default)))
    return out


def stub_signature(fn):
    a = fn.args
    positional = [x.arg for x in a.args if x.arg != "self"]
    defaults = [ast.literal_eval(d) for d in a.defaults]
    out = [(n, "<required>") for n in positional[: len(positional) - len(defaults)]]
    out += list(zip(positional[len(positional) - len(defaults) :], defaults))
    if a.kwonlyargs:
        out.append(("*", None))
        for x, d in zip(a.kwonlyargs, a.kw_defaults):
            out.append((x.arg, "<required>" if d is None else ast.literal_eval(d)))
    return out


def stub_tree():
    with open(STUB, encoding="utf-8") as f:
        return ast.parse(f.read())


def test_stub_names_every_public_member_and_nothing_else():
    tree = stub_tree()
    stub_names = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    stub_names |= {n.target.id for n in tree.body if isinstance(n, ast.AnnAssign)}
    runtime = {n for n in dir(core) if not n.startswith("_")} | {"__version__"}
    assert stub_names - {"ArrayLike", "Array"} == runtime - {"ArrayLike", "Array"}


def test_stub_signatures_match_the_module():
    checked = 0
    for node in stub_tree().body:
        if isinstance(node, ast.FunctionDef):
            assert stub_signature(node) == runtime_signature(getattr(core, node.name)), node.name
            checked += 1
        elif isinstance(node, ast.ClassDef):
            cls = getattr(core, node.name)
            for fn in node.body:
                if isinstance(fn, ast.FunctionDef) and not fn.decorator_list:
                    assert stub_signature(fn) == runtime_signature(getattr(cls, fn.name)), f"{node.name}.{fn.name}"
                    checked += 1
    assert checked >= 18


def test_typed_package_and_documented_members():
    assert os.path.isfile(os.path.join(os.path.dirname(STUB), "py.typed"))
    for name in ("CoarseGrainer", "coarse_grain", "maximum_locus", "fit_beverloo", "steady_flow_rate"):
        doc = getattr(core, name).__doc__
        assert "[m" in doc or "[kg" in doc or "layout" in doc or "axis order" in doc, name
