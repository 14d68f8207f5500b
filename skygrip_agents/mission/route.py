"""Routes between flowers: the farm's lanes (:mod:`skygrip_env.farm_layout`) or over the top.

World frame z up, metres. A route is a list of waypoints from the UAV's position
to a goal (the pre-standoff point of the next flower, where the one-flower expert
takes over), clear of the benches and of the other flowers:

* ``layout="farm"``: out to the nearest aisle lane, along the lanes and the end
  corridors (a shortest path on their graph), in along the goal's lane;
* ``layout="random"``: up to ``cruise_altitude`` (above every flower), across, and
  down onto the goal (free-standing flowers stand 1.2 m apart, so the goal's
  vertical is clear).

:class:`RouteFollower` turns a route into a carrot reference for MPPI.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from skygrip_env import ConfigError, check_choice, check_range
from skygrip_env import farm_layout as farm

__all__ = ["RouteFollower", "plan_route", "route_length"]

LAYOUTS = ("farm", "random")
#: Points with |x| beyond this are in an end corridor (past the benches' ends, with margin).
_CORRIDOR_X = farm.BENCH_HALF_LENGTH + 0.4


def _entry(point: np.ndarray) -> tuple[np.ndarray, tuple[tuple[float, float], tuple[float, float]]]:
    """Where ``point`` joins the lane graph (xy) and the graph segment it joins (two node xys)."""
    x, y = float(point[0]), float(point[1])
    if abs(x) >= _CORRIDOR_X:
        cx = farm.END_CORRIDORS_X[0] if x < 0 else farm.END_CORRIDORS_X[1]
        lanes = farm.AISLE_LANES_Y
        y = min(max(y, lanes[0]), lanes[-1])
        k = min(int(np.searchsorted(lanes, y, side="right")) - 1, len(lanes) - 2)  # lanes[k] <= y
        return np.array([cx, y]), ((cx, lanes[k]), (cx, lanes[k + 1]))
    lane = farm.lane_of(y)
    cx0, cx1 = farm.END_CORRIDORS_X
    return np.array([x, lane]), ((cx0, lane), (cx1, lane))


def _graph_edges() -> dict[tuple[float, float], list[tuple[float, float]]]:
    edges: dict[tuple[float, float], list[tuple[float, float]]] = {}

    def link(a, b):
        edges.setdefault(a, []).append(b)
        edges.setdefault(b, []).append(a)

    cx0, cx1 = farm.END_CORRIDORS_X
    lanes = farm.AISLE_LANES_Y
    for lane in lanes:
        link((cx0, lane), (cx1, lane))
    for cx in (cx0, cx1):
        for a, b in zip(lanes[:-1], lanes[1:], strict=True):
            link((cx, a), (cx, b))
    return edges


_EDGES = _graph_edges()


def _lane_path(start_xy: np.ndarray, start_seg, goal_xy: np.ndarray, goal_seg) -> list[np.ndarray]:
    """Shortest path (xy points) from ``start_xy`` on ``start_seg`` to ``goal_xy`` on ``goal_seg``."""
    start, goal = "start", "goal"
    edges = {node: list(nbrs) for node, nbrs in _EDGES.items()}
    edges[start] = list(start_seg)
    edges[goal] = []
    for node in goal_seg:
        edges[node] = edges[node] + [goal]
    if set(start_seg) == set(goal_seg):  # the same segment: straight along it
        edges[start].append(goal)
    pos = {node: np.asarray(node, float) for node in _EDGES}
    pos[start], pos[goal] = start_xy, goal_xy
    best = {start: 0.0}
    previous: dict = {}
    queue = [(0.0, 0, start)]
    counter = 1
    while queue:
        cost, _, node = heapq.heappop(queue)
        if node == goal:
            break
        if cost > best.get(node, math.inf):
            continue
        for nxt in edges[node]:
            c = cost + float(np.linalg.norm(pos[nxt] - pos[node]))
            if c < best.get(nxt, math.inf) - 1e-12:
                best[nxt] = c
                previous[nxt] = node
                heapq.heappush(queue, (c, counter, nxt))
                counter += 1
    path, node = [], goal
    while node != start:
        path.append(pos[node])
        node = previous[node]
    path.append(pos[start])
    return path[::-1]


def plan_route(start: np.ndarray, goal: np.ndarray, layout: str = "farm",
               cruise_altitude: float = 2.3) -> list[np.ndarray]:
    """Waypoints (world, m) from ``start`` to ``goal``, the last one ``goal`` itself.

    Both points must be where the UAV may fly (an aisle, a corridor, or, for
    ``layout="random"``, anywhere in the room). Heights: the route leaves at the
    start's height and flies the lanes at the goal's (farm), or at
    ``cruise_altitude`` (random).
    """
    check_choice("layout", layout, LAYOUTS)
    check_range("cruise_altitude", cruise_altitude, 0.5, 2.8)
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    if start.shape != (3,) or goal.shape != (3,):
        raise ConfigError(f"start and goal must be 3 numbers (m), got shapes {start.shape}, {goal.shape}")
    if layout == "random":
        up = max(cruise_altitude, start[2], goal[2])
        return [np.array([start[0], start[1], up]), np.array([goal[0], goal[1], up]), goal.copy()]
    start_xy, start_seg = _entry(start)
    goal_xy, goal_seg = _entry(goal)
    path = _lane_path(start_xy, start_seg, goal_xy, goal_seg)
    waypoints = [np.array([*path[0], start[2]])]
    waypoints += [np.array([*xy, goal[2]]) for xy in path[1:]]
    waypoints.append(goal.copy())
    return _dedupe(waypoints)


def _dedupe(points: list[np.ndarray], tol: float = 1e-6) -> list[np.ndarray]:
    out = [points[0]]
    for p in points[1:]:
        if np.linalg.norm(p - out[-1]) > tol:
            out.append(p)
    return out


def route_length(start: np.ndarray, waypoints: list[np.ndarray]) -> float:
    """Length (m) of the polyline from ``start`` through ``waypoints``."""
    points = [np.asarray(start, float), *waypoints]
    return float(sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:], strict=True)))


class RouteFollower:
    """A carrot on a polyline: the reference walks along at ``speed``, never more than
    ``lead`` (m) ahead of the UAV, and slows to ``end_speed`` over the last metre.

    Args:
        start: the UAV's position when the route begins (world, m).
        waypoints: the route (from :func:`plan_route`).
        speed: cruise speed, m/s.
        control_dt: time between calls, s.
        lead: farthest the reference runs ahead of the UAV, m.
    """

    def __init__(self, start: np.ndarray, waypoints: list[np.ndarray], speed: float, control_dt: float,
                 lead: float = 0.6, end_speed: float = 0.3) -> None:
        self.points = [np.asarray(start, float), *[np.asarray(w, float) for w in waypoints]]
        seg = [float(np.linalg.norm(b - a)) for a, b in zip(self.points[:-1], self.points[1:], strict=True)]
        self.cumulative = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(self.cumulative[-1])
        self.speed = check_range("speed", speed, 0.05, 5.0)
        self.control_dt = float(control_dt)
        self.lead = float(lead)
        self.end_speed = float(end_speed)
        self.s = 0.0  # m along the route

    def point(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and unit tangent at arc length ``s``."""
        s = min(max(s, 0.0), self.length)
        k = int(np.searchsorted(self.cumulative, s, side="right") - 1)
        k = min(max(k, 0), len(self.points) - 2)
        a, b = self.points[k], self.points[k + 1]
        span = self.cumulative[k + 1] - self.cumulative[k]
        tangent = (b - a) / span if span > 1e-9 else np.zeros(3)
        return a + tangent * (s - self.cumulative[k]), tangent

    def reference(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Next reference position (m) and velocity (m/s) for the UAV at ``p``."""
        remaining = self.length - self.s
        speed = min(self.speed, max(self.end_speed, self.speed * remaining))
        ahead, _ = self.point(self.s + speed * self.control_dt)
        if np.linalg.norm(ahead - p) <= self.lead or self.s <= 0.0:
            self.s = min(self.s + speed * self.control_dt, self.length)
        ref, tangent = self.point(self.s)
        vel = tangent * speed if self.s < self.length else np.zeros(3)
        return ref, vel

    @property
    def finished(self) -> bool:
        """The reference has reached the route's end."""
        return self.s >= self.length - 1e-9
