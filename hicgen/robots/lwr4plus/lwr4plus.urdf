<?xml version="1.0"?>
<!--
  KUKA LWR4+ with an ATI Mini45 wrist F/T sensor, its mounting plate and a hand.
  Written for hicgen from public numbers (their sources: docs/robots.md):
    kinematics and inertial set: kuka-isir/rtt_lwr (commit fb98c7e) frames, CAD export;
    limits: KUKA manual values;  sensor, plate, hand: the Pisa setup.
  q = 0 is the arm straight up, every link frame parallel to the base.
  Inertias are about the CoM, in the link frame (kg, m, kg m^2).
  Joint friction and damping are zero: the controller inverts the dynamics.
  Frames used by the controller:
    lwr_base       base frame b (root, fixed to the world)
    ft_sensor_tool sensor frame S: the sensor's tool face, 0.041 m from the flange
    contact_point  end-effector/contact frame E: 0.170 m from the flange, rotated by pi about y
                   (z_E = -z_flange, x_E = -x_flange), so that with the arm reaching along +x_b,
                   the tool pointing down and A6 = 0, ws_R_E = I (Euler ZYX angles 0).
  The plate, sensor and hand inertias are simple solids (disc, disc, box) with the reference's
  mass and CoM.
-->
<robot name="lwr4plus">
  <link name="lwr_base">
    <inertial>
      <origin xyz="-0.0006385 0.000005 0.048229" rpy="0 0 0"/>
      <mass value="1.21032"/>
      <inertia ixx="2.6256e-3" iyy="2.8072e-3" izz="3.0700e-3" ixy="-5.3e-7" ixz="3.78e-5" iyz="-2.6e-7"/>
    </inertial>
  </link>

  <joint name="a1" type="revolute">
    <parent link="lwr_base"/>
    <child link="lwr_link_1"/>
    <origin xyz="0 0 0.102" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839036" upper="2.96705972839036" velocity="1.91986217719376" effort="176"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="lwr_link_1">
    <inertial>
      <origin xyz="-6e-8 0.023327 0.118146" rpy="0 0 0"/>
      <mass value="2.30340"/>
      <inertia ixx="1.56081e-2" iyy="1.53468e-2" izz="4.4074e-3" ixy="6e-8" ixz="-1.6e-7" iyz="3.1917e-3"/>
    </inertial>
  </link>

  <joint name="a2" type="revolute">
    <parent link="lwr_link_1"/>
    <child link="lwr_link_2"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.09439510239320" upper="2.09439510239320" velocity="1.91986217719376" effort="176"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="lwr_link_2">
    <inertial>
      <origin xyz="1.3e-6 -0.032746 0.073656" rpy="0 0 0"/>
      <mass value="2.30344"/>
      <inertia ixx="1.42349e-2" iyy="1.41320e-2" izz="4.2479e-3" ixy="-4e-8" ixz="1.7e-7" iyz="2.2809e-3"/>
    </inertial>
  </link>

  <joint name="e1" type="revolute">
    <parent link="lwr_link_2"/>
    <child link="lwr_link_3"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839036" upper="2.96705972839036" velocity="2.23402144255274" effort="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="lwr_link_3">
    <inertial>
      <origin xyz="-1.4e-6 -0.023330 0.118150" rpy="0 0 0"/>
      <mass value="2.30342"/>
      <inertia ixx="1.56098e-2" iyy="1.53477e-2" izz="4.4071e-3" ixy="5e-8" ixz="1.2e-7" iyz="-3.1922e-3"/>
    </inertial>
  </link>

  <joint name="a3" type="revolute">
    <parent link="lwr_link_3"/>
    <child link="lwr_link_4"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.09439510239320" upper="2.09439510239320" velocity="2.23402144255274" effort="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="lwr_link_4">
    <inertial>
      <origin xyz="1e-7 0.032744 0.073659" rpy="0 0 0"/>
      <mass value="2.30344"/>
      <inertia ixx="1.42337e-2" iyy="1.41316e-2" izz="4.2482e-3" ixy="-6e-8" ixz="-1.6e-7" iyz="-2.2806e-3"/>
    </inertial>
  </link>

  <joint name="a4" type="revolute">
    <parent link="lwr_link_4"/>
    <child link="lwr_link_5"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839036" upper="2.96705972839036" velocity="3.56047167406843" effort="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="lwr_link_5">
    <inertial>
      <origin xyz="-6e-7 0.020775 0.086205" rpy="0 0 0"/>
      <mass value="1.60060"/>
      <inertia ixx="8.8081e-3" iyy="8.1352e-3" izz="3.5971e-3" ixy="1.2e-7" ixz="-6e-8" iyz="2.6144e-3"/>
    </inertial>
  </link>

  <joint name="a5" type="revolute">
    <parent link="lwr_link_5"/>
    <child link="lwr_link_6"/>
    <origin xyz="0 0 0.1985" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.09439510239320" upper="2.09439510239320" velocity="3.21140582367164" effort="38"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="lwr_link_6">
    <inertial>
      <origin xyz="0 -0.004518 -0.002953" rpy="0 0 0"/>
      <mass value="1.49302"/>
      <inertia ixx="2.9854e-3" iyy="2.9983e-3" izz="3.2363e-3" ixy="0" ixz="0" iyz="-2.54e-5"/>
    </inertial>
  </link>

  <joint name="a6" type="revolute">
    <parent link="lwr_link_6"/>
    <child link="lwr_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96705972839036" upper="2.96705972839036" velocity="3.21140582367164" effort="38"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="lwr_link_7">
    <inertial>
      <origin xyz="0 0 -0.015815" rpy="0 0 0"/>
      <mass value="0.10869"/>
      <inertia ixx="4.179e-5" iyy="4.179e-5" izz="7.008e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- Mounting plate: 0.026 m thick, 0.194 kg, CoM 0.013 m above the flange (disc, r = 0.0315 m). -->
  <joint name="flange_to_plate" type="fixed">
    <parent link="lwr_link_7"/>
    <child link="ft_plate"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ft_plate">
    <inertial>
      <origin xyz="0 0 0.013" rpy="0 0 0"/>
      <mass value="0.194"/>
      <inertia ixx="5.906e-5" iyy="5.906e-5" izz="9.625e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- ATI Mini45 body: 0.099 kg, CoM 0.0335 m from the flange (disc, r = 0.0225 m, h = 0.0157 m). -->
  <joint name="plate_to_sensor" type="fixed">
    <parent link="ft_plate"/>
    <child link="ft_sensor"/>
    <origin xyz="0 0 0.026" rpy="0 0 0"/>
  </joint>
  <link name="ft_sensor">
    <inertial>
      <origin xyz="0 0 0.0075" rpy="0 0 0"/>
      <mass value="0.099"/>
      <inertia ixx="1.4563e-5" iyy="1.4563e-5" izz="2.5059e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- Sensor tool face = measurement frame S, 0.041 m from the flange. Everything past it is the
       hand: 0.818 kg, CoM (2.0, -2.5, 88.8) mm in S (box 0.08 x 0.10 x 0.18 m). -->
  <joint name="sensor_to_hand" type="fixed">
    <parent link="ft_sensor"/>
    <child link="ft_sensor_tool"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
  </joint>
  <link name="ft_sensor_tool">
    <inertial>
      <origin xyz="0.002 -0.0025 0.0888" rpy="0 0 0"/>
      <mass value="0.818"/>
      <inertia ixx="2.8903e-3" iyy="2.6449e-3" izz="1.1180e-3" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- Contact point E: 0.170 m from the flange (0.129 m past S), z_E = -z_flange, x_E = -x_flange. -->
  <joint name="hand_to_contact" type="fixed">
    <parent link="ft_sensor_tool"/>
    <child link="contact_point"/>
    <origin xyz="0 0 0.129" rpy="0 3.14159265358979 0"/>
  </joint>
  <link name="contact_point"/>
</robot>
