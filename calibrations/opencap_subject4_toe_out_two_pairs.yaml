# Calibrate the inner problem's cost weights on two natural → toe-out pairs of OpenCap subject 4 together
# (walking1 → walkingTO1 and walking2 → walkingTO2: E is the sum of their errors), then predict walking4 →
# walkingTO3 with the same weights: opencap_subject4_toe_out.yaml with a second calibration pair (docs/calibration.md,
# "Two calibration pairs"). Paths are relative to this file; the data are ../shared/data (never committed). Run:
#   collocate calibrate calibrations/opencap_subject4_toe_out_two_pairs.yaml -o runs/calibration_two_pairs --workers 2
name: opencap_subject4_toe_out_two_pairs

inner_problem: ../problems/foot_path_tracking.yaml

# paper 000's weights w1…w6 on trunk, pelvis + leg kinematics, leg torques, GRF and CoP (the foot path's weight
# stays the problem file's); ranges around the problem file's values, searched on a log scale
weights:
  goals.tracking[0].weight: [100, 10000]     # pelvis (rad², m²)
  goals.tracking[1].weight: [50, 5000]       # trunk
  goals.tracking[2].weight: [10, 1000]       # legs
  goals.effort.weight: [1, 100]              # torques (excitation²)
  goals.grf_tracking.weight: [1, 1000]       # (GRF / body weight)²
  goals.cop_in_foot_tracking.weight: [10, 10000]  # m², the CoP under the (moved) foot

participant:
  name: opencap_subject4
  model: ../../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim
  mass_kg: 62.6
  height_m: 1.68
  affected_side: left

calibrate_on:
  - natural: {name: walking1, ik: ../../shared/data/opencap_subject4/IK/walking1_ik.mot,
              grf: ../../shared/data/opencap_subject4/ID/walking1_grf.mot, mapping: "1=right,2=left"}
    modified: {name: walkingTO1, ik: ../../shared/data/opencap_subject4/IK/walkingTO1_ik.mot,
               grf: ../../shared/data/opencap_subject4/ID/walkingTO1_grf.mot, mapping: "1=right,2=left"}
  - natural: {name: walking2, ik: ../../shared/data/opencap_subject4/IK/walking2_ik.mot,
              grf: ../../shared/data/opencap_subject4/ID/walking2_grf.mot, mapping: "1=right,2=left"}
    modified: {name: walkingTO2, ik: ../../shared/data/opencap_subject4/IK/walkingTO2_ik.mot,
               grf: ../../shared/data/opencap_subject4/ID/walkingTO2_grf.mot, mapping: "1=right,2=left"}

test_on:
  - natural: {name: walking4, ik: ../../shared/data/opencap_subject4/IK/walking4_ik.mot,
              grf: ../../shared/data/opencap_subject4/ID/walking4_grf.mot, mapping: "1=right,2=left"}
    modified: {name: walkingTO3, ik: ../../shared/data/opencap_subject4/IK/walkingTO3_ik.mot,
               grf: ../../shared/data/opencap_subject4/ID/walkingTO3_grf.mot, mapping: "1=right,2=left"}

search:
  method: surrogate
  samples: 20
  infill_rounds: 4
  infill_per_round: 2
  seed: 0

workers: 2
