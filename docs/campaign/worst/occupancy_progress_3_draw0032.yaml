# Campaign 'case_study', draw 32 (seed 14) under occupancy: progress among the worst.
# Its row: progress 0.0000 cycles, min clearance moving inf m, at rest 0.3249 m, stopped 8.004 s.
# Replay: hrc-drake simulate occupancy_progress_3_draw0032.yaml
based_on: ''
name: case_study_draw0032_occupancy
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
  law: occupancy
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
  rate: 20.69
  latency: 0.064
  dropouts: []
humans:
- name: worker0
  waypoints:
  - time: 0.0
    p: [2.2682, -0.1086, -128.688, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.694
    p: [2.2682, -0.1086, -128.688, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.935
    p: [2.2682, -0.1086, -188.01, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.319
    p: [1.586, -0.0126, -188.01, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.728
    p: [1.586, -0.0126, -279.491, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.589
    p: [1.586, -0.0126, -279.491, 27.21, 160.348, 125.531, -38.642, 102.095, 106.974,
      65.665, -84.685, 164.806]
  - time: 3.744
    p: [1.586, -0.0126, -279.491, 27.21, 160.348, 125.531, -38.642, 102.095, 106.974,
      65.665, -84.685, 164.806]
  - time: 4.603
    p: [1.586, -0.0126, -279.491, 74.192, 165.791, 77.46, -10.454, 124.187, -7.168,
      120.888, -21.455, 130.659]
  - time: 5.328
    p: [1.586, -0.0126, -279.491, 74.192, 165.791, 77.46, -10.454, 124.187, -7.168,
      120.888, -21.455, 130.659]
  - time: 5.744
    p: [1.586, -0.0126, -279.491, 16.409, -7.112, -14.873, 62.302, 56.734, 64.051,
      88.68, 0.431, 82.551]
  - time: 6.188
    p: [1.586, -0.0126, -279.491, 16.409, -7.112, -14.873, 62.302, 56.734, 64.051,
      88.68, 0.431, 82.551]
  - time: 6.613
    p: [1.586, -0.0126, -279.491, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: false
- name: worker1
  waypoints:
  - time: 0.0
    p: [2.1989, -0.4575, -21.811, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.366
    p: [2.1989, -0.4575, -21.811, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.058
    p: [2.1989, -0.4575, 152.758, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.838
    p: [1.3845, -0.0382, 152.758, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.724
    p: [1.3845, -0.0382, 252.121, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 6.459
    p: [1.3845, -0.0382, 252.121, 81.719, 37.731, 55.974, 51.311, 165.013, 167.048,
      113.743, 117.147, 124.674]
  - time: 6.887
    p: [1.3845, -0.0382, 252.121, 81.719, 37.731, 55.974, 51.311, 165.013, 167.048,
      113.743, 117.147, 124.674]
  - time: 7.785
    p: [1.3845, -0.0382, 252.121, 32.831, 147.918, 86.434, 142.909, 151.719, 88.173,
      1.559, -39.705, 152.677]
  - time: 8.513
    p: [1.3845, -0.0382, 252.121, 32.831, 147.918, 86.434, 142.909, 151.719, 88.173,
      1.559, -39.705, 152.677]
  - time: 9.242
    p: [1.3845, -0.0382, 252.121, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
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
