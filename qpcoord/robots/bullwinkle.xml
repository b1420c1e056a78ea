<!--
  Bullwinkle (paper Fig. 1-2): a skid-steered base carrying a five-joint arm.

  Conventions qpcoord relies on (a user model must keep them):
  * the base is three joints, each in its own nested body: slide base_x, slide base_y, hinge
    base_yaw (Pinocchio merges joints that share a body);
  * then the arm joints, in order from the base;
  * control points are sites named cp_*, each with its radius as size; cp_ee is the end
    effector. Angles in radians; every body has an explicit inertial.
  Dimensions: base disc radius 0.45 m, body height 0.55 m (the catalog's numbers); arm mounted
  0.10 m ahead of the base centre, shoulder 0.70 m above the floor, upper arm 0.40 m,
  forearm 0.35 m, wrist to tool point 0.15 m (reach about 0.9 m).
-->
<mujoco model="bullwinkle">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="base_x_link">
      <joint name="base_x" type="slide" axis="1 0 0" range="-50 50"/>
      <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
      <body name="base_y_link">
        <joint name="base_y" type="slide" axis="0 1 0" range="-50 50"/>
        <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
        <body name="base">
          <joint name="base_yaw" type="hinge" axis="0 0 1" range="-1000 1000"/>
          <inertial pos="0 0 0.275" mass="40" diaginertia="2.5 2.5 4.0"/>
          <geom name="base_body" type="cylinder" size="0.45 0.275" pos="0 0 0.275" rgba="0.3 0.3 0.35 1"/>
          <site name="cp_base" pos="0 0 0.275" size="0.45"/>
          <body name="arm_turret" pos="0.10 0 0.60">
            <joint name="arm_1" type="hinge" axis="0 0 1" range="-2.6 2.6"/>
            <inertial pos="0 0 0.05" mass="2.0" diaginertia="0.01 0.01 0.01"/>
            <geom type="cylinder" size="0.06 0.05" pos="0 0 0.05" rgba="0.8 0.5 0.1 1"/>
            <body name="upper_arm" pos="0 0 0.10">
              <joint name="arm_2" type="hinge" axis="0 1 0" range="-1.8 1.8"/>
              <inertial pos="0.20 0 0" mass="1.5" diaginertia="0.002 0.02 0.02"/>
              <geom type="capsule" fromto="0 0 0 0.40 0 0" size="0.045" rgba="0.8 0.5 0.1 1"/>
              <site name="cp_upper_arm" pos="0.20 0 0" size="0.10"/>
              <body name="forearm" pos="0.40 0 0">
                <joint name="arm_3" type="hinge" axis="0 1 0" range="-2.5 2.5"/>
                <inertial pos="0.175 0 0" mass="1.0" diaginertia="0.001 0.01 0.01"/>
                <geom type="capsule" fromto="0 0 0 0.35 0 0" size="0.04" rgba="0.8 0.5 0.1 1"/>
                <site name="cp_elbow" pos="0 0 0" size="0.08"/>
                <site name="cp_forearm" pos="0.175 0 0" size="0.08"/>
                <body name="wrist" pos="0.35 0 0">
                  <joint name="arm_4" type="hinge" axis="0 1 0" range="-2.0 2.0"/>
                  <inertial pos="0.05 0 0" mass="0.4" diaginertia="3e-4 3e-4 3e-4"/>
                  <geom type="capsule" fromto="0 0 0 0.10 0 0" size="0.035" rgba="0.8 0.5 0.1 1"/>
                  <body name="hand" pos="0.10 0 0">
                    <joint name="arm_5" type="hinge" axis="1 0 0" range="-3.0 3.0"/>
                    <inertial pos="0.03 0 0" mass="0.3" diaginertia="2e-4 2e-4 2e-4"/>
                    <geom type="box" size="0.03 0.04 0.02" pos="0.03 0 0" rgba="0.2 0.2 0.2 1"/>
                    <site name="cp_ee" pos="0.05 0.0 0.02" size="0.06"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
