"""Study: robots of other leg counts, and the rule base of the legs left after a loss
(thesis 6.1, 6.2; issue 41).

The default learner first: synthesizers of the hexapod searched by the search learner
(``gaitsynth.learners``' default, its registry settings) on a training ground with R1
lost at ``LOST_AT``, once without and once with ``leg_switch`` (each searched with its
own), paired by seed, each walking ``LOST_AT`` + ``AFTER`` steps from a held-out start,
learning off; on the kinematic model and on MuJoCo.

Then the online thesis learner's whole study. Five legs after a loss: synthesizers (the
online thesis learner under the library's mechanisms, speed reward) train ``SESSIONS``
sessions intact on flat ground, then each walks ``LOST_AT`` + ``AFTER`` steps from a
held-out start (the next draw of its start stream, which no session used) with R1 lost
at step ``LOST_AT``, learning on: once with the rule base of six legs throughout
(``leg_switch`` off, the default) and once switching to the rule base of the five legs
left, their working spaces re-spread (``leg_switch`` lost); the pair share the training
seed, the start and the course. Scores: mean speed over the steps after the loss.
Beside them: the same robots intact, and the fixed gaits of the five-legged robot that
the loss leaves (the legs left at their re-spread working spaces).

Other robots: ``RobotConfig.with_legs(5)`` and ``(8)`` train the same way on their own
rule bases and walk ``AFTER`` steps from held-out starts; the hexapod with two
non-adjacent legs lost (``TWO_LOST``) walks as above. All of it under the thesis's
joint lift (the issue's figures) and again under the priority lift; the five-legged
case also on MuJoCo (joint lift; skipped, and said so, without MuJoCo).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np

from gaitsynth import learners as registry
from gaitsynth.analysis import analyse_gait, stability_violations
from gaitsynth.errors import ConfigError
from gaitsynth.experiments.learners import DEFAULT, Setting, sim_config, synthesizers
from gaitsynth.gaits import FixedGaitController
from gaitsynth.gaits.patterns import fixed_gaits
from gaitsynth.physics.walk import mujoco_module, walk
from gaitsynth.robot.config import RobotConfig
from gaitsynth.robot.simulator import LegEvent, Simulator
from gaitsynth.robot.terrain import flat_terrain
from gaitsynth.runner import run
from gaitsynth.synth.legs_lost import remaining_robot, respread_shift, rules_without
from gaitsynth.synth.search_training import Ground, improve
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.synth.training import train
from gaitsynth.trace import Trace
from gaitsynth.viz.plots import gait_diagram, save_figure

PRESET = "thesis"  #: the online thesis learner under the library's mechanisms
SESSIONS, STEPS = 3, 2000  #: training: sessions of steps, intact, flat ground
LOST_AT = 500  #: the step R1 is lost at (thesis Fig. 5.13)
AFTER = 2000  #: steps walked after the loss (and by the other robots)
TWO_LOST = ("R1", "L3")  #: two non-adjacent legs (diagonally opposite), lost together
#: a robot keeps walking if its mean speed is at least this share of its intact speed
#: (``experiments.fig5_12.MOVING_SHARE``)
MOVING_SHARE = 0.2
#: gait names that name a periodic wave gait (``analysis.analyse_gait``)
NAMED = ("wave", "two-group", "three-group", "tripod", "tetrapod")


def _speed(trs: list[Trace], start: int) -> np.ndarray:
    return np.array([float(np.mean(t.speed[start:])) for t in trs])


def _gaits(trs: list[Trace], start: int) -> list[str]:
    return [analyse_gait(t, start=start).name for t in trs]


def _walk(
    synth: GaitSynthesizer, sim: Simulator, steps: int, switch: str, learn: bool = True
) -> list[Trace]:
    """A copy of ``synth`` (learning and exploring on, or off: ``learn``) with
    ``leg_switch`` = ``switch`` on ``sim``."""
    s = copy.deepcopy(synth)
    s.config = s.config.model_copy(update={"leg_switch": switch})
    s.learn, s.explore = learn, learn
    return list(run(sim, s, steps, batch=len(s.seeds)).traces)


def _fixed(robot: RobotConfig, cfg: Any, steps: int, start: int) -> dict[str, float]:
    """Mean speed (m/s, steps ``start`` on) of each fixed gait of ``robot``."""
    out = {}
    for name, p in fixed_gaits(robot).items():
        tr = run(Simulator(robot=robot, config=cfg), FixedGaitController(p), steps).traces[0]
        out[name] = float(np.mean(tr.speed[start:]))
    return out


def _one(synth: GaitSynthesizer, b: int) -> GaitSynthesizer:
    """Robot b of ``synth`` alone as its next walk would start it: its learnt networks,
    per-robot settings and the state of its start and exploration streams."""
    out = synth.robots(np.array([b]), [synth.seeds[b]])
    out.garic.load_state_dict({k: v[b : b + 1] for k, v in synth.garic.state_dict().items()})
    out.start_rngs[0].bit_generator.state = synth.start_rngs[b].bit_generator.state
    out.garic.rngs[0].bit_generator.state = synth.garic.rngs[b].bit_generator.state
    out.learn, out.explore = synth.learn, synth.explore
    return out


def _mujoco(
    hexapod: GaitSynthesizer | dict[str, GaitSynthesizer], seeds: int, cfg: Any, learn: bool = True
) -> dict[str, Any]:
    """The five-legged case on MuJoCo: each trained hexapod walks ``LOST_AT`` + ``AFTER``
    steps on physics (``physics.walk``, its defaults), R1 lost at ``LOST_AT``, learning
    on (or off: ``learn``), with the switch and without (``hexapod``: one synthesizer for
    both, or one per switch setting); falls and mean physical speed after the loss."""
    try:
        mujoco_module()
    except ConfigError as exc:
        return {"skipped": str(exc)}
    out: dict[str, Any] = {"seeds": seeds}
    lost = (LegEvent(leg="R1", step=LOST_AT),)
    for tag, switch in (("switch", "lost"), ("six_with_loss", "off")):
        falls, speeds = 0, []
        synth = hexapod[switch] if isinstance(hexapod, dict) else hexapod
        for b in range(seeds):
            s = _one(synth, b)
            s.config = s.config.model_copy(update={"leg_switch": switch})
            s.learn, s.explore = learn, learn
            r = walk(Simulator(config=cfg, events=lost), s, LOST_AT + AFTER)
            falls += int(r.fell)
            speeds.append(float(np.mean(r.trace.speed[LOST_AT:])) if r.trace else float("nan"))
        out[tag] = {"falls": falls, "speed": float(np.mean(speeds)), "per_seed": speeds}
    return out


def _searched(seeds: int, switch: str) -> GaitSynthesizer:
    """The default learner (search, its registry settings) trained for the task: its
    rollouts walk flat ground with R1 lost at ``LOST_AT`` (``search_training.Ground``)
    under ``leg_switch`` = ``switch``, from their own starts (``rollout_seed``: none is
    an evaluation start); then its robots' start streams skip ``SESSIONS`` draws (the
    evaluation starts where the thesis learner's do) and learning is off (the search
    learner's sessions)."""
    synth = synthesizers(DEFAULT, seeds, Setting())
    synth.config = synth.config.model_copy(update={"leg_switch": switch})
    r = registry
    ground = Ground(flat_terrain(), (LegEvent(leg="R1", step=LOST_AT),))
    improve(synth, r.SEARCH, steps=r.ROLLOUT[0], warmup=r.ROLLOUT[1], grid=r.RESERVE[0],
            starts=r.RESERVE[1], strokes=r.STROKES[0], stroke_starts=r.STROKES[1],
            grounds=[ground], sim_config=sim_config(DEFAULT))  # fmt: skip
    synth.skip_starts(SESSIONS)
    synth.learn, synth.explore = False, False
    return synth


