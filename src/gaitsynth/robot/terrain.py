"""Terrain: flat ground and seeded rough courses of surface segments (thesis section 4.4).

A course is flat ground (height 0) with rectangular *surface segments* laid on it:
each covers world x in [x, x + length) under the left feet, the right feet or both
(the robot walks straight along +x, so every foot stays on its side's track) and
sets the ground there to ``height`` (m; negative is a hole).  Later segments win
where segments overlap.  Seven kinds, sized so that only leg tips meet them:

=============  ===============================================================
kind           meaning (default generator ranges, for the default robot)
=============  ===============================================================
bump_low       low hill, +0.01..+0.03 m, 0.05..0.25 m long
bump_high      high hill, +0.04..+0.07 m (below the swing clearance)
hole_shallow   shallow hole, -0.01..-0.04 m (reachable in both postures)
hole_deep      deep hole, -0.06..-0.09 m (reachable only in the lowered posture)
pit            hole deeper than any leg reaches (-1 m), 0.08..0.20 m long
step_up        raised plateau, +0.02..+0.04 m, 0.5..1.0 m long
step_down      sunken plateau, -0.02..-0.04 m, 0.5..1.0 m long
=============  ===============================================================

File format (TOML, written by hand or by ``gaitsynth terrain``)::

    format = "gaitsynth-terrain/1"
    name = "my course"          # optional
    seed = 7                    # optional: the generator seed it came from
    rough_start = 2.0           # optional, m: where the rough section begins
    rough_end = 10.0            # optional, m: where smooth ground begins again
    length = 16.0               # m: course length (the goal line)

    [[segment]]
    kind = "pit"                # one of the seven kinds above
    x = 3.20                    # m, start of the segment
    length = 0.15               # m
    height = -1.0               # m, ground height over the segment
    side = "left"               # "left", "right" or "both"
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, Field, ValidationError, model_validator

from gaitsynth.errors import STRICT, ConfigError, FileFormatError
from gaitsynth.fileio import atomic_write_text
from gaitsynth.robot.config import format_validation_error

FORMAT = "gaitsynth-terrain/1"
SEGMENT_KINDS: tuple[str, ...] = (
    "bump_low",
    "bump_high",
    "hole_shallow",
    "hole_deep",
    "pit",
    "step_up",
    "step_down",
)
Side = Literal["left", "right", "both"]
#: Ground height used for holes deeper than any leg reaches, m.
PIT_DEPTH = -1.0
#: the highest ground a segment may have, m
MAX_HEIGHT = 1.0
#: the longest course, m
MAX_COURSE = 10_000.0


class Segment(BaseModel):
    """One rectangular surface segment of a course."""

    model_config = STRICT

    kind: Literal[
        "bump_low", "bump_high", "hole_shallow", "hole_deep", "pit", "step_up", "step_down"
    ]
    x: float = Field(ge=0, le=MAX_COURSE, description="start of the segment, world x, m")
    length: float = Field(gt=0, le=MAX_COURSE, description="extent along x, m")
    height: float = Field(
        ge=PIT_DEPTH, le=MAX_HEIGHT, description="ground height over the segment, m"
    )
    side: Side = "both"


class Terrain(BaseModel):
    """A course: flat ground plus surface segments; immutable and vectorised look-ups."""

    model_config = STRICT

    name: str = "flat"
    seed: int | None = None
    length: float = Field(20.0, gt=0, le=MAX_COURSE, description="course length (goal line), m")
    rough_start: float | None = None
    rough_end: float | None = None
    segments: tuple[Segment, ...] = ()

    @model_validator(mode="after")
    def _check(self) -> Terrain:
        if (self.rough_start is None) != (self.rough_end is None):
            raise ValueError("rough_start and rough_end go together")
        if self.rough_start is not None and self.rough_end is not None:
            if not self.rough_start <= self.rough_end:
                raise ValueError("rough_start must not exceed rough_end")
            if self.rough_start < 0 or self.rough_end > self.length + 1e-9:
                raise ValueError("the rough section must lie inside the course (0..length)")
        for k, s in enumerate(self.segments):
            if s.x + s.length > self.length + 1e-9:
                raise ValueError(
                    f"segment {k} ({s.kind} at x = {s.x:g} m, {s.length:g} m long) ends past "
                    f"the course's length {self.length:g} m"
                )
        return self

    # ----- profiles -----------------------------------------------------------------------
    def profile(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Breakpoints xs (K,) and heights hs (K+1,): h(x) = hs[searchsorted(xs, x, 'right')]."""
        return _profile(self.segments, side)

    def profiles(self) -> Profiles:
        """The left and the right ``profile``, for ``ground_height``."""
        return self.profile("left"), self.profile("right")

    def height(self, x: np.ndarray, left: np.ndarray) -> np.ndarray:
        """Ground height (m) at world x under a left (True) or right (False) foot."""
        return ground_height(self.profiles(), x, left)

    def max_height(self, a: np.ndarray, b: np.ndarray, left: np.ndarray) -> np.ndarray:
        """Highest ground (m) over world x in [min(a,b), max(a,b)] on a foot's track."""
        lo, hi, left = track_span(a, b, left)
        out = np.empty(lo.shape)
        for flag, side in ((True, "left"), (False, "right")):
            xs, hs = self.profile(side)
            m = left == flag
            ia = np.searchsorted(xs, lo[m], side="right")
            ib = np.searchsorted(xs, hi[m], side="right")
            out[m] = highest(hs.__getitem__, ia, ib)
        return out

    @property
    def has_pits(self) -> bool:
        return any(s.kind == "pit" for s in self.segments)

    # ----- files --------------------------------------------------------------------------
    def to_toml(self) -> str:
        """The course as the TOML text of its file format (see the module docstring)."""
        lines = [f'format = "{FORMAT}"', f"name = {_toml_str(self.name)}"]
        if self.seed is not None:
            lines.append(f"seed = {self.seed}")
        if self.rough_start is not None:
            lines.append(f"rough_start = {self.rough_start!r}")
            lines.append(f"rough_end = {self.rough_end!r}")
        lines.append(f"length = {self.length!r}")
        for s in self.segments:
            lines += [
                "",
                "[[segment]]",
                f'kind = "{s.kind}"',
                f"x = {s.x!r}",
                f"length = {s.length!r}",
                f"height = {s.height!r}",
                f'side = "{s.side}"',
            ]
        return "\n".join(lines) + "\n"

    def save(self, path: str | Path) -> Path:
        """Write the course as TOML, atomically (temp file then rename)."""
        return atomic_write_text(Path(path), self.to_toml())

    @classmethod
    def from_toml(cls, text: str, source: str = "<string>") -> Terrain:
        """A course from TOML text; FileFormatError naming ``source`` and the field."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise FileFormatError(f"terrain file {source}: not valid TOML ({exc})") from None
        fmt = data.pop("format", None)
        if fmt != FORMAT:
            raise FileFormatError(f"terrain file {source}: format must be {FORMAT!r}, got {fmt!r}")
        data["segments"] = tuple(data.pop("segment", ()))
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            raise FileFormatError(
                f"terrain file {source}: {format_validation_error(exc)}"
            ) from None

    @classmethod
    def load(cls, path: str | Path) -> Terrain:
        """Read a course file (``from_toml``); FileFormatError if missing or malformed."""
        p = Path(path)
        try:
            text = p.read_text()
        except FileNotFoundError:
            raise FileFormatError(f"terrain file {p}: no such file") from None
        except (UnicodeDecodeError, IsADirectoryError) as exc:
            raise FileFormatError(f"terrain file {p}: cannot be read ({exc})") from None
        return cls.from_toml(text, str(p))


@lru_cache(maxsize=256)
def _profile(segments: tuple[Segment, ...], side: str) -> tuple[np.ndarray, np.ndarray]:
    segs = [s for s in segments if s.side in (side, "both")]
    xs = np.unique(np.array([v for s in segs for v in (s.x, s.x + s.length)], dtype=float))
    hs = np.zeros(len(xs) + 1)
    if len(xs):
        mids = np.concatenate([[xs[0] - 1.0], (xs[:-1] + xs[1:]) / 2, [xs[-1] + 1.0]])
        for s in segs:  # later segments override earlier ones
            hs[(mids >= s.x) & (mids < s.x + s.length)] = s.height
    xs.setflags(write=False)
    hs.setflags(write=False)
    return xs, hs


#: a course's left and right (breakpoints, heights), as ``Terrain.profile`` gives them
Profiles = tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def ground_height(profiles: Profiles, x: np.ndarray, left: np.ndarray) -> np.ndarray:
    """Ground height (m) at world x under a left (True) or right (False) foot, on a
    course's ``Terrain.profiles`` (which a caller that looks up often may keep: the
    profiles' cache is keyed by the course's segments, hashed at every look-up)."""
    x = np.asarray(x, dtype=float)
    left = np.asarray(left, dtype=bool)
    if left.shape != x.shape:
        left = np.broadcast_to(left, x.shape)
    (xl, hl), (xr, hr) = profiles
    return np.where(left, hl[np.searchsorted(xl, x, side="right")],
                    hr[np.searchsorted(xr, x, side="right")])  # fmt: skip


def track_span(
    a: np.ndarray, b: np.ndarray, left: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """[min(a, b), max(a, b)] (float arrays) and ``left`` broadcast to their shape."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    return lo, hi, np.broadcast_to(np.asarray(left, dtype=bool), lo.shape)


