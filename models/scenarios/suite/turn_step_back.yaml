# A worker who turns round and steps back, towards the robot, without looking.
#
# Part of the comparison suite (`hrc-drake compare`, models/scenarios/suite/). Units: metres,
# seconds, radians, except the fields ending in `_deg` and the humans' `p` (see below). World
# frame: the robot base at the origin, x forward (towards the open front and the door), z up;
# the CD rack is at y = +0.35 m, the box at x = 0.5, y = -0.35 m.
name: turn_step_back
duration: 25.0          # simulated time (s)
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
# omnidirectional here: the worker steps backwards (see the script).
human:
  base_model: omnidirectional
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
# The worker walks to the front of the rack, hands something in with the right arm, turns
# round (as if called from behind) and steps BACK, towards the robot, twice; then turns to face
# the robot again, steps back away from it, and walks out. Stepping backwards is outside the
# unicycle model (it walks forwards only), so this scenario uses the omnidirectional base
# model: the prediction the method needs for people who step back.
humans:
  - name: worker
    waypoints:
      # at the door, facing the robot
      - {time: 0, p: [5, 0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 1, p: [5, 0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # walk in (1.1 m/s)
      - {time: 4, p: [1.7, 0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # hand something in towards the rack
      - {time: 4.8, p: [1.7, 0.35, 180, 0, 10, 70, 0, 160, 0, 0, 0, 170]}
      - {time: 6, p: [1.7, 0.35, 180, 0, 10, 70, 0, 160, 0, 0, 0, 170]}
      - {time: 6.8, p: [1.7, 0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # turn round, facing away from the robot
      - {time: 7.8, p: [1.7, 0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # step back towards the robot (0.3 m in 1 s), twice
      - {time: 8.8, p: [1.4, 0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 9.8, p: [1.4, 0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 10.8, p: [1.1, 0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 12, p: [1.1, 0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # turn to face the robot again
      - {time: 13, p: [1.1, 0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # step back away from it (0.6 m/s)
      - {time: 14.2, p: [1.8, 0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 15, p: [1.8, 0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # turn and walk out (1.1 m/s)
      - {time: 16, p: [1.8, 0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 18.91, p: [5, 0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}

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
