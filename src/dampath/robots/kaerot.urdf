<robot name="kaerot">
  <link name="base"/>
  <link name="carriage">
    <collision><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="platform" type="prismatic">
    <parent link="base"/><child link="carriage"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="0.0" upper="0.5" effort="1000" velocity="0.5"/>
  </joint>
  <link name="link1">
    <collision><origin xyz="0.13975 0.0 0.0" rpy="0.0 1.5707963267948963 0.0"/><geometry><cylinder radius="0.08" length="0.2795"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="carriage"/><child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" effort="1000" velocity="1.5"/>
  </joint>
  <link name="link2">
    <collision><origin xyz="0.34464999999999996 0.0 0.0" rpy="0.0 1.5707963267948963 0.0"/><geometry><cylinder radius="0.07" length="0.6892999999999999"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.2795 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.7345818720247155" upper="1.9778071083599742" effort="1000" velocity="1.5"/>
  </joint>
  <link name="link3">
    <collision><origin xyz="0.24130000000000001 0.0 0.0" rpy="0.0 1.5707963267948963 0.0"/><geometry><cylinder radius="0.06" length="0.48260000000000003"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.6892999999999999 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.7632052717574225" upper="1.9491837086272674" effort="1000" velocity="1.5"/>
  </joint>
  <link name="link4">
    <collision><origin xyz="0.0668 0.0 0.0" rpy="0.0 1.5707963267948963 0.0"/><geometry><cylinder radius="0.05" length="0.1336"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.48260000000000003 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1000" velocity="1.5"/>
  </joint>
  <link name="link5">
    <collision><origin xyz="0.0 0.1875 1.1481063742006436e-17" rpy="-1.5707963267948963 0.0 0.0"/><geometry><cylinder radius="0.05" length="0.375"/></geometry></collision>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.1336 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.141592653589793" upper="0.0" effort="1000" velocity="2.0"/>
  </joint>
  <link name="link6">
    <collision><origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0.0 0.375 2.296212748401287e-17" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.141592653589793" upper="0.0" effort="1000" velocity="2.0"/>
  </joint>
  <link name="link7">
    <collision><origin xyz="0.0 0.0 0.08249999999999999" rpy="0.0 0.0 0.0"/><geometry><cylinder radius="0.04" length="0.16499999999999998"/></geometry></collision>
    <collision><origin xyz="0.0 0.0 0.215" rpy="0.0 0.0 0.0"/><geometry><box size="0.07 0.03 0.1"/></geometry></collision>
  </link>
  <joint name="joint7" type="revolute">
    <parent link="link6"/><child link="link7"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="0.0" upper="3.141592653589793" effort="1000" velocity="2.0"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link7"/><child link="tool"/>
    <origin xyz="0.0 0.0 0.25" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
