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


def test_help_does_not_import_the_heavy_libraries():
    code = ("import sys, rsm.cli; rsm.cli.build_parser(); "
            "print(sorted(m for m in ('statsmodels', 'dask', 'distributed', 'matplotlib', 'pydoe', 'skfem', 'numba') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out


def test_no_command_is_a_usage_error(rsm_cli):
    res = rsm_cli()
    assert res.returncode == 2 and "usage" in res.stderr
