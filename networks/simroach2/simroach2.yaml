# yaml-language-server: $schema=../../sns.schema.json
# SimRoach2's nervous system (Rubeo, Szczecinski & Quinn 2018): descending commands, six legs
# (leg.yaml), Cruse influences 1-3 between the legs' phases. The tuned joint gains come from
# generated/gains.yaml (networks/simroach2/make_gains.py after 'sns design tune').
# docs/walking.md explains the design, what the paper states and what is reconstructed.
version: 1
doc: SimRoach2 walking network.
imports:
  - {path: generated/gains.yaml, params: true}
  - leg.yaml
  - descending.yaml
  - ../lib/cruse.yaml
params:
  # the stepping period is set by how fast a stance leg's ThC1 reaches the PEP detector and a
  # swinging one the AEP detector (every stance ends at the PEP, every swing at the AEP; the
  # latch in networks/lib/stepping.yaml). Measured, 5 s walks on MuJoCo, 8-walk ensembles
  # (stance_gain 0.9499-0.95025), overdrive of ThC1 / of the other joints: 2 / 2 with detect
  # 0.5: 7.0-7.5 Hz, 4.3-4.8 cm/s, tripod error 0.17-0.29, roll -5.3..6.9°; 2.5 / 1.5:
  # 7.1-7.8 Hz, 4.8-5.2 cm/s, tripod 0.21-0.22, pitch -9.8..0.8°, roll -6.6..5.5°, drift under
  # 1 cm; 3.5 / 1.5: 4.9-5.5 cm/s, tripod 0.07-0.16, roll to ±7.7°, drift to 4 cm; 3 walks each:
  # 2 / 1: 2.9-3.5 cm/s, 2 / 2.5: 5.2-5.4 cm/s and 2 / 3: 4.8-6.2 cm/s, both with roll to ±10°;
  # 3 / 3: 4.4-5.0 cm/s, pitch to -15°, drift to 10 cm. detect 0.6 (2 / 2): 7.8 Hz, 3.7-4.3
  # cm/s; detect 0.4 (1.5 / 1.5, stance_gain 0.99): 5.5 Hz, 3.1 cm/s
  overdrive: {default: 1.5, doc: "Stance target = AEP + overdrive·(PEP − AEP), every joint but ThC1: beyond the PEP, since stance legs reach about half their command."}
  # ThC1's push also sets the duty factor, and with it the tripod: influence 1 starts a rostral
  # leg's swing when its caudal neighbour lands, so neighbours on a side step 1 − duty apart,
  # 0.5 (a tripod) only at duty 0.5. 8-walk ensembles (stance_gain 0.9499-0.95025, 2026-12-24):
  # 2.5: duty 0.6-0.7, tripod error 0.16-0.22, 4.51-5.21 cm/s, roll -6.5..6.5°; 3.75: tripod
  # 0.105-0.125, 5.07-5.53 cm/s; 4.0: duty 0.47-0.54, tripod 0.077-0.142 (5 of 8 within 0.1),
  # 5.10-5.57 cm/s, roll to ±7.7°, drift under 4.3 cm; 4.25: tripod 0.041-0.200, 4.17-5.51
  # cm/s, roll to 9.2°
  overdrive_thc1: {default: 4.0, doc: "ThC1's stance target = AEP + overdrive_thc1·(PEP − AEP): ThC1 carries the PEP detector, so its push sets the stance duration."}
  detect: {default: 0.5, doc: "AEP and PEP detected this fraction of ThC1's stroke before its targets."}
  # the hind legs' stances are the shortest (their ThC1 stroke is 0.2 rad) and they lead: with
  # overdrive 2 on every joint they touched down at phase 0.77 (L3) and 0.25 (R3) of L1's
  # cycle instead of 0 and 0.5 (tripod error 0.17-0.29), and detect_hind 0.35 kept the tripod
  # within 0.01-0.09 cycles in 8 of 8 walks (3.2-4.4 cm/s). With the overdrives below, 0.35
  # gives 0.09-0.46 (8 walks; the hind legs step at 4.4-5.0 Hz, the others at 5.5-6.9 Hz:
  # not 1:1) at 3.2-3.8 cm/s, and 0.4 gives 0.10-0.18 at 3.7-4.3 cm/s (3 walks)
  detect_hind: {default: detect, doc: "The hind legs' detection fraction (detect for the others)."}
  # the hind legs' ThC1 stroke is 0.2 rad: with the swing target at the AEP angle the detector
  # (detect·stroke inside it) was approached with a P error of a few hundredths of a rad, and
  # the hind swings crept (100-185 ms); 0.5 stroke beyond the AEP they take 45-80 ms
  swing_over: {default: 0.5, doc: "ThC1's swing target = AEP + swing_over·(AEP − PEP): beyond the AEP, so the AEP detector is crossed at speed."}
  ctr_lift: {default: 0.35, doc: "CTr levation in swing (rad), above its AEP angle."}
  # with the integrators held in stance (leg.yaml) the stance legs are proportional
  # controllers: at 0.28 they are too soft to leave the AEP zone quickly (0.65-0.70 cm/s at
  # 4.1-5.9 Hz, 3 walks); with overdrive 1.5 and detect 0.4, 0.45 gave 1.3-1.4 cm/s, 0.8
  # 2.8 cm/s and 0.99 3.1 cm/s (2 walks each);
  # 0.95 leaves room below the 0.99 bound for an ensemble of perturbed gains
  stance_gain: {default: 0.95, doc: "Stance compliance of every joint (motor neurons shunted to this ratio in stance)."}
  tau_stance: {default: "30 ms", doc: "Ramp time constant of the stance commands."}
  tau_swing: {default: "5 ms", doc: "Time constant of the swing commands."}
  g_inf1: {default: "1 uS", doc: "Influence 1: a caudal leg in swing vetoes the rostral leg's swing start."}
  k_inf2: {default: 0.15, doc: "Influence 2: gain of the touch-down pulse onto the receiver's trigger."}
  k_inf3: {default: 0.15, doc: "Influence 3: gain of the stance ramp onto the receiver's trigger."}
  height_control: {default: 0, doc: "Height control (CTr depression from leg length in loaded stance): 1 on, 0 off (the default: on, it did not help and more walks failed; docs/walking.md).", min: 0, max: 1}
  height_gain: {default: 1, doc: "Height control loop gain (CTr command per height lost, in units of 1/|dh/dθ_CTr|).", min: 0, max: 10}
  contra: {default: 0.5, doc: "Contralateral influences relative to ipsilateral (Dürr & Ebeling 2005: at most 1/2)."}
