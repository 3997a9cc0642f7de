"""The partition of a fixed set of sensors, kept up to date as the robots move.

The sensors never move, the robots move a little per tick, and with static sources and no noise
the readings never change. :class:`PartitionTracker` keeps, per sensor, a certificate of how far
the robots may still move before the sensor could change cell, re-decides only the sensors whose
certificate ran out (or, on a grid, reads the cells off the Voronoi ridges), and updates the
cell moments by the sensors that changed cell; the brute-force rule's assignment, exactly.
"""

from __future__ import annotations

import math

import numpy as np

from masnet_mj.partition.cells import Partition, centroids_from_moments
from masnet_mj.partition.moments import N_MOMENTS, cell_moves, cell_sums, moment_weights
from masnet_mj.partition.nearest import (
    BRUTE_FORCE_MAX_ROBOTS,
    TIE_RTOL,
    nearest_three_kdtree,
    nearest_two,
)
from masnet_mj.partition.raster import SensorGrid, grid_assignment
from masnet_mj.partition.regions import FEW_ROBOTS, Regions, two_largest_sum, two_largest_sum_py
from masnet_mj.voronoi_ridges import RidgeMemo

# The tracker's cell moments are updated incrementally in floating point; every this many
# updates they are summed afresh, so rounding never accumulates over a long run.
_REFRESH_EVERY = 256
# Up to this many sensors changing cell, ufunc.at moves their moments faster than a bincount.
_FEW_MOVES = 64
# With one region, the due sensors are looked for among the candidates of a scan that reached
# this many ticks' spending ahead (at the last tick's rate); see PartitionTracker._due.
_HORIZON_TICKS = 4.0


