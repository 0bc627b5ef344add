"""The paths moved to ``mdep_env.core`` keep working for one release, as the very same objects."""

from __future__ import annotations

import mdep_env.core.constants as core_constants
import mdep_env.core.errors as core_errors
import mdep_env.core.mirrors as core_mirrors
import mdep_env.physics.constants as old_constants
import mdep_env.physics.mirrors as old_mirrors
import mdep_env.scenario as scenario


def test_old_paths_re_export_the_core_objects() -> None:
    for name in old_constants.__all__:
        assert getattr(old_constants, name) is getattr(core_constants, name)
    for name in old_mirrors.__all__:
        assert getattr(old_mirrors, name) is getattr(core_mirrors, name)
    assert scenario.ScenarioError is core_errors.ScenarioError
    assert scenario.short_repr is core_errors.short_repr


def test_old_paths_name_every_public_core_name() -> None:
    defined = {n for n, v in vars(core_mirrors).items()
               if not n.startswith("_") and getattr(v, "__module__", None) == core_mirrors.__name__}
    kinds = {n for n in vars(core_mirrors) if n.startswith("KIND_")}
    assert defined | kinds == set(old_mirrors.__all__)
    assert {n for n in vars(core_constants) if n.isupper()} == set(old_constants.__all__)
