"""Meshcat drawing of humans (limbs as their polytopes) and of predicted occupancy.

Plain functions draw one set of convex bodies at a Meshcat path; the
``HumanOccupancyVisualizer`` system calls them at the sensor rate for a live
view. Colours are per limb, the same for a limb's true body (opaque) and its
predicted occupancy (translucent), so a viewer can tell which swept volume
belongs to which limb. The HTML replay (``hrc_drake.replay``) reuses the same
functions.
"""

import zlib
from collections.abc import Iterable, Mapping

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat, MeshcatParams, Rgba
from pydrake.systems.framework import LeafSystem
from scipy.spatial import ConvexHull, QhullError

from hrc_drake.human.polytope import Occupancy, Polytope
from hrc_drake.human.poses import HumanConfigurations

_PALETTE = (
    (0.90, 0.30, 0.25),
    (0.20, 0.55, 0.90),
    (0.30, 0.75, 0.35),
    (0.95, 0.65, 0.15),
    (0.60, 0.35, 0.80),
    (0.10, 0.75, 0.75),
    (0.85, 0.40, 0.65),
    (0.55, 0.55, 0.20),
)
OBSTACLE_RGBA = Rgba(0.55, 0.55, 0.55, 0.6)
PREDICTION_ALPHA = 0.25
SLICE_ALPHA = 0.12
BODY_ALPHA = 0.9


_PROCESS_MESHCATS: dict = {}


def start_meshcat(host: str = "localhost", port: int | None = None) -> Meshcat:
    """This process's Meshcat on ``host`` (and ``port``; None: Drake's first free one from
    7000), made at the first call and kept until the process exits: a notebook cell that
    calls it again gets the same viewer (``Delete()`` clears its scene).

    Drake aborts the process when a Meshcat is destroyed outside the thread that made it,
    and a Diagram drawing into one holds it in reference cycles. A cell re-run that made a
    new Meshcat left the old one's last references in such cycles, and a collection in
    another thread (ipykernel's run Python too) then killed the kernel
    (``meshcat.cc:817 IsThread(main_thread_id_)``). Kept here, none is freed before exit.
    """
    key = (host, port)
    if key not in _PROCESS_MESHCATS:
        params = MeshcatParams(host=host) if port is None else MeshcatParams(host=host, port=port)
        _PROCESS_MESHCATS[key] = Meshcat(params)
    return _PROCESS_MESHCATS[key]


def limb_rgb(limb: str) -> tuple:
    """A fixed colour per limb name (stable across runs and processes)."""
    return _PALETTE[zlib.crc32(limb.encode()) % len(_PALETTE)]


def limb_rgba(limb: str, alpha: float) -> Rgba:
    return Rgba(*limb_rgb(limb), alpha)


def hull_mesh(vertices: np.ndarray, faces: np.ndarray | None = None):
    """Triangles of the convex hull of ``vertices``: ``(points (n,3), faces (f,3))``.

    Uses ``faces`` when given; flat or degenerate point sets are joggled so they
    still draw. Returns ``None`` for fewer than 3 points, which cannot be drawn.
    """
    points = np.asarray(vertices, dtype=float).reshape(-1, 3)
    if faces is not None and len(faces):
        return points, np.asarray(faces, dtype=np.int32).reshape(-1, 3)
    if len(points) < 3:
        return None
    try:
        hull = ConvexHull(points)
    except QhullError:
        hull = ConvexHull(points, qhull_options="QJ")
    return points, hull.simplices.astype(np.int32)


def draw_mesh(meshcat: Meshcat, path: str, mesh, rgba: Rgba) -> bool:
    """Set ``path`` to the triangle mesh ``mesh`` (from ``hull_mesh``); False if none."""
    if mesh is None:
        return False
    points, faces = mesh
    meshcat.SetTriangleMesh(path, np.asfortranarray(points.T), np.asfortranarray(faces.T), rgba)
    return True