synapse_types:
  copy: {dE: "160 mV", g_max: "transmission(k=1, dE=160 mV)"}
  inf1: {dE: "-40 mV", g_max: g_inf1}
  inf2: {dE: "160 mV", g_max: "transmission(k=k_inf2, dE=160 mV)"}
  inf2_contra: {dE: "160 mV", g_max: "transmission(k=k_inf2 * contra, dE=160 mV)"}
  inf3: {dE: "160 mV", g_max: "transmission(k=k_inf3, dE=160 mV)"}
  inf3_contra: {dE: "160 mV", g_max: "transmission(k=k_inf3 * contra, dE=160 mV)"}
instances:
  desc: {template: descending}
  leg_L1:
    template: front_leg
    params:
      thc2_kP: L1_ThC2_kP
      thc2_kI: L1_ThC2_kI
      thc2_gint: L1_ThC2_gint
      thc2_min: L1_ThC2_min
      thc2_max: L1_ThC2_max
      thc1_kP: L1_ThC1_kP
      thc1_kI: L1_ThC1_kI
      thc1_gint: L1_ThC1_gint
      thc1_min: L1_ThC1_min
      thc1_max: L1_ThC1_max
      thc3_kP: L1_ThC3_kP
      thc3_kI: L1_ThC3_kI
      thc3_gint: L1_ThC3_gint
      thc3_min: L1_ThC3_min
      thc3_max: L1_ThC3_max
      ctr_kP: L1_CTr_kP
      ctr_kI: L1_CTr_kI
      ctr_gint: L1_CTr_gint
      ctr_min: L1_CTr_min
      ctr_max: L1_CTr_max
      fti_kP: L1_FTi_kP
      fti_kI: L1_FTi_kI
      fti_gint: L1_FTi_gint
      fti_min: L1_FTi_min
      fti_max: L1_FTi_max
      thc2_sw: L1_ThC2_aep
      thc2_st: "L1_ThC2_aep + overdrive * (L1_ThC2_pep - L1_ThC2_aep)"
      thc1_sw: "L1_ThC1_aep + swing_over * (L1_ThC1_aep - L1_ThC1_pep)"
      thc1_st: "L1_ThC1_aep + overdrive_thc1 * (L1_ThC1_pep - L1_ThC1_aep)"
      thc3_sw: L1_ThC3_aep
      thc3_st: "L1_ThC3_aep + overdrive * (L1_ThC3_pep - L1_ThC3_aep)"
      ctr_sw: "L1_CTr_aep + ctr_lift"
      ctr_st: "L1_CTr_aep + overdrive * (L1_CTr_pep - L1_CTr_aep)"
      fti_sw: L1_FTi_aep
      fti_st: "L1_FTi_aep + overdrive * (L1_FTi_pep - L1_FTi_aep)"
      pep_angle: "L1_ThC1_pep + detect * (L1_ThC1_aep - L1_ThC1_pep)"
      aep_angle: "L1_ThC1_aep - detect * (L1_ThC1_aep - L1_ThC1_pep)"
      hc_kThC2: L1_hc_kThC2
      hc_kCTr: L1_hc_kCTr
      hc_ref: L1_hc_ref
      hc_g: L1_hc_g
      height_gain: height_gain
      height_control: height_control
      C_pi: pi_C
      stance_gain: stance_gain
      tau_stance: tau_stance
      tau_swing: tau_swing
  leg_L2:
    template: rear_leg
    params:
      thc2_kP: L2_ThC2_kP
      thc2_kI: L2_ThC2_kI
      thc2_gint: L2_ThC2_gint
      thc2_min: L2_ThC2_min
      thc2_max: L2_ThC2_max
      thc1_kP: L2_ThC1_kP
      thc1_kI: L2_ThC1_kI
      thc1_gint: L2_ThC1_gint
      thc1_min: L2_ThC1_min
      thc1_max: L2_ThC1_max
      ctr_kP: L2_CTr_kP
      ctr_kI: L2_CTr_kI
      ctr_gint: L2_CTr_gint
      ctr_min: L2_CTr_min
      ctr_max: L2_CTr_max
      trf_kP: L2_TrF_kP
      trf_kI: L2_TrF_kI
      trf_gint: L2_TrF_gint
      trf_min: L2_TrF_min
      trf_max: L2_TrF_max
      fti_kP: L2_FTi_kP
      fti_kI: L2_FTi_kI
      fti_gint: L2_FTi_gint
      fti_min: L2_FTi_min
      fti_max: L2_FTi_max
      thc2_sw: L2_ThC2_aep
      thc2_st: "L2_ThC2_aep + overdrive * (L2_ThC2_pep - L2_ThC2_aep)"
      thc1_sw: "L2_ThC1_aep + swing_over * (L2_ThC1_aep - L2_ThC1_pep)"
      thc1_st: "L2_ThC1_aep + overdrive_thc1 * (L2_ThC1_pep - L2_ThC1_aep)"
      ctr_sw: "L2_CTr_aep + ctr_lift"
      ctr_st: "L2_CTr_aep + overdrive * (L2_CTr_pep - L2_CTr_aep)"
      trf_sw: L2_TrF_aep
      trf_st: "L2_TrF_aep + overdrive * (L2_TrF_pep - L2_TrF_aep)"
      fti_sw: L2_FTi_aep
      fti_st: "L2_FTi_aep + overdrive * (L2_FTi_pep - L2_FTi_aep)"
      pep_angle: "L2_ThC1_pep + detect * (L2_ThC1_aep - L2_ThC1_pep)"
      aep_angle: "L2_ThC1_aep - detect * (L2_ThC1_aep - L2_ThC1_pep)"
      hc_kThC2: L2_hc_kThC2
      hc_kCTr: L2_hc_kCTr
      hc_kFTi: L2_hc_kFTi
      hc_ref: L2_hc_ref
      hc_g: L2_hc_g
      height_gain: height_gain
      height_control: height_control
      C_pi: pi_C
      stance_gain: stance_gain
      tau_stance: tau_stance
      tau_swing: tau_swing
  leg_L3:
    template: rear_leg
    params:
      thc2_kP: L3_ThC2_kP
      thc2_kI: L3_ThC2_kI
      thc2_gint: L3_ThC2_gint
      thc2_min: L3_ThC2_min
      thc2_max: L3_ThC2_max
      thc1_kP: L3_ThC1_kP
      thc1_kI: L3_ThC1_kI
      thc1_gint: L3_ThC1_gint
      thc1_min: L3_ThC1_min
      thc1_max: L3_ThC1_max
      ctr_kP: L3_CTr_kP
      ctr_kI: L3_CTr_kI
      ctr_gint: L3_CTr_gint
      ctr_min: L3_CTr_min
      ctr_max: L3_CTr_max
      trf_kP: L3_TrF_kP
      trf_kI: L3_TrF_kI
      trf_gint: L3_TrF_gint
      trf_min: L3_TrF_min
      trf_max: L3_TrF_max
      fti_kP: L3_FTi_kP
      fti_kI: L3_FTi_kI
      fti_gint: L3_FTi_gint
      fti_min: L3_FTi_min
      fti_max: L3_FTi_max
      thc2_sw: L3_ThC2_aep
      thc2_st: "L3_ThC2_aep + overdrive * (L3_ThC2_pep - L3_ThC2_aep)"
      thc1_sw: "L3_ThC1_aep + swing_over * (L3_ThC1_aep - L3_ThC1_pep)"
      thc1_st: "L3_ThC1_aep + overdrive_thc1 * (L3_ThC1_pep - L3_ThC1_aep)"
      ctr_sw: "L3_CTr_aep + ctr_lift"
      ctr_st: "L3_CTr_aep + overdrive * (L3_CTr_pep - L3_CTr_aep)"
      trf_sw: L3_TrF_aep
      trf_st: "L3_TrF_aep + overdrive * (L3_TrF_pep - L3_TrF_aep)"
      fti_sw: L3_FTi_aep
      fti_st: "L3_FTi_aep + overdrive * (L3_FTi_pep - L3_FTi_aep)"
      pep_angle: "L3_ThC1_pep + detect_hind * (L3_ThC1_aep - L3_ThC1_pep)"
      aep_angle: "L3_ThC1_aep - detect_hind * (L3_ThC1_aep - L3_ThC1_pep)"
      hc_kThC2: L3_hc_kThC2
      hc_kCTr: L3_hc_kCTr
      hc_kFTi: L3_hc_kFTi
      hc_ref: L3_hc_ref
      hc_g: L3_hc_g
      height_gain: height_gain
      height_control: height_control
      C_pi: pi_C
      stance_gain: stance_gain
      tau_stance: tau_stance
      tau_swing: tau_swing
  leg_R1:
    template: front_leg
    params:
      thc2_kP: R1_ThC2_kP
      thc2_kI: R1_ThC2_kI
      thc2_gint: R1_ThC2_gint
      thc2_min: R1_ThC2_min
      thc2_max: R1_ThC2_max
      thc1_kP: R1_ThC1_kP
      thc1_kI: R1_ThC1_kI
      thc1_gint: R1_ThC1_gint
      thc1_min: R1_ThC1_min
      thc1_max: R1_ThC1_max
      thc3_kP: R1_ThC3_kP
      thc3_kI: R1_ThC3_kI
      thc3_gint: R1_ThC3_gint
      thc3_min: R1_ThC3_min
      thc3_max: R1_ThC3_max
      ctr_kP: R1_CTr_kP
      ctr_kI: R1_CTr_kI
      ctr_gint: R1_CTr_gint
      ctr_min: R1_CTr_min
      ctr_max: R1_CTr_max
      fti_kP: R1_FTi_kP
      fti_kI: R1_FTi_kI
      fti_gint: R1_FTi_gint
      fti_min: R1_FTi_min
      fti_max: R1_FTi_max
      thc2_sw: R1_ThC2_aep
      thc2_st: "R1_ThC2_aep + overdrive * (R1_ThC2_pep - R1_ThC2_aep)"
      thc1_sw: "R1_ThC1_aep + swing_over * (R1_ThC1_aep - R1_ThC1_pep)"
      thc1_st: "R1_ThC1_aep + overdrive_thc1 * (R1_ThC1_pep - R1_ThC1_aep)"
      thc3_sw: R1_ThC3_aep
      thc3_st: "R1_ThC3_aep + overdrive * (R1_ThC3_pep - R1_ThC3_aep)"
      ctr_sw: "R1_CTr_aep + ctr_lift"
      ctr_st: "R1_CTr_aep + overdrive * (R1_CTr_pep - R1_CTr_aep)"
      fti_sw: R1_FTi_aep
      fti_st: "R1_FTi_aep + overdrive * (R1_FTi_pep - R1_FTi_aep)"
      pep_angle: "R1_ThC1_pep + detect * (R1_ThC1_aep - R1_ThC1_pep)"
      aep_angle: "R1_ThC1_aep - detect * (R1_ThC1_aep - R1_ThC1_pep)"
      hc_kThC2: R1_hc_kThC2
      hc_kCTr: R1_hc_kCTr
      hc_ref: R1_hc_ref
      hc_g: R1_hc_g
      height_gain: height_gain
      height_control: height_control
      C_pi: pi_C
      stance_gain: stance_gain
      tau_stance: tau_stance
      tau_swing: tau_swing
  leg_R2:
    template: rear_leg
    params:
      thc2_kP: R2_ThC2_kP
      thc2_kI: R2_ThC2_kI
      thc2_gint: R2_ThC2_gint
      thc2_min: R2_ThC2_min
      thc2_max: R2_ThC2_max
      thc1_kP: R2_ThC1_kP
      thc1_kI: R2_ThC1_kI
      thc1_gint: R2_ThC1_gint
      thc1_min: R2_ThC1_min
      thc1_max: R2_ThC1_max
      ctr_kP: R2_CTr_kP
      ctr_kI: R2_CTr_kI
      ctr_gint: R2_CTr_gint
      ctr_min: R2_CTr_min
      ctr_max: R2_CTr_max
      trf_kP: R2_TrF_kP
      trf_kI: R2_TrF_kI
      trf_gint: R2_TrF_gint
      trf_min: R2_TrF_min
      trf_max: R2_TrF_max
      fti_kP: R2_FTi_kP
      fti_kI: R2_FTi_kI
      fti_gint: R2_FTi_gint
      fti_min: R2_FTi_min
      fti_max: R2_FTi_max
      thc2_sw: R2_ThC2_aep
      thc2_st: "R2_ThC2_aep + overdrive * (R2_ThC2_pep - R2_ThC2_aep)"
      thc1_sw: "R2_ThC1_aep + swing_over * (R2_ThC1_aep - R2_ThC1_pep)"
      thc1_st: "R2_ThC1_aep + overdrive_thc1 * (R2_ThC1_pep - R2_ThC1_aep)"
      ctr_sw: "R2_CTr_aep + ctr_lift"
      ctr_st: "R2_CTr_aep + overdrive * (R2_CTr_pep - R2_CTr_aep)"
      trf_sw: R2_TrF_aep
      trf_st: "R2_TrF_aep + overdrive * (R2_TrF_pep - R2_TrF_aep)"
      fti_sw: R2_FTi_aep
      fti_st: "R2_FTi_aep + overdrive * (R2_FTi_pep - R2_FTi_aep)"
      pep_angle: "R2_ThC1_pep + detect * (R2_ThC1_aep - R2_ThC1_pep)"
      aep_angle: "R2_ThC1_aep - detect * (R2_ThC1_aep - R2_ThC1_pep)"
      hc_kThC2: R2_hc_kThC2
      hc_kCTr: R2_hc_kCTr
      hc_kFTi: R2_hc_kFTi
      hc_ref: R2_hc_ref
      hc_g: R2_hc_g
      height_gain: height_gain
      height_control: height_control
      C_pi: pi_C
      stance_gain: stance_gain
      tau_stance: tau_stance
      tau_swing: tau_swing
  leg_R3:
    template: rear_leg
    params:
      thc2_kP: R3_ThC2_kP
      thc2_kI: R3_ThC2_kI
      thc2_gint: R3_ThC2_gint
      thc2_min: R3_ThC2_min
      thc2_max: R3_ThC2_max
      thc1_kP: R3_ThC1_kP
      thc1_kI: R3_ThC1_kI
      thc1_gint: R3_ThC1_gint
      thc1_min: R3_ThC1_min
      thc1_max: R3_ThC1_max
      ctr_kP: R3_CTr_kP
      ctr_kI: R3_CTr_kI
      ctr_gint: R3_CTr_gint
      ctr_min: R3_CTr_min
      ctr_max: R3_CTr_max
      trf_kP: R3_TrF_kP
      trf_kI: R3_TrF_kI
      trf_gint: R3_TrF_gint
      trf_min: R3_TrF_min
      trf_max: R3_TrF_max
      fti_kP: R3_FTi_kP
      fti_kI: R3_FTi_kI
      fti_gint: R3_FTi_gint
      fti_min: R3_FTi_min
      fti_max: R3_FTi_max
      thc2_sw: R3_ThC2_aep
      thc2_st: "R3_ThC2_aep + overdrive * (R3_ThC2_pep - R3_ThC2_aep)"
      thc1_sw: "R3_ThC1_aep + swing_over * (R3_ThC1_aep - R3_ThC1_pep)"
      thc1_st: "R3_ThC1_aep + overdrive_thc1 * (R3_ThC1_pep - R3_ThC1_aep)"
      ctr_sw: "R3_CTr_aep + ctr_lift"
      ctr_st: "R3_CTr_aep + overdrive * (R3_CTr_pep - R3_CTr_aep)"
      trf_sw: R3_TrF_aep
      trf_st: "R3_TrF_aep + overdrive * (R3_TrF_pep - R3_TrF_aep)"
      fti_sw: R3_FTi_aep
      fti_st: "R3_FTi_aep + overdrive * (R3_FTi_pep - R3_FTi_aep)"
      pep_angle: "R3_ThC1_pep + detect_hind * (R3_ThC1_aep - R3_ThC1_pep)"
      aep_angle: "R3_ThC1_aep - detect_hind * (R3_ThC1_aep - R3_ThC1_pep)"
      hc_kThC2: R3_hc_kThC2
      hc_kCTr: R3_hc_kCTr
      hc_kFTi: R3_hc_kFTi
      hc_ref: R3_hc_ref
      hc_g: R3_hc_g
      height_gain: height_gain
      height_control: height_control
      C_pi: pi_C
      stance_gain: stance_gain
      tau_stance: tau_stance
      tau_swing: tau_swing
  inf2_L1: {template: cruse_influence_2, params: {tau_slow: "30 ms", k_inf: 1}}
  inf3_L1: {template: cruse_influence_3, params: {k_inf: 1}}
  inf2_L2: {template: cruse_influence_2, params: {tau_slow: "30 ms", k_inf: 1}}
  inf3_L2: {template: cruse_influence_3, params: {k_inf: 1}}
  inf2_L3: {template: cruse_influence_2, params: {tau_slow: "30 ms", k_inf: 1}}
  inf3_L3: {template: cruse_influence_3, params: {k_inf: 1}}
  inf2_R1: {template: cruse_influence_2, params: {tau_slow: "30 ms", k_inf: 1}}
  inf3_R1: {template: cruse_influence_3, params: {k_inf: 1}}
  inf2_R2: {template: cruse_influence_2, params: {tau_slow: "30 ms", k_inf: 1}}
  inf3_R2: {template: cruse_influence_3, params: {k_inf: 1}}
  inf2_R3: {template: cruse_influence_2, params: {tau_slow: "30 ms", k_inf: 1}}
  inf3_R3: {template: cruse_influence_3, params: {k_inf: 1}}
