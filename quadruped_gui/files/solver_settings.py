"""The solver settings a user chooses, in one table (no numpy, no tkinter).

A scenario file's optional ``solver`` object, the ``solve`` command's flags and the
window's solve panel are all built from ``SOLVER_SETTINGS`` and checked by the same
rules: a new setting is one row here (``SolveOptions`` in trajopt must accept a keyword
of the same name). ``trajopt.solve_options(settings)`` turns settings into options.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

from ..errors import InputError

HESSIANS = ("exact", "limited-memory")
TRANSCRIPTIONS = ("euler", "accurate")  # how the dynamics are discretised (see nlp/accurate.py)
#: IPOPT's linear solvers: MUMPS (built in, the default); HSL's MA27/MA57/MA77/MA86/MA97
#: and Pardiso (loaded at run time from a library the user installs); SPRAL (only in
#: IPOPT builds that include it).  ``trajopt.linear_solver_available`` tells which work.
LINEAR_SOLVERS = ("mumps", "ma27", "ma57", "ma77", "ma86", "ma97", "pardiso", "spral")


@dataclass(frozen=True)
class Setting:
    """One setting. ``choices`` for a fixed list of words, a switch (true or false) when
    the default is a bool, else a whole number in ``[lo, hi]``. ``flag`` is its
    command-line option (a switch also has ``--no-…``)."""

    key: str
    label: str
    default: object
    help: str
    choices: tuple | None = None
    lo: int | None = None
    hi: int | None = None

    @property
    def flag(self) -> str:
        return "--" + self.key.replace("_", "-")

    @property
    def is_switch(self) -> bool:
        return isinstance(self.default, bool)

    def check(self, value, name: str):
        """``value`` if it is allowed, else ``InputError`` naming ``name``."""
        if self.choices is not None:
            if value not in self.choices:
                raise InputError(f"{name}: expected one of {', '.join(self.choices)}, got {value!r}")
            return value
        if self.is_switch:
            if not isinstance(value, bool):
                raise InputError(f"{name}: expected true or false, got {value!r}")
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{name}: expected a whole number{self._range()}, got {value!r}")
        if (self.lo is not None and value < self.lo) or (self.hi is not None and value > self.hi):
            raise InputError(f"{name}: expected a whole number{self._range()}, got {value!r}")
        return value

    def _range(self) -> str:
        if self.lo is not None and self.hi is not None:
            return f" from {self.lo} to {self.hi}"
        if self.lo is not None:
            return f" ≥ {self.lo}"
        return ""

    def parse(self, text: str, name: str | None = None):
        """A value from typed text (form entry, command-line flag); errors name ``name``
        (default: the label)."""
        name = self.label if name is None else name
        if self.is_switch and isinstance(text, bool):
            return text
        s = str(text).strip()
        if self.is_switch:
            words = {"true": True, "yes": True, "on": True, "1": True,
                     "false": False, "no": False, "off": False, "0": False}
            if s.lower() not in words:
                raise InputError(f"{name}: expected true or false, got {text!r}")
            return words[s.lower()]
        if self.choices is not None:
            return self.check(s, name)
        try:
            value = int(s)
        except ValueError:
            try:
                f = float(s.replace(",", "."))
            except ValueError:
                raise InputError(f"{name}: expected a whole number{self._range()}, got {text!r}") from None
            if not f.is_integer():
                raise InputError(f"{name}: expected a whole number{self._range()}, got {text!r}") from None
            value = int(f)
        return self.check(value, name)


SOLVER_SETTINGS: tuple[Setting, ...] = (
    Setting("hessian", "Hessian", "exact", "exact or limited-memory", choices=HESSIANS),
    Setting("max_iter", "max iterations", 500, "IPOPT iteration limit (0 evaluates the initial guess only)",
            lo=0, hi=100000),
    Setting("transcription", "transcription", "euler",
            "dynamics scheme: euler (the seed's) or accurate (exact translation, Hermite–Simpson rotation)",
            choices=TRANSCRIPTIONS),
    Setting("linear_solver", "linear solver", "mumps",
            "IPOPT's linear solver: mumps (built in) or one the user installed (HSL ma27/ma57/…, spral)",
            choices=LINEAR_SOLVERS),
    Setting("joint_limits", "joint limits", False,
            "keep every joint in its range and every motor within its torque limit (a robot with legs)"),
)
SETTINGS_BY_KEY = {s.key: s for s in SOLVER_SETTINGS}


def default_settings() -> dict:
    return {s.key: s.default for s in SOLVER_SETTINGS}


def validate_settings(d, where: str = "solver") -> dict:
    """A file's ``solver`` object checked against the table (unknown keys refused);
    returns only the keys given. Errors name ``solver.<key>``."""
    if not isinstance(d, dict):
        raise InputError(f"{where}: expected an object, got {type(d).__name__}")
    out = {}
    for key, value in d.items():
        setting = SETTINGS_BY_KEY.get(key)
        if setting is None:
            raise InputError(f"{where}.{key}: unknown setting; expected one of "
                             f"{', '.join(SETTINGS_BY_KEY)}")
        out[key] = setting.check(value, f"{where}.{key}")
    return out


def full_settings(d: dict | None) -> dict:
    """Every setting: the defaults, updated by ``d`` (already validated)."""
    out = default_settings()
    out.update(d or {})
    return out


def add_arguments(parser) -> None:
    """One command-line flag per setting (default None: the file's value, else the default)."""
    for s in SOLVER_SETTINGS:
        if s.is_switch:
            parser.add_argument(s.flag, dest=s.key, default=None, action=argparse.BooleanOptionalAction,
                                help=f"{s.help} (default: the file's solver.{s.key}, else "
                                     f"{'on' if s.default else 'off'})")
            continue
        kw = {"choices": s.choices} if s.choices is not None else {"metavar": "N"}
        parser.add_argument(s.flag, dest=s.key, default=None, **kw,
                            help=f"{s.help} (default: the file's solver.{s.key}, else {s.default})")


def settings_from_arguments(args, base: dict | None = None) -> dict:
    """``base`` (a file's settings) with the flags that were given; errors name the flag."""
    out = dict(base or {})
    for s in SOLVER_SETTINGS:
        value = getattr(args, s.key, None)
        if value is not None:
            out[s.key] = s.parse(value, s.flag)
    return out
