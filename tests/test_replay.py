"""The HTML replay: built from a log, opened in headless Chromium, the scene must render."""

import os
import shutil
import subprocess

import numpy as np
import pytest
from child_process import assert_survives_collection_in_another_thread
from PIL import Image

from hrc_drake.human import HumanModel
from hrc_drake.human.polytope import Polytope
from hrc_drake.replay import frame_indices, write_replay_html


def find_chromium():
    """Debian's chromium; a missing browser skips locally and fails under CI."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail("chromium is not installed (CI installs it in .ci/run)")
    pytest.skip("chromium is not installed")


def screenshot(html, out, tmp_path, size=(640, 480)):
    """Open ``html`` in headless Chromium and save a screenshot at ``out``."""
    command = [
        find_chromium(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'chromium-profile'}",
        f"--window-size={size[0]},{size[1]}",
        "--virtual-time-budget=3000",
        f"--screenshot={out}",
        html.resolve().as_uri(),
    ]
    subprocess.run(command, check=True, capture_output=True, timeout=300)
    return np.asarray(Image.open(out).convert("RGB"), dtype=float)


def rendered_geometry_fraction(pixels):
    """Share of strongly coloured pixels: Meshcat's background and grid are grey."""
    saturation = pixels.max(axis=2) - pixels.min(axis=2)
    return float(np.mean(saturation > 60.0))


def assert_scene_rendered(html, tmp_path):
    pixels = screenshot(html, tmp_path / "replay.png", tmp_path)
    assert pixels.std() > 5.0, "the replay page is blank"
    assert rendered_geometry_fraction(pixels) > 0.01, "no robot or human in the replay"


def test_frame_indices_pick_the_row_at_each_frame():
    times = np.arange(0.0, 1.0, 0.004)
    frame_times, rows = frame_indices(times, 5.0)
    np.testing.assert_allclose(frame_times, [0.0, 0.2, 0.4, 0.6, 0.8])
    np.testing.assert_allclose(times[rows], frame_times, atol=1e-9)


def synthetic_log(seconds=2.0):
    time = np.arange(0.0, seconds, 0.004)
    q = np.zeros((len(time), 6))
    q[:, 0] = 0.5 * np.sin(time)
    q[:, 4] = np.pi / 2
    humans = np.zeros((len(time), 1, 12))
    humans[:, 0, 0] = 1.6 - 0.2 * time
    humans[:, 0, 2] = np.pi
    humans[:, 0, [7, 11]] = np.radians(170)
    return {"time": time, "q": q, "human_configurations": humans}


def test_replay_opens_in_chromium_and_shows_the_scene(tmp_path):
    model = HumanModel()
    log = synthetic_log()
    snapshots = [
        (
            t,
            [
                Polytope(limb, v + [0.0, 0.0, 0.1], human=0)
                for limb, v in model.limb_vertices(log["human_configurations"][i, 0]).items()
            ],
        )
        for i, t in enumerate(log["time"])
        if i % 50 == 0
    ]
    fence = Polytope("fence", np.array(np.meshgrid([-1, -0.9], [-1, 1], [0, 1])).reshape(3, -1).T)
    html = write_replay_html(tmp_path / "replay.html", log, model, snapshots, [fence], rate=5.0)
    text = html.read_text()
    assert "<html" in text[:2000].lower()
    assert html.stat().st_size < 30e6
    # The scene commands are inlined (a thousand data: fetches take a browser minutes).
    assert "hrcDecode(" in text and 'fetch("data:application/octet-binary' not in text
    assert_scene_rendered(html, tmp_path)


def test_the_replay_leaves_no_meshcat_for_another_thread_to_destroy(tmp_path):
    """Drake aborts the process when a Meshcat dies outside the thread that made it; the
    replay's Diagram held its Meshcat in reference cycles, so a collection in another
    thread (Dask's event loop) killed a whole test run. Run in a child process: an abort
    fails this test instead of the session."""
    assert_survives_collection_in_another_thread(f"""
import gc
import numpy as np
from hrc_drake.human import HumanModel
from hrc_drake.replay import write_replay_html
gc.disable()  # only the collection in another thread may free the cycles
p = np.zeros(12)
p[[7, 11]] = np.pi
log = {{"time": np.linspace(0.0, 1.0, 11), "q": np.zeros((11, 6)),
        "human_configurations": np.tile(p, (11, 1, 1))}}
write_replay_html({str(tmp_path / "replay.html")!r}, log, HumanModel())
""")
