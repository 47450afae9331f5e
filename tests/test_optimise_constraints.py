"""The constraint parser turns linear inequalities into a.x <= b, and refuses anything else
with a one-line message (it never evaluates the text as Python)."""
import numpy as np
import pytest

from rsm.errors import RsmInputError
from rsm.constraints import parse_constraint

NAMES = ["angle_deg", "pull_mm_s", "twist_rad_s"]


def one(text):
    (c,) = parse_constraint(text, NAMES)
    return c


def test_greater_or_equal_becomes_a_negated_less_or_equal():
    c = one("pull_mm_s + 3*twist_rad_s >= 0.5")
    assert c.coefs == (0.0, -1.0, -3.0) and c.rhs == -0.5


def test_terms_on_both_sides_are_collected():
    c = one("2*angle_deg - 10 <= pull_mm_s / 4 + 3")
    assert c.coefs == (2.0, -0.25, 0.0) and c.rhs == 13.0


def test_parentheses_unary_minus_and_exponent_numbers():
    c = one("-(angle_deg - 2e1) * 0.5 < -(twist_rad_s)")
    # -0.5 angle + 10 <= -twist  ->  -0.5 angle + twist <= -10
    assert c.coefs == (-0.5, 0.0, 1.0) and c.rhs == -10.0


def test_a_chain_gives_two_constraints():
    cs = parse_constraint("0.5 <= pull_mm_s + twist_rad_s <= 8", NAMES)
    assert [(c.coefs, c.rhs) for c in cs] == [((0.0, -1.0, -1.0), -0.5), ((0.0, 1.0, 1.0), 8.0)]


def test_slack_is_positive_where_the_constraint_holds():
    c = one("pull_mm_s + 3*twist_rad_s >= 0.5")
    assert np.allclose(c.slack([[0, 1, 0], [0, 0, 0]]), [0.5, -0.5])


@pytest.mark.parametrize("text, message", [
    ("angle_deg * pull_mm_s <= 3", "not linear"),
    ("1 / angle_deg <= 3", "not linear"),
    ("angle_deg / 0 <= 3", "division by zero"),
    ("speed <= 3", "unknown factor 'speed'"),
    ("angle_deg + 3", "needs a comparison"),
    ("angle_deg = 3", "not supported"),
    ("angle_deg <= ", "ends too early"),
    ("(angle_deg <= 3", "missing ')'"),
    ("__import__('os') <= 3", "unexpected character"),
    ("__import__ <= 3", "unknown factor '__import__'"),
    ("angle_deg; <= 3", "unexpected character ';'"),
    ("3 <= 4", "involves no factor"),
    ("", "is empty"),
])
def test_bad_constraints_fail_with_one_line(text, message):
    with pytest.raises(RsmInputError) as exc:
        parse_constraint(text, NAMES)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)
