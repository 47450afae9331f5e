"""Imports only go down (issue 16, acceptance 3): nothing under rsm/ but rsm/cli imports the CLI,
nothing under solver/ imports rsm, and rsm's packages import only packages before them in the
data's flow (designs -> runs -> fits -> optimum -> diagnosis -> report -> cli). Every module's
imports are read with ast, relative ones resolved, including those inside functions."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# rsm's packages in the order the data flows; a package may import those before it, and every
# package may import rsm's top-level modules (errors, io, factors, terms, constraints, reference)
FLOW = ("designs", "runs", "population", "validation", "fit", "optimise", "diagnose", "calibrate", "report", "cli")


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path):
    """Every module ``path`` imports (absolute names), wherever in the file the import is."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                yield node.module
                continue
            base = package.split(".")[: len(package.split(".")) - node.level + 1]
            if node.module:
                yield ".".join(base + [node.module])
            else:  # from .. import x: x may be a module
                yield from (".".join(base + [alias.name]) for alias in node.names)


def python_files(folder: str) -> list[Path]:
    files = sorted((ROOT / folder).rglob("*.py"))
    assert files, folder
    return files


def _is(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def test_resolving_relative_imports_finds_what_a_module_really_imports():
    optimal = ROOT / "rsm" / "designs" / "types" / "optimal.py"
    found = set(imported_modules(optimal))
    assert "rsm.constraints" in found and "rsm.designs.pydoe_backend" in found


# ``python -m rsm``: the entry point sits above the CLI, as the ``rsm`` script does
ENTRY_POINTS = ("rsm.__main__",)


def test_no_module_outside_rsm_cli_imports_the_cli():
    assert len(python_files("rsm")) > 100
    offenders = [(str(f.relative_to(ROOT)), m) for f in python_files("rsm")
                 if not _is(module_name(f), "rsm.cli") and module_name(f) not in ENTRY_POINTS
                 for m in imported_modules(f) if _is(m, "rsm.cli")]
    assert offenders == []


def test_the_entry_point_imports_only_the_cli():
    found = set(imported_modules(ROOT / "rsm" / "__main__.py")) - {"sys"}
    assert found == {"rsm.cli"}


def test_nothing_under_solver_imports_rsm():
    assert len(python_files("solver")) > 20
    offenders = [(str(f.relative_to(ROOT)), m) for f in python_files("solver") for m in imported_modules(f)
                 if _is(m, "rsm")]
    assert offenders == []


@pytest.mark.parametrize("package", FLOW)
def test_a_package_imports_only_packages_before_it_in_the_flow(package):
    later = FLOW[FLOW.index(package) + 1:]
    offenders = [(str(f.relative_to(ROOT)), m) for f in python_files(f"rsm/{package}") for m in imported_modules(f) if any(_is(m, f"rsm.{p}") for p in later)]
    assert offenders == []


def test_rsm_top_level_modules_import_no_package():
    files = [f for f in sorted((ROOT / "rsm").glob("*.py"))
             if f.name != "__init__.py" and module_name(f) not in ENTRY_POINTS]
    offenders = [(f.name, m) for f in files for m in imported_modules(f) if any(_is(m, f"rsm.{p}") for p in FLOW)]
    assert offenders == []
