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
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mdep_env.config_dir import config_dir
from mdep_env.physics.constants import C_M_S

CONFIG_DIR = config_dir()
SCENARIO_DIR = CONFIG_DIR / "scenarios"


class ScenarioError(ValueError):
    """A scenario field is missing, of the wrong type, or out of range."""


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
    "solver": {"rtol": 1e-11, "power_tol": 1e-12, "max_step_s": 1e9, "max_work": 2e7, "max_memory_MB": 1000.0},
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
        """A new validated scenario with dotted-key overrides applied."""
        return build_scenario(self.to_dict(), overrides=overrides)


def _validate_leaf(path: str, spec: Field, value: Any) -> Any:
    if spec.kind is bool:
        if isinstance(value, bool):
            return value
        raise ScenarioError(f"{path} = {value!r} must be a boolean (true/false)")
    if spec.kind is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{path} = {value!r} must be a string" + (
                f"; allowed {spec.allowed()}" if spec.choices else ""))
        if spec.choices is not None and value not in spec.choices:
            raise ScenarioError(f"{path} = {value!r} is not allowed; allowed {spec.allowed()}")
        return value
    if isinstance(value, str):
        # YAML 1.1 reads 5.0e10 (no sign in the exponent) as a string
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{path} = {value!r} must be a number; allowed {spec.allowed()}")
    x = float(value)
    bad = not math.isfinite(x)
    if spec.lo is not None:
        bad |= x < spec.lo or (spec.lo_open and x == spec.lo)
    if spec.hi is not None:
        bad |= x > spec.hi or (spec.hi_open and x == spec.hi)
    if bad:
        raise ScenarioError(f"{path} = {value!r} is out of range; allowed {spec.allowed()}")
    return x


def _set_dotted(tree: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    if len(parts) != 2 or parts[0] not in SCHEMA or parts[1] not in SCHEMA[parts[0]]:
        known = ", ".join(f"{s}.{k}" for s in SCHEMA for k in SCHEMA[s])
        raise ScenarioError(f"unknown scenario key {key!r}; known keys: {known}")
    tree.setdefault(parts[0], {})[parts[1]] = value


def build_scenario(
    data: Mapping[str, Any], overrides: Mapping[str, Any] | None = None, name: str | None = None
) -> Scenario:
    """Merge ``data`` (and dotted ``overrides``) onto :data:`DEFAULTS` and validate.

    Raises
    ------
    ScenarioError
        For an unknown section or key, a wrong type, or a value out of range.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f"a scenario must be a mapping, got {type(data).__name__}")
    tree = copy.deepcopy(DEFAULTS)
    extra: dict[str, Any] = {}
    for sec, body in data.items():
        if sec == "name":
            continue
        if sec not in SCHEMA:
            if sec in ("env", "thermal", "randomization"):
                extra[sec] = copy.deepcopy(body)
                continue
            raise ScenarioError(f"unknown scenario section {sec!r}; known: {', '.join(SCHEMA)}")
        if not isinstance(body, Mapping):
            raise ScenarioError(f"section {sec!r} must be a mapping")
        for key, value in body.items():
            _set_dotted(tree, f"{sec}.{key}", value)
    for key, value in (overrides or {}).items():
        _set_dotted(tree, key, value)
    sections = {}
    for sec, fields in SCHEMA.items():
        vals = {}
        for key, spec in fields.items():
            if key not in tree[sec]:
                raise ScenarioError(f"missing field {sec}.{key}; allowed {spec.allowed()}")
            vals[key] = _validate_leaf(f"{sec}.{key}", spec, tree[sec][key])
        sections[sec] = Section(vals)
    s = Scenario(name=str(name or data.get("name", "custom")), extra=extra, **sections)
    _cross_checks(s)
    return s


def _cross_checks(s: Scenario) -> None:
    sm = s.sail.mirror
    if sm not in ("perfect", "band", "constant") and not _is_design(sm):
        raise ScenarioError(
            f"sail.mirror = {sm!r} is not allowed; allowed 'perfect', 'band', 'constant', "
            "or a mirror design under configs/mirrors/ (e.g. 'M_S1') or a path to one"
        )
    gm = s.ground_mirror.mirror
    if gm not in ("highpass", "none", "constant") and not _is_design(gm):
        raise ScenarioError(
            f"ground_mirror.mirror = {gm!r} is not allowed; allowed 'highpass', 'none', 'constant', "
            "or a mirror design under configs/mirrors/ (e.g. 'M_DE')"
        )
    if s.sail.reflectance + s.sail.absorptance > 1.0:
        raise ScenarioError(
            f"sail.reflectance + sail.absorptance = {s.sail.reflectance + s.sail.absorptance} "
            "exceeds 1; allowed R + A <= 1"
        )
    if s.sail.band_lo_ratio >= s.sail.band_hi_ratio:
        raise ScenarioError("sail.band_lo_ratio must be below sail.band_hi_ratio")


def _is_design(name: str) -> bool:
    return (CONFIG_DIR / "mirrors" / f"{name}.yaml").exists() or (
        name.endswith((".yaml", ".yml")) and Path(name).exists()
    )


def scenario_names() -> list[str]:
    """Names of the scenarios shipped under ``configs/scenarios``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(
    scenario: str | Path | Mapping[str, Any] | Scenario = "seed",
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """Load and validate a scenario: a name under ``configs/scenarios``, a YAML path, a dict, or a Scenario."""
    if isinstance(scenario, Scenario):
        return scenario.replace(overrides or {}) if overrides else scenario
    if isinstance(scenario, Mapping):
        return build_scenario(scenario, overrides)
    p = Path(scenario)
    if not p.suffix:
        p = SCENARIO_DIR / f"{scenario}.yaml"
        if not p.exists():
            raise ScenarioError(
                f"unknown scenario {str(scenario)!r}; known: {', '.join(scenario_names())} (or a YAML path)"
            )
    if not p.exists():
        raise ScenarioError(f"scenario file {str(p)!r} does not exist")
    with open(p) as fh:
        data = yaml.safe_load(fh) or {}
    return build_scenario(data, overrides, name=data.get("name", p.stem) if isinstance(data, Mapping) else None)


def parse_set(items: list[str]) -> dict[str, Any]:
    """Parse ``KEY=VALUE`` strings (values as YAML scalars) into an overrides dict."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ScenarioError(f"--set expects KEY=VALUE, got {item!r}")
        key, raw = item.split("=", 1)
        out[key.strip()] = yaml.safe_load(raw)
    return out