def highest(
    height_at: Callable[[np.ndarray], np.ndarray], ia: np.ndarray, ib: np.ndarray
) -> np.ndarray:
    """The highest of ``height_at(i)`` over the profile intervals i = ia..ib (each entry
    its own range)."""
    best = height_at(ia)
    for k in range(1, int((ib - ia).max()) + 1 if ia.size else 1):
        best = np.maximum(best, height_at(np.minimum(ia + k, ib)))
    return best


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def flat_terrain(length: float = 20.0) -> Terrain:
    """Flat ground of a given course length, m."""
    return Terrain(name="flat", length=length)


class KindSpec(BaseModel):
    """Generator ranges for one segment kind: height and length (m), and its weight."""

    model_config = STRICT

    height: tuple[float, float]
    length: tuple[float, float]
    weight: float = Field(1.0, ge=0, le=1e6)

    @model_validator(mode="after")
    def _check(self) -> KindSpec:
        (h0, h1), (l0, l1) = self.height, self.length
        if not PIT_DEPTH <= h0 <= h1 <= MAX_HEIGHT:
            raise ValueError(f"height range must lie in [{PIT_DEPTH}, {MAX_HEIGHT}] m, low first")
        if not 0 < l0 <= l1 <= 100.0:
            raise ValueError("length range must lie in (0, 100] m, low first")
        return self


