<!--
  leglab leg: foot, shank, thigh, rack (point mass m at the hip, held level), the parallelogram
  four-bar of motor 2 (crank + coupler) and the tunable ankle spring, in the x-z plane.

  The kinematic tree is rooted at the toe (slides toe_x, toe_z and the pivot hinge "toe"), not
  at the rack: MuJoCo's constraints leave out J' qvel, and only at the root is the toe's J'
  zero, so only there can a contact hold a fast-pivoting toe (models/README.md, "Topology").
  The rack is the leaf at the hip, kept from rotating by the tendon equality "level".

  Every number here is the default parameter set (Table I and leglab/defaults.py); the model
  used by validate/ is this file edited through MjSpec from a Params set
  (validate/mjmodel.py), so a number changed with `--set` reaches the compiled model.
  Bodies are defined in the straight pose (all segments vertical, every qpos = 0), where the
  parallelogram is singular: start from the keyframe "stance" instead.
  Joint angles vs the paper's elevation angles q = (phi1, phi2, phi3):
    toe = phi3, ankle = phi2 + phi3, knee = phi1 + phi2, hip = phi1, crank = phi2,
    coupler = phi1 + phi2; the rack's angle -toe + ankle - knee + hip is then 0.
-->
<mujoco model="leglab_leg">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="2.5e-4" integrator="Euler" cone="elliptic"/>

  <!-- One colour per segment (matplotlib's "tab" palette, as in validate/'s figures). -->
  <asset>
    <material name="thigh" rgba="0.122 0.467 0.706 1"/>
    <material name="shank" rgba="1 0.498 0.055 1"/>
    <material name="foot" rgba="0.36 0.38 0.08 1"/>  <!-- olive: lit, it renders about #82891a -->
    <material name="rack" rgba="0.5 0.5 0.5 0.6"/>
    <material name="fourbar" rgba="0.580 0.404 0.741 1"/>
    <material name="toe" rgba="0.839 0.153 0.157 1"/>
    <material name="spring" rgba="0.173 0.627 0.173 1"/>
  </asset>

  <default>
    <default class="leg">
      <joint type="hinge" axis="0 1 0"/>
      <geom type="capsule" size="0.008" contype="0" conaffinity="0" density="0" group="2"/>
      <site size="0.004" group="3" rgba="1 0.5 0 1"/>
      <default class="fourbar">
        <joint armature="1e-4"/>
        <geom size="0.003" material="fourbar"/>
      </default>
      <default class="toe">
        <geom type="sphere" size="0.0002" contype="0" conaffinity="0" condim="3"
          friction="0.6 0 0" solref="0.0005 1" solimp="0.9999 0.9999 0.001 0.5 2"
          group="0" material="toe"/>
      </default>
      <default class="spring">
        <site size="0.003" group="3" material="spring"/>
      </default>
    </default>
    <equality solref="0.0005 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
  </default>

  <worldbody>
    <!-- The foot's frame is the toe (the toe sphere's centre, one radius above the floor). -->
    <body name="foot" pos="0 0 0.0002" childclass="leg">
      <joint name="toe_x" type="slide" axis="1 0 0"/>
      <joint name="toe_z" type="slide" axis="0 0 1"/>
      <joint name="toe" axis="0 -1 0"/>
      <inertial pos="0 0 0.072" mass="0.078" diaginertia="7.441950e-5 7.441950e-5 7.441950e-5"/>
      <geom name="foot" fromto="0 0 0 0 0 0.13461" material="foot"/>
      <geom name="toe" class="toe"/>
      <site name="toe"/>
      <!-- The toe drawn where a viewer can see it (the contact sphere is 0.2 mm): a site, so no
           mass, no contact, and the physics is that of the model without it; larger than the foot capsule
           (radius 8 mm) so that it shows. Group 1 is shown by default. -->
      <site name="toe_marker" type="sphere" size="0.011" group="1" rgba="0.839 0.153 0.157 1"/>
      <site name="H" class="spring" pos="0 0 0.13461"/>
      <body name="shank" pos="0 0 0.107">
        <joint name="ankle"/>
        <inertial pos="0 0 0.08" mass="0.4" diaginertia="9.633333e-4 9.633333e-4 9.633333e-4"/>
        <geom name="shank" fromto="0 0 0 0 0 0.17" material="shank"/>
        <site name="ankle"/>
        <site name="D" pos="0 0 0.2"/>
        <body name="thigh" pos="0 0 0.17">
          <joint name="knee" axis="0 -1 0"/>
          <inertial pos="0 0 0.105" mass="0.165" diaginertia="2.890938e-4 2.890938e-4 2.890938e-4"/>
          <geom name="thigh" fromto="0 0 0 0 0 0.145" material="thigh"/>
          <site name="knee"/>
          <site name="T" class="spring" pos="0 0 0.02761"/>
          <body name="rack" pos="0 0 0.145">
            <joint name="hip"/>
            <!-- The rack never rotates ("level"), so its rotational inertia does no work. -->
            <inertial pos="0 0 0" mass="2.2" diaginertia="1e-3 1e-3 1e-3"/>
            <geom name="rack" type="box" size="0.04 0.02 0.02" material="rack"/>
            <site name="hip"/>
            <!-- Motor 2's parallelogram: crank (hip to C0) parallel to the shank's knee-to-D,
                 coupler (C0 to C) parallel to the thigh, closed by the connect "loop" at C = D. -->
            <body name="crank" childclass="fourbar">
              <joint name="crank"/>
              <inertial pos="0 0 0.015" mass="1e-3" diaginertia="7.5e-8 7.5e-8 7.5e-8"/>
              <geom name="crank" fromto="0 0 0 0 0 0.03"/>
              <body name="coupler" pos="0 0 0.03">
                <joint name="coupler" axis="0 -1 0"/>
                <inertial pos="0 0 -0.0725" mass="1e-3" diaginertia="1.752083e-6 1.752083e-6 1.752083e-6"/>
                <geom name="coupler" fromto="0 0 0 0 0 -0.145"/>
                <site name="C" pos="0 0 -0.145"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- The rack's absolute angle [rad]; held at 0 by the equality "level". -->
    <fixed name="rack_angle">
      <joint joint="toe" coef="-1"/>
      <joint joint="ankle" coef="1"/>
      <joint joint="knee" coef="-1"/>
      <joint joint="hip" coef="1"/>
    </fixed>
    <!-- phi = phi3 - phi1 = ankle - knee [rad]: the torsional spring's coordinate. -->
    <fixed name="deflection">
      <joint joint="ankle" coef="1"/>
      <joint joint="knee" coef="-1"/>
    </fixed>
    <!-- phi2 = knee - hip [rad]: motor 2's coordinate when the four-bar is left out. -->
    <fixed name="phi2">
      <joint joint="knee" coef="1"/>
      <joint joint="hip" coef="-1"/>
    </fixed>
    <!-- |T - H| [m]: the linear spring, rest length l2. -->
    <spatial name="linear_spring" width="0.002" material="spring">
      <site site="T"/>
      <site site="H"/>
    </spatial>
  </tendon>

  <equality>
    <tendon name="level" tendon1="rack_angle"/>
    <connect name="loop" site1="C" site2="D"/>
  </equality>

  <actuator>
    <!-- ctrl = phi_ref + (kv dphi_ref + tau_ff) / kp [rad]: force kp (phi_ref - phi) + kv (dphi_ref - dphi) + tau_ff. -->
    <position name="motor1" joint="hip" kp="2e4" kv="20"/>
    <position name="motor2" joint="crank" kp="2e4" kv="20"/>
    <!-- ctrl = k [N/m]; force = -l30^2 phi k (torsional), or (l2 - |T - H|) k (linear). -->
    <general name="spring" tendon="deflection" gaintype="affine" gainprm="0 -7.623121e-4 0"/>
  </actuator>
</mujoco>
