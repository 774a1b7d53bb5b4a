"""A self-contained HTML replay of a run: robot, worker and predicted occupancy.

Meshcat's recordings keep transforms and properties over time, but not
geometry that changes. The robot's links are rigid, so ``MeshcatVisualizer``
records their poses. The worker's limbs are rigid boxes too: each is drawn
once in its own frame (``HumanModel.local_limbs``) and its pose, recovered from
``limb_vertices`` at every frame, is recorded. The predicted polytopes change
shape, so each distinct one (at ``rate``, a few Hz; a prediction that did not
change reuses the previous frame's) is created once, up front, under its own
path, and the recording switches its ``visible`` property on for its frames
and off otherwise. Few objects keep the page light: a browser builds every
one of them when it opens the file. ``Meshcat.StaticHtml()`` bundles the
viewer, the scene and the animation into one file that opens with no server.
"""

import gc
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from hrc_drake.human.polytope import Polytope
from hrc_drake.robot.irb140 import add_irb140
from hrc_drake.visualization import BODY_ALPHA, draw_mesh, draw_polytopes, hull_mesh, limb_rgba

CAMERA_POSITION = np.array([3.2, -4.2, 2.4])
CAMERA_TARGET = np.array([2.2, 0.0, 0.5])
"""The replay's initial view: the cell and the worker's way in from the door, from the side."""


def frame_indices(times: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame times on a ``1 / rate`` grid over the log, and the log row of each."""
    times = np.asarray(times, dtype=float)
    frame_times = np.arange(0.0, times[-1] + 1e-9, 1.0 / rate)
    rows = np.clip(np.searchsorted(times, frame_times - 1e-9), 0, len(times) - 1)
    return frame_times, rows


def rigid_pose(local: np.ndarray, world: np.ndarray) -> RigidTransform:
    """The rigid transform taking the points ``local`` (n, 3) onto ``world`` (Kabsch)."""
    local_centre, world_centre = local.mean(axis=0), world.mean(axis=0)
    u, _, vt = np.linalg.svd((local - local_centre).T @ (world - world_centre))
    sign = np.sign(np.linalg.det(vt.T @ u.T))
    rotation = vt.T @ np.diag([1.0, 1.0, sign]) @ u.T
    return RigidTransform(RotationMatrix(rotation), world_centre - rotation @ local_centre)


def _same_polytopes(a: Sequence[Polytope], b: Sequence[Polytope]) -> bool:
    return len(a) == len(b) and all(
        p.limb == q.limb
        and p.vertices.shape == q.vertices.shape
        and np.array_equal(p.vertices, q.vertices)
        for p, q in zip(a, b, strict=True)
    )


def record_replay(
    meshcat: Meshcat,
    times: np.ndarray,
    q: np.ndarray,
    human_configurations: np.ndarray,
    model,
    occupancy_frames: Sequence[tuple[float, Sequence[Polytope]]] = (),
    static_obstacles: Sequence[Polytope] = (),
    rate: float = 5.0,
) -> None:
    """Record the run into ``meshcat``'s animation (call ``StaticHtml()`` after).

    ``times`` (n,), ``q`` (n, 6) and ``human_configurations`` (n, k, 12) are
    the log rows; ``occupancy_frames`` are ``(time, polytopes)`` snapshots of
    the predicted occupancy; each frame shows the latest one at its time.

    The recording's Diagram and its ``MeshcatVisualizer`` hold ``meshcat`` in
    reference cycles, which the garbage collector frees in whatever thread it
    happens to run (Dask's event loop, a simulated controller's thread). Drake
    aborts the process when a Meshcat is destroyed outside the thread that made
    it, so the cycles are collected here, before returning.
    """
    _record(meshcat, times, q, human_configurations, model, occupancy_frames,
            static_obstacles, rate)
    gc.collect()


def _record(meshcat, times, q, human_configurations, model, occupancy_frames,
            static_obstacles, rate) -> None:
    """`record_replay`'s recording, in a frame of its own (its Diagram is garbage after)."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    add_irb140(plant)
    plant.Finalize()
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=1.0 / rate)
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    visualizer_context = visualizer.GetMyContextFromRoot(context)
    draw_polytopes(meshcat, "cell", static_obstacles)
    meshcat.SetCameraPose(CAMERA_POSITION, CAMERA_TARGET)

    frame_times, rows = frame_indices(times, rate)
    humans = human_configurations.shape[1]
    for human in range(humans):
        for limb, vertices in model.local_limbs.items():
            rgba = limb_rgba(limb, BODY_ALPHA)
            draw_mesh(meshcat, f"humans/{human}/{limb}", hull_mesh(vertices), rgba)

    # Distinct predictions, each drawn once; `shown[j]` is the one frame j shows.
    snapshot_times = np.array([t for t, _ in occupancy_frames])
    drawn: list[str] = []
    shown: list[int] = []
    previous: Sequence[Polytope] | None = None
    for t in frame_times:
        latest = int(np.searchsorted(snapshot_times, t + 1e-9)) - 1 if len(snapshot_times) else -1
        polytopes = (
            [p for p in occupancy_frames[latest][1] if p.human is not None] if latest >= 0 else []
        )
        if previous is None or not _same_polytopes(polytopes, previous):
            path = f"occupancy/{len(drawn)}"
            draw_polytopes(meshcat, path, polytopes)
            drawn.append(path)
            previous = polytopes
        shown.append(len(drawn) - 1)

    visualizer.StartRecording(set_transforms_while_recording=False)
    for j, (t, row) in enumerate(zip(frame_times, rows, strict=True)):
        context.SetTime(t)
        plant.SetPositions(plant_context, q[row])
        visualizer.ForcedPublish(visualizer_context)
        for human, p in enumerate(human_configurations[row]):
            for limb, world in model.limb_vertices(p).items():
                pose = rigid_pose(model.local_limbs[limb], world)
                meshcat.SetTransform(f"humans/{human}/{limb}", pose, t)
        current = shown[j]
        if j == 0 or shown[j - 1] != current:
            meshcat.SetProperty(drawn[current], "visible", True, t)
            if j > 0:
                meshcat.SetProperty(drawn[shown[j - 1]], "visible", False, t)
    for index, path in enumerate(drawn):
        if index != shown[0]:
            meshcat.SetProperty(path, "visible", False, 0.0)
    visualizer.StopRecording()
    visualizer.PublishRecording()


