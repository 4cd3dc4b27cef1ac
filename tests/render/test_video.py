"""`hwbc render`: real MuJoCo, real OpenGL (EGL by default), the video decoded again with imageio."""

from __future__ import annotations

import shutil
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
from conftest import STEP_AT
from helpers import hwbc

from hwbc_cli.render.replay import load_run, resolve
from hwbc_cli.render.video import layout, tile_text

FPS = 10


def frames(path: Path) -> np.ndarray:
    with imageio.get_reader(path) as reader:
        return np.stack([f for f in reader])  # list(reader) asks len(): inf for ffmpeg


def robot_band(frame: np.ndarray) -> np.ndarray:
    """The frame without the text bands at its top and bottom (the time stamp changes every frame)."""
    h = frame.shape[0]
    return frame[int(0.22 * h) : int(0.9 * h)].astype(float)


def test_video_of_a_run(run_dir: Path, gl_backend: str, tmp_path: Path) -> None:
    """Opens; one frame per 1/FPS s of the run (rows up to t = 0.995 s: frames at 0, 0.1 … 0.9 s);
    the size asked for; frames are not blank and differ; the robot's pixels move after the CoM step
    more than between two frames while it stands."""
    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    proc = hwbc("render", str(run), "--size", "320x240", "--fps", str(FPS), env={"MUJOCO_GL": gl_backend})
    assert proc.returncode == 0, proc.stderr
    assert f"{run / 'video.mp4'}: 10 frames, 320x240" in proc.stdout
    assert (run / "contacts.png").stat().st_size > 10_000  # written with the video
    video = frames(run / "video.mp4")
    assert video.shape == (10, 240, 320, 3)
    assert all(f.std() > 20 for f in video)  # sky, floor and robot: far from one colour
    assert all(np.abs(a.astype(float) - b).mean() > 0 for a, b in zip(video[:-1], video[1:], strict=True))
    before = int(STEP_AT * FPS)  # frames 0 .. 3 stand still (the step comes at 0.3 s)
    still = np.abs(robot_band(video[1]) - robot_band(video[0])).mean()
    moved = np.abs(robot_band(video[9]) - robot_band(video[before - 1])).mean()
    assert moved > 5 * still, (moved, still)
    assert moved > 0.2  # a visible change, not codec noise (measured: ~0.9 here vs ~0.01 standing)


def test_side_by_side(results: Path, gl_backend: str, tmp_path: Path) -> None:
    """A scenario folder: its variants as tiles in one row, in the paper's legend order, each with
    its own label (white text with a dark outline in its top left corner, over the sky)."""
    folder = results / "com_step"
    assert [p.name for p in resolve(folder)] == ["hro", "com_over_int", "int_over_com"]
    labels = [tile_text(load_run(p))[0] for p in resolve(folder)]
    assert labels == ["HRO-approach", "Hierarchy (CoM over Int.)", "Hierarchy (Int. over CoM)"]
    out = tmp_path / "side.mp4"
    proc = hwbc("render", str(folder), "--out", str(out), "--size", "160x120", "--fps", "5", "--no-contacts",
                env={"MUJOCO_GL": gl_backend})  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    video = frames(out)
    rows, cols = layout(3)
    assert (rows, cols) == (1, 3)
    assert video.shape == (5, rows * 120, cols * 160, 3)
    bands = [video[0, 3:14, c * 160 : c * 160 + 70].astype(float) for c in range(cols)]
    for band in bands:  # the sky there is light (~230); text outline pixels are dark
        assert (band.max(axis=2) < 90).mean() > 0.05
    for a, b in ((0, 1), (1, 2), (0, 2)):  # three different labels
        assert np.abs(bands[a] - bands[b]).mean() > 5


def test_layout() -> None:
    expected = [(1, 1), (1, 2), (1, 3), (2, 2), (2, 3), (2, 3), (3, 3)]
    assert [layout(n) for n in range(1, 8)] == expected


@pytest.mark.parametrize("size", ["641x480", "640", "10x10"])
def test_bad_size_is_bad_input(run_dir: Path, size: str) -> None:
    proc = hwbc("render", str(run_dir), "--size", size, "--out", "/tmp/never-written.mp4")
    assert proc.returncode == 2
    assert proc.stderr.count("error:") == 1 and "--size" in proc.stderr


def test_committed_results_without_time_series(tmp_path: Path) -> None:
    """results/*/*/ hold run.json only: say so, and how to make the time series."""
    root = Path(__file__).resolve().parents[2]
    run = tmp_path / "hro"
    shutil.copy(root / "results" / "com_step" / "hro" / "run.json", run.mkdir() or run / "run.json")
    proc = hwbc("render", str(run))
    assert proc.returncode == 2
    assert proc.stderr.startswith("error:") and "no timeseries.csv" in proc.stderr
    assert "hwbc run scenarios/com_step.yaml --variant hro" in proc.stderr


def test_in_process_gif(run_dir: Path, gl_backend: str, tmp_path: Path) -> None:
    """The library in a process that imported mujoco before choosing a GL backend (this one: the
    test session's conftest): it still renders headless (gl.use_egl_if_headless), here into a GIF."""
    from hwbc_cli.render.video import Settings, render_video

    out = tmp_path / "clip.gif"
    info = render_video([load_run(run_dir)], out, Settings(width=96, height=64, fps=5))
    assert (info.frames, info.width, info.height) == (5, 96, 64)
    video = frames(out)
    assert video.shape == (5, 64, 96, 3) and video.std() > 10
    assert not list(tmp_path.glob(".*tmp*"))  # written through a temporary name, renamed


def test_a_push_is_drawn_while_it_acts_and_only_then(run_dir: Path, gl_backend: str, tmp_path: Path) -> None:
    """The same run with and without a (drawn-only) push of 100 N on the base from 0.2 to 0.4 s: the
    tile differs inside the interval and is the same pixel for pixel outside it."""
    import dataclasses

    from hwbc_cli.render.replay import PushShown
    from hwbc_cli.render.video import Settings, Video

    run = load_run(run_dir)
    pushed = dataclasses.replace(run, pushes=(PushShown("base", (100.0, 0.0, 0.0), 0.2, 0.4),))
    settings = Settings(width=320, height=240, fps=FPS)
    with Video([run, pushed], tmp_path / "unused.mp4", settings) as video:
        plain, with_push = video.tiles
        renderer = video.renderers[run.robot]
        during = [np.abs(plain.draw(renderer, 0.3).astype(float) - with_push.draw(renderer, 0.3)).sum()]
        outside = [
            np.abs(plain.draw(renderer, t).astype(float) - with_push.draw(renderer, t)).sum()
            for t in (0.1, 0.5)
        ]
    # measured: ~2e4 (summed |difference| of 8-bit channels, 320x240) inside, exactly 0 outside
    assert during[0] > 5000 and outside == [0.0, 0.0], (during, outside)
