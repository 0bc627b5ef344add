"""Launch scenarios: the schema, its units and ranges, YAML loading and validation.

A scenario is a nested mapping (YAML under ``configs/scenarios/``) merged onto
:data:`DEFAULTS`, then validated field by field: every leaf has a type, a unit
and an allowed range, and a wrong, missing or out-of-range value raises
:class:`ScenarioError` naming the dotted field and what is allowed.

>>> s = load_scenario("seed")
>>> s.laser.power_W
50000000000.0
>>> s2 = load_scenario("seed", overrides={"laser.power_W": 1e10})
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mdep_env.config_dir import config_dir
from mdep_env.core.constants import C_M_S
from mdep_env.core.errors import ScenarioError, short_repr  # part of this module's API too (re-exported)
from mdep_env.scenario.env_section import env_options, has_absorptance, randomization
from mdep_env.scenario.thermal_section import thermal_config
from mdep_env.yaml_input import MAX_VALUE_CHARS, YAMLInputError, is_small, key_lines, load_yaml_file, load_yaml_text

CONFIG_DIR = config_dir()
SCENARIO_DIR = CONFIG_DIR / "scenarios"


@dataclass(frozen=True)
class Field:
    """Schema of one scenario leaf: type, unit, allowed range or choices, doc."""

    kind: type | tuple[type, ...]
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[Any, ...] | None = None
    doc: str = ""

    def allowed(self) -> str:
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        lo = "-inf" if self.lo is None else repr(self.lo)
        hi = "inf" if self.hi is None else repr(self.hi)
        lb = "(" if (self.lo_open or self.lo is None) else "["
        rb = ")" if (self.hi_open or self.hi is None) else "]"
        return f"{lb}{lo}, {hi}{rb}" + (f" {self.unit}" if self.unit else "")


def _num(unit: str, lo=None, hi=None, lo_open=False, hi_open=False, doc="") -> Field:
    return Field(float, unit, lo, hi, lo_open, hi_open, None, doc)


def _count(lo: int, hi: int, doc: str = "") -> Field:
    return Field(int, "", lo, hi, doc=doc)


def _choice(*choices: Any, doc: str = "") -> Field:
    return Field(str, "", choices=choices, doc=doc)


SCHEMA: dict[str, dict[str, Field]] = {
    "sail": {
        "mass_kg": _num("kg", 0.0, 1e3, lo_open=True, doc="sail mass m_S"),
        "areal_density_kg_m2": _num("kg/m^2", 0.0, 1.0, lo_open=True, doc="surface density sigma"),
        "payload_ratio": _num("", 0.0, 1e3, doc="payload-to-sail mass ratio eta"),
        "mirror": Field(str, doc="sail mirror: 'perfect', 'band', 'constant', or a design name (M_S1, ...)"),
        "reflectance": _num("", 0.0, 1.0, doc="R for 'constant'/'band' mirrors (in band)"),
        "absorptance": _num("", 0.0, 1.0, doc="A for 'constant'/'band' mirrors (in band)"),
        "band_lo_ratio": _num("", 0.0, 10.0, doc="band mirror: lower edge, sail-frame omega / omega_L"),
        "band_hi_ratio": _num("", 0.0, 10.0, lo_open=True, doc="band mirror: upper edge, omega / omega_L"),
    },
    "laser": {
        "power_W": _num("W", 0.0, 1e16, lo_open=True, doc="maximum array power P0"),
        "wavelength_m": _num("m", 1e-8, 1e-3, doc="laser wavelength lambda_0"),
        "array_diameter_m": _num("m", 0.0, 1e8, lo_open=True, doc="array and M_DE diameter d_DE"),
        "truncation_phi": _num("", 0.0, 100.0, lo_open=True, doc="emitter truncation phi: W = d/(2 phi)"),
    },
    "ground_mirror": {
        "mirror": Field(str, doc="'highpass', 'none' (single reflection, DEP), 'constant', or a design (M_DE)"),
        "cutoff_ratio": _num("", 0.0, 10.0, doc="cut-off omega_c / omega_L (high-pass) at launch"),
        "fill_factor": _num("", 0.0, 1.0, doc="aperture fill factor b: R_DE = b r_DE"),
        "reflectance": _num("", 0.0, 1.0, doc="r_DE for the 'constant' ground mirror"),
    },
    "launch": {
        "q0_m": _num("m", 0.0, 1e16, lo_open=True, doc="initial sail distance q0"),
        "t_final_s": _num("s", 0.0, 1e9, lo_open=True, doc="launch duration t_F (sail time)"),
        "power_fraction": _num("", 0.0, 1.0, doc="initial laser power as a fraction of P0"),
        "focus_ratio": _num("", 0.0, 1e6, lo_open=True, doc="focus distance z_f / q (gaussian_focus)"),
    },
    "model": {
        "convention": _choice("einstein", "seed", doc="power law of a receding mirror: D^2 or D"),
        "delay": _choice("exact", "approx", doc="round-trip delay: exact or 2q/(c+q')"),
        "diffraction": _choice(
            "none", "gaussian", "gaussian_focus", "kulkarni", doc="capture fractions F_up, F_down"
        ),
        "recursion_doppler": Field(bool, doc="apply the Doppler shift in the component recursion"),
    },
    "solver": {
        "rtol": _num("", 1e-14, 1e-2, doc="relative local error tolerance"),
        "power_tol": _num("", 0.0, 1e-2, doc="components below power_tol * P0 are dropped (booked)"),
        "max_step_s": _num("s", 0.0, 1e9, lo_open=True, doc="largest step in ground time"),
        "max_work": _num("", 1.0, 1e15, doc="refuse a run whose estimated work (steps x live components) exceeds this"),
        "max_memory_MB": _num("MB", 1.0, 1e7, doc="refuse a run whose estimated solver memory exceeds this"),
        "merge_after": _count(0, 100_000, doc="components beyond this many are lumped into one tail where the "
                              "mirrors cannot tell them apart (within rtol; docs/solver.md); 0 (default): never"),
    },
}

DEFAULTS: dict[str, dict[str, Any]] = {
    "sail": {
        "mass_kg": 0.01,
        "areal_density_kg_m2": 3.0e-3,
        "payload_ratio": 0.0,
        "mirror": "perfect",
        "reflectance": 1.0,
        "absorptance": 0.0,
        "band_lo_ratio": 0.5,
        "band_hi_ratio": 1.0,
    },
    "laser": {
        "power_W": 5.0e10,
        "wavelength_m": 1.064e-6,
        "array_diameter_m": 3.0e4,
        "truncation_phi": 2.0,
    },
    "ground_mirror": {"mirror": "highpass", "cutoff_ratio": 0.5, "fill_factor": 0.9, "reflectance": 1.0},
    "launch": {"q0_m": 3.5e7, "t_final_s": 500.0, "power_fraction": 1.0, "focus_ratio": 1.0},
    "model": {"convention": "einstein", "delay": "exact", "diffraction": "gaussian", "recursion_doppler": True},
    "solver": {"rtol": 1e-10, "power_tol": 1e-12, "max_step_s": 1e9, "max_work": 2e7, "max_memory_MB": 1000.0,
               "merge_after": 0},
}


@dataclass(frozen=True)
class Section:
    """A validated scenario section: attribute access to its fields."""

    _values: dict[str, Any]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):  # pickling and copying look up dunders before __init__ ran
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(name) from None

    def as_dict(self) -> dict[str, Any]:
        return dict(self._values)


@dataclass(frozen=True)
class Scenario:
    """A validated launch scenario (SI units; see :data:`SCHEMA` for every field)."""

    name: str
    sail: Section
    laser: Section
    ground_mirror: Section
    launch: Section
    model: Section
    solver: Section
    extra: dict[str, Any] = field(default_factory=dict)

    # Derived quantities -------------------------------------------------
    @property
    def total_mass_kg(self) -> float:
        """M = m_S (1 + eta), kg."""
        return self.sail.mass_kg * (1.0 + self.sail.payload_ratio)

    @property
    def sail_diameter_m(self) -> float:
        """d_S = 2 sqrt(m_S / (sigma pi)), m."""
        return 2.0 * math.sqrt(self.sail.mass_kg / (self.sail.areal_density_kg_m2 * math.pi))

    @property
    def omega_L_rad_s(self) -> float:
        """Laser angular frequency 2 pi c / lambda_0, rad/s."""
        return 2.0 * math.pi * C_M_S / self.laser.wavelength_m

    @property
    def t_rel_s(self) -> float:
        """t_rel = M c^2 / P0, s."""
        return self.total_mass_kg * C_M_S**2 / self.laser.power_W

    @property
    def l_rel_m(self) -> float:
        """l_rel = M c^3 / P0, m."""
        return self.t_rel_s * C_M_S

    @property
    def k(self) -> int:
        """Power exponent of one reflection: 2 ('einstein') or 1 ('seed')."""
        return 2 if self.model.convention == "einstein" else 1

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (JSON/YAML serialisable) that reloads to the same scenario."""
        out: dict[str, Any] = {"name": self.name}
        for sec in SCHEMA:
            out[sec] = getattr(self, sec).as_dict()
        out.update(copy.deepcopy(self.extra))
        return out

    def replace(self, overrides: Mapping[str, Any]) -> Scenario:
        """A new validated scenario with dotted-key overrides applied.

        The extra sections, valid already, are validated again only when an override
        touches them or a field they depend on (:data:`_EXTRA_DEPENDS_ON`): a randomised
        env replaces its scenario at every reset.
        """
        keys = {k for k in overrides if isinstance(k, str)} if isinstance(overrides, Mapping) else set()
        stale = {k.split(".", 1)[0] for k in keys} | ({"*"} if keys & _EXTRA_DEPENDS_ON else set())
        return build_scenario(self.to_dict(), overrides=overrides, _valid_extra=frozenset(
            () if "*" in stale else set(self.extra) - stale))


