"""The bottom layer: physical constants, mirror frequency responses and the one-line input error.

Nothing here imports anything of the project (``tests/test_layers.py`` checks it), so every
other layer - optics, scenario, physics, envs, studies - may import it. See ``docs/architecture.md``.
"""
