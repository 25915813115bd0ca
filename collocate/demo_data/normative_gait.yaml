# Normative joint angles of one gait cycle of a healthy adult walking at about 1.3 m/s, for `collocate demo`.
#
# The numbers are collocate's own. They were written as key points (per cent of the cycle, degrees) with the
# shapes and typical magnitudes described in textbooks of gait analysis (D. A. Winter, Biomechanics and Motor
# Control of Human Movement, 4th ed., 2009; J. Perry, Gait Analysis: Normal and Pathological Function, 1992):
# knee flexion ~18° in loading response and ~60° in swing, hip flexion ~30° at heel strike and ~10° extension
# in terminal stance, ankle plantarflexion ~6° after heel strike and ~16° at toe-off, toe-off at ~60 % of the
# cycle. A periodic spline through the key points was expanded into the Fourier series below (5 harmonics).
# No measured data went into them.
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
    mean: 13.78
    cos: [14.60, -6.19, 0.26, -0.07, -0.39]
    sin: [-5.70, 0.68, 0.98, -0.39, 0.03]
    key_points: [[0, 22], [10, 22], [30, 8], [50, -7], [56, -3], [61, 4], [66, 15], [72, 24], [82, 28], [90, 26], [100, 22]]  # [% cycle, deg]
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
    mean: 24.79
    cos: [-7.40, -11.24, -3.39, -0.36, -0.74]
    sin: [-26.80, 4.90, 1.00, 0.65, 0.00]
    key_points: [[0, 2], [12, 9], [38, 5], [45, 13], [50, 25], [55, 36], [61, 47], [70, 63], [78, 60], [86, 42], [93, 16], [100, 2]]  # [% cycle, deg]
  ankle_dorsiflexion:   # dorsiflexion +
    coordinate: ankle_angle
    sign: 1
    mean: 4.79
    cos: [-1.23, -1.62, -2.36, 1.77, -0.51]
    sin: [2.15, -5.60, 0.73, -0.21, -0.45]
    key_points: [[0, 2], [7, -2], [15, 3], [45, 10], [50, 9], [56, 2], [61, -8], [66, -3], [75, 6], [86, 9], [93, 4], [100, 2]]  # [% cycle, deg]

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