def _validate_leaf(path: str, spec: Field, value: Any) -> Any:
    if spec.kind is bool:
        if isinstance(value, bool):
            return value
        raise ScenarioError(f"{path} = {short_repr(value)} must be a boolean (true/false)")
    if spec.kind is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{path} = {short_repr(value)} must be a string" + (
                f"; allowed {spec.allowed()}" if spec.choices else ""))
        if spec.choices is not None and value not in spec.choices:
            raise ScenarioError(f"{path} = {short_repr(value)} is not allowed; allowed {spec.allowed()}")
        if len(value) > _MAX_NAME_CHARS:
            raise ScenarioError(f"{path} = {short_repr(value)} is too long; allowed at most {_MAX_NAME_CHARS} characters")
        return value
    if isinstance(value, str):
        # YAML 1.1 reads 5.0e10 (no sign in the exponent) as a string
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{path} = {short_repr(value)} must be a number; allowed {spec.allowed()}")
    try:
        x = float(value)
    except OverflowError:  # an int beyond the float range
        x = math.inf
    bad = not math.isfinite(x)
    if spec.lo is not None:
        bad |= x < spec.lo or (spec.lo_open and x == spec.lo)
    if spec.hi is not None:
        bad |= x > spec.hi or (spec.hi_open and x == spec.hi)
    if bad:
        raise ScenarioError(f"{path} = {short_repr(value)} is out of range; allowed {spec.allowed()}")
    if spec.kind is int:
        if x != math.floor(x):
            raise ScenarioError(f"{path} = {short_repr(value)} must be a whole number; allowed {spec.allowed()}")
        return int(x)
    return x


