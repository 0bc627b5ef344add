"""Thin-film optics: materials, transfer matrices, mirror designs.

The simulator seam is :func:`load_mirror` (design name or YAML path ->
:class:`mdep_env.core.mirrors.TabulatedMirror` on an angular-frequency
grid). See ``docs/optics.md``.
"""

from mdep_env.optics.stacks import (
    DESIGN_NAMES,
    LAMBDA_L_NM,
    OMEGA_L_RAD_S,
    Layer,
    StackDesign,
    load_design,
    load_mirror,
    sail_with_emitter,
    surface_density_kg_m2,
)

__all__ = [
    "DESIGN_NAMES",
    "LAMBDA_L_NM",
    "OMEGA_L_RAD_S",
    "Layer",
    "StackDesign",
    "load_design",
    "load_mirror",
    "sail_with_emitter",
    "surface_density_kg_m2",
]
