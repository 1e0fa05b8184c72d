"""Videos of a closed-loop run: frames drawn headless (:mod:`sns_compiler.body.render`) with the
simulated time stamped, piped to ffmpeg, written atomically (a temporary beside the target,
moved into place when complete).

A world without a PyBullet client of its own (MuJoCo) is drawn through a kinematic PyBullet copy
of its body; by default that copy and the encoder run in a process of their own
(:class:`RenderProcess`): the loop sends each frame's pose (base pose and joint angles, ~300
bytes) and goes on, so the frames (~33 ms each at 320×240 on one core) are drawn on another core
while the loop runs, not between its steps. The frames are the same as drawn in the loop's own
process (tests/body/test_video_engines.py).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
from typing import Any

import numpy as np

from .. import fileio
from ..errors import Loc, SNSError


def find_ffmpeg() -> str | None:
    """The ffmpeg executable for videos: ``ffmpeg`` on the PATH, else the one the optional
    ``imageio-ffmpeg`` package ships, else None."""
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    try:
        import imageio_ffmpeg  # type: ignore[import-not-found]

        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # noqa: BLE001 - optional dependency
        return None


_H264: dict[str, bool] = {}


def has_h264(exe: str) -> bool:
    """Whether this ffmpeg has an H.264 encoder (libx264 or libopenh264); asked once per binary."""
    if exe not in _H264:
        try:
            res = subprocess.run([exe, "-hide_banner", "-encoders"], capture_output=True, text=True,
                                 timeout=20)
            _H264[exe] = any(f" {enc} " in res.stdout for enc in ("libx264", "libopenh264"))
        except (OSError, subprocess.SubprocessError):
            _H264[exe] = False
    return _H264[exe]


class TimeLabel:
    """White-on-black text "t = 1.234 s" stamped into frames; glyphs rendered once by matplotlib."""

    CHARS = "0123456789.-ts= "

    def __init__(self, height: int):
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.h = max(10, height)
        self.glyphs: dict[str, np.ndarray] = {}
        for c in self.CHARS:
            fig = Figure(figsize=(self.h * 0.62 / 100, self.h / 100), dpi=100)
            fig.patch.set_facecolor("black")
            fig.text(0.5, 0.5, c, color="white", ha="center", va="center",
                     fontsize=self.h * 0.8 * 72 / 100, family="monospace")  # points at 100 dpi
            canvas = FigureCanvasAgg(fig)
            canvas.draw()
            rgba = np.asarray(canvas.buffer_rgba())
            self.glyphs[c] = rgba[:, :, :3].copy()

    def stamp(self, frame: np.ndarray, t_s: float) -> None:
        """Write the label at the top-left corner of ``frame`` (H×W×3 uint8, in place)."""
        x = 2
        for c in f"t = {t_s:.3f} s":
            g = self.glyphs.get(c)
            if g is None:
                continue
            gh, gw = g.shape[:2]
            if x + gw > frame.shape[1] or 2 + gh > frame.shape[0]:
                break
            frame[2 : 2 + gh, x : x + gw] = g
            x += gw


class VideoWriter:
    """Headless frames (TinyRenderer, :mod:`sns_compiler.body.render`) with a camera following
    the body, piped to ffmpeg; a world of another engine is drawn through a kinematic PyBullet
    copy of its body, made at the first frame: in a :class:`RenderProcess` when ``parallel``
    (the default), else in this process between the loop's steps.

    ``codec``: "auto" (H.264 when the ffmpeg found has an encoder for it, else MPEG-4 part 2),
    "h264" (an error if unavailable) or "mpeg4"; ``overlay`` stamps the simulated time."""

    worker: RenderProcess | None = None
    parallel = False

    def __init__(self, path, fps, size, flag: str = "--video", codec: str = "auto", overlay: bool = True,
                 parallel: bool = True):
        exe = find_ffmpeg()
        if exe is None:
            raise SNSError.at(
                None,
                "--video needs ffmpeg, which was not found",
                "ffmpeg on PATH or the imageio-ffmpeg package",
            )
        self.size = size
        self.parallel = parallel
        self.viewer = None  # the kinematic PyBullet copy of a body without a PyBullet client
        # written like every other output (sns_compiler.fileio): ffmpeg writes a temporary beside
        # the target, which replaces the target only when the video is complete
        self.path = fileio.check_output(path, flag)
        fileio.clean_stale_temps(self.path)
        self.tmp = self.path.parent / f".{self.path.name}{fileio.TEMP_TAG}{os.getpid()}{self.path.suffix}"
        self.label_height = max(10, size[1] // 16) if overlay else 0
        self.label = None
        if self.path.suffix.lower() == ".gif":
            args = ["-f", "gif"]
            self.codec = "gif"
        else:
            h264 = has_h264(exe)
            if codec == "h264" and not h264:
                raise SNSError.at(Loc("--video-codec"), f"the ffmpeg found ({exe}) has no H.264 encoder",
                                  "--video-codec auto or mpeg4, or an ffmpeg built with libx264")
            if codec != "mpeg4" and h264:
                self.codec = "h264"
                args = ["-pix_fmt", "yuv420p", "-vcodec", "libx264", "-preset", "veryfast", "-crf", "23",
                        "-movflags", "+faststart", "-f", "mp4"]
            else:
                self.codec = "mpeg4"
                args = ["-pix_fmt", "yuv420p", "-vcodec", "mpeg4", "-q:v", "4", "-f", "mp4"]
        self.cmd = [exe, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                    "-s", f"{size[0]}x{size[1]}", "-r", str(fps), "-i", "-", "-an", *args, str(self.tmp)]
        self.proc: Any = None
        if not parallel:
            self._start_encoder()

    def _start_encoder(self) -> None:
        """ffmpeg in this process's care, and the time label's glyphs."""
        self.label = TimeLabel(self.label_height) if self.label_height else None
        # a session of its own: Ctrl-C at the terminal interrupts the run, which then finishes the
        # video with the frames it has, instead of killing the encoder mid-file
        self.proc = subprocess.Popen(self.cmd, stdin=subprocess.PIPE, start_new_session=True)

    def frame(self, world) -> None:
        """Render ``world`` now (its own PyBullet client, or a kinematic PyBullet copy of its body
        for another engine) and send the frame to ffmpeg; with ``parallel``, a world without a
        PyBullet client is drawn by the render process (its pose sent, nothing drawn here)."""
        if self.worker is not None:
            self.worker.send(world)
            return
        if self.proc is None:  # the first frame of a parallel writer
            if getattr(world, "client", None) is None:
                self.worker = RenderProcess(world, self.size, self.label_height, self.cmd)
                self.worker.send(world)
                return
            self._start_encoder()  # a PyBullet world is drawn from its own client, here
        from .render import PoseViewer, render

        if getattr(world, "client", None) is None and self.viewer is None:
            self.viewer = PoseViewer(world)
        rgb = render(world, self.size, self.viewer)
        if self.label is not None:
            self.label.stamp(rgb, float(world.t))
        self.proc.stdin.write(rgb.tobytes())

    def close(self) -> None:
        """Finish the video and put it in place (the temporary is removed if ffmpeg failed)."""
        if self.viewer is not None:
            self.viewer.close()
            self.viewer = None
        if self.worker is not None:
            code = self.worker.close()
            self.worker = None
        elif self.proc is not None:
            if self.proc.stdin:
                self.proc.stdin.close()
            code = self.proc.wait()
        else:  # no frame was sent
            self._start_encoder()
            self.proc.stdin.close()
            code = self.proc.wait()
        if code == 0 and self.tmp.exists():
            os.replace(self.tmp, self.path)
        else:
            with contextlib.suppress(OSError):
                self.tmp.unlink()
            raise SNSError.at(Loc(str(self.path)), f"ffmpeg failed (exit {code}) writing the video",
                              "a writable video path")


class RenderProcess:
    """The frames of a body world without a PyBullet client, drawn and encoded in a Python process
    of its own (``python -m sns_compiler.body.render_worker``), fed with poses through a pipe.

    The child gets the body (its URDF model, spawn height and joint names), the frame size, the
    label height and the ffmpeg command once, then one ``(t, base position, base orientation,
    joint angles)`` per frame (pickled; floats as the world reports them, so it draws what
    :func:`sns_compiler.body.render.render` would draw here); ``None`` ends the video. It ignores
    SIGINT (an interrupted run still finishes the frames sent) and exits with ffmpeg's code. A
    full pipe makes :meth:`send` wait: a loop faster than the drawing is held to its pace only
    after a few hundred frames ahead."""

    def __init__(self, world, size: tuple[int, int], label_height: int, cmd: list[str]):
        import pickle
        import sys

        self._pickle = pickle
        self.proc = subprocess.Popen([sys.executable, "-m", "sns_compiler.body.render_worker"],
                                     stdin=subprocess.PIPE, start_new_session=True)
        self.broken = False
        self._write((world.model, float(world.spawn_height), list(world.joints), tuple(size),
                     int(label_height), list(cmd)))

    def _write(self, obj) -> None:
        if self.broken:
            return
        try:
            self._pickle.dump(obj, self.proc.stdin, protocol=self._pickle.HIGHEST_PROTOCOL)
        except (BrokenPipeError, OSError):
            self.broken = True  # the child died: close() reports it

    def send(self, world) -> None:
        """The pose of ``world`` now, to be drawn as the next frame."""
        pos, orn = world.base_pose()
        q, _ = world.read_joints()
        self._write((float(world.t), pos.tolist(), orn.tolist(), q.tolist()))

    def close(self) -> int:
        """End the video; the child's exit code (ffmpeg's; nonzero if the child failed)."""
        self._write(None)
        with contextlib.suppress(OSError):
            self.proc.stdin.close()
        return self.proc.wait()


def render_main() -> int:
    """The render process (see :class:`RenderProcess`): reads its setup and the poses from stdin."""
    import pickle
    import sys

    from .render import PoseViewer, camera_image

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    src = sys.stdin.buffer
    model, spawn_height, joints, size, label_height, cmd = pickle.load(src)
    viewer = PoseViewer.of_model(model, spawn_height, joints)
    label = TimeLabel(label_height) if label_height else None
    enc = subprocess.Popen(cmd, stdin=subprocess.PIPE, start_new_session=True)
    try:
        while True:
            try:
                msg = pickle.load(src)
            except EOFError:  # the parent died: end the video with what came
                break
            if msg is None:
                break
            t, pos, orn, q = msg
            viewer.sync_pose(pos, orn, q)
            rgb = camera_image(viewer.client, pos, size)
            if label is not None:
                label.stamp(rgb, t)
            enc.stdin.write(rgb.tobytes())
    finally:
        viewer.close()
        with contextlib.suppress(OSError):
            enc.stdin.close()
    return enc.wait()