def write_replay_html(
    path: Path,
    log: Mapping[str, np.ndarray],
    model,
    occupancy_frames: Sequence[tuple[float, Sequence[Polytope]]] = (),
    static_obstacles: Sequence[Polytope] = (),
    rate: float = 5.0,
) -> Path:
    """Write ``path`` (an HTML file) from a run log (``hrc_drake.systems.run_logger``).

    ``log`` needs ``time`` (n,), ``q`` (n, 6) and ``human_configurations``
    (n, k, 12).
    """
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    record_replay(
        meshcat,
        log["time"],
        log["q"],
        log["human_configurations"],
        model,
        occupancy_frames,
        static_obstacles,
        rate,
    )
    path = Path(path)
    path.write_text(inline_commands(meshcat.StaticHtml()), encoding="utf-8")
    return path


_FETCH_COMMAND = re.compile(
    r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)\s*'
    r"\.then\(res => res\.arrayBuffer\(\)\)\s*"
    r"\.then\(buffer => viewer\.handle_command_bytearray\(new Uint8Array\(buffer\)\)\);"
)
_DECODE = (
    "function hrcDecode(text) { const raw = atob(text); const bytes = new Uint8Array(raw.length);"
    " for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i); return bytes; }\n"
)


def inline_commands(html: str) -> str:
    """Replay Meshcat's scene commands synchronously, in order, as the page loads.

    ``StaticHtml()`` hands each command to the viewer through its own
    ``fetch`` of a ``data:`` URL; with a thousand commands a browser spends
    minutes on those fetches. Decoding the same base64 in place is instant.
    A page in another format is returned unchanged (it still works, slower).
    """
    count = 0

    def decode(match: re.Match) -> str:
        nonlocal count
        count += 1
        prefix = _DECODE if count == 1 else ""
        return f'{prefix}viewer.handle_command_bytearray(hrcDecode("{match.group(1)}"));'

    return _FETCH_COMMAND.sub(decode, html)
