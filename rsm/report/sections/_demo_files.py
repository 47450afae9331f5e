"""The files of the calibrated study and the retention study (scripts/demo.sh steps 7-10), for
the sections that show them. Each is optional and read tolerantly: an absent or unreadable file
is a 'Missing:' paragraph naming the command that makes it, like the study's own files. A file
that is there but unusable (unreadable, another command's output, a CSV without rows or without a
column its sections need) is also listed in the report's missing list (``study.note_missing``),
as the study's own files are: the calibrated study is optional, a broken file of it is not."""
from __future__ import annotations

import pandas as pd

from ..blocks import Paragraph
from ..load import READERS, JsonPiece, Missing, absence, command_mismatch, table_problems

_CAL = "results/bao2024_calibrated.toml"
_POP = "--population rsm/data/bao2024/population_red_fuji_strengths.toml"
# name: (path in the study, the command that writes it; scripts/demo.sh has them in full)
FILES = {
    "calibrate": ("reports/calibrate.json", "rsm calibrate rsm/data/bao2024/bao2024_measured.csv --design-setup chuck "
                  f"--params-out {_CAL} --json reports/calibrate.json"),
    "calibrated_results": ("results/bao2024_calibrated.csv",
                           f"rsm run designs/bao2024.csv --params {_CAL} -o results/bao2024_calibrated.csv"),
    "calibrated_fit": ("reports/calibrated_fit.json", "rsm fit results/bao2024_calibrated.csv ... "
                       "--json reports/calibrated_fit.json"),
    "calibrated_optimise": ("reports/calibrated_optimise.json", "rsm optimise reports/calibrated_fit.json ... "
                            "--bound twist_rad_s=0:3.14 --json reports/calibrated_optimise.json"),
    "calibrated_optimise_printed": ("reports/calibrated_optimise_printed.json",
                                    "rsm optimise reports/calibrated_fit.json ... --bound twist_rad_s=0:1.57 "
                                    "--json reports/calibrated_optimise_printed.json"),
    "calibrated_diagnose": ("reports/calibrated_diagnose.json", "rsm diagnose results/bao2024_calibrated.csv ... "
                            "--json reports/calibrated_diagnose.json"),
    "paper_confirm": ("reports/paper_confirm.json", "rsm confirm reports/paper_fit.json --data "
                      "rsm/data/bao2024/bao2024_confirmation.csv --json reports/paper_confirm.json"),
    "confirm": ("reports/confirm.json", "rsm confirm reports/fit.json --data rsm/data/bao2024/bao2024_confirmation.csv "
                "--json reports/confirm.json"),
    "calibrated_confirm": ("reports/calibrated_confirm.json", "rsm confirm reports/calibrated_fit.json --data "
                           "rsm/data/bao2024/bao2024_confirmation.csv --json reports/calibrated_confirm.json"),
    "retention_design": ("reports/retention_design.json", "rsm design --type optimal ... -o designs/retention.csv "
                         "--json reports/retention_design.json"),
    "retention_run": ("reports/retention_run.json", f"rsm run designs/retention.csv {_POP} ... "
                      "--json reports/retention_run.json"),
    "retention": ("results/retention.csv", f"rsm run designs/retention.csv {_POP} --samples 200 --seed 0 "
                  f"--params {_CAL} -o results/retention.csv"),
    "retention_fit": ("reports/retention_fit.json", "rsm fit results/retention.csv --response retention_rate ... "
                      "--json reports/retention_fit.json"),
    "retention_optimise": ("reports/retention_optimise.json", "rsm optimise reports/retention_fit.json "
                           "--goal retention_rate=max:0.9:1 ... --json reports/retention_optimise.json"),
    "retention_postures": ("results/retention_postures.csv", f"rsm run designs/retention_postures.csv {_POP} "
                           "... -o results/retention_postures.csv"),
    "retention_point_to_point": ("results/retention_point_to_point.csv",
                                 f"rsm run designs/retention_point_to_point.csv {_POP} ... "
                                 "-o results/retention_point_to_point.csv"),
}

# name -> the study piece whose typed reader (load.READERS) reads it; the others stay raw JSON
TYPED = {"calibrated_fit": "fit", "retention_fit": "fit", "calibrated_optimise": "optimise",
         "calibrated_optimise_printed": "optimise", "retention_optimise": "optimise",
         "calibrated_diagnose": "diagnose"}


# name -> the columns its sections need (the responses of the runs, the population summary's counts)
NEEDED = {"calibrated_results": ("force_N", "time_s"), "retention": ("n_picked", "retention_rate"),
          "retention_postures": ("n_picked", "retention_rate"),
          "retention_point_to_point": ("n_picked", "retention_rate")}


def _missing(name: str, what: str, reason: str) -> list[Paragraph]:
    path, command = FILES[name]
    return [Paragraph(f"Missing: {what} ({path}: {reason}). Make it with `{command}` (scripts/demo.sh).", "missing")]


def _broken(study, name: str, what: str, reason: str) -> list[Paragraph]:
    """A file that is there but unusable: its paragraph, and an entry in the report's missing list."""
    path, command = FILES[name]
    study.note_missing(Missing(name, path, reason, command))
    return _missing(name, what, reason)


def json_piece(study, name: str, what: str) -> tuple[JsonPiece | None, list[Paragraph]]:
    """The file ``name`` of FILES as a JsonPiece, or None and the paragraph saying why."""
    from ...io import read_json

    path = study.root / FILES[name][0]
    if not path.is_file():
        return None, _missing(name, what, absence(path))
    try:
        data = read_json(path)
    except (OSError, ValueError) as exc:
        return None, _broken(study, name, what, f"unreadable: {str(exc).splitlines()[0]}")
    if not isinstance(data, dict):
        return None, _broken(study, name, what, "not a JSON object")
    wrong = command_mismatch(data, FILES[name][1])
    if wrong:
        return None, _broken(study, name, what, wrong)
    reader = READERS.get(TYPED.get(name))
    if reader is None:
        return JsonPiece(path, data), []
    kind, read = reader
    try:
        return JsonPiece(path, data, read(data)), []
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        return None, _broken(study, name, what,
                             f"not a {kind} rsm wrote ({type(exc).__name__}: {exc})".splitlines()[0])


def frame(study, name: str, what: str) -> tuple[pd.DataFrame | None, list[Paragraph]]:
    """The CSV file ``name`` of FILES as a DataFrame, or None and the paragraph saying why."""
    path = study.root / FILES[name][0]
    if not path.is_file():
        return None, _missing(name, what, absence(path))
    try:
        table = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        return None, _broken(study, name, what, f"unreadable CSV: {str(exc).splitlines()[0]}")
    unusable, partial = table_problems(table, NEEDED.get(name, ()))
    if unusable:
        return None, _broken(study, name, what, unusable)
    return table, (_broken(study, name, what, partial) if partial else [])


def any_present(study, names) -> bool:
    """Whether the study folder has any of the files ``names`` of FILES (a section of the demo's
    further studies is left out of an own study's report that has none of them)."""
    return any((study.root / FILES[name][0]).exists() for name in names)
