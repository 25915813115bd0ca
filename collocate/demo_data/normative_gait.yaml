# Normative joint angles of one gait cycle of a healthy adult walking at about 1.3 m/s, for `collocate demo`.
#
# The numbers are collocate's own. They were written as key points (per cent of the cycle, degrees) with the
# shapes and typical magnitudes described in textbooks of gait analysis (D. A. Winter, Biomechanics and Motor
# Control of Human Movement, 4th ed., 2009; J. Perry, Gait Analysis: Normal and Pathological Function, 1992):
# knee flexion ~18° in loading response and ~60° in swing, hip flexion ~30° at heel strike and ~10° extension
# in terminal stance, ankle plantarflexion ~6° after heel strike and ~16° at toe-off, toe-off at ~60 % of the
# cycle. A periodic spline through the key points was expanded into the Fourier series below (5 harmonics).
# No measured data went into them. Issue 18 item 6: the hip, knee and ankle key points were then moved by at
# most 4.1° (hip +2.6° at heel strike and +4.1° at 90 %, knee +3.9° at 70 %, ankle −2.4° at 45 % and +2.1° at
# 86 %) by a least-squares design on gait3d's geometry alone (joint angles only): with the stance foot's lowest
# sphere PENETRATION_M into the floor, the swing foot's lowest sphere ≥ 10 mm above the floor in mid-swing
# (9.8 mm reached) and ≥ 6 mm in the last 8 % before heel strike (5.5 mm), and the heel sphere at the floor at
# heel strike; values rounded to 0.1° (docs/demo.md).
#
# Each curve is  value(t) = mean + Σ_k cos[k−1]·cos(2πk·t/T) + sin[k−1]·sin(2πk·t/T)  in degrees, t in s from
# right heel strike, T = stride_s.
#
# legs: the right leg's curves in anatomical terms; `coordinate` is the gait2392 / gait3d name without the
#   side suffix and `sign` turns the anatomical angle into it (gait2392 knee_angle is extension: sign −1). The
#   left leg is the right leg half a cycle later, with the same values: gait3d's left axes are mirrored so that
#   equal values are the same anatomical motion (docs/models.md). Coordinates not listed (knee adduction and
#   rotation, subtalar) are 0.
# body: pelvis and lumbar coordinates of the whole body. Sagittal curves (tilt, extension) have only even
#   harmonics, frontal and transverse ones (list, rotation, bending) only odd harmonics, so the gait is
#   left–right symmetric. pelvis_tx/_ty/_tz are not given: collocate.demo places the pelvis so that the
#   stance foot rests on the floor (see docs/demo.md).

stride_s: 1.10          # s; cadence 109 steps/min
toe_off_percent: 65     # per cent of the cycle: sets the synthesis window (the KAM problem finds the events from the GRF)

legs:
  hip_flexion:          # flexion +
    coordinate: hip_flexion
    sign: 1
    mean: 14.57
    cos: [14.53, -4.50, 0.52, -0.29, -0.21]
    sin: [-5.97, -1.99, 0.94, -0.72, 0.33]
    key_points: [[0, 24.6], [10, 20.3], [30, 8.6], [50, -4.7], [56, -4.1], [61, 4.1], [66, 13.5], [72, 22.3], [82, 29.7], [90, 30.1], [100, 24.6]]  # [% cycle, deg]
  hip_adduction:        # adduction +
    coordinate: hip_adduction
    sign: 1
    mean: 0.63
    cos: [1.78, 0.03, -1.14, -0.10, -0.14]
    sin: [5.05, -0.71, 0.49, -0.13, -0.03]
    key_points: [[0, 1], [12, 6], [30, 4], [48, 1], [62, -6], [75, -4], [90, 0], [100, 1]]  # [% cycle, deg]
  hip_rotation:         # internal rotation +
    coordinate: hip_rotation
    sign: 1
    mean: -0.21
    cos: [2.66, -0.36, -0.09, 0.00, 0.00]
    sin: [3.42, -0.39, 0.11, -0.01, 0.00]
    key_points: [[0, 2], [15, 4], [40, 0], [60, -5], [80, -2], [100, 2]]  # [% cycle, deg]
  knee_flexion:         # flexion +  (knee_angle = −flexion)
    coordinate: knee_angle
    sign: -1
    mean: 24.73
    cos: [-7.82, -11.36, -2.96, -0.36, -1.07]
    sin: [-28.12, 5.88, 1.62, -0.19, 0.30]
    key_points: [[0, 1.6], [12, 8.9], [38, 3.7], [45, 13.6], [50, 25.3], [55, 35.2], [61, 48.3], [70, 66.9], [78, 60.1], [86, 41.2], [93, 15.5], [100, 1.6]]  # [% cycle, deg]
  ankle_dorsiflexion:   # dorsiflexion +
    coordinate: ankle_angle
    sign: 1
    mean: 4.69
    cos: [-0.34, -2.39, -3.10, 1.62, -0.36]
    sin: [1.13, -5.07, 0.37, 0.16, -0.41]
    key_points: [[0, 1.4], [7, -2.1], [15, 3.9], [45, 7.6], [50, 7.8], [56, 2.1], [61, -7.2], [66, -2.9], [75, 7.2], [86, 11.1], [93, 3.8], [100, 1.4]]  # [% cycle, deg]

body:
  pelvis_tilt:          # posterior tilt +: ~5° anterior tilt, ±1.5° twice per stride
    mean: -5.0
    cos: [0, -1.5]
    sin: [0, 0]
  pelvis_list:          # right side down +: the swing side drops ~4° in early single support
    mean: 0
    cos: [-2.35]
    sin: [-3.24]
  pelvis_rotation:      # front turning left +: right side forward (+4°) at right heel strike
    mean: 0
    cos: [4.0]
    sin: [0.5]
  lumbar_extension:     # extension +
    mean: 0
    cos: [0, 1.0]
    sin: [0, 0]
  lumbar_bending:       # bending to the right +: against the pelvic list
    mean: 0
    cos: [1.2]
    sin: [1.6]
  lumbar_rotation:      # trunk turning left +: against the pelvic rotation
    mean: 0
    cos: [-3.0]
    sin: [-0.4]
