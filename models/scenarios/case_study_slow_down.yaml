# The case study with a planned slow-down (README, "Planned slow-down"): every slow-down is
# also planned as a descent to rest over 0.6 s, so an approaching worker sees the robot
# yield for 1.43 and 1.66 s before it stops (0.78 and 0.82 s without), for 3.5 % of this cycle
# (4.37 against 4.53 cycles; on the whole suite 0.5 s already costs 5 %).
# Run it with `hrc-drake simulate models/scenarios/case_study_slow_down.yaml`.
based_on: case_study.yaml
name: case_study_slow_down
safety:
  slow_down_time: 0.6