EXTRA_SECTIONS: dict[str, Callable[[Scenario], Any]] = {
    "thermal": lambda s: thermal_config(s.extra.get("thermal")),
    "env": lambda s: env_options(s.extra.get("env"), {}, s.launch.t_final_s),
    "randomization": lambda s: randomization(s.extra.get("randomization"), has_absorptance(s.extra, s.sail.mirror)),
}
"""Sections beside :data:`SCHEMA`, each with the check of its types and ranges (called with the built
:class:`Scenario`; :mod:`mdep_env.scenario.env_section`, :mod:`mdep_env.scenario.thermal_section`).
What needs the physics (a randomisation's draws against the solver budget) is checked by the env's
loader, :func:`mdep_env.envs.config.load_env_scenario`."""

_EXTRA_DEPENDS_ON = frozenset({"launch.t_final_s", "sail.mirror"})
"""Schema fields the extra sections' validators read (env.control_interval_s <= t_F; an absorptance
randomisation needs a sail with an absorptance)."""

_MAX_NAME_CHARS = 4096  # longest string value (a name or a path)
_MAX_EXTRA_ITEMS = 1000  # most values in one env/thermal/randomization field, nested ones counted

# fields that a mirror or diffraction model does not read: (field, model field, models that read it)
_USED_ONLY_BY: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("sail.reflectance", "sail.mirror", ("constant", "band")),
    ("sail.absorptance", "sail.mirror", ("constant", "band")),
    ("sail.band_lo_ratio", "sail.mirror", ("band",)),
    ("sail.band_hi_ratio", "sail.mirror", ("band",)),
    ("ground_mirror.reflectance", "ground_mirror.mirror", ("constant",)),
    ("launch.focus_ratio", "model.diffraction", ("gaussian_focus",)),
)
# sail fields replaced by a thermal model that supplies the sail's optics (thermal.model 'band')
_SAIL_OPTICS = ("sail.mirror", "sail.reflectance", "sail.absorptance", "sail.band_lo_ratio", "sail.band_hi_ratio")


