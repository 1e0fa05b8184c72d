"""The SimRoach2 design process (paper §2.5, Table 3) as tools.

Stages, each a function here and a ``sns design`` subcommand (see ``docs/design.md``):

* :mod:`.posture` — rest posture, eqs. (6)-(7), per leg, SLSQP with g(x) = h_des;
* :mod:`.passive` — joint stiffness from the Jacobian-transpose weight torques and damping;
* :mod:`.muscles` — attachment geometry, rest lengths, l_width, S_m, x_off, y_off;
* :mod:`.tune` — per-joint PI tuning (G_syn,P, G_syn,I, T_max,ext, T_max,flx) on eq. (8);
* :mod:`.report` — the table and figures.

Under them: :mod:`.stages` (the stage functions and the generated files), :mod:`.common`
(validated reading and atomic writing of those files), :mod:`.metrics` (step-response metrics
and eq. 8), :mod:`.optimize` (the per-joint search), :mod:`.rig` and :mod:`.body_rig` (the
1-DOF tuning rig and the body leg rig that validates it), :mod:`.specs` (what a rig needs of
a joint) and :mod:`.cli` (the subcommands).
"""
