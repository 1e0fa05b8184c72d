"""Video frames with both engines (sns_compiler.body.render, sns_compiler.body.video).

A PyBullet world is rendered from its own client exactly as before the MuJoCo path existed (the
reference below is the frame code of that time, kept verbatim); a MuJoCo world is rendered
through a kinematic PyBullet copy of its body (PoseViewer) put in its pose before every frame.
Frames are captured with a fake ffmpeg (no encoder needed); skipped without ``mujoco``.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import sns_compiler.body.closed_loop as cl  # noqa: E402
import sns_compiler.body.video as video  # noqa: E402
from sns_compiler.body.engine import pb  # noqa: E402
from sns_compiler.body.mapping import load_mapping  # noqa: E402
from sns_compiler.body.mujoco_world import MujocoWorld  # noqa: E402
from sns_compiler.body.render import PoseViewer, camera_image, render  # noqa: E402
from sns_compiler.body.world import BodyWorld  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MAPPING = ROOT / "bodies" / "simroach2" / "simroach2.yaml"
BENCH_NET = ROOT / "bodies" / "simroach2" / "bench" / "simroach2_size.yaml"
SIZE = (320, 240)


@pytest.fixture(scope="module")
def mapping():
    """The shipped mapping on PyBullet (its other engine): the frames' reference."""
    return load_mapping(MAPPING).on_engine("pybullet")


def mujoco_mapping(mp):
    """The mapping on MuJoCo with MuJoCo's own defaults."""
    return mp.on_engine("mujoco")


def _reference_frame(world, size):
    """The PyBullet frame as _VideoWriter.frame drew it before the MuJoCo path (verbatim)."""
    pos, _ = world.base_pose()
    target = [float(pos[0]), float(pos[1]), 0.6]
    view = pb.computeViewMatrixFromYawPitchRoll(
        target, 9.0, 45.0, -25.0, 0.0, 2, physicsClientId=world.client
    )
    proj = pb.computeProjectionMatrixFOV(
        45.0, size[0] / size[1], 0.1, 100.0, physicsClientId=world.client
    )
    img = pb.getCameraImage(
        size[0], size[1], view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=world.client
    )
    rgba = np.asarray(img[2], dtype=np.uint8).reshape(size[1], size[0], 4)
    return np.ascontiguousarray(rgba[:, :, :3])


class _Sink(io.BytesIO):
    """A fake ffmpeg stdin: keeps every frame written."""

    def __init__(self):
        super().__init__()
        self.frames: list[bytes] = []

    def write(self, b):
        self.frames.append(bytes(b))
        return len(b)


