"""`hrc-drake irc5-sim` as a user runs it: a process on loopback, stopped by SIGINT."""

import argparse
import csv
import signal
import subprocess
import sys
import time

import numpy as np

from hrc_drake.irc5 import simulated
from hrc_drake.irc5.client import Irc5Client, Irc5ClientConfig
from hrc_drake.paths import model_file
from hrc_drake.robot.path import load_path_config, make_path


def parse(argv):
    parser = argparse.ArgumentParser()
    simulated.add_arguments(parser)
    return parser.parse_args(argv)


def test_bad_configuration_exits_with_status_2(capsys):
    path = str(model_file("scenarios/path_case_study.yaml"))
    assert simulated.main(parse(["--path", path, "--watchdog", "-1"])) == 2
    assert "irc5_sim.watchdog" in capsys.readouterr().err


def test_loopback_demo_serves_the_shipped_path_and_logs(tmp_path):
    path_file = model_file("scenarios/path_case_study.yaml")
    log = tmp_path / "irc5.csv"
    command = [sys.executable, "-m", "hrc_drake.cli", "irc5-sim", "--path", str(path_file)]
    command += ["--duration", "30", "--log", str(log)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    try:
        banner = process.stdout.readline()
        assert "listening on 127.0.0.1:" in banner, banner
        port = int(banner.split("127.0.0.1:")[1].split()[0])
        with Irc5Client(Irc5ClientConfig(port=port)) as client:
            end = time.monotonic() + 1.2
            while time.monotonic() < end:
                state = client.update(100.0)
                time.sleep(0.02)
            assert state.connected and state.replies > 10 and state.applied_percent > 0.0
        time.sleep(0.1)  # a few controller ticks to log the 0 the close sent
    finally:
        process.send_signal(signal.SIGINT)
        out, _ = process.communicate(timeout=10)
    assert process.returncode == 0
    assert "1 connections" in out and "0 rejected" in out

    with open(log) as file:
        rows = list(csv.DictReader(file))
    received = np.array([float(row["received_override"]) for row in rows])
    tau = np.array([float(row["tau"]) for row in rows])
    q = np.array([[float(row[f"q{i}"]) for i in range(1, 7)] for row in rows])
    assert received.max() == 1.0 and received[-1] == 0.0  # the client's close sent 0
    trajectory = make_path(load_path_config(path_file))
    np.testing.assert_allclose(q[-1], trajectory.value(tau[-1]).ravel(), atol=1e-5)


def test_scenario_supplies_path_braking_and_port_unless_overridden(capsys):
    from hrc_drake.scenario import load_scenario

    scenario_file = str(model_file("scenarios/case_study.yaml"))
    scenario = load_scenario(scenario_file)
    path, braking, port = simulated._load(parse(["--scenario", scenario_file]))
    assert braking == scenario.braking and port == scenario.irc5.port
    assert path.end_time() == scenario.path.cycle_time
    _, braking, port = simulated._load(
        parse(["--scenario", scenario_file, "--port", "0", "--latency", "0.05"])
    )
    assert port == 0 and braking.latency == 0.05
    assert braking.stop_time == scenario.braking.stop_time
    args = parse(["--scenario", scenario_file, "--port", "0", "--duration", "0.2"])
    assert simulated.main(args) == 0
    assert "listening on 127.0.0.1:" in capsys.readouterr().out


def test_sigterm_stops_it_as_ctrl_c_does():
    path_file = model_file("scenarios/path_case_study.yaml")
    command = [sys.executable, "-m", "hrc_drake.cli", "irc5-sim", "--path", str(path_file),
               "--duration", "30"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
    try:
        assert "listening on 127.0.0.1:" in process.stdout.readline()
    finally:
        process.send_signal(signal.SIGTERM)
        out, _ = process.communicate(timeout=10)
    assert process.returncode == 0 and "irc5-sim: stopped; 0 connections" in out
