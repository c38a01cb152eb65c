"""Terrain: flat ground and seeded rough courses of surface segments (thesis section 4.4).

A course is flat ground (height 0) with rectangular *surface segments* laid on it:
each covers world x in [x, x + length) under the left feet, the right feet or both
(the thesis's tracks: walking straight along +x every foot stays on its side's), or a
rectangle anywhere in the plane (``y``, ``width``), and sets the ground there to
``height`` (m; negative is a hole).  Later segments win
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
    side = "left"               # "left", "right" or "both" (a whole track) ...
    # y = -0.30                 # ... or, instead of side, a rectangle in the plane:
    # width = 0.20              #     world y from y to y + width, m

Ground in the plane (``Terrain.ground``, a ``Heightfield``): every course is a height
h(x, y), piecewise constant on a rectilinear grid of the segments' edges; a course of
tracks has one y edge, 0 (y >= 0 the left track, y < 0 the right), so its heights are
its tracks' profiles, to the bit.  A course may instead be a uniform height grid with
its cell size (``Grid``), read from and written to a heightfield file (``.npz``, arrays
``format`` = "gaitsynth-heightfield/1", ``heights`` (ny, nx) m, ``cell`` m, ``origin``
(x0, y0) m, ``length`` m, optional ``name``, ``seed``, ``rough`` (start, end) m): holes
are depths down to -1 m, never NaN.  ``gaitsynth terrain --layout plane --cell C``
writes one.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    ValidationError,
    field_serializer,
    field_validator,
    model_serializer,
    model_validator,
)

from gaitsynth.errors import STRICT, ConfigError, FileFormatError
from gaitsynth.fileio import atomic_write_text, read_npz, read_text, save_npz
from gaitsynth.robot.config import format_validation_error

FORMAT = "gaitsynth-terrain/1"
GRID_FORMAT = "gaitsynth-heightfield/1"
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
#: the farthest a segment may lie from the course's centre line, m
MAX_WIDTH = 1_000.0
#: the most cells a height grid may have
MAX_CELLS = 20_000_000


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
    y: float | None = Field(
        None,
        ge=-MAX_WIDTH,
        le=MAX_WIDTH,
        description="start of the rectangle across the course, world y, m (None: the "
        "side's whole track)",
    )
    width: float | None = Field(
        None, gt=0, le=2 * MAX_WIDTH, description="extent along y, m (with y)"
    )

    @model_validator(mode="after")
    def _check(self) -> Segment:
        if (self.y is None) != (self.width is None):
            raise ValueError("a segment's y and width go together")
        if self.y is not None and self.side != "both":
            raise ValueError("a segment with y and width lies in the plane: leave side out")
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler: SerializerFunctionWrapHandler) -> dict:
        """A track segment's dump as it always was (no y, no width)."""
        return _drop_none(handler(self), ("y", "width"))

    def span_y(self) -> tuple[float, float]:
        """The world y it covers, [lo, hi) (a track: y >= 0 left, y < 0 right)."""
        if self.y is not None and self.width is not None:
            return self.y, self.y + self.width
        return {"left": (0.0, np.inf), "right": (-np.inf, 0.0), "both": (-np.inf, np.inf)}[
            self.side
        ]


