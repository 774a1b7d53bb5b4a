# Campaign 'case_study', draw 134 (seed 14) under occupancy: clearance among the worst.
# Its row: progress 0.3141 cycles, min clearance moving 0.4316 m, at rest 0.4298 m, stopped 1.448 s.
# Replay: hrc-drake simulate occupancy_clearance_2_draw0134.yaml
based_on: ''
name: case_study_draw0134_occupancy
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
    v_max: 1.6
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
  rate: 20.85
  latency: 0.039
  dropouts: []
humans:
- name: worker0
  waypoints:
  - time: 0.0
    p: [3.2032, -1.3687, -71.519, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.244
    p: [3.2032, -1.3687, -71.519, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.278
    p: [3.2032, -1.3687, -229.168, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.675
    p: [1.0298, 1.1464, -229.168, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 6.229
    p: [1.0298, 1.1464, -333.394, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 7.233
    p: [1.0298, 1.1464, -333.394, 43.93, 36.06, 143.755, -48.355, 33.397, 44.373,
      13.299, -14.305, 74.978]
  - time: 8.111
    p: [1.0298, 1.1464, -333.394, 43.93, 36.06, 143.755, -48.355, 33.397, 44.373,
      13.299, -14.305, 74.978]
  - time: 8.556
    p: [1.0298, 1.1464, -333.394, 35.268, -9.865, 123.308, -33.723, 56.296, 103.546,
      46.628, -34.395, 72.61]
  - time: 9.407
    p: [1.0298, 1.1464, -333.394, 35.268, -9.865, 123.308, -33.723, 56.296, 103.546,
      46.628, -34.395, 72.61]
  - time: 10.459
    p: [1.0298, 1.1464, -333.394, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  beyond_limits: false
- name: worker1
  waypoints:
  - time: 0.0
    p: [2.177, 1.3669, 127.587, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 0.826
    p: [2.177, 1.3669, 127.587, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 2.636
    p: [2.177, 1.3669, 253.326, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.262
    p: [1.6878, -0.2664, 253.326, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.74
    p: [1.6878, -0.2664, 326.778, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 5.713
    p: [1.6878, -0.2664, 326.778, 49.189, 169.866, 48.058, -96.552, 102.782, 148.607,
      14.105, -0.447, 79.977]
  - time: 6.463
    p: [1.6878, -0.2664, 326.778, 49.189, 169.866, 48.058, -96.552, 102.782, 148.607,
      14.105, -0.447, 79.977]
  - time: 8.13
    p: [1.6878, -0.2664, 326.778, 5.317, 37.673, 76.477, -7.367, 156.661, -20.718,
      -21.437, 14.755, 83.802]
  - time: 8.349
    p: [1.6878, -0.2664, 326.778, 5.317, 37.673, 76.477, -7.367, 156.661, -20.718,
      -21.437, 14.755, 83.802]
  - time: 9.376
    p: [1.6878, -0.2664, 326.778, 59.636, 83.349, 75.37, -44.937, 78.68, 108.605,
      51.625, 65.182, 95.666]
  - time: 10.012
    p: [1.6878, -0.2664, 326.778, 59.636, 83.349, 75.37, -44.937, 78.68, 108.605,
      51.625, 65.182, 95.666]
  - time: 10.653
    p: [1.6878, -0.2664, 326.778, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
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
