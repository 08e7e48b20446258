"""The target's frame: where a run ended (or deployed) relative to the target, along the track and across it.

The frame is the great circle from the entry point to the target (``[entry]`` and ``[targets]`` longitude
and latitude; Table 1: 0 deg to 12.2 deg E on the equator), on the sphere r0: ``along`` is the distance
along that circle past the target (negative short of it: -along is the range to go), ``cross`` the
distance from the circle, positive to its right.  The kernels' range trigger reads the same coordinates
(:func:`entryguide.core.deploy.target_coordinates`, from the vectors :func:`target_frame` packs).
"""
from __future__ import annotations

import math

import numpy as np

from entryguide.config.model import Setup


def dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The dot products of 3-vectors along the last axis, summed in one order (x, y, z) whatever the batch: a matrix
    product's rounding depends on its size (BLAS), and a run's stored value must not depend on its batch."""
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]


def unit_vector(lat, lon) -> np.ndarray:
    """Planet-fixed unit vectors of positions at latitude ``lat`` and longitude ``lon`` (rad), along the last axis."""
    lat, lon = np.asarray(lat, float), np.asarray(lon, float)
    return np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1)


def track_normal(setup: Setup) -> np.ndarray:
    """Unit normal, to the right, of the great circle from the entry point to the target.

    When the target is (almost) the entry point, the initial ground track's normal.
    """
    e, ta = setup.entry, setup.targets
    r_hat0 = unit_vector(math.radians(e.latitude_deg), math.radians(e.longitude_deg))
    target = unit_vector(math.radians(ta.latitude_deg), math.radians(ta.longitude_deg))
    right = np.cross(target, r_hat0)
    if np.linalg.norm(right) > 1e-9:
        return right / np.linalg.norm(right)
    lon0, chi0 = math.radians(e.longitude_deg), math.radians(e.heading_deg)
    east = np.array([-math.sin(lon0), math.cos(lon0), 0.0])
    north = np.cross(r_hat0, east)
    track = math.cos(chi0) * north + math.sin(chi0) * east
    return np.cross(track, r_hat0)


def target_frame(setup: Setup) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(e_t, t^, right): the target's unit vector, the track's direction at the target, and the track's right
    normal (t^ x e_t), planet-fixed."""
    ta = setup.targets
    target = unit_vector(math.radians(ta.latitude_deg), math.radians(ta.longitude_deg))
    right = track_normal(setup)
    along = np.cross(target, right)  # e_t x right = t^ (right = t^ x e_t, the three orthonormal)
    return target, along / np.linalg.norm(along), right


def target_coordinates_km(setup: Setup, lon_rad, lat_rad) -> tuple[np.ndarray, np.ndarray]:
    """(along, cross) of positions (lon, lat in rad) in the target frame, km: past the target along the track
    (negative: short of it) and to the track's right."""
    r0_km = setup.planet.radius_km
    p = unit_vector(lat_rad, lon_rad)
    target, along, right = target_frame(setup)
    return (r0_km * np.arctan2(dot3(p, along), dot3(p, target)),
            r0_km * np.arcsin(np.clip(dot3(p, right), -1.0, 1.0)))


def distance_to_target_km(setup: Setup, lon_rad, lat_rad) -> np.ndarray:
    """Great-circle distance from positions (lon, lat in rad) to the target on the sphere r0, km."""
    ta = setup.targets
    p = unit_vector(lat_rad, lon_rad)
    target = unit_vector(math.radians(ta.latitude_deg), math.radians(ta.longitude_deg))
    c = np.cross(p, target)
    return setup.planet.radius_km * np.arctan2(np.sqrt(dot3(c, c)), dot3(p, target))
