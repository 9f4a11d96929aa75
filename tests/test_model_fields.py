"""The model-field and solver-setting tables: one source for files, forms and the CLI."""

import argparse
import os

import pytest

from quadruped_gui.errors import InputError
from quadruped_gui.model.fields import (FIELDS_BY_KEY, MODEL_FIELDS, model_from_dict, model_from_values, model_to_dict, model_values)
from quadruped_gui.files.scenario import write_json_atomic
from quadruped_gui.files.solver_settings import (SOLVER_SETTINGS, add_arguments, settings_from_arguments, validate_settings)
from quadruped_gui.srbd import Model
from quadruped_gui.trajopt import SolveOptions, solve_options


def test_every_field_round_trips_through_the_file_object():
    model = Model(mass=12.5, friction=0.6, body_size=(0.8, 0.4, 0.1), force_limit_factor=7.0)
    d = model_to_dict(model)
    assert d["body_size"] == [0.8, 0.4, 0.1] and d["force_limit_factor"] == 7.0
    assert model_from_dict(d) == model
    assert "force_limit_factor" not in model_to_dict(Model())  # only when not the default
    assert model_from_values(model_values(model)) == model
    assert {f.key for f in MODEL_FIELDS} == set(model_values(Model()))


@pytest.mark.parametrize("field", MODEL_FIELDS, ids=[f.key for f in MODEL_FIELDS])
def test_each_field_names_its_file_key_and_its_label(field):
    d = model_to_dict(Model())
    node = d
    for p in field.path[:-1]:
        node = node[p]
    node[field.path[-1]] = "x"
    with pytest.raises(InputError) as e:
        model_from_dict(d)
    assert str(e.value).startswith(field.file_key + ":")
    with pytest.raises(InputError) as e:
        field.parse("x")
    assert str(e.value).startswith(field.label + ":")


def test_bounds_and_display_rounding():
    mass = FIELDS_BY_KEY["mass"]
    with pytest.raises(InputError, match="mass: must be positive"):
        mass.parse("0")
    assert mass.parse(" 12,5 ") == 12.5
    assert mass.show(Model().mass) == "30.4214"  # shown rounded; the model keeps the full value
    with pytest.raises(InputError, match="model: inertia: must be positive definite"):
        model_from_dict({"inertia": {"xx": 1, "yy": 1, "zz": 1, "xy": 5, "xz": 0, "yz": 0}})


def test_solver_settings_one_rule_for_files_flags_and_options():
    assert [s.key for s in SOLVER_SETTINGS][:2] == ["hessian", "max_iter"]
    assert validate_settings({"max_iter": 0}) == {"max_iter": 0}
    for bad, words in (({"max_iter": -1}, "solver.max_iter"), ({"max_iter": 2.5}, "solver.max_iter"),
                       ({"hessian": "bfgs"}, "solver.hessian"), ({"speed": 1}, "solver.speed: unknown")):
        with pytest.raises(InputError, match=words):
            validate_settings(bad)
    p = argparse.ArgumentParser()
    add_arguments(p)
    args = p.parse_args(["--max-iter", "0"])
    assert settings_from_arguments(args, {"hessian": "limited-memory"}) == {"hessian": "limited-memory",
                                                                           "max_iter": 0}
    with pytest.raises(InputError, match="--max-iter"):
        settings_from_arguments(p.parse_args(["--max-iter", "-2"]))
    opts = solve_options({"max_iter": 0, "hessian": "limited-memory"}, objective="zero")
    assert isinstance(opts, SolveOptions) and opts.max_iter == 0 and opts.objective == "zero"
    with pytest.raises(InputError, match="solver.max_iter"):
        solve_options({"max_iter": -1})


def test_written_files_get_the_usual_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        p = tmp_path / "s.json"
        write_json_atomic(p, {"a": 1})
        assert (p.stat().st_mode & 0o777) == 0o644
        os.umask(0o077)
        write_json_atomic(p, {"a": 2})
        assert (p.stat().st_mode & 0o777) == 0o600
    finally:
        os.umask(old)
