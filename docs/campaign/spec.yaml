name: case_study
base_scenario: scenarios/case_study.yaml
laws: [occupancy, ssm]
draws: 200
seed: 14
duration: 8.0
workers:
  count: [1, 3]
  start:
    x: [2.0, 3.5]
    y: [-1.4, 1.4]
  goals:
    x: [0.9, 1.8]
    y: [-1.3, 1.3]
  goals_per_worker: [1, 2]
  start_delay: [0.0, 2.0]
  walking_speed: [0.3, 1.0]
  turn_rate: [0.3, 1.0]
  arm_rate: [0.2, 1.0]
  arm_motions: [1, 3]
  hold: [0.0, 1.0]
clips:
  files: [recordings/real/cmu_07_01_walk.bvh, recordings/real/cmu_16_30_turn.bvh,
    recordings/real/cmu_14_07_reach.bvh]
  probability: 0.05
  start_time: [0.0, 5.0]
  time_scale: [0.5, 1.0]
sensor:
  rate: [15.0, 30.0]
  latency: [0.02, 0.1]
  dropout_probability: 0.2
  dropouts: [1, 3]
  dropout_duration: [0.05, 0.5]
beyond_limits: 0.1
beyond_factor: [1.2, 2.0]
worst: 3
