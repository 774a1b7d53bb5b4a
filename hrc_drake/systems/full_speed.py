"""The ``none`` speed law: the path at full speed whatever the humans do.

A reference for comparisons only (how much of the cycle there is to keep, and that the suite's
scenarios do bring the robot into the worker); ``hrc-drake run`` refuses it.
"""

from pydrake.systems.framework import BasicVector, LeafSystem


class FullSpeed(LeafSystem):
    """Constant outputs with the ports of ``SpeedScaling``: delta 1, min_distance inf,
    binding -1, -1, -1. No inputs, no state.

    .. pydrake_system::

        name: FullSpeed
        output_ports:
        - commanded_override
        - min_distance
        - binding
    """

    def __init__(self):
        super().__init__()
        for name, value in (("commanded_override", [1.0]), ("min_distance", [float("inf")]),
                            ("binding", [-1.0, -1.0, -1.0])):
            self.DeclareVectorOutputPort(name, BasicVector(len(value)), _constant(value))


def _constant(value):
    def calc(context, output):
        output.SetFromVector(value)
    return calc
