# Campaign 'case_study', draw 158 (seed 14) under occupancy: clearance among the worst.
# Its row: progress 0.3009 cycles, min clearance moving 0.5426 m, at rest 0.1776 m, stopped 4.780 s.
# Replay: hrc-drake simulate occupancy_clearance_2_draw0158.yaml
based_on: ''
name: case_study_draw0158_occupancy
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
  rate: 22.24
  latency: 0.031
  dropouts: []
humans:
- name: worker0
  waypoints:
  - time: 0.0
    p: [3.0779, -0.5924, 66.713, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 0.826
    p: [3.0779, -0.5924, 66.713, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.936
    p: [3.0779, -0.5924, 187.625, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.26
    p: [1.2843, -0.8325, 187.625, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.414
    p: [1.2843, -0.8325, 220.021, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.502
    p: [1.2843, -0.8325, 220.021, 81.989, 68.851, 66.721, 5.867, 107.12, 72.7, -1.0,
      34.073, 56.782]
  - time: 5.863
    p: [1.2843, -0.8325, 220.021, 81.989, 68.851, 66.721, 5.867, 107.12, 72.7, -1.0,
      34.073, 56.782]
  - time: 6.945
    p: [1.2843, -0.8325, 220.021, 55.487, 83.472, 108.899, 37.162, 92.352, 14.693,
      -12.742, -55.68, 50.722]
  - time: 6.954
    p: [1.2843, -0.8325, 220.021, 55.487, 83.472, 108.899, 37.162, 92.352, 14.693,
      -12.742, -55.68, 50.722]
  - time: 7.521
    p: [1.2843, -0.8325, 220.021, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: false
- name: worker1
  waypoints:
  - time: 0.0
    p: [2.5184, 0.4547, 39.333, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.499
    p: [2.5184, 0.4547, 39.333, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.565
    p: [2.5184, 0.4547, 170.104, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.649
    p: [1.0969, 0.7027, 170.104, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.047
    p: [1.0969, 0.7027, 293.509, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 6.439
    p: [1.0969, 0.7027, 293.509, 45.983, 130.115, 129.417, 101.885, 25.679, 141.689,
      42.52, 51.538, 128.24]
  - time: 6.457
    p: [1.0969, 0.7027, 293.509, 45.983, 130.115, 129.417, 101.885, 25.679, 141.689,
      42.52, 51.538, 128.24]
  - time: 7.716
    p: [1.0969, 0.7027, 293.509, 69.344, 143.485, 42.728, 125.966, 61.385, 6.665,
      74.309, -85.159, 102.95]
  - time: 8.055
    p: [1.0969, 0.7027, 293.509, 69.344, 143.485, 42.728, 125.966, 61.385, 6.665,
      74.309, -85.159, 102.95]
  - time: 9.22
    p: [1.0969, 0.7027, 293.509, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: false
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
