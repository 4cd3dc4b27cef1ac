"""`hwbc view`'s replay clock (the window itself needs a desktop; the headless error is in test_errors)."""

from __future__ import annotations

from hwbc_cli.render.view import GLFW_HOME, GLFW_LEFT, GLFW_RIGHT, GLFW_SPACE, _Clock


def test_clock_plays_pauses_and_steps() -> None:
    clock = _Clock(0.0, 8.0, speed=0.5)
    clock.advance(2.0)
    assert clock.t == 1.0  # half speed
    clock.key(GLFW_RIGHT)
    assert clock.t == 2.0  # playing: a second
    clock.key(GLFW_SPACE)
    clock.advance(10.0)
    assert clock.t == 2.0  # paused
    clock.key(GLFW_LEFT)
    assert abs(clock.t - 1.995) < 1e-12  # paused: one logged row
    clock.key(GLFW_SPACE)
    clock.advance(100.0)
    assert clock.t == 8.0  # holds the end
    clock.key(GLFW_HOME)
    assert clock.t == 0.0
