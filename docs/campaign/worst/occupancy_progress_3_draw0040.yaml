# Campaign 'case_study', draw 40 (seed 14) under occupancy: progress among the worst.
# Its row: progress 0.0000 cycles, min clearance moving inf m, at rest 0.0691 m, stopped 8.004 s.
# Replay: hrc-drake simulate occupancy_progress_3_draw0040.yaml
based_on: ''
name: case_study_draw0040_occupancy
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
    omega_max: 4.0
    rho_rate_max: 2.5
    alpha_rate_max: [3.5, 3.5, 3.5, 4.0]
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
    heading_max_arc: 0.2617993877991494
    elevations: [-50.0, -15.0, 15.0, 50.0]
    turn_cell: 0.7853981633974483
    fit_above: .inf
sensor:
  rate: 22.16
  latency: 0.07
  dropouts: []
humans:
- name: worker0
  waypoints:
  - time: 0.0
    p: [2.1779, 0.8775, -123.386, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.2
    p: [2.1779, 0.8775, -123.386, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.498
    p: [2.1779, 0.8775, -174.494, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.748
    p: [1.2058, 0.7838, -174.494, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.972
    p: [1.2058, 0.7838, -212.981, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.174
    p: [1.2058, 0.7838, -212.981, 39.517, 107.349, 123.869, 118.271, 22.103, 21.472,
      133.543, 42.34, 21.734]
  - time: 5.12
    p: [1.2058, 0.7838, -212.981, 39.517, 107.349, 123.869, 118.271, 22.103, 21.472,
      133.543, 42.34, 21.734]
  - time: 6.296
    p: [1.2058, 0.7838, -212.981, 51.854, 71.742, 41.508, 26.558, 162.064, 112.536,
      81.065, -111.341, 49.017]
  - time: 6.522
    p: [1.2058, 0.7838, -212.981, 51.854, 71.742, 41.508, 26.558, 162.064, 112.536,
      81.065, -111.341, 49.017]
  - time: 7.117
    p: [1.2058, 0.7838, -212.981, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 7.769
    p: [1.2058, 0.7838, -78.366, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 8.757
    p: [1.5998, -1.1298, -78.366, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 9.51
    p: [1.5998, -1.1298, 89.085, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 10.302
    p: [1.5998, -1.1298, 89.085, 70.986, 60.478, -15.109, 27.443, 36.031, 13.313,
      25.987, -38.524, 27.231]
  - time: 10.815
    p: [1.5998, -1.1298, 89.085, 70.986, 60.478, -15.109, 27.443, 36.031, 13.313,
      25.987, -38.524, 27.231]
  - time: 12.251
    p: [1.5998, -1.1298, 89.085, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: false
- name: worker1
  waypoints:
  - time: 0.0
    p: [3.3394, -1.1373, -145.7, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.658
    p: [3.3394, -1.1373, -145.7, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.132
    p: [3.3394, -1.1373, -217.63, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.84
    p: [1.2094, 0.5048, -217.63, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.841
    p: [1.2094, 0.5048, -217.715, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 6.409
    p: [1.2094, 0.5048, -217.715, 44.79, 23.46, 18.897, -20.069, 106.116, 105.429,
      7.35, 52.594, 175.315]
  - time: 7.127
    p: [1.2094, 0.5048, -217.715, 44.79, 23.46, 18.897, -20.069, 106.116, 105.429,
      7.35, 52.594, 175.315]
  - time: 8.419
    p: [1.2094, 0.5048, -217.715, 12.745, 16.359, 96.922, 75.943, 148.082, 158.677,
      31.246, 84.616, 30.217]
  - time: 8.893
    p: [1.2094, 0.5048, -217.715, 12.745, 16.359, 96.922, 75.943, 148.082, 158.677,
      31.246, 84.616, 30.217]
  - time: 9.734
    p: [1.2094, 0.5048, -217.715, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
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
