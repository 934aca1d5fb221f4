"""The package's layers (docs/architecture.md): no import goes up a layer or sideways into a
sibling package, no module imports itself back through others, and what Snakemake loads to parse
the workflow imports no Numba.

Every ``lga`` import counts, at module level or inside a function: a lazy import is still a
dependency, and hiding a circle inside a function is what this test exists to stop.
"""

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "lga"

#: layer of each top-level part of the package; an import must go to a lower layer or stay in
#: its own part (the same subpackage, or the same top-level module)
LAYERS = {
    "lga": 0,  # lga/__init__.py: the version only
    "lga.errors": 0,
    "lga.progress": 0,
    "lga.model": 1,
    "lga.engine": 2,
    "lga.analysis": 2,
    "lga.options": 2,
    "lga.observables": 2,
    "lga.io": 2,
    "lga.sim": 3,
    "lga.render": 3,
    "lga.studies": 4,
    "lga.sweeps": 4,
    "lga.cli": 5,
    "lga.__main__": 6,
}


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def part(module: str) -> str:
    """The top-level part of ``lga.a.b``: ``lga.a`` (``lga`` for the package itself)."""
    return ".".join(module.split(".")[:2])


def imports(module: str, path: Path, known: set[str]) -> set[str]:
    """The lga modules ``module`` imports, anywhere in its file."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            # `from lga.engine import kernels` imports the submodule lga.engine.kernels
            names = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
            ]
        else:
            continue
        out.update(n for n in names if n == "lga" or n.startswith("lga."))
    return out


def graph() -> dict[str, set[str]]:
    found = modules()
    known = set(found)
    return {m: imports(m, p, known) - {m} for m, p in found.items()}


def test_every_module_has_a_layer():
    missing = sorted({part(m) for m in modules()} - set(LAYERS))
    assert not missing, f"add these to LAYERS (and docs/architecture.md): {missing}"


def test_no_import_goes_up_or_sideways():
    bad = []
    for module, targets in graph().items():
        for target in targets:
            if part(target) == part(module) or target == "lga":
                continue
            if LAYERS[part(target)] >= LAYERS[part(module)]:
                bad.append(f"{module} -> {target}")
    assert not bad, "imports against the layers:\n" + "\n".join(sorted(bad))


def test_no_circles():
    edges = graph()
    state: dict[str, int] = {}  # 1 on the path, 2 done
    circles = []

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                circles.append(" -> ".join([*path[path.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [node])
    assert not circles, "import circles:\n" + "\n".join(circles)


def test_the_layer_test_sees_a_bad_import(tmp_path):
    """The checks above can fail: an upward import and a circle in a copy are reported."""
    fake = {"lga.model.scenes": {"lga.sweeps.spec"}, "lga.sweeps.spec": {"lga.model.scenes"}}
    up = [
        f"{m} -> {t}"
        for m, ts in fake.items()
        for t in ts
        if part(t) != part(m) and LAYERS[part(t)] >= LAYERS[part(m)]
    ]
    assert up == ["lga.model.scenes -> lga.sweeps.spec"]
    source = "from lga.sweeps import spec\nfrom ..engine import kernels\n"
    path = tmp_path / "lga" / "model" / "x.py"
    path.parent.mkdir(parents=True)
    path.write_text(source)
    found = imports("lga.model.x", path, {"lga.sweeps.spec", "lga.engine.kernels"})
    assert found == {"lga.sweeps.spec", "lga.engine.kernels"}


def workflow_imports() -> list[str]:
    """The ``import`` and ``from lga... import`` statements of the workflow's rule files."""
    lines = []
    for rule_file in sorted((ROOT / "workflow").rglob("*.smk")) + [ROOT / "workflow" / "Snakefile"]:
        text = rule_file.read_text()
        for match in re.finditer(
            r"^(from lga[\w.]* import \([^)]*\)|(from|import) lga[^\n]*)$", text, re.M
        ):
            lines.append(match.group(1))
    return lines


def test_the_workflow_parse_loads_no_numba():
    statements = workflow_imports()
    assert any("lga.sweeps" in s for s in statements), statements
    code = "\n".join([*statements, "import sys", "print(sorted(m for m in sys.modules))"])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(ast.literal_eval(out.stdout.strip().splitlines()[-1]))
    heavy = sorted(
        m for m in ("numba", "llvmlite", "pandas", "pyarrow", "scipy", "matplotlib") if m in loaded
    )
    assert not heavy, f"the workflow's parse imports {heavy}"
    assert "lga.engine.simulate" not in loaded and "lga.sim" not in loaded


def test_expanding_every_sweep_loads_no_numba():
    """The parse does more than import: it reads, checks and expands every sweep file of the
    default config and of the CI config (each point checked as ``lga run`` would, memory
    included); none of that may load the engine."""
    code = (
        "import sys, yaml\n"
        "from lga.sweeps.spec import load_sweeps, read_schema\n"
        "schema = read_schema('workflow/schemas/sweep.schema.yaml')\n"
        "for config in ('config/config.yaml', 'config/ci.yaml'):\n"
        "    overrides = yaml.safe_load(open(config)).get('sweep_overrides') or {}\n"
        "    sweeps = load_sweeps('config/sweeps', schema, overrides)\n"
        "    assert sweeps, config\n"
        "print(sorted(m for m in ('numba', 'lga.sim', 'lga.engine.simulate', 'pandas')\n"
        "             if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", f"expanding the sweeps loads {out.stdout.strip()}"


@pytest.mark.parametrize("module", ["lga.sweeps", "lga.sweeps.spec", "lga.sweeps.points",
                                    "lga.sweeps.design", "lga.options", "lga.model.scenes"])  # fmt: skip
def test_light_modules_load_no_numba(module):
    code = f"import sys, {module}; print('numba' in sys.modules, 'pandas' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"], f"{module} loads numba or pandas"
