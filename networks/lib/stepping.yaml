# yaml-language-server: $schema=../../sns.schema.json
# Stepping: the pieces of a leg's stance/swing network (SimRoach2 paper §2.4.1; docs/walking.md).
version: 1
doc: Functional-subnetwork library - position detectors, the leg switch and the commanded-position shaper of a stepping leg.
imports: [cpg.yaml]
templates:
  below_threshold:
    doc: >-
      Position detector [U_th − U_in]⁺ (a subtraction network with a tonic bias): a tonic current
      U_th·G_m holds the output at U_th while the input is at rest, and an inhibitory synapse of
      conductance G_m·R/(−dE_inh) from the input cancels it exactly when the input reaches U_th:
      U_out = (U_th − U_in)/(1 + U_in/(−dE_inh)) for U_in ≤ U_th, 0 above. Used as the PEP
      detector of a joint that decreases in stance.
    params:
      U_th: {default: "5 mV", doc: "Threshold (mV above the input neuron's rest)."}
      dE_inh: {default: "-40 mV"}
      R: {default: "20 mV"}
      G_m: {default: "1 uS"}
    neuron_types:
      det: {C: "5 nF", G_m: G_m, E_r: "-60 mV", R: R, I_bias: "U_th * G_m"}
      relay: {C: "1 nF", G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      cancel: {dE: dE_inh, g_max: "R * G_m / (0 mV - dE_inh)"}
      copy: {dE: "160 mV", g_max: "transmission(k=1, R=R, dE=160 mV, G_m=G_m)"}
    neurons:
      input: {type: relay, doc: "Copy of the watched signal (e.g. a perceived position)."}
      out: {type: det}
    synapses:
      - {from: input, to: out, type: cancel}
    ports:
      in: {dir: in, neuron: input}
      out: {dir: out, neuron: out}

  above_threshold:
    doc: >-
      Position detector [U_in − U_th]⁺: a tonic current −U_th·G_m and an excitatory synapse of
      conductance G_m·R/dE from the input make U_out = (U_in − U_th)/(1 + U_in/dE) for
      U_in ≥ U_th, 0 below. Used as the AEP detector of a joint that decreases in stance.
    params:
      U_th: {default: "15 mV"}
      dE: {default: "160 mV"}
      R: {default: "20 mV"}
      G_m: {default: "1 uS"}
    neuron_types:
      det: {C: "5 nF", G_m: G_m, E_r: "-60 mV", R: R, I_bias: "0 nA - U_th * G_m"}
      relay: {C: "1 nF", G_m: G_m, E_r: "-60 mV", R: R}
    synapse_types:
      pass: {dE: dE, g_max: "R * G_m / dE"}
    neurons:
      input: {type: relay}
      out: {type: det}
    synapses:
      - {from: input, to: out, type: pass}
    ports:
      in: {dir: in, neuron: input}
      out: {dir: out, neuron: out}

  leg_switch:
    doc: >-
      The leg's phase: a half-centre latch (δ < 0, library half_center) whose 'swing' side is
      the CTr levator half-centre and whose 'stance' side the depressor. A trigger neuron sums
      what starts a swing (the PEP detector, inter-leg influences, a stance time-out) and flips
      the latch through a steep synapse when it exceeds trigger_on; the AEP input flips it back
      to stance the same way. The flip synapses reverse at dE_flip, near R, so that the driven
      side is not held far above R: there its NaP inactivates and the side collapses when its
      drive ends, and the latch switches back on its own. The time-out (a slow neuron charged in
      stance, discharged in swing) guards against a leg stuck in stance when a joint never
      reaches its PEP, also while its AEP detector is still on (the time-out silences the AEP
      relay); 'stand' vetoes every swing and holds the time-out discharged, so that walking
      starts from a fresh stance.
    params:
      delta: {default: "-1 mV", doc: "CPG bifurcation parameter: < 0 makes it a latch."}
      trigger_on: {default: "4 mV", doc: "Trigger level (mV) that starts a swing."}
      width: {default: "2 mV", doc: "Width of the steep flip synapses' activation range."}
      g_flip: {default: "1 uS", doc: "Flip synapse conductance (well above the latch's flip threshold)."}
      # 160 mV held the driven half-centre at about 84 mV, where its NaP inactivates within
      # tens of ms (h∞ ≈ 0.015, τ_h ≈ 36 ms): the side collapsed as soon as its drive ended, so
      # the 'latch' switched back when the AEP detector or the trigger turned off. In the 5 s
      # default walk (MuJoCo) 64 of 96 stances ended so, with the trigger below trigger_on (the
      # front legs' after about 0.2 rad of ThC1, as ThC1 left the AEP zone), and 25 of 96
      # swings (hind legs 22 of 31, before their AEP). At 40 mV the driven side sits at
      # 31-36 mV and the latch holds until the other detector switches it: with 40 mV (and
      # stance_gain 0.28) 65 of 65 swings ended at the AEP and 19 of 64 stances still by the
      # collapse; with the stiff stance of networks/simroach2 (integrators held, stance_gain
      # 0.95) every stance ends at the PEP and every swing at the AEP (1471 of 1471 and 1472
      # of 1472 over its 8-walk ensemble).
      dE_flip: {default: "40 mV", doc: "Reversal (relative to rest) of the flip synapses."}
      C_timeout: {default: "100 nF", doc: "Time-out capacitance: τ = C/G_m (stance limit ≈ 2τ)."}
      timeout_on: {default: "17 mV", doc: "Time-out level that starts a swing."}
      R: {default: "20 mV"}
    neuron_types:
      nrn: {C: "5 nF", G_m: "1 uS", E_r: "-60 mV", R: R}
      slow: {C: C_timeout, G_m: "1 uS", E_r: "-60 mV", R: R}
    synapse_types:
      flip: {dE: dE_flip, g_max: g_flip, E_lo: "-60 mV + trigger_on", E_hi: "-60 mV + trigger_on + width"}
      flip_aep: {dE: dE_flip, g_max: g_flip, E_lo: "-59 mV", E_hi: "-59 mV + width"}
      charge: {dE: "160 mV", g_max: "transmission(k=1)"}
      # 1 µS (τ = C_timeout/2 µS = 50 ms), not 5: a leg held in its AEP zone (the thorax held,
      # the foot stuck) makes aborted swings of a few ms, and at 5 µS each one emptied the
      # time-out, so that it never reached timeout_on (rig 2 of tests/body/test_walk_rigs.py:
      # L1 never swung in 2 s; 17-18 swings at 1 µS); the walks are unchanged (no time-out)
      discharge: {dE: "-40 mV", g_max: "1 uS"}
      timeout: {dE: "160 mV", g_max: "0.5 uS", E_lo: "-60 mV + timeout_on", E_hi: "-60 mV + timeout_on + width"}
      veto: {dE: "-40 mV", g_max: "5 uS"}
      silence: {dE: "-40 mV", g_max: "5 uS", E_lo: "-60 mV + timeout_on", E_hi: "-60 mV + timeout_on + width"}
    instances:
      cpg: {template: half_center, params: {delta: delta}}
    neurons:
      trigger: {type: nrn, doc: "Swing start: PEP + influences 2, 3 − influence 1 − stand."}
      aep: {type: nrn, doc: "Relay of the AEP detector."}
      stand: {type: nrn, doc: "Descending stand command (vetoes swing)."}
      timeout: {type: slow, doc: "Charges in stance, discharges in swing."}
    synapses:
      - {from: trigger, to: cpg.left, type: flip}
      - {from: aep, to: cpg.right, type: flip_aep}
      - {from: cpg.right, to: timeout, type: charge}
      - {from: cpg.left, to: timeout, type: discharge}
      - {from: timeout, to: trigger, type: timeout}
      - {from: stand, to: trigger, type: veto}
      - {from: stand, to: timeout, type: discharge}
      # stand also lands a swinging leg, as its AEP detector would: standing shrinks every
      # stroke towards the rest posture (cp_shaper's hold), which puts the swing target short of
      # the AEP threshold, so that a leg caught in swing when the command ends would swing on
      - {from: stand, to: cpg.right, type: flip_aep}
      # a stance leg whose ThC1 stays in its AEP zone (a soft stance leg that the body does not
      # move) would hold the stance side against the time-out for ever: the time-out silences
      # the AEP relay (with stance_gain 0.28 every leg stood still from 0.5 s without it)
      - {from: timeout, to: aep, type: silence}
    ports:
      trigger: {dir: in, neuron: trigger, doc: "Swing start (PEP detector, inter-leg influences)."}
      aep: {dir: in, neuron: aep, doc: "Stance start (AEP detector)."}
      stand: {dir: in, neuron: stand}
      swing: {dir: inout, neuron: cpg.left, doc: "Levator half-centre: U = R in swing."}
      stance: {dir: inout, neuron: cpg.right, doc: "Depressor half-centre: U = R in stance."}

  cp_shaper:
    doc: >-
      Commanded position from a joint's phase: two interneurons (M_A, M_B) follow the swing and
      stance half-centres (transmission, k = 1). Their synapses onto the commanded-position
      neuron of a PI controller (rule level_shift: from its rest level U_rest to U_rest + dU in
      swing or stance; one excitatory and one inhibitory synapse per interneuron, one of them 0)
      are made where the controller is visible (networks/simroach2/leg.yaml). Shunting synapses
      from 'stride' (ratio c_stride) and 'hold' (ratio c_hold) scale the interneurons, and so
      the stroke: the descending speed and stand commands.
    params:
      c_stride: {default: 0.5, doc: "Stroke ratio when 'stride' is at R (short stride).", min: 0.01, max: 0.99}
      c_hold: {default: 0.02, doc: "Stroke ratio when 'hold' is at R (standing).", min: 0.001, max: 0.99}
      tau_swing: {default: "2 ms", doc: "Time constant of the swing interneuron (how fast the command moves to its swing target)."}
      tau_stance: {default: "2 ms", doc: "Time constant of the stance interneuron: a slow one ramps the stance command."}
      c_off: {default: 0.05, doc: "Ratio the stance interneuron is shunted to while 'swing' is at R.", min: 0.001, max: 0.99}
      R: {default: "20 mV"}
    neuron_types:
      nrn: {C: "2 nF", G_m: "1 uS", E_r: "-60 mV", R: R}
      m_sw: {C: "tau_swing * (1 uS + transmission(k=1, R=R, dE=160 mV))", G_m: "1 uS", E_r: "-60 mV", R: R}
      m_st: {C: "tau_stance * (1 uS + transmission(k=1, R=R, dE=160 mV))", G_m: "1 uS", E_r: "-60 mV", R: R}
    synapse_types:
      follow: {dE: "160 mV", g_max: "transmission(k=1, dE=160 mV)"}
      shunt_stride: {dE: "0 mV", g_max: "modulation(c=c_stride)"}
      shunt_hold: {dE: "0 mV", g_max: "modulation(c=c_hold)"}
      shunt_off: {dE: "0 mV", g_max: "modulation(c=c_off)"}
    neurons:
      swing_in: {type: nrn}
      stance_in: {type: nrn}
      m_swing: {type: m_sw, doc: "Swing interneuron (M_A)."}
      m_stance: {type: m_st, doc: "Stance interneuron (M_B)."}
      stride: {type: nrn, doc: "Short-stride command relay."}
      hold: {type: nrn, doc: "Stand command relay."}
    synapses:
      - {from: swing_in, to: m_swing, type: follow}
      - {from: stance_in, to: m_stance, type: follow}
      - {from: stride, to: m_swing, type: shunt_stride}
      - {from: stride, to: m_stance, type: shunt_stride}
      - {from: hold, to: m_swing, type: shunt_hold}
      - {from: hold, to: m_stance, type: shunt_hold}
      # in swing the stance interneuron is shunted: otherwise it decays with its own slow
      # τ_stance (about 34 ms) and drags the swing command back towards the stance target (the
      # front legs' swings took 114 ms with it, 61 ms without: the swing target is reached with
      # τ_swing)
      - {from: swing_in, to: m_stance, type: shunt_off}
    ports:
      swing: {dir: in, neuron: swing_in}
      stance: {dir: in, neuron: stance_in}
      stride: {dir: in, neuron: stride}
      hold: {dir: in, neuron: hold}
      m_swing: {dir: out, neuron: m_swing}
      m_stance: {dir: out, neuron: m_stance}
