"""Engines declare their options; the front doors reject the rest."""

from __future__ import annotations

import pytest
from conftest import EXAMPLES

from gravitas_smt.api import ENGINES, check, load_model
from gravitas_smt.errors import InputError, OptionError, UnknownOptionError
from gravitas_smt.options import check_options, declared_options


def test_declared_options_are_the_keyword_only_parameters():
    def engine(mission, level, *, timeout=None, seed=0):
        return None

    def anything(mission, level, **options):
        return None

    assert declared_options(engine) == ("timeout", "seed")
    assert declared_options(anything) is None
    check_options("x", anything, {"whatever": 1})
    check_options("x", engine, {"seed": 1})
    with pytest.raises(UnknownOptionError, match="'x' has no options 'a', 'b'; its options: timeout, seed"):
        check_options("'x'", engine, {"a": 1, "seed": 2, "b": 3})


def test_option_error_is_an_input_error_and_a_value_error():
    err = UnknownOptionError("engine 'e'", ["k"], [])
    assert isinstance(err, OptionError) and isinstance(err, InputError) and isinstance(err, ValueError)
    assert str(err) == "engine 'e' has no option 'k'; it takes none" and err.unknown == ("k",)


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_check_rejects_an_undeclared_option(engine):
    model = load_model(EXAMPLES / "csp" / "dining.csp")
    with pytest.raises(OptionError, match="no option 'max_sates'"):
        check(model, 0, engine=engine, max_sates=10)


def test_check_passes_declared_options_on():
    model = load_model(EXAMPLES / "csp" / "dining.csp")
    r = check(model, 0, engine="explicit", max_states=5, search="dfs")
    assert r.verdict.value == "INCONCLUSIVE" and "5" in r.reason


@pytest.mark.parametrize("bad", [-1, 0, 2.5, True, "10"])
def test_state_limits_that_are_no_positive_integer_are_refused_by_every_front_door(bad):
    from gravitas_smt.api import parse_model
    from gravitas_smt.mission.generate import generate_mission
    from gravitas_smt.planning import plan

    with pytest.raises(OptionError, match="max_states must be a positive integer"):
        plan(generate_mission(2, seed=1), 1, engine="explicit", max_states=bad)
    model = parse_model("var x = 0; P = a{x = x + 1} -> Skip; #assert P reaches x == 1;")
    with pytest.raises(OptionError, match="max_states must be a positive integer"):
        check(model, 0, max_states=bad)


def test_level_true_is_not_level_one():
    from gravitas_smt.mission.generate import generate_mission
    from gravitas_smt.planning import plan

    with pytest.raises(OptionError, match="level must be 1 or 2, got True"):
        plan(generate_mission(2, seed=1), True)
