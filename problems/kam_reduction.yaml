# The recommended KAM-reduction problem (issue 18): paper 004's formulation (problems/gupta2022_kam_reduction.yaml,
# ../shared/docs/method.md §2) plus the settings that the measurements on the shared trials justify, each commented
# with its evidence (docs/validation.md, "The recommended problem"). Every reported change is against the simulated
# baseline — the same model, contact, window, mesh and scheme without the knee penalties, which every solve also
# solves — with the measured trial beside it. Schema: docs/problem-files.md.
#
# The participant is the RCNL knee-OA patient of ../shared/data/rcnl_knee_oa; point it at another one with --set
# (as the Gupta file's header shows) or with a study file (docs/studies.md).

name: kam_reduction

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
# The fit also matches the plates' centre of pressure (cop_weight, per (CoP error / 1 cm)²): the knee moments
# depend on where the force acts. Over the 15 shared stances, tracking only (the simulated baseline), against
# vertical force alone: stance CoP median 33 → 19 mm RMS; knee-moment peaks within 15 % / 3 N·m of the trial's
# (KAM1, KAM2, KFM1, KFM2) on 4, 4, 5, 4 → 9, 13, 10, 1 of 15; joint angles 0.57° → 0.41° RMS from IK; but the
# vertical GRF 9.5 → 13.7 % BW RMS, and the second KFM peak (push-off) is too high on 14 of 15 (a rigid foot,
# mtp locked). cop_weight 0.003 / 0.03 gave fewer peaks within; adding GRF tracking (100, 300) brought the
# vertical force back (4.7–7.8 % BW) and lost the CoP and the KFM peaks (docs/validation.md). cop_weight 0.1
# rather than 0.01 with the pelvis loads below (docs/validation.md, "The trial's pelvis residuals as known loads"):
# on the 12 must-show trials, tracking only, CoP 20.4 → 18.4 mm RMS with the first KFM peak within on 11 again.
contact_calibration:
  enabled: true
  cop_weight: 0.1

# Not in paper 004 (choice; docs/validation.md, "The trial's pelvis residuals as known loads"): the pelvis rows of
# the trial's own inverse dynamics (3–8 % BW of force RMS on the shared trials) applied as known loads, the same in
# the design and its simulated baseline, so that the trial itself is a motion the simulation can make. On the 12
# must-show trials, tracking only, with the two CoP settings: the second KAM peak at the trial's phase of the
# stance on 8 instead of 3, peaks within (KAM1, KAM2, KFM1, KFM2) 7, 10, 11, 1 → 7, 11, 11, 2, vertical GRF 12.0 →
# 11.9 % BW, CoP 16.5 → 18.4 mm; the designs' second KAM peak falls further below the simulated baseline's (median
# reduction 64.7 → 75.2 % over the 15 stances, the first 74.7 → 74.0 %). `--set dynamics.pelvis_loads=none` gives
# paper 004's residual-free dynamics.
dynamics:
  pelvis_loads: trial_residuals

# Paper 004 §2.1/§2.3: t_i = 50 ms before heel strike, t_f = 40 ms after toe-off of the affected leg.
window:
  stance: 0
  before_s: 0.050
  after_s: 0.040

# Paper 004 §2.3: "one mesh point every 10 ms".
mesh:
  interval_s: 0.010

