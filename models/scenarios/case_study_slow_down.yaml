# The case study with a planned slow-down (README, "Planned slow-down"): every slow-down is
# also planned as a descent to rest over 0.6 s, so an approaching worker sees the robot
# yield for 1.4-1.6 s before it stops (0.78-0.85 s without), for 3 % of the cycle.
# Run it with `hrc-drake simulate models/scenarios/case_study_slow_down.yaml`.
based_on: case_study.yaml
name: case_study_slow_down
safety:
  slow_down_time: 0.6