def _default_kinds() -> dict[str, KindSpec]:
    return {
        "bump_low": KindSpec(height=(0.01, 0.03), length=(0.05, 0.25)),
        "bump_high": KindSpec(height=(0.04, 0.07), length=(0.05, 0.25)),
        "hole_shallow": KindSpec(height=(-0.04, -0.01), length=(0.05, 0.25)),
        "hole_deep": KindSpec(height=(-0.09, -0.06), length=(0.05, 0.20)),
        "pit": KindSpec(height=(PIT_DEPTH, PIT_DEPTH), length=(0.08, 0.20)),
        "step_up": KindSpec(height=(0.02, 0.04), length=(0.5, 1.0), weight=0.5),
        "step_down": KindSpec(height=(-0.04, -0.02), length=(0.5, 1.0), weight=0.5),
    }


class TerrainConfig(BaseModel):
    """Parameters of the rough-course generator (defaults suit the default robot)."""

    model_config = STRICT

    start_flat: float = Field(
        2.0, ge=0, le=1000, description="smooth ground before the rough part, m"
    )
    rough_length: float = Field(8.0, gt=0, le=1000, description="length of the rough section, m")
    smooth_length: float = Field(8.0, ge=0, le=1000, description="smooth ground after it, m")
    density: float = Field(1.2, gt=0, le=100, description="segments per metre of rough section")
    side_weights: tuple[float, float, float] = Field(
        (0.4, 0.3, 0.3), description="probabilities of both / left / right"
    )
    kinds: dict[str, KindSpec] = Field(default_factory=_default_kinds)
    gap: float = Field(
        0.05, ge=0, le=10, description="minimum free ground between segments on a track, m"
    )

    @model_validator(mode="after")
    def _check(self) -> TerrainConfig:
        unknown = set(self.kinds) - set(SEGMENT_KINDS)
        if unknown:
            raise ValueError(f"unknown segment kinds {sorted(unknown)}")
        if sum(k.weight for k in self.kinds.values()) <= 0:
            raise ValueError("segment kind weights must not all be zero")
        if min(self.side_weights) < 0 or sum(self.side_weights) <= 0:
            raise ValueError("side_weights must be non-negative and not all zero")
        return self


def generate_rough_terrain(seed: int, config: TerrainConfig | None = None) -> Terrain:
    """A seeded course: flat start, rough section of random segments, smooth end.

    Same seed and configuration, same course.  Segments on one track never overlap
    and keep ``gap`` of flat ground between them.
    """
    if seed < 0:
        raise ConfigError(f"terrain seed must be >= 0, got {seed}")
    cfg = config or TerrainConfig()
    rng = np.random.default_rng(seed)
    kinds = [k for k in SEGMENT_KINDS if k in cfg.kinds]
    w = np.array([cfg.kinds[k].weight for k in kinds])
    sw = np.array(cfg.side_weights, dtype=float)
    start, end = cfg.start_flat, cfg.start_flat + cfg.rough_length
    n_target = int(round(cfg.density * cfg.rough_length))
    placed: list[Segment] = []
    tracks: dict[str, list[tuple[float, float]]] = {"left": [], "right": []}
    attempts = 0
    while len(placed) < n_target and attempts < 50 * max(n_target, 1):
        attempts += 1
        kind = kinds[int(rng.choice(len(kinds), p=w / w.sum()))]
        spec = cfg.kinds[kind]
        side = ("both", "left", "right")[int(rng.choice(3, p=sw / sw.sum()))]
        length = float(rng.uniform(*spec.length))
        height = float(rng.uniform(*spec.height))
        if end - length <= start:
            continue
        x = float(rng.uniform(start, end - length))
        sides = ("left", "right") if side == "both" else (side,)
        if any(x < b + cfg.gap and a < x + length + cfg.gap for s in sides for a, b in tracks[s]):
            continue
        for s in sides:
            tracks[s].append((x, x + length))
        placed.append(
            Segment(
                kind=kind,
                x=round(x, 4),
                length=round(length, 4),
                height=round(height, 4),
                side=side,
            )
        )
    placed.sort(key=lambda s: s.x)
    return Terrain(
        name=f"rough-{seed}",
        seed=seed,
        length=end + cfg.smooth_length,
        rough_start=start,
        rough_end=end,
        segments=tuple(placed),
    )