class Grid(BaseModel):
    """A height grid with its cell size: ``heights[j, i]`` is the ground (m) over world
    x in [x0 + i cell, x0 + (i + 1) cell), y in [y0 + j cell, y0 + (j + 1) cell); beyond
    the grid the ground keeps its edge cells' heights. Holes are heights (down to
    ``PIT_DEPTH``), never NaN."""

    model_config = ConfigDict(frozen=True, extra="forbid", arbitrary_types_allowed=True)

    cell: float = Field(gt=0, le=10.0, description="cell size, m")
    origin: tuple[float, float] = Field(description="world x, y of cell (0, 0)'s corner, m")
    heights: np.ndarray

    @field_validator("heights", mode="before")
    @classmethod
    def _array(cls, v: object) -> object:
        """Nested lists (a JSON dump) as an array; anything else as given."""
        return np.asarray(v, dtype=float) if isinstance(v, list | tuple) else v

    @field_serializer("heights")
    def _heights(self, h: np.ndarray) -> list:
        return h.tolist()

    @model_validator(mode="after")
    def _check(self) -> Grid:
        h = self.heights
        if not isinstance(h, np.ndarray) or h.ndim != 2 or min(h.shape) < 1:
            raise ValueError("heights must be a 2-D array (rows along y, columns along x)")
        if h.size > MAX_CELLS:
            raise ValueError(f"a grid of {h.shape[0]} x {h.shape[1]} cells is over the "
                             f"{MAX_CELLS:,} cells a course may have")  # fmt: skip
        if not np.issubdtype(h.dtype, np.number) or np.issubdtype(h.dtype, np.complexfloating):
            raise ValueError(f"heights must be real numbers, got {h.dtype}")
        bad = ~np.isfinite(h)
        if bad.any():
            j, i = np.argwhere(bad)[0]
            raise ValueError(
                f"heights hold {int(bad.sum())} values that are not finite (first at row "
                f"{j}, column {i}: {h[j, i]}); a hole is a depth (>= {PIT_DEPTH} m), not NaN"
            )
        lo, hi = float(h.min()), float(h.max())
        if lo < PIT_DEPTH or hi > MAX_HEIGHT:
            raise ValueError(
                f"heights must lie in [{PIT_DEPTH}, {MAX_HEIGHT}] m, got {lo:g} .. {hi:g}"
            )
        if not all(np.isfinite(self.origin)):
            raise ValueError("origin must be finite")
        fixed = np.array(h, dtype=float)  # its own read-only copy
        fixed.setflags(write=False)
        object.__setattr__(self, "heights", fixed)
        return self

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Grid) and (self.cell, self.origin) == (
            other.cell, other.origin) and np.array_equal(self.heights, other.heights)  # fmt: skip

    def __hash__(self) -> int:
        return hash((self.cell, self.origin, self.heights.shape, self.heights.tobytes()))

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """The cells' inner edges along x (nx - 1,) and y (ny - 1,), m."""
        ny, nx = self.heights.shape
        x0, y0 = self.origin
        return x0 + self.cell * np.arange(1, nx), y0 + self.cell * np.arange(1, ny)


