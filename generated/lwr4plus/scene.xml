<mujoco model="lwr4plus_twin">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.001" impratio="10" integrator="implicitfast" cone="elliptic"/>

  <size nkey="1"/>

  <statistic extent="0.8" center="0.55 0 0.3"/>

  <visual>
    <global azimuth="135" elevation="-25" offwidth="1280" offheight="960"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.35 0.35 0.35"/>
  </visual>

  <asset>
    <texture type="skybox" colorspace="auto" name="sky" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.05 0.07 0.12" width="256" height="1536"/>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" mark="edge" rgb1="0.32 0.34 0.37" rgb2="0.26 0.28 0.31" markrgb="0.5 0.5 0.5" width="300" height="300"/>
    <material name="floor" texture="grid" texrepeat="8 8" texuniform="true"/>
    <material name="table" specular="0.2" shininess="0.2" rgba="0.72 0.62 0.48 1"/>
    <material name="object" rgba="0.15 0.35 0.85 1"/>
    <material name="link" specular="0.4" shininess="0.4" rgba="0.95 0.55 0.15 1"/>
  </asset>

  <worldbody>
    <geom name="table" size="0.3 0.4 0.02" pos="0.4 0 0.03" type="box" contype="0" conaffinity="2" friction="0.5" solimp="0.9 0.9" material="table"/>
    <geom name="floor" size="2 2 0.05" pos="0 0 -0.002" type="plane" contype="0" conaffinity="0" material="floor"/>
    <site name="ws" size="0.01" pos="0.55 0 0.05" group="2"/>
    <camera name="edge" quat="0.759755 0.6427 0.0636398 0.0752305" pos="0.8 -0.7 0.25"/>
    <light name="key" pos="-0.2 -0.8 2.55" dir="0.229658 0.321521 -0.91863" specular="0.2 0.2 0.2"/>
    <light name="fill" castshadow="false" pos="1.2 1 2.05" dir="-0.304061 -0.390935 -0.868744" diffuse="0.35 0.35 0.35" specular="0 0 0"/>
    <body name="lwr_base" gravcomp="1">
      <inertial pos="-0.0006385 5e-06 0.048229" quat="-0.00139477 0.736257 0.00050662 0.6767" mass="1.21032" diaginertia="0.00307319 0.0028072 0.00262241"/>
      <geom name="visual_lwr_link_1" size="0.03 0.051" pos="0 0 0.051" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
      <geom name="collision_lwr_link_1" size="0.03 0.051" pos="0 0 0.051" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
      <body name="lwr_link_1" pos="0 0 0.102" gravcomp="1">
        <inertial pos="-6e-08 0.023327 0.118146" quat="0.700959 0.0931114 -0.093099 0.700942" mass="2.3034" diaginertia="0.0162099 0.0156081 0.00354428"/>
        <joint name="a1" range="-2.96706 2.96706" actuatorfrcrange="-176 176"/>
        <geom name="visual_lwr_link_2" size="0.03 0.10425" pos="0 0 0.10425" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
        <geom name="collision_lwr_link_2" size="0.03 0.10425" pos="0 0 0.10425" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
        <body name="lwr_link_2" pos="0 0 0.2085" gravcomp="1">
          <inertial pos="1.3e-06 -0.032746 0.073656" quat="0.702978 0.0762834 -0.0762956 0.702981" mass="2.30344" diaginertia="0.014633 0.0142349 0.00374694"/>
          <joint name="a2" range="-2.0944 2.0944" actuatorfrcrange="-176 176" axis="0 -1 0"/>
          <geom name="visual_lwr_link_3" size="0.03 0.09575" pos="0 0 0.09575" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
          <geom name="collision_lwr_link_3" size="0.03 0.09575" pos="0 0 0.09575" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
          <body name="lwr_link_3" pos="0 0 0.1915" gravcomp="1">
            <inertial pos="-1.4e-06 -0.02333 0.11815" quat="0.700959 -0.0931139 0.0931037 0.700941" mass="2.30342" diaginertia="0.016211 0.0156098 0.00354381"/>
            <joint name="e1" range="-2.96706 2.96706" actuatorfrcrange="-100 100"/>
            <geom name="visual_lwr_link_4" size="0.03 0.10425" pos="0 0 0.10425" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
            <geom name="collision_lwr_link_4" size="0.03 0.10425" pos="0 0 0.10425" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
            <body name="lwr_link_4" pos="0 0 0.2085" gravcomp="1">
              <inertial pos="1e-07 0.032744 0.073659" quat="0.702959 -0.0762774 0.0762934 0.703001" mass="2.30344" diaginertia="0.0146325 0.0142337 0.00374733"/>
              <joint name="a3" range="-2.0944 2.0944" actuatorfrcrange="-100 100" axis="0 1 0"/>
              <geom name="visual_lwr_link_5" size="0.03 0.09575" pos="0 0 0.09575" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
              <geom name="collision_lwr_link_5" size="0.03 0.09575" pos="0 0 0.09575" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
              <body name="lwr_link_5" pos="0 0 0.1915" gravcomp="1">
                <inertial pos="-6e-07 0.020775 0.086205" quat="0.691032 0.150186 -0.150151 0.690922" mass="1.6006" diaginertia="0.00932789 0.0088081 0.00240441"/>
                <joint name="a4" range="-2.96706 2.96706" actuatorfrcrange="-100 100"/>
                <geom name="visual_lwr_link_6" size="0.03 0.09925" pos="0 0 0.09925" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                <geom name="collision_lwr_link_6" size="0.03 0.09925" pos="0 0 0.09925" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                <body name="lwr_link_6" pos="0 0 0.1985" gravcomp="1">
                  <inertial pos="0 -0.004518 -0.002953" quat="-0.0371572 0.70613 -0.0371572 0.70613" mass="1.49302" diaginertia="0.00323898 0.00299562 0.0029854"/>
                  <joint name="a5" range="-2.0944 2.0944" actuatorfrcrange="-38 38" axis="0 -1 0"/>
                  <geom name="visual_lwr_link_7" size="0.03 0.039" pos="0 0 0.039" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                  <geom name="collision_lwr_link_7" size="0.03 0.039" pos="0 0 0.039" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                  <body name="lwr_link_7" pos="0 0 0.078" gravcomp="1">
                    <inertial pos="0 0 -0.015815" quat="0.5 0.5 -0.5 0.5" mass="0.10869" diaginertia="7.008e-05 4.179e-05 4.179e-05"/>
                    <joint name="a6" range="-2.96706 2.96706" actuatorfrcrange="-38 38"/>
                    <body name="ft_plate" gravcomp="1">
                      <inertial pos="0 0 0.013" quat="0.5 0.5 -0.5 0.5" mass="0.194" diaginertia="9.625e-05 5.906e-05 5.906e-05"/>
                      <geom name="visual_ft_sensor" size="0.03 0.013" pos="0 0 0.013" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                      <geom name="collision_ft_sensor" size="0.03 0.013" pos="0 0 0.013" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                      <body name="ft_sensor" pos="0 0 0.026" gravcomp="1">
                        <inertial pos="0 0 0.0075" quat="0.5 0.5 -0.5 0.5" mass="0.099" diaginertia="2.5059e-05 1.4563e-05 1.4563e-05"/>
                        <geom name="visual_ft_sensor_tool" size="0.03 0.0075" pos="0 0 0.0075" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                        <geom name="collision_ft_sensor_tool" size="0.03 0.0075" pos="0 0 0.0075" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                        <body name="ft_sensor_tool" pos="0 0 0.015" gravcomp="1">
                          <inertial pos="0.002 -0.0025 0.0888" mass="0.818" diaginertia="0.0028903 0.0026449 0.001118"/>
                          <geom name="visual_contact_point" size="0.03 0.0645" pos="0 0 0.0645" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" group="1" material="link"/>
                          <geom name="collision_contact_point" size="0.03 0.047" pos="0 0 0.047" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                          <site name="ft_site" group="2"/>
                          <body name="contact_point" pos="0 0 0.129" quat="0 0 1 0" gravcomp="1">
                            <geom name="hand_pad" size="0.025 0.025 0.0025" pos="0 0 0.0025" type="box" contype="0" conaffinity="0" rgba="0.2 0.8 0.2 1"/>
                            <geom name="hand_pad_0" size="0.004" pos="0.021 0.021 0.004" contype="0" conaffinity="0" rgba="0.1 0.5 0.1 1"/>
                            <geom name="hand_pad_1" size="0.004" pos="-0.021 0.021 0.004" contype="0" conaffinity="0" rgba="0.1 0.5 0.1 1"/>
                            <geom name="hand_pad_2" size="0.004" pos="-0.021 -0.021 0.004" contype="0" conaffinity="0" rgba="0.1 0.5 0.1 1"/>
                            <geom name="hand_pad_3" size="0.004" pos="0.021 -0.021 0.004" contype="0" conaffinity="0" rgba="0.1 0.5 0.1 1"/>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="object" pos="0.55 0 0.0515">
      <inertial pos="0 0 0" mass="0.1" diaginertia="8.34083e-05 0.000187575 0.000270833"/>
      <joint name="object_x" type="slide" solimpfriction="0.999 0.999" frictionloss="0.2943" axis="1 0 0"/>
      <joint name="object_y" type="slide" solimpfriction="0.999 0.999" frictionloss="0.2943" axis="0 1 0"/>
      <joint name="object_yaw" solimpfriction="0.999 0.999" frictionloss="0.0132639"/>
      <geom name="object" size="0.075 0.05 0.0015" type="box" contype="0" conaffinity="0" material="object"/>
    </body>
  </worldbody>

  <contact>
    <pair geom1="hand_pad_0" geom2="object" name="hand_pad_0-object" friction="1 1 0 0 0" solimp="0.9 0.9"/>
    <pair geom1="hand_pad_1" geom2="object" name="hand_pad_1-object" friction="1 1 0 0 0" solimp="0.9 0.9"/>
    <pair geom1="hand_pad_2" geom2="object" name="hand_pad_2-object" friction="1 1 0 0 0" solimp="0.9 0.9"/>
    <pair geom1="hand_pad_3" geom2="object" name="hand_pad_3-object" friction="1 1 0 0 0" solimp="0.9 0.9"/>
    <pair geom1="table" geom2="hand_pad_0" name="hand_pad_0-table" friction="1 1 0 0 0" solimp="0.9 0.9"/>
    <pair geom1="table" geom2="hand_pad_1" name="hand_pad_1-table" friction="1 1 0 0 0" solimp="0.9 0.9"/>
    <pair geom1="table" geom2="hand_pad_2" name="hand_pad_2-table" friction="1 1 0 0 0" solimp="0.9 0.9"/>
    <pair geom1="table" geom2="hand_pad_3" name="hand_pad_3-table" friction="1 1 0 0 0" solimp="0.9 0.9"/>
  </contact>

  <actuator>
    <general name="a1" joint="a1" ctrlrange="-176 176" ctrllimited="true"/>
    <general name="a2" joint="a2" ctrlrange="-176 176" ctrllimited="true"/>
    <general name="e1" joint="e1" ctrlrange="-100 100" ctrllimited="true"/>
    <general name="a3" joint="a3" ctrlrange="-100 100" ctrllimited="true"/>
    <general name="a4" joint="a4" ctrlrange="-100 100" ctrllimited="true"/>
    <general name="a5" joint="a5" ctrlrange="-38 38" ctrllimited="true"/>
    <general name="a6" joint="a6" ctrlrange="-38 38" ctrllimited="true"/>
  </actuator>

  <sensor>
    <force site="ft_site" name="ft_force"/>
    <torque site="ft_site" name="ft_torque"/>
  </sensor>

  <custom>
    <numeric name="object_table_friction" size="2" data="0.3 0.0450694"/>
  </custom>

  <keyframe>
    <key name="home" qpos="0 -0.8 0 1.6 0 -0.74 0 0 0 0"/>
  </keyframe>
</mujoco>
