# The case study with a planned slow-down (README, "Planned slow-down"): every slow-down is
# also planned as a descent to rest over 0.6 s, so an approaching worker sees the robot
# yield for 1.4-1.6 s before it stops (0.78-0.85 s without), for 3 % of the cycle (measured with
# the heading rate at 4 rad/s; at 0.5 s it is 1.16-1.36 s for 2 % of this cycle, 5 % of the suite).
# Run it with `hrc-drake simulate models/scenarios/case_study_slow_down.yaml`.
based_on: case_study.yaml
name: case_study_slow_down
safety:
  slow_down_time: 0.6
