"""Benchmark controllers, one module per family, all behind :class:`agents.controllers.ground.GroundPolicy`.

* :mod:`~agents.controllers.ground`     - the ground view (what a controller may know) and the episode runner
* :mod:`~agents.controllers.constant`   - constant protocols, tuned per task (model-free)
* :mod:`~agents.controllers.thermostat` - feedback thermostats on the ground view (model-free)
* :mod:`~agents.controllers.open_loop`  - a piecewise schedule optimised on the nominal parameters (model-free at run time)
* :mod:`~agents.controllers.mpc`        - a controller that runs the Simulator of the nominal launch online (model-based)
* :mod:`~agents.controllers.estimator`  - a grid posterior over a task's declared unknowns from the ground view
* :mod:`~agents.controllers.robust_mpc` - the look-ahead on that posterior's plausible set (model-based)
* :mod:`~agents.controllers.oracle`     - the per-episode oracle (privileged)
* :mod:`~agents.controllers.learned`    - trained SB3 policies on the raw action space
* :mod:`~agents.controllers.tuning`     - per-task tuning on tuning seeds (``python -m agents.controllers.tuning``)

Importing this package is light (no SB3, no torch).
"""
