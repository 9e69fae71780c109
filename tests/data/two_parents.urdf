<?xml version="1.0"?>
<robot name="two_parents">
  <link name="root"/><link name="left"/><link name="right"/><link name="tip"/>
  <joint name="rl" type="revolute"><parent link="root"/><child link="left"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="rr" type="revolute"><parent link="root"/><child link="right"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="lt" type="revolute"><parent link="left"/><child link="tip"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="rt" type="revolute"><parent link="right"/><child link="tip"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>