synapses:
  - {from: desc.stand, to: leg_L1.hold, type: copy}
  - {from: desc.slow, to: leg_L1.stride, type: copy}
  - {from: leg_L1.stance_phase, to: inf2_L1.stance, type: copy}
  - {from: leg_L1.stance_phase, to: inf3_L1.stance, type: copy}
  - {from: leg_L1.swing, to: inf3_L1.swing, type: copy}
  - {from: desc.stand, to: leg_L2.hold, type: copy}
  - {from: desc.slow, to: leg_L2.stride, type: copy}
  - {from: leg_L2.stance_phase, to: inf2_L2.stance, type: copy}
  - {from: leg_L2.stance_phase, to: inf3_L2.stance, type: copy}
  - {from: leg_L2.swing, to: inf3_L2.swing, type: copy}
  - {from: desc.stand, to: leg_L3.hold, type: copy}
  - {from: desc.slow, to: leg_L3.stride, type: copy}
  - {from: leg_L3.stance_phase, to: inf2_L3.stance, type: copy}
  - {from: leg_L3.stance_phase, to: inf3_L3.stance, type: copy}
  - {from: leg_L3.swing, to: inf3_L3.swing, type: copy}
  - {from: desc.stand, to: leg_R1.hold, type: copy}
  - {from: desc.slow, to: leg_R1.stride, type: copy}
  - {from: leg_R1.stance_phase, to: inf2_R1.stance, type: copy}
  - {from: leg_R1.stance_phase, to: inf3_R1.stance, type: copy}
  - {from: leg_R1.swing, to: inf3_R1.swing, type: copy}
  - {from: desc.stand, to: leg_R2.hold, type: copy}
  - {from: desc.slow, to: leg_R2.stride, type: copy}
  - {from: leg_R2.stance_phase, to: inf2_R2.stance, type: copy}
  - {from: leg_R2.stance_phase, to: inf3_R2.stance, type: copy}
  - {from: leg_R2.swing, to: inf3_R2.swing, type: copy}
  - {from: desc.stand, to: leg_R3.hold, type: copy}
  - {from: desc.slow, to: leg_R3.stride, type: copy}
  - {from: leg_R3.stance_phase, to: inf2_R3.stance, type: copy}
  - {from: leg_R3.stance_phase, to: inf3_R3.stance, type: copy}
  - {from: leg_R3.swing, to: inf3_R3.swing, type: copy}
  # influence 1 (rostral): a caudal leg in swing vetoes its rostral neighbour's swing start
  - {from: leg_L3.swing, to: leg_L2.trigger, type: inf1}
  - {from: leg_L2.swing, to: leg_L1.trigger, type: inf1}
  - {from: leg_R3.swing, to: leg_R2.trigger, type: inf1}
  - {from: leg_R2.swing, to: leg_R1.trigger, type: inf1}
  # influence 1 also across each segment (a reconstruction: the paper's Table 2 has it rostral
  # only; here it keeps the two legs of a segment out of swing together, and the stance time-out
  # prevents the deadlock of two legs vetoing each other)
  - {from: leg_L1.swing, to: leg_R1.trigger, type: inf1}
  - {from: leg_R1.swing, to: leg_L1.trigger, type: inf1}
  - {from: leg_L2.swing, to: leg_R2.trigger, type: inf1}
  - {from: leg_R2.swing, to: leg_L2.trigger, type: inf1}
  - {from: leg_L3.swing, to: leg_R3.trigger, type: inf1}
  - {from: leg_R3.swing, to: leg_L3.trigger, type: inf1}
  # influence 2 (rostral and contralateral): the sender's touch-down pulse excites swing start
  - {from: inf2_L3.trigger, to: leg_L2.trigger, type: inf2}
  - {from: inf2_L2.trigger, to: leg_L1.trigger, type: inf2}
  - {from: inf2_R3.trigger, to: leg_R2.trigger, type: inf2}
  - {from: inf2_R2.trigger, to: leg_R1.trigger, type: inf2}
  - {from: inf2_L1.trigger, to: leg_R1.trigger, type: inf2_contra}
  - {from: inf2_R1.trigger, to: leg_L1.trigger, type: inf2_contra}
  - {from: inf2_L2.trigger, to: leg_R2.trigger, type: inf2_contra}
  - {from: inf2_R2.trigger, to: leg_L2.trigger, type: inf2_contra}
  - {from: inf2_L3.trigger, to: leg_R3.trigger, type: inf2_contra}
  - {from: inf2_R3.trigger, to: leg_L3.trigger, type: inf2_contra}
  # influence 3 (caudal and contralateral): the sender's growing stance excites swing start
  - {from: inf3_L1.trigger, to: leg_L2.trigger, type: inf3}
  - {from: inf3_L2.trigger, to: leg_L3.trigger, type: inf3}
  - {from: inf3_R1.trigger, to: leg_R2.trigger, type: inf3}
  - {from: inf3_R2.trigger, to: leg_R3.trigger, type: inf3}
  - {from: inf3_L1.trigger, to: leg_R1.trigger, type: inf3_contra}
  - {from: inf3_R1.trigger, to: leg_L1.trigger, type: inf3_contra}
  - {from: inf3_L2.trigger, to: leg_R2.trigger, type: inf3_contra}
  - {from: inf3_R2.trigger, to: leg_L2.trigger, type: inf3_contra}
  - {from: inf3_L3.trigger, to: leg_R3.trigger, type: inf3_contra}
  - {from: inf3_R3.trigger, to: leg_L3.trigger, type: inf3_contra}
