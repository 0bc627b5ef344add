"""Where the shipped configs (scenarios, mirror designs, agent settings) are found.

In a checkout or an editable install they are the repository's ``configs/``; a
regular install (``pip install .``) copies them to ``<prefix>/share/mdep-env/configs``.
``$MDEP_CONFIG_DIR`` overrides both.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["config_dir"]

_REPO = Path(__file__).resolve().parent.parent / "configs"
_INSTALLED = Path(sys.prefix) / "share" / "mdep-env" / "configs"


def config_dir() -> Path:
    """The configs folder: ``$MDEP_CONFIG_DIR``, else the repository's, else the installed copy."""
    env = os.environ.get("MDEP_CONFIG_DIR")
    if env:
        return Path(env)
    for candidate in (_REPO, _INSTALLED):
        if (candidate / "scenarios").is_dir():
            return candidate
    raise FileNotFoundError(
        f"no configs folder: looked in {_REPO} and {_INSTALLED}; set MDEP_CONFIG_DIR to a folder "
        "holding scenarios/ and mirrors/"
    )
