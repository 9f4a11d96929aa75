"""The robot model's fields in one table: file key, label, unit, bounds (numpy only).

One row per number the user can set. The scenario file reader and writer
(``scenario.model_from_dict`` / ``model_to_dict``), the window's model form and the
validation all read this table, so a field is added here once. A file error names the
file key (``model.inertia.xy: expected a number``), the form names the label
(``Ixy: …``). Checks that involve several fields (the inertia must be positive definite)
stay in ``srbd.Model``.

A row's ``path`` is where the value lives in the scenario file's ``model`` object:
``("mass",)``, ``("inertia", "xy")``, ``("body_size", 0)`` (an index into a list);
``attr`` and ``index`` where it lives in ``srbd.Model`` (``inertia`` (0, 1), which
being symmetric also sets (1, 0)). A new field of the model is one row here (and the
``Model`` attribute it sets).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..errors import InputError
from ..srbd import Model


def number_from_text(label: str, text) -> float:
    """The number typed in an entry (comma or point as decimal mark), else ``InputError``
    naming ``label``."""
    s = str(text).strip().replace(",", ".") if text is not None else ""
    if not s:
        raise InputError(f"{label}: enter a number")
    try:
        return float(s)
    except ValueError:
        raise InputError(f"{label}: {text!r} is not a number") from None


def check_number(name: str, x: float, *, lo: float | None = None, hi: float | None = None,
                 positive: bool = False) -> float:
    """``x`` if finite and within the bounds (``lo``/``hi`` inclusive, ``positive`` > 0),
    else ``InputError`` naming ``name``."""
    if not math.isfinite(x):
        raise InputError(f"{name}: must be finite, got {x!r}")
    if positive and x <= 0.0:
        raise InputError(f"{name}: must be positive, got {x:g}")
    if lo is not None and x < lo:
        raise InputError(f"{name}: must be at least {lo:g}, got {x:g}")
    if hi is not None and x > hi:
        raise InputError(f"{name}: must be at most {hi:g}, got {x:g}")
    return x


@dataclass(frozen=True)
class ModelField:
    """One number of the model. ``lo``/``hi`` inclusive bounds, ``positive`` means > 0;
    ``digits`` is how many significant digits the form shows (the full value is kept)."""

    key: str
    path: tuple
    label: str
    unit: str
    attr: str = ""  # the srbd.Model attribute (default: the key)
    index: tuple = ()  # into a tuple attribute: (i,) or (i, j)
    positive: bool = False
    lo: float | None = None
    hi: float | None = None
    digits: int = 6
    omit_default: bool = False  # written to files only when it differs from the default

    @property
    def model_attr(self) -> str:
        return self.attr or self.key

    def get(self, model: Model) -> float:
        """This field's value in ``model``."""
        v = getattr(model, self.model_attr)
        for i in self.index:
            v = v[i]
        return float(v)

    @property
    def file_key(self) -> str:
        """The key as files spell it: ``model.inertia.xy``, ``model.body_size[0]``."""
        out = "model"
        for p in self.path:
            out += f"[{p}]" if isinstance(p, int) else f".{p}"
        return out

    def check(self, value, name: str | None = None) -> float:
        """``value`` as a float within this field's bounds, else ``InputError`` naming
        ``name`` (default: the label)."""
        name = self.label if name is None else name
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{name}: expected a number, got {value!r}")
        return check_number(name, float(value), lo=self.lo, hi=self.hi, positive=self.positive)

    def parse(self, text: str) -> float:
        """A value typed in the form (comma or point as decimal mark); errors name the label."""
        return self.check(number_from_text(self.label, text))

    def show(self, value: float) -> str:
        """The text the form shows (rounded to ``digits`` significant digits)."""
        return f"{float(value):.{self.digits}g}"


