"""The learners behind the chapter-5 figure groups fig5_1-fig5_3, fig5_6, fig5_12 and the
demo: a learner of the registry that learns a gait synthesizer (``gaitsynth.learners``)
under the synthesizer's mechanisms (``library``, the default, or ``thesis``), one
``Preset`` each, named ``key(learner, mechanisms)``: the learner's name under the
library's mechanisms, ``LEARNER-MECHANISMS`` under others.

* ``search`` (the default): the gait stroke by a grid search, the labels on it by
  parameter-exploring search on noise-free rollouts under the priority lift, then the
  travel reserve by a grid search (``gaitsynth.synth.search_training.improve``, the
  registry's settings); the figure's sessions then run with learning off.
* ``thesis-thesis``: the thesis learner (online GARIC under the joint lift, learning in
  the sessions) with every addition that can be switched off, off (the registry's
  ``THESIS_OFF``).
* ``thesis``: the same with the library's mechanisms (docs/decisions/thesis-presets.md);
  ``traces`` and ``traces-thesis`` likewise for the traces learner.

A group run with the default runs the presets of ``BESIDE`` beside it, and its report
sets the three side by side (``side_by_side``). The searches a group needs run first, on
two processes (each search's seeds split in halves), and are kept for the rest of the
process: the speed reward's labels from random starts serve fig5_1 E, fig5_2, fig5_3 and
fig5_12 alike (a search's rollouts start at random whatever the sessions' start).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.errors import ConfigError
from gaitsynth.experiments.parallel import run_tasks
from gaitsynth.gaits.patterns import GaitPattern
from gaitsynth.garic.search import SearchConfig
from gaitsynth.learners import garic_config
from gaitsynth.robot.config import RobotConfig, SimulatorConfig
from gaitsynth.synth.search_training import improve
from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
from gaitsynth.synth.training import SessionResult, train

#: the phrase of each mechanisms' name in a title
_UNDER = {"library": "the library's mechanisms", "thesis": "the thesis's mechanisms alone"}
_HOW = {"search": "search, priority lift", "thesis": "online GARIC, joint lift",
        "traces": "online GARIC with eligibility traces, joint lift"}  # fmt: skip


@dataclass(frozen=True)
class Preset:
    """A learner under mechanisms: how it learns (``searched``: the search learner's
    search, learning off in the sessions; else online GARIC, learning on), its lift, and
    the settings it overrides (``garic``: GaricConfig; ``synthesizer``:
    SynthesizerConfig; ``simulator``: SimulatorConfig, the walks' own)."""

    learner: str
    mechanisms: str
    title: str
    searched: bool = False
    lift: str = "joint"
    garic: dict[str, Any] = field(default_factory=dict)
    synthesizer: dict[str, Any] = field(default_factory=dict)
    simulator: dict[str, Any] = field(default_factory=dict)


def key(learner: str, mechanisms: str = registry.DEFAULT_MECHANISMS) -> str:
    """The name of ``learner`` under ``mechanisms``: the learner's own under the
    library's, ``LEARNER-MECHANISMS`` under others; ConfigError if there is none (the
    search learner searches under the library's mechanisms only: its rollouts walk them)."""
    registry.learner(learner, registry.SYNTHESIZER_LEARNERS)
    registry.check_mechanisms(mechanisms)
    if learner == "search" and mechanisms != "library":
        raise ConfigError("the search learner runs under --mechanisms library only")
    return learner if mechanisms == registry.DEFAULT_MECHANISMS else f"{learner}-{mechanisms}"


def _preset(learner: str, mechanisms: str) -> Preset:
    x, m = registry.LEARNERS[learner], registry.MECHANISMS[mechanisms]
    title = f"{learner} learner with {_UNDER[mechanisms]} ({_HOW[learner]})"
    return Preset(learner, mechanisms, title, not x.online, x.lift, {**x.garic, **m["garic"]},
                  dict(m["synthesizer"]), dict(m["simulator"]))  # fmt: skip


PRESETS: dict[str, Preset] = {
    key(n, m): _preset(n, m)
    for n in registry.SYNTHESIZER_LEARNERS
    for m in registry.MECHANISMS
    if n != "search" or m == "library"
}
DEFAULT = key(registry.DEFAULT)
#: the presets a run of the default sets beside it: the thesis learner with the
#: thesis's mechanisms alone and with the library's
BESIDE = (key("thesis", "thesis"), key("thesis"))
TITLES = {name: p.title for name, p in PRESETS.items()}
LABELS = {name: p.title.split(" (")[0] for name, p in PRESETS.items()}  #: the titles, short
WORKERS = 2  #: processes the searches run on

#: what the search learner learns per robot: labels (B, legs, 3, 3), travel reserves
#: (B,) m, gait strokes (B,) m
Learnt = tuple[np.ndarray, np.ndarray, np.ndarray]
_LEARNT: dict[tuple, Learnt] = {}  #: search results of this process, by _key


@dataclass(frozen=True)
class Setting:
    """One group of synthesizers that a figure trains: reward, exploration scale alpha,
    thresholds T(2,1) and T(-2,-1), the sessions' start (None: random), and the
    priority lift's margin (m; the search learner's)."""

    reward: str = "speed"
    alpha: float = 0.15
    t21: float = 0.1
    t_21: float = -0.1
    start: GaitPattern | None = None
    lift_margin: float = 0.0


def check_preset(name: str) -> str:
    """``name`` if it is a preset of ``PRESETS``, else ConfigError."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r} (expected {', '.join(PRESETS)})")
    return name


def online(preset: str) -> bool:
    """Whether ``preset`` learns in the sessions (the online learners) rather than
    searching first (the search learner)."""
    return not PRESETS[check_preset(preset)].searched


def sim_config(preset: str, **settings: Any) -> SimulatorConfig:
    """The simulator settings ``preset``'s robots walk under: ``settings`` (e.g.
    posture), then the preset's own (the thesis's mechanisms: no elevator reflex)."""
    return SimulatorConfig(**{**settings, **PRESETS[check_preset(preset)].simulator})


def synthesizers(preset: str, seeds: int, s: Setting) -> GaitSynthesizer:
    """``seeds`` untrained synthesizers (seeds 0..seeds-1) of setting ``s`` for
    ``preset``: the setting's reward, alpha and thresholds, then the preset's settings."""
    p = PRESETS[check_preset(preset)]
    cfg = SynthesizerConfig(
        garic=garic_config(s.alpha, garic=p.garic),
        swing_threshold=s.t21,
        stance_threshold=s.t_21,
        reward=s.reward,
        lift=p.lift,
        lift_margin=s.lift_margin if p.lift == "priority" else 0.0,
        **p.synthesizer,
    )
    return GaitSynthesizer(RobotConfig(), cfg, list(range(seeds)), start=s.start)


def _key(synth: GaitSynthesizer) -> tuple:
    r = registry  # the search learner's settings, as they are now
    return (synth.config.model_dump_json(), tuple(synth.seeds), r.SEARCH.model_dump_json(),
            tuple(r.ROLLOUT), (tuple(r.RESERVE[0]), r.RESERVE[1]),
            (tuple(r.STROKES[0]), r.STROKES[1]))  # fmt: skip


def _search_task(parts: tuple[tuple[str, tuple[int, ...]], ...], search_json: str,
                 rollout: tuple[int, int], reserve: tuple[tuple[float, ...], int],
                 strokes: tuple[tuple[float, ...], int],
                 ) -> list[Learnt]:  # fmt: skip
    """The learnt labels (B, legs, 3, 3), travel reserves (B,) and gait strokes (B,) of
    each part (config, seeds) of a task of ``prepare``, the parts searched in one batch:
    their configs differ in the reward and thresholds, which each robot keeps, and in
    the exploration scale, which no rollout of the search uses (exploration is off)."""
    robot = RobotConfig()
    synth = GaitSynthesizer.merged(  # each robot keeps its part's settings
        [GaitSynthesizer(robot, SynthesizerConfig.model_validate_json(c), list(p))
         for c, p in parts]
    )  # fmt: skip
    sizes = [len(part) for _, part in parts]
    cfg = SearchConfig.model_validate_json(search_json)
    improve(synth, cfg, steps=rollout[0], warmup=rollout[1], grid=reserve[0], starts=reserve[1],
            strokes=strokes[0], stroke_starts=strokes[1])  # fmt: skip
    ends = np.cumsum([0, *sizes])
    learnt = (synth.garic.asn.params, synth.travel_reserve, synth.stroke)
    return [
        (learnt[0][i:j].copy(), learnt[1][i:j].copy(), learnt[2][i:j].copy())
        for i, j in zip(ends[:-1], ends[1:], strict=True)
    ]


def prepare(seeds: int, settings: list[Setting], workers: int = WORKERS) -> None:
    """Run the search learner's searches for ``settings`` that this process has not
    run yet. Settings that differ only in their reward, thresholds and exploration
    scale search in one batch (a batch of many robots runs faster per robot); with ``workers`` > 1
    every search's seeds are split in halves, the halves on ``workers`` processes. A
    robot's search depends on its own seed and setting only, and batched arithmetic
    gives a robot the same bits in any batch of two or more (the searches' batches
    are), so the figures are the same either way."""
    todo: dict[tuple, GaitSynthesizer] = {}
    for s in settings:
        synth = synthesizers(DEFAULT, seeds, s)
        if _key(synth) not in _LEARNT:
            todo.setdefault(_key(synth), synth)
    groups: dict[str, list[tuple]] = {}
    for k, synth in todo.items():
        groups.setdefault(GaitSynthesizer.batch_key(synth.config), []).append(k)
    split = workers > 1
    tasks: list[tuple] = []
    owner: dict[tuple, tuple[tuple, int]] = {}  # (config, seeds) -> (its key, which half)
    for keys in groups.values():
        for h in (0, 1) if split else (0,):
            parts = []
            for k in keys:
                ss = todo[k].seeds
                half = (len(ss) + 1) // 2
                part = tuple((ss[:half], ss[half:])[h] if split else ss)
                if part:
                    parts.append((k[0], part))
                    owner[(k[0], part)] = (k, h)
            if parts:
                tasks.append((tuple(parts), *keys[0][2:]))
    got: dict[tuple, dict[int, Learnt]] = {k: {} for k in todo}

    def finish(task: tuple, learnt: list[Learnt]) -> None:
        for part, one in zip(task[0], learnt, strict=True):
            k, h = owner[part]
            got[k][h] = one

    executor = "processes" if workers > 1 and len(tasks) > 1 else "serial"
    run_tasks(_search_task, tasks, finish, executor=executor, workers=workers)
    for k, halves in got.items():
        labels, reserves, strokes = (
            np.concatenate(a) for a in zip(*(halves[h] for h in sorted(halves)), strict=True)
        )
        _LEARNT[k] = (labels, reserves, strokes)


def learnt() -> dict[tuple, Learnt]:
    """This process's search results (for ``adopt`` in another process)."""
    return dict(_LEARNT)