def _writer(size=SIZE, overlay=True):
    """A _VideoWriter whose ffmpeg is a sink (its frame() is the one under test)."""
    vw = video.VideoWriter.__new__(video.VideoWriter)
    vw.size, vw.viewer = size, None
    vw.label = video.TimeLabel(max(10, size[1] // 16)) if overlay else None
    vw.proc = type("P", (), {"stdin": _Sink()})()
    return vw


def _frames(vw):
    w, h = vw.size
    return [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in vw.proc.stdin.frames]


def _settle(body, steps, rest):
    V = np.full(len(body.muscles.T), rest)  # mV: every motor neuron at rest
    for f in body.world.foot_names:
        body.world.stick(f)
    for _ in range(steps):
        body.step(V)


def test_pybullet_frames_are_unchanged(mapping):
    """A PyBullet world's frames (writer and render()) are bit-identical to the old frame code,
    the time label stamped on top as before; no viewer is made."""
    body = mapping.build_body()
    w = body.world
    try:
        _settle(body, 100, mapping.motor_rest)
        ref = _reference_frame(w, SIZE)
        assert np.array_equal(render(w, SIZE), ref)
        vw = _writer()
        vw.frame(w)
        assert vw.viewer is None
        stamped = ref.copy()
        vw.label.stamp(stamped, float(w.t))
        assert np.array_equal(_frames(vw)[0], stamped)
        assert not np.array_equal(stamped, ref)  # the label is there
    finally:
        w.close()


def _random_pose(w, mapping, seed=1):
    """Joint angles uniform within their limits, the base moved and turned 0.4 rad."""
    rng = np.random.default_rng(seed)
    lo = np.array([mapping.model.joints[j].lower for j in w.joints])
    hi = np.array([mapping.model.joints[j].upper for j in w.joints])
    w.set_joint_positions(lo + (hi - lo) * rng.random(w.n))
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    w.mj_data.qpos[0:3] = [1.3, -0.7, 1.6]
    w.mj_data.qpos[3:7] = [np.cos(0.2), *(np.sin(0.2) * axis)]
    w._kin_fresh = w._fresh = False


def test_viewer_takes_the_mujoco_pose(mapping):
    """The kinematic copy of a MuJoCo body in a random pose: every link's COM where MuJoCo has it
    (measured 2e-15 cm) and its frame turned the same (rotation matrices within 1.2e-7, PyBullet's
    link frames); its frame pixel-identical to a PyBullet BodyWorld put in the same q and base pose."""
    w = MujocoWorld(mapping.model, mujoco_mapping(mapping).world_settings())
    pw = BodyWorld(mapping.model, mapping.world_settings())
    v = PoseViewer(w)
    try:
        _random_pose(w, mapping)
        v.sync(w)
        w._kinematics()
        d = w.mj_data
        n = 0
        for link, b in w.link_index.items():
            li = v.view.link_index[link]
            if li == -1:
                p, _ = pb.getBasePositionAndOrientation(v.body, physicsClientId=v.client)
                np.testing.assert_allclose(p, d.xipos[b], rtol=0, atol=1e-12)
                continue
            st = pb.getLinkState(v.body, li, computeForwardKinematics=1, physicsClientId=v.client)
            np.testing.assert_allclose(st[0], d.xipos[b], rtol=0, atol=1e-12)  # cm
            R = np.array(pb.getMatrixFromQuaternion(st[5])).reshape(3, 3)
            np.testing.assert_allclose(R, d.xmat[b].reshape(3, 3), rtol=0, atol=1e-6)
            n += 1
        assert n == len(mapping.model.links) - 1
        pos, orn = w.base_pose()
        q, _ = w.read_joints()
        pw.set_joint_positions(q)
        pb.resetBasePositionAndOrientation(pw.body, pos.tolist(), orn.tolist(), physicsClientId=pw.client)
        img_mj = render(w, SIZE, v)
        img_pb = render(pw, SIZE)
        assert np.array_equal(img_mj, img_pb)
        # and the pose matters: the body at rest elsewhere draws a different frame
        pw.set_joint_positions(np.zeros(pw.n))
        assert np.count_nonzero(np.any(render(pw, SIZE) != img_mj, axis=2)) > 1000
        with pytest.raises(ValueError):
            render(w, SIZE)  # no client, no viewer
    finally:
        v.close()
        pw.close()
        w.close()


def test_mujoco_writer_frames_follow_the_body(mapping):
    """The writer on a MuJoCo body standing (two frames 50 ms apart): it makes its viewer at the first frame,
    and each frame equals a PyBullet world put in the MuJoCo body's pose at that moment."""
    body = mujoco_mapping(mapping).build_body()
    w = body.world
    pw = BodyWorld(mapping.model, mapping.world_settings())
    vw = _writer(overlay=False)
    try:
        poses = []
        for _ in range(2):
            _settle(body, 100, mapping.motor_rest)
            vw.frame(w)
            poses.append((*w.base_pose(), w.read_joints()[0].copy()))
        assert isinstance(vw.viewer, PoseViewer)
        frames = _frames(vw)
        assert len(frames) == 2
        for frame, (pos, orn, q) in zip(frames, poses, strict=True):
            pw.set_joint_positions(q)
            pb.resetBasePositionAndOrientation(pw.body, pos.tolist(), orn.tolist(), physicsClientId=pw.client)
            assert np.array_equal(frame, render(pw, SIZE))
        vw.viewer.close()
    finally:
        pw.close()
        w.close()


def _capture(monkeypatch):
    """Fake ffmpeg for run_closed_loop: the frames written go to the returned list."""
    sink = _Sink()
    real = video.subprocess.Popen

    class FakeFFmpeg:
        def __new__(cls, args, *a, **k):
            if "rawvideo" not in args:  # not the encoder (e.g. imageio-ffmpeg's own checks)
                return real(args, *a, **k)
            return super().__new__(cls)

        def __init__(self, args, stdin=None, **k):
            self.tmp, self.stdin = Path(args[-1]), sink

        def wait(self):
            self.tmp.write_bytes(b"video")
            return 0

    monkeypatch.setattr(video.subprocess, "Popen", FakeFFmpeg)
    monkeypatch.setattr(video, "find_ffmpeg", lambda: "ffmpeg")
    monkeypatch.setattr(video, "has_h264", lambda exe: True)
    return sink.frames


def _empty_ground(mapping, base_pos):
    """The frame without the body (the ground alone, the same camera)."""
    pw = BodyWorld(mapping.model, mapping.world_settings())
    pb.removeBody(pw.body, physicsClientId=pw.client)
    img = camera_image(pw.client, base_pos, SIZE)
    pw.close()
    return img


def test_mujoco_closed_loop_video_shows_the_body_as_pybullet_does(mapping, monkeypatch, tmp_path):
    """``run_closed_loop(..., video=...)`` on MuJoCo (the bench network, 100 ms, 50 fps): 5
    frames; the body covers thousands of pixels over the bare ground, and each frame differs
    from the PyBullet run's frame in under 1 % of its pixels (measured 0.05-0.12 %: the two
    engines stand the body nearly alike)."""
    import sns_compiler as sns

    net = sns.compile_file(BENCH_NET)
    frames = {}
    for engine, mp in (("pybullet", mapping), ("mujoco", mujoco_mapping(mapping))):
        sink = _capture(monkeypatch)
        res = cl.run_closed_loop(net, mp, 100.0, video=tmp_path / f"{engine}.mp4", video_size=SIZE,
                                 video_fps=50, progress=False, video_parallel=False)
        assert res.failure is None and res.video == tmp_path / f"{engine}.mp4"
        frames[engine] = [np.frombuffer(f, np.uint8).reshape(SIZE[1], SIZE[0], 3) for f in sink]
        base = res.data["base_pos"][-1]
    assert len(frames["mujoco"]) == len(frames["pybullet"]) == 5
    body_px = np.count_nonzero(np.any(frames["mujoco"][-1] != _empty_ground(mapping, base), axis=2))
    print(f"\n  body pixels {body_px} of {SIZE[0] * SIZE[1]}")
    assert body_px > 3000
    for a, b in zip(frames["mujoco"], frames["pybullet"], strict=True):
        diff = np.count_nonzero(np.any(a != b, axis=2)) / (SIZE[0] * SIZE[1])
        print(f"  MuJoCo vs PyBullet frame: {100 * diff:.3f} % of pixels differ")
        assert diff < 0.01


def _decoded(path, exe):
    """The frames of a video file, decoded by ffmpeg to RGB bytes."""
    import subprocess

    cmd = [exe, "-loglevel", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"]
    out = subprocess.run(cmd, capture_output=True, check=True).stdout
    return np.frombuffer(out, np.uint8).reshape(-1, SIZE[1], SIZE[0], 3)


def test_mujoco_frames_drawn_in_the_render_process_equal_those_drawn_in_the_loop(mapping, tmp_path):
    """A MuJoCo run's video made by the render process (the default) and made between the loop's
    steps (``video_parallel=False``): the same frames, decoded from MPEG-4 files written by the
    same encoder (100 ms at 50 fps: 5 frames, the time label on)."""
    exe = video.find_ffmpeg()
    if exe is None:
        pytest.skip("no ffmpeg")
    import sns_compiler as sns

    net = sns.compile_file(BENCH_NET)
    mp = mujoco_mapping(mapping)
    out = {}
    for parallel in (True, False):
        path = tmp_path / f"parallel_{parallel}.mp4"
        res = cl.run_closed_loop(net, mp, 100.0, video=path, video_size=SIZE, video_fps=50, progress=False,
                                 video_parallel=parallel, video_codec="mpeg4")
        assert res.failure is None and res.video == path and path.exists()
        out[parallel] = _decoded(path, exe)
    assert out[True].shape[0] == 5
    assert np.array_equal(out[True], out[False])
    assert len({f.tobytes() for f in out[True]}) > 1  # the label's time changes from frame to frame


def test_a_render_process_that_fails_is_reported(mapping, tmp_path, monkeypatch):
    """ffmpeg failing in the render process (here: a command that exits 1 at once) makes close()
    raise the video error, and no video file is left."""
    body = mujoco_mapping(mapping).build_body()
    w = body.world
    try:
        vw = video.VideoWriter(tmp_path / "v.mp4", 30, SIZE, codec="mpeg4")
        vw.cmd = [sys.executable, "-c", "import sys; sys.stdin.buffer.read(); sys.exit(1)"]
        vw.frame(w)
        vw.frame(w)
        with pytest.raises(video.SNSError, match="ffmpeg failed"):
            vw.close()
        assert not (tmp_path / "v.mp4").exists()
    finally:
        w.close()
