"""Bodies on MuJoCo or PyBullet bound to networks through a muscle and joint mapping file.

Modules:

* :mod:`.units` -- the scaled (cm-g-s) unit system of bodies and conversions;
* :mod:`.urdf_model` -- a URDF as a kinematic tree in numpy (no PyBullet): forward kinematics,
  Jacobians, masses, inertias, DOF count;
* :mod:`.muscles` -- numba kernels of the linear Hill muscle (eqs. 1-3) and the passive
  element (eq. 4), the implicit damper;
* :mod:`.world` -- PyBullet setup (units, plane, solver, torque control, sticky feet) and
  :class:`.world.MusculoskeletalBody`;
* :mod:`.mujoco_world` -- the same world on MuJoCo (SimRoach2's engine: ``time.engine``);
* :mod:`.render` -- video frames with PyBullet's CPU renderer, for either engine;
* :mod:`.mapping` -- the mapping file (pydantic models, loader with imports, positions);
* :mod:`.closed_loop` -- stepping a network and a body together, recording, video;
* :mod:`.walk` -- ``sns walk``: the SimRoach2 walking run with its gait report;
* :mod:`.gait` -- gait measures of a recording (stance, frequency, duty factor, phase, speed);
* :mod:`.modes` -- the body's fastest joint-space mode and the physics step it allows;
* :mod:`.scripted_gait` -- a scripted tripod gait through the tuned joint controllers.

How a body is bound to a network and stepped is described in ``docs/closed-loop.md``; walking
in ``docs/walking.md``.
"""
