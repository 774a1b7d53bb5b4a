import numpy as np
from child_process import assert_survives_collection_in_another_thread

from hrc_drake.human import HumanModel
from hrc_drake.human.polytope import Occupancy, OccupancySlice, Polytope
from hrc_drake.human.poses import HumanConfigurations
from hrc_drake.visualization import (
    HumanOccupancyVisualizer,
    draw_body,
    draw_polytopes,
    hull_mesh,
    limb_rgb,
)


def cube(offset=(0.0, 0.0, 0.0)):
    corners = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T
    return corners + np.asarray(offset)


def test_hull_mesh_of_a_cube_is_closed():
    points, faces = hull_mesh(cube())
    assert faces.shape == (12, 3)
    # Every edge of a closed triangle mesh is shared by exactly two faces.
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)


def test_hull_mesh_handles_flat_and_tiny_sets():
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    assert hull_mesh(flat) is not None
    assert hull_mesh(np.zeros((2, 3))) is None


def test_limb_colours_are_stable_across_processes_and_distinct_for_the_arms():
    import subprocess
    import sys

    other = subprocess.run(
        [sys.executable, "-c", "from hrc_drake.visualization import limb_rgb; "
         "print(repr(limb_rgb('forearm_left')))"], capture_output=True, text=True, check=True)
    assert eval(other.stdout) == limb_rgb("forearm_left")  # hash seeds differ per process
    model = HumanModel()
    colours = {limb_rgb(limb) for limb in model.limb_vertices(np.zeros(12))}
    assert len(colours) >= 4


def test_draw_body_and_polytopes(meshcat):
    model = HumanModel()
    p = np.zeros(12)
    p[7] = p[11] = np.radians(170)
    drawn = draw_body(meshcat, "test/body", model.limb_vertices(p))
    assert len(drawn) == len(model.limb_vertices(p))
    assert all(meshcat.HasPath(path) for path in drawn)
    polytopes = [Polytope("thorax", cube(), human=0), Polytope("fence", cube((3, 0, 0)))]
    drawn = draw_polytopes(meshcat, "test/occupancy", polytopes)
    assert drawn == ["test/occupancy/human_0_thorax_0", "test/occupancy/cell_fence_1"]


def test_visualizer_system_draws_and_deletes(meshcat):
    model = HumanModel()
    standing = np.zeros(12)
    standing[[7, 11]] = np.radians(170)
    visualizer = HumanOccupancyVisualizer(meshcat, model, 0.1, prefix="sys")
    assert [visualizer.get_input_port(i).get_name() for i in range(2)] == [
        "measured_configurations",
        "occupancy",
    ]
    context = visualizer.CreateDefaultContext()
    visualizer.get_input_port(0).FixValue(
        context, HumanConfigurations(standing[None, :], np.zeros(1)))
    occupancy = Occupancy((Polytope("head", cube(), human=0),), 0.5)
    visualizer.get_input_port(1).FixValue(context, occupancy)
    visualizer.ForcedPublish(context)
    assert meshcat.HasPath("sys/humans/0/thorax")
    assert meshcat.HasPath("sys/occupancy/human_0_head_0")
    slices = tuple(OccupancySlice(0.1 * k, (Polytope("head", cube(), human=0),))
                   for k in (1, 2))
    visualizer.get_input_port(1).FixValue(context, Occupancy(slices[-1].polytopes, 0.5,
                                                             slices=slices))
    visualizer.ForcedPublish(context)
    assert meshcat.HasPath("sys/occupancy_slices/slice_0/human_0_head_0")
    assert not meshcat.HasPath("sys/occupancy_slices/slice_1")  # the last is `occupancy`
    visualizer.get_input_port(0).FixValue(context, HumanConfigurations.invalid())
    visualizer.get_input_port(1).FixValue(context, Occupancy.invalid())
    visualizer.ForcedPublish(context)
    assert not meshcat.HasPath("sys/humans/0/thorax")
    assert not meshcat.HasPath("sys/occupancy/human_0_head_0")
    assert not meshcat.HasPath("sys/occupancy_slices/slice_0/human_0_head_0")


def test_a_cell_run_again_gets_the_same_meshcat_and_the_kernel_survives():
    """`start_meshcat` called again (a notebook cell re-run) returns the viewer it made, so
    no Meshcat is left for a collection in another thread to destroy: Drake aborts the
    process then (with a new Meshcat per run this script dies, `meshcat.cc:817`). Run in a
    child process: an abort fails this test instead of the session."""
    assert_survives_collection_in_another_thread("""
import gc
from pydrake.geometry import MeshcatVisualizer, SceneGraph
from pydrake.systems.framework import DiagramBuilder
from hrc_drake.visualization import start_meshcat
gc.disable()  # only the collection in another thread may free the cycles
def cell():
    meshcat = start_meshcat(port=0)
    builder = DiagramBuilder()
    scene_graph = builder.AddSystem(SceneGraph())
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    diagram.ForcedPublish(diagram.CreateDefaultContext())
    return meshcat
first = cell()
again = cell()
assert again is first
del first, again
""")
