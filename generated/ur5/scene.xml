<mujoco model="ur5_twin">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.001" impratio="10" integrator="implicitfast" cone="elliptic"/>

  <size nkey="1"/>

  <statistic extent="0.8" center="0.5 0 0.25"/>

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
    <geom name="table" size="0.3 0.4 0.02" pos="0.35 0 -0.02" type="box" contype="0" conaffinity="2" friction="0.5" solimp="0.9 0.9" material="table"/>
    <geom name="floor" size="2 2 0.05" pos="0 0 -0.042" type="plane" contype="0" conaffinity="0" material="floor"/>
    <site name="ws" size="0.01" pos="0.5 0 0" group="2"/>
    <camera name="edge" quat="0.759755 0.6427 0.0636398 0.0752305" pos="0.75 -0.7 0.2"/>
    <light name="key" pos="-0.25 -0.8 2.5" dir="0.229658 0.321521 -0.91863" specular="0.2 0.2 0.2"/>
    <light name="fill" castshadow="false" pos="1.15 1 2" dir="-0.304061 -0.390935 -0.868744" diffuse="0.35 0.35 0.35" specular="0 0 0"/>
    <body name="base_link">
      <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="4" diaginertia="0.0072 0.00443333 0.00443333"/>
      <geom name="visual_shoulder_link" size="0.03 0.0445795" pos="0 0 0.0445795" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
      <geom name="collision_shoulder_link" size="0.03 0.0445795" pos="0 0 0.0445795" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
      <body name="shoulder_link" pos="0 0 0.089159">
        <inertial pos="0 0 0" mass="3.7" diaginertia="0.0102675 0.0102675 0.00666"/>
        <joint name="shoulder_pan_joint" range="-6.28319 6.28319" actuatorfrcrange="-150 150"/>
        <geom name="visual_upper_arm_link" size="0.03 0.067925" pos="0 0.067925 0" quat="0.707107 0.707107 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
        <geom name="collision_upper_arm_link" size="0.03 0.067925" pos="0 0.067925 0" quat="0.707107 0.707107 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
        <body name="upper_arm_link" pos="0 0.13585 0" quat="0.707107 0 0.707107 0">
          <inertial pos="0 0 0.28" mass="8.393" diaginertia="0.226891 0.226891 0.0151074"/>
          <joint name="shoulder_lift_joint" range="-6.28319 6.28319" actuatorfrcrange="-150 150" axis="0 1 0"/>
          <geom name="visual_forearm_link" size="0.03 0.220767" pos="0 -0.05985 0.2125" quat="0.136837 -0.990594 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
          <geom name="collision_forearm_link" size="0.03 0.220767" pos="0 -0.05985 0.2125" quat="0.136837 -0.990594 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
          <body name="forearm_link" pos="0 -0.1197 0.425">
            <inertial pos="0 0 0.25" mass="2.275" diaginertia="0.0494433 0.0494433 0.004095"/>
            <joint name="elbow_joint" range="-3.14159 3.14159" actuatorfrcrange="-150 150" axis="0 1 0"/>
            <geom name="visual_wrist_1_link" size="0.03 0.196125" pos="0 0 0.196125" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
            <geom name="collision_wrist_1_link" size="0.03 0.196125" pos="0 0 0.196125" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
            <body name="wrist_1_link" pos="0 0 0.39225" quat="0.707107 0 0.707107 0">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1.219" diaginertia="0.21942 0.111173 0.111173"/>
              <joint name="wrist_1_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28" axis="0 1 0"/>
              <geom name="visual_wrist_2_link" size="0.03 0.0465" pos="0 0.0465 0" quat="0.707107 0.707107 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
              <geom name="collision_wrist_2_link" size="0.03 0.0465" pos="0 0.0465 0" quat="0.707107 0.707107 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
              <body name="wrist_2_link" pos="0 0.093 0">
                <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1.219" diaginertia="0.21942 0.111173 0.111173"/>
                <joint name="wrist_2_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28"/>
                <geom name="visual_wrist_3_link" size="0.03 0.047325" pos="0 0 0.047325" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                <geom name="collision_wrist_3_link" size="0.03 0.047325" pos="0 0 0.047325" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                <body name="wrist_3_link" pos="0 0 0.09465">
                  <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.1879" diaginertia="0.033822 0.0171365 0.0171365"/>
                  <joint name="wrist_3_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28" axis="0 1 0"/>
                  <geom name="visual_ee_link" size="0.03 0.04115" pos="0 0.04115 0" quat="0.707107 0.707107 0 0" type="cylinder" contype="0" conaffinity="0" group="1" material="link"/>
                  <geom name="collision_ee_link" size="0.03 0.04115" pos="0 0.04115 0" quat="0.707107 0.707107 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                  <geom name="visual_tool0" size="0.03 0.04115" pos="0 0.04115 0" quat="0.707107 0.707107 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                  <geom name="collision_tool0" size="0.03 0.04115" pos="0 0.04115 0" quat="0.707107 0.707107 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                  <body name="ee_link" pos="0 0.0823 0" quat="0.707107 0 0 0.707107"/>
                  <body name="tool0" pos="0 0.0823 0" quat="0.707107 -0.707107 0 0">
                    <body name="ft_sensor_body">
                      <inertial pos="0 0 0.00785" quat="0.5 0.5 -0.5 0.5" mass="0.092" diaginertia="2.32875e-05 1.35335e-05 1.35335e-05"/>
                      <geom name="visual_ft_sensor" size="0.03 0.00785" pos="0 0 0.00785" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                      <geom name="collision_ft_sensor" size="0.03 0.00785" pos="0 0 0.00785" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                      <body name="ft_sensor" pos="0 0 0.0157">
                        <geom name="visual_contact_point" size="0.03 0.05" pos="0 0 0.05" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" group="1" material="link"/>
                        <geom name="collision_contact_point" size="0.03 0.0325" pos="0 0 0.0325" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                        <site name="ft_site" group="2"/>
                        <body name="ft_sensor_tool">
                          <inertial pos="0 0 0.05" mass="0.25" diaginertia="0.000233333 0.000233333 5e-05"/>
                        </body>
                        <body name="contact_point" pos="0 0 0.1" quat="0 1 0 0">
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
      <body name="base" quat="0 0 0 -1"/>
    </body>
    <body name="object" pos="0.5 0 0.0015">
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
    <general name="shoulder_pan_joint" joint="shoulder_pan_joint" ctrlrange="-150 150" ctrllimited="true"/>
    <general name="shoulder_lift_joint" joint="shoulder_lift_joint" ctrlrange="-150 150" ctrllimited="true"/>
    <general name="elbow_joint" joint="elbow_joint" ctrlrange="-150 150" ctrllimited="true"/>
    <general name="wrist_1_joint" joint="wrist_1_joint" ctrlrange="-28 28" ctrllimited="true"/>
    <general name="wrist_2_joint" joint="wrist_2_joint" ctrlrange="-28 28" ctrllimited="true"/>
    <general name="wrist_3_joint" joint="wrist_3_joint" ctrlrange="-28 28" ctrllimited="true"/>
  </actuator>

  <sensor>
    <force site="ft_site" name="ft_force"/>
    <torque site="ft_site" name="ft_torque"/>
  </sensor>

  <custom>
    <numeric name="object_table_friction" size="2" data="0.3 0.0450694"/>
  </custom>

  <keyframe>
    <key name="home" qpos="-0.2201 -1.4831 1.916 -2.0036 -1.5708 -1.7909 0 0 0"/>
  </keyframe>
</mujoco>