inputs:
  walk: {targets: [desc.walk], scale: "20 nA", doc: "1: walk, 0: stand."}
  slow: {targets: [desc.slow], scale: "20 nA", doc: "1: short stride (slow), 0: full stride."}
  seed_stance: {targets: [leg_L1.aep, leg_L2.aep, leg_L3.aep, leg_R1.aep, leg_R2.aep, leg_R3.aep], scale: "20 nA"}
  seed_swing: {targets: [leg_L1.trigger, leg_R2.trigger, leg_L3.trigger], scale: "20 nA"}
  # for the re-coordination tests (tests/body/test_walk.py); no stimulus drives them by default
  seed_swing_all: {targets: [leg_L1.trigger, leg_L2.trigger, leg_L3.trigger, leg_R1.trigger, leg_R2.trigger, leg_R3.trigger], scale: "20 nA", doc: "Every leg starts its swing at once (all legs in one phase)."}
  hold_stance_L2: {targets: [leg_L2.aep, leg_L2.phase.stand], scale: "20 nA", doc: "While on, holds L2 in stance: its AEP detector held active (a swinging leg lands) and its swing trigger vetoed as by the stand command (a leg at its PEP does not lift)."}
stimuli:
  - {input: seed_stance, kind: pulse, value: 1, start: "0 ms", width: "10 ms"}
  - {input: walk, kind: step, value: 1, start: "300 ms"}
  - {input: seed_swing, kind: pulse, value: 1, start: "350 ms", width: "10 ms"}
simulation: {dt: "0.1 ms", duration: "5 s"}
