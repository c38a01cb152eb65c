"""Draw the synthesizer's fuzzy labels (docs/concepts/img/labels.png): the position
labels A..M over a leg's stroke (thesis Fig. 3.5) and the task-share labels Stance,
Transition, Swing with the mode thresholds (Fig. 3.6), from the package's own tables.

Run from the repository root: ``python docs/concepts/img/labels.py``.
"""

from __future__ import annotations

from pathlib import Path

from gaitsynth import RobotConfig, SynthesizerConfig
from gaitsynth.garic.fuzzy import triangular
from gaitsynth.synth.rules import CONSEQUENT_INIT, CONSEQUENT_NAMES, position_labels
from gaitsynth.viz.plots import save_figure

OUT = Path(__file__).with_name("labels.png")


def main() -> None:
    import numpy as np
    from matplotlib.figure import Figure

    robot, cfg = RobotConfig(), SynthesizerConfig()
    fig = Figure(figsize=(9, 5.6), layout="constrained")
    rows = fig.subplots(3, 1, height_ratios=(1, 1, 1.1))
    x = np.linspace(robot.pep - 0.02, robot.aep + 0.02, 801)
    groups = (("stance labels (legs in modes -2, -1, 1)", 0, "ABCDE"),
              ("swing labels (legs in modes 2, 1, -1): tripod grid F..J, tetrapod grid K..M", 1,
               "FGHIJKLM"))  # fmt: skip
    for ax, (title, phase, names) in zip(rows[:2], groups, strict=True):
        for lab in position_labels(robot):
            if lab.phase != phase or lab.name not in names:
                continue
            style = "--" if lab.name in "KLM" else "-"
            ax.plot(x, triangular(x, lab.c, lab.s_left, lab.s_right), style, lw=1.4)
            shift = {"FHJ": -0.006, "KLM": 0.006}.get(
                next((k for k in ("FHJ", "KLM") if lab.name in k), ""), 0.0
            )  # F/K, H/L and J/M share their centres
            ax.annotate(lab.name, (lab.c + shift, 1.02), ha="center", va="bottom")
        ax.set(xlim=(x[0], x[-1]), ylim=(0, 1.2), ylabel="membership", title=title)
        for v, name in ((robot.pep, "PEP"), (robot.aep, "AEP")):
            ax.axvline(v, color="0.5", lw=0.8)
            ax.annotate(name, (v, 0.05), ha="center", color="0.35", fontsize=8,
                        bbox={"fc": "white", "ec": "none", "pad": 1})  # fmt: skip
    rows[1].set_xlabel("tip x in the leg frame (m)")
    ax = rows[2]
    m = np.linspace(-2.5, 2.5, 801)
    for (c, sl, sr), name in zip(CONSEQUENT_INIT, CONSEQUENT_NAMES, strict=True):
        ax.plot(m, triangular(m, c, sl, sr), lw=1.4)
        ax.annotate(name, (c, 1.02), ha="center", va="bottom")
    for t, name in ((cfg.stance_threshold, "T(-2,-1)"), (cfg.swing_threshold, "T(2,1)")):
        ax.axvline(t, color="0.3", lw=0.8, ls=":")
        ax.annotate(name, (t, 0.6), rotation=90, ha="right", va="center", fontsize=8)
    ax.set(xlim=(-2.5, 2.5), ylim=(0, 1.2), xlabel="task share M", ylabel="membership",
           title="task-share labels (initial; learnt) and the mode thresholds")  # fmt: skip
    save_figure(fig, OUT)


if __name__ == "__main__":
    main()
