<!-- SO-101 follower arm (TheRobotStudio / Hugging Face) for MiGA, written here from the joint
     origins and limits published in the SO-ARM100 repository's URDF (so101_new_calib): each body
     is the URDF child link (under "base_link", the URDF base), placed by the joint origin (xyz, rpy with 1.5708 / 3.14159 read as
     pi/2 / pi) and turning about its local z. Link masses are the URDF inertial masses; the jaw
     link (the wrist-roll output with the jaw servo and both jaws) is the so101_jaw gripper,
     attached at the "flange" site: the wrist-roll output frame turned by pi about x, so that +z
     points out of the wrist towards the jaw tips and +x is the jaw's closing direction.
     STS3215 servos (12 V): 2.94 N m stall; ~4.7 rad/s no-load. Geometry is simple primitives,
     visual only. -->
<mujoco model="so101">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="so101">
      <joint axis="0 0 1" armature="0.005" damping="0.2"/>
      <position inheritrange="1" kp="60" dampratio="1" forcerange="-2.94 2.94"/>
      <default class="so101/visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" rgba="1.0 0.82 0.12 1" density="0"/>
        <default class="so101/servo">
          <geom type="box" size="0.012 0.0175 0.0225" rgba="0.1 0.1 0.1 1"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="so101">
      <!-- a 10 cm riser under the base (the arm is clamped on it at the table's edge) -->
      <geom name="riser" class="so101/visual" type="box" size="0.06 0.06 0.05" pos="0 0 -0.05" rgba="0.3 0.3 0.33 1"/>
      <!-- the URDF base frame, turned by pi/2 about z (the zero posture reaches along +x) and
           shifted so that the shoulder-pan axis passes through the origin of "base" -->
      <body name="base_link" pos="-0.0230745 -0.0207909 0" quat="0.70710678 0 0 0.70710678">
      <inertial pos="0.020739 0.00204287 0.065966" mass="0.147" diaginertia="0.000136 0.000115 0.00013"/>
      <geom class="so101/visual" type="box" size="0.045 0.05 0.004" pos="0.0208 0.0 0.004"/>
      <geom class="so101/visual" type="cylinder" fromto="0.0208 -0.0231 0.008 0.0208 -0.0231 0.0949" size="0.03"/>
      <body name="shoulder" pos="0.0207909 -0.0230745 0.0948817" quat="0 0.70710678 0.70710678 0">
        <joint name="shoulder_pan" range="-1.91986 1.91986"/>
        <inertial pos="-0.0307604 -1.66727e-05 -0.0252713" mass="0.100006" diaginertia="8.4e-05 8.1e-05 2.4e-05"/>
        <geom class="so101/servo" pos="-0.0304 0 -0.0417"/>
        <geom class="so101/visual" fromto="0 0 0 -0.0304 -0.0183 -0.0542" size="0.018"/>
        <body name="upper_arm" pos="-0.0303992 -0.0182778 -0.0542" quat="-0.5 0.5 0.5 0.5">
          <joint name="shoulder_lift" range="-1.74533 1.74533"/>
          <inertial pos="-0.0898471 -0.00838224 0.0184089" mass="0.103" diaginertia="4.1e-05 0.000147 0.000142"/>
          <geom class="so101/visual" fromto="0 0 0.018 -0.11257 -0.028 0.018" size="0.016"/>
          <geom class="so101/servo" pos="-0.11257 -0.0155 0.0187"/>
          <body name="lower_arm" pos="-0.11257 -0.028 0" quat="0.70710678 0 0 0.70710678">
            <joint name="elbow_flex" range="-1.69 1.69"/>
            <inertial pos="-0.0980701 0.00324376 0.0182831" mass="0.104" diaginertia="2.9e-05 0.00016 0.000145"/>
            <geom class="so101/visual" fromto="0 0 0.018 -0.1349 0.0052 0.018" size="0.014"/>
            <geom class="so101/servo" pos="-0.1224 0.0052 0.0187"/>
            <body name="wrist" pos="-0.1349 0.0052 0" quat="0.70710678 0 0 -0.70710678">
              <joint name="wrist_flex" range="-1.65806 1.65806"/>
              <inertial pos="-0.000103312 -0.0386143 0.0281156" mass="0.079" diaginertia="3.7e-05 2.5e-05 2.1e-05"/>
              <geom class="so101/visual" fromto="0 0 0.018 0 -0.0611 0.018" size="0.015"/>
              <geom class="so101/servo" pos="0 -0.0424 0.0306" quat="0.70710678 0.70710678 0 0"/>
              <body name="wrist_roll_link" pos="0 -0.0611 0.0181" quat="0 0 0.70710678 0.70710678">
                <joint name="wrist_roll" range="-2.74385 2.84121"/>
                <inertial pos="0 0 -0.005" mass="0.005" diaginertia="1e-06 1e-06 1e-06"/>
                <geom class="so101/visual" type="cylinder" fromto="0 0 0.004 0 0 0" size="0.012" rgba="0.2 0.2 0.2 1"/>
                <site name="flange" quat="0 1 0 0" size="0.005" group="5"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="shoulder_pan" joint="shoulder_pan" class="so101"/>
    <position name="shoulder_lift" joint="shoulder_lift" class="so101"/>
    <position name="elbow_flex" joint="elbow_flex" class="so101"/>
    <position name="wrist_flex" joint="wrist_flex" class="so101"/>
    <position name="wrist_roll" joint="wrist_roll" class="so101"/>
  </actuator>
</mujoco>