def _default(out: Path, seeds: int) -> tuple[dict, list[str]]:
    """Five legs after R1 is lost under the default learner, trained for the task twice,
    paired by seed and start: without the switch (the six-legged rule base, the lost
    leg matching every label) and with it; each walks as trained (learning off)."""
    cfg = sim_config(DEFAULT)
    six = RobotConfig()
    synth = {sw: _searched(seeds, sw) for sw in ("off", "lost")}
    steps = LOST_AT + AFTER
    lost = (LegEvent(leg="R1", step=LOST_AT),)
    with_loss = _walk(synth["off"], Simulator(config=cfg, events=lost), steps, "off", False)
    switched = _walk(synth["lost"], Simulator(config=cfg, events=lost), steps, "lost", False)
    untrained = _walk(synth["off"], Simulator(config=cfg, events=lost), steps, "lost", False)
    intact = _walk(synth["off"], Simulator(config=cfg), steps, "off", False)
    five = _five(six, synth["lost"], cfg, switched, with_loss, intact, seeds)
    five["speed_switch_trained_without"] = float(np.mean(_speed(untrained, LOST_AT)))
    five["per_seed"]["speed_switch_trained_without"] = _speed(untrained, LOST_AT).tolist()
    pairs = (("five_switched", switched), ("five_six_rules", with_loss))
    figs = [save_figure(gait_diagram(trs[0], start=max(0, LOST_AT - 200)),
                        out / f"default_{name}_gait.png").name for name, trs in pairs]  # fmt: skip
    res = {"learner": DEFAULT, "five_after_loss": five,
           "five_after_loss_mujoco": _mujoco(synth, seeds, cfg, learn=False)}  # fmt: skip
    return res, figs


