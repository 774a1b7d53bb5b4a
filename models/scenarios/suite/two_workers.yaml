# Two workers: one swaps the box while the other stands at the front of the rack and watches.
#
# Part of the comparison suite (`hrc-drake compare`, models/scenarios/suite/). Units: metres,
# seconds, radians, except the fields ending in `_deg` and the humans' `p` (see below). World
# frame: the robot base at the origin, x forward (towards the open front and the door), z up;
# the CD rack is at y = +0.35 m, the box at x = 0.5, y = -0.35 m.
name: two_workers
duration: 30.0          # simulated time (s)
output_dir: ""          # empty: outputs/<name>/ below the working directory
replay_rate: 5.0        # frames per second of the human and occupancy in replay.html

# Period of the speed law, the controller model and the trajectory source (s): 250 Hz.
control_period: 0.004

robot:
  segments_file: irb140/segments.yaml   # below models/, or an absolute path

# The pre-programmed path (hrc_drake.robot.path.PathConfig): joint waypoints (deg) at times
# (s), repeated every cycle_time. The same path as models/scenarios/path_case_study.yaml
# (tests/test_compare.py checks every suite file has it).
path:
  waypoint_names: [home, above_rack, pick, above_rack, above_box, place, above_box]
  waypoints_deg:
    - [0.0, 0.0, 0.0, 0.0, 90.0, 0.0]
    - [34.99, 30.43, -10.84, 0.0, 70.41, 0.0]
    - [34.99, 49.50, -4.05, 0.0, 44.55, 0.0]
    - [34.99, 30.43, -10.84, 0.0, 70.41, 0.0]
    - [-34.99, 30.43, -10.84, 0.0, 70.41, 0.0]
    - [-34.99, 47.27, -3.82, 0.0, 46.56, 0.0]
    - [-34.99, 30.43, -10.84, 0.0, 70.41, 0.0]
  times: [0.0, 1.4, 2.2, 3.0, 4.6, 5.4, 6.2]
  cycle_time: 8.0

# The speed law and its parameters (hrc_drake.safety.SafetyConfig; defaults documented there):
# law: occupancy (this project's, the default) | ssm (ISO/TS 15066 5.5.4) | zone (a stop zone,
# ISO 13855 radius) | none (full speed: a reference). `hrc-drake compare` runs every law on this
# file; `hrc-drake simulate` runs the one named here.
safety: {}

# How the controller applies a new override (hrc_drake.robot.braking.BrakingConfig): the
# command waits `latency` s, then the override ramps at most 1/stop_time per second down and
# 1/resume_time per second up. latency + stop_time must not exceed safety.stopping_time.
braking:
  latency: 0.1
  stop_time: 0.3
  resume_time: 0.5

# The human model (Sec. IV): dimensions (hrc_drake.human.BodyDimensions, m), rate limits
# (hrc_drake.human.HumanLimits: v_max m/s, omega_max, rho_rate_max, alpha_rate_max rad/s),
# and the base motion model: unicycle | omnidirectional | paper.
human:
  base_model: unicycle
  limits:
    v_max: 2.07
    omega_max: 5.4
    rho_rate_max: 2.5
    alpha_rate_max: [9.2, 9.2, 4.8, 5.9]

# The body tracker: sample rate (Hz) and latency from sample to delivery (s).
sensor:
  rate: 30.0
  latency: 0.05

# The scripted humans. Each waypoint is a time (s) and p = [x, y, theta, rho, a1, a2, a3, a4
# (right arm), a1, a2, a3, a4 (left arm)]: x, y in metres, the ten angles in DEGREES
# (theta = 180 faces the robot; rho bends the torso forward; a1 abduction, a2 flexion,
# a3 humeral rotation, a4 the elbow's included angle, 180 = straight). The motion is linear
# between waypoints; the scenario is refused if a rate exceeds human.limits or a waypoint
# leaves the joint limits (15)-(16).
#
# Two workers. The first swaps the box, as in the case study but without leaving for long: he
# walks in, bends to the box, lifts it, turns and carries it out. The second comes to the front
# of the rack while the first is at the box, watches with his arms folded, and leaves after him.
humans:
  - name: box_worker
    waypoints:
      # at the door, facing the robot
      - {time: 0, p: [5, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 3, p: [5, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # walk in (1.1 m/s)
      - {time: 6.5, p: [1.1, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # bend to the box, grasp it
      - {time: 7.7, p: [1.1, -0.35, 180, 60, 10, 75, 0, 165, 10, 75, 0, 165]}
      - {time: 8.7, p: [1.1, -0.35, 180, 60, 10, 75, 0, 165, 10, 75, 0, 165]}
      # lift it
      - {time: 9.9, p: [1.1, -0.35, 180, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      # turn and carry it out (1.1 m/s)
      - {time: 10.9, p: [1.1, -0.35, 0, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      - {time: 14.4, p: [5, -0.35, 0, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
  - name: second_worker
    waypoints:
      # at the left of the front, facing the rack
      - {time: 0, p: [4, 2.5, -135, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 5, p: [4, 2.5, -135, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # walk to the front of the rack (1.1 m/s)
      - {time: 8, p: [1.6, 0.1, -135, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # turn to the robot, fold his arms, watch
      - {time: 9, p: [1.6, 0.1, -180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 10, p: [1.6, 0.1, -180, 0, 10, 30, 0, 90, 10, 30, 0, 90]}
      - {time: 17, p: [1.6, 0.1, -180, 0, 10, 30, 0, 90, 10, 30, 0, 90]}
      - {time: 17.8, p: [1.6, 0.1, -180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # turn and leave (1.1 m/s)
      - {time: 18.8, p: [1.6, 0.1, -315, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 21.87, p: [4, 2.5, -315, 0, 0, 0, 0, 170, 0, 0, 0, 170]}

# Static obstacles the speed scaling keeps the robot clear of, as boxes (centre, size; m).
# The safety fence behind and beside the robot; the front, towards the door, is open.
static_obstacles:
  - {name: fence_back,  center: [-1.20, 0.0, 0.9],   size: [0.05, 3.05, 1.8]}
  - {name: fence_left,  center: [-0.45, 1.50, 0.9],  size: [1.50, 0.05, 1.8]}
  - {name: fence_right, center: [-0.45, -1.50, 0.9], size: [1.50, 0.05, 1.8]}

# The link to the IRC5 (hrc_drake.systems.irc5_output.Irc5Output). Off in simulation: the
# controller model above moves the simulated robot. Turn it on with a simulated IRC5
# (`hrc-drake irc5-sim`) listening at host:port to send the override over the wire too.
irc5:
  enabled: false
  host: 127.0.0.1
  port: 1025
  period: 0.02
