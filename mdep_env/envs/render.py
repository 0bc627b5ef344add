"""rgb_array frames of an MDEP launch (matplotlib, Agg canvas; imported only when rendering).

A frame has four panels: the trajectory so far (beta against time), the components
now at the sail (beam power against sail-frame frequency), the temperature so far
against the limit and failure temperatures, and the ground's commands so far (laser
power fraction and M_DE cut-off) with the total beam power at the sail.
"""

from __future__ import annotations

import numpy as np

# column layout of the env's history rows (see mdep_env.envs.mdep)
_H_T, _H_Q, _H_B, _H_TK, _H_P = 0, 1, 2, 4, 6


class Renderer:
    """One figure per env, redrawn in place (no pyplot, no global state).

    The commands panel draws the controls handed to :meth:`frame`, one point per frame: a
    frame drawn after every step (``RecordVideo``, :mod:`mdep_env.animation`) shows the whole
    schedule. A frame at an earlier time than the last one starts a new episode's record.
    """

    def __init__(self, title: str = "", width_px: int = 1120, height_px: int = 340, dpi: int = 80) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.ax_traj, self.ax_spec, self.ax_temp, self.ax_ctl = self.fig.subplots(1, 4)
        self.fig.subplots_adjust(left=0.05, right=0.99, bottom=0.15, top=0.82, wspace=0.34)
        self._status = self.fig.suptitle("", fontsize=10)
        self.title = title
        (self._l_beta,) = self.ax_traj.plot([], [], color="tab:blue")
        self.ax_traj.set_xlabel("t (s)")
        self.ax_traj.set_ylabel("beta")
        self.ax_traj.set_title("trajectory", fontsize=9)
        self.ax_spec.set_xlabel("sail-frame frequency / w_L")
        self.ax_spec.set_ylabel("beam power / P0")
        self.ax_spec.set_xlim(0.0, 1.05)
        self.ax_spec.set_title("components at the sail", fontsize=9)
        self._stems = None
        (self._l_temp,) = self.ax_temp.plot([], [], color="tab:red", label="sail T")
        self.ax_temp.set_xlabel("t (s)")
        self.ax_temp.set_ylabel("T (K)")
        self.ax_temp.set_title("temperature", fontsize=9)
        self._limit_lines: list = []
        self._ctl_t: list[float] = []
        self._ctl: dict[str, list[float]] = {}
        self._ctl_lines: dict[str, object] = {}
        (self._l_power,) = self.ax_ctl.plot([], [], color="0.5", lw=1, label="beam power at sail / P_max")
        self.ax_ctl.set_xlabel("t (s)")
        self.ax_ctl.set_ylim(0.0, 1.5)  # the legend sits above the fractions (<= 1)
        self.ax_ctl.set_title("ground commands", fontsize=9)

    def frame(
        self,
        history: np.ndarray,
        spectrum_omega: np.ndarray,
        spectrum_power: np.ndarray,
        t_final_s: float,
        t_limit_K: float | None,
        t_failure_K: float | None,
        status: str = "",
        controls: dict[str, float] | None = None,
        p_max_W: float = 1.0,
    ) -> np.ndarray:
        """Draw the state and return an ``(H, W, 3)`` uint8 array.

        ``controls``: the physical controls in force now (``power_fraction``, ``cutoff_ratio`` =
        w_c / w_L, ...); ``p_max_W`` is the recycling ceiling P0 / (1 - b) the history's beam power
        at the sail (W) is drawn against.
        """
        self._status.set_text(f"{self.title}   {status}" if self.title else status)
        t = history[:, _H_T]
        beta = history[:, _H_B]
        self._l_beta.set_data(t, beta)
        self.ax_traj.set_xlim(0.0, t_final_s)
        self.ax_traj.set_ylim(0.0, max(1e-6, float(np.max(beta)) * 1.1))
        if self._stems is not None:
            self._stems.remove()
        self._stems = self.ax_spec.vlines(spectrum_omega, 0.0, spectrum_power, color="tab:purple", lw=2)
        self.ax_spec.set_ylim(0.0, max(1e-3, float(np.max(spectrum_power, initial=0.0)) * 1.1))
        self._draw_temperature(t, history[:, _H_TK], t_limit_K, t_failure_K)
        self.ax_temp.set_xlim(0.0, t_final_s)
        self._draw_controls(t, history[:, _H_P] / p_max_W, controls)
        self.ax_ctl.set_xlim(0.0, t_final_s)
        self.canvas.draw()
        buf = np.asarray(self.canvas.buffer_rgba())
        return np.ascontiguousarray(buf[:, :, :3])

    def _draw_temperature(self, t: np.ndarray, temp: np.ndarray, t_limit_K: float | None,
                          t_failure_K: float | None) -> None:
        for line in self._limit_lines:
            line.remove()
        self._limit_lines = []
        if t_limit_K is None:
            self._l_temp.set_data([], [])
            self.ax_temp.set_ylim(0.0, 1.0)
            return
        ok = np.isfinite(temp)
        self._l_temp.set_data(t[ok], temp[ok])
        self._limit_lines.append(
            self.ax_temp.axhline(t_limit_K, color="k", ls="--", lw=1, label=f"limit {t_limit_K:g} K")
        )
        top = max(t_limit_K, float(np.max(temp[ok], initial=0.0)))
        if t_failure_K is not None:
            self._limit_lines.append(
                self.ax_temp.axhline(t_failure_K, color="tab:red", ls=":", lw=1, label=f"failure {t_failure_K:g} K")
            )
            top = min(max(top, t_failure_K), 5.0 * t_failure_K)
        self.ax_temp.set_ylim(0.0, top * 1.05)
        self.ax_temp.legend(loc="lower right", fontsize=7)

    def _draw_controls(self, t: np.ndarray, power_frac: np.ndarray, controls: dict[str, float] | None) -> None:
        self._l_power.set_data(t, power_frac)
        if controls is None:
            return
        now = float(t[-1])
        if self._ctl_t and now < self._ctl_t[-1]:
            self._ctl_t.clear()
            self._ctl.clear()
        self._ctl_t.append(now)
        for name in ("power_fraction", "cutoff_ratio"):
            if name not in controls:
                continue
            self._ctl.setdefault(name, []).append(float(controls[name]))
            if name not in self._ctl_lines:
                label = "laser power / P0" if name == "power_fraction" else "M_DE cut-off w_c / w_L"
                color = "tab:orange" if name == "power_fraction" else "tab:green"
                (self._ctl_lines[name],) = self.ax_ctl.plot([], [], drawstyle="steps-post", color=color, label=label)
                self.ax_ctl.legend(loc="upper left", fontsize=7)
            vals = self._ctl[name]
            self._ctl_lines[name].set_data(self._ctl_t[-len(vals):], vals)

    def close(self) -> None:
        self.fig.clear()
