"""Unprojection, rigid transforms and z-buffered reprojection (paper eqs. 1-3), vectorized.

Point arrays are (N,3) float64 in metres and colors (N,C) uint8, C <= 4 (RGB, or RGB and a
mask channel: whatever travels with the points). The functions here return both
column-major (each coordinate contiguous), which keeps every step a contiguous pass over memory;
numpy and Open3D accept either layout.
"""

from __future__ import annotations

import sys
from functools import lru_cache

import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.geometry.camera import Camera

MM_PER_M = 1000.0

if sys.byteorder != "little":  # the z-buffer packs depth and color into one little-endian word
    raise ImportError("depth_denoise.geometry needs a little-endian machine")


def valid_depth(depth: np.ndarray) -> np.ndarray:
    """Bool array of depth's shape: finite, positive depth (0 and NaN both mean invalid)."""
    return np.isfinite(depth) & (depth > 0)


@lru_cache(maxsize=4)
def pixel_rays(camera: Camera) -> np.ndarray:
    """(3, H*W) ray of every pixel, row-major, scaled to z = 1: (x/z, y/z, 1)."""
    x = (np.arange(camera.width) - camera.cx) / camera.fx
    y = (np.arange(camera.height) - camera.cy) / camera.fy
    return np.stack([np.tile(x, camera.height), np.repeat(y, camera.width), np.ones(camera.width * camera.height)])


