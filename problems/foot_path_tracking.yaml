# Tracking a modified foot path (paper 000, ../shared/docs/method.md §5; schema: docs/problem-files.md): the
# inner problem of `collocate calibrate` (docs/calibration.md). The natural trial is tracked (pelvis, trunk and
# legs, ground reactions, centre of pressure) while each foot follows the trial's own foot path moved by
# constant offsets (goals.foot_path), so the optimizer predicts the gait — and its knee moments — of the
# modified foot placement. Paper 000 fixes the foot-path weight at 10 (its own units) and calibrates the others;
# `collocate calibrate` varies the weights named in its calibration file.
#
# The participant is OpenCap subject 4 of ../shared/data/opencap_subject4 (paths relative to this file), natural
# trial walking1, left stance. `--set goals.foot_path.heading_deg=15` asks for a 15° toe-out; a calibration
# file replaces the trial and sets goals.foot_path.offsets_from to the modified trial.

name: foot_path_tracking

model:
  path: ../../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim
  add_knee_dofs: true        # as paper 004: the knee adduction moment is the knee_adduction coordinate's
  contact: falisse2019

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
  belt_velocity_m_s: null    # overground

contact_calibration:
  enabled: true
  # as problems/kam_reduction.yaml: the fit matches the plates' CoP too (walking1, heading 0: KAM 19.2 / 21.7 →
  # 32.3 / 23.6 N·m against the plates' 31.2 / 17.7; stance CoP 37 → 16 mm RMS; docs/calibration.md)
  cop_weight: 0.01

window:
  stance: 0
  before_s: 0.050
  after_s: 0.040

mesh:
  interval_s: 0.010

transcription: trapezoidal

goals:
  # choice: paper 004's groups and weights as the starting point (w·(q_exp − q)², rad², m²)
  tracking:
    - name: pelvis
      coordinates: [pelvis]
      weight: 1000
    - name: trunk
      coordinates: [trunk]
      weight: 500
    - name: legs
      coordinates: [leg_r, leg_l]
      weight: 100
  effort:
    weight: 10
  grf_tracking:
    weight: 10               # (force / body weight)²
  # paper 002's "centre of pressure change relative to the foot" (method.md §4): the plates' CoP carried with the
  # simulated foot, so that a moved foot path moves the pressure with the foot (a ground-frame CoP goal would hold
  # it where the natural foot stood)
  cop_in_foot_tracking:
    weight: 100              # m²
  # paper 000: the foot path's weight is fixed (per m² and rad²); its offsets (heading_deg, mediolateral_m,
  # anteroposterior_m, default 0) or offsets_from are given by --set or by the calibration
  foot_path:
    weight: 1000

# The knee's alignment (knee_adduction_*, knee_rotation_*) is held to the IK within 1° by default (design_space, as
# problems/kam_reduction.yaml; docs/walkable-designs.md): a foot path is a change a person walks, and the knee's
# frontal angle is not one. Until 2026-12-25 this file let the affected knee adduct ±10° (paper 004).
bounds:
  around_data_default: {rotations_deg: 30, translations_m: 0.2}

initial_guess:
  states: data
  excitations: inverse_dynamics

solver:
  tolerance: 1.0e-4
  constraint_tolerance: 1.0e-4
  max_iterations: 1000
