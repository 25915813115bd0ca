# A new participant's KAM-reduction problem: copy this file next to the participant's files, fill in the fields
# marked FILL IN (each one is null or a placeholder until you do, and `collocate solve` names the first one
# left), then
#
#     collocate trial-info IK.mot GRF.mot              # which plate is which foot, the stances and their times
#     collocate solve THIS_FILE.yaml -o out            # the design and its simulated baseline
#     collocate report out                             # out/report.html
#
# Every setting below the line is the recommended problem's (problems/kam_reduction.yaml, where each one is
# commented with its evidence; tests/test_problem_file.py checks that the two stay the same). Paths are relative
# to this file. The format: docs/problem-files.md; the design space and cues: docs/walkable-designs.md.

name: my_participant                       # FILL IN: names the output's summary and report

model:
  path: FILL_IN_model.osim                 # FILL IN: the participant's scaled OpenSim model (.osim) or an MJCF (.xml)
  add_knee_dofs: true
  contact: falisse2019

participant:
  mass_kg: null                            # FILL IN: body mass in kg (not g, not lb)
  height_m: null                           # FILL IN: standing height in m (not cm)
  affected_side: right                     # FILL IN: the osteoarthritic knee's side, right or left

trial:
  ik: FILL_IN_ik.mot                       # FILL IN: the IK result (OpenSim .mot/.sto, degrees or radians)
  grf: FILL_IN_grf.mot                     # FILL IN: the plates' forces (.mot/.sto, an ExternalLoads .xml, or .c3d)
  mapping: null                            # FILL IN: plate prefix = foot, e.g. "1=right,2=left" (trial-info infers it)
  belt_velocity_m_s: null                  # FILL IN: null overground; a treadmill's belt velocity [x, y, z] in m/s
                                           # (ground frame, e.g. [-1.2, 0, 0]) or auto
  filter: {cutoff_hz: 10, order: 4}      # IK low-pass (Hz): 10 for walking IK from markers or video; higher
                                         # (12–15) if heel strike looks rounded off; null for IK already smooth
  event_threshold_n: 20                  # N of vertical GRF for heel strike / toe-off; above the plates' noise

window:
  stance: 0                                # FILL IN: which complete stance of the affected leg (trial-info lists them)
  before_s: 0.050
  after_s: 0.040

# ---- below: the recommended problem's settings (problems/kam_reduction.yaml), unchanged ----------------------

contact_calibration:
  enabled: true
  cop_weight: 0.1

dynamics:
  pelvis_loads: trial_residuals

mesh:
  interval_s: 0.010

transcription: trapezoidal

goals:
  tracking:
    - name: pelvis
      coordinates: [pelvis]
      weight: 1000
      velocity_factor: 0.2
    - name: trunk_and_unaffected_leg
      coordinates: [trunk, "leg_{unaffected}"]
      weight: 500
      velocity_factor: 0.2
    - name: affected_leg
      coordinates: ["leg_{affected}"]
      weight: 100
      velocity_factor: 0.2
  cop_in_foot_tracking:
    weight: 3000
  torque_tracking:
    weight: 1000
    exclude: ["knee_adduction_*", "knee_rotation_*"]
  grf_tracking:
    weight: 300
    phase: double_support
  effort:
    weight: 10
    factors:
      "knee_adduction_{affected}": 300
      "knee_angle_{affected}": kfm_rule

design_space:
  knee_alignment: held
  tolerance_deg: 0.5

bounds:
  around_data_default: {rotations_deg: 30, translations_m: 0.2}
  knee_flexion_moment_max_pct: 105
  knee_flexion_moment_reference: simulated_baseline

initial_guess:
  states: simulated_baseline
  excitations: inverse_dynamics
  zero_excitations: ["knee_adduction_{affected}"]

solver:
  tolerance: 1.0e-4
  constraint_tolerance: 1.0e-4
  max_iterations: 3000
