"""Replay fidelity (no OpenGL needed): the model re-posed from the logged state puts the CoM and the
hands where the run logged them; the contact view's CoPs on a standing robot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from conftest import STEP_AT
from PIL import Image

from hwbc_cli.render.contacts import cop, write_contacts
from hwbc_cli.render.replay import Replay, frame_times, load_run

# The CSV keeps 9 significant digits: a joint angle of ~1 rad is off by up to 5e-9 rad. About 10
# joints lie between the base and a hand, with levers under 1 m: at most ~5e-8 m at the hand (the
# base pose adds as much again at most; the logged position itself is rounded to < 1e-9 m).
# Measured on the paper scenarios: <= 1.0e-9 m for the CoM, <= 7e-9 m for the hands.
REPLAY_TOL = 5e-8  # m

# Standing still (0.5 s settled, before the CoM step), the plant's CoP follows the commanded one:
# measured 4e-6 m (com_step) to 2.5e-5 m (com_rotation) in x, 1e-16 m in y. 1e-4 m is 0.05 % of
# the 0.2 m sole, far below any miss of the wrench distribution (a CoP off by a centimetre).
COP_TOL = 1e-4  # m


def test_replay_reproduces_logged_poses(run_dir: Path) -> None:
    run = load_run(run_dir)
    replay = Replay(run)
    s = run.series
    assert len(s) == 300  # 0.5 s settling + 1 s at 200 Hz
    worst = {}
    for k in range(len(s)):
        data = replay.pose(k)
        for f in ("com", *replay.robot.hands):
            logged = s[[f"{f}_{a}" for a in "xyz"]].to_numpy()[k]
            got = replay.com(data) if f == "com" else data.site_xpos[replay.site(f)]
            worst[f] = max(worst.get(f, 0.0), float(np.abs(got - logged).max()))
    assert set(worst) == {"com", "hand_r", "hand_l"}
    assert max(worst.values()) < REPLAY_TOL, worst
    # and it is the logged pose, not any pose: a row 0.2 s after the step is centimetres away
    a = replay.com(replay.pose(replay.index(0.0))).copy()
    b = replay.com(replay.pose(replay.index(STEP_AT + 0.2)))
    assert b[2] - a[2] > 0.01


def test_frames_hold_the_last_row() -> None:
    assert np.allclose(frame_times(0.0, 0.995, 10, 1.0), np.arange(10) / 10)
    assert np.allclose(frame_times(0.0, 1.0, 10, 2.0), [0.0, 0.2, 0.4, 0.6, 0.8, 1.0])


def test_contact_view_standing(run_dir: Path, tmp_path: Path) -> None:
    """Before the step the robot stands: on each sole the measured CoP is the commanded one, inside
    the sole rectangle. The commanded CoP is not the sole origin but 4.3 cm in front of it: the QP
    puts the CoP under the CoM, which is ahead of the ankles in TORO's bent-knee posture."""
    run = load_run(run_dir)
    replay = Replay(run)
    s = run.series
    t = s["t"].to_numpy()
    standing = (t >= 0.0) & (t < STEP_AT)
    for contact in replay.robot.contacts:
        cmd = np.array(cop(s, contact.name, "cmd")[:2])[:, standing]
        meas = np.array(cop(s, contact.name, "meas")[:2])[:, standing]
        assert np.abs(meas - cmd).max() < COP_TOL, np.abs(meas - cmd).max(axis=1)
        assert np.allclose(cmd.mean(axis=1), [0.043, 0.0], atol=2e-3)
        assert contact.x[0] < cmd[0].min() and cmd[0].max() < contact.x[1]
        fz = cop(s, contact.name, "meas")[2][standing]
        assert np.allclose(fz, replay.robot.mass * 9.81 / 2, rtol=0.02)  # each foot half the weight
    out = write_contacts(run, replay.robot.contacts, tmp_path / "contacts.png")
    with Image.open(out) as img:
        assert img.format == "PNG" and img.size[0] > 500 and img.size[1] > 500
