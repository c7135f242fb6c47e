<mujoco model="leglab_leg scene">
  <include file="leg.xml"/>

  <statistic center="0 0 0.2" extent="0.6"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <!-- offwidth/offheight: room for 1280x720 offscreen renders (mujoco.Renderer). -->
    <global azimuth="90" elevation="-10" offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
      reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 -1 1.5" dir="0 1 -1" directional="true"/>
    <!-- Looking along +y at the x-z plane of the leg (x right, z up), the leg filling the view. -->
    <camera name="side" pos="0.02 -0.95 0.2" xyaxes="1 0 0 0 0 1" fovy="35"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" contype="0"
      conaffinity="1" condim="3" friction="0.6 0 0" solref="0.0005 1"
      solimp="0.9999 0.9999 0.001 0.5 2"/>
    <!-- Where the toe stands: the toe sphere's centre, one radius above the floor. -->
    <site name="ground" pos="0 0 0.0002" size="0.004" rgba="1 0 0 1"/>
  </worldbody>

  <equality>
    <!-- ground = "pinned": the toe's slides held at 0; removed for ground = "contact". -->
    <joint name="pin_x" joint1="toe_x"/>
    <joint name="pin_z" joint1="toe_z"/>
  </equality>

  <keyframe>
    <!-- phi1 = 37 deg, phi2 = 18.6 deg, phi3 = phi1 (phi = 0), toe on "ground". ctrl: the servo
         targets phi1, phi2 [rad] and the default plan's k(0) [N/m], so the leg stands from it. -->
    <key name="stance" qpos="0 0 0.6457718 0.9704031 0.9704031 0.6457718 0.3246312 0.9704031"
      ctrl="0.6457718 0.3246312 27767.54"/>
  </keyframe>
</mujoco>