def _known_sections() -> str:
    return ", ".join([*SCHEMA, *EXTRA_SECTIONS, "name"])


def _split_key(key: Any) -> tuple[str, str]:
    """Check a dotted key ``section.field``; return (section, field)."""
    if not isinstance(key, str):
        raise ScenarioError(f"scenario key {short_repr(key)} must be a dotted string such as 'laser.power_W'")
    parts = key.split(".")
    if len(parts) == 1 and (key in SCHEMA or key in EXTRA_SECTIONS):
        raise ScenarioError(f"override key {short_repr(key)} needs a field, e.g. '{key}.<field>'")
    if len(parts) == 2 and parts[0] in EXTRA_SECTIONS and parts[1]:
        return parts[0], parts[1]
    if len(parts) != 2 or parts[0] not in SCHEMA or parts[1] not in SCHEMA[parts[0]]:
        if len(parts) >= 1 and parts[0] in SCHEMA:
            known = ", ".join(f"{parts[0]}.{k}" for k in SCHEMA[parts[0]])
        else:
            known = "the fields of the sections " + _known_sections()
        raise ScenarioError(f"unknown scenario key {short_repr(key)}; known: {known}")
    return parts[0], parts[1]


def _check_extra_value(path: str, value: Any) -> None:
    """Bound a value of an extra section before its validator (and its error messages) sees it."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 1023:
        raise ScenarioError(f"{path} = {short_repr(value)} is out of range; allowed a number within the float range")
    if path.startswith("thermal.") and not isinstance(value, (str, int, float, type(None))):
        raise ScenarioError(f"{path} = {short_repr(value)} must be a number or a name (see docs/thermal.md)")
    if not is_small(value, _MAX_EXTRA_ITEMS):
        raise ScenarioError(f"{path} holds more than {_MAX_EXTRA_ITEMS} values; allowed a number, a string "
                            "or a short list")
    if isinstance(value, str) and len(value) > _MAX_NAME_CHARS:
        raise ScenarioError(f"{path} = {short_repr(value)} is too long; allowed at most {_MAX_NAME_CHARS} characters")


def build_scenario(
    data: Mapping[str, Any],
    overrides: Mapping[str, Any] | None = None,
    name: str | None = None,
    *,
    _valid_extra: frozenset[str] = frozenset(),
) -> Scenario:
    """Merge ``data`` (and dotted ``overrides``) onto :data:`DEFAULTS` and validate.

    ``overrides`` may set any field of :data:`SCHEMA` and of the sections of
    :data:`EXTRA_SECTIONS` (``thermal.limit_K``, ``env.spectrum_bins``...).

    Raises
    ------
    ScenarioError
        For an unknown section or key, a wrong type, a value out of range, or a
        field that has no effect in the chosen model (a sail reflectance with a
        perfect sail...), with a one-line message naming the field.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f"a scenario must be a mapping of sections, got {type(data).__name__}; "
                            f"sections: {_known_sections()}")
    tree = {sec: dict(vals) for sec, vals in DEFAULTS.items()}  # the defaults are scalars
    extra: dict[str, Any] = {}
    given: set[str] = set()
    for sec, body in data.items():
        if sec == "name":
            continue
        if sec in EXTRA_SECTIONS:
            if body is not None and not isinstance(body, Mapping):
                raise ScenarioError(f"section {sec!r} must be a mapping, got {type(body).__name__}")
            for key, value in (body or {}).items():
                if not isinstance(key, str):
                    raise ScenarioError(f"section {sec!r} has a key {short_repr(key)} that is not a string")
                _check_extra_value(f"{sec}.{key}", value)
            extra[sec] = copy.deepcopy(body)
            continue
        if sec not in SCHEMA:
            raise ScenarioError(f"unknown scenario section {short_repr(sec)}; known: {_known_sections()}")
        if not isinstance(body, Mapping):
            raise ScenarioError(f"section {sec!r} must be a mapping, got {type(body).__name__}")
        fields = SCHEMA[sec]
        for key, value in body.items():
            if not (isinstance(key, str) and key in fields):
                _split_key(f"{sec}.{key}" if isinstance(key, str) else key)  # raises, naming what is known
            tree[sec][key] = value
            given.add(f"{sec}.{key}")
    if overrides is not None and not isinstance(overrides, Mapping):
        raise ScenarioError(f"overrides must be a mapping of dotted keys, got {type(overrides).__name__}")
    overridden: set[str] = set()
    for key, value in (overrides or {}).items():
        sec, fld = _split_key(key)
        if sec in EXTRA_SECTIONS:
            _check_extra_value(key, value)
            body = extra.get(sec)
            extra[sec] = {**(body or {}), fld: copy.deepcopy(value)}
        else:
            tree[sec][fld] = value
            given.add(key)
            overridden.add(key)
    sections = {}
    for sec, fields in SCHEMA.items():
        vals = {}
        for key, spec in fields.items():
            vals[key] = _validate_leaf(f"{sec}.{key}", spec, tree[sec][key])
        sections[sec] = Section(vals)
    if name is None:
        name = data.get("name", "custom")
    if not isinstance(name, str) or len(name) > 200:
        raise ScenarioError(f"name = {short_repr(name)} must be a string of at most 200 characters")
    s = Scenario(name=name, extra=extra, **sections)
    _cross_checks(s)
    _check_inert(s, given, overridden)
    for sec, validate in EXTRA_SECTIONS.items():
        if sec in extra and sec not in _valid_extra:
            validate(s)
    return s