class Terrain(BaseModel):
    """A course: flat ground plus surface segments; immutable and vectorised look-ups."""

    model_config = STRICT

    name: str = "flat"
    seed: int | None = None
    length: float = Field(20.0, gt=0, le=MAX_COURSE, description="course length (goal line), m")
    rough_start: float | None = None
    rough_end: float | None = None
    segments: tuple[Segment, ...] = ()
    grid: Grid | None = None

    @model_serializer(mode="wrap")
    def _dump(self, handler: SerializerFunctionWrapHandler) -> dict:
        """A course of segments dumps as it always did (no grid)."""
        return _drop_none(handler(self), ("grid",))

    @model_validator(mode="after")
    def _check(self) -> Terrain:
        if self.grid is not None and self.segments:
            raise ValueError("a course is segments or a grid, not both")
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

    # ----- the ground --------------------------------------------------------------------
    @cached_property
    def ground(self) -> Heightfield:
        """The ground as a heightfield in the plane (read only; made once per course)."""
        if self.grid is not None:
            xs, ys = self.grid.edges()
            return Heightfield(xs, ys, self.grid.heights)
        return _heightfield(self.segments)

    def height_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height (m) at world (x, y)."""
        return self.ground.height(x, y)

    @property
    def on_tracks(self) -> bool:
        """True if the ground depends on world y only through its sign (the thesis's
        two tracks, or flat): what the side-keyed ``profile`` describes."""
        return self.grid is None and all(s.y is None for s in self.segments)

    # ----- profiles -----------------------------------------------------------------------
    def profile(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Breakpoints xs (K,) and heights hs (K+1,): h(x) = hs[searchsorted(xs, x, 'right')]
        on a track (``on_tracks`` courses only: a ground in the plane has no profile)."""
        if not self.on_tracks:
            raise ConfigError(f"course {self.name!r} covers the plane: it has no track "
                              "profile (use Terrain.ground)")  # fmt: skip
        return _profile(self.segments, side)

    def height(self, x: np.ndarray, left: np.ndarray) -> np.ndarray:
        """Ground height (m) at world x under a left (True) or right (False) foot, on its
        track (``on_tracks`` courses; in the plane: ``ground.height``): the heightfield's
        row y >= 0 or y < 0."""
        return self.ground.height(x, self._track_y(left))

    def max_height(self, a: np.ndarray, b: np.ndarray, left: np.ndarray) -> np.ndarray:
        """Highest ground (m) over world x in [min(a,b), max(a,b)] on a foot's track."""
        y = self._track_y(left)
        return self.ground.max_height(a, y, b, y)

    def _track_y(self, left: np.ndarray) -> np.ndarray:
        """A world y on each foot's track (0 left, -1 m right); ConfigError in the plane."""
        if not self.on_tracks:
            raise ConfigError(f"course {self.name!r} covers the plane: its ground has no "
                              "tracks (use Terrain.ground)")  # fmt: skip
        return np.where(np.asarray(left, dtype=bool), 0.0, -1.0)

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
                *([f"y = {s.y!r}", f"width = {s.width!r}"] if s.y is not None
                  else [f'side = "{s.side}"']),
            ]  # fmt: skip
        return "\n".join(lines) + "\n"

    def save(self, path: str | Path) -> Path:
        """Write the course atomically (temp file then rename): a height grid as a
        ``.npz`` heightfield file, segments as TOML (see the module docstring)."""
        p = Path(path)
        if p.suffix == ".npz":
            if self.grid is None:
                raise ConfigError(f"course {self.name!r} is segments: write it as .toml, or "
                                  "lower it to a grid first (Terrain.to_grid)")  # fmt: skip
            return save_npz(p, self.grid_arrays())
        if self.grid is not None:
            raise ConfigError(f"course {self.name!r} is a height grid: write it as .npz")
        return atomic_write_text(p, self.to_toml())

    def to_grid(self, cell: float, half_width: float = 1.0) -> Terrain:
        """The course as a height grid of ``cell`` (m) over x in [0, length] and y in
        [-half_width, half_width] (m), each cell the height at its centre."""
        if not 0 < cell <= 10.0:
            raise ConfigError(f"grid cell must be in (0, 10] m, got {cell:g}")
        if not 0 < half_width <= MAX_WIDTH:
            raise ConfigError(
                f"grid half width must be in (0, {MAX_WIDTH:g}] m, got {half_width:g}"
            )
        # Python floats: a huge count is inf, without NumPy's overflow warning
        cells = float(np.ceil(self.length / cell)) * float(np.ceil(2 * half_width / cell))
        if cells > MAX_CELLS:
            raise ConfigError(f"a {cell:g} m grid of this course has {cells:,.0f} cells, over "
                              f"the {MAX_CELLS:,} allowed: take a larger cell")  # fmt: skip
        grid = self.ground.sample(cell, (0.0, self.length), (-half_width, half_width))
        return self.model_copy(update={"segments": (), "grid": grid})

    def grid_arrays(self) -> dict[str, np.ndarray]:
        """The heightfield file's arrays (format ``GRID_FORMAT``)."""
        if self.grid is None:
            raise ConfigError(f"course {self.name!r} has no height grid")
        out = {"format": np.array(GRID_FORMAT), "name": np.array(self.name),
               "heights": self.grid.heights, "cell": np.array(self.grid.cell),
               "origin": np.array(self.grid.origin), "length": np.array(self.length)}  # fmt: skip
        if self.seed is not None:
            out["seed"] = np.array(self.seed)
        if self.rough_start is not None and self.rough_end is not None:
            out["rough"] = np.array([self.rough_start, self.rough_end])
        return out

    @classmethod
    def from_grid_arrays(cls, data: dict[str, np.ndarray], source: str = "<arrays>") -> Terrain:
        """A course from a heightfield file's arrays; FileFormatError naming ``source``."""
        fmt = data.get("format")
        if fmt is None or fmt.shape != () or str(fmt) != GRID_FORMAT:
            raise FileFormatError(f"heightfield file {source}: format must be {GRID_FORMAT!r}, "
                                  f"got {None if fmt is None else str(fmt)!r}")  # fmt: skip
        unknown = set(data) - {"format", "name", "heights", "cell", "origin", "length",
                               "seed", "rough"}  # fmt: skip
        if unknown:
            raise FileFormatError(f"heightfield file {source}: unknown arrays {sorted(unknown)}")
        for key in ("heights", "cell", "origin", "length"):
            if key not in data:
                raise FileFormatError(f"heightfield file {source}: no {key!r} array")
        try:
            fields: dict = {
                "name": str(data["name"]) if "name" in data else Path(source).stem,
                "length": float(data["length"]),
                "grid": Grid(
                    cell=float(data["cell"]),
                    origin=tuple(float(v) for v in data["origin"].reshape(-1)),
                    heights=data["heights"],
                ),  # fmt: skip
            }
            if "seed" in data:
                fields["seed"] = int(data["seed"])
            if "rough" in data:
                fields["rough_start"], fields["rough_end"] = (float(v) for v in data["rough"])
            return cls(**fields)
        except ValidationError as exc:
            raise FileFormatError(
                f"heightfield file {source}: {format_validation_error(exc)}"
            ) from None
        except (TypeError, ValueError) as exc:
            raise FileFormatError(f"heightfield file {source}: {exc}") from None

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
        """Read a course file: ``.npz`` a heightfield (``from_grid_arrays``), else TOML
        (``from_toml``); FileFormatError if missing or malformed."""
        p = Path(path)
        if p.suffix == ".npz":
            return cls.from_grid_arrays(read_npz(p, "heightfield file"), str(p))
        return cls.from_toml(read_text(p, "terrain file"), str(p))


