# A worker driven by a recorded skeleton clip, placed in the cell.
#
# Part of the comparison suite (`hrc-drake compare`, models/scenarios/suite/). Units: metres,
# seconds, radians, except the fields ending in `_deg` and the humans' `p` (see below). World
# frame: the robot base at the origin, x forward (towards the open front and the door), z up;
# the CD rack is at y = +0.35 m, the box at x = 0.5, y = -0.35 m.
name: recorded_clip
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

# The worker is a recorded clip (hrc_drake.tracking.clip), not a script: `file` is a BVH file,
# an ASF skeleton (with `amc`, its AMC motion) or a JSON-lines skeleton recording
# (hrc_drake/tracking/FORMAT.md), below models/ or an absolute path. `place: [x, y, yaw_deg]`
# puts it in the cell (a BVH or AMC file's origin stands at (x, y), turned by yaw; a recording,
# already in the world frame, is turned by yaw about the robot's vertical axis and moved by
# (x, y)). `start_time`: when its first frame plays (s); before it the worker stands at that
# frame, after the end at the last. The model is fitted to the clip's keypoints at `fit_rate`
# (Hz), and that fitted body, linear between fits, is the worker's true body; the simulated
# tracker sees it with its latency. A clip is not held to human.limits: it is what a person did.
#
# The clip: models/recordings/worker_swap.jsonl, the shipped skeleton recording (a worker walks
# in, bends and reaches in with both hands, straightens, turns and walks back to the door;
# peak walking speed 1.48 m/s, turn 3.6 rad/s), turned 40 deg about the base so that he comes
# in from the front-left and reaches in where the robot picks, at the rack. It is generated from
# the model (hrc_drake.tracking.make_recording); a motion-capture clip of a real person drops in
# by naming its .bvh or .asf/.amc file here.
humans:
  - name: worker
    clip:
      file: recordings/worker_swap.jsonl
      place: [0.0, 0.0, 40.0]
      start_time: 3.0
      fit_rate: 30.0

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
