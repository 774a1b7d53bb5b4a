# Campaign 'case_study', draw 11 (seed 14) under occupancy: progress among the worst.
# Its row: progress 0.0000 cycles, min clearance moving inf m, at rest 0.4367 m, stopped 8.004 s.
# Replay: hrc-drake simulate occupancy_progress_1_draw0011.yaml
based_on: ''
name: case_study_draw0011_occupancy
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
  rate: 18.68
  latency: 0.093
  dropouts: []
humans:
- name: worker0
  waypoints:
  - time: 0.0
    p: [3.0155, -0.8728, 175.867, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.016
    p: [3.0155, -0.8728, 175.867, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.028
    p: [3.0155, -0.8728, 174.371, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.351
    p: [1.2226, -0.6961, 174.371, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.875
    p: [1.2226, -0.6961, 260.617, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.086
    p: [1.2226, -0.6961, 260.617, 56.663, 114.611, 79.74, 39.274, 133.356, 70.756,
      145.275, 16.024, 167.444]
  - time: 5.181
    p: [1.2226, -0.6961, 260.617, 56.663, 114.611, 79.74, 39.274, 133.356, 70.756,
      145.275, 16.024, 167.444]
  - time: 6.076
    p: [1.2226, -0.6961, 260.617, 18.713, 86.385, 29.642, 51.749, 57.777, 148.695,
      75.79, -120.812, 41.011]
  - time: 6.684
    p: [1.2226, -0.6961, 260.617, 18.713, 86.385, 29.642, 51.749, 57.777, 148.695,
      75.79, -120.812, 41.011]
  - time: 7.197
    p: [1.2226, -0.6961, 260.617, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: false
- name: worker1
  waypoints:
  - time: 0.0
    p: [2.9284, -0.5029, -149.659, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 0.541
    p: [2.9284, -0.5029, -149.659, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 0.735
    p: [2.9284, -0.5029, -206.601, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.679
    p: [1.2528, 0.3362, -206.601, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.425
    p: [1.2528, 0.3362, -358.909, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.983
    p: [1.2528, 0.3362, -358.909, 64.607, 11.693, 92.881, -32.466, 65.194, 10.64,
      22.725, -2.241, 146.605]
  - time: 3.242
    p: [1.2528, 0.3362, -358.909, 64.607, 11.693, 92.881, -32.466, 65.194, 10.64,
      22.725, -2.241, 146.605]
  - time: 4.516
    p: [1.2528, 0.3362, -358.909, 9.317, -22.604, -37.972, 38.627, 141.72, 131.486,
      63.335, -124.377, 139.205]
  - time: 5.461
    p: [1.2528, 0.3362, -358.909, 9.317, -22.604, -37.972, 38.627, 141.72, 131.486,
      63.335, -124.377, 139.205]
  - time: 6.446
    p: [1.2528, 0.3362, -358.909, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: false
- name: worker2
  waypoints:
  - time: 0.0
    p: [2.0223, 0.8618, -162.364, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.423
    p: [2.0223, 0.8618, -162.364, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.634
    p: [2.0223, 0.8618, -105.217, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.306
    p: [1.6235, -0.6043, -105.217, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.865
    p: [1.6235, -0.6043, -23.539, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.352
    p: [1.6235, -0.6043, -23.539, 42.308, 61.926, 105.888, 28.071, 110.151, 41.0,
      68.081, -4.898, 77.9]
  - time: 5.005
    p: [1.6235, -0.6043, -23.539, 42.308, 61.926, 105.888, 28.071, 110.151, 41.0,
      68.081, -4.898, 77.9]
  - time: 5.727
    p: [1.6235, -0.6043, -23.539, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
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