class PartitionTracker:
    """The partition of a fixed set of sensors, kept up to date as the robots move.

    Why it is exact: a sensor's *margin* is the distance to its second-nearest robot minus the
    distance to its nearest. Moving robot i by d_i changes its distances by at most d_i, so a
    margin, decided by two different robots, shrinks by at most the sum of the two largest d_i.
    The tracker adds that up over the updates into a *budget* and stores, per sensor,
    ``key = margin + budget`` from the update that last decided it. While ``key - budget``
    exceeds a rounding tolerance the sensor still has a unique nearest robot, the one it had;
    only the others are re-decided, by the brute-force rule (a near-tie: at every update).

    With many robots one fast robot would spend every sensor's budget, so the budget is kept per
    *region* of a grid over the sensors, and a region counts (twice) the largest step of the
    robots in it or in the 8 regions around it, before or after the step. A robot further away
    is at least ``reach`` (one region's side) from every sensor of the region, so it cannot
    come nearer than a sensor's nearest robot while ``reach`` minus the nearest distance has
    not run out either; the stored margin is the smaller of the two. Few robots use one region.

    Re-deciding a sensor: up to 32 robots, the brute force over all of them. With more, the
    sensor's last two nearest robots are measured again first, and only when a third robot
    could be nearer than both (see :meth:`_decide_by_pairs`) does a KD-tree of the robots
    decide it; a KD-tree's near-ties go to the brute force.

    Sensors on a grid, with more than 32 robots, are assigned afresh at every update from the
    robots' Voronoi ridges (:mod:`~masnet_mj.partition.raster`, the same assignment) unless the
    diagram is unsound: with robots packed in a corner of a large arena no certificate lasts.

    The cell moments (:mod:`~masnet_mj.partition.moments`, from ``origin``) follow the sensors
    that changed cell when the readings are static, and are summed afresh otherwise.

    Args:
        sensors: Sensor positions q_j, fixed for the tracker's life. Shape (m, 2) [m].
        cell_area: Delta A [m^2].
        static_readings: Readings that never change (static sources, no noise), or None when
            every :meth:`update` brings its own. Shape (m,) [density].
        origin: Origin of the moments' coordinates; the arena centre keeps the second moment
            small, so H1 from moments keeps its precision. Shape (2,) [m].
        raster: Assign sensors on a grid from the Voronoi ridges with more than 32 robots
            (False: always by certificates, as the tests of that path need).
        ridge_memo: The run's memo of the robots' Voronoi ridges, which the tick's policy
            reads again (:class:`~masnet_mj.voronoi_ridges.RidgeMemo`); None: computed here.
    """

    def __init__(
        self,
        sensors: np.ndarray,
        cell_area: float,
        static_readings: np.ndarray | None = None,
        origin: tuple[float, float] = (0.5, 0.5),
        raster: bool = True,
        *,
        ridge_memo: RidgeMemo | None = None,
    ) -> None:
        sensors = np.asarray(sensors, dtype=float)
        self.cell_area = float(cell_area)
        self.origin = np.asarray(origin, dtype=float)
        self._sensors_xy = np.ascontiguousarray(sensors.T)  # one gather fetches x and y
        self._rel = sensors - self.origin
        self._tol = TIE_RTOL * (1.0 + float(np.max(np.abs(sensors), initial=0.0)))
        m = len(sensors)
        #: Robot index per sensor after the last update; read-only, replaced when it changes.
        self.assignment = np.zeros(m, dtype=np.intp)
        self._key = np.zeros(m)
        self._robots: np.ndarray | None = None
        self._regions = Regions(sensors, 0)
        self._budget = np.zeros(1)  # per region, spent on margins
        self._robot_regions = np.zeros(0, dtype=np.intp)
        # Many robots only: each sensor's two nearest robots, a floor under the distance of
        # every other robot (plus the budget at that time), and that floor's own budget.
        self._pairs: np.ndarray | None = None
        self._third = np.zeros(0)
        self._budget_one = np.zeros(1)
        self._weights = None
        if static_readings is not None:
            self._weights = moment_weights(static_readings, self._rel)
        #: Per cell: sum phi, sum phi x, sum phi y, sum phi |x|^2, count of phi > 0. Shape (n, 5).
        self.moments = np.zeros((0, N_MOMENTS))
        self._since_refresh = 0
        # One region only: the sensors that may fall due before the budget passes _horizon.
        self._candidates: np.ndarray | None = None
        self._horizon = 0.0
        #: How many sensors the last update re-decided (from the ridges: by the exact rule).
        self.last_redecided = 0
        self._grid = SensorGrid.of(sensors) if raster else None
        self._ridge_memo = ridge_memo
        self.last_rastered = False  #: whether the last update assigned from the ridges
        self._certified = False  # whether the keys (and pairs) certify the assignment

    def update(self, robots: np.ndarray, readings: np.ndarray | None = None) -> Partition:
        """The partition for this tick's robot positions.

        Args:
            robots: Robot positions p_i. Shape (n, 2) [m].
            readings: This tick's readings, shape (m,); given exactly when the tracker has no
                static readings.

        Returns:
            The partition. Later updates never change its arrays; its assignment is read-only
            and shared with the tracker until a sensor changes cell.
        """
        if (readings is None) != (self._weights is not None):
            raise ValueError(
                "update() takes readings exactly when the tracker was built without static_readings"
            )
        robots = np.array(robots, dtype=float)  # a copy: the next update compares against it
        previous, self._robots = self._robots, robots
        fresh = previous is None or previous.shape != robots.shape
        rastered = self._raster(robots)
        self.last_rastered = rastered is not None
        if rastered is not None:
            changed, old, new = self._replace(rastered)
        else:
            if fresh or not self._certified:
                self._start(robots)
                undecided = np.arange(len(self._key))
            else:
                assert previous is not None
                undecided = self._spend(robots, previous)
            self.last_redecided = len(undecided)
            changed, old, new = self._reassign(undecided, robots)
        self._update_moments(len(robots), fresh, readings, changed, old, new)
        return self._result(robots)

    def _raster(self, robots: np.ndarray) -> np.ndarray | None:
        """The assignment from the Voronoi ridges, or None (see the class docstring)."""
        if self._grid is None or len(robots) <= BRUTE_FORCE_MAX_ROBOTS:
            return None
        grid = self._grid
        done = grid_assignment(grid, robots, grid.reach(), grid.tolerance(), memo=self._ridge_memo)
        if done is None:
            return None
        self._certified = False  # the keys no longer describe the assignment
        assignment, self.last_redecided = done
        return assignment

    def _replace(self, assignment: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Take a whole new assignment; return the sensors that changed cell, old and new."""
        changed = (assignment != self.assignment).nonzero()[0]
        old, new = self.assignment[changed], assignment[changed]
        assignment.flags.writeable = False
        self.assignment = assignment
        return changed, old, new

    def _reassign(
        self, undecided: np.ndarray, robots: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Re-decide these sensors; return those that changed cell, their old and new cells."""
        if not len(undecided):
            return undecided, undecided, undecided
        if self._pairs is None:
            new = self._decide(undecided, robots)
        else:
            new = self._decide_by_pairs(undecided, robots)
        old = self.assignment.take(undecided)
        moved = new != old
        # (compress on a boolean mask: the entries [moved], at less call overhead.)
        changed = undecided.compress(moved)
        if len(changed):
            old, new = old.compress(moved), new.compress(moved)
            # Copy on write: the partition handed out last tick keeps its assignment.
            assignment = self.assignment.copy()
            assignment.put(changed, new)
            assignment.flags.writeable = False
            self.assignment = assignment
            return changed, old, new
        return changed, changed, changed

    def _update_moments(
        self,
        n: int,
        fresh: bool,
        readings: np.ndarray | None,
        changed: np.ndarray,
        old: np.ndarray,
        new: np.ndarray,
    ) -> None:
        """Sum the cell moments afresh, or move those of the sensors that changed cell."""
        if readings is not None:
            self.moments = cell_sums(self.assignment, moment_weights(readings, self._rel), n)
            return
        assert self._weights is not None
        if fresh or self._since_refresh >= _REFRESH_EVERY:
            self.moments = cell_sums(self.assignment, self._weights, n)
            self._since_refresh = 0
            return
        self._since_refresh += 1
        if not len(changed):
            return
        weights = self._weights.take(changed, axis=0)
        if len(changed) <= _FEW_MOVES:
            np.subtract.at(self.moments, old, weights)
            np.add.at(self.moments, new, weights)
        else:
            self.moments += cell_moves(old, new, weights, n)
        # A cell left without a positive reading has exactly zero mass, whatever the rounding
        # of the subtractions left, as the stateless partition has. (all() of the count column
        # is False exactly when one count == 0.0: a NaN count is true, as NaN == 0.0 is False.)
        counts = self.moments[:, 4]
        if not np.logical_and.reduce(counts):
            self.moments[counts == 0.0] = 0.0

    def _start(self, robots: np.ndarray) -> None:
        """Budgets and regions for a new set of robots; every sensor undecided."""
        self._certified = True  # once every sensor is decided, next
        n = len(robots)
        self._regions = Regions(self._sensors_xy.T, n)
        self._budget = np.zeros(self._regions.count)
        self._candidates = None  # every key is new: see _due
        self._robot_regions = self._regions.of(robots)
        if n > BRUTE_FORCE_MAX_ROBOTS:
            self._pairs = np.zeros((2, len(self._key)), dtype=np.intp)  # rows: nearest, second
            self._third = np.zeros(len(self._key))
            self._budget_one = np.zeros(self._regions.count)
        else:
            self._pairs = None

    def _spend(self, robots: np.ndarray, previous: np.ndarray) -> np.ndarray:
        """Add this step to the budgets; return the sensors whose margin may have run out."""
        regions = self._regions
        step = robots - previous
        step *= step
        if regions.count == 1 and self._pairs is None and len(step) <= FEW_ROBOTS:
            # Few robots: the same sums (sum over an axis of length 2 is x + y) and the same
            # correctly rounded square roots, by math.sqrt, and the budget's one addition, in
            # Python floats rather than numpy calls.
            spent = two_largest_sum_py([math.sqrt(d) for d in np.add.reduce(step, axis=1).tolist()])
            budget = float(self._budget[0]) + spent
            self._budget[0] = budget
            return self._due(budget + self._tol, spent)
        moves = np.sqrt(step[:, 0] + step[:, 1])
        if regions.count == 1:
            spent = two_largest_sum(moves)
            self._budget += spent
            if self._pairs is not None:
                self._budget_one += float(moves.max())
            return self._due(float(self._budget[0] + self._tol), spent)
        now = regions.of(robots)
        largest = regions.spread(moves, self._robot_regions, now)
        self._robot_regions = now
        self._budget += 2.0 * largest
        if self._pairs is not None:
            self._budget_one += largest
        # budget + tol once per region, then spread over the sensors: the same sums.
        return (self._key <= (self._budget + self._tol).take(regions.of_sensor)).nonzero()[0]

    def _due(self, limit: float, spent: float) -> np.ndarray:
        """One region: the sensors with ``key <= limit``, in index order, without scanning all.

        A scan keeps the *candidates*, the sensors with ``key <= horizon`` for a horizon a few
        ticks' spending beyond ``limit``. Only re-decided sensors get new keys, and they are
        candidates, so every other sensor's key stays above the horizon; until ``limit`` passes
        it, the due sensors are the candidates' (the same set as a scan of all keys).
        """
        if self._candidates is None or limit > self._horizon:
            self._horizon = limit + _HORIZON_TICKS * spent
            self._candidates = (self._key <= self._horizon).nonzero()[0]
        candidates = self._candidates
        return candidates.compress(self._key.take(candidates) <= limit)

    def _decide(self, undecided: np.ndarray, robots: np.ndarray) -> np.ndarray:
        """Nearest robot of these sensors by the brute-force rule; store their keys."""
        # take rather than [:, undecided]: a fifth of the fancy index's overhead on a few
        # hundred sensors, the same values.
        sx, sy = self._sensors_xy.take(undecided, axis=1)
        new, margin, nearest = nearest_two(sx, sy, robots)
        self._store_keys(undecided, margin, nearest)
        return new

    def _store_keys(
        self,
        sensors: np.ndarray,
        margin: np.ndarray,
        nearest: np.ndarray,
        their_regions: np.ndarray | None = None,
    ) -> None:
        """Keys of these sensors; ``their_regions``: ``regions.of_sensor[sensors]`` if known."""
        regions = self._regions
        if regions.count == 1:
            self._key.put(sensors, margin + self._budget[0])
        else:
            margin = np.minimum(margin, regions.reach - nearest)
            if their_regions is None:
                their_regions = regions.of_sensor.take(sensors)
            self._key[sensors] = margin + self._budget.take(their_regions)

    def _decide_by_pairs(self, undecided: np.ndarray, robots: np.ndarray) -> np.ndarray:
        """Many robots: settle a sensor between its last two nearest robots when it can.

        Besides its two nearest robots, each sensor keeps a floor under every other robot's
        distance: the third-nearest distance (capped by ``reach``) less the largest single step
        of a robot near its region since. While the nearer of the pair, measured now with the
        brute-force arithmetic, is nearer than that floor, no third robot can be nearest, and
        the sensor is settled without a search; only the others go to the KD-tree.
        """
        assert self._pairs is not None
        regions = self._regions
        # take() on 1-d rows rather than 2-d fancy indices: the same values, at a fraction of
        # the indexing overhead (this runs over a sixth of the sensors per tick at 100 robots).
        sx, sy = self._sensors_xy.take(undecided, axis=1)
        a, b = self._pairs.take(undecided, axis=1)
        rx, ry = robots[:, 0].copy(), robots[:, 1].copy()
        dx, dy = sx - rx.take(a), sy - ry.take(a)
        da2 = dx * dx + dy * dy
        dx, dy = sx - rx.take(b), sy - ry.take(b)
        db2 = dx * dx + dy * dy
        a_first = (da2 < db2) | ((da2 == db2) & (a < b))  # the brute-force rule within the pair
        # asarray: a no-op, for mypy 2.5, which reads these np.where as the 1-argument overload.
        near, other = np.asarray(np.where(a_first, a, b)), np.asarray(np.where(a_first, b, a))
        nearest = np.sqrt(np.minimum(da2, db2))
        their_regions = regions.of_sensor.take(undecided)
        budget_one = self._budget_one.take(their_regions)
        floor = self._third.take(undecided) - budget_one
        margin = np.minimum(np.sqrt(np.maximum(da2, db2)), floor) - nearest
        unsettled = (floor <= nearest + self._tol).nonzero()[0]
        if len(unsettled):
            near[unsettled], other[unsettled], m, d1, d3 = nearest_three_kdtree(
                sx[unsettled], sy[unsettled], robots
            )
            margin[unsettled], nearest[unsettled] = m, d1
            self._third[undecided[unsettled]] = (
                np.minimum(d3, regions.reach) + (budget_one[unsettled])
            )
        self._pairs[0][undecided], self._pairs[1][undecided] = near, other
        self._store_keys(undecided, margin, nearest, their_regions)
        return near

    def information_uncertainty(self, robots: np.ndarray) -> float:
        """H1 (eq. 2 times Delta A) of the last update, from the cell moments in O(n).

        sum_{j in V_i} phi_j |q_j - p_i|^2 = S2_i - 2 p_i . S1_i + |p_i|^2 S0_i, with every
        coordinate taken from ``origin``.

        Args:
            robots: The positions given to the last update. Shape (n, 2) [m].
        """
        m = self.moments
        p = robots - self.origin
        s1 = m[:, 1:3]
        # (np.add.reduce: what ndarray.sum calls, without its Python wrapper.)
        total = np.add.reduce(m[:, 3]) - 2.0 * np.vdot(p, s1) + np.vdot(p, p * m[:, 0:1])
        return float(total) * self.cell_area

    def _result(self, robots: np.ndarray) -> Partition:
        m = self.moments
        # A cell without a positive reading has exactly zero mass (see _update_moments), so it
        # is the massless cell of centroids_from_moments, whose robot keeps its position.
        centroids = centroids_from_moments(m[:, 0], m[:, 1:3], robots, self.origin)
        return Partition(
            assignment=self.assignment, masses=m[:, 0] * self.cell_area, centroids=centroids
        )
