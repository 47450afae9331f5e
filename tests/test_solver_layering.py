"""The CLI's light commands never load the solver's compiled kernels (that nothing under solver/
imports rsm is checked with the rest of the layering in test_import_layering.py)."""
import subprocess
import sys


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