def _five(
    six: RobotConfig,
    synth: GaitSynthesizer,
    cfg: Any,
    switched: list[Trace],
    with_loss: list[Trace],
    intact: list[Trace],
    seeds: int,
) -> dict[str, Any]:
    """The five-legged figures of paired walks (R1 lost at ``LOST_AT``): with the switch,
    with the six-legged rule base, intact; and the fixed gaits of the five legs left."""
    sp_off, sp_on, sp_in = (_speed(t, LOST_AT) for t in (with_loss, switched, intact))
    gone = frozenset({"R1"})
    shift = respread_shift(six, gone)
    fixed5 = _fixed(remaining_robot(six, gone, shift), cfg, LOST_AT + AFTER, LOST_AT)
    best = max(fixed5, key=fixed5.get)
    grb = rules_without(six, gone, synth.config.tripod_strokes)
    late = LOST_AT + AFTER // 2
    return {
        "seeds": seeds,
        "better_than_six_with_loss": int(np.sum(sp_on > sp_off)),
        "speed": float(np.mean(sp_on)),
        "speed_six_with_loss": float(np.mean(sp_off)),
        "speed_best_fixed": fixed5[best],
        "speed_intact": float(np.mean(sp_in)),
        "best_fixed": best,
        "fixed": fixed5,
        "faster_than_best_fixed": int(np.sum(sp_on > fixed5[best])),
        "violations": int(sum(stability_violations(t) for t in switched)),
        "violations_six_with_loss": int(sum(stability_violations(t) for t in with_loss)),
        "per_seed": {
            "speed": sp_on.tolist(),
            "speed_six_with_loss": sp_off.tolist(),
            "speed_intact": sp_in.tolist(),
        },
        "gaits": _gaits(switched, late),
        "gaits_six_with_loss": _gaits(with_loss, late),
        "rules": grb[0].rules.n_rules if grb else None,
        "patterns": [p.name for p in grb[0].patterns] if grb else [],
        "shift": {n: float(x) for n, x in zip(six.leg_names, shift, strict=True) if x},
    }


def _trained(robot: RobotConfig, seeds: int, lift: str = "joint") -> GaitSynthesizer:
    base = synthesizers(PRESET, seeds, Setting()).config.model_copy(update={"lift": lift})
    synth = GaitSynthesizer(robot, base, list(range(seeds)))
    train(synth, SESSIONS, STEPS, sim_config=sim_config(PRESET))
    return synth


def legs(out: Path, seeds: int, terrains: int) -> tuple[dict, list[str]]:
    """The study's figures and report lines: the default learner's five legs after a
    loss first (``default_learner``), then the thesis learner's whole study under its
    lift (joint) and under the priority lift."""
    dflt, first = _default(out, seeds)
    res, figs = _legs(out, seeds, "joint", "")
    pri, more = _legs(out, seeds, "priority", "priority_")
    res["priority_lift"] = pri
    res["default_learner"] = dflt
    res["figures"] = first + figs + more
    md = _default_report(dflt, seeds) + ["", "## The thesis learner", ""]
    md += ["#" + x if x.startswith("## ") else x for x in _report(res, seeds, "joint")]
    mj = res["five_after_loss_mujoco"]
    md += ["", "### Five legs after R1 is lost, on MuJoCo", ""]
    md += _mujoco_lines(mj, seeds, "joint lift", ", learning on")
    deeper = ["##" + x if x.startswith("## ") else x for x in _report(pri, seeds, "priority")]
    md += ["", "### The same under the priority lift", "", *deeper]
    md += ["", "Gait diagrams (seed 0): " + ", ".join(f"![{g}]({g})" for g in res["figures"])]
    return res, md


