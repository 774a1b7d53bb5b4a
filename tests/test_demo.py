"""The trajectory demo: runs headless on localhost and plays the path at the chosen speed."""

import argparse

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrc_drake import cli, demo


def parse(argv):
    parser = argparse.ArgumentParser()
    demo.add_arguments(parser)
    return parser.parse_args(argv)


def test_main_prints_the_url_and_plays(capsys):
    argv = ["--scripted", "--duration", "0.5", "--realtime-rate", "0", "--port", "0"]
    assert demo.main(parse(argv)) == 0
    out = capsys.readouterr().out
    assert "Open the viewer at http://localhost:" in out
    assert "tau = 0.500 s" in out


def test_cli_dispatches_to_the_demo(capsys):
    argv = ["demo", "--delta", "0.5", "--duration", "0.4", "--realtime-rate", "0", "--port", "0"]
    assert cli.main(argv) == 0
    assert "tau = 0.200 s" in capsys.readouterr().out


def test_constant_delta_scales_the_path_parameter(meshcat):
    diagram, source = demo.build_demo(meshcat, None, 0.25, duration=2.0)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(2.0)
    context = source.GetMyContextFromRoot(simulator.get_context())
    np.testing.assert_allclose(source.GetOutputPort("tau").Eval(context), [0.5], atol=1e-9)
    assert meshcat.HasPath("/drake/visualizer/irb140")
    for name in ("table", "rack", "box"):
        assert meshcat.HasPath(f"/cell/{name}")


def test_scripted_profile_stops_and_resumes():
    profile = demo.scripted_profile(30.0)
    values = {t: profile.value(t)[0, 0] for t in (1.0, 4.5, 6.0, 9.0, 11.5, 18.0, 25.0)}
    assert values == {1.0: 1.0, 4.5: 0.5, 6.0: 0.0, 9.0: 0.5, 11.5: 1.0, 18.0: 0.0, 25.0: 1.0}
    assert profile.end_time() >= 30.0


@pytest.mark.parametrize(
    "argv",
    [["--delta", "1.5"], ["--delta", "-0.1"], ["--duration", "0"], ["--delta", "1", "--scripted"]],
)
def test_bad_options_are_refused(argv):
    with pytest.raises(SystemExit):
        parse(argv)


def test_a_path_file_without_a_cell_plays_without_drawing_one(tmp_path, capsys):
    path_file = tmp_path / "path.yaml"
    path_file.write_text(
        "path:\n  waypoints_deg: [[0, 0, 0, 0, 90, 0], [20, 10, 0, 0, 80, 0]]\n"
        "  times: [0.0, 1.0]\n  cycle_time: 2.0\n"
    )
    argv = ["--duration", "2.1", "--realtime-rate", "0", "--port", "0", "--path", str(path_file)]
    assert demo.main(parse(argv)) == 0
    assert "1 full cycles, path parameter tau = 0.100 s" in capsys.readouterr().out