def adopt(results: dict[tuple, Learnt]) -> None:
    """Take search results ``learnt`` gave in another process as this one's."""
    _LEARNT.update(results)


def searched(seeds: int, s: Setting, explore: bool = False) -> GaitSynthesizer:
    """The search learner's synthesizers of setting ``s`` before any session: the
    learnt labels, travel reserves and gait strokes (``prepare``d, or learnt here),
    learning off, the GMM's exploration on only if ``explore``."""
    synth = synthesizers(DEFAULT, seeds, s)
    if _key(synth) not in _LEARNT:
        prepare(seeds, [s], workers=1)
    labels, reserve, stroke = _LEARNT[_key(synth)]
    synth.garic.asn.params[:] = labels
    synth.travel_reserve = reserve.copy()
    synth.stroke = stroke.copy()
    synth.learn, synth.explore = False, explore
    return synth


def trained(
    preset: str,
    seeds: int,
    s: Setting,
    sessions: int = 3,
    steps: int = 2000,
    explore: bool = False,
    progress: bool = False,
) -> tuple[GaitSynthesizer, list[list[SessionResult]]]:
    """The synthesizers after ``sessions`` sessions of ``steps`` steps, and the sessions'
    results[robot][session], on the preset's simulator settings (``sim_config``). The
    online presets: the GARIC learning through them; the search learner: ``searched``'s,
    learning off."""
    if online(preset):
        synth = synthesizers(preset, seeds, s)
    else:
        synth = searched(seeds, s, explore)
    return synth, train(synth, sessions, steps, sim_config=sim_config(preset), progress=progress)


