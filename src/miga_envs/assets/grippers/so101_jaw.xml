<!-- SO-101 stock jaw for MiGA, written from the SO-ARM100 URDF's published frames (jaw servo at
     23 mm, moving-jaw pivot 20 mm off the axis and 23 mm out from the wrist-roll flange, jaw tips
     ~98 mm out; masses 0.087 kg fixed jaw with its servo, 0.012 kg moving jaw; pivot range
     -0.1745 .. 1.745 rad from closed). A fixed jaw on the -x side and a rotating jaw hinged on the
     +x side (about +y; +angle opens). Authored open: the moving jaw's body is turned 1.25 rad
     open, so qpos 0 is the open jaw and the joint runs -1.4245 (past contact) .. 0.495. Primitive geometry only. Base frame: +z out of the flange, the jaw
     closes along -x. Collision bits: links contype 2 / conaffinity 1, visuals 0/0. -->
<mujoco model="so101_jaw">
  <compiler angle="radian"/>
  <default>
    <default class="so101_jaw">
      <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" solref="0.005 1"
            solimp="0.95 0.99 0.001" rgba="1.0 0.82 0.12 1" density="0"/>
      <joint type="hinge" axis="0 1 0" range="-1.4245 0.495" damping="0.05" armature="0.002"/>
      <default class="so101_jaw/pad">
        <geom type="box" condim="4" friction="1.2 0.02 0.0002" rgba="0.15 0.15 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="so101_jaw">
      <inertial pos="0 0 0.025" mass="0.087" diaginertia="2.8e-5 4.3e-5 3.5e-5"/>
      <geom name="servo" type="box" size="0.012 0.0175 0.0225" pos="0.0077 0 0.0234" rgba="0.1 0.1 0.1 1"/>
      <geom name="fixed_jaw" type="box" size="0.0035 0.012 0.03" pos="-0.0105 0 0.072"/>
      <geom name="fixed_pad" class="so101_jaw/pad" size="0.0015 0.011 0.016" pos="-0.0055 0 0.084"/>
      <site name="tcp" pos="0.028 0 0.084" size="0.004" rgba="1 0.2 0.2 1" group="5"/>
      <body name="moving_jaw" pos="0.0202 0 0.0234" euler="0 1.25 0">
        <joint name="jaw"/>
        <inertial pos="-0.012 0 0.035" mass="0.012" diaginertia="6.6e-6 5.3e-6 1.9e-6"/>
        <geom name="jaw_link" type="box" size="0.003 0.01 0.034" pos="-0.0185 0 0.04"/>
        <geom name="moving_pad" class="so101_jaw/pad" size="0.0015 0.011 0.016" pos="-0.0232 0 0.0606"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- ctrl = pivot angle target (rad) from the open pose: 0 open, -1.42 squeezing (the pads meet
         at -1.25); ~0.75 N m (15 N at the pads) -->
    <position name="jaw" joint="jaw" ctrlrange="-1.4245 0.495" kp="8" dampratio="1" forcerange="-0.75 0.75"/>
  </actuator>
</mujoco>
