"""Kept for one release: the mirror models moved to :mod:`mdep_env.core.mirrors` (import them from there)."""

from mdep_env.core.mirrors import (
    KIND_BAND,
    KIND_CONSTANT,
    KIND_TABLE,
    BandMirror,
    ConstantMirror,
    Mirror,
    MirrorKernel,
    TabulatedMirror,
    mirror_ra,
    scaled_reflectance,
)

__all__ = [
    "KIND_BAND",
    "KIND_CONSTANT",
    "KIND_TABLE",
    "BandMirror",
    "ConstantMirror",
    "Mirror",
    "MirrorKernel",
    "TabulatedMirror",
    "mirror_ra",
    "scaled_reflectance",
]