def trained_all(
    preset: str,
    seeds: int,
    settings: list[Setting],
    sessions: int = 3,
    steps: int = 2000,
    explore: bool = False,
) -> list[list[list[SessionResult]]]:
    """``trained``'s session results for each of ``settings``; settings that can share a
    batch (``GaitSynthesizer.merged``: reward, thresholds and exploration scale may
    differ) train as one batch. Each robot's results are, bit for bit, what its
    setting's own batch gives, its traces keeping its own settings (``train``)."""
    synths = [
        synthesizers(preset, seeds, s) if online(preset) else searched(seeds, s, explore)
        for s in settings
    ]
    groups: list[list[int]] = []
    for i, sy in enumerate(synths):
        for g in groups:
            if GaitSynthesizer.merge_problem([synths[g[0]], sy]) is None:
                g.append(i)
                break
        else:
            groups.append([i])
    out: list[list[list[SessionResult]]] = [[] for _ in settings]
    for g in groups:
        parts = [synths[i] for i in g]
        res = train(GaitSynthesizer.merged(parts) if len(g) > 1 else parts[0], sessions, steps,
                    sim_config=sim_config(preset))  # fmt: skip
        at = 0
        for i, part in zip(g, parts, strict=True):
            mine = res[at : at + len(part.seeds)]
            at += len(part.seeds)
            out[i] = mine
    return out


