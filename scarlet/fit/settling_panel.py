"""The settling panel of ``fit.png``: settling velocity against size of every tried setting."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from scarlet.fit.spec import Observation

#: The observed quantity the panel shows.
VELOCITY = "settling_velocity"


def plot_settling_panel(
    ax: Any, observed: Mapping[str, Observation], ranked: Sequence[Any], best: Any
) -> None:
    """Velocity (mean ± 1 s.d.) against size; the observation's band; the best marked.

    Parameters
    ----------
    ax
        A matplotlib axes.
    observed
        The observed quantities by name (``settling_velocity`` among them).
    ranked
        The tried settings (:class:`scarlet.fit.search.Scored`), best first.
    best
        The best setting.
    """
    v = observed[VELOCITY]
    ax.axhspan(v.value - v.sd, v.value + v.sd, color="tab:green", alpha=0.2,
               label="observed ± 1 s.d.")  # fmt: skip
    if "size" in observed:
        s = observed["size"]
        ax.axvspan(s.value - s.sd, s.value + s.sd, color="tab:green", alpha=0.1)
    shown = [r for r in ranked if {"size", VELOCITY} <= set(r.stats)]
    for agrees, colour, label in ((False, "tab:grey", "tried"), (True, "tab:blue", "agrees")):
        group = [r for r in shown if r.agrees == agrees]
        if group:
            ax.errorbar([r.stats["size"][0] for r in group],
                        [r.stats[VELOCITY][0] for r in group],
                        xerr=[r.stats["size"][1] for r in group],
                        yerr=[r.stats[VELOCITY][1] for r in group],
                        fmt="o", ms=4, color=colour, alpha=0.8, label=label)  # fmt: skip
    if best in shown:
        ax.plot(best.stats["size"][0], best.stats[VELOCITY][0], "*", ms=14, color="tab:red",
                label="best (lowest misfit)")  # fmt: skip
    ax.set_xlabel("size D_agg")
    ax.set_ylabel("terminal settling velocity (m/s)")
    ax.legend(fontsize="small")