def _value(s: Scenario, path: str) -> Any:
    sec, key = path.split(".")
    return getattr(getattr(s, sec), key)


def _check_inert(s: Scenario, given: set[str], overridden: set[str]) -> None:
    """Refuse a field set to a non-default value that the chosen model never reads."""
    for path, model, users in _USED_ONLY_BY:
        sec, key = path.split(".")
        if path in given and _value(s, model) not in users and _value(s, path) != DEFAULTS[sec][key]:
            raise ScenarioError(
                f"{path} = {short_repr(_value(s, path))} has no effect with {model} = {_value(s, model)!r}; "
                f"allowed only with {model} " + " or ".join(repr(u) for u in users)
            )
    gm = s.ground_mirror.mirror
    for path, idle in (("ground_mirror.fill_factor", ("none",)), ("ground_mirror.cutoff_ratio", ("none", "constant"))):
        sec, key = path.split(".")
        if path in given and gm in idle and _value(s, path) != DEFAULTS[sec][key]:
            raise ScenarioError(
                f"{path} = {short_repr(_value(s, path))} has no effect with ground_mirror.mirror = {gm!r}; "
                f"allowed only with a ground mirror other than " + " or ".join(repr(u) for u in idle)
            )
    if "thermal" in s.extra and ((s.extra.get("thermal") or {}).get("model", "band") == "band"):
        hit = sorted(overridden & set(_SAIL_OPTICS))
        if hit:
            raise ScenarioError(
                f"{hit[0]} has no effect with thermal.model = 'band' (the band model supplies the sail's "
                "optics); allowed: thermal.variant, thermal.absorptance_in_band, thermal.emissivity_ir"
            )


