"""The part of a fit JSON (``rsm fit --json``) that ``rsm optimise`` and ``rsm diagnose`` use,
checked before use: types, sizes and finite numbers. Every problem is one line naming the field.

    {"factors": [{"name": str, "low": number, "high": number}, ...],      # distinct names
     "data_path": str | null (optional),
     "responses": {NAME: {"model": {"terms": [{FACTOR: power}, ...],
                                    "coef_coded": [number] * (terms + 1),
                                    "cov_coded": [[number] * (terms + 1)] * (terms + 1),
                                    "sigma": number >= 0, "df_resid": whole number >= 0,
                                    "observed_range": [number, number] (optional, not decreasing)}}}}
"""
from __future__ import annotations

import math

from ..errors import RsmInputError
from ..format import brief, is_finite_number
from ..io import check_unique_columns

MAX_POWER = 6          # rsm fit writes at most cubic terms; diagnose's candidates stay below this
MAX_TERMS = 1000
MAX_DF = 2**53         # residual degrees of freedom: a float still counts them exactly (the t quantiles take floats)


class SchemaProblem(Exception):
    """What is wrong with a part of a JSON document, named by its JSON path; the document's check turns
    it into one RsmInputError naming the file. The checks of other documents (rsm.diagnose.schema)
    raise it too, with ``require`` and ``kind_of``."""


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SchemaProblem(f"{where} must be a number, not {kind_of(value)}")
    if not is_finite_number(value):
        raise SchemaProblem(f"{where} = {brief(value)} is not a finite number")
    return float(value)


def kind_of(value) -> str:
    """What a JSON value is, in words for an error: 'an object', 'a list', 'text', 'null', ..."""
    return {dict: "an object", list: "a list", str: "text", bool: "true/false", type(None): "null"}.get(
        type(value), type(value).__name__)


def require(obj, key: str, typ, where: str):
    """``obj[key]``, which must be there and of type ``typ`` (raises SchemaProblem naming ``where``)."""
    if not isinstance(obj, dict) or key not in obj:
        raise SchemaProblem(f"{where} has no {key!r}")
    value = obj[key]
    if not isinstance(value, typ):
        want = {dict: "an object", list: "a list", str: "text"}.get(typ, getattr(typ, "__name__", str(typ)))
        raise SchemaProblem(f"{where}.{key} must be {want}, not {kind_of(value)}")
    return value


def check_term(term, names: list[str], where: str) -> None:
    """A term as rsm writes it, {FACTOR: power}: over ``names``, whole powers 1-MAX_POWER (raises SchemaProblem).
    Shared with the diagnosis check (rsm.diagnose.schema), whose candidate terms have the same form."""
    if not isinstance(term, dict) or not term:
        raise SchemaProblem(f"{where} must map factor names to powers, e.g. {{\"{names[0]}\": 2}}")
    for factor, power in term.items():
        if factor not in names:
            raise SchemaProblem(f"{where} names {factor!r}, which is not a factor ({', '.join(names)})")
        if isinstance(power, bool) or not isinstance(power, int) or not 1 <= power <= MAX_POWER:
            raise SchemaProblem(f"{where}.{factor} must be a whole power 1-{MAX_POWER}, not {power!r}")


