"""Parameter sweeps over many seeds, resumable, on local processes or a Dask cluster.

A grid file (TOML) lists parameter sets, explicitly and/or as a Cartesian product::

    sessions = 3            # defaults for every point (optional)
    steps = 2000

    [[point]]               # explicit points (thesis Fig. 5.1 rows, say)
    name = "E"
    alpha = 0.15
    swing_threshold = 0.1
    stance_threshold = -0.1

    [product]               # and/or every combination of these lists
    reward = ["speed", "margin"]
    alpha = [0.1, 0.15]

Each (point, seed) is one run: a synthesizer trained from random starts; its row has
the parameters and the outcome figures.  Every finished row is written at once, to its
own file, atomically; a rerun into the same folder skips finished rows, so an
interrupted sweep (Ctrl-C, a killed worker) loses no finished row and never leaves a
half-written one.  ``results.csv`` is rebuilt from the rows at the end.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import tomllib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from gaitsynth.errors import MAX_ROBOTS, MAX_STEPS, ConfigError, FileFormatError
from gaitsynth.experiments.parallel import run_tasks
from gaitsynth.fileio import atomic_write_text, read_text
from gaitsynth.garic.agent import GaricConfig
from gaitsynth.robot.config import format_validation_error
from gaitsynth.synth.synthesizer import SynthesizerConfig
from gaitsynth.task.rewards import CM_BOUND

PARAMS: dict[str, type] = {
    "alpha": float,
    "swing_threshold": float,
    "stance_threshold": float,
    "reward": str,
    "cm_bound": float,
    "sessions": int,
    "steps": int,
    "learning": bool,
}
DEFAULTS: dict[str, Any] = {
    "alpha": 0.15,
    "swing_threshold": 0.1,
    "stance_threshold": -0.1,
    "reward": "speed",
    "cm_bound": CM_BOUND,
    "sessions": 3,
    "steps": 2000,
    "learning": True,
}
OUTCOME = ("gait", "mean_speed", "mean_cm", "first_tripod_session", "tripod_sessions")


def _check(params: dict[str, Any], where: str) -> dict[str, Any]:
    out = dict(DEFAULTS)
    for k, v in params.items():
        if k == "name":
            continue
        if k not in PARAMS:
            raise ConfigError(f"{where}: unknown parameter {k!r} (expected {', '.join(PARAMS)})")
        t = PARAMS[k]
        if t is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if not isinstance(v, t) or (t is not bool and isinstance(v, bool)):
            raise ConfigError(f"{where}: {k} must be {t.__name__}, got {v!r}")
        out[k] = v
    if out["reward"] not in ("speed", "margin", "speed-margin"):
        raise ConfigError(f"{where}: unknown reward {out['reward']!r}")
    if not (1 <= out["sessions"] <= MAX_ROBOTS and 1 <= out["steps"] <= MAX_STEPS):
        raise ConfigError(
            f"{where}: sessions must be in 1..{MAX_ROBOTS} and steps in 1..{MAX_STEPS}"
        )
    if out["stance_threshold"] >= out["swing_threshold"]:
        raise ConfigError(f"{where}: stance_threshold must be below swing_threshold")
    try:  # every number finite and in its range, as the configurations say
        SynthesizerConfig(
            garic=GaricConfig(alpha=out["alpha"]),
            swing_threshold=out["swing_threshold"],
            stance_threshold=out["stance_threshold"],
            cm_bound=out["cm_bound"],
        )
    except ValidationError as exc:
        raise ConfigError(f"{where}: {format_validation_error(exc)}") from None
    return out


def load_grid(path: str | Path) -> list[dict[str, Any]]:
    """Parameter points of a grid file, each complete with defaults and a name."""
    p = Path(path)
    text = read_text(p, "grid file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise FileFormatError(f"grid file {p}: not valid TOML ({exc})") from None
    base = {k: v for k, v in data.items() if k not in ("point", "product")}
    points: list[dict[str, Any]] = []
    for i, pt in enumerate(data.get("point", [])):
        if not isinstance(pt, dict):
            raise FileFormatError(f"grid file {p}: [[point]] {i + 1} is not a table")
        q = _check({**base, **pt}, f"grid file {p}, point {i + 1}")
        q["name"] = str(pt.get("name", f"p{i + 1}"))
        points.append(q)
    prod = data.get("product")
    if prod is not None:
        if not isinstance(prod, dict) or not all(isinstance(v, list) and v for v in prod.values()):
            raise FileFormatError(f"grid file {p}: [product] values must be non-empty lists")
        keys = list(prod)
        for combo in itertools.product(*(prod[k] for k in keys)):
            params = dict(zip(keys, combo, strict=True))
            q = _check({**base, **params}, f"grid file {p}, product {params}")
            q["name"] = ",".join(f"{k}={v}" for k, v in params.items())
            points.append(q)
    if not points:
        raise FileFormatError(f"grid file {p}: no [[point]] and no [product]")
    return points


def row_id(point: dict[str, Any], seed: int) -> str:
    key = json.dumps({**{k: point[k] for k in PARAMS}, "seed": seed}, sort_keys=True)
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def run_one(point: dict[str, Any], seed: int) -> dict[str, Any]:
    """Train one synthesizer (one seed) at one point; its row."""
    from gaitsynth.garic.agent import GaricConfig
    from gaitsynth.robot.config import RobotConfig
    from gaitsynth.synth.synthesizer import GaitSynthesizer, SynthesizerConfig
    from gaitsynth.synth.training import train

    g = GaricConfig(alpha=point["alpha"])
    if not point["learning"]:
        g = g.model_copy(update={"beta": 0.0, "beta_h": 0.0, "eta": 0.0})
    cfg = SynthesizerConfig(
        garic=g,
        swing_threshold=point["swing_threshold"],
        stance_threshold=point["stance_threshold"],
        reward=point["reward"],
        cm_bound=point["cm_bound"],
    )
    synth = GaitSynthesizer(RobotConfig(), cfg, [seed])
    runs = train(synth, point["sessions"], point["steps"], window=min(500, point["steps"]))[0]
    tripods = [r.session + 1 for r in runs if r.gait == "tripod"]
    last = runs[-1]
    return {
        "row_id": row_id(point, seed),
        "point": point["name"],
        **{k: point[k] for k in PARAMS},
        "seed": seed,
        "gait": last.gait,
        "mean_speed": last.mean_speed,
        "mean_cm": last.mean_cm,
        "first_tripod_session": tripods[0] if tripods else "",
        "tripod_sessions": len(tripods),
    }


def _write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    cols = ["row_id", "point", *PARAMS, "seed", *OUTCOME]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols)
    w.writeheader()
    for r in sorted(rows, key=lambda r: (r["point"], r["seed"])):
        w.writerow(r)
    atomic_write_text(path, buf.getvalue())


def read_rows(out: Path) -> list[dict[str, Any]]:
    rows = []
    for f in sorted((out / "rows").glob("*.json")):
        rows.append(json.loads(f.read_text()))
    return rows


def sweep(
    points: list[dict[str, Any]],
    seeds: Iterable[int],
    out: Path,
    *,
    executor: str = "processes",
    workers: int = 2,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every (point, seed) not already in ``out``; returns all rows.

    ``executor``: "processes" (a local process pool of ``workers``), "local-cluster"
    (a Dask LocalCluster of ``workers`` processes) or "dask" (the cluster at
    ``scheduler``)."""
    rows_dir = out / "rows"
    rows_dir.mkdir(parents=True, exist_ok=True)
    tasks = [(p, s) for p in points for s in seeds]
    todo = [(p, s) for p, s in tasks if not (rows_dir / f"{row_id(p, s)}.json").exists()]
    done = len(tasks) - len(todo)

    def finish(row: dict[str, Any]) -> None:
        nonlocal done
        atomic_write_text(rows_dir / f"{row['row_id']}.json", json.dumps(row) + "\n")
        done += 1
        if progress:
            progress(done, len(tasks))

    run_tasks(run_one, todo, lambda _t, row: finish(row), executor=executor, workers=workers,
              scheduler=scheduler)  # fmt: skip
    rows = read_rows(out)
    wanted = {row_id(p, s) for p, s in tasks}
    rows = [r for r in rows if r["row_id"] in wanted]
    _write_csv(rows, out / "results.csv")
    return rows
