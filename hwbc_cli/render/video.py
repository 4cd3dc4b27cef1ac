"""Videos of runs: MuJoCo's offscreen renderer, overlays, side-by-side tiles, mp4 and GIF files.

One tile per run, all tiles on one clock (the scenario's time), laid out in rows of up to three; a
run that ended early (it fell, it was interrupted) holds its last pose, labelled. On every tile: the
variant's paper label and the scenario, the time, the desired CoM and hand positions as translucent
spheres (the measured ones as small solid dots of the same colour), each static load as an arrow
from the moment it acts, and each push as an arrow along its force while it pushes.

Speed, measured on a 2-core machine with software Mesa (llvmpipe, EGL): MuJoCo's default offscreen
settings (4096² shadow map, 4× multisampling) cost ~85 ms to render a 640×480 frame; without
shadows, reflections and multisampling ~10 ms, plus ~10-15 ms to read the pixels back. With the
overlays and H.264 encoding a frame costs ~35 ms (a 20 s run at 30 fps: ~21 s), three tiles side by
side ~75 ms (~45 s). Those three are off here; the floor gets a checker texture (motion reads
against it) and the robot a light colour, on a render-only copy of the scene (`scene_model`).
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from hwbc_cli.errors import HwbcError, SimulationError
from hwbc_cli.model.constants import GRAVITY
from hwbc_cli.model.robot import Robot
from hwbc_cli.plant.disturbances import resolve_target
from hwbc_cli.render import gl
from hwbc_cli.render.replay import (
    Load,
    PushShown,
    Replay,
    Run,
    frame_times,
    robot_of,
    scene_spec_of,
    start_time,
)

Progress = Callable[[float], None]
CAMERAS = ("track", "fixed")
FORMATS = (".mp4", ".gif")
MAX_TILES_PER_ROW = 3
MIN_SIZE, MAX_SIZE = 64, 3840
# Okabe & Ito's colour-blind-safe palette (also distinct in greyscale by lightness)
ORANGE, SKY_BLUE, VERMILLION = (0.90, 0.62, 0.0), (0.34, 0.71, 0.91), (0.84, 0.37, 0.0)
REDDISH_PURPLE = (0.80, 0.47, 0.65)  # Okabe-Ito, like the others: pushes
# The tracking camera moves only once the CoM is this far from where it looks [m]: a balancing robot's
# CoM moves millimetres to centimetres, and a camera that followed them would shift the whole picture
# each frame (jitter to the eye; every pixel changed for the video and GIF encoders). A fall is followed.
TRACK_SLACK = 0.1
N_PER_M = 0.006  # load arrows: metres of arrow per newton (5 kg: 0.29 m)
PUSH_M_PER_N = 0.004  # push arrows: metres per newton, at most PUSH_MAX_M (100 N: 0.4 m)
PUSH_MAX_M = 0.5
PUSH_GAP_M = 0.12  # the push arrow starts this far from the point it acts on (inside the pelvis)


@dataclass(frozen=True)
class Settings:
    """What `hwbc render` takes: the size of one tile, the frame rate, simulated seconds per second
    of video, and the camera (track: follows the CoM horizontally once it moves more than
    TRACK_SLACK; fixed: stays where it started)."""

    width: int = 640
    height: int = 480
    fps: float = 30.0
    speed: float = 1.0
    camera: str = "track"

    def check(self) -> None:
        for name, value in (("width", self.width), ("height", self.height)):
            if not MIN_SIZE <= value <= MAX_SIZE or value % 2:
                raise gl.RenderError(
                    f"--size: {name} {value} must be an even number of pixels in {MIN_SIZE} .. {MAX_SIZE} "
                    "(H.264 stores colour at half resolution)"
                )
        if not (math.isfinite(self.fps) and 1 <= self.fps <= 120):
            raise gl.RenderError(f"--fps: {self.fps:g} must be in 1 .. 120 frames per second")
        if not (math.isfinite(self.speed) and 0.01 <= self.speed <= 100):
            raise gl.RenderError(f"--speed: {self.speed:g} must be in 0.01 .. 100 (1: real time)")
        if self.camera not in CAMERAS:
            raise gl.RenderError(f"--camera: '{self.camera}' is not one of {', '.join(CAMERAS)}")


def parse_size(text: str) -> tuple[int, int]:
    """'640x480' → (640, 480)."""
    parts = text.lower().replace("×", "x").split("x")
    try:
        w, h = (int(p) for p in parts)
    except ValueError:
        raise gl.RenderError(f"--size: '{text}' is not WIDTHxHEIGHT in pixels (e.g. 640x480)") from None
    return w, h


def check_output(path: Path) -> None:
    if path.suffix.lower() not in FORMATS:
        raise gl.RenderError(f"--out {path}: the file must end in {' or '.join(FORMATS)} (H.264 video, GIF)")
    if not path.parent.is_dir():
        raise gl.RenderError(f"--out {path}: no folder {path.parent}")


def layout(n: int) -> tuple[int, int]:
    """(rows, columns) of n tiles: one row up to three, then as few rows of up to three as fit."""
    rows = max(1, math.ceil(n / MAX_TILES_PER_ROW))
    return rows, math.ceil(n / rows)


def tile_origin(i: int, n: int, width: int, height: int) -> tuple[int, int]:
    """(x, y) pixel of tile i's top-left corner in the frame."""
    _, cols = layout(n)
    return (i % cols) * width, (i // cols) * height


def tile_text(run: Run) -> tuple[str, str]:
    """A tile's two label lines: the variant's paper label (with its status unless ok), the scenario."""
    status = "" if run.status == "ok" else f" ({run.status})"
    paper = f" · {run.paper}" if run.paper else ""
    return run.label + status, run.scenario + paper


def scene_model(robot: Robot, width: int, height: int, spec: mujoco.MjSpec | None = None) -> mujoco.MjModel:
    """The robot's scene compiled again for rendering only: a checker texture on the floor plane(s),
    a gradient sky, a light robot colour, the offscreen buffer at the tile size, no multisampling.
    Same bodies, joints and qpos layout as robot.mj_model (checked), which the run's physics used."""
    if spec is None:  # else the run's own scene (replay.scene_spec_of: with its supports)
        spec = mujoco.MjSpec.from_file(str(robot.spec.scene_file))
    spec.add_texture(
        name="hwbc_render_grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.80, 0.82, 0.84], rgb2=[0.64, 0.66, 0.69], width=256, height=256,
    )  # fmt: skip
    spec.add_texture(
        name="hwbc_render_sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.88, 0.91, 0.95], rgb2=[0.60, 0.65, 0.72], width=64, height=64,
    )  # fmt: skip
    grid = spec.add_material(name="hwbc_render_grid", texuniform=True, texrepeat=[2.0, 2.0])
    grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "hwbc_render_grid"
    for geom in spec.worldbody.geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_PLANE:
            geom.material = "hwbc_render_grid"
    model = spec.compile()
    ref = robot.mj_model
    if (model.nq, model.nbody, model.njnt) != (ref.nq, ref.nbody, ref.njnt):
        raise HwbcError(f"render model of {robot.name}: compiled with other bodies or joints than the scene")
    robot_geoms = model.geom_bodyid != 0
    model.geom_rgba[robot_geoms, :3] = [0.72, 0.74, 0.78]
    model.geom_matid[robot_geoms] = -1
    model.vis.global_.offwidth, model.vis.global_.offheight = max(width, 64), max(height, 64)
    model.vis.quality.offsamples = 0
    model.vis.headlight.ambient[:] = 0.35
    model.vis.headlight.diffuse[:] = 0.55
    return model


def open_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """mujoco.Renderer, or RenderError (one line: what failed, what to install) without a GL backend."""
    gl.use_egl_if_headless()
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:  # ImportError, FatalError, PyOpenGL's NullFunctionError, RuntimeError …
        raise gl.no_backend(exc) from None


class _Tile:
    """One run on its renderer: re-posed per frame, markers and load arrows added to the scene."""

    def __init__(self, run: Run, robot: Robot, model: mujoco.MjModel, settings: Settings) -> None:
        self.run = run
        self.replay = Replay(run, robot, model)
        s = run.series
        self.hands = list(robot.hands)
        self.ref = {f: s[[f"ref_{f}_{a}" for a in "xyz"]].to_numpy(float) for f in ("com", *self.hands)}
        self.meas = {f: s[[f"{f}_{a}" for a in "xyz"]].to_numpy(float) for f in ("com", *self.hands)}
        com0 = self.meas["com"][self.replay.index(0.0)]
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = 3.2 * float(com0[2])  # the robot's standing CoM height sets the scale
        self.camera.azimuth, self.camera.elevation = 150.0, -12.0  # in front, to its right
        self.camera.lookat[:] = com0
        self.height0 = 0.9 * float(com0[2])
        self.track = settings.camera == "track"
        self.loads = [(ld, _load_point(self.replay, ld.target)) for ld in run.loads]
        self.pushes = [(p, _load_point(self.replay, p.target)) for p in run.pushes]

    def draw(self, renderer: mujoco.Renderer, t: float) -> np.ndarray:
        k = self.replay.index(t)
        data = self.replay.pose(k)
        if self.track:  # follow the CoM horizontally; the height stays, so rising and sinking show
            offset = self.meas["com"][k, :2] - self.camera.lookat[:2]
            dist = float(np.hypot(*offset))
            if np.isfinite(dist) and dist > TRACK_SLACK:  # a lazy camera: still while the robot balances
                self.camera.lookat[:2] += offset * (1.0 - TRACK_SLACK / dist)
        self.camera.lookat[2] = self.height0
        renderer.update_scene(data, self.camera)
        scene = renderer.scene
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
            scene.flags[flag] = 0
        for f, colour in (("com", ORANGE), *((h, SKY_BLUE) for h in self.hands)):
            add_sphere(scene, self.ref[f][k], 0.035, (*colour, 0.45))
            add_sphere(scene, self.meas[f][k], 0.012, (*colour, 1.0))
        t_row = float(self.replay.t[k])
        for load, point in self.loads:
            if t_row >= load.onset:
                p = point(data)
                add_arrow(
                    scene,
                    p,
                    p + [0.0, 0.0, -min(N_PER_M * load.mass * GRAVITY, 0.6)],
                    0.02,
                    (*VERMILLION, 1.0),
                )
        for push, at in self.pushes:  # an arrow along the push, while it acts
            if push.start <= t_row < push.end:
                p, force = at(data), np.asarray(push.force, dtype=float)
                length = min(PUSH_M_PER_N * push.magnitude, PUSH_MAX_M)
                u = force / max(push.magnitude, 1e-9)
                tail = p + PUSH_GAP_M * u  # like a load's arrow: from where it acts, along the force
                add_arrow(scene, tail, tail + length * u, 0.04, (*REDDISH_PURPLE, 1.0))
        return renderer.render()


def _load_point(replay: Replay, target: str) -> Callable[[mujoco.MjData], np.ndarray]:
    """Where a load or push acts, resolved as the plant resolves it (plant/disturbances.resolve_target):
    a role or contact of the robot, an MJCF site, `base`, or an MJCF body (then at the body's CoM)."""
    try:
        body, site = resolve_target(replay.model, replay.robot.site_ids, target, "load or push")
    except SimulationError as exc:
        raise HwbcError(f"{replay.run.folder}: {exc}") from None
    if site >= 0:
        return lambda d: d.site_xpos[site].copy()
    return lambda d: d.xipos[body].copy()


def add_sphere(scene: mujoco.MjvScene, pos: np.ndarray, radius: float, rgba: tuple[float, ...]) -> None:
    if scene.ngeom >= scene.maxgeom or not np.isfinite(pos).all():
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0.0, 0.0]),
        np.asarray(pos, dtype=float), np.eye(3).ravel(), np.array(rgba, dtype=np.float32),
    )  # fmt: skip
    scene.ngeom += 1


