# Issue 40 item 5: does loosening the trial's joint torques let the voluntary routes pay? The twelve trials of
# studies/twelve_trials.yaml under problems/kam_reduction.yaml (knee alignment held ±0.5°), with the torque-tracking
# goal's weight at the recommended 1000 and at 300 and 100 (docs/walkable-designs.md, "Voluntary routes"). Run:
#   collocate study studies/voluntary_routes.yaml -o runs/voluntary_routes --workers 2 --no-report
name: voluntary_routes

problems:
  - ../problems/kam_reduction.yaml

variants:
  goals.torque_tracking.weight: [1000, 300, 100]

executor: processes
workers: 2

participants:
  # Fregly-lab knee-OA patient, treadmill with tied belts at 1.2 m/s (../shared/data/README.md)
  - name: rcnl_knee_oa
    model: ../../shared/data/rcnl_knee_oa/models/Full_Body_Walking_Model-Post_JMP.osim
    mass_kg: 72.8
    height_m: 1.70
    affected_side: right
    trials:
      - &rcnl
        name: stance0
        ik: ../../shared/data/rcnl_knee_oa/experimental/Trial12_Gait_IK_results_filtered.mot
        grf: ../../shared/data/rcnl_knee_oa/experimental/Trial12_Gait_forces_filtered.mot
        mapping: "2=right,1=left"
        belt_velocity_m_s: [-1.2, 0, 0]
        window: {stance: 0}

  # OpenSim's gait2392 example subject: treadmill (belt detected from the stance ankle); IK at 60 Hz, so the mesh
  # is one IK sample (the paper's 10 ms would be finer than the data)
  - name: gait2392_subject01
    model: ../../shared/data/gait2392_subject01/models/subject01_simbody.osim
    mass_kg: 72.6
    height_m: 1.80
    affected_side: right
    trials:
      - name: walk1
        ik: ../../shared/data/gait2392_subject01/subject01_walk1_ik.mot
        grf: ../../shared/data/gait2392_subject01/subject01_walk1_grf.mot
        mapping: "0=right,1=left"
        belt_velocity_m_s: auto
        set: [mesh.interval_s=0.0167]

  # Moco's example3DWalking subject (Rajagopal model), overground
  - name: rajagopal_walk
    model: ../../shared/data/rajagopal_walk/moco_example3DWalking/subject_walk_scaled.osim
    mass_kg: 85.27
    height_m: 1.80
    affected_side: left
    trials:
      - name: walk
        ik: ../../shared/data/rajagopal_walk/moco_example3DWalking/coordinates.sto
        grf: ../../shared/data/rajagopal_walk/moco_example3DWalking/grf_walk.mot
        mapping: "r=right,l=left"

  # OpenCap subject 4, overground: natural (walking1, 2, 4) and toe-out (walkingTO1-3) trials
  - name: opencap_subject4
    model: ../../shared/data/opencap_subject4/Models/optimized_scale_and_markers.osim
    mass_kg: 62.6
    height_m: 1.68
    affected_side: left
    trials:
      - {name: walking1, ik: ../../shared/data/opencap_subject4/IK/walking1_ik.mot,
         grf: ../../shared/data/opencap_subject4/ID/walking1_grf.mot, mapping: "1=right,2=left"}
      - {name: walking2, ik: ../../shared/data/opencap_subject4/IK/walking2_ik.mot,
         grf: ../../shared/data/opencap_subject4/ID/walking2_grf.mot, mapping: "1=right,2=left"}
      - {name: walking4, ik: ../../shared/data/opencap_subject4/IK/walking4_ik.mot,
         grf: ../../shared/data/opencap_subject4/ID/walking4_grf.mot, mapping: "1=right,2=left"}
      - {name: walkingTO1, ik: ../../shared/data/opencap_subject4/IK/walkingTO1_ik.mot,
         grf: ../../shared/data/opencap_subject4/ID/walkingTO1_grf.mot, mapping: "1=right,2=left"}
      - {name: walkingTO2, ik: ../../shared/data/opencap_subject4/IK/walkingTO2_ik.mot,
         grf: ../../shared/data/opencap_subject4/ID/walkingTO2_grf.mot, mapping: "1=right,2=left"}
      - {name: walkingTO3, ik: ../../shared/data/opencap_subject4/IK/walkingTO3_ik.mot,
         grf: ../../shared/data/opencap_subject4/ID/walkingTO3_grf.mot, mapping: "1=right,2=left"}

  # OpenCap's unfiltered example subject, overground
  - name: opencap_unfiltered
    model: ../../shared/data/opencap_unfiltered/Models/optimized_scale_and_markers.osim
    mass_kg: 92.9
    height_m: 1.84
    affected_side: left
    trials:
      - {name: walking2, ik: ../../shared/data/opencap_unfiltered/IK/walking2_ik.mot,
         grf: ../../shared/data/opencap_unfiltered/ID/walking2_grf.mot, mapping: "1=right,2=left"}
      - {name: walking3, ik: ../../shared/data/opencap_unfiltered/IK/walking3_ik.mot,
         grf: ../../shared/data/opencap_unfiltered/ID/walking3_grf.mot, mapping: "1=right,2=left"}
      - {name: walking4, ik: ../../shared/data/opencap_unfiltered/IK/walking4_ik.mot,
         grf: ../../shared/data/opencap_unfiltered/ID/walking4_grf.mot, mapping: "1=right,2=left"}
