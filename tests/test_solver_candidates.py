"""The registry of candidate effects (solver/candidates): each is a map onto existing SolverParams fields, and at its
off value the parameters are exactly today's defaults."""
import dataclasses

import pytest

from solver.candidates import apply, registry
from solver.interface import SolverInputError
from solver.params import SolverParams, load_params

EFFECTS = registry()
FIELDS = {f.name for f in dataclasses.fields(SolverParams)}


def test_the_registry_has_one_effect_per_module_each_with_a_meaning_and_sourced_bounds():
    assert len(EFFECTS) >= 7
    for name, effect in EFFECTS.items():
        assert effect.name == name and effect.models and effect.parameters
        for p in effect.parameters:
            assert p.field in FIELDS and p.low <= p.off <= p.high and p.low < p.high and p.source


@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_at_its_off_value_an_effect_gives_parameters_identical_to_the_defaults(name):
    effect = EFFECTS[name]
    params = apply(name, [p.off for p in effect.parameters])
    assert params == load_params()
    assert dataclasses.asdict(params) == dataclasses.asdict(load_params())


@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_an_effect_sets_only_its_own_fields_and_its_bounds_are_parameters_the_solver_accepts(name):
    effect = EFFECTS[name]
    default = dataclasses.asdict(load_params())
    for end in ("low", "high"):
        values = [getattr(p, end) for p in effect.parameters]
        changed = {k for k, v in dataclasses.asdict(apply(name, values)).items() if v != default[k]}
        assert changed <= {p.field for p in effect.parameters}
        assert changed or all(getattr(p, end) == p.off for p in effect.parameters)


def test_a_value_outside_an_effects_bounds_or_choices_is_refused():
    with pytest.raises(SolverInputError, match="outside its bounds"):
        apply("stalk_length", [40.0])
    with pytest.raises(SolverInputError, match="outside its bounds"):
        apply("fruit_tilt", [0.5])
    with pytest.raises(SolverInputError, match="unknown effect"):
        apply("no_such_effect", [1.0])


def test_editing_a_candidates_bounds_keeps_the_solver_version_and_so_the_stored_runs(tmp_path, monkeypatch):
    import sys

    from rsm.runs.solvers import source_fingerprint

    pkg = tmp_path / "fakesolver"
    (pkg / "candidates").mkdir(parents=True)
    (pkg / "__init__.py").write_text("SOLVER_VERSION = '1'\n")
    (pkg / "model.py").write_text("K = 1\n")
    (pkg / "candidates" / "__init__.py").write_text("LOW = 0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("fakesolver", None)
    before = source_fingerprint("fakesolver")
    (pkg / "candidates" / "__init__.py").write_text("LOW = 5\n")
    assert source_fingerprint("fakesolver") == before
    (pkg / "model.py").write_text("K = 2\n")
    assert source_fingerprint("fakesolver") != before


@pytest.fixture
def extra_candidate(tmp_path, monkeypatch):
    """write(text): a candidate module fruit_size.py in a folder appended to solver.candidates; its
    import is forgotten afterwards."""
    import sys

    import solver.candidates as candidates

    folder = tmp_path / "more_candidates"
    folder.mkdir()
    monkeypatch.setattr(candidates, "__path__", list(candidates.__path__) + [str(folder)])

    def write(text):
        (folder / "fruit_size.py").write_text(text)
        return folder / "fruit_size.py"
    yield write
    sys.modules.pop("solver.candidates.fruit_size", None)


def test_a_candidate_module_without_its_effect_spec_is_refused_in_one_line_naming_its_file(extra_candidate):
    path = extra_candidate("from solver.candidates import EffectSpec\n\nEFFEKT = None\n")
    with pytest.raises(SolverInputError) as err:
        registry()
    assert str(err.value) == (f"candidate {path} defines no EFFECT = EffectSpec(name, models, "
                              "(ParameterSpec(...), ...)) with at least one parameter")


def test_a_candidate_in_one_new_file_is_registered_and_applied(extra_candidate):
    extra_candidate(
        "from solver.candidates import EffectSpec, ParameterSpec\n\n"
        "EFFECT = EffectSpec('fruit_size', 'a larger or smaller fruit: the lever of an oblique pull',\n"
        "                    (ParameterSpec('fruit_axial_diameter_mm', 60.0, 85.0, 72.3, 'mm', 'Table 1'),))\n")
    assert "fruit_size" in registry()
    assert apply("fruit_size", [80.0]).fruit_axial_diameter_mm == 80.0
    assert apply("fruit_size", [72.3]) == load_params()


@pytest.mark.parametrize("spec, message", [
    ("ParameterSpec('fruit_axial_diameter_mm', 60.0, 85.0, 70.0, 'mm', 'Table 1')",
     "fruit_axial_diameter_mm off = 70.0 is not its value in solver/params.toml (72.3); at off the model must be today's"),
    ("ParameterSpec('fruit_size_mm', 60.0, 85.0, 72.3, 'mm', 'Table 1')",
     "fruit_size_mm is not a solver parameter (solver/params.toml)"),
])
def test_a_candidate_whose_off_is_not_todays_model_is_refused_naming_its_file(extra_candidate, spec, message):
    # its off value is where the loop starts: another one would shift every calibration silently
    path = extra_candidate("from solver.candidates import EffectSpec, ParameterSpec\n\n"
                           f"EFFECT = EffectSpec('fruit_size', 'a larger or smaller fruit', ({spec},))\n")
    with pytest.raises(SolverInputError) as err:
        registry()
    assert str(err.value) == f"candidate {path}: {message}"
