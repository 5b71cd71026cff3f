"""Command-line values (``baselines.registry.yaml_value``, ``parse_assignments``)."""

import pytest

from baselines.registry import parse_assignments, yaml_value
from train.common import parse_env_kwargs


@pytest.mark.parametrize("raw, value", [("5e-2", 0.05), ("1e6", 1e6), ("2.5E3", 2500.0), ("-3e+2", -300.0),
                                        (".5e1", 5.0), ("1.0e-3", 1e-3), ("5", 5), ("5.0", 5.0),
                                        (".inf", float("inf")), ("[1e-3, 2]", [1e-3, 2]),
                                        ("{a: 3e2}", {"a": 300.0}), ("true", True)])
def test_exponent_floats_are_numbers(raw, value):
    got = yaml_value(raw)
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("raw", ["e5", "1e", "abc", "inf", "1e5x"])
def test_words_stay_strings(raw):
    assert yaml_value(raw) == raw


def test_both_parsers_read_exponents():
    assert parse_assignments(["dt=5e-2", "x=1"], "kwarg") == {"dt": 0.05, "x": 1}
    assert parse_env_kwargs(["dt=5e-2"]) == {"dt": 0.05}
