"""The command line follows the ecosystem's habits: --help everywhere, fast start-up."""
import subprocess
import sys

import pytest

from rsm.cli import _discover, build_parser

COMMANDS = [m.NAME for m in _discover()]


def test_the_core_commands_are_registered():
    assert {"design", "fit"} <= set(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(command, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args([command, "--help"])
    assert exc.value.code == 0
    assert "usage: rsm" in capsys.readouterr().out


def _loaded_after(code: str, modules) -> list[str]:
    """Which of ``modules`` a fresh interpreter has loaded after running ``code``."""
    probe = f"{code}; import sys; print(' '.join(m for m in {tuple(modules)!r} if m in sys.modules))"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.split()


def test_help_does_not_import_the_heavy_libraries():
    heavy = ("statsmodels", "dask", "distributed", "matplotlib", "pydoe", "skfem", "numba")
    assert _loaded_after("import rsm.cli; rsm.cli.build_parser()", heavy) == []


def test_help_and_fit_do_not_load_or_compile_the_solver_kernels():
    code = "import rsm.cli; rsm.cli.build_parser(); from rsm.cli.commands import fit; import rsm.fit"
    assert _loaded_after(code, ("numba", "solver.kernels", "solver.model")) == []


def test_no_command_is_a_usage_error(rsm_cli):
    res = rsm_cli()
    assert res.returncode == 2 and "usage" in res.stderr
