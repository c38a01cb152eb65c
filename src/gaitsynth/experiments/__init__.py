"""``gaitsynth experiment NAME``: the thesis's chapter-5 experiments, and our studies of
them, over many seeds.

Each experiment is one module with one function ``(out, seeds, terrains) -> (results,
report lines)``. :func:`run_experiment` writes into OUT/NAME: figures (PNG),
``results.json`` with every number its report states, and ``report.md``, which puts our
figures beside the thesis's claims and says where they agree. Nothing is picked: every
figure is over all seeds (and courses); example plots show seed 0. A report names the
command that regenerates it and holds nothing that changes between two runs of it (the
wall time is in results.json), so a page copied into ``docs/results`` can be checked by
rerunning that command.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gaitsynth import learners as registry
from gaitsynth.errors import ConfigError
from gaitsynth.experiments import (
    bound,
    consequent_scan,
    fig5_1,
    fig5_2,
    fig5_3,
    fig5_6,
    fig5_12,
    learning,
    learning_off,
    legs,
    margin_settings,
    physics,
)
from gaitsynth.experiments.learners import (
    WORKERS,
    Setting,
    adopt,
    key,
    learnt,
    online,
    prepare,
)
from gaitsynth.fileio import atomic_write_text


@dataclass(frozen=True)
class Experiment:
    """One figure group: its title, its function, and which options it reads."""

    title: str
    run: Callable[[Path, int, int], tuple[dict, list[str]]]
    uses_terrains: bool = False
    thesis: bool = True  # a thesis figure group: part of ``experiment all``
    #: takes a preset, ``--learner`` under ``--mechanisms`` (gaitsynth.experiments.learners)
    learners: bool = False
    #: takes ``--learner`` alone (a learner of the registry that learns a synthesizer)
    learner: bool = False
    settings: tuple[Setting, ...] = ()  # whose search-learner searches it needs
    work: float = 1.0  # about how long a default run takes, relative: run_groups' order


EXPERIMENTS: dict[str, Experiment] = {
    "fig5_1": Experiment(
        "Fig. 5.1: exploration scale and thresholds",
        fig5_1.fig5_1,
        learners=True,
        settings=fig5_1.SETTINGS,
    ),
    "fig5_2": Experiment(
        "Fig. 5.2: speed against margin reward",
        fig5_2.fig5_2,
        learners=True,
        settings=fig5_2.SETTINGS,
    ),
    "fig5_3": Experiment(
        "Figs. 5.3-5.5: speed with punishment below a Cm bound, from a tripod",
        fig5_3.fig5_3,
        learners=True,
        settings=fig5_3.SETTINGS,
    ),
    "fig5_6": Experiment(
        "Figs. 5.6-5.11: rough ground, fixed gaits against the synthesizer",
        fig5_6.fig5_6,
        uses_terrains=True,
        learners=True,
        settings=fig5_6.SETTINGS,
        work=3.0,
    ),
    "fig5_12": Experiment(
        "Figs. 5.12-5.13: R1 as a manipulator, and lost",
        fig5_12.fig5_12,
        learners=True,
        settings=fig5_12.SETTINGS,
    ),
    "learning_off": Experiment(
        "Study: the Fig. 5.1 settings over 10 sessions, learning on against learning off",
        learning_off.learning_off,
        thesis=False,
    ),
    "margin_settings": Experiment(
        "Study: the margin reward under other learning settings and longer training",
        margin_settings.margin_settings,
        thesis=False,
    ),
    "learning": Experiment(
        "Study: learning on against learning off, paired over seeds, for every reward",
        learning.learning,
        thesis=False,
        learner=True,
    ),
    "bound": Experiment(
        "Study: what the learnable consequents can reach, CMA-ES",
        bound.bound,
        thesis=False,
    ),
    "physics": Experiment(
        "Study: the kinematic model's promises on MuJoCo physics, flat and rough ground",
        physics.physics_study,
        uses_terrains=True,
        thesis=False,
    ),
    "legs": Experiment(
        "Study: robots of five and eight legs, and the rule base of the legs left after a loss",
        legs.legs,
        thesis=False,
        work=2.0,
    ),
    "consequent_scan": Experiment(
        "Study: what the learnable consequents can reach, one parameter moved",
        consequent_scan.consequent_scan,
        thesis=False,
    ),
}
THESIS = [name for name, e in EXPERIMENTS.items() if e.thesis]


DEFAULT_LEARNER = registry.DEFAULT
DEFAULT_MECHANISMS = registry.DEFAULT_MECHANISMS


def command(
    name: str, seeds: int, terrains: int, learner: str = DEFAULT_LEARNER,
    mechanisms: str = DEFAULT_MECHANISMS,
) -> str:  # fmt: skip
    """The command line that reruns ``name`` with these options."""
    opts = f" --seeds {seeds}"
    if EXPERIMENTS[name].uses_terrains:
        opts += f" --terrains {terrains}"
    exp = EXPERIMENTS[name]
    if (exp.learners or exp.learner) and learner != DEFAULT_LEARNER:
        opts += f" --learner {learner}"
    if exp.learners and mechanisms != DEFAULT_MECHANISMS:
        opts += f" --mechanisms {mechanisms}"
    return f"gaitsynth experiment {name}{opts} --out OUT"


def check_options(name: str, learner: str, mechanisms: str) -> None:
    """ConfigError unless experiment ``name`` (or ``all``) can take ``learner`` under
    ``mechanisms``: the groups take a preset (``learners.key``), the learning study a
    learner of the registry under the library's mechanisms."""
    registry.learner(learner, registry.SYNTHESIZER_LEARNERS)
    registry.check_mechanisms(mechanisms)
    names = THESIS if name == "all" else [name]
    for n in names:
        exp = EXPERIMENTS[n]
        if exp.learners:
            key(learner, mechanisms)
        elif exp.learner:
            registry.learner(learner, learning.LEARNERS)
            if mechanisms != DEFAULT_MECHANISMS:
                raise ConfigError(f"experiment {n} takes --mechanisms library only")


