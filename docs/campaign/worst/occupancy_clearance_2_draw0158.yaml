# Campaign 'case_study', draw 158 (seed 14) under occupancy: clearance among the worst.
# Its row: progress 0.2525 cycles, min clearance moving 0.5125 m, at rest 0.1728 m, stopped 5.216 s.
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
  - time: 1.649
    p: [3.0779, -0.5924, 187.625, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.446
    p: [1.2843, -0.8325, 187.625, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.561
    p: [1.2843, -0.8325, 220.021, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.649
    p: [1.2843, -0.8325, 220.021, 81.989, 65.132, 71.85, -25.632, 107.12, 69.686,
      -0.724, 6.69, 56.782]
  - time: 5.01
    p: [1.2843, -0.8325, 220.021, 81.989, 65.132, 71.85, -25.632, 107.12, 69.686,
      -0.724, 6.69, 56.782]
  - time: 5.614
    p: [1.2843, -0.8325, 220.021, 55.487, 82.435, 117.013, -3.101, 92.352, 1.039,
      -15.031, -61.96, 50.722]
  - time: 5.623
    p: [1.2843, -0.8325, 220.021, 55.487, 82.435, 117.013, -3.101, 92.352, 1.039,
      -15.031, -61.96, 50.722]
  - time: 6.028
    p: [1.2843, -0.8325, 220.021, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: false
- name: worker1
  waypoints:
  - time: 0.0
    p: [2.5184, 0.4547, 39.333, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.499
    p: [2.5184, 0.4547, 39.333, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.289
    p: [2.5184, 0.4547, 170.104, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.127
    p: [1.0969, 0.7027, 170.104, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.163
    p: [1.0969, 0.7027, 293.509, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.004
    p: [1.0969, 0.7027, 293.509, 45.983, 137.633, 138.074, 22.485, 25.679, 151.33,
      47.318, -87.248, 128.24]
  - time: 5.022
    p: [1.0969, 0.7027, 293.509, 45.983, 137.633, 138.074, 22.485, 25.679, 151.33,
      47.318, -87.248, 128.24]
  - time: 5.611
    p: [1.0969, 0.7027, 293.509, 21.23, 40.728, 66.781, 2.905, 151.522, 120.661, 39.493,
      34.389, 153.744]
  - time: 6.234
    p: [1.0969, 0.7027, 293.509, 21.23, 40.728, 66.781, 2.905, 151.522, 120.661, 39.493,
      34.389, 153.744]
  - time: 6.712
    p: [1.0969, 0.7027, 293.509, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 7.636
    p: [1.0969, 0.7027, 424.022, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 7.769
    p: [1.2021, 0.9186, 424.022, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 8.134
    p: [1.2021, 0.9186, 499.608, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 9.699
    p: [1.2021, 0.9186, 499.608, 88.483, 131.621, 20.795, 119.2, 93.337, 77.162, 21.057,
      -21.868, 149.752]
  - time: 10.498
    p: [1.2021, 0.9186, 499.608, 88.483, 131.621, 20.795, 119.2, 93.337, 77.162, 21.057,
      -21.868, 149.752]
  - time: 11.64
    p: [1.2021, 0.9186, 499.608, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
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
