"""The part of a fit JSON (``rsm fit --json``) that ``rsm optimise`` and ``rsm diagnose`` use,
checked before use: types, sizes and finite numbers. Every problem is one line naming the field.

    {"factors": [{"name": str, "low": number, "high": number}, ...],      # distinct names
     "data_path": str | null (optional),
     "responses": {NAME: {"model": {"terms": [{FACTOR: power}, ...],
                                    "coef_coded": [number] * (terms + 1),
                                    "cov_coded": [[number] * (terms + 1)] * (terms + 1),
                                    "sigma": number >= 0, "df_resid": whole number >= 0}}}}
"""
from __future__ import annotations

import math

from ..errors import RsmInputError
from ..format import brief, is_finite_number
from ..io import check_unique_columns

MAX_POWER = 6          # rsm fit writes at most cubic terms; diagnose's candidates stay below this
MAX_TERMS = 1000
MAX_DF = 2**53         # residual degrees of freedom: a float still counts them exactly (the t quantiles take floats)


class _Bad(Exception):
    pass


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Bad(f"{where} must be a number, not {_kind(value)}")
    if not is_finite_number(value):
        raise _Bad(f"{where} = {brief(value)} is not a finite number")
    return float(value)


def _kind(value) -> str:
    return {dict: "an object", list: "a list", str: "text", bool: "true/false", type(None): "null"}.get(
        type(value), type(value).__name__)


def _require(obj, key: str, typ, where: str):
    if not isinstance(obj, dict) or key not in obj:
        raise _Bad(f"{where} has no {key!r}")
    value = obj[key]
    if not isinstance(value, typ):
        want = {dict: "an object", list: "a list", str: "text"}.get(typ, getattr(typ, "__name__", str(typ)))
        raise _Bad(f"{where}.{key} must be {want}, not {_kind(value)}")
    return value


def check_term(term, names: list[str], where: str) -> None:
    """A term as rsm writes it, {FACTOR: power}: over ``names``, whole powers 1-MAX_POWER (raises _Bad).
    Shared with the diagnosis check (rsm.diagnose.schema), whose candidate terms have the same form."""
    if not isinstance(term, dict) or not term:
        raise _Bad(f"{where} must map factor names to powers, e.g. {{\"{names[0]}\": 2}}")
    for factor, power in term.items():
        if factor not in names:
            raise _Bad(f"{where} names {factor!r}, which is not a factor ({', '.join(names)})")
        if isinstance(power, bool) or not isinstance(power, int) or not 1 <= power <= MAX_POWER:
            raise _Bad(f"{where}.{factor} must be a whole power 1-{MAX_POWER}, not {power!r}")


def _check_model(model: dict, names: list[str], where: str) -> None:
    terms = _require(model, "terms", list, where)
    if len(terms) > MAX_TERMS:
        raise _Bad(f"{where}.terms has {len(terms)} terms (at most {MAX_TERMS})")
    for i, term in enumerate(terms):
        check_term(term, names, f"{where}.terms[{i}]")
    p = len(terms) + 1
    coef = _require(model, "coef_coded", list, where)
    if len(coef) != p:
        raise _Bad(f"{where}.coef_coded has {len(coef)} numbers for {len(terms)} terms and the intercept")
    total = 0.0
    for i, c in enumerate(coef):
        total += abs(_number(c, f"{where}.coef_coded[{i}]"))
    if not math.isfinite(total) or total > 1e300:
        raise _Bad(f"{where}.coef_coded is too large to evaluate in floating point")
    cov = _require(model, "cov_coded", list, where)
    if len(cov) != p or not all(isinstance(row, list) and len(row) == p for row in cov):
        raise _Bad(f"{where}.cov_coded must be a {p} x {p} list of lists")
    for i, row in enumerate(cov):
        for j, v in enumerate(row):
            if abs(_number(v, f"{where}.cov_coded[{i}][{j}]")) > 1e300:
                raise _Bad(f"{where}.cov_coded[{i}][{j}] is too large to evaluate in floating point")
    for i in range(p):  # a covariance: variances >= 0, symmetric (to round-off)
        if cov[i][i] < 0:
            raise _Bad(f"{where}.cov_coded[{i}][{i}] = {cov[i][i]:g} is a negative variance")
        for j in range(i):
            if abs(cov[i][j] - cov[j][i]) > 1e-9 * max(abs(cov[i][j]), abs(cov[j][i]), abs(cov[i][i]), abs(cov[j][j])):
                raise _Bad(f"{where}.cov_coded is not symmetric ([{i}][{j}] differs from [{j}][{i}])")
    sigma = _number(model.get("sigma"), f"{where}.sigma")
    if sigma < 0 or sigma > 1e150:
        raise _Bad(f"{where}.sigma = {sigma:g} must be between 0 and 1e150")
    df = model.get("df_resid")
    if isinstance(df, bool) or not isinstance(df, int) or not 0 <= df <= MAX_DF:
        raise _Bad(f"{where}.df_resid must be a whole number 0-{MAX_DF:,}, not {brief(df)}")


def factor_names(factors: list, where: str) -> list[str]:
    """The names of a JSON list of factors, [{"name": str, "low": number, "high": number}, ...] (raises
    _Bad); shared with the diagnosis check (rsm.diagnose.schema), whose inputs.factors are the same."""
    if not factors:
        raise _Bad(f"{where} is empty")
    names = []
    for i, f in enumerate(factors):
        names.append(_require(f, "name", str, f"{where}[{i}]"))
        _number(f.get("low"), f"{where}[{i}].low")
        _number(f.get("high"), f"{where}[{i}].high")
    return names


def check_fit_document(data, name: str) -> None:
    """Raise a one-line RsmInputError unless ``data`` (a parsed fit JSON) is usable by load_models."""
    try:
        if not isinstance(data, dict):
            raise _Bad(f"the file holds {_kind(data)}, not an object")
        names = factor_names(_require(data, "factors", list, "the file"), "factors")
        if "data_path" in data and data["data_path"] is not None and not isinstance(data["data_path"], str):
            raise _Bad(f"data_path must be text, not {_kind(data['data_path'])}")
        responses = _require(data, "responses", dict, "the file")
        if not responses:
            raise _Bad("responses is empty")
        for rname, r in responses.items():
            where = f"responses.{rname}"
            model = _require(r, "model", dict, where) if isinstance(r, dict) else None
            if model is None:
                raise _Bad(f"{where} must be an object, not {_kind(r)}")
            _check_model(model, names, f"{where}.model")
    except _Bad as exc:
        raise RsmInputError(f"{name} is not a fit written by 'rsm fit --json': {exc}") from None
    check_unique_columns(names, name, "factor name")