def side_by_side(
    out: Path,
    preset: str,
    run: Callable[[Path, str, str], tuple[dict[str, Any], list[str]]],
    seeds: int,
    settings: list[Setting],
    workers: int = WORKERS,
) -> tuple[dict[str, Any], list[str]]:
    """A figure group's results and report for ``preset``: ``run(folder, preset, prefix)``
    (picklable: a module-level function or a partial of one) gives one preset's (res
    with ``claims``: [{"claim", "figure", "agrees"}], report lines naming its figures
    with ``prefix``, their folder relative to ``out``). An online preset alone: its
    results and report as they are. The search learner: it and the presets of
    ``BESIDE``, its figures in ``out`` and each other preset's in ``out/<name>``, a table
    of the claims side by side first, then the claims on which the two thesis presets
    differ; with ``workers`` > 1 the presets run one after the other on a process of
    their own meanwhile, while the searches of ``settings`` (``prepare``) and then the
    search learner's run take the others (the figures are the same either way)."""
    if online(preset):
        res, md = run(out, preset, "")
        p = PRESETS[preset]
        return {"learner": p.learner, "mechanisms": p.mechanisms, **res}, md
    for name in BESIDE:
        (out / name).mkdir(exist_ok=True)
    got: dict[str, tuple[dict[str, Any], list[str]]] = {}
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=1) as pool:
            jobs = {n: pool.submit(run, out / n, n, f"{n}/") for n in BESIDE}
            prepare(seeds, settings, workers)
            got[DEFAULT] = run(out, DEFAULT, "")
            got.update({n: job.result() for n, job in jobs.items()})
    else:
        prepare(seeds, settings, workers)
        got[DEFAULT] = run(out, DEFAULT, "")
        got.update({n: run(out / n, n, f"{n}/") for n in BESIDE})
    names = (DEFAULT, *BESIDE)
    alone, lib = BESIDE
    md = [
        f"Learners: the {TITLES[DEFAULT]}, the default, and beside it the "
        f"{TITLES[alone]} and the {TITLES[lib]} (`--learner NAME --mechanisms M` runs one "
        "alone). The search learner picks its gait stroke from a grid, learns the "
        "consequent labels on it by search on noise-free rollouts and then picks its travel "
        "reserve from a grid (experiment learning's, docs/garic.md), then walks these "
        "sessions with learning off. The thesis learner is the thesis's online GARIC under "
        "its joint lift; with the thesis's mechanisms alone it has no failure growth of "
        "sigma, plain eq. 2.11 (no output gating), no ground search, no elevator reflex, "
        "full-stroke tripods only; with the library's mechanisms these additions are on "
        "(docs/decisions/thesis-presets.md). The search learner's figures are in this "
        f"folder, the thesis learner's in `{alone}/` and `{lib}/`.",
        "",
        "| thesis claim | " + " | ".join(TITLES[n] for n in names) + " |",
        "|---|" + "---|" * len(names),
    ]
    claims = [got[n][0]["claims"] for n in names]
    for row in zip(*claims, strict=True):
        md.append(f"| {row[0]['claim']} | " + " | ".join(_verdict(c) for c in row) + " |")
    md += ["", *_differences(claims[1], claims[2])]
    for n in names:
        md += ["", f"## The {TITLES[n]}", "", *got[n][1]]
    return {"learner": registry.DEFAULT, "mechanisms": registry.DEFAULT_MECHANISMS,
            **{n: got[n][0] for n in names}}, md  # fmt: skip


def _verdict(c: dict[str, Any]) -> str:
    """A claim's table cell: the figure and whether it agrees."""
    return f"{c['figure']}: {'agrees' if c['agrees'] else 'does not agree'}"


def _differences(alone: list[dict[str, Any]], lib: list[dict[str, Any]]) -> list[str]:
    """The report's line on the claims whose verdict the thesis learner's two mechanisms
    differ on."""
    diff = [
        f"{a['claim'].split(':')[0]} (the thesis's mechanisms "
        f"{'agree' if a['agrees'] else 'do not agree'}, the library's "
        f"{'agree' if b['agrees'] else 'do not agree'})"
        for a, b in zip(alone, lib, strict=True)
        if a["agrees"] != b["agrees"]
    ]
    if not diff:
        return ["The thesis learner gives every claim the same verdict under both mechanisms."]
    return ["The thesis learner's verdicts under the two mechanisms differ on: "
            + "; ".join(diff) + "."]  # fmt: skip
