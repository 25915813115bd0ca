<!--
  gait3d: collocate's generic torque-driven full-body gait model (docs/models.md, docs/mjcf-conventions.md).

  25 coordinates (OpenSim names, rad / m), 19 ideal torque actuators, 6 Falisse 2019 contact spheres per foot.

  Sources of the numbers
  * Segment frames, joint locations, joint axes, coordinate signs and ranges, masses (kg), mass centres (m) and
    central inertias (kg m^2): the GENERIC (unscaled) OpenSim gait2392 model, gait2392_simbody.osim
    (Delp et al. 1990; Anderson and Pandy 1999/2001; opensim-org/opensim-models, CC BY 3.0). The numbers were
    recovered from ../shared/data/gait2392_subject01/models/subject01_simbody.osim by undoing the OpenSim Scale
    tool: lengths / the per-body scale factor recorded in that file's joint MultiplierFunction scales
    (pelvis 1.02457704, femur 1.14724, tibia 0.988523, talus 1.11398, foot 1.02708; torso 1.07972 from
    its mass centre), masses / (72.6 / 75.1646),
    inertias / ((72.6 / 75.1646) * factor^2), and rounded to gait2392's published digits.
    Total mass 75.1646 kg. gait2392 has no arm segments: its torso is head-arms-trunk (HAT), so the arms are
    welded into the torso (mass and inertia included there; the arm capsules below are visual only).
  * Knee: the 1-DOF gait2392 knee (tibia translating on splines of knee_angle) becomes a 3-DOF knee with a
    FIXED centre = gait2392's femur->tibia translation at knee_angle = 0, (-0.0045, -0.39582, 0) m in femur
    (its SimmSpline evaluated at 0). knee_angle about tibia Z, then knee_adduction about the anterior X
    axis, then knee_rotation about the vertical Y axis, body-fixed (like the hip).
    knee_adduction range +-20 deg, knee_rotation range +-30 deg (collocate's choice).
  * mtp locked at 0 (no joint; toes welded to calcn at gait2392's mtp location).
  * Actuator optimal forces (N m): ../shared/docs/method.md section 2 (OpenSim RRA generic values).
  * Contact spheres: set A (Falisse et al. 2019, 3dpredictsim) of
    ../shared/data/contact_spheres/falisse_contact_spheres.csv, right foot as in the file, left = z negated.
    user = stiffness 1e6 N/m, dissipation 2.0 s/m, static friction 0.8, dynamic friction 0.8,
           viscous friction 0.5, transition velocity 0.2 m/s. Radius 0.032 m.

  Sign conventions (as gait2392; left-side axes mirrored so that the same value is the same anatomical motion):
    hip_flexion + flexion, hip_adduction + adduction, hip_rotation + internal rotation,
    knee_angle  + EXTENSION (flexion is negative, gait2392), knee_adduction + adduction (varus),
    knee_rotation + internal rotation (tibia on femur), ankle_angle + dorsiflexion, subtalar_angle + inversion,
    lumbar_extension + extension, lumbar_bending + bending to the right, lumbar_rotation + rotation to the left.

  Frames: world Z up; body "ground" is OpenSim's ground (Y up, X forward, Z right), so every pos/axis below is
  in OpenSim's convention. Keyframe "standing": upright, all angles 0, pelvis_ty 0.9875 m, all 12 spheres on the
  floor. View: see docs/models.md (mujoco.viewer).
-->
<mujoco model="gait3d">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 -9.80665" timestep="0.002"/>
  <size nuser_geom="6"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="4096"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>

  <default>
    <joint limited="true" damping="0" armature="0" stiffness="0"/>
    <geom contype="0" conaffinity="0" mass="0" rgba="0.85 0.72 0.6 1"/>
    <motor ctrlrange="-1 1" ctrllimited="true"/>
    <default class="bone">
      <geom type="capsule" rgba="0.85 0.72 0.6 1"/>
    </default>
    <default class="contact">
      <geom type="sphere" size="0.032" user="1e6 2.0 0.8 0.8 0.5 0.2" rgba="0.9 0.2 0.2 0.6"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.25 0.3 0.35"
             rgb2="0.35 0.4 0.45"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 5" dir="0.2 0.3 -1" diffuse="0.6 0.6 0.6"/>
    <!-- ground half-space: world XY plane = OpenSim ground y = 0, normal world +Z = ground +Y -->
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" rgba="1 1 1 1"/>

    <!-- OpenSim ground: +90 deg about world X (ground Y -> world Z, ground Z -> world -Y) -->
    <body name="ground" quat="0.7071067811865476 0.7071067811865476 0 0">
      <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>

      <body name="pelvis" pos="0 0 0">
        <inertial pos="-0.0707 0 0" mass="11.777" diaginertia="0.1028 0.0871 0.0579"/>
        <!-- ground_pelvis: translations along ground X, Y, Z (m), then body-fixed Z-X-Y rotations (rad) -->
        <joint name="pelvis_tx" type="slide" axis="1 0 0" range="-5 5"/>
        <joint name="pelvis_ty" type="slide" axis="0 1 0" range="-1 2"/>
        <joint name="pelvis_tz" type="slide" axis="0 0 1" range="-3 3"/>
        <joint name="pelvis_tilt" type="hinge" axis="0 0 1" range="-1.5707963267948966 1.5707963267948966"/>
        <joint name="pelvis_list" type="hinge" axis="1 0 0" range="-1.5707963267948966 1.5707963267948966"/>
        <joint name="pelvis_rotation" type="hinge" axis="0 1 0" range="-1.5707963267948966 1.5707963267948966"/>
        <camera name="track" mode="trackcom" pos="2.4 0.1 2.4" xyaxes="0.7071067811865476 0 -0.7071067811865476 0 1 0"/>
        <camera name="side" mode="trackcom" pos="0 0.1 3.2" xyaxes="1 0 0 0 1 0"/>
        <camera name="front" mode="trackcom" pos="3.2 0.1 0" xyaxes="0 0 -1 0 1 0"/>
        <geom name="pelvis_vis" type="ellipsoid" pos="-0.07 0.0 0" size="0.1 0.085 0.16"/>

        <!-- ===================== right leg ===================== -->
        <body name="femur_r" pos="-0.0707 -0.0661 0.0835">
          <inertial pos="0 -0.17 0" mass="9.3014" diaginertia="0.1339 0.0351 0.1412"/>
          <joint name="hip_flexion_r" type="hinge" axis="0 0 1" range="-2.0943951 2.0943951"/>
          <joint name="hip_adduction_r" type="hinge" axis="1 0 0" range="-2.0943951 2.0943951"/>
          <joint name="hip_rotation_r" type="hinge" axis="0 1 0" range="-2.0943951 2.0943951"/>
          <geom name="femur_r_vis" class="bone" fromto="0 0 0 -0.0045 -0.39582 0" size="0.06"/>

          <!-- knee centre fixed at gait2392's knee translation at knee_angle = 0 -->
          <body name="tibia_r" pos="-0.0045 -0.39582 0">
            <inertial pos="0 -0.1867 0" mass="3.7075" diaginertia="0.0504 0.0051 0.0511"/>
            <joint name="knee_angle_r" type="hinge" axis="0 0 1" range="-2.0943951 0.17453293"/>
            <joint name="knee_adduction_r" type="hinge" axis="1 0 0" range="-0.3490658503988659 0.3490658503988659"/>
            <joint name="knee_rotation_r" type="hinge" axis="0 1 0" range="-0.5235987755982988 0.5235987755982988"/>
            <geom name="tibia_r_vis" class="bone" fromto="0 0 0 0 -0.43 0" size="0.045"/>

            <body name="talus_r" pos="0 -0.43 0">
              <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
              <joint name="ankle_angle_r" type="hinge" axis="-0.10501355 -0.17402245 0.97912632"
                     range="-1.5707963267948966 1.5707963267948966"/>
              <geom name="talus_r_vis" type="sphere" size="0.03"/>

              <body name="calcn_r" pos="-0.04877 -0.04195 0.00792">
                <inertial pos="0.1 0.03 0" mass="1.25" diaginertia="0.0014 0.0039 0.0041"/>
                <joint name="subtalar_angle_r" type="hinge" axis="0.78717961 0.60474746 -0.12094949"
                       range="-1.5707963267948966 1.5707963267948966"/>
                <geom name="calcn_r_vis" type="ellipsoid" pos="0.085 -0.02 0.012" size="0.11 0.035 0.045"/>
                <geom name="contact_r_s1" class="contact" pos="0.00190115788407966 -0.021859 -0.00382630379623308"/>
                <geom name="contact_r_s2" class="contact" pos="0.148386399942063 -0.021859 -0.028713422052654"/>
                <geom name="contact_r_s3" class="contact" pos="0.133001170607051 -0.021859 0.0516362473449566"/>
                <geom name="contact_r_s5" class="contact" pos="0.0662346661991635 -0.021859 0.0263641606741698"/>

                <!-- mtp_r locked at 0: toes welded at gait2392's mtp location -->
                <body name="toes_r" pos="0.1788 -0.002 0.00108">
                  <inertial pos="0.0346 0.006 -0.0175" mass="0.2166" diaginertia="0.0001 0.0011 0.001"/>
                  <geom name="toes_r_vis" type="ellipsoid" pos="0.035 -0.02 0.01" size="0.045 0.022 0.05"/>
                  <geom name="contact_r_s4" class="contact" pos="0.06 -0.0214476 -0.0187603084619177"/>
                  <geom name="contact_r_s6" class="contact" pos="0.045 -0.0214476 0.0618569567549652"/>
                </body>
              </body>
            </body>
          </body>
        </body>

        <!-- ===================== left leg (mirror: z negated, axes mirrored as in gait2392) ===================== -->
        <body name="femur_l" pos="-0.0707 -0.0661 -0.0835">
          <inertial pos="0 -0.17 0" mass="9.3014" diaginertia="0.1339 0.0351 0.1412"/>
          <joint name="hip_flexion_l" type="hinge" axis="0 0 1" range="-2.0943951 2.0943951"/>
          <joint name="hip_adduction_l" type="hinge" axis="-1 0 0" range="-2.0943951 2.0943951"/>
          <joint name="hip_rotation_l" type="hinge" axis="0 -1 0" range="-2.0943951 2.0943951"/>
          <geom name="femur_l_vis" class="bone" fromto="0 0 0 -0.0045 -0.39582 0" size="0.06"/>

          <body name="tibia_l" pos="-0.0045 -0.39582 0">
            <inertial pos="0 -0.1867 0" mass="3.7075" diaginertia="0.0504 0.0051 0.0511"/>
            <joint name="knee_angle_l" type="hinge" axis="0 0 1" range="-2.0943951 0.17453293"/>
            <joint name="knee_adduction_l" type="hinge" axis="-1 0 0" range="-0.3490658503988659 0.3490658503988659"/>
            <joint name="knee_rotation_l" type="hinge" axis="0 -1 0" range="-0.5235987755982988 0.5235987755982988"/>
            <geom name="tibia_l_vis" class="bone" fromto="0 0 0 0 -0.43 0" size="0.045"/>

            <body name="talus_l" pos="0 -0.43 0">
              <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
              <joint name="ankle_angle_l" type="hinge" axis="0.10501355 0.17402245 0.97912632"
                     range="-1.5707963267948966 1.5707963267948966"/>
              <geom name="talus_l_vis" type="sphere" size="0.03"/>

              <body name="calcn_l" pos="-0.04877 -0.04195 -0.00792">
                <inertial pos="0.1 0.03 0" mass="1.25" diaginertia="0.0014 0.0039 0.0041"/>
                <joint name="subtalar_angle_l" type="hinge" axis="-0.78717961 -0.60474746 -0.12094949"
                       range="-1.5707963267948966 1.5707963267948966"/>
                <geom name="calcn_l_vis" type="ellipsoid" pos="0.085 -0.02 -0.012" size="0.11 0.035 0.045"/>
                <geom name="contact_l_s1" class="contact" pos="0.00190115788407966 -0.021859 0.00382630379623308"/>
                <geom name="contact_l_s2" class="contact" pos="0.148386399942063 -0.021859 0.028713422052654"/>
                <geom name="contact_l_s3" class="contact" pos="0.133001170607051 -0.021859 -0.0516362473449566"/>
                <geom name="contact_l_s5" class="contact" pos="0.0662346661991635 -0.021859 -0.0263641606741698"/>

                <body name="toes_l" pos="0.1788 -0.002 -0.00108">
                  <inertial pos="0.0346 0.006 0.0175" mass="0.2166" diaginertia="0.0001 0.0011 0.001"/>
                  <geom name="toes_l_vis" type="ellipsoid" pos="0.035 -0.02 -0.01" size="0.045 0.022 0.05"/>
                  <geom name="contact_l_s4" class="contact" pos="0.06 -0.0214476 0.0187603084619177"/>
                  <geom name="contact_l_s6" class="contact" pos="0.045 -0.0214476 -0.0618569567549652"/>
                </body>
              </body>
            </body>
          </body>
        </body>

        <!-- ===================== torso (HAT: head, arms, trunk) ===================== -->
        <body name="torso" pos="-0.1007 0.0815 0">
          <inertial pos="-0.03 0.32 0" mass="34.2366" diaginertia="1.4745 0.7555 1.4314"/>
          <joint name="lumbar_extension" type="hinge" axis="0 0 1" range="-1.5707963267948966 1.5707963267948966"/>
          <joint name="lumbar_bending" type="hinge" axis="1 0 0" range="-1.5707963267948966 1.5707963267948966"/>
          <joint name="lumbar_rotation" type="hinge" axis="0 1 0" range="-1.5707963267948966 1.5707963267948966"/>
          <geom name="trunk_vis" type="ellipsoid" pos="-0.02 0.22 0" size="0.11 0.21 0.17"/>
          <geom name="chest_vis" class="bone" fromto="-0.02 0.38 -0.15 -0.02 0.38 0.15" size="0.06"/>
          <geom name="neck_vis" class="bone" fromto="-0.02 0.4 0 0.0 0.52 0" size="0.045"/>
          <geom name="head_vis" type="sphere" pos="0.01 0.6 0" size="0.11"/>
          <!-- arms: welded at a neutral pose (hanging, elbows slightly flexed); visual only, mass is in the torso -->
          <geom name="humerus_r_vis" class="bone" fromto="-0.02 0.38 0.19 -0.04 0.1 0.2" size="0.04"/>
          <geom name="ulna_r_vis" class="bone" fromto="-0.04 0.1 0.2 0.02 -0.14 0.21" size="0.033"/>
          <geom name="hand_r_vis" class="bone" fromto="0.02 -0.14 0.21 0.035 -0.22 0.21" size="0.03"/>
          <geom name="humerus_l_vis" class="bone" fromto="-0.02 0.38 -0.19 -0.04 0.1 -0.2" size="0.04"/>
          <geom name="ulna_l_vis" class="bone" fromto="-0.04 0.1 -0.2 0.02 -0.14 -0.21" size="0.033"/>
          <geom name="hand_l_vis" class="bone" fromto="0.02 -0.14 -0.21 0.035 -0.22 -0.21" size="0.03"/>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- 19 ideal torque actuators: torque (N m) = excitation (-1..1) x gear (optimal force, method.md section 2) -->
  <actuator>
    <motor name="hip_flexion_r" joint="hip_flexion_r" gear="300"/>
    <motor name="hip_adduction_r" joint="hip_adduction_r" gear="200"/>
    <motor name="hip_rotation_r" joint="hip_rotation_r" gear="100"/>
    <motor name="knee_angle_r" joint="knee_angle_r" gear="300"/>
    <motor name="knee_adduction_r" joint="knee_adduction_r" gear="300"/>
    <motor name="knee_rotation_r" joint="knee_rotation_r" gear="300"/>
    <motor name="ankle_angle_r" joint="ankle_angle_r" gear="300"/>
    <motor name="subtalar_angle_r" joint="subtalar_angle_r" gear="100"/>
    <motor name="hip_flexion_l" joint="hip_flexion_l" gear="300"/>
    <motor name="hip_adduction_l" joint="hip_adduction_l" gear="200"/>
    <motor name="hip_rotation_l" joint="hip_rotation_l" gear="100"/>
    <motor name="knee_angle_l" joint="knee_angle_l" gear="300"/>
    <motor name="knee_adduction_l" joint="knee_adduction_l" gear="300"/>
    <motor name="knee_rotation_l" joint="knee_rotation_l" gear="300"/>
    <motor name="ankle_angle_l" joint="ankle_angle_l" gear="300"/>
    <motor name="subtalar_angle_l" joint="subtalar_angle_l" gear="100"/>
    <motor name="lumbar_extension" joint="lumbar_extension" gear="200"/>
    <motor name="lumbar_bending" joint="lumbar_bending" gear="200"/>
    <motor name="lumbar_rotation" joint="lumbar_rotation" gear="200"/>
  </actuator>

  <keyframe>
    <!-- qpos order: pelvis_tx ty tz tilt list rotation | right leg 8 | left leg 8 | lumbar 3 -->
    <key name="standing" qpos="0 0.9875 0 0 0 0  0 0 0 0 0 0 0 0  0 0 0 0 0 0 0 0  0 0 0"/>
  </keyframe>
</mujoco>