def _cross_checks(s: Scenario) -> None:
    sm = s.sail.mirror
    if sm not in ("perfect", "band", "constant") and not _is_design(sm):
        raise ScenarioError(
            f"sail.mirror = {short_repr(sm)} is not allowed; allowed 'perfect', 'band', 'constant', "
            "or a mirror design under configs/mirrors/ (e.g. 'M_S1') or a path to one"
        )
    gm = s.ground_mirror.mirror
    if gm not in ("highpass", "none", "constant") and not _is_design(gm):
        raise ScenarioError(
            f"ground_mirror.mirror = {short_repr(gm)} is not allowed; allowed 'highpass', 'none', 'constant', "
            "or a mirror design under configs/mirrors/ (e.g. 'M_DE')"
        )
    if sm not in ("perfect", "band", "constant"):
        _check_design("sail.mirror", sm)
    if gm not in ("highpass", "none", "constant"):
        _check_design("ground_mirror.mirror", gm)
    if s.sail.reflectance + s.sail.absorptance > 1.0:
        raise ScenarioError(
            f"sail.reflectance + sail.absorptance = {s.sail.reflectance + s.sail.absorptance} "
            "exceeds 1; allowed R + A <= 1"
        )
    if s.sail.band_lo_ratio >= s.sail.band_hi_ratio:
        raise ScenarioError(
            f"sail.band_lo_ratio = {s.sail.band_lo_ratio!r} must be below sail.band_hi_ratio = "
            f"{s.sail.band_hi_ratio!r}; allowed lo < hi"
        )


def _check_design(path: str, name: str) -> None:
    """Read a design file now (bounded, cached by modification time), so a bad one is refused with its field."""
    # imported on use, not to dodge a cycle (optics is below): optics loads numba, which a scenario
    # without a design never needs
    from mdep_env.optics.stacks import DesignError, load_design

    try:
        load_design(name)
    except (DesignError, YAMLInputError) as exc:
        raise ScenarioError(f"{path}: {exc}") from None  # the message starts with the file


def _is_design(name: str) -> bool:
    try:
        return (CONFIG_DIR / "mirrors" / f"{name}.yaml").exists() or (
            name.endswith((".yaml", ".yml")) and Path(name).is_file()
        )
    except (OSError, ValueError):  # a name too long for the file system, or with a NUL byte
        return False


