"""The solver's compiled kernels are cached in the user's cache directory (that nothing under
solver/ imports rsm is checked with the rest of the layering in test_import_layering.py, and that
the CLI's light commands never load the kernels in test_cli.py)."""
import subprocess
import sys


def test_the_compile_cache_goes_to_the_users_cache_directory(tmp_path):
    code = ("import os; import solver.kernels; print(os.environ['NUMBA_CACHE_DIR'])")
    env = {"PATH": "", "HOME": str(tmp_path), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout
    assert out.strip() == str(tmp_path / "cache" / "rsm-apple" / "numba")
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")      # a user's own setting wins
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout
    assert out.strip() == str(tmp_path / "mine")
