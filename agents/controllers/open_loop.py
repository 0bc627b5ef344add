"""The open-loop schedule optimised on the nominal parameters (model-free at run time: it reads only the clock).

Only MDEP-v0 has one so far: :func:`agents.baselines.open_loop` (10 power segments and a cut-off
margin over the threshold on the nominal beta(t), optimised on the nominal launch, cached in
``configs/ppo/baselines.json``). The new tasks have none yet: their nominal launch is not the
episode's (the absorptance is drawn over a decade), see docs/benchmark.md.
"""

from __future__ import annotations

from agents.controllers.ground import GroundPolicy, GroundView

__all__ = ["NominalOpenLoop"]


class NominalOpenLoop(GroundPolicy):
    """:class:`agents.baselines.OpenLoopSchedule` driven by the ground clock alone."""

    name = "open_loop"

    def __init__(self) -> None:
        super().__init__()
        from agents.baselines import open_loop

        self.schedule = open_loop()

    def controls(self, view: GroundView) -> dict[str, float]:
        power = self.schedule.power_at_step(view.step, self.setup.control_interval_s)  # by step: see schedule_segment
        return {"power_fraction": power, "cutoff_ratio": self.schedule.cutoff_at(view.t_s)}
