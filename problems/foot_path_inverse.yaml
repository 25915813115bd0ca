# Paper 000's inner problem in the inverse formulation (docs/inverse.md, docs/calibration.md): the natural trial's
# inverse-dynamics optimization (paper 002's terms) toward a modified foot path, the knee adduction term off (a
# prediction, not a design). The foot-path term is inverse.weights.foot_path; goals.foot_path gives only the
# offsets that move its target (its weight just turns it on). `--set goals.foot_path.heading_deg=15` asks for a
# 15° toe-out; a calibration file replaces the trial and fits goals.foot_path.offsets_from to the modified trial.
#
# OpenCap subject 4 (../shared/data/opencap_subject4, paths relative to this file), walking1, left stance. The
# overground trials hold no whole gait cycle: the window is the stance with collocation's margins (50 ms before
# heel strike, 40 ms after toe-off; `collocate trial-info` lists them per trial).

name: foot_path_inverse

formulation: inverse

model:
  path: ../../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim
  add_knee_dofs: true        # KAM = the generalized force of knee_adduction_l

participant:
  mass_kg: 62.6
  height_m: 1.68
  affected_side: left

trial:
  ik: ../../shared/data/opencap_subject4/IK/walking1_ik.mot
  grf: ../../shared/data/opencap_subject4/ID/walking1_grf.mot
  mapping: "1=right,2=left"
  filter: {cutoff_hz: 10, order: 4}
  event_threshold_n: 20
  belt_velocity_m_s: null

window: {start_s: 0.49, end_s: 1.25}

inverse:
  frames: 39                 # choice: one per 20 ms, 6 harmonics: a +15° toe-out solves in 4 s, against 26 s
  harmonics: 6               # with 77 frames and 8 harmonics, KAM peaks within 1 N·m of it (walking1)
  prescribed: [pelvis_tx, pelvis_tz, "knee_adduction_*", "knee_rotation_*"]   # as problems/fregly2007_set1.yaml
  knees: affected
  weights:
    knee_adduction: 0        # a prediction: the KAM is not minimized
    control_torques: 1
    center_of_pressure: 1
    foot_path: 10            # paper 000: fixed
    trunk_orientation: 10
    pelvis_residual_forces: 10
    pelvis_residual_torques: 10
    joint_angles: 0.1
  solver: levenberg-marquardt

goals:
  foot_path:
    weight: 1                # turns the offsets on (the term's weight is inverse.weights.foot_path)
