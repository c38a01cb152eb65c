"""Held-out evaluation and its scores, below every learner and study alike: a trained
synthesizer walks new random starts with learning and exploration off, and each walk is
scored after its first WARMUP steps (the walk from the start); gaits are counted as
``OUTCOMES``. ``agents``, ``experiments`` and ``benchmark`` score by these."""

from __future__ import annotations

from gaitsynth.analysis import sm_margin
from gaitsynth.synth.synthesizer import GaitSynthesizer
from gaitsynth.synth.training import SessionResult, train
from gaitsynth.task.rewards import CM_BOUND

STEPS = 2000  #: steps of a session, and of an evaluation walk
WARMUP = 500  #: evaluation steps not scored (the walk from the random start)

OUTCOMES = ("tripod", "other periodic", "irregular", "standing")


def outcome(name: str) -> str:
    """A gait's name as one of ``OUTCOMES``."""
    return {"tripod": "tripod", "tetrapod": "other periodic", "wave": "other periodic"}.get(
        name, name
    )


def distribution(results: list[list[SessionResult]], session: int = -1) -> dict[str, int]:
    """How many seeds end a session (default: the last) in each of ``OUTCOMES``."""
    d = dict.fromkeys(OUTCOMES, 0)
    for runs in results:
        d[outcome(runs[session].gait)] += 1
    return d


def evaluate(synth: GaitSynthesizer, starts: int = 1) -> list[SessionResult]:
    """One more session per robot and start with learning and exploration off, from each
    robot's next ``starts`` starts (B * starts results, robot-major), all in one batch
    (``GaitSynthesizer.copies``); ``synth`` itself is not touched."""
    if starts < 1:
        raise ValueError(f"starts must be >= 1, got {starts}")
    walk = synth.copies(starts)
    walk.learn, walk.explore = False, False
    return [runs[0] for runs in train(walk, 1, STEPS)]


def scores(results: list[SessionResult], cm_bound: float = CM_BOUND) -> dict[str, list[float]]:
    """Per walk, over the evaluation steps after WARMUP: mean reward, Cm, Sm margin, speed,
    and the share of steps with Cm >= ``cm_bound`` (m; the speed-margin reward's bound)."""
    keys = ("reward", "mean_cm", "mean_sm_margin", "speed", "cm_kept")
    out: dict[str, list[float]] = {k: [] for k in keys}
    for r in results:
        tr = r.trace
        out["reward"].append(float(tr.extras["reward"][WARMUP:].mean()))
        out["mean_cm"].append(float(tr.cm[WARMUP:].mean()))
        out["mean_sm_margin"].append(float(sm_margin(tr)[WARMUP:].mean()))
        out["speed"].append(float(tr.speed[WARMUP:].mean()))
        out["cm_kept"].append(float((tr.cm[WARMUP:] >= cm_bound).mean()))
    return out
