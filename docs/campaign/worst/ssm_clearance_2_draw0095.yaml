# Campaign 'case_study', draw 95 (seed 14) under ssm: clearance among the worst.
# Its row: progress 0.2222 cycles, min clearance moving 0.2921 m, at rest 0.0949 m, stopped 5.824 s.
# Replay: hrc-drake simulate ssm_clearance_2_draw0095.yaml
based_on: ''
name: case_study_draw0095_ssm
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
  restart_delay: 0.1
  solver: clp
  max_rise_rate: 2.0
  rows: plane
  semantics: stop_before_contact
  slices: 12
  slow_down_time: 0.0
  slow_down_slices: 3
  law: ssm
  ssm:
    human_speed: 1.6
    intrusion_distance: 0.85
    sensor_uncertainty: 0.0
    robot_uncertainty: 0.0
    restart_delay: 0.0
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
    v_max: 2.07
    omega_max: 5.4
    rho_rate_max: 2.5
    alpha_rate_max: [9.2, 9.2, 4.8, 5.9]
    arm_limits: recorded
  base_model: unicycle
  motion_aware:
    enabled: false
    acceleration_limit: 12.0
    speed_limit: 2.07
  sweep:
    max_arc: 1.0471975511965976
    arc_tolerance: 0.01
    sample_up_to: 600
    pruning_normals: 42
    fit_pruning: true
    arm_cores: false
    heading_max_arc: 0.19634954084936207
    elevations: [-50.0, -15.0, 15.0, 50.0]
    turn_cell: 0.7853981633974483
    fit_above: .inf
sensor:
  rate: 22.02
  latency: 0.028
  dropouts: []
humans:
- name: worker0
  waypoints:
  - time: 0.0
    p: [3.3638, -1.1325, -62.793, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 0.884
    p: [3.3638, -1.1325, -62.793, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.263
    p: [3.3638, -1.1325, -215.984, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.396
    p: [1.0789, 0.5266, -215.984, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.665
    p: [1.0789, 0.5266, -106.101, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.827
    p: [1.0789, 0.5266, -106.101, 2.157, 104.588, 62.32, 62.728, 104.78, 47.797, 71.772,
      -39.302, 179.283]
  - time: 3.642
    p: [1.0789, 0.5266, -106.101, 2.157, 104.588, 62.32, 62.728, 104.78, 47.797, 71.772,
      -39.302, 179.283]
  - time: 3.907
    p: [1.0789, 0.5266, -106.101, 31.381, 84.766, 44.756, 43.967, 74.625, 62.621,
      20.667, 33.188, 73.901]
  - time: 4.095
    p: [1.0789, 0.5266, -106.101, 31.381, 84.766, 44.756, 43.967, 74.625, 62.621,
      20.667, 33.188, 73.901]
  - time: 4.464
    p: [1.0789, 0.5266, -106.101, 7.549, 150.61, 63.497, 75.9, 124.64, 145.933, 13.035,
      -97.519, 144.718]
  - time: 5.216
    p: [1.0789, 0.5266, -106.101, 7.549, 150.61, 63.497, 75.9, 124.64, 145.933, 13.035,
      -97.519, 144.718]
  - time: 5.486
    p: [1.0789, 0.5266, -106.101, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.73
    p: [1.0789, 0.5266, 23.528, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.898
    p: [1.527, 0.7217, 23.528, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 6.0
    p: [1.527, 0.7217, 78.423, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 6.396
    p: [1.527, 0.7217, 78.423, 58.864, 133.795, 99.991, 35.398, 175.442, 135.971,
      44.935, 60.241, 94.716]
  - time: 6.463
    p: [1.527, 0.7217, 78.423, 58.864, 133.795, 99.991, 35.398, 175.442, 135.971,
      44.935, 60.241, 94.716]
  - time: 6.821
    p: [1.527, 0.7217, 78.423, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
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
