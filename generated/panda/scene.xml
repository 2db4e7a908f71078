<mujoco model="panda_twin">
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
    <body name="panda_link0" gravcomp="1">
      <inertial pos="-0.041018 -0.00014 0.049974" quat="0.00630474 0.751245 0.00741775 0.659952" mass="0.629769" diaginertia="0.00430465 0.00387984 0.00313051"/>
      <geom name="visual_panda_link1" size="0.03 0.1665" pos="0 0 0.1665" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
      <geom name="collision_panda_link1" size="0.03 0.1665" pos="0 0 0.1665" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
      <body name="panda_link1" pos="0 0 0.333" gravcomp="1">
        <inertial pos="0.003875 0.002081 -0.04762" quat="0.711549 0.00634354 -0.0131122 0.702485" mass="4.97068" diaginertia="0.707137 0.703435 0.00852456"/>
        <joint name="panda_joint1" range="-2.8973 2.8973" actuatorfrcrange="-87 87" damping="0.003"/>
        <body name="panda_link2" quat="0.707107 -0.707107 0 0" gravcomp="1">
          <inertial pos="-0.003141 -0.02872 0.003495" quat="-0.168175 0.828366 -0.122878 0.520027" mass="0.646926" diaginertia="0.0310326 0.0283001 0.00273425"/>
          <joint name="panda_joint2" range="-1.7628 1.7628" actuatorfrcrange="-87 87" damping="0.003"/>
          <geom name="visual_panda_link3" size="0.03 0.158" pos="0 -0.158 0" quat="0.707107 -0.707107 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
          <geom name="collision_panda_link3" size="0.03 0.158" pos="0 -0.158 0" quat="0.707107 -0.707107 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
          <body name="panda_link3" pos="0 -0.316 0" quat="0.707107 0.707107 0 0" gravcomp="1">
            <inertial pos="0.027518 0.039252 -0.066502" quat="0.662769 -0.00678333 0.252053 0.705096" mass="3.2286" diaginertia="0.0415014 0.0414793 0.00124635"/>
            <joint name="panda_joint3" range="-2.8973 2.8973" actuatorfrcrange="-87 87" damping="0.003"/>
            <geom name="visual_panda_link4" size="0.03 0.04125" pos="0.04125 0 0" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
            <geom name="collision_panda_link4" size="0.03 0.04125" pos="0.04125 0 0" quat="0.707107 0 -0.707107 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
            <body name="panda_link4" pos="0.0825 0 0" quat="0.707107 0.707107 0 0" gravcomp="1">
              <inertial pos="-0.05317 0.104419 0.027454" quat="0.65058 0.529822 -0.0962034 0.535518" mass="3.5879" diaginertia="0.0349596 0.0281483 0.0106201"/>
              <joint name="panda_joint4" range="-3.0718 -0.0698" actuatorfrcrange="-87 87" damping="0.003"/>
              <geom name="visual_panda_link5" size="0.03 0.196381" pos="-0.04125 0.192 0" quat="0.707107 0.691332 0.148528 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
              <geom name="collision_panda_link5" size="0.03 0.196381" pos="-0.04125 0.192 0" quat="0.707107 0.691332 0.148528 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
              <body name="panda_link5" pos="-0.0825 0.384 0" quat="0.707107 -0.707107 0 0" gravcomp="1">
                <inertial pos="-0.011953 0.041065 -0.038437" quat="0.987313 -0.0121953 0.0719187 -0.141037" mass="1.22595" diaginertia="0.0367625 0.0288531 0.00803437"/>
                <joint name="panda_joint5" range="-2.8973 2.8973" actuatorfrcrange="-12 12" damping="0.003"/>
                <body name="panda_link6" quat="0.707107 0.707107 0 0" gravcomp="1">
                  <inertial pos="0.060149 -0.014117 -0.010517" quat="0.101075 0.59332 0.0287227 0.798079" mass="1.66656" diaginertia="0.00584276 0.00431037 0.00159787"/>
                  <joint name="panda_joint6" range="-0.0175 3.7525" actuatorfrcrange="-12 12" damping="0.003"/>
                  <geom name="visual_panda_link7" size="0.03 0.044" pos="0.044 0 0" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                  <geom name="collision_panda_link7" size="0.03 0.044" pos="0.044 0 0" quat="0.707107 0 -0.707107 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                  <body name="panda_link7" pos="0.088 0 0" quat="0.707107 0.707107 0 0" gravcomp="1">
                    <inertial pos="0.010517 -0.004252 0.061597" quat="0.992939 -0.0762041 0.0733595 -0.0537067" mass="0.735522" diaginertia="0.0127345 0.0101055 0.00451803"/>
                    <joint name="panda_joint7" range="-2.8973 2.8973" actuatorfrcrange="-12 12" damping="0.003"/>
                    <geom name="visual_panda_link8" size="0.03 0.0535" pos="0 0 0.0535" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                    <geom name="collision_panda_link8" size="0.03 0.0535" pos="0 0 0.0535" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                    <body name="panda_link8" pos="0 0 0.107" gravcomp="1">
                      <body name="ft_sensor_body" gravcomp="1">
                        <inertial pos="0 0 0.00785" quat="0.5 0.5 -0.5 0.5" mass="0.092" diaginertia="2.32875e-05 1.35335e-05 1.35335e-05"/>
                        <geom name="visual_ft_sensor" size="0.03 0.00785" pos="0 0 0.00785" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                        <geom name="collision_ft_sensor" size="0.03 0.00785" pos="0 0 0.00785" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                        <body name="ft_sensor" pos="0 0 0.0157" gravcomp="1">
                          <site name="ft_site" group="2"/>
                          <body name="panda_hand" quat="0.92388 0 0 -0.382683" gravcomp="1">
                            <inertial pos="-0.01 0 0.03" quat="0.5 0.5 0.5 0.5" mass="0.73" diaginertia="0.0025 0.0017 0.001"/>
                            <geom name="visual_panda_hand_tcp" size="0.03 0.0517" pos="0 0 0.0517" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" group="1" material="link"/>
                            <geom name="collision_panda_hand_tcp" size="0.03 0.0342" pos="0 0 0.0342" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                            <geom name="visual_panda_leftfinger" size="0.03 0.0292" pos="0 0 0.0292" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" group="1" material="link"/>
                            <geom name="collision_panda_leftfinger" size="0.03 0.0292" pos="0 0 0.0292" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                            <geom name="visual_panda_rightfinger" size="0.03 0.0292" pos="0 0 0.0292" quat="0 1 0 0" type="cylinder" contype="0" conaffinity="0" group="1" material="link"/>
                            <geom name="collision_panda_rightfinger" size="0.03 0.0292" pos="0 0 0.0292" quat="0 1 0 0" type="capsule" contype="2" conaffinity="0" group="3" friction="0.5" solimp="0.9 0.9" rgba="0.9 0.2 0.2 0.3"/>
                            <body name="panda_hand_tcp" pos="0 0 0.1034" gravcomp="1">
                              <body name="contact_point" quat="0 1 0 0" gravcomp="1">
                                <geom name="hand_pad" size="0.025 0.025 0.0025" pos="0 0 0.0025" type="box" contype="0" conaffinity="0" rgba="0.2 0.8 0.2 1"/>
                                <geom name="hand_pad_0" size="0.004" pos="0.021 0.021 0.004" contype="0" conaffinity="0" rgba="0.1 0.5 0.1 1"/>
                                <geom name="hand_pad_1" size="0.004" pos="-0.021 0.021 0.004" contype="0" conaffinity="0" rgba="0.1 0.5 0.1 1"/>
                                <geom name="hand_pad_2" size="0.004" pos="-0.021 -0.021 0.004" contype="0" conaffinity="0" rgba="0.1 0.5 0.1 1"/>
                                <geom name="hand_pad_3" size="0.004" pos="0.021 -0.021 0.004" contype="0" conaffinity="0" rgba="0.1 0.5 0.1 1"/>
                              </body>
                            </body>
                            <body name="panda_leftfinger" pos="0 0 0.0584" gravcomp="1">
                              <inertial pos="0 0 0" mass="0.015" diaginertia="2.375e-06 2.375e-06 7.5e-07"/>
                            </body>
                            <body name="panda_rightfinger" pos="0 0 0.0584" gravcomp="1">
                              <inertial pos="0 0 0" mass="0.015" diaginertia="2.375e-06 2.375e-06 7.5e-07"/>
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
    <general name="panda_joint1" joint="panda_joint1" ctrlrange="-87 87" ctrllimited="true"/>
    <general name="panda_joint2" joint="panda_joint2" ctrlrange="-87 87" ctrllimited="true"/>
    <general name="panda_joint3" joint="panda_joint3" ctrlrange="-87 87" ctrllimited="true"/>
    <general name="panda_joint4" joint="panda_joint4" ctrlrange="-87 87" ctrllimited="true"/>
    <general name="panda_joint5" joint="panda_joint5" ctrlrange="-12 12" ctrllimited="true"/>
    <general name="panda_joint6" joint="panda_joint6" ctrlrange="-12 12" ctrllimited="true"/>
    <general name="panda_joint7" joint="panda_joint7" ctrlrange="-12 12" ctrllimited="true"/>
  </actuator>

  <sensor>
    <force site="ft_site" name="ft_force"/>
    <torque site="ft_site" name="ft_torque"/>
  </sensor>

  <custom>
    <numeric name="object_table_friction" size="2" data="0.3 0.0450694"/>
  </custom>

  <keyframe>
    <key name="home" qpos="0 0.1165 0 -2.3934 0 2.5099 0.7854 0 0 0"/>
  </keyframe>
</mujoco>
