# Campaign 'case_study', draw 9 (seed 14) under ssm: progress among the worst.
# Its row: progress 0.1689 cycles, min clearance moving 0.8183 m, at rest 0.5101 m, stopped 5.696 s.
# Replay: hrc-drake simulate ssm_progress_draw0009.yaml
name: case_study_draw0009_ssm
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
  law: ssm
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
sensor:
  rate: 25.49
  latency: 0.025
  dropouts:
  - start: 1.152
    duration: 0.438
  - start: 6.199
    duration: 0.136
humans:
- name: clip0
  waypoints: []
  clip:
    file: recordings/real/cmu_07_01_walk.bvh
    amc: ''
    place: [2.1312, 0.2032, -19.314]
    start_time: 2.379
    fit_rate: 30.0
    time_scale: 0.7668
  beyond_limits: false
- name: worker1
  waypoints:
  - time: 0.0
    p: [2.3385, 1.053, -95.47, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.343
    p: [2.3385, 1.053, -95.47, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 1.723
    p: [2.3385, 1.053, -129.691, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.573
    p: [1.1144, -0.4219, -129.691, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 3.938
    p: [1.1144, -0.4219, -76.551, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
  - time: 4.745
    p: [1.1144, -0.4219, -76.551, 61.95, 131.166, 43.333, 22.524, 23.408, 73.63, 62.3,
      15.53, 108.424]
  - time: 5.501
    p: [1.1144, -0.4219, -76.551, 61.95, 131.166, 43.333, 22.524, 23.408, 73.63, 62.3,
      15.53, 108.424]
  - time: 6.122
    p: [1.1144, -0.4219, -76.551, 73.474, 82.645, 5.104, 29.978, 83.017, 37.793, 22.195,
      -55.083, 146.575]
  - time: 6.84
    p: [1.1144, -0.4219, -76.551, 73.474, 82.645, 5.104, 29.978, 83.017, 37.793, 22.195,
      -55.083, 146.575]
  - time: 9.022
    p: [1.1144, -0.4219, -76.551, 0.0, 0.0, 0.0, 0.0, 170.0, 0.0, 0.0, 0.0, 170.0]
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