def _drop_none(d: dict, keys: tuple[str, ...]) -> dict:
    """``d`` without those of ``keys`` whose value is None."""
    return {k: v for k, v in d.items() if not (k in keys and v is None)}


@dataclass(frozen=True)
class Heightfield:
    """Ground height in the plane, piecewise constant on a rectilinear grid:
    h(x, y) = heights[count(ys <= y), count(xs <= x)] (``searchsorted`` 'right'), m.

    ``xs`` (Kx,) and ``ys`` (Ky,) are the sorted cell edges, ``heights`` (Ky + 1,
    Kx + 1); the outer cells reach to infinity. A course of tracks has ys = (0,): row 0
    is the right track (y < 0), row 1 the left (y >= 0). Arrays read only."""

    xs: np.ndarray
    ys: np.ndarray
    heights: np.ndarray

    def __post_init__(self) -> None:
        if self.heights.shape != (self.ys.size + 1, self.xs.size + 1):
            raise ValueError(f"heights {self.heights.shape} do not fit {self.ys.size} y "
                             f"edges and {self.xs.size} x edges")  # fmt: skip

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height (m) at world (x, y) (arrays of one shape, or broadcastable)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return self.heights[np.searchsorted(self.ys, y, side="right"),
                            np.searchsorted(self.xs, x, side="right")]  # fmt: skip

    def max_height(
        self, x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray
    ) -> np.ndarray:
        """Highest ground (m) over the box spanned by (x0, y0) and (x1, y1), every cell
        it touches (a foot's path from the one to the other lies in it)."""
        x0, y0, x1, y1 = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                               for v in (x0, y0, x1, y1)))  # fmt: skip
        ia = np.searchsorted(self.xs, np.minimum(x0, x1), side="right")
        ib = np.searchsorted(self.xs, np.maximum(x0, x1), side="right")
        ja = np.searchsorted(self.ys, np.minimum(y0, y1), side="right")
        jb = np.searchsorted(self.ys, np.maximum(y0, y1), side="right")
        out = np.full(ia.shape, -np.inf)
        for k in np.ndindex(ia.shape):
            out[k] = self.heights[ja[k] : jb[k] + 1, ia[k] : ib[k] + 1].max()
        return out

    def sample(self, cell: float, x: tuple[float, float], y: tuple[float, float]) -> Grid:
        """The ground on a uniform grid of ``cell`` (m) over x and y ranges (m): each cell
        the height at its centre (looked up per column and per row: memory for the
        grid's heights alone)."""
        nx = max(1, int(np.ceil((x[1] - x[0]) / cell - 1e-9)))
        ny = max(1, int(np.ceil((y[1] - y[0]) / cell - 1e-9)))
        cols = np.searchsorted(self.xs, x[0] + cell * (np.arange(nx) + 0.5), side="right")
        rows = np.searchsorted(self.ys, y[0] + cell * (np.arange(ny) + 0.5), side="right")
        return Grid(cell=cell, origin=(x[0], y[0]), heights=self.heights[np.ix_(rows, cols)])


@lru_cache(maxsize=256)
def _heightfield(segments: tuple[Segment, ...]) -> Heightfield:
    """The segments lowered to a rectilinear grid, later segments over earlier ones."""
    xs = np.unique(np.array([v for s in segments for v in (s.x, s.x + s.length)], dtype=float))
    ys = np.unique(np.array([v for s in segments for v in s.span_y() if np.isfinite(v)]
                            + ([0.0] if any(s.y is None and s.side != "both"
                                            for s in segments) else []),
                            dtype=float))  # fmt: skip
    hs = np.zeros((ys.size + 1, xs.size + 1))
    if segments:
        mx, my = _mids(xs), _mids(ys)
        for s in segments:
            lo, hi = s.span_y()
            rows = (my >= lo) & (my < hi)
            cols = (mx >= s.x) & (mx < s.x + s.length)
            hs[np.ix_(rows, cols)] = s.height
    for a in (xs, ys, hs):
        a.setflags(write=False)
    return Heightfield(xs, ys, hs)


