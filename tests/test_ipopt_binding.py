"""The ctypes IPOPT binding fails loudly: the library's functions, version and build are
checked before first use, and every solve says which binding it went through (nlp/ipopt_c.py)."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from builders import EXAMPLES, ROOT, make_scenario
from quadruped_gui.errors import InputError
from quadruped_gui.files.results import load_result, result_to_dict, save_result, validate_result
from quadruped_gui.nlp import ipopt_c
from quadruped_gui.trajopt import solve


@pytest.fixture
def fresh(monkeypatch):
    """ipopt_c looks its library up again, in the environment the test sets; and again after."""
    monkeypatch.delenv(ipopt_c.LIBRARY_VARIABLE, raising=False)
    monkeypatch.delenv(ipopt_c.CYIPOPT_VARIABLE, raising=False)
    ipopt_c.forget()
    yield monkeypatch
    monkeypatch.undo()
    ipopt_c.forget()


def small():
    return make_scenario(total_time=0.5, cycle_period=0.5, presets=["trot"], goal=(1.1, 1.0, 0.42))


def test_one_small_problem_solves_alike_through_both_bindings(fresh, tmp_path):
    a = solve(small())
    fresh.setenv(ipopt_c.CYIPOPT_VARIABLE, "1")
    b = solve(small())
    assert (a.ipopt_binding, a.ipopt_fallback) == ("ctypes", None)
    assert (b.ipopt_binding, b.ipopt_fallback) == ("cyipopt", "QUADRUPED_GUI_CYIPOPT is set")
    assert a.status == b.status == "optimal" and a.iterations == b.iterations
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    np.testing.assert_allclose(a.u, b.u, atol=1e-6)
    np.testing.assert_allclose(a.multipliers["lower"], b.multipliers["lower"], atol=1e-6)
    for r in (a, b):  # written and read back: the file says which binding
        path = tmp_path / f"{r.ipopt_binding}.result.json"
        save_result(path, small(), r)
        d = load_result(path)
        assert d["ipopt_binding"] == r.ipopt_binding and d.get("ipopt_fallback") == r.ipopt_fallback
    assert "ipopt_fallback" not in json.loads((tmp_path / "ctypes.result.json").read_text())


def test_a_result_without_the_binding_still_loads_and_a_wrong_one_is_refused(fresh):
    d = json.loads(json.dumps(result_to_dict(small(), solve(small()))))
    old = {k: v for k, v in d.items() if k not in ("ipopt_binding", "ipopt_fallback")}
    validate_result(old)
    with pytest.raises(InputError, match="ipopt_binding: expected one of ctypes, cyipopt, got 'fortran'"):
        validate_result({**d, "ipopt_binding": "fortran"})


# Fake libraries: C files exposing some of IPOPT's names, compiled here. ------------------

def _fake(tmp_path, name, symbols, version=None, extra=()):
    src = tmp_path / f"{name}.c"
    body = [f"int {s}(void) {{ return 0; }}" for s in (*symbols, *extra)]
    if version is not None:
        body.append("void GetIpoptVersion(int *a, int *b, int *c) { *a = %d; *b = %d; *c = %d; }" % version)
    src.write_text("\n".join(body) + "\n")
    lib = tmp_path / f"lib{name}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(lib), str(src)], check=True, capture_output=True)
    return lib


ALL = ipopt_c.SYMBOLS
GOOD_BUILD = ("_ZN5Ipopt9IpBlasDotEiPKdiS1_i",)
WITHOUT_SCALING = tuple(s for s in ALL if s != "SetIpoptProblemScaling")


@pytest.mark.parametrize("name, symbols, version, extra, why", [
    ("noscaling", WITHOUT_SCALING, (3, 14, 18), GOOD_BUILD, r"no SetIpoptProblemScaling\)"),
    ("old", ALL, (3, 13, 4), GOOD_BUILD, r"it is IPOPT 3\.13\.4, and the binding needs 3\.14 or newer"),
    ("unversioned", ALL, None, GOOD_BUILD, r"it is IPOPT older than 3\.14, and the binding needs 3\.14"),
    ("int64", ALL, (3, 14, 18), ("_ZN5Ipopt9IpBlasDotElPKdlS1_l",), r"built with 64-bit indices"),
    ("single", ALL, (3, 14, 18), ("_ZN5Ipopt9IpBlasDotEiPKfiS1_i",), r"built with single-precision numbers"),
])
def test_a_user_library_that_fails_a_check_is_refused_naming_the_variable(fresh, tmp_path, name, symbols,
                                                                          version, extra, why):
    lib = _fake(tmp_path, name, symbols, version, extra)
    fresh.setenv(ipopt_c.LIBRARY_VARIABLE, str(lib))
    with pytest.raises(InputError, match=f"^QUADRUPED_GUI_IPOPT_LIBRARY={lib}: .*{why}.*; unset it"):
        solve(small())
    assert not ipopt_c.available()


def test_a_library_that_passes_the_checks_is_accepted_with_its_version(tmp_path):
    import ctypes

    lib = _fake(tmp_path, "fine", ALL, (3, 14, 18), GOOD_BUILD)
    assert ipopt_c.check_loaded(ctypes.CDLL(str(lib)), str(lib)) is None
    assert ipopt_c.library_version(ctypes.CDLL(str(lib)))[0] == (3, 14, 18)
    # 3.14.0 to 3.14.17 have no GetIpoptVersion but 3.14's other C functions
    named = _fake(tmp_path, "named", ALL, None, GOOD_BUILD + ipopt_c.SINCE_3_14)
    renamed = tmp_path / "libipopt.so.3.14.11"
    named.rename(renamed)
    assert ipopt_c.library_version(ctypes.CDLL(str(renamed)), str(renamed)) == ((3, 14, 11), "3.14.11")
    assert ipopt_c.check_loaded(ctypes.CDLL(str(renamed)), str(renamed)) is None


def test_the_real_library_passes_the_checks():
    import ctypes

    path = ipopt_c.library_path()
    assert ipopt_c.available(), ipopt_c.fallback_reason()
    assert ipopt_c.check_loaded(ctypes.CDLL(path), path) is None
    assert ipopt_c.describe().startswith("IPOPT 3.14")


def test_the_wheels_library_failing_a_check_falls_back_to_cyipopt_and_says_why(fresh, tmp_path):
    lib = _fake(tmp_path, "wheel", WITHOUT_SCALING, (3, 14, 18), GOOD_BUILD)
    fresh.setattr(ipopt_c, "library_path", lambda: str(lib))
    r = solve(small())
    assert r.status == "optimal" and r.ipopt_binding == "cyipopt"
    assert r.ipopt_fallback == f"{lib}: it is not IPOPT's C library as the binding needs it (no SetIpoptProblemScaling)"
    assert result_to_dict(small(), r)["ipopt_fallback"] == r.ipopt_fallback


def test_cli_refuses_a_user_library_without_the_scaling_function_and_says_the_binding(tmp_path):
    lib = _fake(tmp_path, "noscaling", WITHOUT_SCALING, (3, 14, 18), GOOD_BUILD)
    env = {**os.environ, ipopt_c.LIBRARY_VARIABLE: str(lib)}
    p = subprocess.run([sys.executable, "-m", "quadruped_gui", "solve", str(EXAMPLES / "jump.json"), "--quiet"],
                       capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)
    assert p.returncode == 2, p.stdout + p.stderr
    assert f"QUADRUPED_GUI_IPOPT_LIBRARY={lib}: " in p.stderr and "SetIpoptProblemScaling" in p.stderr
    assert "Traceback" not in p.stderr


def test_solve_summary_says_which_binding(fresh, tmp_path, capsys):
    from quadruped_gui.cli import main

    path = tmp_path / "small.json"
    path.write_text(json.dumps(small().to_dict()))
    assert main(["solve", str(path), "--quiet"]) == 0
    assert " s through ctypes; largest violation" in capsys.readouterr().out.splitlines()[-1]
    fresh.setenv(ipopt_c.CYIPOPT_VARIABLE, "1")
    assert main(["solve", str(path), "--quiet"]) == 0
    last = capsys.readouterr().out.splitlines()[-1]
    assert " s through cyipopt (QUADRUPED_GUI_CYIPOPT is set); largest violation" in last