F = ModelField
MODEL_FIELDS: tuple[ModelField, ...] = (
    F("mass", ("mass",), "mass", "kg", positive=True),
    F("gravity", ("gravity",), "gravity", "m/s²", positive=True),
    F("ixx", ("inertia", "xx"), "Ixx", "kg·m²", "inertia", (0, 0)),
    F("iyy", ("inertia", "yy"), "Iyy", "kg·m²", "inertia", (1, 1)),
    F("izz", ("inertia", "zz"), "Izz", "kg·m²", "inertia", (2, 2)),
    F("ixy", ("inertia", "xy"), "Ixy", "kg·m²", "inertia", (0, 1)),
    F("ixz", ("inertia", "xz"), "Ixz", "kg·m²", "inertia", (0, 2)),
    F("iyz", ("inertia", "yz"), "Iyz", "kg·m²", "inertia", (1, 2)),
    F("lx", ("body_size", 0), "body length x", "m", "body_size", (0,), positive=True),
    F("ly", ("body_size", 1), "body width y", "m", "body_size", (1,), positive=True),
    F("lz", ("body_size", 2), "body height z", "m", "body_size", (2,), positive=True),
    F("lf_x", ("feet", "lf_xy", 0), "LF foot x", "m", "lf_xy", (0,)),
    F("lf_y", ("feet", "lf_xy", 1), "LF foot y", "m", "lf_xy", (1,)),
    F("leg_height", ("feet", "leg_height"), "leg height", "m", positive=True),
    F("lf_to_lh", ("feet", "lf_to_lh"), "LF→LH distance", "m", positive=True),
    F("lf_to_rf", ("feet", "lf_to_rf"), "LF→RF distance", "m", positive=True),
    F("friction", ("friction",), "friction μ", "", positive=True),
    F("force_limit_factor", ("force_limit_factor",), "force limit", "× m g", positive=True,
      omit_default=True),
    F("swing_height", ("swing_height",), "swing height", "m", lo=0.0, omit_default=True),
    F("swing_clearance", ("swing_clearance",), "swing clearance", "m", lo=0.0, omit_default=True),
    F("max_stance_slope_deg", ("max_stance_slope_deg",), "max stance slope", "°", positive=True, hi=89.0,
      omit_default=True),
)
del F
FIELDS_BY_KEY = {f.key: f for f in MODEL_FIELDS}


def model_values(model: Model) -> dict[str, float]:
    """Every field's value of ``model``, by key."""
    return {f.key: f.get(model) for f in MODEL_FIELDS}


def _nested_list(v):
    return [_nested_list(a) for a in v] if isinstance(v, (tuple, list)) else v


def _nested_tuple(v):
    return tuple(_nested_tuple(a) for a in v) if isinstance(v, list) else v


def model_from_values(values: dict[str, float]) -> Model:
    """A model from field values by key (missing keys take the default robot's values).
    Each value is checked against its row; ``Model`` then checks the whole (the inertia)."""
    base = Model()
    kw = {f.name: _nested_list(getattr(base, f.name)) for f in dataclasses.fields(Model)}
    for key, x in values.items():
        field = FIELDS_BY_KEY[key]
        x = field.check(x)
        attr, idx = field.model_attr, field.index
        if not idx:
            kw[attr] = x
        elif len(idx) == 1:
            kw[attr][idx[0]] = x
        else:
            i, j = idx
            kw[attr][i][j] = kw[attr][j][i] = x  # the inertia is symmetric
    kw = {k: _nested_tuple(v) for k, v in kw.items()}
    return Model(**kw)


def model_to_dict(model: Model) -> dict:
    """The scenario file's ``model`` object (nested as the rows' paths say)."""
    values = model_values(model)
    defaults = model_values(Model())
    out: dict = {}
    for f in MODEL_FIELDS:
        if f.omit_default and values[f.key] == defaults[f.key]:
            continue
        node = out
        for p, nxt in zip(f.path[:-1], f.path[1:]):
            if p not in node:
                node[p] = [] if isinstance(nxt, int) else {}
            node = node[p]
        last = f.path[-1]
        if isinstance(last, int):
            node.append(values[f.key])
        else:
            node[last] = values[f.key]
    return out


# Groups of the file's model object: a list must be complete; the inertia object must
# have all six entries; the feet keys may each be left out (defaults).
_LISTS = {("body_size",): 3, ("feet", "lf_xy"): 2}
_COMPLETE_OBJECTS = {("inertia",)}


def _key_of(path: tuple) -> str:
    out = "model"
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else f".{p}"
    return out


def model_from_dict(d) -> Model:
    """The model of a scenario file's ``model`` object; missing keys take the defaults.
    Errors name the file key."""
    if not isinstance(d, dict):
        raise InputError(f"model: expected an object, got {type(d).__name__}")
    values: dict[str, float] = {}
    for f in MODEL_FIELDS:
        node = d
        found = True
        for depth, p in enumerate(f.path):
            parent_path = f.path[:depth]
            if isinstance(p, int):
                n = _LISTS[parent_path]
                if not isinstance(node, (list, tuple)) or len(node) != n:
                    raise InputError(f"{_key_of(parent_path)}: expected a list of {n} numbers, got {node!r}")
                node = node[p]
                continue
            if depth > 0 and not isinstance(node, dict):
                raise InputError(f"{_key_of(parent_path)}: expected an object, got {type(node).__name__}")
            if p not in node:
                if parent_path in _COMPLETE_OBJECTS:
                    raise InputError(f"{_key_of(f.path[:depth + 1])}: missing")
                found = False
                break
            node = node[p]
        if found:
            values[f.key] = f.check(node, f.file_key)
    try:
        return model_from_values(values)
    except InputError as e:
        raise InputError(f"model: {e}") from None
