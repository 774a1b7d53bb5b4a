"""Fail safe through the whole Diagram: a skeleton stream that goes silent stops the robot.

The station is built as for a cell (``Hardware`` with a live pose source) on a
receiver fed by the test, with the diagram's own clock as the receiver's clock,
so the run needs no wall-clock time.
"""

import numpy as np
from pydrake.systems.analysis import Simulator

from hrc_drake.scenario import load_scenario
from hrc_drake.station import Hardware, build_diagram
from hrc_drake.systems.live_pose_source import LiveHumanPoseSource, LivePoseConfig
from hrc_drake.tracking.frames import FrameValidator, encode_heartbeat


class Heartbeats:
    """A tracker that sees an empty cell, but says nothing during ``silent`` (start, end)."""

    def __init__(self, clock, silent: tuple):
        self.clock, self.silent = clock, silent
        self.validator = FrameValidator()

    def poll(self):
        now = self.clock()
        if self.silent[0] <= now < self.silent[1]:
            return []
        return [self.validator.parse(encode_heartbeat(now), received=now)]


def test_a_silent_stream_stops_the_robot_within_the_timeout_until_frames_return():
    scenario = load_scenario()
    scenario.humans = []
    scenario.validate()
    config = LivePoseConfig(timeout=0.25)
    simulator = None

    def diagram_clock():
        return simulator.get_context().get_time()

    receiver = Heartbeats(diagram_clock, silent=(3.0, 4.0))
    source = LiveHumanPoseSource(
        receiver, scenario.human_model(), scenario.sensor.period, config, clock=diagram_clock
    )
    diagram, handles = build_diagram(scenario, hardware=Hardware(pose_source=source))
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(6.0)
    log = handles.logger.log(simulator.get_context())
    time, delta = log["time"], log["delta_commanded"]

    assert np.all(delta[(time > 1.5) & (time < 3.0)] == 1.0)  # empty cell: full speed
    # Stale after the timeout, noticed at the next sensor sample, predicted at the one
    # after, acted on at the next control step.
    allowed = config.timeout + 2 * scenario.sensor.period + 2 * scenario.control_period
    assert np.all(delta[(time > 3.0 + allowed) & (time < 4.0)] == 0.0)
    assert np.any(delta[(time > 3.0) & (time <= 3.0 + allowed)] > 0.0)  # not before it
    # Frames return at 4 s: the robot resumes (at the rise limit) once they are fresh.
    assert np.all(delta[time > 5.0] == 1.0)