def prepare_searches(
    names: list[str], seeds: int, learner: str = DEFAULT_LEARNER,
    mechanisms: str = DEFAULT_MECHANISMS,
) -> None:  # fmt: skip
    """Run, before the groups ``names``, the search learner's searches they need, all in
    one call: settings that can share a batch search in one (``learners.prepare``),
    across groups too, which the groups then reuse. The figures are the same as each
    group searching its own; nothing runs for an online preset alone."""
    if not online(key(learner, mechanisms)):
        prepare(seeds, [s for n in names for s in EXPERIMENTS[n].settings])


def run_experiment(
    name: str, out: Path, seeds: int = 10, terrains: int = 5, learner: str = DEFAULT_LEARNER,
    mechanisms: str = DEFAULT_MECHANISMS,
) -> dict[str, Any]:  # fmt: skip
    """Run one experiment into out/name; returns its results (also in results.json).
    ``learner`` under ``mechanisms``: for the groups that take them (fig5_1-fig5_3,
    fig5_6, fig5_12), the search learner (with the thesis learner beside it under both
    mechanisms) or one preset alone (``gaitsynth.experiments.learners``); the learning
    study takes ``learner`` alone; the others ignore them."""
    exp = EXPERIMENTS[name]
    check_options(name, learner, mechanisms)
    folder = out / name
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if exp.learners:
        res, md = exp.run(folder, seeds, terrains, key(learner, mechanisms))  # type: ignore[call-arg]
    elif exp.learner:
        res, md = exp.run(folder, seeds, terrains, learner)  # type: ignore[call-arg]
    else:
        res, md = exp.run(folder, seeds, terrains)
    res["wall_time_s"] = time.perf_counter() - t0
    res["seeds"], res["terrains"] = seeds, terrains
    atomic_write_text(folder / "results.json", json.dumps(res, indent=1, default=float) + "\n")
    cmd = command(name, seeds, terrains, learner, mechanisms)
    head = [f"# {exp.title}", "", f"Regenerate: `{cmd}` writes this page as OUT/{name}/report.md."]
    atomic_write_text(folder / "report.md", "\n".join([*head, "", *md, ""]))
    return res


def run_groups(
    names: list[str], out: Path, seeds: int = 10, terrains: int = 5,
    learner: str = DEFAULT_LEARNER, done: Callable[[str, dict[str, Any]], None] | None = None,
    mechanisms: str = DEFAULT_MECHANISMS,
) -> None:  # fmt: skip
    """``run_experiment`` for each of ``names``, ``done(name, results)`` as each ends;
    with ``WORKERS`` > 1 on two processes, this one and a second that gets this one's
    searches (``prepare_searches``), each taking the next group when it is free, the
    longest (``Experiment.work``) first. A group's figures do not depend on the process
    that draws them."""
    todo = sorted(names, key=lambda n: -EXPERIMENTS[n].work)

    def here(n: str) -> None:
        res = run_experiment(n, out, seeds=seeds, terrains=terrains, learner=learner,
                             mechanisms=mechanisms)  # fmt: skip
        if done is not None:
            done(n, res)

    if WORKERS < 2 or len(todo) < 2:
        for n in todo:
            here(n)
        return
    with ProcessPoolExecutor(1, initializer=adopt, initargs=(learnt(),)) as pool:

        def beside(n: str) -> tuple[str, Future]:
            return n, pool.submit(run_experiment, n, out, seeds, terrains, learner, mechanisms)

        side: tuple[str, Future] | None = beside(todo.pop(0))
        while side is not None:
            if todo and not side[1].done():
                here(todo.pop(0))
                continue
            res = side[1].result()
            if done is not None:
                done(side[0], res)
            side = beside(todo.pop(0)) if todo else None