def add_arrow(
    scene: mujoco.MjvScene, start: np.ndarray, end: np.ndarray, width: float, rgba: tuple[float, ...]
) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                        np.array(rgba, dtype=np.float32))  # fmt: skip
    mujoco.mjv_connector(
        g, mujoco.mjtGeom.mjGEOM_ARROW, width, np.asarray(start, float), np.asarray(end, float)
    )
    scene.ngeom += 1


@cache
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def _text(draw: ImageDraw.ImageDraw, xy: tuple[int, int], text: str, size: int, anchor: str = "la",
          fill: tuple[int, int, int] = (255, 255, 255)) -> None:  # fmt: skip
    """White text with a dark outline: legible on sky, floor and robot alike."""
    draw.text(xy, text, font=_font(size), fill=fill, anchor=anchor, stroke_width=max(1, size // 8),
              stroke_fill=(20, 20, 20))  # fmt: skip


class _Layer:
    """Drawn text as an alpha mask and colours in its bounding box, blended into frames with numpy:
    Pillow's text rendering (~0.7 ms a line with its outline) runs once per distinct text, not per
    frame (a tile's labels change only when a load starts or the run ends)."""

    def __init__(self, size: tuple[int, int], paint: Callable[[ImageDraw.ImageDraw], None]) -> None:
        img = Image.new("RGBA", size, (0, 0, 0, 0))
        paint(ImageDraw.Draw(img))
        rgba = np.asarray(img)
        rows = np.flatnonzero(rgba[..., 3].any(axis=1))
        self.parts: list[tuple[int, int, np.ndarray, np.ndarray]] = []  # (y, x, alpha, rgb) per band
        if not len(rows):
            return
        splits = np.flatnonzero(np.diff(rows) > 1) + 1  # bands of consecutive rows: top and bottom text
        for band in np.split(rows, splits):
            y0, y1 = int(band[0]), int(band[-1]) + 1
            cols = np.flatnonzero(rgba[y0:y1, :, 3].any(axis=0))
            x0, x1 = int(cols[0]), int(cols[-1]) + 1
            part = rgba[y0:y1, x0:x1]
            self.parts.append(
                (y0, x0, part[..., 3:].astype(np.float32) / 255.0, part[..., :3].astype(np.float32))
            )

    def blend(self, frame: np.ndarray, x: int, y: int) -> None:
        for y0, x0, alpha, rgb in self.parts:
            h, w = alpha.shape[:2]
            region = frame[y + y0 : y + y0 + h, x + x0 : x + x0 + w]
            region[:] = (region * (1.0 - alpha) + rgb * alpha).astype(np.uint8)


class _Overlay:
    """Labels, time and the markers' legend on every tile, and a line between tiles."""

    def __init__(self, tiles: list[_Tile], settings: Settings) -> None:
        self.tiles, self.w, self.h = tiles, settings.width, settings.height
        self.big, self.small = max(11, self.h // 24), max(9, self.h // 32)
        self.pad = max(3, self.h // 80)
        self.static: dict[tuple[int, int, bool, int], _Layer] = {}
        self.clock: dict[str, _Layer] = {}

    def _labels(self, tile: _Tile, t: float) -> _Layer:
        """The tile's fixed text: label, scenario, the legend with the loads acting, the end of the run."""
        acting = tuple(ld for ld in tile.run.loads if t >= ld.onset)
        pushing = tuple(p for p in tile.run.pushes if p.start <= t < p.end)
        ended = t > tile.run.t_end + 1e-6
        key = (id(tile), len(acting), ended, len(pushing))
        if key not in self.static:
            w, h, big, small, pad = self.w, self.h, self.big, self.small, self.pad

            def paint(draw: ImageDraw.ImageDraw) -> None:
                title, sub = tile_text(tile.run)
                _text(draw, (pad, pad), title, big)
                _text(draw, (pad, pad + int(1.3 * big)), sub, small)
                if ended:
                    what = {"fell": "fell", "interrupted": "interrupted", "error": "failed"}.get(
                        tile.run.status, "ended"
                    )
                    _text(draw, (w - pad, pad + int(1.3 * big)), f"{what} at {tile.run.t_end:.2f} s", small,
                          anchor="ra", fill=(255, 190, 120))  # fmt: skip
                _legend(draw, (pad, h - pad), acting, small, pushing)

            self.static[key] = _Layer((w, h), paint)
        return self.static[key]

    def _time(self, t: float) -> _Layer:
        text = f"t = {t:5.2f} s"
        if text not in self.clock:
            self.clock = {}  # one frame's time: shared by its tiles
            box = (8 * self.big * 2, 2 * self.big)
            self.clock[text] = _Layer(box, lambda d: _text(d, (box[0] - 1, 1), text, self.big, anchor="ra"))
        return self.clock[text]

    def __call__(self, frame: np.ndarray, t: float) -> np.ndarray:
        clock = self._time(t)
        n = len(self.tiles)
        for i, tile in enumerate(self.tiles):
            x, y = tile_origin(i, n, self.w, self.h)
            self._labels(tile, t).blend(frame, x, y)
            clock.blend(frame, x + self.w - self.pad - 16 * self.big, y + self.pad - 1)
            if x > 0:
                frame[y : y + self.h, x - 1 : x + 1] = 40
            if y > 0:
                frame[y - 1 : y + 1, x : x + self.w] = 40
        return frame


def _legend(
    draw: ImageDraw.ImageDraw,
    xy: tuple[int, int],
    acting: tuple[Load, ...],
    size: int,
    pushing: tuple[PushShown, ...] = (),
) -> None:
    """Bottom line of a tile: the markers' colours, and the loads and pushes acting now."""
    x, y = xy
    items: list[tuple[tuple[float, float, float] | None, str]] = [
        (ORANGE, "CoM"), (SKY_BLUE, "hands"), (None, "(solid: measured, faint: desired)")
    ]  # fmt: skip
    items += [(VERMILLION, f"{ld.mass:g} kg at {ld.target}") for ld in acting]
    items += [(REDDISH_PURPLE, f"push {p.magnitude:.0f} N at {p.target}") for p in pushing]
    font = _font(size)
    for colour, text in items:
        if colour is not None:
            r = size // 2 - 1
            fill = tuple(int(255 * c) for c in colour)
            draw.ellipse(
                [x, y - size // 2 - r, x + 2 * r, y - size // 2 + r], fill=fill, outline=(20, 20, 20)
            )
            x += 2 * r + size // 3
        _text(draw, (x, y), text, size, anchor="ld")
        x += int(draw.textlength(text, font=font)) + size


@dataclass(frozen=True)
class VideoInfo:
    path: Path
    frames: int
    width: int  # of the whole frame
    height: int
    duration: float  # simulated seconds shown
    wall_s: float  # rendering and encoding

    @property
    def ms_per_frame(self) -> float:
        return 1e3 * self.wall_s / max(self.frames, 1)


class Video:
    """A video being made: the runs' tiles and the renderers, ready before the first frame (so a
    missing GL backend is reported before anything is written or any progress shown); `write`
    renders every frame into the file, `close` frees the GL contexts."""

    def __init__(self, runs: list[Run], out: Path, settings: Settings,
                 robots: dict[str, Robot] | None = None) -> None:  # fmt: skip
        settings.check()
        check_output(out)
        self.started = time.perf_counter()
        self.out, self.settings = out, settings
        robots = dict(robots or {})
        models: dict[str, mujoco.MjModel] = {}
        self.tiles = []
        for run in runs:
            if run.robot not in robots:
                robots[run.robot] = robot_of(run)
            if run.robot not in models:
                models[run.robot] = scene_model(
                    robots[run.robot], settings.width, settings.height, scene_spec_of(run)
                )
            self.tiles.append(_Tile(run, robots[run.robot], models[run.robot], settings))
        self.renderers: dict[str, mujoco.Renderer] = {}
        try:
            for name, m in models.items():
                self.renderers[name] = open_renderer(m, settings.width, settings.height)
        except BaseException:
            self.close()
            raise
        self.times = frame_times(start_time(runs), max(r.t_end for r in runs), settings.fps, settings.speed)

    def write(self, progress: Progress | None = None) -> VideoInfo:
        w, h = self.settings.width, self.settings.height
        rows, cols = layout(len(self.tiles))
        canvas = np.zeros((rows * h, cols * w, 3), dtype=np.uint8)
        overlay = _Overlay(self.tiles, self.settings)
        with _writer(self.out, (cols * w, rows * h), self.settings.fps) as write:
            for n, t in enumerate(self.times):
                for i, tile in enumerate(self.tiles):
                    x, y = tile_origin(i, len(self.tiles), w, h)
                    canvas[y : y + h, x : x + w] = tile.draw(self.renderers[tile.run.robot], float(t))
                write(overlay(canvas, float(t)))
                if progress is not None:
                    progress((n + 1) / len(self.times))
        return VideoInfo(self.out, len(self.times), cols * w, rows * h, float(self.times[-1] - self.times[0]),
                         time.perf_counter() - self.started)  # fmt: skip

    def close(self) -> None:
        for r in self.renderers.values():
            r.close()
        self.renderers = {}

    def __enter__(self) -> Video:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def render_video(runs: list[Run], out: Path, settings: Settings, progress: Progress | None = None,
                 robots: dict[str, Robot] | None = None) -> VideoInfo:  # fmt: skip
    """Render the runs side by side (one run: one tile) into `out` (.mp4: H.264; .gif), written
    atomically. robots: loaded robots by name (default: loaded from the runs' run.json)."""
    with Video(runs, out, settings, robots) as video:
        return video.write(progress)


@contextlib.contextmanager
def _writer(path: Path, size: tuple[int, int], fps: float) -> Iterator[Callable[[np.ndarray], None]]:
    """Frames into ffmpeg (imageio-ffmpeg's own binary) into a temporary sibling, renamed to `path`
    when complete: an interrupted render leaves no half file, and an older video stays until then.

    mp4: H.264 (libx264, CRF 23, yuv420p: what browsers and players take). GIF: one palette for the
    whole clip (ffmpeg's palettegen/paletteuse, 64 colours, no dither: dither noise changes pixels that
    did not change and costs most of a GIF's size), which keeps previews small."""
    import imageio_ffmpeg

    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    if path.suffix.lower() == ".gif":
        kw = dict(
            codec="gif", pix_fmt_out="pal8", output_params=["-vf",
            "split[a][b];[a]palettegen=max_colors=64:stats_mode=full[p];[b][p]paletteuse=dither=none:diff_mode=rectangle",
            "-loop", "0"],
        )  # fmt: skip
    else:
        kw = dict(codec="libx264", pix_fmt_out="yuv420p",
                  output_params=["-crf", "23", "-preset", "veryfast", "-movflags", "+faststart"])  # fmt: skip
    gen = imageio_ffmpeg.write_frames(
        str(tmp), size, fps=fps, quality=None, macro_block_size=2, ffmpeg_log_level="error", **kw
    )
    gen.send(None)
    done = False
    try:
        yield lambda frame: gen.send(np.ascontiguousarray(frame))
        done = True
    finally:
        try:
            gen.close()
        finally:
            if done and tmp.is_file():
                os.replace(tmp, path)
            else:
                tmp.unlink(missing_ok=True)
