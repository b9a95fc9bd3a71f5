"""Camera observation model, the joint Gaussian belief, Kalman update and Riccati map
(docs/concepts/models.md#camera)."""

from rip_opt.belief.camera import Camera, Measurement, rotation
from rip_opt.belief.gaussian import Belief, check_covariance
from rip_opt.belief.riccati import block_dets, marginal_dets, riccati_map, riccati_map_blocks, update_blocks

__all__ = [
    "Belief",
    "Camera",
    "Measurement",
    "block_dets",
    "check_covariance",
    "marginal_dets",
    "riccati_map",
    "riccati_map_blocks",
    "rotation",
    "update_blocks",
]
