"""An environment: distant light arriving from every direction, as six
cube faces of linear radiance, turned about +Y and scaled as it is drawn.
The renderer bakes it once into what image-based lighting reads (see
:mod:`demoengine.render.environment`); the faces are frozen, so a baked
environment cannot go stale (make a new one to change the light)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..geometry.environments import barn_radiance, sky_radiance, studio_radiance
from ..geometry.cubemap import equirect_to_cube, face_directions
from ..params import check_fields, param_field

#: The procedural environments by name.
PROCEDURAL = {"studio": studio_radiance, "sky": sky_radiance, "barn": barn_radiance}


#: Points a side of each texel that a procedural environment's radiance is averaged over.
PROCEDURAL_SUBSAMPLES = 4


@dataclass(eq=False)
class Environment:
    """Cube faces of radiance (6, n, n, 3), GL's face order, float32, read-only."""

    faces: np.ndarray
    name: str = "environment"
    intensity: float = param_field("float", 1.0, range=(0.0, 1e6), doc="scales the environment's radiance")
    rotation: float = param_field("float", 0.0, unit="deg", range=(-3600.0, 3600.0),
                                  doc="turns the environment about +Y, right-handed (what was at +X comes to -Z); "
                                      "-90 shows a panorama as three.js and the glTF Sample Viewer do")

    def __post_init__(self):
        faces = np.asarray(self.faces, dtype=np.float32)
        if faces.ndim == 4 and faces.shape[-1] == 4:
            faces = faces[..., :3]
        if faces.ndim != 4 or faces.shape[0] != 6 or faces.shape[1] != faces.shape[2] or faces.shape[3] != 3:
            raise ConfigError(f"environment {self.name!r}: faces of shape {faces.shape} are not (6, n, n, 3)",
                              hint="give six square RGB faces, or use Environment.from_panorama")
        if faces.shape[1] < 4 or not np.all(np.isfinite(faces)) or faces.min() < 0:
            raise ConfigError(f"environment {self.name!r}: faces must be at least 4 texels wide, finite and "
                              "not negative")
        faces = np.ascontiguousarray(faces)
        faces.flags.writeable = False
        self.faces = faces
        check_fields(self)

    @property
    def size(self) -> int:
        """Texels along a face's side."""
        return int(self.faces.shape[1])

    @classmethod
    def from_panorama(cls, image: np.ndarray, size: int | None = None, name: str = "panorama",
                      **options) -> "Environment":
        """An environment from a latitude-longitude panorama of linear RGB
        (rows, columns, 3), resampled to faces of ``size`` texels (default a
        quarter of its width, at most 512)."""
        image = np.asarray(image, dtype=np.float64)
        if image.ndim != 3 or image.shape[2] < 3:
            raise ConfigError(f"panorama {name!r} of shape {image.shape} is not an RGB image")
        size = size or int(min(512, max(4, image.shape[1] // 4)))
        return cls(equirect_to_cube(image[..., :3], size), name, **options)

    @classmethod
    def procedural(cls, kind: str, size: int = 128, **options) -> "Environment":
        """A built-in environment: ``"studio"``, ``"sky"`` or ``"barn"``, each
        texel of faces ``size`` texels wide the mean of its radiance over
        PROCEDURAL_SUBSAMPLES x PROCEDURAL_SUBSAMPLES points (a texel at its
        centre alone missed or caught the sky's one-degree sun: 6.5% too much
        sunlight at 128 texels, 22% too little at 64)."""
        if kind not in PROCEDURAL:
            raise ConfigError(f"no procedural environment {kind!r}", hint=f"choose one of {sorted(PROCEDURAL)}")
        size, k = int(size), PROCEDURAL_SUBSAMPLES
        fine = PROCEDURAL[kind](face_directions(size * k))
        return cls(fine.reshape(6, size, k, size, k, -1).mean(axis=(2, 4)), kind, **options)