def scenario_names() -> list[str]:
    """Names of the scenarios shipped under ``configs/scenarios``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(
    scenario: str | Path | Mapping[str, Any] | Scenario = "seed",
    overrides: Mapping[str, Any] | None = None,
    *,
    check: Callable[[Scenario], None] | None = None,
) -> Scenario:
    """Load and validate a scenario: a name under ``configs/scenarios``, a YAML path, a dict, or a Scenario.

    A file is read with the limits of :mod:`mdep_env.yaml_input` (size, aliases,
    duplicated keys); its errors start with the file's path and, where the field's
    line is known, ``path:line:``. ``check`` is a further check of a scenario built here (from a
    file, a mapping or overrides) by the layer above that owns it (the env's loader passes the
    randomisation's solver-budget check); its errors are placed in the file like the others.
    """
    if isinstance(scenario, Scenario):
        if not overrides:
            return scenario
        s = scenario.replace(overrides)
        if check is not None:
            check(s)
        return s
    if isinstance(scenario, Mapping):
        s = build_scenario(scenario, overrides)
        if check is not None:
            check(s)
        return s
    if not isinstance(scenario, (str, Path)):
        raise ScenarioError(f"scenario = {short_repr(scenario)} must be a name, a YAML path, a mapping or a Scenario")
    if isinstance(scenario, str) and (len(scenario) > _MAX_NAME_CHARS or "\0" in scenario):
        raise ScenarioError(f"scenario = {short_repr(scenario)} is not a usable name or path")
    p = Path(scenario)
    if not p.suffix:
        p = SCENARIO_DIR / f"{scenario}.yaml"
        if not p.exists():
            raise ScenarioError(
                f"unknown scenario {short_repr(str(scenario))}; known: {', '.join(scenario_names())} (or a YAML path)"
            )
    try:
        exists = p.is_file()
    except OSError:
        exists = False
    if not exists:
        raise ScenarioError(f"scenario file {short_repr(str(p))} does not exist (or is not a file)")
    try:
        data = load_yaml_file(p)
    except YAMLInputError as exc:
        raise ScenarioError(str(exc)) from None
    if data is None:
        data = {}
    name = data.get("name", p.stem) if isinstance(data, Mapping) else None
    try:
        s = build_scenario(data, overrides, name=name if isinstance(name, str) else None)
        if check is not None:
            check(s)
        return s
    except ScenarioError as exc:
        raise ScenarioError(f"{_where_in_file(p, str(exc), overrides or {})}: {exc}") from None


_DOTTED = re.compile(r"[A-Za-z_]\w*\.\w+")
_QUOTED = re.compile(r"'(\w+)'")


def _where_in_file(path: Path, message: str, overrides: Mapping[str, Any]) -> str:
    """``path:line`` of the field (else the quoted name) a message starts with, where the file sets it."""
    lines = key_lines(path)
    head = message[:300]
    dotted, quoted = _DOTTED.search(head), _QUOTED.search(head)
    for key in (dotted.group(0) if dotted else None, quoted.group(1) if quoted else None):
        if key is None:
            continue
        if key in overrides:
            return f"{path} (override {key})"
        if key in lines:
            return f"{path}:{lines[key]}"
        nested = [k for k in lines if k.endswith(f".{key}")]  # "unknown env option(s) ['speed']"
        if len(nested) == 1:
            return f"{path}:{lines[nested[0]]}"
    return str(path)


def parse_set(items: list[str]) -> dict[str, Any]:
    """Parse ``KEY=VALUE`` strings (values as YAML scalars) into an overrides dict.

    A value is at most :data:`~mdep_env.yaml_input.MAX_VALUE_CHARS` characters and
    read with the limits of :mod:`mdep_env.yaml_input`; a key given twice is an error.
    """
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ScenarioError(f"--set expects KEY=VALUE, got {short_repr(item)}")
        key, raw = item.split("=", 1)
        key = key.strip()
        if len(raw) > MAX_VALUE_CHARS:
            raise ScenarioError(f"--set {short_repr(key)}: the value has {len(raw)} characters; "
                                f"allowed at most {MAX_VALUE_CHARS}")
        if key in out:
            raise ScenarioError(f"--set {short_repr(key)} is given twice; allowed once")
        try:
            out[key] = load_yaml_text(raw, f"--set {key}")
        except YAMLInputError as exc:
            raise ScenarioError(str(exc)) from None
    return out
