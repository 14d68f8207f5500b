"""The vertical-farm layout of SkyGrip-Pollinate-v0: benches, flower slots, aisles, home pad.

Figures only (numpy, no MuJoCo), world frame z up, metres. The layout is fixed
and documented, like a farm's floor plan, so agents may plan on it; which slots
hold flowers, and their heights, sizes and headings, are drawn per episode.

Top view (x right, y up; the room is |x|, |y| <= 3 m)::

    y = +2.75  ====== wall rack (no flowers) ======
    y = +2.05  - - - - outer aisle (lane) - - - - -
    y = +1.10  [######## bench 1 (two tiers) ########]   flowers on both long sides
    y =  0.00  - - - - central aisle (lane) - - - -    H = home pad (-2.4, 0)
    y = -1.10  [######## bench 0 (two tiers) ########]
    y = -2.05  - - - - outer aisle (lane) - - - - -
    y = -2.75  ====== wall rack (no flowers) ======
               x = -2.3 end corridor       x = +2.3 end corridor

Each bench is a double-sided tiered planter 3 m long: a lower tier (0.8 m deep,
top at 0.30 m) and, along its middle, an upper tier (0.24 m deep, top at 0.90 m).
Flowers stand in pots on the tiers, at the front edge of their side, and face the
aisle on that side (heading within +-25 deg of straight out). Lower-tier slots and
upper-tier slots are staggered along x, so no flower stands above another.
Touching a bench is a crash, like touching the room.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BENCH_CENTERS_Y = (-1.1, 1.1)  # m
BENCH_HALF_LENGTH = 1.5  # m, benches span |x| <= 1.5
#: (half-size x, y, z), centre z of each tier box (both span the bench's length).
LOWER_TIER = ((BENCH_HALF_LENGTH, 0.40, 0.15), 0.15)  # top at 0.30 m
UPPER_TIER = ((BENCH_HALF_LENGTH, 0.12, 0.45), 0.45)  # top at 0.90 m
LOWER_TOP = LOWER_TIER[1] + LOWER_TIER[0][2]
UPPER_TOP = UPPER_TIER[1] + UPPER_TIER[0][2]
LOWER_SLOTS_X = (-1.2, -0.4, 0.4, 1.2)  # m
UPPER_SLOTS_X = (-0.8, 0.0, 0.8)  # m
LOWER_STEM_OFFSET = 0.28  # m from the bench's centre line, toward its side
UPPER_STEM_OFFSET = 0.08  # m
POT_TOP = 0.14  # m above the surface a pot stands on (scene.POT_HALF_HEIGHT * 2)
STEM_LENGTH_RANGE = (0.35, 0.60)  # m, pot top to disc centre
HEADING_JITTER = math.radians(25.0)  # rad, flower heading about straight out
#: Lanes: the aisles' centre lines (y) and the end corridors (x), where transit is free.
AISLE_LANES_Y = (-2.05, 0.0, 2.05)  # m
END_CORRIDORS_X = (-2.3, 2.3)  # m
HOME_PAD = np.array([-2.4, 0.0, 0.0])  # m, the UAV starts above it
HOME_PAD_RADIUS = 0.25  # m
#: Free-standing flowers (layout="random") keep this far (horizontally) from the home pad.
HOME_CLEARANCE = 1.0  # m


@dataclass(frozen=True)
class Slot:
    """Where a flower can stand on a bench: its stem's foot, the surface, its side."""

    bench: int  # index into BENCH_CENTERS_Y
    side: int  # +1: faces +y, -1: faces -y
    tier: str  # "lower" or "upper"
    x: float  # m, along the bench

    @property
    def stem_xy(self) -> np.ndarray:
        offset = LOWER_STEM_OFFSET if self.tier == "lower" else UPPER_STEM_OFFSET
        return np.array([self.x, BENCH_CENTERS_Y[self.bench] + self.side * offset])

    @property
    def surface(self) -> float:
        """Height (m) of the tier top the pot stands on."""
        return LOWER_TOP if self.tier == "lower" else UPPER_TOP

    @property
    def outward_yaw(self) -> float:
        """Heading (rad) of straight out into the aisle."""
        return math.pi / 2 if self.side > 0 else -math.pi / 2


def slots() -> tuple[Slot, ...]:
    """Every flower slot of the farm, in a fixed order (28)."""
    out = []
    for bench in range(len(BENCH_CENTERS_Y)):
        for side in (-1, 1):
            out += [Slot(bench, side, "lower", x) for x in LOWER_SLOTS_X]
            out += [Slot(bench, side, "upper", x) for x in UPPER_SLOTS_X]
    return tuple(out)


def lane_of(y: float) -> float:
    """The aisle lane (y, m) nearest to ``y``."""
    return min(AISLE_LANES_Y, key=lambda lane: abs(lane - y))


def bench_boxes() -> list[tuple[np.ndarray, np.ndarray]]:
    """(centre, half-size) of every bench tier box, world, m."""
    boxes = []
    for cy in BENCH_CENTERS_Y:
        for half, cz in (LOWER_TIER, UPPER_TIER):
            boxes.append((np.array([0.0, cy, cz]), np.array(half)))
    return boxes


def inside_bench(point: np.ndarray, margin: float = 0.0) -> bool:
    """Whether ``point`` (world, m) lies within ``margin`` of a bench tier box."""
    p = np.asarray(point, dtype=float)
    return any(bool(np.all(np.abs(p - c) <= h + margin)) for c, h in bench_boxes())


def slot_error(point: np.ndarray, normal: np.ndarray) -> float:
    """How far (m) a flower's pollination point ``point`` with facing ``normal`` is from any slot.

    The horizontal distance to the nearest slot's disc-centre line, or ``inf`` if the
    normal faces away from that slot's side or the height is outside its tier's range
    (+-0.1 m). A perceived flower far from every slot is not a flower of this farm.
    """
    p = np.asarray(point, dtype=float)
    n = np.asarray(normal, dtype=float)
    best = math.inf
    for slot in slots():
        if n[1] * slot.side <= 0.0:
            continue
        low = slot.surface + POT_TOP + STEM_LENGTH_RANGE[0] - 0.1
        high = slot.surface + POT_TOP + STEM_LENGTH_RANGE[1] + 0.1
        if not low <= p[2] <= high:
            continue
        # The disc centre stands 3.5 cm in front of the stem's foot, along the normal.
        expected = slot.stem_xy + 0.04 * np.array([0.0, slot.side])
        best = min(best, float(np.linalg.norm(p[:2] - expected)))
    return best
