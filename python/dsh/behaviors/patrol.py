"""``patrol``: a finite-state-machine motor schema (paper, section 3.1) above navigate.

Each state of the machine wakes its child with a different configuration: state *i* wakes
navigate with goal *i*. When navigate ends (``reached`` or ``unreachable``) the machine moves
to the next state; after the last goal it starts the tour again, ``loops`` times.
"""

from __future__ import annotations

from typing import Any

from dsh.behaviors.navigate import navigate_schemas
from dsh.behaviors.planner import GridPlanner
from dsh.robot import Robot
from dsh.schema import MotorSchema, Param, Schema

#: What navigate's ``result`` says when it has ended.
ENDED = ("reached", "unreachable")


class Patrol(MotorSchema):
    """Parameters: ``goals`` (a list of [x, y], map frame, or of the map's goal names),
    ``loops`` (1 tour; 0: forever).

    Publishes ``state`` (the index of the goal being toured to), ``visited`` (the result of
    each goal so far, in order) and ``done``.
    """

    period = 0.5

    publishes = ("state", "visited", "done")
    parameters = {
        "goals": Param(
            None,
            "the goals to tour: each [x, y] in the map frame, or a goal's name",
            "",
            (list, tuple),
        ),
        "loops": Param(1, "tours to make; 0: forever", "", (int,)),
    }

    def __init__(self, name: str = "patrol", navigate: str = "navigate") -> None:
        super().__init__(name)
        self.navigate = navigate
        self.visited: list[str] = []
        self._state = 0
        self._entered = -1.0  # when the current state began (runtime time)
        self._goals: list[Any] | None = None

    def iteration(self) -> None:
        goals = list(self.params.get("goals") or [])
        if goals != self._goals:  # a new tour
            self._goals, self._state, self.visited, self._entered = goals, 0, [], self.now
        loops = int(self.params.get("loops", 1))
        if not goals or (loops > 0 and self._state >= loops * len(goals)):
            self.release_all()
            self.publish(state=self._state, visited=list(self.visited), done=True)
            return
        result = self.stimulus(self.navigate, "result")
        if result is not None and result.value in ENDED and result.time > self._entered:
            # This state's goal is over: the transition to the next state.
            self.visited.append(str(result.value))
            self._state += 1
            self._entered = self.now
            return  # the next state wakes navigate with its goal at the next iteration
        goal = goals[self._state % len(goals)]
        # A goal's name goes to navigate as it is: navigate finds it on its map.
        where = goal if isinstance(goal, str) else [float(goal[0]), float(goal[1])]
        self.wake(self.navigate, goal=where)
        self.publish(state=self._state, visited=list(self.visited), done=False)


def patrol_schemas(
    robot: Robot, planner: GridPlanner, *, native: bool | None = None
) -> list[Schema]:
    """The pool of the four-level patrol hierarchy, in the order to add them."""
    return [*navigate_schemas(robot, planner, native=native), Patrol()]