def unproject(
    depth: np.ndarray, camera: Camera, rgb: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """Lift valid pixels to 3D camera coordinates (x = (u - cx) z / fx, y = (v - cy) z / fy).

    depth: (H,W) in mm (0 or NaN invalid); rgb: optional (H,W,C) uint8.
    Returns points (N,3) float64 in metres and colors (N,C) uint8 (None without rgb), one row per
    valid pixel in row-major order, so `np.flatnonzero(valid_depth(depth))` gives their pixels.
    """
    if depth.shape != camera.shape:
        raise InputError(f"depth has shape {depth.shape}, camera expects {camera.shape}")
    flat = depth.reshape(-1)
    valid = valid_depth(flat)
    rays = pixel_rays(camera)
    points = np.empty((3, np.count_nonzero(valid)))
    z = points[2]
    z[:] = flat[valid]
    z /= MM_PER_M
    np.multiply(rays[0, valid], z, out=points[0])
    np.multiply(rays[1, valid], z, out=points[1])
    if rgb is None:
        return points.T, None
    flat_rgb = _check_rgb(rgb, depth.shape).reshape(-1, rgb.shape[2])
    return points.T, np.stack([flat_rgb[:, channel][valid] for channel in range(rgb.shape[2])]).T


def transform(points: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Apply the 4x4 rigid transform T to points (N,3); same units as T's translation."""
    moved = T[:3, :3] @ points.T
    moved += T[:3, 3:4]
    return moved.T


def reproject(
    points: np.ndarray,
    colors: np.ndarray | None,
    camera: Camera,
    T: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Render points (N,3) in metres into `camera` with a z-buffer: the nearest point wins a pixel.

    T: optional 4x4 transform from the points' frame to the camera's, fused into the projection
    (the same as `reproject(transform(points, T), colors, camera)`).
    Returns depth (H,W) float32 in mm, NaN where no point lands, and with colors (N,C) uint8 the
    colors (H,W,C) uint8 of the winning points (0 elsewhere), else None.
    """
    pose = np.eye(4) if T is None else T
    image = (MM_PER_M * camera.matrix @ pose[:3, :3]) @ points.T
    image += MM_PER_M * camera.matrix @ pose[:3, 3:4]
    depth, packed = _rasterize(image.astype(np.float32), camera, None if colors is None else _pack(colors))
    return depth, None if colors is None else _unpack(packed, camera.shape, colors.shape[1])


@lru_cache(maxsize=2)
def _warp_rays(source: Camera, target: Camera, T_bytes: bytes) -> tuple[np.ndarray, np.ndarray]:
    """K_target R applied to every source pixel's ray (3, H*W) float32, and K_target t in mm (3,)."""
    T = np.frombuffer(T_bytes).reshape(4, 4)
    rays = (target.matrix @ T[:3, :3]).astype(np.float32) @ _pixel_rays32(source)
    return rays, (MM_PER_M * target.matrix @ T[:3, 3]).astype(np.float32)


@lru_cache(maxsize=4)
def _pixel_rays32(camera: Camera) -> np.ndarray:
    """`pixel_rays` in float32, for the warp's float32 pass."""
    return pixel_rays(camera).astype(np.float32)


def warp(
    depth: np.ndarray, source: Camera, target: Camera, T: np.ndarray, rgb: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """Unproject depth (H,W) mm seen by `source`, move it by the 4x4 T (source → target frame,
    metres) and reproject into `target`: `reproject(*unproject(depth, source, rgb), target, T=T)`
    in one float32 pass, with the per-pixel rays cached. Returns target depth (mm, NaN) and rgb."""
    if depth.shape != source.shape:
        raise InputError(f"depth has shape {depth.shape}, camera expects {source.shape}")
    rays, offset = _warp_rays(source, target, np.ascontiguousarray(T, dtype=np.float64).tobytes())
    flat = depth.reshape(-1)
    z = np.where(valid_depth(flat), flat, np.float32(np.nan)).astype(np.float32, copy=False)
    image = rays * z
    image += offset[:, None]
    payload = None if rgb is None else _pack(_check_rgb(rgb, depth.shape).reshape(-1, rgb.shape[2]))
    depth, packed = _rasterize(image, target, payload)
    return depth, None if rgb is None else _unpack(packed, target.shape, rgb.shape[2])


def _check_rgb(rgb: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    if rgb.ndim != 3 or rgb.shape[:2] != shape or not 1 <= rgb.shape[2] <= 4 or rgb.dtype != np.uint8:
        raise InputError(f"colors must be (H,W,C<=4) uint8 matching depth {shape}, got {rgb.shape} {rgb.dtype}")
    return rgb


def _pack(colors: np.ndarray) -> np.ndarray:
    """(N,C) uint8, C <= 4 → (N,) uint32, one byte per channel (little-endian order)."""
    if colors.ndim != 2 or not 1 <= colors.shape[1] <= 4:
        raise InputError(f"colors must be (N,C<=4) uint8, got shape {colors.shape}")
    packed = np.zeros(colors.shape[0], dtype=np.uint32)
    channels = packed.view(np.uint8).reshape(-1, 4)
    for channel in range(colors.shape[1]):
        channels[:, channel] = colors[:, channel]
    return packed


def _unpack(packed: np.ndarray, shape: tuple[int, int], count: int) -> np.ndarray:
    """(H*W,) uint32 from `_pack` → (H,W,count) uint8."""
    channels = packed.view(np.uint8).reshape(*shape, 4)
    rgb = np.empty((*shape, count), dtype=np.uint8)
    for channel in range(count):
        rgb[..., channel] = channels[..., channel]
    return rgb


_EMPTY = np.uint64(0xFFFF_FFFF_FFFF_FFFF)


def _rasterize(
    image: np.ndarray, camera: Camera, payload: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray | None]:
    """Z-buffer homogeneous image coordinates (3,N) float32 = (u z, v z, z), z in mm (overwritten;
    NaN rows are dropped), carrying a packed color (N,) uint32 per point.

    Each point's key is its depth's float32 bits (monotonic for positive floats) above its 32-bit
    color, so one `np.minimum.at` keeps the nearest point and its color together (ties go to the
    smaller color: deterministic). Points outside the image go to one extra, discarded pixel.
    Returns depth (H,W) float32 mm (NaN where empty) and the winners' packed colors (H*W,)
    uint32 (0 where empty), or None.
    """
    num_pixels = camera.height * camera.width
    if num_pixels >= 2**24:
        raise InputError(f"a {camera.width}x{camera.height} image is too large to rasterize in float32")
    u, v, z = image
    with np.errstate(divide="ignore", invalid="ignore"):
        u /= z
        v /= z
    np.rint(u, out=u)
    np.rint(v, out=v)
    inside = (z > 0) & (u >= 0) & (u < camera.width) & (v >= 0) & (v < camera.height)
    v *= camera.width
    v += u
    np.copyto(v, num_pixels, where=~inside)
    pixels = v.astype(np.intp)
    keys = np.empty(z.size, dtype=np.uint64)
    halves = keys.view(np.uint32).reshape(-1, 2)  # little-endian: [low, high] words
    halves[:, 1] = z.view(np.uint32)
    halves[:, 0] = 0 if payload is None else payload
    zbuffer = np.full(num_pixels + 1, _EMPTY)
    np.minimum.at(zbuffer, pixels, keys)
    zbuffer = zbuffer[:num_pixels]
    empty = zbuffer == _EMPTY
    depth = (zbuffer >> np.uint64(32)).astype(np.uint32).view(np.float32).reshape(camera.shape)
    depth.reshape(-1)[empty] = np.nan
    if payload is None:
        return depth, None
    colors = zbuffer.astype(np.uint32)
    colors[empty] = 0
    return depth, colors


def overlap_box(
    source: Camera, target: Camera, T: np.ndarray, depth_range_m: tuple[float, float]
) -> tuple[int, int, int, int]:
    """The pixels `(u0, v0, width, height)` of `target` that `source` also sees at every depth in
    `depth_range_m` (metres): the box inside the source image's corners projected through T."""
    near, far = depth_range_m
    if not 0 < near <= far:
        raise InputError(f"overlap depth range must satisfy 0 < near <= far, got {depth_range_m}")
    corners = np.array([[-0.5, -0.5], [source.width - 0.5, -0.5], [-0.5, source.height - 0.5],
                        [source.width - 0.5, source.height - 0.5]])
    rays = source.lift(corners[:, 0], corners[:, 1], 1.0)
    image = target.matrix @ transform(np.concatenate([rays * near, rays * far]), T).T
    u, v = image[:2] / image[2]
    left, right = max(u[[0, 2, 4, 6]].max(), -0.5), min(u[[1, 3, 5, 7]].min(), target.width - 0.5)
    top, bottom = max(v[[0, 1, 4, 5]].max(), -0.5), min(v[[2, 3, 6, 7]].min(), target.height - 0.5)
    u0, v0 = int(np.ceil(left + 0.5)), int(np.ceil(top + 0.5))
    u1, v1 = int(np.floor(right + 0.5)), int(np.floor(bottom + 0.5))
    if u1 <= u0 or v1 <= v0:
        raise InputError("the two cameras' views do not overlap at the configured depth range")
    return u0, v0, u1 - u0, v1 - v0


def _nearest_neighbour_depth(depth: np.ndarray) -> np.ndarray:
    """(H,W): the smallest finite depth among each pixel's 8 neighbours (inf where none); only
    the bounding box of the finite pixels is searched."""
    nearest = np.full(depth.shape, np.inf, dtype=depth.dtype)
    rows, cols = np.nonzero(np.isfinite(depth).any(axis=1)), np.nonzero(np.isfinite(depth).any(axis=0))
    if not rows[0].size:
        return nearest
    top, bottom = max(rows[0][0] - 1, 0), min(rows[0][-1] + 2, depth.shape[0])
    left, right = max(cols[0][0] - 1, 0), min(cols[0][-1] + 2, depth.shape[1])
    box = depth[top:bottom, left:right]
    height, width = box.shape
    padded = np.pad(np.where(np.isfinite(box), box, np.inf), 1, constant_values=np.inf)
    out = nearest[top:bottom, left:right]
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dy or dx:
                np.minimum(out, padded[1 + dy : 1 + dy + height, 1 + dx : 1 + dx + width], out=out)
    return nearest


def warp_within(
    depth: np.ndarray, source: Camera, target: Camera, T: np.ndarray, colors: np.ndarray | None = None,
    tolerance: float = 0.02,
) -> tuple[np.ndarray, np.ndarray | None]:
    """`warp` the depth image (H,W) mm of `source` by the rigid T (4x4, metres) into `target`
    (the same camera, or `source` a crop of it), without the holes forward splatting leaves where
    the surface comes nearer: an empty pixel beside rendered ones is looked up backwards (its
    neighbours' depth, through T⁻¹, into the source image) and takes that source pixel when its
    depth agrees within `tolerance` (relative). Holes of the source itself stay holes."""
    moved, moved_colors = warp(depth, source, target, T, colors)
    nearest = _nearest_neighbour_depth(moved)
    rows, cols = np.nonzero(np.isnan(moved) & np.isfinite(nearest))
    if rows.size == 0:
        return moved, moved_colors
    z = nearest[rows, cols].astype(np.float64) / MM_PER_M
    guess = target.lift(cols, rows, z)
    back = transform(guess, np.linalg.inv(T))
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = np.rint(source.project(back))
    inside = (back[:, 2] > 0) & (u >= 0) & (u < source.width) & (v >= 0) & (v < source.height)
    u, v = u.astype(np.intp)[inside], v.astype(np.intp)[inside]
    rows, cols, back = rows[inside], cols[inside], back[inside]
    found = depth[v, u].astype(np.float64) / MM_PER_M
    agrees = valid_depth(found) & (np.abs(found - back[:, 2]) < tolerance * back[:, 2])
    rows, cols, u, v, found = rows[agrees], cols[agrees], u[agrees], v[agrees], found[agrees]
    moved[rows, cols] = (transform(source.lift(u, v, found), T)[:, 2] * MM_PER_M).astype(np.float32)
    if moved_colors is not None:
        moved_colors[rows, cols] = colors[v, u]
    return moved, moved_colors
