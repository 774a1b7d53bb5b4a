# Campaign 'case_study', draw 35 (seed 14) under occupancy: clearance among the worst.
# Its row: progress 0.2712 cycles, min clearance moving 0.5944 m, at rest 0.5845 m, stopped 4.568 s.
# Replay: hrc-drake simulate occupancy_clearance_3_draw0035.yaml
based_on: ''
name: case_study_draw0035_occupancy
robot:
  segments_file: irb140/segments.yaml
path:
  waypoints_deg:
  - [0.0, 0.0, 0.0, 0.0, 90.0, 0.0]
  - [34.99, 30.43, -10.84, 0.0, 70.41, 0.0]
  - [34.99, 49.5, -4.05, 0.0, 44.55, 0.0]
  - [34.99, 30.43, -10.84, 0.0, 70.41, 0.0]
  - [-34.99, 30.43, -10.84, 0.0, 70.41, 0.0]
  - [-34.99, 47.27, -3.82, 0.0, 46.56, 0.0]
  - [-34.99, 30.43, -10.84, 0.0, 70.41, 0.0]
  times: [0.0, 1.4, 2.2, 3.0, 4.6, 5.4, 6.2]
  cycle_time: 8.0
  waypoint_names: [home, above_rack, pick, above_rack, above_box, place, above_box]
safety:
  stopping_time: 0.5
  margin: 0.05
  hysteresis_threshold: 0.15
  solver: clp
  max_rise_rate: 2.0
  rows: plane
  semantics: stop_before_contact
  slices: 6
  slow_down_time: 0.0
  slow_down_slices: 3
  law: occupancy
  ssm:
    human_speed: 1.6
    intrusion_distance: 0.85
    sensor_uncertainty: 0.0
    robot_uncertainty: 0.0
  zone:
    reach: 0.81
    human_speed: 1.6
    intrusion_distance: 0.85
braking:
  latency: 0.1
  stop_time: 0.3
  resume_time: 0.5
control_period: 0.004
human:
  dimensions:
    stature: 1.87
    hip_height: 1.0
    neck_height: 1.6
    shoulder_height: 1.495
    shoulder_width: 0.4
    torso_width: 0.45
    torso_depth: 0.29
    head_length: 0.21
    head_breadth: 0.165
    head_height: 0.25
    upper_arm_length: 0.4
    upper_arm_radius: 0.065
    forearm_length: 0.31
    hand_length: 0.21
    forearm_radius: 0.06
    hip_breadth: 0.385
    hip_depth: 0.3
    stride_half_length: 0.4
    stance_half_width: 0.25
  limits:
    v_max: 1.6
    omega_max: 4.0
    rho_rate_max: 2.5
    alpha_rate_max: [3.5, 3.5, 3.5, 4.0]
  base_model: unicycle
  motion_aware:
    enabled: false
    acceleration_limit: 12.0
    speed_limit: 2.07
sensor:
  rate: 29.81
  latency: 0.055
  dropouts:
  - start: 1.065
    duration: 0.312
humans:
- name: worker0
  waypoints:
  - time: 0.0
    p: [2.7894, -0.548, -43.758, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.1
    p: [2.7894, -0.548, -43.758, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.826
    p: [2.7894, -0.548, -219.54, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.469
    p: [1.6128, 0.4233, -219.54, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.687
    p: [1.6128, 0.4233, -301.606, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.045
    p: [1.6128, 0.4233, -301.606, 38.295, 92.292, 77.25, 88.662, 50.483, -2.976, 84.54,
      -84.529, 164.994]
  - time: 3.138
    p: [1.6128, 0.4233, -301.606, 38.295, 92.292, 77.25, 88.662, 50.483, -2.976, 84.54,
      -84.529, 164.994]
  - time: 3.482
    p: [1.6128, 0.4233, -301.606, 41.353, 59.359, 78.192, -17.966, 118.346, 22.019,
      6.423, -68.79, 37.532]
  - time: 3.594
    p: [1.6128, 0.4233, -301.606, 41.353, 59.359, 78.192, -17.966, 118.346, 22.019,
      6.423, -68.79, 37.532]
  - time: 3.959
    p: [1.6128, 0.4233, -301.606, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.372
    p: [1.6128, 0.4233, -458.489, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.131
    p: [1.3714, -1.194, -458.489, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.478
    p: [1.3714, -1.194, -562.692, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.967
    p: [1.3714, -1.194, -562.692, 34.286, 111.853, -4.994, 97.53, 62.961, 70.868,
      59.862, -17.05, 174.243]
  - time: 6.688
    p: [1.3714, -1.194, -562.692, 34.286, 111.853, -4.994, 97.53, 62.961, 70.868,
      59.862, -17.05, 174.243]
  - time: 7.06
    p: [1.3714, -1.194, -562.692, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: true
static_obstacles:
- name: fence_back
  center: [-1.2, 0.0, 0.9]
  size: [0.05, 3.05, 1.8]
- name: fence_left
  center: [-0.45, 1.5, 0.9]
  size: [1.5, 0.05, 1.8]
- name: fence_right
  center: [-0.45, -1.5, 0.9]
  size: [1.5, 0.05, 1.8]
irc5:
  enabled: false
  host: 127.0.0.1
  port: 1025
  period: 0.02
duration: 8.0
output_dir: ''
replay_rate: 5.0
