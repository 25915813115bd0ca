# KAM reduction by tracking simulation: ../shared/docs/method.md §2 = paper 004 (Gupta et al. 2022,
# "Emergent gait modifications ... OpenSim Moco"), Section 2.3 and Eq. 1. Schema: docs/problem-files.md
# (`collocate schema` prints it as JSON Schema).
#
# The participant is the RCNL knee-OA patient of ../shared/data/rcnl_knee_oa (paths below are relative to this
# file). Point the problem at another participant from the command line, e.g.
#   --set model=my.osim --set trial.ik=ik.mot --set trial.grf=grf.mot --set trial.mapping=1=right,2=left
#   --set participant.mass_kg=80 --set participant.height_m=1.8 --set participant.affected_side=left
# (paths given with --set are relative to the working directory; `--set model=PATH` keeps the import options of the
# model section below, add_knee_dofs included).

name: gupta2022_kam_reduction

# Paper 004 §2.2/§2.3: torque-driven model, 25 coordinates, 19 ideal torque actuators (RRA optimal forces),
# Falisse 2019 contact spheres scaled to the foot; imported from OpenSim on the fly.
model:
  path: ../../shared/data/rcnl_knee_oa/models/Full_Body_Walking_Model-Post_JMP.osim
  add_knee_dofs: true        # paper 004: three knee coordinates (flexion, adduction, rotation) per leg
  contact: falisse2019

participant:
  mass_kg: 72.8
  height_m: 1.70
  affected_side: right

trial:
  ik: ../../shared/data/rcnl_knee_oa/experimental/Trial12_Gait_IK_results_filtered.mot
  grf: ../../shared/data/rcnl_knee_oa/experimental/Trial12_Gait_forces_filtered.mot
  mapping: "2=right,1=left"
  # Not in paper 004 (choice): a zero-lag low-pass of the IK before tracking. This IK has been filtered by its
  # provider already (its file name says so); a second pass at 6 Hz smoothed away part of heel strike and push-off
  # (docs/validation.md), 10 Hz keeps them and still damps the noise of less clean data (the OpenCap trials).
  # For other data: keep 10 Hz for walking IK from markers or video (the shared trials: 60–1000 Hz); raise it
  # (12–15 Hz) if heel strike and push-off look rounded off in the report's joint angles, or set cutoff_hz: null
  # for IK that is already smooth at the rate you track it.
  filter: {cutoff_hz: 10, order: 4}
  event_threshold_n: 20      # method.md §1 (choice): heel strike / toe-off at 20 N vertical GRF; raise it for
                             # plates that read more than 20 N unloaded (collocate trial-info shows the events)
  # RCNL walked on a treadmill, belts tied at 1.2 m/s (../shared/data/README.md): the floor under the feet moves
  # backward (−X, ground frame) at that speed. `auto` estimates it from the ankle's motion in mid-stance
  # (−1.17 m/s, with a 2 cm/s sideways drift that no belt has).
  belt_velocity_m_s: [-1.2, 0, 0]

# Not in paper 004 (choice): its §4 names "the same foot contact model, scaled to each participant, rather than
# optimizing the parameters of the foot contact model to each participant" as a limitation. Before the solve,
# each sphere is moved (body frame, at most 3 cm along/across the foot and 4 cm normal to the sole) so that the
# contact force under this trial's IK matches the force plates (docs/contact-calibration.md). On RCNL it halves
# the tracking cost; `--set contact_calibration.enabled=false` gives paper 004's scaled spheres.
contact_calibration:
  enabled: true

# Paper 004 §2.1/§2.3: t_i = 50 ms before heel strike, t_f = 40 ms after toe-off of the affected leg.
window:
  stance: 0
  before_s: 0.050
  after_s: 0.040

# Paper 004 §2.3: "one mesh point every 10 ms".
mesh:
  interval_s: 0.010

# Paper 004 does not name the scheme (choice).
transcription: trapezoidal

goals:
  # Paper 004 Eq. 1: w·(q_exp − q)² + (w/5)·(q̇_exp − q̇)², SI units (rad, m).
  tracking:
    - name: pelvis                       # 6 pelvis coordinates, w_p = 1000
      coordinates: [pelvis]
      weight: 1000
      velocity_factor: 0.2
    - name: trunk_and_unaffected_leg     # 3 lumbar + 8 non-affected leg coordinates, w_t = 500
      coordinates: [trunk, "leg_{unaffected}"]
      weight: 500
      velocity_factor: 0.2
    - name: affected_leg                 # 8 affected leg coordinates, w_OA = 100
      coordinates: ["leg_{affected}"]
      weight: 100
      velocity_factor: 0.2
  # Paper 004 Eq. 1: w_e·e² for all 19 actuators, w_e = 10; affected knee adduction × f_add = 100;
  # affected knee flexion × f_fe = (100 N·m / peak KFM in N·m)², peak KFM of the experimental trial.
  effort:
    weight: 10
    factors:
      "knee_adduction_{affected}": 100
      "knee_angle_{affected}": kfm_rule

# Paper 004 as published: the design may change the knee's alignment (its frontal angle within ±10° of the IK, below).
# collocate holds it by default (design_space.knee_alignment: held, within 1° of the IK), since a person cannot be
# coached to bend the knee 5–10° in the frontal plane; freed, the summary warns when the design changes it and the
# attribution says how much of the KAM change it carries (docs/walkable-designs.md).
design_space:
  knee_alignment: free

bounds:
  # Paper 004 §2.3: affected knee adduction "within 10° of its values from inverse kinematics".
  relative_to_data:
    "knee_adduction_{affected}": {lower_deg: -10, upper_deg: 10}
  # method.md §2: "the other coordinates within sensible ranges around the data" (choice: ±30°, ±0.2 m).
  around_data_default: {rotations_deg: 30, translations_m: 0.2}
  # Not in paper 004 and off here: `--set bounds.knee_flexion_moment_max_pct=105` bounds the affected knee's
  # flexion moment to 105 % of the trial's peak in each half of the stance. Paper 004's penalties alone raise the
  # second peak on 11 of the 12 shared trials; with the bound all 12 keep it (docs/validation.md).

# Paper 004 §2.3: states from the data; excitations = ID torque / optimal force, knee adduction zero.
initial_guess:
  states: data
  excitations: inverse_dynamics
  zero_excitations: ["knee_adduction_{affected}"]

# Not given by paper 004 (choice).
solver:
  tolerance: 1.0e-4
  constraint_tolerance: 1.0e-4
  max_iterations: 3000
