"""The shipped recordings of real people (``models/recordings/real/``, CMU motion capture).

``real_recording(name)`` gives one clip as canonical world keypoints, z up,
in metres, at the clip's 30 Hz; the README next to the files names their
source and licence.
"""

from dataclasses import dataclass

import numpy as np

from hrc_drake.paths import model_file
from hrc_drake.tracking.asf_amc import INCH
from hrc_drake.tracking.bvh import BvhMotion, bvh_keypoints, read_bvh

REAL_RECORDINGS = {
    "walk": "recordings/real/cmu_07_01_walk.bvh",
    "turn": "recordings/real/cmu_16_30_turn.bvh",
    "reach": "recordings/real/cmu_14_07_reach.bvh",
    "sweep": "recordings/real/cmu_13_24_sweep.bvh",
}
"""Short name -> file below ``models/``."""
CMU_LENGTH_UNIT = 0.45
"""CMU lengths are inches divided by this (``:units length 0.45``)."""
CMU_METRES_PER_UNIT = INCH / CMU_LENGTH_UNIT


@dataclass(frozen=True)
class RealRecording:
    name: str
    frames: list  # per frame: canonical name -> (3,) world position (m)
    frame_time: float  # s
    motion: BvhMotion

    def bone_length(self, joint: str) -> float:
        """Length (m) of the bone ending at BVH ``joint`` (its OFFSET): the clip's own skeleton."""
        for item in self.motion.joints:
            if item.name == joint:
                return float(np.linalg.norm(item.offset)) * CMU_METRES_PER_UNIT
        raise KeyError(joint)


def real_recording(name: str) -> RealRecording:
    if name not in REAL_RECORDINGS:
        raise ValueError(f"unknown recording {name!r}; one of {sorted(REAL_RECORDINGS)}")
    motion = read_bvh(model_file(REAL_RECORDINGS[name]))
    frames = bvh_keypoints(motion, scale=CMU_METRES_PER_UNIT)
    return RealRecording(name, frames, motion.frame_time, motion)