def _legs(out: Path, seeds: int, lift: str, tag: str) -> tuple[dict, list[str]]:
    cfg = sim_config(PRESET)
    six = RobotConfig()
    hexapod = _trained(six, seeds, lift)
    mujoco = _mujoco(hexapod, seeds, cfg) if lift == "joint" else None
    figs: list[str] = []
    steps = LOST_AT + AFTER
    # ----- five legs after R1 is lost, paired
    lost = (LegEvent(leg="R1", step=LOST_AT),)
    with_loss = _walk(hexapod, Simulator(config=cfg, events=lost), steps, "off")
    switched = _walk(hexapod, Simulator(config=cfg, events=lost), steps, "lost")
    intact = _walk(hexapod, Simulator(config=cfg), steps, "lost")
    five = _five(six, hexapod, cfg, switched, with_loss, intact, seeds)
    sp_in = np.array(five["per_seed"]["speed_intact"])
    late = LOST_AT + AFTER // 2
    for name, trs in (("five_switched", switched), ("five_six_rules", with_loss)):
        figs.append(save_figure(gait_diagram(trs[0], start=max(0, LOST_AT - 200)),
                                out / f"{tag}{name}_gait.png").name)  # fmt: skip
    # ----- two non-adjacent legs lost
    two = tuple(LegEvent(leg=leg, step=LOST_AT) for leg in TWO_LOST)
    four_trs = _walk(hexapod, Simulator(config=cfg, events=two), steps, "lost")
    sp4 = _speed(four_trs, LOST_AT)
    gone4 = frozenset(TWO_LOST)
    grb4 = rules_without(six, gone4, hexapod.config.tripod_strokes)
    four = {
        "legs_lost": list(TWO_LOST),
        "seeds": seeds,
        "rule_base": "four-legged" if grb4 else "six-legged (no four-legged rule base)",
        "walking": int(np.sum((sp4 > 0) & (sp4 >= MOVING_SHARE * sp_in))),
        "speed": float(np.mean(sp4)),
        "violations": int(sum(stability_violations(t) for t in four_trs)),
        "gaits": _gaits(four_trs, late),
    }
    figs.append(save_figure(gait_diagram(four_trs[0], start=max(0, LOST_AT - 200)),
                            out / f"{tag}four_gait.png").name)  # fmt: skip
    robots: dict[str, Any] = {"4": four}
    # ----- robots built with five and eight legs
    for n in (5, 8):
        robot = RobotConfig.with_legs(n)
        synth = _trained(robot, seeds, lift)
        trs = _walk(synth, Simulator(robot=robot, config=cfg), AFTER, "lost")
        sp = _speed(trs, 0)
        names = _gaits(trs, AFTER // 2)
        fixed = _fixed(robot, cfg, AFTER, 0)
        robots[str(n)] = {
            "seeds": seeds,
            "rules": synth.rule_base.rules.n_rules,
            "speed": float(np.mean(sp)),
            "named_periodic": int(sum(g in NAMED for g in names)),
            "gaits": names,
            "violations": int(sum(stability_violations(t) for t in trs)),
            "fixed": fixed,
        }
        figs.append(save_figure(gait_diagram(trs[0], start=max(0, AFTER - 400)),
                                out / f"{tag}robot{n}_gait.png").name)  # fmt: skip
    res: dict[str, Any] = {"five_after_loss": five, "robots": robots}
    if mujoco is not None:
        res["five_after_loss_mujoco"] = mujoco
    return res, figs


def _mujoco_lines(mj: dict, seeds: int, who: str, tail: str = "") -> list[str]:
    """The MuJoCo table of five legs after the loss: falls and speeds, switch and not."""
    if "skipped" in mj:
        return [f"Not run: {mj['skipped']}."]
    return [
        f"The same trained robots ({who}), each alone on MuJoCo physics (its defaults), R1 "
        f"lost at step {LOST_AT}, {AFTER} steps after it{tail}.",
        "",
        "| | falls | mean speed after the loss (m/s) |",
        "|---|---|---|",
        f"| five-legged rule base (switch) | {mj['switch']['falls']}/{seeds} | "
        f"{mj['switch']['speed']:.4f} |",
        f"| six-legged rule base, R1 lost | {mj['six_with_loss']['falls']}/{seeds} | "
        f"{mj['six_with_loss']['speed']:.4f} |",
    ]


def _default_report(d: dict, seeds: int) -> list[str]:
    f = d["five_after_loss"]
    return [
        f"## The default learner ({d['learner']}), trained for the task",
        "",
        f"Hexapods of seeds 0..{seeds - 1} searched by the default learner (its registry "
        "settings, the priority lift, speed reward) on a training ground of flat ground "
        f"with R1 lost at step {LOST_AT}, from the search's own rollout starts; twice, "
        "paired by seed: once with the six-legged rule base throughout (`leg_switch` off) "
        "and once with the switch (`leg_switch` lost), each searched with its own setting. "
        f"Each then walks {LOST_AT + AFTER} steps from a held-out start (its start "
        f"stream after {SESSIONS} draws, which no rollout uses), learning off, R1 lost at "
        f"step {LOST_AT}; scores are mean speeds over the {AFTER} steps after the loss.",
        "",
        "| | mean speed (m/s) | stability violations | gaits (second half) |",
        "|---|---|---|---|",
        f"| five-legged rule base (switch, searched with it) | {f['speed']:.4f} | "
        f"{f['violations']} | {_count(f['gaits'])} |",
        f"| six-legged rule base, R1 lost | {f['speed_six_with_loss']:.4f} | "
        f"{f['violations_six_with_loss']} | {_count(f['gaits_six_with_loss'])} |",
        f"| switch on the robots searched without it | "
        f"{f['speed_switch_trained_without']:.4f} | | |",
        f"| intact (six legs; searched with the loss) | {f['speed_intact']:.4f} | | |",
        "",
        _verdict(f, seeds),
        "",
        "### On MuJoCo",
        "",
        *_mujoco_lines(d["five_after_loss_mujoco"], seeds, "the default learner, learning off"),
    ]


def _verdict(f: dict, seeds: int) -> str:
    """The paired verdict on the switch: against the six-legged base and the fixed gaits."""
    fixed = ", ".join(f"{k} {v:.4f}" for k, v in f["fixed"].items())
    return (
        f"Switch faster than the six-legged rule base in {f['better_than_six_with_loss']}/"
        f"{seeds} paired seeds (goal >= {int(np.ceil(0.9 * seeds))}); faster than the best "
        f"fixed gait of the five legs left ({f['best_fixed']}, {f['speed_best_fixed']:.4f} "
        f"m/s) in {f['faster_than_best_fixed']}/{seeds}, on the mean "
        f"{'yes' if f['speed'] > f['speed_best_fixed'] else 'no'}. Fixed gaits of the five "
        f"legs left (m/s): {fixed}."
    )


def _count(names: list[str]) -> str:
    return ", ".join(f"{g} {names.count(g)}" for g in sorted(set(names)))


def _report(res: dict, seeds: int, lift: str) -> list[str]:
    f, r = res["five_after_loss"], res["robots"]
    md = [
        f"Hexapods trained {SESSIONS} sessions x {STEPS} steps intact on flat ground (the "
        f"online thesis learner under the library's mechanisms, the {lift} lift, speed "
        "reward), then each "
        f"walks {LOST_AT + AFTER} steps from a held-out start, learning on, R1 lost at step "
        f"{LOST_AT}; scores are mean speeds over the {AFTER} steps after the loss. Paired: "
        "the same robot, start and course with the six-legged rule base throughout and "
        "with the switch to the rule base of the five legs left (their working spaces "
        f"re-spread: {f['shift']} m; {f['rules']} rules from {len(f['patterns'])} patterns).",
        "",
        "## Five legs after R1 is lost",
        "",
        "| | mean speed (m/s) | stability violations | gaits (second half) |",
        "|---|---|---|---|",
        f"| five-legged rule base (switch) | {f['speed']:.4f} | {f['violations']} | "
        f"{_count(f['gaits'])} |",
        f"| six-legged rule base, R1 lost | {f['speed_six_with_loss']:.4f} | "
        f"{f['violations_six_with_loss']} | {_count(f['gaits_six_with_loss'])} |",
        f"| intact (six legs) | {f['speed_intact']:.4f} | | |",
        "",
        _verdict(f, seeds),
        "",
        "## Two non-adjacent legs lost",
        "",
        f"{'+'.join(r['4']['legs_lost'])} lost at step {LOST_AT}; rule base after it: "
        f"{r['4']['rule_base']}. Walking (mean speed >= {MOVING_SHARE:.0%} of intact): "
        f"{r['4']['walking']}/{seeds}, mean speed {r['4']['speed']:.4f} m/s, stability "
        f"violations {r['4']['violations']}; gaits: {_count(r['4']['gaits'])}.",
        "",
        "## Robots of five and eight legs",
        "",
        "| legs | rules | mean speed (m/s) | named periodic gait | gaits (second half) | "
        "violations | fixed gaits (m/s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in ("5", "8"):
        x = r[n]
        fx = ", ".join(f"{k} {v:.4f}" for k, v in x["fixed"].items())
        md.append(f"| {n} | {x['rules']} | {x['speed']:.4f} | {x['named_periodic']}/{seeds} | "
                  f"{_count(x['gaits'])} | {x['violations']} | {fx} |")  # fmt: skip
    return md
