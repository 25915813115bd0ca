# Paper 002 (Fregly, Reinbolt, Rooney, Mitchell, Chmielewski 2007, IEEE TBME 54:1687), second weight set:
# looser tracking of the control torques and CoP (paper 002's predictions: first KAM peak −54 %, second −56 %;
# set 1: −32 % / −34 %). Same participant, model and trial files as problems/gupta2022_kam_reduction.yaml (the
# RCNL knee-OA patient: shared data, rcnl_knee_oa); window.stance 2 is the right gait cycle from the heel strike
# at 2.24 s, the lab's designed cycle (simulation_results/DO_designed_medial_thrust_gait: 2.235–3.280 s).
#   collocate solve problems/fregly2007_set2.yaml -o runs/fregly_set2
name: fregly2007_set2

formulation: inverse

model:
  path: ../../shared/data/rcnl_knee_oa/models/Full_Body_Walking_Model-Post_JMP.osim
  add_knee_dofs: true        # KAM = the generalized force of knee_adduction_r (as the collocation problem's)

participant:
  mass_kg: 72.8
  height_m: 1.70
  affected_side: right

trial:
  ik: ../../shared/data/rcnl_knee_oa/experimental/Trial12_Gait_IK_results_filtered.mot
  grf: ../../shared/data/rcnl_knee_oa/experimental/Trial12_Gait_forces_filtered.mot
  mapping: "2=right,1=left"
  filter: {cutoff_hz: 10, order: 4}
  event_threshold_n: 20      # ground reactions are zero on frames where the foot carries less (paper 002: "known
                             # to be off the floor")
  belt_velocity_m_s: [-1.2, 0, 0]   # a treadmill (the inverse formulation has no contact model: recorded only)

window:
  stance: 2                  # the cycle that starts at this stance's heel strike (collocation: the stance)

inverse:
  frames: 101                # paper 002: 101 time frames, heel strike to heel strike
  harmonics: 8               # cubic polynomial + 8 Fourier harmonics = 20 coefficients per curve
  prescribed:                # curves that keep their fit: the pelvis horizontal translations (paper 002), and
    - pelvis_tx              # the knee's adduction and rotation: paper 002's knee is a pin joint. Varied, they
    - pelvis_tz              # let the optimizer realign the knee instead of changing the gait (measured: knee
    - "knee_adduction_*"     # adduction 18°, rotation 42° off the trial, KAM −92 %: an osteotomy, not a gait)
    - "knee_rotation_*"
  knees: affected            # paper 002 minimized both knees; the affected one is the design target here
  weights:                   # paper 002, Eq. 1, set 2: "1.5 for w1, 0.5 for w2 and w3, and 10 for w4 through w7"
    knee_adduction: 1.5      # w1: "50 % more weight to the adduction torque terms"
    control_torques: 0.5     # w2 ("50 % less"): hip (3), knee flexion, ankle (2) torques from nominal, N·m
    center_of_pressure: 0.5  # w3 ("50 % less"): CoP relative to the foot, mm
    foot_path: 10            # w4: foot translations (mm) and rotations (deg), lab frame
    trunk_orientation: 10    # w5: trunk rotations, deg, lab frame
    pelvis_residual_forces: 10   # w6: N
    pelvis_residual_torques: 10  # w7: N·m
    joint_angles: 0.1        # NOT in paper 002 (0 gives its cost exactly): rotational coordinates' change, deg.
                             # The paper's terms leave the pelvis free to yaw between the fixed trunk and feet:
                             # without this term the design yaws the pelvis 44–48° at heel strike and changes the
                             # joint angles 9–13° RMS (docs/inverse.md); with it 2–3° RMS, and the KAM reductions
                             # come within 15 points of the paper's on both peaks
  solver: levenberg-marquardt    # as the papers (Matlab's LM), here SciPy's MINPACK with CasADi's exact Jacobian
