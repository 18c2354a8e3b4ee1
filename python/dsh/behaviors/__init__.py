"""The robot schema library: perceptual and motor schemas that run on any ``dsh.robot.Robot``.

The paper's ``gotopoint`` (section 4.1) is built from these: ``SonarEncoders`` and
``ObstacleDistance`` (perceptual; written in Python, or in Rust as ``NativeSonarEncoders`` and
``NativeObstacleDistance`` for the in-process simulator), ``Stop``, ``FollowWall`` and
``Advance`` (motor).
``Navigate`` adds a deliberative level above it, and ``Patrol`` (a finite-state machine,
paper section 3.1) tours goals through navigate. ``Localize`` (Monte Carlo localization, in
Rust) gives them the map-frame pose when odometry drifts. ``FollowBall`` follows a coloured
ball with the camera, over ``ColourBlob`` and ``BallTracker`` (vision, section 3.3).
"""

from dsh.behaviors.followball import FollowBall, Keep, Search, followball_schemas
from dsh.behaviors.gotopoint import GoToPoint, gotopoint_schemas
from dsh.behaviors.localize import Localize, map_pose
from dsh.behaviors.motion import Advance, BackOff, FollowWall, Stop
from dsh.behaviors.navigate import Navigate, navigate_schemas
from dsh.behaviors.patrol import Patrol, patrol_schemas
from dsh.behaviors.perception import (
    BumperContact,
    CameraFrames,
    LaserScan,
    NativeBumperContact,
    NativeObstacleDistance,
    NativeSonarEncoders,
    ObstacleDistance,
    SonarEncoders,
)
from dsh.behaviors.planner import GridPlanner
from dsh.behaviors.vision import (
    BallTracker,
    ColourBlob,
    NativeBallTracker,
    NativeColourBlob,
)
from dsh.robot import sonar_points

__all__ = [
    "Advance",
    "BackOff",
    "BallTracker",
    "BumperContact",
    "CameraFrames",
    "ColourBlob",
    "FollowBall",
    "FollowWall",
    "GoToPoint",
    "GridPlanner",
    "Keep",
    "LaserScan",
    "Localize",
    "NativeBallTracker",
    "NativeBumperContact",
    "NativeColourBlob",
    "NativeObstacleDistance",
    "NativeSonarEncoders",
    "Navigate",
    "Patrol",
    "ObstacleDistance",
    "Search",
    "SonarEncoders",
    "Stop",
    "followball_schemas",
    "gotopoint_schemas",
    "map_pose",
    "navigate_schemas",
    "patrol_schemas",
    "sonar_points",
]
