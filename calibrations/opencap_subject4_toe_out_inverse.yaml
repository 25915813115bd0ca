# Paper 000's inner problem in the inverse formulation (problems/foot_path_inverse.yaml): the same pairs and search
# as opencap_subject4_toe_out.yaml, the weights of paper 002's terms calibrated instead (the foot path's stays 10;
# the knee adduction term is off). The overground trials hold no whole gait cycle, so each trial gives its stance
# window (heel strike − 50 ms … toe-off + 40 ms, as collocation's). Run:
#   collocate calibrate calibrations/opencap_subject4_toe_out_inverse.yaml -o runs/calibration_inverse --workers 2
name: opencap_subject4_toe_out_inverse

inner_problem: ../problems/foot_path_inverse.yaml

# paper 002's terms (its Eq. 1 weights, log scale around set 1's)
weights:
  inverse.weights.control_torques: [0.1, 10]         # N·m
  inverse.weights.center_of_pressure: [0.1, 10]      # mm, in the foot's frame
  inverse.weights.trunk_orientation: [1, 100]        # deg
  inverse.weights.pelvis_residual_forces: [1, 100]   # N
  inverse.weights.pelvis_residual_torques: [1, 100]  # N·m
  inverse.weights.joint_angles: [0.01, 1]            # deg

participant:
  name: opencap_subject4
  model: ../../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim
  mass_kg: 62.6
  height_m: 1.68
  affected_side: left

calibrate_on:
  natural: {name: walking1, ik: ../../shared/data/opencap_subject4/IK/walking1_ik.mot,
            grf: ../../shared/data/opencap_subject4/ID/walking1_grf.mot, mapping: "1=right,2=left",
              window: {start_s: 0.49, end_s: 1.25}}
  modified: {name: walkingTO1, ik: ../../shared/data/opencap_subject4/IK/walkingTO1_ik.mot,
             grf: ../../shared/data/opencap_subject4/ID/walkingTO1_grf.mot, mapping: "1=right,2=left",
              window: {start_s: 0.54, end_s: 1.32}}

test_on:
  - natural: {name: walking2, ik: ../../shared/data/opencap_subject4/IK/walking2_ik.mot,
              grf: ../../shared/data/opencap_subject4/ID/walking2_grf.mot, mapping: "1=right,2=left",
              window: {start_s: 0.49, end_s: 1.25}}
    modified: {name: walkingTO2, ik: ../../shared/data/opencap_subject4/IK/walkingTO2_ik.mot,
               grf: ../../shared/data/opencap_subject4/ID/walkingTO2_grf.mot, mapping: "1=right,2=left",
              window: {start_s: 0.49, end_s: 1.28}}
  - natural: {name: walking4, ik: ../../shared/data/opencap_subject4/IK/walking4_ik.mot,
              grf: ../../shared/data/opencap_subject4/ID/walking4_grf.mot, mapping: "1=right,2=left",
              window: {start_s: 0.53, end_s: 1.31}}
    modified: {name: walkingTO3, ik: ../../shared/data/opencap_subject4/IK/walkingTO3_ik.mot,
               grf: ../../shared/data/opencap_subject4/ID/walkingTO3_grf.mot, mapping: "1=right,2=left",
              window: {start_s: 0.51, end_s: 1.27}}

search:
  method: surrogate
  samples: 20
  infill_rounds: 4
  infill_per_round: 2
  seed: 0

workers: 2
