"""mdep-env: relativistic lightsails in an optical cavity (MDEP), as a simulator and a Gymnasium env.

``import mdep_env`` registers the Gymnasium ids (``MDEP-v0`` and its variants); the
physics core (:mod:`mdep_env.physics`) never imports Gymnasium.

Registration waits for Gymnasium: if it is imported already the ids are registered
now, otherwise the moment it is (a one-shot import hook). So ``import mdep_env`` and
``mdep simulate`` do not pay Gymnasium's import (~0.3-0.5 s) when they never use it,
while ``import mdep_env; import gymnasium; gymnasium.make("MDEP-v0")`` works as before.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys

__version__ = "0.1.0"
__all__ = ["ENV_IDS", "register_envs", "__version__"]


def __getattr__(name: str):
    if name in ("ENV_IDS", "register_envs"):
        from mdep_env.envs import registration

        return getattr(registration, name)
    raise AttributeError(f"module 'mdep_env' has no attribute {name!r}")


def _register() -> None:
    import mdep_env.envs.registration  # noqa: F401  (registers on import)


class _RegisterAfterGymnasium(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``gymnasium`` with the other finders, runs it, then registers the ids (once)."""

    def find_spec(self, fullname, path, target=None):
        if fullname != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        self._inner = spec.loader
        spec.loader = self
        return spec

    def create_module(self, spec):
        return self._inner.create_module(spec)

    def exec_module(self, module) -> None:
        # the module keeps its own loader (resources, reload)
        module.__loader__ = module.__spec__.loader = self._inner
        self._inner.exec_module(module)
        _register()


if "gymnasium" in sys.modules:
    _register()
elif not any(isinstance(f, _RegisterAfterGymnasium) for f in sys.meta_path):
    sys.meta_path.insert(0, _RegisterAfterGymnasium())