def draw_body(meshcat: Meshcat, path: str, limb_vertices: Mapping[str, np.ndarray]) -> list:
    """Draw one human's limbs (``HumanModel.limb_vertices``) below ``path``."""
    drawn = []
    for limb, vertices in limb_vertices.items():
        if draw_mesh(meshcat, f"{path}/{limb}", hull_mesh(vertices), limb_rgba(limb, BODY_ALPHA)):
            drawn.append(f"{path}/{limb}")
    return drawn


def draw_polytopes(meshcat: Meshcat, path: str, polytopes: Iterable[Polytope],
                   alpha: float = PREDICTION_ALPHA) -> list:
    """Draw predicted polytopes below ``path``, one child per polytope, coloured by limb."""
    drawn = []
    for index, polytope in enumerate(polytopes):
        child = f"{path}/{polytope_name(polytope, index)}"
        if polytope.human is None:
            rgba = OBSTACLE_RGBA
        else:
            rgba = limb_rgba(polytope.limb, alpha)
        if draw_mesh(meshcat, child, hull_mesh(polytope.vertices, polytope.faces), rgba):
            drawn.append(child)
    return drawn


def polytope_name(polytope: Polytope, index: int) -> str:
    owner = "cell" if polytope.human is None else f"human_{polytope.human}"
    return f"{owner}_{polytope.limb}_{index}"


class HumanOccupancyVisualizer(LeafSystem):
    """Draws the measured humans and their predicted occupancy in Meshcat.

    Publishes every ``period`` (the sensor period: nothing changes faster).
    Paths no longer drawn (a human left, fewer polytopes) are deleted. The
    bodies are drawn from ``measured_configurations`` through ``model.limb_vertices``: in
    simulation that is the sensor's (delayed) view, in a cell the tracker's.
    The whole horizon's occupancy is drawn at ``{prefix}/occupancy``; with
    ``draw_slices`` the earlier time slices too, each in its own folder
    ``{prefix}/occupancy_slices/slice_<k>`` (fainter; toggle them in Meshcat's tree).

    .. pydrake_system::

        name: HumanOccupancyVisualizer
        input_ports:
        - measured_configurations
        - occupancy
    """

    def __init__(self, meshcat: Meshcat, model, period: float, prefix: str = "hrc",
                 draw_slices: bool = True):
        super().__init__()
        self._meshcat = meshcat
        self._draw_slices = draw_slices
        self._model = model
        self._prefix = prefix
        self._drawn: set = set()
        self.DeclareAbstractInputPort("measured_configurations",
                                      AbstractValue.Make(HumanConfigurations()))
        self.DeclareAbstractInputPort("occupancy", AbstractValue.Make(Occupancy()))
        self.DeclarePeriodicPublishEvent(period, 0.0, self._draw)
        self.DeclareForcedPublishEvent(self._draw)

    def _draw(self, context):
        poses = self.get_input_port(0).Eval(context)
        occupancy = self.get_input_port(1).Eval(context)
        drawn = []
        if poses.valid:
            for human, p in zip(poses.ids, poses.configurations, strict=True):
                path = f"{self._prefix}/humans/{human}"
                drawn += draw_body(self._meshcat, path, self._model.limb_vertices(p))
        if occupancy.valid:
            human_polytopes = [p for p in occupancy.polytopes if p.human is not None]
            drawn += draw_polytopes(self._meshcat, f"{self._prefix}/occupancy", human_polytopes)
            earlier = occupancy.slices[:-1] if self._draw_slices else ()
            for k, layer in enumerate(earlier):
                polytopes = [p for p in layer.polytopes if p.human is not None]
                drawn += draw_polytopes(self._meshcat, f"{self._prefix}/occupancy_slices/"
                                        f"slice_{k}", polytopes, SLICE_ALPHA)
        for stale in self._drawn.difference(drawn):
            self._meshcat.Delete(stale)
        self._drawn = set(drawn)