# Paper 004 does not name the scheme. Trapezoidal: on the shared trials Hermite–Simpson gives the same outcome
# (12 / 12 against 11 / 12 with the KFM bound) at 3–4× the solve time (docs/validation.md, docs/benchmarks.md);
# with this file's goals, over the 15 stances: 59.9 / 60.9 % median KAM reduction against trapezoidal's 60.5 / 62.3,
# paper 004's outcome on 15 of 15 with both, median design solve 6.0 s against 3.1 s (SX VM, a 2-worker study); the
# tracking-only figures are the same (vertical GRF 5.8 % BW, peaks within 11, 11, 11, 10 against 11, 12, 11, 10).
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
  # Not in paper 004 (evidence: docs/validation.md, "The CoP under the foot"): the plates' centre of pressure, carried
  # with the simulated foot (where under the foot the force acts, which sets the knee moments' lever arms; a
  # ground-frame CoP goal can be met by shifting the whole body instead). Over the 15 shared stances, tracking only:
  # knee-moment peaks within 15 % / 3 N·m of the trial's (KAM1, KAM2, KFM1, KFM2) 9, 13, 10, 1 → 10, 13, 14, 1 of 15
  # (the second KAM peak at the trial's phase of the stance on only 3: docs/validation.md, "Where in the stance the
  # peaks are"), CoP 19 → 18 mm RMS, vertical GRF 13.7 → 14.3 % BW; 300, 600, 3000 and 10000 gave fewer. The designs
  # against their simulated baselines kept their KAM reductions (median 74.7 / 64.7 % against 74.0 / 65.3 %).
  # 3000 rather than 1000 with the pelvis loads (above): with them 3000 kept the first KFM peak within on 11 of 12
  # (1000: 10) and the CoP at 18.4 mm (1000: 19.3 mm).
  cop_in_foot_tracking:
    weight: 3000
  # Not in paper 004 (paper 002's "change of control torques from nominal"; docs/validation.md, "The trial's joint
  # torques as a goal"): each actuator's excitation toward the trial's own inverse-dynamics torque / optimal force,
  # all but the knee adduction a design lowers and the knee rotation (both added by add_knee_dofs). Where both feet
  # are on the ground the split of the body's weight between them is statically indeterminate; without this goal the
  # effort goal decided it. On the 12 must-show trials, tracking only: knee-moment peaks within 15 % / 3 N·m of the
  # trial's (KAM1, KAM2, KFM1, KFM2) 7, 11, 11, 2 → 11, 12, 12, 11 of 12, vertical GRF 11.9 → 7.9 % BW, CoP 18.4 →
  # 19.1 mm; 3000 gave 6.5 % BW with the same peaks, but the designs' median KAM reduction against their simulated
  # baselines fell from 61.7 / 62.1 % (1000) to 56.2 / 56.5 % (it was 74.0 / 75.2 % without the goal: the design now
  # has to change the joint torques it tracks to move the KAM).
  torque_tracking:
    weight: 1000
    exclude: ["knee_adduction_*", "knee_rotation_*"]
  # Not in paper 004 (docs/validation.md, same section): each foot's measured force where the plates load both feet
  # (the weight transfers), weight 300 per (force / body weight)². With the torques above, tracking only on the 12:
  # vertical GRF 7.9 → 5.8 % BW, CoP 19.1 → 18.8 mm, peaks within 11, 12, 12, 11 → 11, 12, 11, 10; the designs'
  # median KAM reduction against their simulated baselines 60.5 / 62.3 %. It holds the design's forces to the
  # measured ones in double support only (about a fifth of the stance), the same in the design and its baseline.
  grf_tracking:
    weight: 300
    phase: double_support
  # Paper 004 Eq. 1: w_e·e² for all 19 actuators, w_e = 10; affected knee flexion × f_fe = (100 N·m / peak KFM in
  # N·m)², peak KFM of the experimental trial. Not paper 004's f_add = 100: 300 (evidence: a study of the knee
  # factor 100 / 300 / 1000 on the 12 shared trials, docs/validation.md "The recommended problem"). Against the
  # simulated baseline, the median KAM reductions (first / second peak) were 46.6 / 40.9 % at 100, 70.5 / 64.9 %
  # at 300 (every trial ≥ 62.7 / 50.0 %) and 88.2 / 83.8 % at 1000, with the median joint-angle RMS change 0.81°,
  # 0.98°, 1.13°; at 1000 the knee adduction added by add_knee_dofs (a coordinate the IK does not have) is the only
  # consistent critical coordinate of OpenCap subject 4, at 300 hip adduction and ankle angle are critical too.
  effort:
    weight: 10
    factors:
      "knee_adduction_{affected}": 300
      "knee_angle_{affected}": kfm_rule

# Not paper 004's ±10° (docs/walkable-designs.md): the knee's frontal and transverse coordinates (knee_adduction_*,
# knee_rotation_*, both legs, added by add_knee_dofs; the IK has none, or holds them locked) are held to the IK,
# so that a design changes the gait, not the knee's alignment. With them free (±10°) the designs bent the affected
# knee 5–10° in the frontal plane and moved it 2–3 cm medially: an osteotomy, not a gait. The tolerance, measured on
# the twelve shared trials (docs/walkable-designs.md): every design uses all of it (about 2.3 N·m of KAM per degree),
# so the knee's alignment was among the two largest sources of the KAM change on 6 of 12 at 1°, on 1 of 12 at 0.5°;
# the median KAM reductions against the simulated baseline were 22.9 / 28.9 % (1°) and 21.0 / 26.2 % (0.5°).
design_space:
  knee_alignment: held
  tolerance_deg: 0.5

bounds:
  # method.md §2: "the other coordinates within sensible ranges around the data" (choice: ±30°, ±0.2 m).
  around_data_default: {rotations_deg: 30, translations_m: 0.2}
  # Not in paper 004 (evidence: docs/validation.md): paper 004's penalties alone raise the second KFM peak on 11 of
  # the 12 shared trials, by 21–147 %; the f_fe rule does not hold it. The affected knee's flexion moment is bounded
  # to 105 % of the simulated baseline's peak in each half of the stance (the baseline is solved first), so that
  # neither KFM peak of the design rises more than 5 % above the reference its changes are reported against.
  knee_flexion_moment_max_pct: 105
  knee_flexion_moment_reference: simulated_baseline

# Not paper 004's guess (states from the data, excitations from ID): the design starts from the simulated
# baseline's solution, which is solved first anyway (from the data, excitations = ID torque / optimal force, knee
# adduction zero). On OpenCap subject 4 walking1 (left, factor 300) the design then took 8 iterations / 3.9 s
# instead of 27 / 19.9 s, and ended at a lower objective (4.133 against 4.235; docs/validation.md).
initial_guess:
  states: simulated_baseline
  excitations: inverse_dynamics
  zero_excitations: ["knee_adduction_{affected}"]

# Not given by paper 004 (choice).
solver:
  tolerance: 1.0e-4
  constraint_tolerance: 1.0e-4
  max_iterations: 3000
