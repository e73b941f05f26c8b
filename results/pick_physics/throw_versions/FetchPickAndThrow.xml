<mujoco model="ghgg_FetchPickAndThrow">
  <compiler angle="radian" meshdir="/work/main/.venv/lib/python3.11/site-packages/gymnasium_robotics/envs/assets/stls/fetch" texturedir="/work/main/.venv/lib/python3.11/site-packages/gymnasium_robotics/envs/assets/textures" />

  <size nuser_geom="1" nuser_actuator="1" />

  <default>
    <default class="robot0:fetch">
      <joint armature="1" damping="50" />
      <geom type="mesh" solref="0.01" solimp="0.99 0.99 0.01" margin="0.001" rgba="1 1 1 1" material="robot0:geomMat" />
      <default class="robot0:fetchGripper">
        <joint type="slide" solreflimit="0.01" solimplimit="0.99 0.999 0.01" armature="100" damping="1000" limited="true" />
        <geom type="box" condim="4" rgba="0.356 0.361 0.376 1" />
      </default>
      <default class="robot0:grey">
        <geom rgba="0.356 0.361 0.376 1" />
      </default>
      <default class="robot0:blue">
        <geom rgba="0.086 0.506 0.767 1" />
      </default>
    </default>
  </default>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.44 0.85 0.56" rgb2="0.46 0.87 0.58" width="32" height="192" />
    <texture type="cube" name="texture_block" file="block.png" gridsize="3 4" gridlayout=".U..LFRB.D.." />
    <material name="floor_mat" specular="0" rgba="0.2 0.2 0.2 1" />
    <material name="table_mat" specular="0" rgba="0.93 0.93 0.93 1" />
    <material name="block_mat" specular="0" rgba="0.2 0.2 0.2 1" />
    <material name="puck_mat" specular="0" rgba="0.2 0.2 0.2 1" />
    <material name="robot0:geomMat" specular="0.4" shininess="0.03" />
    <material name="robot0:gripper_finger_mat" specular="0.4" shininess="0.03" />
    <material name="robot0:gripper_mat" specular="0.4" shininess="0.03" />
    <material name="robot0:arm_mat" specular="0.4" shininess="0.03" />
    <material name="robot0:head_mat" specular="0.4" shininess="0.03" />
    <material name="robot0:torso_mat" specular="0.4" shininess="0.03" />
    <material name="robot0:base_mat" specular="0.4" shininess="0.03" />
    <mesh name="robot0:base_link" file="base_link_collision.stl" />
    <mesh name="robot0:bellows_link" file="bellows_link_collision.stl" />
    <mesh name="robot0:elbow_flex_link" file="elbow_flex_link_collision.stl" />
    <mesh name="robot0:estop_link" file="estop_link.stl" />
    <mesh name="robot0:forearm_roll_link" file="forearm_roll_link_collision.stl" />
    <mesh name="robot0:gripper_link" file="gripper_link.stl" />
    <mesh name="robot0:head_pan_link" file="head_pan_link_collision.stl" />
    <mesh name="robot0:head_tilt_link" file="head_tilt_link_collision.stl" />
    <mesh name="robot0:l_wheel_link" file="l_wheel_link_collision.stl" />
    <mesh name="robot0:laser_link" file="laser_link.stl" />
    <mesh name="robot0:r_wheel_link" file="r_wheel_link_collision.stl" />
    <mesh name="robot0:torso_lift_link" file="torso_lift_link_collision.stl" />
    <mesh name="robot0:shoulder_pan_link" file="shoulder_pan_link_collision.stl" />
    <mesh name="robot0:shoulder_lift_link" file="shoulder_lift_link_collision.stl" />
    <mesh name="robot0:upperarm_roll_link" file="upperarm_roll_link_collision.stl" />
    <mesh name="robot0:wrist_flex_link" file="wrist_flex_link_collision.stl" />
    <mesh name="robot0:wrist_roll_link" file="wrist_roll_link_collision.stl" />
    <mesh name="robot0:torso_fixed_link" file="torso_fixed_link.stl" />
  </asset>

  <worldbody>
    <geom name="floor0" size="0.85 0.7 1.0" pos="0.8 0.75 0.0" type="plane" material="floor_mat" quat="1.0 0.0 0.0 0.0" />
    <site name="target0" size="0.02 0.02 0.02" pos="1.725 0.75 0.4" rgba="1 0 0 1" quat="1.0 0.0 0.0 0.0" />
    <light name="light0" castshadow="false" pos="0 0 4" ambient="0.2 0.2 0.2" diffuse="0.8 0.8 0.8" directional="true" />
    <body name="floor0" pos="0.8 0.75 0.0" quat="1.0 0.0 0.0 0.0" />
    <body name="robot0:mocap" mocap="true" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0">
      <geom size="0.005 0.005 0.005" type="box" contype="0" conaffinity="0" rgba="0 0.5 0 0.7" />
      <geom size="1 0.005 0.005" type="box" contype="0" conaffinity="0" rgba="0 0.5 0 0.1" />
      <geom size="0.005 1 0.001" type="box" contype="0" conaffinity="0" rgba="0 0.5 0 0.1" />
      <geom size="0.005 0.005 1" type="box" contype="0" conaffinity="0" rgba="0 0.5 0 0.1" />
    </body>
    <body name="robot0:base_link" childclass="robot0:fetch" pos="0.2869 0.2641 0.0" quat="1.0 0.0 0.0 0.0">
      <inertial pos="-0.0036 0.0 0.0014" mass="70.1294" diaginertia="1.2869 1.2236 0.9868" quat="0.7605 -0.0133 -0.0061 0.6491" />
      <joint name="robot0:slide0" type="slide" armature="0.0001" damping="1e+11" axis="1 0 0" />
      <joint name="robot0:slide1" type="slide" armature="0.0001" damping="1e+11" axis="0 1 0" />
      <joint name="robot0:slide2" type="slide" armature="0.0001" damping="1e+11" />
      <geom name="robot0:base_link" class="robot0:grey" pos="0.0 0.0 0.0" material="robot0:base_mat" mesh="robot0:base_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
      <body name="robot0:torso_lift_link" pos="-0.0869 0.0 0.3774" quat="1.0 0.0 0.0 0.0">
        <inertial pos="-0.0013 -0.0009 0.2935" mass="10.7796" diaginertia="0.3365 0.3354 0.0943" quat="0.9993 -0.0006 0.0336 0.0185" />
        <joint name="robot0:torso_lift_joint" type="slide" range="0.0386 0.3861" damping="10000000" limited="true" />
        <geom name="robot0:torso_lift_link" pos="0.0 0.0 0.0" material="robot0:torso_mat" mesh="robot0:torso_lift_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
        <body name="robot0:head_pan_link" pos="0.0531 0.0 0.603" quat="1.0 0.0 0.0 0.0">
          <inertial pos="0.0321 0.0161 0.039" mass="2.2556" diaginertia="0.0185 0.0128 0.0095" quat="0.5148 0.5451 -0.453 0.4823" />
          <joint name="robot0:head_pan_joint" range="-1.57 1.57" limited="true" />
          <geom name="robot0:head_pan_link" class="robot0:grey" pos="0.0 0.0 0.0" material="robot0:head_mat" mesh="robot0:head_pan_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
          <body name="robot0:head_tilt_link" pos="0.1425 0.0 0.058" quat="1.0 0.0 0.0 0.0">
            <inertial pos="0.0081 0.0025 0.0113" mass="0.9087" diaginertia="0.0063 0.0059 0.0014" quat="0.6458 0.66 -0.274 0.2689" />
            <joint name="robot0:head_tilt_joint" range="-0.76 1.45" ref="0.06" damping="1000" axis="0 1 0" limited="true" />
            <geom name="robot0:head_tilt_link" class="robot0:blue" material="robot0:head_mat" mesh="robot0:head_tilt_link" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
            <body name="robot0:head_camera_link" pos="0.055 0.0 0.0225" quat="1.0 0.0 0.0 0.0">
              <inertial pos="0.055 0.0 0.0225" mass="0.0" diaginertia="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
              <body name="robot0:head_camera_rgb_frame" pos="0.0 0.02 0.0" quat="1.0 0.0 0.0 0.0">
                <inertial pos="0.0 0.02 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
                <body name="robot0:head_camera_rgb_optical_frame" pos="0.0 0.0 0.0" quat="0.5 -0.5 0.5 -0.5">
                  <inertial pos="0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" quat="0.5 -0.5 0.5 -0.5" />
                  <camera name="head_camera_rgb" fovy="50" pos="0.0 0.0 0.0" euler="3.1415 0.0 0.0" />
                </body>
              </body>
              <body name="robot0:head_camera_depth_frame" pos="0.0 0.045 0.0" quat="1.0 0.0 0.0 0.0">
                <inertial pos="0.0 0.045 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
                <body name="robot0:head_camera_depth_optical_frame" pos="0.0 0.0 0.0" quat="0.5 -0.5 0.5 -0.5">
                  <inertial pos="0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" quat="0.5 -0.5 0.5 -0.5" />
                </body>
              </body>
            </body>
          </body>
        </body>
        <body name="robot0:shoulder_pan_link" pos="0.1195 0.0 0.3486" quat="1.0 0.0 0.0 0.0">
          <inertial pos="0.0927 -0.0056 0.0564" mass="2.5587" diaginertia="0.009 0.0086 0.0041" quat="-0.1364 0.7624 -0.1562 0.613" />
          <joint name="robot0:shoulder_pan_joint" range="-1.6056 1.6056" limited="true" />
          <geom name="robot0:shoulder_pan_link" pos="0.0 0.0 0.0" material="robot0:arm_mat" mesh="robot0:shoulder_pan_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
          <body name="robot0:shoulder_lift_link" pos="0.117 0.0 0.06" quat="1.0 0.0 0.0 0.0">
            <inertial pos="0.1432 0.0072 -0.0001" mass="2.6615" diaginertia="0.0116 0.0112 0.0023" quat="0.4382 0.4382 0.555 0.555" />
            <joint name="robot0:shoulder_lift_joint" range="-1.221 1.518" axis="0 1 0" limited="true" />
            <geom name="robot0:shoulder_lift_link" class="robot0:blue" pos="0.0 0.0 0.0" material="robot0:arm_mat" mesh="robot0:shoulder_lift_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
            <body name="robot0:upperarm_roll_link" pos="0.219 0.0 0.0" quat="1.0 0.0 0.0 0.0">
              <inertial pos="0.1165 0.0014 0.0" mass="2.3311" diaginertia="0.0047 0.0045 0.0019" quat="-0.0136 0.707 0.0136 0.707" />
              <joint name="robot0:upperarm_roll_joint" axis="1 0 0" limited="false" />
              <geom name="robot0:upperarm_roll_link" pos="0.0 0.0 0.0" material="robot0:arm_mat" mesh="robot0:upperarm_roll_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
              <body name="robot0:elbow_flex_link" pos="0.133 0.0 0.0" quat="1.0 0.0 0.0 0.0">
                <inertial pos="0.1279 0.0073 0.0" mass="2.1299" diaginertia="0.0086 0.0084 0.002" quat="0.4332 0.4332 0.5589 0.5589" />
                <joint name="robot0:elbow_flex_joint" range="-2.251 2.251" axis="0 1 0" limited="true" />
                <geom name="robot0:elbow_flex_link" class="robot0:blue" pos="0.0 0.0 0.0" material="robot0:arm_mat" mesh="robot0:elbow_flex_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
                <body name="robot0:forearm_roll_link" pos="0.197 0.0 0.0" quat="1.0 0.0 0.0 0.0">
                  <inertial pos="0.1097 -0.0266 0.0" mass="1.6563" diaginertia="0.0035 0.0031 0.0015" quat="-0.0715 0.7035 0.0715 0.7035" />
                  <joint name="robot0:forearm_roll_joint" stiffness="10" armature="2.7538" damping="3.5247" axis="1 0 0" limited="false" />
                  <geom name="robot0:forearm_roll_link" pos="0.0 0.0 0.0" material="robot0:arm_mat" mesh="robot0:forearm_roll_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
                  <body name="robot0:wrist_flex_link" pos="0.1245 0.0 0.0" quat="1.0 0.0 0.0 0.0">
                    <inertial pos="0.0882 0.0009 -0.0001" mass="1.725" diaginertia="0.0042 0.0042 0.0018" quat="0.4895 0.4895 0.5103 0.5103" />
                    <joint name="robot0:wrist_flex_joint" range="-2.16 2.16" axis="0 1 0" limited="true" />
                    <geom name="robot0:wrist_flex_link" class="robot0:blue" pos="0.0 0.0 0.0" material="robot0:arm_mat" mesh="robot0:wrist_flex_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
                    <body name="robot0:wrist_roll_link" pos="0.1385 0.0 0.0" quat="1.0 0.0 0.0 0.0">
                      <inertial pos="0.0095 0.0004 -0.0002" mass="0.1354" diaginertia="0.0001 0.0001 0.0001" quat="1.0 0.0 0.0 0.0" />
                      <joint name="robot0:wrist_roll_joint" axis="1 0 0" limited="false" />
                      <geom name="robot0:wrist_roll_link" material="robot0:arm_mat" mesh="robot0:wrist_roll_link" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
                      <body name="robot0:gripper_link" pos="0.1664 0.0 0.0" euler="0.0 0.0 0.0">
                        <inertial pos="-0.09 -0.0001 -0.0017" mass="1.5175" diaginertia="0.0024 0.0019 0.0013" quat="0.0 0.7071 0.0 0.7071" />
                        <geom name="robot0:gripper_link" pos="0.0 0.0 0.0" material="robot0:gripper_mat" mesh="robot0:gripper_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
                        <site name="robot0:grip" size="0.02 0.02 0.02" pos="0.02 0.0 0.0" rgba="0 0 0 0" quat="1.0 0.0 0.0 0.0" />
                        <body name="robot0:gripper_camera_link" pos="0.055 0.0 0.0225" quat="1.0 0.0 0.0 0.0">
                          <body name="robot0:gripper_camera_rgb_frame" pos="0.0 0.02 0.0" quat="1.0 0.0 0.0 0.0">
                            <body name="robot0:gripper_camera_rgb_optical_frame" pos="0.0 0.0 0.0" quat="0.5 -0.5 0.5 -0.5">
                              <camera name="gripper_camera_rgb" fovy="50" pos="0.0 0.0 0.0" euler="3.1415 0.0 0.0" />
                            </body>
                          </body>
                          <body name="robot0:gripper_camera_depth_frame" pos="0.0 0.045 0.0" quat="1.0 0.0 0.0 0.0">
                            <body name="robot0:gripper_camera_depth_optical_frame" pos="0.0 0.0 0.0" quat="0.5 -0.5 0.5 -0.5" />
                          </body>
                        </body>
                        <body name="robot0:r_gripper_finger_link" childclass="robot0:fetchGripper" pos="0.0 0.0159 0.0" quat="1.0 0.0 0.0 0.0">
                          <inertial pos="-0.01 0.0 0.0" mass="4.0" diaginertia="0.1 0.1 0.1" quat="1.0 0.0 0.0 0.0" />
                          <joint name="robot0:r_gripper_finger_joint" range="0 0.05" axis="0 1 0" />
                          <geom name="robot0:r_gripper_finger_link" size="0.0385 0.007 0.0135" pos="0.0 -0.008 0.0" friction="1 0.05 0.01" material="robot0:gripper_finger_mat" quat="1.0 0.0 0.0 0.0" />
                        </body>
                        <body name="robot0:l_gripper_finger_link" childclass="robot0:fetchGripper" pos="0.0 -0.0159 0.0" quat="1.0 0.0 0.0 0.0">
                          <inertial pos="-0.01 0.0 0.0" mass="4.0" diaginertia="0.1 0.1 0.1" quat="1.0 0.0 0.0 0.0" />
                          <joint name="robot0:l_gripper_finger_joint" range="0 0.05" axis="0 -1 0" />
                          <geom name="robot0:l_gripper_finger_link" size="0.0385 0.007 0.0135" pos="0.0 0.008 0.0" friction="1 0.05 0.01" material="robot0:gripper_finger_mat" quat="1.0 0.0 0.0 0.0" />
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
      <body name="robot0:estop_link" pos="-0.1246 0.2389 0.3113" quat="0.7071 0.7071 0.0 0.0">
        <inertial pos="0.0024 -0.0033 0.0067" mass="0.002" diaginertia="0.0 0.0 0.0" quat="0.3774 -0.1814 0.1375 0.8977" />
        <geom name="robot0:estop_link" rgba="0.8 0 0 1" mesh="robot0:estop_link" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
      </body>
      <body name="robot0:laser_link" pos="0.235 0.0 0.2878" quat="0.0 1.0 0.0 0.0">
        <inertial pos="-0.0306 0.0007 0.0552" mass="0.0083" diaginertia="0.0 0.0 0.0" quat="0.5878 0.5378 -0.4578 0.3945" />
        <geom name="robot0:laser_link" pos="0.0 0.0 0.0" rgba="0.7922 0.8196 0.9333 1" mesh="robot0:laser_link" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
        <camera name="lidar" pos="0.0 0.0 0.02" fovy="25" euler="1.55 -1.55 3.14" />
      </body>
      <body name="robot0:torso_fixed_link" pos="-0.0869 0.0 0.3774" quat="1.0 0.0 0.0 0.0">
        <inertial pos="-0.0722 0.0057 0.2656" mass="13.2775" diaginertia="0.3865 0.3394 0.1009" quat="0.9995 0.0249 0.0177 0.011" />
        <geom name="robot0:torso_fixed_link" class="robot0:blue" mesh="robot0:torso_fixed_link" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" size="0.0 0.0 0.0" />
      </body>
      <body name="robot0:external_camera_body_0" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0">
        <camera name="external_camera_0" pos="1.3 0.0 1.2" fovy="43.3" euler="0.0 0.75 1.57" />
      </body>
    </body>
    <body name="object0" pos="1.3014 0.7499 0.42500000000000004" quat="1.0 0.0 0.0 0.0">
      <joint name="object0:joint" type="free" damping="0.01" />
      <geom name="object0" size="0.025 0.025 0.025" type="box" mass="2" material="block_mat" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
      <site name="object0" size="0.02 0.02 0.02" rgba="1 0 0 1" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="table0" pos="1.3 0.75 0.2" quat="1.0 0.0 0.0 0.0">
      <geom name="table0" size="0.25 0.35 0.2" type="box" mass="2000" material="table_mat" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="table1" pos="1.725 0.75 0.2" quat="1.0 0.0 0.0 0.0">
      <geom name="table1" size="0.175 0.35 0.2" type="box" mass="2000" material="table_mat" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="obstacle0" pos="1.56 0.75 0.45" quat="1.0 0.0 0.0 0.0">
      <geom name="obstacle0" size="0.01 0.35 0.05" type="box" priority="1" solref="0.004" solimp="0.99 0.999" rgba="0.8 0.35 0.15 1" mass="2000" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="obstacle1" pos="1.725 0.75 0.45" quat="1.0 0.0 0.0 0.0">
      <geom name="obstacle1" size="0.01 0.35 0.05" type="box" priority="1" solref="0.004" solimp="0.99 0.999" rgba="0.8 0.35 0.15 1" mass="2000" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="obstacle2" pos="1.89 0.75 0.45" quat="1.0 0.0 0.0 0.0">
      <geom name="obstacle2" size="0.01 0.35 0.05" type="box" priority="1" solref="0.004" solimp="0.99 0.999" rgba="0.8 0.35 0.15 1" mass="2000" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="obstacle3" pos="1.725 0.41 0.45" quat="1.0 0.0 0.0 0.0">
      <geom name="obstacle3" size="0.175 0.01 0.05" type="box" priority="1" solref="0.004" solimp="0.99 0.999" rgba="0.8 0.35 0.15 1" mass="2000" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="obstacle4" pos="1.725 0.58 0.45" quat="1.0 0.0 0.0 0.0">
      <geom name="obstacle4" size="0.175 0.01 0.05" type="box" priority="1" solref="0.004" solimp="0.99 0.999" rgba="0.8 0.35 0.15 1" mass="2000" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="obstacle5" pos="1.725 0.75 0.45" quat="1.0 0.0 0.0 0.0">
      <geom name="obstacle5" size="0.175 0.01 0.05" type="box" priority="1" solref="0.004" solimp="0.99 0.999" rgba="0.8 0.35 0.15 1" mass="2000" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="obstacle6" pos="1.725 0.92 0.45" quat="1.0 0.0 0.0 0.0">
      <geom name="obstacle6" size="0.175 0.01 0.05" type="box" priority="1" solref="0.004" solimp="0.99 0.999" rgba="0.8 0.35 0.15 1" mass="2000" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
    <body name="obstacle7" pos="1.725 1.09 0.45" quat="1.0 0.0 0.0 0.0">
      <geom name="obstacle7" size="0.175 0.01 0.05" type="box" priority="1" solref="0.004" solimp="0.99 0.999" rgba="0.8 0.35 0.15 1" mass="2000" pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" />
    </body>
  </worldbody>

  <contact>
    <exclude body1="robot0:r_gripper_finger_link" body2="robot0:l_gripper_finger_link" />
    <exclude body1="robot0:torso_lift_link" body2="robot0:torso_fixed_link" />
    <exclude body1="robot0:torso_lift_link" body2="robot0:shoulder_pan_link" />
    <exclude body1="world" body2="robot0:base_link" />
  </contact>

  <equality>
    <weld body1="robot0:mocap" body2="robot0:gripper_link" relpose="0 0 0 1 0 0 0" />
  </equality>

  <actuator>
    <general name="robot0:l_gripper_finger_joint" joint="robot0:l_gripper_finger_joint" ctrlrange="0 0.2" ctrllimited="true" biastype="affine" gainprm="30000" biasprm="0 -30000" user="1" />
    <general name="robot0:r_gripper_finger_joint" joint="robot0:r_gripper_finger_joint" ctrlrange="0 0.2" ctrllimited="true" biastype="affine" gainprm="30000" biasprm="0 -30000" user="1" />
  </actuator>

  <sensor>
    <framepos objtype="site" objname="robot0:grip" name="ghgg:grip_pos:0" />
    <framequat objtype="site" objname="robot0:grip" name="ghgg:grip_quat:0" />
    <framelinvel objtype="site" objname="robot0:grip" name="ghgg:grip_linvel:0" />
    <frameangvel objtype="site" objname="robot0:grip" name="ghgg:grip_angvel:0" />
    <framepos objtype="site" objname="object0" name="ghgg:object_pos:0" />
    <framequat objtype="site" objname="object0" name="ghgg:object_quat:0" />
    <framelinvel objtype="site" objname="object0" name="ghgg:object_linvel:0" />
    <frameangvel objtype="site" objname="object0" name="ghgg:object_angvel:0" />
    <framexaxis objtype="site" objname="object0" name="ghgg:object_axes:0" />
    <frameyaxis objtype="site" objname="object0" name="ghgg:object_axes:1" />
    <framezaxis objtype="site" objname="object0" name="ghgg:object_axes:2" />
    <framepos objtype="xbody" objname="robot0:gripper_link" name="ghgg:gripper_link_pos:0" />
    <framequat objtype="xbody" objname="robot0:gripper_link" name="ghgg:gripper_link_quat:0" />
    <jointpos joint="robot0:r_gripper_finger_joint" name="ghgg:finger_qpos:0" />
    <jointpos joint="robot0:l_gripper_finger_joint" name="ghgg:finger_qpos:1" />
    <jointvel joint="robot0:r_gripper_finger_joint" name="ghgg:finger_qvel:0" />
    <jointvel joint="robot0:l_gripper_finger_joint" name="ghgg:finger_qvel:1" />
  </sensor>
</mujoco>