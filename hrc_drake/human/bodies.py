"""One human model per distinct body and margin, built once and reused (30 Hz predictions)."""

import math
from collections import OrderedDict
from dataclasses import astuple

from hrc_drake.human.model import BodyDimensions, HumanModel

MARGIN_STEP = 0.01
"""Margins are rounded UP to this step (m): a slightly larger limb, and few distinct models."""


def quantized_margin(margin: float) -> float:
    """``margin`` rounded up to a multiple of :data:`MARGIN_STEP` (never down: it covers it)."""
    steps = math.ceil(float(margin) / MARGIN_STEP)
    return max(steps, 0) * MARGIN_STEP


class ModelCache:
    """Human models keyed by (body dimensions, margin); the least recently used dropped past
    ``size``. ``base`` gives the rate limits and the fallback body (a ``None`` body)."""

    def __init__(self, base: HumanModel, size: int = 32):
        if size < 1:
            raise ValueError(f"size must be >= 1, got {size!r}")
        self.base = base
        self._size = size
        self._models = OrderedDict()

    def model(self, body: BodyDimensions | None, margin: float) -> HumanModel:
        margin = quantized_margin(margin)
        dimensions = self.base.dimensions if body is None else body
        if margin == 0.0 and dimensions == self.base.dimensions:
            return self.base
        key = (astuple(dimensions), margin)
        model = self._models.get(key)
        if model is None:
            model = HumanModel(dimensions, self.base.limits, margin)
            self._models[key] = model
            if len(self._models) > self._size:
                self._models.popitem(last=False)
        self._models.move_to_end(key)
        return model