def _mids(edges: np.ndarray) -> np.ndarray:
    """A point inside each cell of sorted ``edges`` (K + 1 cells)."""
    if not edges.size:
        return np.zeros(1)
    return np.concatenate([[edges[0] - 1.0], (edges[:-1] + edges[1:]) / 2, [edges[-1] + 1.0]])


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
    width: tuple[float, float] | None = Field(
        None, description="extent along y in the plane layout, m (None: the length range)"
    )

    @model_validator(mode="after")
    def _check(self) -> KindSpec:
        (h0, h1), (l0, l1) = self.height, self.length
        if self.width is not None and not 0 < self.width[0] <= self.width[1] <= 100.0:
            raise ValueError("width range must lie in (0, 100] m, low first")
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
    density: float = Field(
        1.2,
        gt=0,
        le=100,
        description="segments per metre of rough section (tracks) or per square metre (plane)",
    )
    layout: Literal["tracks", "plane"] = Field(
        "tracks",
        description="segments on the left and right tracks (the thesis's, "
        "section 4.4) or rectangles anywhere in the plane",
    )
    half_width: float = Field(
        1.0, gt=0, le=100, description="plane layout: segments lie within |y| <= this, m"
    )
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
    if cfg.layout == "plane":
        return _rough_plane(seed, cfg, rng, kinds, w)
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
    return _course(f"rough-{seed}", seed, cfg, placed)


#: the plane layout's density that ``rough_plane`` uses, segments per square metre
PLANE_DENSITY = 2.0


def rough_plane(seed: int) -> Terrain:
    """A seeded rough course whose segments cover the plane (``TerrainConfig`` with
    layout "plane", ``PLANE_DENSITY``): what ``--terrain rough-plane`` walks."""
    return generate_rough_terrain(seed, TerrainConfig(layout="plane", density=PLANE_DENSITY))


def _rough_plane(
    seed: int, cfg: TerrainConfig, rng: np.random.Generator, kinds: list[str], w: np.ndarray
) -> Terrain:
    """``generate_rough_terrain``'s plane layout: ``density`` rectangles per square metre
    of the rough section (x from start to end, |y| <= half_width), none within ``gap`` of
    another."""
    start, end = cfg.start_flat, cfg.start_flat + cfg.rough_length
    hw = cfg.half_width
    n_target = int(round(cfg.density * cfg.rough_length * 2 * hw))
    placed: list[Segment] = []
    boxes: list[tuple[float, float, float, float]] = []
    attempts = 0
    while len(placed) < n_target and attempts < 50 * max(n_target, 1):
        attempts += 1
        kind = kinds[int(rng.choice(len(kinds), p=w / w.sum()))]
        spec = cfg.kinds[kind]
        length = float(rng.uniform(*spec.length))
        width = float(rng.uniform(*(spec.width or spec.length)))
        height = float(rng.uniform(*spec.height))
        if end - length <= start or width >= 2 * hw:
            continue
        x = float(rng.uniform(start, end - length))
        y = float(rng.uniform(-hw, hw - width))
        g = cfg.gap
        if any(x < b + g and a < x + length + g and y < d + g and c < y + width + g
               for a, b, c, d in boxes):  # fmt: skip
            continue
        boxes.append((x, x + length, y, y + width))
        placed.append(Segment(kind=kind, x=round(x, 4), length=round(length, 4),
                              height=round(height, 4), y=round(y, 4),
                              width=round(width, 4)))  # fmt: skip
    placed.sort(key=lambda s: (s.x, s.y))
    return _course(f"rough-plane-{seed}", seed, cfg, placed)


def _course(name: str, seed: int, cfg: TerrainConfig, placed: list[Segment]) -> Terrain:
    """A generated course: ``cfg``'s flat start, rough section and smooth end."""
    start, end = cfg.start_flat, cfg.start_flat + cfg.rough_length
    return Terrain(name=name, seed=seed, length=end + cfg.smooth_length, rough_start=start,
                   rough_end=end, segments=tuple(placed))  # fmt: skip
