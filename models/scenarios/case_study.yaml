# The case study of the paper (Sec. VI, Fig. 9), in simulation: the IRB 140 picks CDs from a
# rack and places them in a box; a worker walks in from the door, swaps the full box for an
# empty one, and leaves. Run it with `hrc-drake simulate` (this is the default scenario).
#
# Units: metres, seconds, radians, except the fields ending in `_deg` and the humans' `p`
# (see below). World frame: the robot base at the origin, x forward, z up. The floor the
# worker stands on is z = 0, the surface the robot, the rack and the box stand on.
name: case_study
duration: 50.0          # simulated time (s)
output_dir: ""          # empty: outputs/<name>/ below the working directory
replay_rate: 5.0        # frames per second of the human and occupancy in replay.html

# Period of the speed scaling, the controller model and the trajectory source (s):
# 250 Hz, the rate of the IRC5's external motion interface (EGM).
control_period: 0.004

robot:
  segments_file: irb140/segments.yaml   # below models/, or an absolute path

# The pre-programmed path (hrc_drake.robot.path.PathConfig): joint waypoints (deg) at times
# (s), repeated every cycle_time. The same path as models/scenarios/path_case_study.yaml
# (tests/test_scenario.py checks they agree).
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

# The speed scaling (hrc_drake.safety.SafetyConfig); defaults documented there.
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
# and the base motion model: unicycle | omnidirectional | paper. Optional: motion_aware
# (hrc_drake.human.base_motion.MotionAwareConfig) and sweep (how finely the occupancy is
# computed, hrc_drake.human.occupancy.SweepSettings; e.g. sweep: {sample_up_to: 150}: cheaper, looser).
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
# leaves the joint limits (15)-(16). A unicycle walks forwards only: turn on the spot first.
#
# The worker: waits at the door (x = 6), walks to the box (x = 0.5, y = -0.35) and stops at
# arm's reach, bends and reaches with both arms, lifts the box, turns, carries it out, puts
# it down, comes back with an empty one, bends to set it down, and leaves again.
humans:
  - name: worker
    waypoints:
      # at the door, facing the robot, arms hanging
      - {time: 0.0,  p: [6.0, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 9.0,  p: [6.0, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # walk in (1.23 m/s) and stop in front of the box, at arm's reach
      - {time: 13.0, p: [1.10, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 13.5, p: [1.10, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      # bend and reach down to the box with both arms, grasp it
      - {time: 14.7, p: [1.10, -0.35, 180, 60, 10, 75, 0, 165, 10, 75, 0, 165]}
      - {time: 16.0, p: [1.10, -0.35, 180, 60, 10, 75, 0, 165, 10, 75, 0, 165]}
      # lift it: stand up, the box held in front
      - {time: 17.2, p: [1.10, -0.35, 180, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      # turn on the spot and carry it out to the door
      - {time: 18.2, p: [1.10, -0.35, 0, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      - {time: 22.2, p: [6.0, -0.35, 0, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      # put it down outside, pick up the empty one
      - {time: 23.4, p: [6.0, -0.35, 0, 60, 10, 75, 0, 165, 10, 75, 0, 165]}
      - {time: 24.6, p: [6.0, -0.35, 0, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      - {time: 25.5, p: [6.0, -0.35, 0, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      # turn round and bring the empty box in
      - {time: 26.5, p: [6.0, -0.35, 180, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      - {time: 30.5, p: [1.10, -0.35, 180, 0, 10, 40, 0, 110, 10, 40, 0, 110]}
      # bend and set it down where the full one was
      - {time: 31.7, p: [1.10, -0.35, 180, 60, 10, 75, 0, 165, 10, 75, 0, 165]}
      - {time: 32.7, p: [1.10, -0.35, 180, 60, 10, 75, 0, 165, 10, 75, 0, 165]}
      # stand up, arms down, turn and leave
      - {time: 33.9, p: [1.10, -0.35, 180, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 34.9, p: [1.10, -0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}
      - {time: 38.9, p: [6.0, -0.35, 0, 0, 0, 0, 0, 170, 0, 0, 0, 170]}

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
