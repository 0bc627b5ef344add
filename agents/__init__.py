"""Launch controllers for the MDEP environments: baselines, PPO training and the benchmark.

* :mod:`agents.controllers` - the ground view, the policy bases and the one episode runner
  (:mod:`agents.controllers.ground`), and the benchmark's controllers
* :mod:`agents.baselines` - seed protocol, best constant protocol, hand schedule (and, by their old
  names, the feedback heuristic and the open-loop schedule)
* :mod:`agents.wrappers`  - the wrappers PPO learns in
* :mod:`agents.policy`    - a trained run folder as an env-side policy object
* :mod:`agents.train`     - ``python -m agents.train --config configs/ppo/default.yaml``
* :mod:`agents.evaluate`  - ``python -m agents.evaluate --policies ppo:agents/policies/default seed best_constant``

Import is light: SB3 and torch are imported only by :mod:`agents.policy` and :mod:`agents.train`.
"""

from agents.controllers.ground import Policy, cutoff_threshold, run_episode

__all__ = ["Policy", "cutoff_threshold", "run_episode"]
