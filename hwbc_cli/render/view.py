"""`hwbc view`: a run replayed in MuJoCo's interactive viewer (a desktop is needed).

Keys: space plays and pauses, → and ← step a second (paused: one logged row, 5 ms), Home restarts.
The viewer's own mouse controls move the camera. The desired CoM and hand positions are drawn as in
the videos (video.py), into the viewer's user scene.
"""

from __future__ import annotations

import time

import numpy as np

from hwbc_cli.render.replay import Replay, Run, robot_of, scene_spec_of, start_time
from hwbc_cli.render.video import ORANGE, SKY_BLUE, add_sphere, scene_model

GLFW_SPACE, GLFW_RIGHT, GLFW_LEFT, GLFW_HOME = 32, 262, 263, 268
FRAME_S = 1 / 60  # the loop's pace: the viewer redraws at up to 60 Hz


class _Clock:
    """Replay time under the keys: playing advances it by speed × wall time."""

    def __init__(self, t0: float, t1: float, speed: float) -> None:
        self.t0, self.t1, self.speed = t0, t1, speed
        self.t, self.playing = t0, True

    def key(self, code: int) -> None:
        step = 1.0 if self.playing else 0.005
        if code == GLFW_SPACE:
            self.playing = not self.playing
        elif code == GLFW_RIGHT:
            self.t = min(self.t + step, self.t1)
        elif code == GLFW_LEFT:
            self.t = max(self.t - step, self.t0)
        elif code == GLFW_HOME:
            self.t = self.t0

    def advance(self, dt: float) -> None:
        if self.playing:
            self.t = min(self.t + self.speed * dt, self.t1)


def view(run: Run, speed: float = 1.0) -> None:
    """Open the viewer on the run and replay it until the window is closed (it holds the last pose)."""
    import mujoco.viewer

    robot = robot_of(run)
    model = scene_model(robot, 640, 480, scene_spec_of(run))
    replay = Replay(run, robot, model)
    s = run.series
    refs = [s[[f"ref_{f}_{a}" for a in "xyz"]].to_numpy(float) for f in ("com", *robot.hands)]
    colours = [ORANGE, *(SKY_BLUE for _ in robot.hands)]
    clock = _Clock(start_time([run]), run.t_end, speed)
    with mujoco.viewer.launch_passive(model, replay.data, key_callback=clock.key) as viewer:
        last = time.perf_counter()
        while viewer.is_running():
            now = time.perf_counter()
            clock.advance(now - last)
            last = now
            k = replay.index(clock.t)
            with viewer.lock():
                replay.pose(k)
                viewer.user_scn.ngeom = 0
                for ref, colour in zip(refs, colours, strict=True):
                    add_sphere(viewer.user_scn, np.asarray(ref[k]), 0.035, (*colour, 0.45))
            viewer.sync()
            time.sleep(max(0.0, FRAME_S - (time.perf_counter() - now)))
