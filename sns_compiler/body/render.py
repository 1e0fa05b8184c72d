"""Headless video frames of a body world: PyBullet's TinyRenderer (CPU), a camera following the body.

A PyBullet :class:`~sns_compiler.body.world.BodyWorld` is rendered from its own client. Any
other world (:class:`~sns_compiler.body.mujoco_world.MujocoWorld`, ``client`` None) is drawn
through a :class:`PoseViewer`: a kinematic PyBullet copy of the body (a DIRECT client, the same
URDF and ground plane, so the same look), never stepped, whose base pose and joint angles are
copied from the running world before every frame. Neither needs a GPU, EGL or OSMesa.
"""

from __future__ import annotations

import numpy as np

from .engine import pb

#: the camera: distance [cm], yaw, pitch [deg] around a target at this height [cm] above the
#: base's COM on the ground; vertical field of view [deg], near and far planes [cm]
CAMERA_DISTANCE, CAMERA_YAW, CAMERA_PITCH, CAMERA_TARGET_Z = 9.0, 45.0, -25.0, 0.6
FOV, NEAR, FAR = 45.0, 0.1, 100.0


def camera_image(client: int, base_pos, size: tuple[int, int]) -> np.ndarray:
    """An RGB frame (height × width × 3, uint8) of PyBullet client ``client`` seen by the
    following camera aimed above ``base_pos`` (the base COM [cm]); ``size`` is (width, height)."""
    target = [float(base_pos[0]), float(base_pos[1]), CAMERA_TARGET_Z]
    view = pb.computeViewMatrixFromYawPitchRoll(
        target, CAMERA_DISTANCE, CAMERA_YAW, CAMERA_PITCH, 0.0, 2, physicsClientId=client
    )
    proj = pb.computeProjectionMatrixFOV(FOV, size[0] / size[1], NEAR, FAR, physicsClientId=client)
    img = pb.getCameraImage(
        size[0], size[1], view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=client
    )
    rgba = np.asarray(img[2], dtype=np.uint8).reshape(size[1], size[0], 4)
    return np.ascontiguousarray(rgba[:, :, :3])


class PoseViewer:
    """A kinematic PyBullet copy of a world's body, for rendering only.

    Built from the world's URDF model (a :class:`~sns_compiler.body.world.BodyWorld` with the
    default settings: the same ground plane and visuals as a PyBullet run), never stepped.
    :meth:`sync` copies the base pose (the base COM and its principal-axes orientation, as
    ``base_pose`` reports it in both engines) and the actuated joint angles.

    Args:
        world: the running world (anything with ``model``, ``joints``, ``base_pose`` and
            ``read_joints``).
    """

    def __init__(self, world):
        from .world import BodyWorld, WorldSettings

        self.view = BodyWorld(world.model, WorldSettings(base_height=float(world.spawn_height)), feet={})
        v = self.view
        self.client, self.body = v.client, v.body
        self._jidx = [v.joint_index[j] for j in world.joints]

    @classmethod
    def of_model(cls, model, spawn_height: float, joints: list[str]) -> PoseViewer:
        """A viewer of a body given by its URDF model, spawn height (cm) and actuated joints (the
        render process's: it has no world)."""
        from types import SimpleNamespace

        return cls(SimpleNamespace(model=model, spawn_height=spawn_height, joints=joints))

    def sync(self, world) -> None:
        """Put the copy in the pose of ``world``'s body now (base pose, joint angles)."""
        pos, orn = world.base_pose()
        q, _ = world.read_joints()
        self.sync_pose(pos, orn, q)

    def sync_pose(self, pos, orn, q) -> None:
        """Put the copy in a pose: base COM position (cm), orientation (quaternion xyzw), joint
        angles (rad, in the world's joint order)."""
        c, b = self.client, self.body
        pb.resetBasePositionAndOrientation(
            b, [float(x) for x in pos], [float(x) for x in orn], physicsClientId=c
        )
        for j, qi in zip(self._jidx, q, strict=True):
            pb.resetJointState(b, j, float(qi), 0.0, physicsClientId=c)

    def close(self) -> None:
        """Disconnect the copy's PyBullet client; calling it again does nothing."""
        self.view.close()


def render(world, size: tuple[int, int], viewer: PoseViewer | None = None) -> np.ndarray:
    """An RGB frame of ``world`` (see :func:`camera_image`): from its own PyBullet client, or,
    for a world without one, from ``viewer`` synced to it first (required then)."""
    pos, _ = world.base_pose()
    client = getattr(world, "client", None)
    if client is None:
        if viewer is None:
            raise ValueError("a world without a PyBullet client is rendered through a PoseViewer")
        viewer.sync(world)
        client = viewer.client
    return camera_image(client, pos, size)
