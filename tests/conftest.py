"""Fixtures shared by the test modules."""

import gc

import pytest
from pydrake.geometry import Meshcat, MeshcatParams


@pytest.fixture(scope="module")
def meshcat():
    """A Meshcat on localhost for a module's tests, freed in the main thread after them.

    Drake aborts the process when a Meshcat is destroyed outside the thread that made it,
    and the Diagrams that draw into it hold it in reference cycles, which a collection in
    any thread could free (a simulated controller's, Dask's event loop): collected here.
    """
    viewer = Meshcat(MeshcatParams(host="localhost", port=0))
    yield viewer
    del viewer
    gc.collect()
