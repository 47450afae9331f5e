"""The part of a diagnosis JSON (``rsm diagnose --json``) that ``rsm augment`` uses, checked where the
file is read: a hand-edited diagnosis gave AttributeError / IndexError / ValueError tracebacks deep in
the augmentation, or printed a term with power 99 as "A^2:B". Every problem is one line naming the
JSON path of the bad part (as rsm.fit.schema does for a fit JSON, whose term check this shares).

    {"inputs": {"factors": [{"name": str, "low": number, "high": number}, ...], ...},   # distinct names
     "ambiguous": [[CANDIDATE, CANDIDATE, ...], ...],        # groups: non-empty lists of candidates
     "effects": [EFFECT, ...],
     ...}                    # or per response: {"responses": {NAME: {"ambiguous": ..., "effects": ...}}}
    CANDIDATE, EFFECT: {"kind": str, "label": str, "term": {FACTOR: power 1-6} when kind is "term"}

A diagnosis without ``inputs`` (an older rsm diagnose) is left to rsm augment's own message."""
from __future__ import annotations

from ..errors import RsmInputError
from ..fit.schema import SchemaProblem, check_term, factor_names, kind_of, require
from ..io import check_unique_columns, recorded_command


def check_diagnosis_document(doc, name: str) -> None:
    """Raise a one-line RsmInputError unless ``doc`` (a parsed diagnosis JSON) is usable by rsm augment."""
    try:
        if not isinstance(doc, dict):
            raise SchemaProblem(f"the file holds {kind_of(doc)}, not an object")
        other = recorded_command(doc)
        if other not in (None, "diagnose"):   # a fit's JSON read as a diagnosis 'records no data'
            raise SchemaProblem(f"it is the output of 'rsm {other}'")
        names = _factor_names(doc)
        if names is None:
            return
        for where, body in _bodies(doc):
            _check_groups(body, names, where)
            _check_effects(body, names, where)
    except SchemaProblem as exc:
        raise RsmInputError(f"{name} is not a diagnosis written by 'rsm diagnose --json': {exc}") from None
    check_unique_columns(names, name, "factor name")


def _factor_names(doc: dict) -> list[str] | None:
    """inputs.factors' names; None when the diagnosis records no inputs (refused later, with its own advice)."""
    if "inputs" not in doc or doc["inputs"] is None:
        return None
    inputs = require(doc, "inputs", dict, "the file")
    if "factors" not in inputs:
        return None
    return factor_names(require(inputs, "factors", list, "inputs"), "inputs.factors")


def _bodies(doc: dict) -> list[tuple[str, dict]]:
    """(JSON path prefix, object holding 'ambiguous' and 'effects') for each response of the diagnosis."""
    if not isinstance(doc.get("responses"), dict):
        return [("", doc)]
    out = []
    for rname, body in doc["responses"].items():
        if not isinstance(body, dict):
            raise SchemaProblem(f"responses.{rname} must be an object, not {kind_of(body)}")
        out.append((f"responses.{rname}.", body))
    return out


def _check_groups(body: dict, names: list[str], prefix: str) -> None:
    groups = body.get("ambiguous")
    if groups is None:
        return                      # no group: rsm augment says there is nothing to tell apart
    if not isinstance(groups, list):
        raise SchemaProblem(f"{prefix}ambiguous must be a list of groups of candidates, not {kind_of(groups)}")
    for g, group in enumerate(groups):
        where = f"{prefix}ambiguous[{g}]"
        if not isinstance(group, list):
            raise SchemaProblem(f"{where} must be a list of candidates, not {kind_of(group)}")
        if not group:
            raise SchemaProblem(f"{where} is an empty group (a group lists the candidates that cannot be told apart)")
        for c, cand in enumerate(group):
            _check_effect(cand, names, f"{where}[{c}]")
        _check_distinct(group, where)


def _check_distinct(group: list, where: str) -> None:
    """Two candidates with the same term fit every run identically: no new run can tell them apart."""
    seen: dict = {}
    for c, cand in enumerate(group):
        if cand["kind"] != "term":
            continue
        key = frozenset(cand["term"].items())
        if key in seen:
            raise SchemaProblem(f"{where}[{c}] is the same term as {where}[{seen[key]}] ({cand.get('label', '?')}): "
                       "identical candidates cannot be told apart by any run")
        seen[key] = c


def _check_effects(body: dict, names: list[str], prefix: str) -> None:
    effects = body.get("effects")
    if effects is None:
        return
    if not isinstance(effects, list):
        raise SchemaProblem(f"{prefix}effects must be a list, not {kind_of(effects)}")
    for i, e in enumerate(effects):
        _check_effect(e, names, f"{prefix}effects[{i}]")


def _check_effect(item, names: list[str], where: str) -> None:
    """A candidate or an added effect: an object with a kind (and a label); a term's powers as rsm writes them."""
    if not isinstance(item, dict):
        raise SchemaProblem(f"{where} must be an object with a kind and a label, not {kind_of(item)}")
    kind = require(item, "kind", str, where)
    if "label" in item and not isinstance(item["label"], str):
        raise SchemaProblem(f"{where}.label must be text, not {kind_of(item['label'])}")
    if kind == "term":
        check_term(require(item, "term", dict, where), names, f"{where}.term")