def _check_model(model: dict, names: list[str], where: str) -> None:
    terms = require(model, "terms", list, where)
    if len(terms) > MAX_TERMS:
        raise SchemaProblem(f"{where}.terms has {len(terms)} terms (at most {MAX_TERMS})")
    for i, term in enumerate(terms):
        check_term(term, names, f"{where}.terms[{i}]")
    p = len(terms) + 1
    coef = require(model, "coef_coded", list, where)
    if len(coef) != p:
        raise SchemaProblem(f"{where}.coef_coded has {len(coef)} numbers for {len(terms)} terms and the intercept")
    total = 0.0
    for i, c in enumerate(coef):
        total += abs(_number(c, f"{where}.coef_coded[{i}]"))
    if not math.isfinite(total) or total > 1e300:
        raise SchemaProblem(f"{where}.coef_coded is too large to evaluate in floating point")
    cov = require(model, "cov_coded", list, where)
    if len(cov) != p or not all(isinstance(row, list) and len(row) == p for row in cov):
        raise SchemaProblem(f"{where}.cov_coded must be a {p} x {p} list of lists")
    for i, row in enumerate(cov):
        for j, v in enumerate(row):
            if abs(_number(v, f"{where}.cov_coded[{i}][{j}]")) > 1e300:
                raise SchemaProblem(f"{where}.cov_coded[{i}][{j}] is too large to evaluate in floating point")
    for i in range(p):  # a covariance: variances >= 0, symmetric (to round-off)
        if cov[i][i] < 0:
            raise SchemaProblem(f"{where}.cov_coded[{i}][{i}] = {cov[i][i]:g} is a negative variance")
        for j in range(i):
            if abs(cov[i][j] - cov[j][i]) > 1e-9 * max(abs(cov[i][j]), abs(cov[j][i]), abs(cov[i][i]), abs(cov[j][j])):
                raise SchemaProblem(f"{where}.cov_coded is not symmetric ([{i}][{j}] differs from [{j}][{i}])")
    sigma = _number(model.get("sigma"), f"{where}.sigma")
    if sigma < 0 or sigma > 1e150:
        raise SchemaProblem(f"{where}.sigma = {sigma:g} must be between 0 and 1e150")
    df = model.get("df_resid")
    if isinstance(df, bool) or not isinstance(df, int) or not 0 <= df <= MAX_DF:
        raise SchemaProblem(f"{where}.df_resid must be a whole number 0-{MAX_DF:,}, not {brief(df)}")
    if "observed_range" in model:   # optional: fits written before it existed have none
        observed = model["observed_range"]
        if not isinstance(observed, list) or len(observed) != 2:
            raise SchemaProblem(f"{where}.observed_range must be a list [smallest, largest]")
        low, high = (_number(v, f"{where}.observed_range[{i}]") for i, v in enumerate(observed))
        if not low <= high:
            raise SchemaProblem(f"{where}.observed_range [{low:g}, {high:g}] must not decrease")


def factor_names(factors: list, where: str) -> list[str]:
    """The names of a JSON list of factors, [{"name": str, "low": number, "high": number}, ...] (raises
    SchemaProblem); shared with the diagnosis check (rsm.diagnose.schema), whose inputs.factors are the same."""
    if not factors:
        raise SchemaProblem(f"{where} is empty")
    names = []
    for i, f in enumerate(factors):
        names.append(require(f, "name", str, f"{where}[{i}]"))
        _number(f.get("low"), f"{where}[{i}].low")
        _number(f.get("high"), f"{where}[{i}].high")
    return names


def check_fit_document(data, name: str) -> None:
    """Raise a one-line RsmInputError unless ``data`` (a parsed fit JSON) is usable by load_models."""
    try:
        if not isinstance(data, dict):
            raise SchemaProblem(f"the file holds {kind_of(data)}, not an object")
        names = factor_names(require(data, "factors", list, "the file"), "factors")
        if "data_path" in data and data["data_path"] is not None and not isinstance(data["data_path"], str):
            raise SchemaProblem(f"data_path must be text, not {kind_of(data['data_path'])}")
        responses = require(data, "responses", dict, "the file")
        if not responses:
            raise SchemaProblem("responses is empty")
        for rname, r in responses.items():
            where = f"responses.{rname}"
            model = require(r, "model", dict, where) if isinstance(r, dict) else None
            if model is None:
                raise SchemaProblem(f"{where} must be an object, not {kind_of(r)}")
            _check_model(model, names, f"{where}.model")
    except SchemaProblem as exc:
        raise RsmInputError(f"{name} is not a fit written by 'rsm fit --json': {exc}") from None
    check_unique_columns(names, name, "factor name")
