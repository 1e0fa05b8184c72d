# yaml-language-server: $schema=../../sns.schema.json
# The SimRoach2 leg: per joint a tuned PI controller, a latch CPG following the leg's phase and a
# commanded-position shaper; the leg's phase (CTr latch) switched by ThC1's PEP and AEP; the foot
# stick. docs/walking.md explains each unit and which parts are reconstructed.
version: 1
doc: SimRoach2 leg templates (front legs with ThC3, middle and hind legs with TrF).
imports: [../lib/pi_controller.yaml, ../lib/cpg.yaml, ../lib/stepping.yaml, ../lib/differentiator.yaml, ../lib/height.yaml]
templates:
  front_leg:
    doc: >-
      Front leg: ThC2, ThC1, ThC3, CTr, FTi (paper Table 1).
    params:
      thc2_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      thc2_kI: {dim: dimensionless}
      thc2_gint: {dim: conductance}
      thc2_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      thc2_max: {dim: dimensionless}
      thc2_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      thc2_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      thc1_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      thc1_kI: {dim: dimensionless}
      thc1_gint: {dim: conductance}
      thc1_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      thc1_max: {dim: dimensionless}
      thc1_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      thc1_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      thc3_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      thc3_kI: {dim: dimensionless}
      thc3_gint: {dim: conductance}
      thc3_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      thc3_max: {dim: dimensionless}
      thc3_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      thc3_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      ctr_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      ctr_kI: {dim: dimensionless}
      ctr_gint: {dim: conductance}
      ctr_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      ctr_max: {dim: dimensionless}
      ctr_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      ctr_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      fti_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      fti_kI: {dim: dimensionless}
      fti_gint: {dim: conductance}
      fti_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      fti_max: {dim: dimensionless}
      fti_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      fti_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      stance_gain: {default: 0.5, doc: "Stance compliance: the motor neurons are shunted to this ratio in stance (the leg is a closed chain).", min: 0.01, max: 0.99}
      tau_swing: {default: "5 ms", doc: "How fast a joint's command moves to its swing target."}
      tau_stance: {default: "30 ms", doc: "How fast it ramps to its stance target (stance legs push gradually)."}
      C_pi: {default: "2 nF", doc: "Capacitance of the PI controllers' neurons (the tuning's)."}
      c_stride: {default: 0.5, doc: "Stroke ratio of a short stride (descending slow command)."}
      pep_angle: {default: "thc1_st + 0.05", doc: "ThC1 angle (rad) of the PEP: stance ends below it."}
      aep_angle: {default: "thc1_sw - 0.05", doc: "ThC1 angle (rad) of the AEP: swing ends above it."}
      U_pep: {default: "20 mV * (pep_angle - thc1_min) / (thc1_max - thc1_min)", doc: "PEP level of ThC1's perceived position."}
      U_aep: {default: "20 mV * (aep_angle - thc1_min) / (thc1_max - thc1_min)", doc: "AEP level."}
      hc_kThC2: {default: 0.5, doc: "Height control: addition gain of ThC2 in the leg-length estimate (generated/gains.yaml)."}
      hc_kCTr: {default: 0.5, doc: "Height control: addition gain of CTr."}
      hc_ref: {default: "10 mV", doc: "Height control: level of the leg-length neuron at the desired posture."}
      hc_g: {default: "0.5 uS", doc: "Height control: conductance onto CTr's command per unit of height_gain."}
      height_gain: {default: 1, doc: "Height control loop gain: the CTr command moves height_gain/|dh/dθ_CTr| rad per cm of height lost.", min: 0, max: 10}
      height_control: {default: 1, doc: "1: height control on, 0: off.", min: 0, max: 1}
    neuron_types:
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
    synapse_types:
      copy: {dE: "160 mV", g_max: "transmission(k=1, dE=160 mV)"}
      flip: {dE: "160 mV", g_max: "1 uS", E_lo: "-58 mV", E_hi: "-56 mV"}
      up: {dE: "160 mV", g_max: "0 uS"}
      down: {dE: "-40 mV", g_max: "0 uS"}
      stance_phase: {dE: "160 mV", g_max: "12 uS / 148"}
      stance_load: {dE: "160 mV", g_max: "8 uS / 152", E_lo: "-60 mV", E_hi: "-56 mV"}
      stance_veto: {dE: "-40 mV", g_max: "2 uS"}
      pulse: {dE: "160 mV", g_max: "1 uS", E_lo: "-60 mV", E_hi: "-57 mV"}
      comply: {dE: "0 mV", g_max: "modulation(c=stance_gain)"}
      steep: {dE: "160 mV", g_max: "transmission(k=1, R=20 mV, dE=160 mV)", E_lo: "-60 mV", E_hi: "-59.5 mV", doc: "A detector's output as a switch: full scale 0.5 mV past its threshold."}
      hc_out: {dE: "-40 mV", g_max: "height_control * height_gain * hc_g", doc: "Height error -> CTr command, towards depression."}
    neurons:
      load: {type: nrn, doc: "Tarsus load: 1 nA per mN (the mapping's load sensor)."}
      contact: {type: nrn, doc: "Tarsus contact (the mapping's contact sensor)."}
      stance: {type: nrn, doc: "Foot stick: stance phase AND load (the mapping's foot rule, above -45 mV)."}
      stride: {type: nrn, doc: "Short-stride command relay."}
      hold: {type: nrn, doc: "Stand command relay."}
      reset: {type: nrn, doc: "Integrator reset: held in stance, and a pulse at every stance/swing switch."}
    instances:
      phase: {template: leg_switch}
      height: {template: height_control, params: {k1: hc_kThC2, k2: hc_kCTr, U_ref: hc_ref, gate_lo: "160 mV * 14 / 154", gate_width: "160 mV * 15 / 155 - 160 mV * 14 / 154"}}
      edge_stance: {template: differentiator, params: {tau_fast: "2 ms", tau_slow: "10 ms", k: 0.5}}
      edge_swing: {template: differentiator, params: {tau_fast: "2 ms", tau_slow: "10 ms", k: 0.5}}
      # the detectors read ThC1's perceived position through a 'copy' synapse (transmission,
      # k = 1, dE = 160 mV: U_copy = 160·U/(140 + U) mV), so their thresholds are the copies of
      # the PEP and AEP levels U = R·(θ − θmin)/(θmax − θmin)
      pep: {template: below_threshold, params: {U_th: "160 mV * U_pep / (140 mV + U_pep)"}}
      aep: {template: above_threshold, params: {U_th: "160 mV * U_aep / (140 mV + U_aep)"}}
      thc2: {template: pi_controller, params: {theta_min: thc2_min, theta_max: thc2_max, k_P: thc2_kP, k_I: thc2_kI, g_int: thc2_gint, C: C_pi}}
      thc2_cpg: {template: half_center, params: {delta: "-1 mV"}}
      thc2_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
      thc1: {template: pi_controller, params: {theta_min: thc1_min, theta_max: thc1_max, k_P: thc1_kP, k_I: thc1_kI, g_int: thc1_gint, C: C_pi}}
      thc1_cpg: {template: half_center, params: {delta: "-1 mV"}}
      thc1_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
      thc3: {template: pi_controller, params: {theta_min: thc3_min, theta_max: thc3_max, k_P: thc3_kP, k_I: thc3_kI, g_int: thc3_gint, C: C_pi}}
      thc3_cpg: {template: half_center, params: {delta: "-1 mV"}}
      thc3_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
      ctr: {template: pi_controller, params: {theta_min: ctr_min, theta_max: ctr_max, k_P: ctr_kP, k_I: ctr_kI, g_int: ctr_gint, C: C_pi}}
      ctr_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
      fti: {template: pi_controller, params: {theta_min: fti_min, theta_max: fti_max, k_P: fti_kP, k_I: fti_kI, g_int: fti_gint, C: C_pi}}
      fti_cpg: {template: half_center, params: {delta: "-1 mV"}}
      fti_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
    synapses:
      - {from: thc1.pp, to: pep.in, type: copy}
      - {from: thc1.pp, to: aep.in, type: copy}
      - {from: pep.out, to: phase.trigger, type: steep}
      # height control (paper §2.4.4): leg length from the joints' perceived positions, gated
      # by the foot's stance AND load (the stance neuron past 14-15 mV, the stick level), onto CTr
      - {from: thc2.pp, to: height.j1, type: copy}
      - {from: ctr.pp, to: height.j2, type: copy}
      - {from: stance, to: height.gate, type: copy}
      - {from: height.out, to: ctr.cp, type: hc_out}
      - {from: aep.out, to: phase.aep, type: steep}
      - {from: hold, to: phase.stand, type: copy}
      - {from: phase.stance, to: stance, type: stance_phase}
      - {from: load, to: stance, type: stance_load}
      - {from: phase.swing, to: stance, type: stance_veto}
      - {from: phase.stance, to: edge_stance.in, type: copy}
      - {from: phase.swing, to: edge_swing.in, type: copy}
      - {from: edge_stance.out, to: reset, type: pulse}
      - {from: edge_swing.out, to: reset, type: pulse}
      # the integrators are held at zero in stance (as the scripted test gait does): through the
      # ground the stance legs form a closed chain, in which integrating controllers fight each
      # other and wind up; held, a stance leg is a proportional controller, stiff enough with
      # stance_gain near 1 (simroach2.yaml) to step at 7-8 Hz, every leg at the same frequency
      - {from: phase.stance, to: reset, type: copy}
      - {from: phase.swing, to: thc2_cpg.left, type: flip}
      - {from: phase.stance, to: thc2_cpg.right, type: flip}
      - {from: thc2_cpg.left, to: thc2_cp.swing, type: copy}
      - {from: thc2_cpg.right, to: thc2_cp.stance, type: copy}
      - {from: thc2_cp.m_swing, to: thc2.cp, type: up, g_max: "level_shift(dU=20 mV * (thc2_sw) / (thc2_max - thc2_min), U0=20 mV * (0 - thc2_min) / (thc2_max - thc2_min), dE=160 mV)"}
      - {from: thc2_cp.m_swing, to: thc2.cp, type: down, g_max: "level_shift(dU=20 mV * (thc2_sw) / (thc2_max - thc2_min), U0=20 mV * (0 - thc2_min) / (thc2_max - thc2_min), dE=-40 mV)"}
      - {from: thc2_cp.m_stance, to: thc2.cp, type: up, g_max: "level_shift(dU=20 mV * (thc2_st) / (thc2_max - thc2_min), U0=20 mV * (0 - thc2_min) / (thc2_max - thc2_min), dE=160 mV)"}
      - {from: thc2_cp.m_stance, to: thc2.cp, type: down, g_max: "level_shift(dU=20 mV * (thc2_st) / (thc2_max - thc2_min), U0=20 mV * (0 - thc2_min) / (thc2_max - thc2_min), dE=-40 mV)"}
      - {from: stride, to: thc2_cp.stride, type: copy}
      - {from: hold, to: thc2_cp.hold, type: copy}
      - {from: reset, to: thc2.reset, type: copy}
      - {from: phase.stance, to: thc2.mn_pos, type: comply}
      - {from: phase.stance, to: thc2.mn_neg, type: comply}
      - {from: phase.swing, to: thc1_cpg.left, type: flip}
      - {from: phase.stance, to: thc1_cpg.right, type: flip}
      - {from: thc1_cpg.left, to: thc1_cp.swing, type: copy}
      - {from: thc1_cpg.right, to: thc1_cp.stance, type: copy}
      - {from: thc1_cp.m_swing, to: thc1.cp, type: up, g_max: "level_shift(dU=20 mV * (thc1_sw) / (thc1_max - thc1_min), U0=20 mV * (0 - thc1_min) / (thc1_max - thc1_min), dE=160 mV)"}
      - {from: thc1_cp.m_swing, to: thc1.cp, type: down, g_max: "level_shift(dU=20 mV * (thc1_sw) / (thc1_max - thc1_min), U0=20 mV * (0 - thc1_min) / (thc1_max - thc1_min), dE=-40 mV)"}
      - {from: thc1_cp.m_stance, to: thc1.cp, type: up, g_max: "level_shift(dU=20 mV * (thc1_st) / (thc1_max - thc1_min), U0=20 mV * (0 - thc1_min) / (thc1_max - thc1_min), dE=160 mV)"}
      - {from: thc1_cp.m_stance, to: thc1.cp, type: down, g_max: "level_shift(dU=20 mV * (thc1_st) / (thc1_max - thc1_min), U0=20 mV * (0 - thc1_min) / (thc1_max - thc1_min), dE=-40 mV)"}
      - {from: stride, to: thc1_cp.stride, type: copy}
      - {from: hold, to: thc1_cp.hold, type: copy}
      - {from: reset, to: thc1.reset, type: copy}
      - {from: phase.stance, to: thc1.mn_pos, type: comply}
      - {from: phase.stance, to: thc1.mn_neg, type: comply}
      - {from: phase.swing, to: thc3_cpg.left, type: flip}
      - {from: phase.stance, to: thc3_cpg.right, type: flip}
      - {from: thc3_cpg.left, to: thc3_cp.swing, type: copy}
      - {from: thc3_cpg.right, to: thc3_cp.stance, type: copy}
      - {from: thc3_cp.m_swing, to: thc3.cp, type: up, g_max: "level_shift(dU=20 mV * (thc3_sw) / (thc3_max - thc3_min), U0=20 mV * (0 - thc3_min) / (thc3_max - thc3_min), dE=160 mV)"}
      - {from: thc3_cp.m_swing, to: thc3.cp, type: down, g_max: "level_shift(dU=20 mV * (thc3_sw) / (thc3_max - thc3_min), U0=20 mV * (0 - thc3_min) / (thc3_max - thc3_min), dE=-40 mV)"}
      - {from: thc3_cp.m_stance, to: thc3.cp, type: up, g_max: "level_shift(dU=20 mV * (thc3_st) / (thc3_max - thc3_min), U0=20 mV * (0 - thc3_min) / (thc3_max - thc3_min), dE=160 mV)"}
      - {from: thc3_cp.m_stance, to: thc3.cp, type: down, g_max: "level_shift(dU=20 mV * (thc3_st) / (thc3_max - thc3_min), U0=20 mV * (0 - thc3_min) / (thc3_max - thc3_min), dE=-40 mV)"}
      - {from: stride, to: thc3_cp.stride, type: copy}
      - {from: hold, to: thc3_cp.hold, type: copy}
      - {from: reset, to: thc3.reset, type: copy}
      - {from: phase.stance, to: thc3.mn_pos, type: comply}
      - {from: phase.stance, to: thc3.mn_neg, type: comply}
      - {from: phase.swing, to: ctr_cp.swing, type: copy}
      - {from: phase.stance, to: ctr_cp.stance, type: copy}
      - {from: ctr_cp.m_swing, to: ctr.cp, type: up, g_max: "level_shift(dU=20 mV * (ctr_sw) / (ctr_max - ctr_min), U0=20 mV * (0 - ctr_min) / (ctr_max - ctr_min), dE=160 mV)"}
      - {from: ctr_cp.m_swing, to: ctr.cp, type: down, g_max: "level_shift(dU=20 mV * (ctr_sw) / (ctr_max - ctr_min), U0=20 mV * (0 - ctr_min) / (ctr_max - ctr_min), dE=-40 mV)"}
      - {from: ctr_cp.m_stance, to: ctr.cp, type: up, g_max: "level_shift(dU=20 mV * (ctr_st) / (ctr_max - ctr_min), U0=20 mV * (0 - ctr_min) / (ctr_max - ctr_min), dE=160 mV)"}
      - {from: ctr_cp.m_stance, to: ctr.cp, type: down, g_max: "level_shift(dU=20 mV * (ctr_st) / (ctr_max - ctr_min), U0=20 mV * (0 - ctr_min) / (ctr_max - ctr_min), dE=-40 mV)"}
      - {from: stride, to: ctr_cp.stride, type: copy}
      - {from: hold, to: ctr_cp.hold, type: copy}
      - {from: reset, to: ctr.reset, type: copy}
      - {from: phase.stance, to: ctr.mn_pos, type: comply}
      - {from: phase.stance, to: ctr.mn_neg, type: comply}
      - {from: phase.swing, to: fti_cpg.left, type: flip}
      - {from: phase.stance, to: fti_cpg.right, type: flip}
      - {from: fti_cpg.left, to: fti_cp.swing, type: copy}
      - {from: fti_cpg.right, to: fti_cp.stance, type: copy}
      - {from: fti_cp.m_swing, to: fti.cp, type: up, g_max: "level_shift(dU=20 mV * (fti_sw) / (fti_max - fti_min), U0=20 mV * (0 - fti_min) / (fti_max - fti_min), dE=160 mV)"}
      - {from: fti_cp.m_swing, to: fti.cp, type: down, g_max: "level_shift(dU=20 mV * (fti_sw) / (fti_max - fti_min), U0=20 mV * (0 - fti_min) / (fti_max - fti_min), dE=-40 mV)"}
      - {from: fti_cp.m_stance, to: fti.cp, type: up, g_max: "level_shift(dU=20 mV * (fti_st) / (fti_max - fti_min), U0=20 mV * (0 - fti_min) / (fti_max - fti_min), dE=160 mV)"}
      - {from: fti_cp.m_stance, to: fti.cp, type: down, g_max: "level_shift(dU=20 mV * (fti_st) / (fti_max - fti_min), U0=20 mV * (0 - fti_min) / (fti_max - fti_min), dE=-40 mV)"}
      - {from: stride, to: fti_cp.stride, type: copy}
      - {from: hold, to: fti_cp.hold, type: copy}
      - {from: reset, to: fti.reset, type: copy}
      - {from: phase.stance, to: fti.mn_pos, type: comply}
      - {from: phase.stance, to: fti.mn_neg, type: comply}
    ports:
      swing: {dir: out, neuron: phase.swing, doc: "U = R in swing (for inter-leg influences)."}
      stance_phase: {dir: out, neuron: phase.stance, doc: "U = R in stance."}
      trigger: {dir: in, neuron: phase.trigger, doc: "Swing start: inter-leg influences add here."}
      aep: {dir: in, neuron: phase.aep, doc: "Stance start (also a start-up seed)."}
      stride: {dir: in, neuron: stride}
      hold: {dir: in, neuron: hold}

  rear_leg:
    doc: >-
      Middle or hind leg: ThC2, ThC1, CTr, TrF, FTi (paper Table 1).
    params:
      thc2_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      thc2_kI: {dim: dimensionless}
      thc2_gint: {dim: conductance}
      thc2_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      thc2_max: {dim: dimensionless}
      thc2_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      thc2_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      thc1_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      thc1_kI: {dim: dimensionless}
      thc1_gint: {dim: conductance}
      thc1_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      thc1_max: {dim: dimensionless}
      thc1_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      thc1_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      ctr_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      ctr_kI: {dim: dimensionless}
      ctr_gint: {dim: conductance}
      ctr_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      ctr_max: {dim: dimensionless}
      ctr_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      ctr_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      trf_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      trf_kI: {dim: dimensionless}
      trf_gint: {dim: conductance}
      trf_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      trf_max: {dim: dimensionless}
      trf_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      trf_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      fti_kP: {dim: dimensionless, doc: "Tuned proportional gain (generated/gains.yaml)."}
      fti_kI: {dim: dimensionless}
      fti_gint: {dim: conductance}
      fti_min: {dim: dimensionless, doc: "Joint range (rad), the URDF's limits."}
      fti_max: {dim: dimensionless}
      fti_sw: {default: 0, doc: "Commanded angle (rad) in swing."}
      fti_st: {default: 0, doc: "Commanded angle (rad) in stance."}
      stance_gain: {default: 0.5, doc: "Stance compliance: the motor neurons are shunted to this ratio in stance (the leg is a closed chain).", min: 0.01, max: 0.99}
      tau_swing: {default: "5 ms", doc: "How fast a joint's command moves to its swing target."}
      tau_stance: {default: "30 ms", doc: "How fast it ramps to its stance target (stance legs push gradually)."}
      C_pi: {default: "2 nF", doc: "Capacitance of the PI controllers' neurons (the tuning's)."}
      c_stride: {default: 0.5, doc: "Stroke ratio of a short stride (descending slow command)."}
      pep_angle: {default: "thc1_st + 0.05", doc: "ThC1 angle (rad) of the PEP: stance ends below it."}
      aep_angle: {default: "thc1_sw - 0.05", doc: "ThC1 angle (rad) of the AEP: swing ends above it."}
      U_pep: {default: "20 mV * (pep_angle - thc1_min) / (thc1_max - thc1_min)", doc: "PEP level of ThC1's perceived position."}
      U_aep: {default: "20 mV * (aep_angle - thc1_min) / (thc1_max - thc1_min)", doc: "AEP level."}
      hc_kThC2: {default: 0.5, doc: "Height control: addition gain of ThC2 in the leg-length estimate (generated/gains.yaml)."}
      hc_kCTr: {default: 0.5, doc: "Height control: addition gain of CTr."}
      hc_kFTi: {default: 0.2, doc: "Height control: addition gain of FTi."}
      hc_ref: {default: "10 mV", doc: "Height control: level of the leg-length neuron at the desired posture."}
      hc_g: {default: "0.5 uS", doc: "Height control: conductance onto CTr's command per unit of height_gain."}
      height_gain: {default: 1, doc: "Height control loop gain: the CTr command moves height_gain/|dh/dθ_CTr| rad per cm of height lost.", min: 0, max: 10}
      height_control: {default: 1, doc: "1: height control on, 0: off.", min: 0, max: 1}
    neuron_types:
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: "20 mV"}
    synapse_types:
      copy: {dE: "160 mV", g_max: "transmission(k=1, dE=160 mV)"}
      flip: {dE: "160 mV", g_max: "1 uS", E_lo: "-58 mV", E_hi: "-56 mV"}
      up: {dE: "160 mV", g_max: "0 uS"}
      down: {dE: "-40 mV", g_max: "0 uS"}
      stance_phase: {dE: "160 mV", g_max: "12 uS / 148"}
      stance_load: {dE: "160 mV", g_max: "8 uS / 152", E_lo: "-60 mV", E_hi: "-56 mV"}
      stance_veto: {dE: "-40 mV", g_max: "2 uS"}
      pulse: {dE: "160 mV", g_max: "1 uS", E_lo: "-60 mV", E_hi: "-57 mV"}
      comply: {dE: "0 mV", g_max: "modulation(c=stance_gain)"}
      steep: {dE: "160 mV", g_max: "transmission(k=1, R=20 mV, dE=160 mV)", E_lo: "-60 mV", E_hi: "-59.5 mV", doc: "A detector's output as a switch: full scale 0.5 mV past its threshold."}
      hc_out: {dE: "-40 mV", g_max: "height_control * height_gain * hc_g", doc: "Height error -> CTr command, towards depression."}
    neurons:
      load: {type: nrn, doc: "Tarsus load: 1 nA per mN (the mapping's load sensor)."}
      contact: {type: nrn, doc: "Tarsus contact (the mapping's contact sensor)."}
      stance: {type: nrn, doc: "Foot stick: stance phase AND load (the mapping's foot rule, above -45 mV)."}
      stride: {type: nrn, doc: "Short-stride command relay."}
      hold: {type: nrn, doc: "Stand command relay."}
      reset: {type: nrn, doc: "Integrator reset: held in stance, and a pulse at every stance/swing switch."}
    instances:
      phase: {template: leg_switch}
      height: {template: height_control, params: {k1: hc_kThC2, k2: hc_kCTr, k3: hc_kFTi, U_ref: hc_ref, gate_lo: "160 mV * 14 / 154", gate_width: "160 mV * 15 / 155 - 160 mV * 14 / 154"}}
      edge_stance: {template: differentiator, params: {tau_fast: "2 ms", tau_slow: "10 ms", k: 0.5}}
      edge_swing: {template: differentiator, params: {tau_fast: "2 ms", tau_slow: "10 ms", k: 0.5}}
      # the detectors read ThC1's perceived position through a 'copy' synapse (transmission,
      # k = 1, dE = 160 mV: U_copy = 160·U/(140 + U) mV), so their thresholds are the copies of
      # the PEP and AEP levels U = R·(θ − θmin)/(θmax − θmin)
      pep: {template: below_threshold, params: {U_th: "160 mV * U_pep / (140 mV + U_pep)"}}
      aep: {template: above_threshold, params: {U_th: "160 mV * U_aep / (140 mV + U_aep)"}}
      thc2: {template: pi_controller, params: {theta_min: thc2_min, theta_max: thc2_max, k_P: thc2_kP, k_I: thc2_kI, g_int: thc2_gint, C: C_pi}}
      thc2_cpg: {template: half_center, params: {delta: "-1 mV"}}
      thc2_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
      thc1: {template: pi_controller, params: {theta_min: thc1_min, theta_max: thc1_max, k_P: thc1_kP, k_I: thc1_kI, g_int: thc1_gint, C: C_pi}}
      thc1_cpg: {template: half_center, params: {delta: "-1 mV"}}
      thc1_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
      ctr: {template: pi_controller, params: {theta_min: ctr_min, theta_max: ctr_max, k_P: ctr_kP, k_I: ctr_kI, g_int: ctr_gint, C: C_pi}}
      ctr_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
      trf: {template: pi_controller, params: {theta_min: trf_min, theta_max: trf_max, k_P: trf_kP, k_I: trf_kI, g_int: trf_gint, C: C_pi}}
      trf_cpg: {template: half_center, params: {delta: "-1 mV"}}
      trf_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
      fti: {template: pi_controller, params: {theta_min: fti_min, theta_max: fti_max, k_P: fti_kP, k_I: fti_kI, g_int: fti_gint, C: C_pi}}
      fti_cpg: {template: half_center, params: {delta: "-1 mV"}}
      fti_cp: {template: cp_shaper, params: {c_stride: c_stride, tau_swing: tau_swing, tau_stance: tau_stance}}
    synapses:
      - {from: thc1.pp, to: pep.in, type: copy}
      - {from: thc1.pp, to: aep.in, type: copy}
      - {from: pep.out, to: phase.trigger, type: steep}
      # height control (paper §2.4.4): leg length from the joints' perceived positions, gated
      # by the foot's stance AND load (the stance neuron past 14-15 mV, the stick level), onto CTr
      - {from: thc2.pp, to: height.j1, type: copy}
      - {from: ctr.pp, to: height.j2, type: copy}
      - {from: fti.pp, to: height.j3, type: copy}
      - {from: stance, to: height.gate, type: copy}
      - {from: height.out, to: ctr.cp, type: hc_out}
      - {from: aep.out, to: phase.aep, type: steep}
      - {from: hold, to: phase.stand, type: copy}
      - {from: phase.stance, to: stance, type: stance_phase}
      - {from: load, to: stance, type: stance_load}
      - {from: phase.swing, to: stance, type: stance_veto}
      - {from: phase.stance, to: edge_stance.in, type: copy}
      - {from: phase.swing, to: edge_swing.in, type: copy}
      - {from: edge_stance.out, to: reset, type: pulse}
      - {from: edge_swing.out, to: reset, type: pulse}
      # the integrators are held at zero in stance (as the scripted test gait does): through the
      # ground the stance legs form a closed chain, in which integrating controllers fight each
      # other and wind up; held, a stance leg is a proportional controller, stiff enough with
      # stance_gain near 1 (simroach2.yaml) to step at 7-8 Hz, every leg at the same frequency
      - {from: phase.stance, to: reset, type: copy}
      - {from: phase.swing, to: thc2_cpg.left, type: flip}
      - {from: phase.stance, to: thc2_cpg.right, type: flip}
      - {from: thc2_cpg.left, to: thc2_cp.swing, type: copy}
      - {from: thc2_cpg.right, to: thc2_cp.stance, type: copy}
      - {from: thc2_cp.m_swing, to: thc2.cp, type: up, g_max: "level_shift(dU=20 mV * (thc2_sw) / (thc2_max - thc2_min), U0=20 mV * (0 - thc2_min) / (thc2_max - thc2_min), dE=160 mV)"}
      - {from: thc2_cp.m_swing, to: thc2.cp, type: down, g_max: "level_shift(dU=20 mV * (thc2_sw) / (thc2_max - thc2_min), U0=20 mV * (0 - thc2_min) / (thc2_max - thc2_min), dE=-40 mV)"}
      - {from: thc2_cp.m_stance, to: thc2.cp, type: up, g_max: "level_shift(dU=20 mV * (thc2_st) / (thc2_max - thc2_min), U0=20 mV * (0 - thc2_min) / (thc2_max - thc2_min), dE=160 mV)"}
      - {from: thc2_cp.m_stance, to: thc2.cp, type: down, g_max: "level_shift(dU=20 mV * (thc2_st) / (thc2_max - thc2_min), U0=20 mV * (0 - thc2_min) / (thc2_max - thc2_min), dE=-40 mV)"}
      - {from: stride, to: thc2_cp.stride, type: copy}
      - {from: hold, to: thc2_cp.hold, type: copy}
      - {from: reset, to: thc2.reset, type: copy}
      - {from: phase.stance, to: thc2.mn_pos, type: comply}
      - {from: phase.stance, to: thc2.mn_neg, type: comply}
      - {from: phase.swing, to: thc1_cpg.left, type: flip}
      - {from: phase.stance, to: thc1_cpg.right, type: flip}
      - {from: thc1_cpg.left, to: thc1_cp.swing, type: copy}
      - {from: thc1_cpg.right, to: thc1_cp.stance, type: copy}
      - {from: thc1_cp.m_swing, to: thc1.cp, type: up, g_max: "level_shift(dU=20 mV * (thc1_sw) / (thc1_max - thc1_min), U0=20 mV * (0 - thc1_min) / (thc1_max - thc1_min), dE=160 mV)"}
      - {from: thc1_cp.m_swing, to: thc1.cp, type: down, g_max: "level_shift(dU=20 mV * (thc1_sw) / (thc1_max - thc1_min), U0=20 mV * (0 - thc1_min) / (thc1_max - thc1_min), dE=-40 mV)"}
      - {from: thc1_cp.m_stance, to: thc1.cp, type: up, g_max: "level_shift(dU=20 mV * (thc1_st) / (thc1_max - thc1_min), U0=20 mV * (0 - thc1_min) / (thc1_max - thc1_min), dE=160 mV)"}
      - {from: thc1_cp.m_stance, to: thc1.cp, type: down, g_max: "level_shift(dU=20 mV * (thc1_st) / (thc1_max - thc1_min), U0=20 mV * (0 - thc1_min) / (thc1_max - thc1_min), dE=-40 mV)"}
      - {from: stride, to: thc1_cp.stride, type: copy}
      - {from: hold, to: thc1_cp.hold, type: copy}
      - {from: reset, to: thc1.reset, type: copy}
      - {from: phase.stance, to: thc1.mn_pos, type: comply}
      - {from: phase.stance, to: thc1.mn_neg, type: comply}
      - {from: phase.swing, to: ctr_cp.swing, type: copy}
      - {from: phase.stance, to: ctr_cp.stance, type: copy}
      - {from: ctr_cp.m_swing, to: ctr.cp, type: up, g_max: "level_shift(dU=20 mV * (ctr_sw) / (ctr_max - ctr_min), U0=20 mV * (0 - ctr_min) / (ctr_max - ctr_min), dE=160 mV)"}
      - {from: ctr_cp.m_swing, to: ctr.cp, type: down, g_max: "level_shift(dU=20 mV * (ctr_sw) / (ctr_max - ctr_min), U0=20 mV * (0 - ctr_min) / (ctr_max - ctr_min), dE=-40 mV)"}
      - {from: ctr_cp.m_stance, to: ctr.cp, type: up, g_max: "level_shift(dU=20 mV * (ctr_st) / (ctr_max - ctr_min), U0=20 mV * (0 - ctr_min) / (ctr_max - ctr_min), dE=160 mV)"}
      - {from: ctr_cp.m_stance, to: ctr.cp, type: down, g_max: "level_shift(dU=20 mV * (ctr_st) / (ctr_max - ctr_min), U0=20 mV * (0 - ctr_min) / (ctr_max - ctr_min), dE=-40 mV)"}
      - {from: stride, to: ctr_cp.stride, type: copy}
      - {from: hold, to: ctr_cp.hold, type: copy}
      - {from: reset, to: ctr.reset, type: copy}
      - {from: phase.stance, to: ctr.mn_pos, type: comply}
      - {from: phase.stance, to: ctr.mn_neg, type: comply}
      - {from: phase.swing, to: trf_cpg.left, type: flip}
      - {from: phase.stance, to: trf_cpg.right, type: flip}
      - {from: trf_cpg.left, to: trf_cp.swing, type: copy}
      - {from: trf_cpg.right, to: trf_cp.stance, type: copy}
      - {from: trf_cp.m_swing, to: trf.cp, type: up, g_max: "level_shift(dU=20 mV * (trf_sw) / (trf_max - trf_min), U0=20 mV * (0 - trf_min) / (trf_max - trf_min), dE=160 mV)"}
      - {from: trf_cp.m_swing, to: trf.cp, type: down, g_max: "level_shift(dU=20 mV * (trf_sw) / (trf_max - trf_min), U0=20 mV * (0 - trf_min) / (trf_max - trf_min), dE=-40 mV)"}
      - {from: trf_cp.m_stance, to: trf.cp, type: up, g_max: "level_shift(dU=20 mV * (trf_st) / (trf_max - trf_min), U0=20 mV * (0 - trf_min) / (trf_max - trf_min), dE=160 mV)"}
      - {from: trf_cp.m_stance, to: trf.cp, type: down, g_max: "level_shift(dU=20 mV * (trf_st) / (trf_max - trf_min), U0=20 mV * (0 - trf_min) / (trf_max - trf_min), dE=-40 mV)"}
      - {from: stride, to: trf_cp.stride, type: copy}
      - {from: hold, to: trf_cp.hold, type: copy}
      - {from: reset, to: trf.reset, type: copy}
      - {from: phase.stance, to: trf.mn_pos, type: comply}
      - {from: phase.stance, to: trf.mn_neg, type: comply}
      - {from: phase.swing, to: fti_cpg.left, type: flip}
      - {from: phase.stance, to: fti_cpg.right, type: flip}
      - {from: fti_cpg.left, to: fti_cp.swing, type: copy}
      - {from: fti_cpg.right, to: fti_cp.stance, type: copy}
      - {from: fti_cp.m_swing, to: fti.cp, type: up, g_max: "level_shift(dU=20 mV * (fti_sw) / (fti_max - fti_min), U0=20 mV * (0 - fti_min) / (fti_max - fti_min), dE=160 mV)"}
      - {from: fti_cp.m_swing, to: fti.cp, type: down, g_max: "level_shift(dU=20 mV * (fti_sw) / (fti_max - fti_min), U0=20 mV * (0 - fti_min) / (fti_max - fti_min), dE=-40 mV)"}
      - {from: fti_cp.m_stance, to: fti.cp, type: up, g_max: "level_shift(dU=20 mV * (fti_st) / (fti_max - fti_min), U0=20 mV * (0 - fti_min) / (fti_max - fti_min), dE=160 mV)"}
      - {from: fti_cp.m_stance, to: fti.cp, type: down, g_max: "level_shift(dU=20 mV * (fti_st) / (fti_max - fti_min), U0=20 mV * (0 - fti_min) / (fti_max - fti_min), dE=-40 mV)"}
      - {from: stride, to: fti_cp.stride, type: copy}
      - {from: hold, to: fti_cp.hold, type: copy}
      - {from: reset, to: fti.reset, type: copy}
      - {from: phase.stance, to: fti.mn_pos, type: comply}
      - {from: phase.stance, to: fti.mn_neg, type: comply}
    ports:
      swing: {dir: out, neuron: phase.swing, doc: "U = R in swing (for inter-leg influences)."}
      stance_phase: {dir: out, neuron: phase.stance, doc: "U = R in stance."}
      trigger: {dir: in, neuron: phase.trigger, doc: "Swing start: inter-leg influences add here."}
      aep: {dir: in, neuron: phase.aep, doc: "Stance start (also a start-up seed)."}
      stride: {dir: in, neuron: stride}
      hold: {dir: in, neuron: hold}
