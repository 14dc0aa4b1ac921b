"""The camera side of a rendered loop: the renderer that draws a frame from the true state and
the pose estimator that reads it, built once from a :class:`~.config.LoopConfig` for both loops
(:mod:`.loop`, :mod:`.estimated`)."""

from __future__ import annotations

from ..camera import Camera
from ..errors import ConfigError
from ..estimator import EstimatorConfig, PoseEstimator
from ..geometry import VehicleGeometry
from ..render import SceneRenderer
from .config import LoopConfig

__all__ = ["camera_pipeline"]


def camera_pipeline(
    cfg: LoopConfig, camera: Camera | None, geometry: VehicleGeometry
) -> tuple[SceneRenderer, PoseEstimator]:
    """The renderer and the pose estimator of ``camera`` (else ``cfg.camera``; a
    :class:`ConfigError` without either), with ``cfg.estimator`` or the default estimator
    settings of the vehicle's ``geometry``."""
    cam = camera or cfg.camera
    if cam is None:
        raise ConfigError("vision mode needs a camera")
    est_cfg = cfg.estimator or EstimatorConfig(geometry=geometry)
    return SceneRenderer(cam, est_cfg.geometry, cfg.render), PoseEstimator(cam, est_cfg)
