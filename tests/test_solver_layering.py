"""The solver package is physics only: nothing under solver/ imports rsm (the style guide's
`solver/` must not import `rsm`), and the CLI's light commands never load the compiled kernels."""
import ast
import subprocess
import sys
from pathlib import Path

import solver

SOLVER_DIR = Path(solver.__file__).parent


def _imports(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module


def test_nothing_under_solver_imports_rsm():
    files = sorted(SOLVER_DIR.rglob("*.py"))
    assert len(files) > 10
    offenders = {str(f.relative_to(SOLVER_DIR)): name for f in files for name in _imports(f)
                 if name == "rsm" or name.startswith("rsm.")}
    assert offenders == {}


def test_help_and_fit_do_not_import_numba_or_compile(tmp_path):
    code = ("import sys, rsm.cli; rsm.cli.build_parser(); "
            "from rsm.cli.commands import fit; import rsm.fit; "
            "print(sorted(m for m in ('numba', 'solver.kernels', 'solver.model') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out


def test_the_compile_cache_goes_to_the_users_cache_directory(tmp_path):
    code = ("import os; import solver.kernels; print(os.environ['NUMBA_CACHE_DIR'])")
    env = {"PATH": "", "HOME": str(tmp_path), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout
    assert out.strip() == str(tmp_path / "cache" / "rsm-apple" / "numba")
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")      # a user's own setting wins
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout
    assert out.strip() == str(tmp_path / "mine")
