# A cell on this machine (loopback), for `hrc-drake run`: a scenario plus its hardware.
# - skeletons arrive as JSON lines over UDP (hrc_drake/tracking/FORMAT.md), e.g. from
#   `python -m hrc_drake.tracking.stream models/recordings/worker_swap.jsonl --port 9870`;
# - the controller is `hrc-drake irc5-sim --scenario models/scenarios/case_study.yaml`.
# For a real cell, copy this file and set the tracker's and the IRC5's addresses.

# Robot, path, safety, braking and human model: the case study's (this file's keys replace
# its values; see hrc_drake/scenario.py, Scenario.based_on).
based_on: case_study.yaml
humans: []               # the workers are tracked (hardware.skeleton), not scripted
control_period: 0.02     # s: the PC recomputes the override as often as it sends it
duration: 0.0            # s; 0 runs until Ctrl-C
output_dir: ""           # empty: outputs/deploy_<scenario name>

hardware:
  skeleton:
    receiver:
      host: 127.0.0.1
      port: 9870
    poses:
      timeout: 0.25        # s without any frame (heartbeats count): poses invalid, robot stops
      forget_after: 10.0   # s a body that left tracking is kept, growing at the maximum rates
      latency: 0.05        # s from capture to receive, added to each measurement's age
      min_confidence: 0.3
      max_residual: 0.10   # m RMS: a worse fit is rejected
  irc5:
    host: 127.0.0.1
    port: 1025
  irc5_period: 0.02        # s between overrides sent (the RAPID TRAP applies them every 50 ms)
