# A campaign on the case-study cell (models/scenarios/case_study.yaml): randomized workers who
# walk in, turn, reach and work with their arms near the robot, under the laws below.
# Run it with `hrc-drake campaign models/campaigns/case_study.yaml` (hrc_drake.campaign).
#
# Every range is [low, high], drawn uniformly; each draw from (seed, draw index) alone.
# Rates are fractions of the base scenario's human rate limits (human.limits: v_max 2.07 m/s,
# omega_max 5.4 rad/s, rho 2.5 rad/s, arms 4.8-9.2 rad/s), so a draw within the limits is an
# admissible motion of the model the cell is configured with.
name: case_study
base_scenario: scenarios/case_study.yaml   # below models/, or a path: the cell, path, safety
laws: [occupancy, ssm]                     # any of occupancy, ssm, zone, none
draws: 200
seed: 14
# Simulated seconds of every draw. 8 s is one path cycle: long enough for a worker who
# starts 2-3.5 m from the base to walk in and work beside the robot; short enough that 200
# draws x 2 laws (400 runs, 0.4-0.7 s of wall time per simulated second each on this
# 2-core VM) finish within 30 minutes on 2 workers.
duration: 8.0

workers:
  count: [1, 3]                # workers per draw
  # where they appear (the open front of the cell; the fence is at x <= 0.3, |y| = 1.5)
  start: {x: [2.0, 3.5], y: [-1.4, 1.4]}
  # where they walk to and work: in front of the rack and the box, within arm's reach of
  # the robot's path
  goals: {x: [0.9, 1.8], y: [-1.3, 1.3]}
  goals_per_worker: [1, 2]
  start_delay: [0.0, 2.0]      # s standing before they move
  walking_speed: [0.3, 1.0]    # of v_max
  turn_rate: [0.3, 1.0]        # of omega_max
  arm_rate: [0.2, 1.0]         # of the torso and arm rate limits
  arm_motions: [1, 3]          # torso-and-arm moves at each goal (random joint targets)
  hold: [0.0, 1.0]             # s held after each move

# Recorded clips in place of scripted workers: each worker is a clip with this probability,
# placed at a random position of workers.start and heading, played time_scale times as fast
# as recorded. Clips are not held to the model's limits: their draws form a group of their own.
clips:
  files:
    - recordings/real/cmu_07_01_walk.bvh
    - recordings/real/cmu_16_30_turn.bvh
    - recordings/real/cmu_14_07_reach.bvh
  probability: 0.05
  start_time: [0.0, 5.0]
  time_scale: [0.5, 1.0]

# The body tracker of each draw; with dropout_probability, 1-3 windows with no delivery.
sensor:
  rate: [15.0, 30.0]           # Hz
  latency: [0.02, 0.1]         # s
  dropout_probability: 0.2
  dropouts: [1, 3]
  dropout_duration: [0.05, 0.5]

# A fraction of draws move faster than the model's limits, to measure how the method
# degrades there: each draw gets a factor in beyond_factor, and every walk, turn and arm move
# of its scripted workers runs at 1 to factor times its limit (joint limits still hold);
# its clips play factor times faster. Reported apart.
beyond_limits: 0.1
beyond_factor: [1.2, 2.0]

worst: 3                       # worst draws per law written as scenario files
