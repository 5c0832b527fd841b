"""Unprojection, rigid transforms and z-buffered reprojection (paper eqs. 1-3), vectorized.

Point arrays are (N,3) float64 in metres and colors (N,C) uint8, C <= 4 (RGB, or RGB and a
mask channel: whatever travels with the points). The functions here return both
column-major (each coordinate contiguous), which keeps every step a contiguous pass over memory;
numpy and Open3D accept either layout.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit

from depth_denoise.errors import InputError
from depth_denoise.geometry.camera import Camera

MM_PER_M = 1000.0
#: neighbours in the source image within this relative depth of a point lie on its surface
SURFACE_CONTINUITY = 0.02
#: `warp_surface`: a 2x2 block of source pixels is a surface unless it would be seen at less than this
#: angle (degrees) to the line of sight: a depth step, space the source did not see
GRAZING_DEG = 3.0


def valid_depth(depth: np.ndarray) -> np.ndarray:
    """Bool array of depth's shape: finite, positive depth (0 and NaN both mean invalid)."""
    return np.isfinite(depth) & (depth > 0)


def zero_filled(depth: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """float32 copy of `depth` with 0 where `valid` (bool, depth's shape) is False; a copy and
    `np.copyto`, since `np.where` at a frame's size costs several times more."""
    filled = depth.astype(np.float32)
    np.copyto(filled, 0, where=~valid)
    return filled


@lru_cache(maxsize=4)
def pixel_rays(camera: Camera, dtype: type = np.float64) -> np.ndarray:
    """(3, H*W) ray of every pixel, row-major, scaled to z = 1: (x/z, y/z, 1), in `dtype` (computed
    in float64)."""
    rays = np.empty((3, camera.height, camera.width), dtype)
    rays[0] = (np.arange(camera.width) - camera.cx) / camera.fx
    rays[1] = ((np.arange(camera.height) - camera.cy) / camera.fy)[:, None]
    rays[2] = 1.0
    return rays.reshape(3, -1)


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
    if colors is not None and (colors.ndim != 2 or len(colors) != len(points)):
        raise InputError(f"colors must be (N,C) with N = {len(points)} points, got shape {colors.shape}")
    pose = np.eye(4) if T is None else T
    image = (MM_PER_M * camera.matrix @ pose[:3, :3]) @ points.T
    image += MM_PER_M * camera.matrix @ pose[:3, 3:4]
    image = np.ascontiguousarray(image, dtype=np.float32)
    ones, zero = np.ones(len(points), np.float32), np.zeros(3, np.float32)
    winners = _rasterize(image, ones, zero, camera)
    depth = np.full(camera.width * camera.height, np.nan, dtype=np.float32)
    depth[winners >= 0] = image[2, winners[winners >= 0]]
    return depth.reshape(camera.shape), None if colors is None else _gather(colors, winners, camera.shape)


@lru_cache(maxsize=2)
def _warp_rays(source: Camera, target: Camera, T_bytes: bytes) -> tuple[np.ndarray, np.ndarray]:
    """K_target R applied to every source pixel's ray (3, H*W) float32, and K_target t in mm (3,)."""
    T = np.frombuffer(T_bytes).reshape(4, 4)
    rays = (target.matrix @ T[:3, :3]).astype(np.float32) @ pixel_rays(source, np.float32)
    return rays, (MM_PER_M * target.matrix @ T[:3, 3]).astype(np.float32)


def warp(
    depth: np.ndarray, source: Camera, target: Camera, T: np.ndarray, rgb: np.ndarray | None = None,
    continuity: float = SURFACE_CONTINUITY,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Unproject depth (H,W) mm seen by `source`, move it by the 4x4 T (source → target frame,
    metres) and reproject into `target`, in one float32 pass with the per-pixel rays cached.

    Each target pixel gets the depth of the front surface at the pixel's centre: the z-buffer
    picks the nearest point landing in the pixel, and its depth is carried to the centre along
    the surface's local gradient, found from the point's neighbours in the source image (those
    within `continuity`, relative, in depth: the same surface). Without that, the nearest point of
    each footprint biases the depth towards the camera by up to half a pixel's depth slope. A
    point without such neighbours keeps its own depth. Returns target depth (mm, NaN) and rgb of
    the winning points."""
    if depth.shape != source.shape:
        raise InputError(f"depth has shape {depth.shape}, camera expects {source.shape}")
    rays, offset = _warp_rays(source, target, np.ascontiguousarray(T, dtype=np.float64).tobytes())
    flat = np.ascontiguousarray(depth.reshape(-1), dtype=np.float32)
    winners = _rasterize(rays, flat, offset, target)
    out = _centre_depths(rays, flat, offset, winners, target.width, target.height, continuity).reshape(target.shape)
    if rgb is None:
        return out, None
    return out, _gather(_check_rgb(rgb, depth.shape).reshape(-1, rgb.shape[2]), winners, target.shape)


def warp_surface(
    depth: np.ndarray, source: Camera, target: Camera, T: np.ndarray, grazing_deg: float = GRAZING_DEG,
) -> np.ndarray:
    """The depth (H,W) mm seen by `source`, moved by the 4x4 T (source → target frame, metres),
    rendered into `target` as a surface: (H,W) float32 mm, NaN where none.

    The surface is two triangles per 2x2 block of source pixels whose depths differ by no more
    than a surface seen at `grazing_deg` to the line of sight would (about 2 px / (f tan θ),
    relative, f the source's focal length in px); larger differences are depth steps. Each
    target pixel gets the nearest triangle's depth at its centre (perspective-correct, exact for a
    plane). Unlike a point splat, no background shows through the gaps between the samples of a
    surface the source saw at a grazing angle. A block across a depth step is space the source
    did not see: where such a block lies in front of a pixel's surface, the target's line of
    sight crossed that space, an unseen surface may hide the one rendered, and the pixel is NaN."""
    if depth.shape != source.shape:
        raise InputError(f"depth has shape {depth.shape}, camera expects {source.shape}")
    if target.height * target.width >= 2**31:
        raise InputError(f"a {target.width}x{target.height} image is too large to rasterize")
    rays, offset = _warp_rays(source, target, np.ascontiguousarray(T, dtype=np.float64).tobytes())
    flat = np.ascontiguousarray(depth.reshape(-1), dtype=np.float32)
    step = 2.0 / (min(source.fx, source.fy) * np.tan(np.deg2rad(grazing_deg)))
    return _render_surface(rays, flat, offset, source.width, target.width, target.height, step).reshape(target.shape)


def warp_checked(
    depth: np.ndarray, source: Camera, target: Camera, T: np.ndarray, rgb: np.ndarray | None = None,
    continuity: float = SURFACE_CONTINUITY,
) -> tuple[np.ndarray, np.ndarray | None]:
    """`warp` (the align stage's HQ → LQ) kept only where `warp_surface` agrees with it within
    `continuity` (relative): elsewhere the splat's winner is background seen through a sparsely
    sampled surface, a pixel beside a depth step that either surface may win, or one behind
    space the source did not see. Returns depth (H,W) mm, NaN there, and rgb, 0 there."""
    warped, colors = warp(depth, source, target, T, rgb, continuity)
    surface = warp_surface(depth, source, target, T)
    agree = np.abs(warped - surface) < continuity * surface  # False where either is NaN
    warped[~agree] = np.nan
    if colors is not None:
        colors[~agree] = 0
    return warped, colors


def _check_rgb(rgb: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    if rgb.ndim != 3 or rgb.shape[:2] != shape or not 1 <= rgb.shape[2] <= 4 or rgb.dtype != np.uint8:
        raise InputError(f"colors must be (H,W,C<=4) uint8 matching depth {shape}, got {rgb.shape} {rgb.dtype}")
    return rgb


def _gather(values: np.ndarray, winners: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """(H,W,C): the colors `values` (N,C) of each pixel's winning point, 0 where none."""
    return _gather_rows(np.ascontiguousarray(values), winners).reshape(*shape, values.shape[1])


@njit(cache=True, nogil=True)
def _point(rays: np.ndarray, depth: np.ndarray, offset: np.ndarray, index: int) -> tuple[float, float, float]:
    """Point `index`'s homogeneous image coordinates rays[:, i] · depth[i] + offset = (u z, v z, z)."""
    scale = depth[index]
    return (rays[0, index] * scale + offset[0], rays[1, index] * scale + offset[1],
            rays[2, index] * scale + offset[2])


@njit(cache=True, nogil=True)
def _zbuffer(rays: np.ndarray, depth: np.ndarray, offset: np.ndarray, width: int, height: int) -> np.ndarray:
    """Each pixel's winner among the points rays[:, i] · depth[i] + offset (homogeneous image
    coordinates (u z, v z, z), z in mm): the nearest point landing in it (u, v rounded half to
    even; ties go to the smaller index, so the result is deterministic). Returns the winning
    point's index per pixel (H*W,), -1 where none landed; points with depth NaN, 0 or negative,
    behind the camera or outside the image land nowhere."""
    winners = np.full(width * height, -1, dtype=np.int64)
    nearest = np.full(width * height, np.inf, dtype=np.float32)
    for point in range(depth.size):
        if not depth[point] > 0:
            continue
        uz, vz, z = _point(rays, depth, offset, point)
        if not z > 0:
            continue
        column, row = np.rint(uz / z), np.rint(vz / z)
        if 0 <= column < width and 0 <= row < height:
            pixel = int(row) * width + int(column)
            if z < nearest[pixel]:
                nearest[pixel], winners[pixel] = z, point
    return winners


@njit(cache=True, nogil=True)
def _winner_points(rays: np.ndarray, depth: np.ndarray, offset: np.ndarray, winners: np.ndarray) -> np.ndarray:
    """(3, H*W) float32: `_point` of each pixel's winner, (u z, v z, z); unset where none won."""
    points = np.empty((3, winners.size), dtype=np.float32)
    for pixel in range(winners.size):
        if winners[pixel] >= 0:
            points[0, pixel], points[1, pixel], points[2, pixel] = _point(rays, depth, offset, winners[pixel])
    return points


@njit(cache=True, nogil=True)
def _neighbour_step(points: np.ndarray, winners: np.ndarray, others: tuple[int, int], z: float, u: float, v: float,
                    continuity: float) -> tuple[float, float, float]:
    """(Δu, Δv, Δz) from a winner at (u, v, z) to the winner of the first of the two neighbouring
    pixels `others` (-1: none) on the same surface (Δz within `continuity` of z); NaN when neither."""
    for other in others:
        if other >= 0 and winners[other] >= 0:
            uz, vz, zo = points[0, other], points[1, other], points[2, other]
            if abs(zo - z) < continuity * z:
                return uz / zo - u, vz / zo - v, zo - z
    return np.nan, np.nan, np.nan


@njit(cache=True, nogil=True)
def _centre_depths(rays: np.ndarray, depth: np.ndarray, offset: np.ndarray, winners: np.ndarray, width: int,
                   height: int, continuity: float) -> np.ndarray:
    """(H*W,) float32 mm: each pixel's winner's depth carried from its sub-pixel position to the
    pixel's centre along the surface's depth gradient, solved from the winners of the right (else
    left) and lower (else upper) pixels on the same surface; along one axis when only one of them
    is; unchanged without either, or when the correction would exceed `continuity`. NaN where no
    point landed."""
    out = np.full(width * height, np.nan, dtype=np.float32)
    points = _winner_points(rays, depth, offset, winners)
    for pixel in range(width * height):
        if winners[pixel] < 0:
            continue
        uz, vz, z = points[0, pixel], points[1, pixel], points[2, pixel]
        u, v = uz / z, vz / z
        row, column = pixel // width, pixel % width
        right = pixel + 1 if column + 1 < width else -1
        left = pixel - 1 if column > 0 else -1
        below = pixel + width if row + 1 < height else -1
        above = pixel - width if row > 0 else -1
        du1, dv1, dz1 = _neighbour_step(points, winners, (right, left), z, u, v, continuity)
        du2, dv2, dz2 = _neighbour_step(points, winners, (below, above), z, u, v, continuity)
        offset_u, offset_v = u - column, v - row
        determinant = du1 * dv2 - dv1 * du2
        correction = 0.0
        # the two steps must span the plane well (at least ~15 degrees apart); False for NaN
        if abs(determinant) > 0.25 * np.sqrt((du1 * du1 + dv1 * dv1) * (du2 * du2 + dv2 * dv2)):
            correction = ((dz1 * dv2 - dz2 * dv1) * offset_u + (du1 * dz2 - du2 * dz1) * offset_v) / determinant
        elif abs(du1) > 0.25:
            correction = dz1 / du1 * offset_u
        elif abs(dv2) > 0.25:
            correction = dz2 / dv2 * offset_v
        out[pixel] = z - correction if abs(correction) < continuity * z else z
    return out


#: a triangle whose bounding box spans more target pixels than this along an axis is not drawn (a
#: depth step's block spans the two surfaces' parallax: 31 px for 0.5 m against 1 m at 480x270)
MAX_TRIANGLE_PX = 512
#: a pixel centre this close to a triangle's edge (in pixels, about) is inside it: a vertex that
#: lands on a pixel centre up to float32 rounding covers that pixel
EDGE_TOLERANCE = 1e-4


@njit(cache=True, nogil=True)
def _render_surface(rays: np.ndarray, depth: np.ndarray, offset: np.ndarray, source_width: int, width: int,
                    height: int, step: float) -> np.ndarray:
    """`warp_surface`'s renderer: the source pixels' points rays[:, i] · depth[i] + offset (homogeneous
    image coordinates, z in mm) as triangles, two per 2x2 block of the source grid (row-major,
    `source_width` wide), z-buffered into a width x height target. Returns each target pixel's
    depth (H*W,) float32 mm: NaN where none, or behind a block spanning a depth step."""
    count = depth.size
    u = np.full(count, np.nan, np.float64)
    v = np.full(count, np.nan, np.float64)
    z = np.full(count, np.nan, np.float64)
    for point in range(count):
        if depth[point] > 0:
            uz, vz, zz = _point(rays, depth, offset, point)
            if zz > 0:
                u[point], v[point], z[point] = uz / zz, vz / zz, zz
    nearest = np.full(width * height, np.inf, np.float64)
    unseen = np.full(width * height, np.inf, np.float64)  # the nearest block spanning a depth step
    for row in range(count // source_width - 1):
        for column in range(source_width - 1):
            a = row * source_width + column
            b, c = a + 1, a + source_width
            if _no_centre_between(u[a], u[b], u[c], u[c + 1]) or _no_centre_between(v[a], v[b], v[c], v[c + 1]):
                continue  # most blocks of a denser source hold no target pixel centre
            _draw_triangle(u, v, z, a, b, c, nearest, unseen, width, height, step)
            _draw_triangle(u, v, z, b, c + 1, c, nearest, unseen, width, height, step)
    out = np.full(width * height, np.nan, np.float32)
    for pixel in range(width * height):
        if nearest[pixel] < np.inf and not unseen[pixel] < nearest[pixel] * (1.0 - step):
            out[pixel] = nearest[pixel]
    return out


@njit(cache=True, nogil=True)
def _centres(low: float, high: float) -> tuple[float, float]:
    """The first and the last whole number (a pixel centre's coordinate) within [low, high],
    widened by EDGE_TOLERANCE; the first exceeds the last where none is (not for NaN)."""
    return np.ceil(low - EDGE_TOLERANCE), np.floor(high + EDGE_TOLERANCE)


@njit(cache=True, nogil=True)
def _no_centre_between(p: float, q: float, r: float, s: float) -> bool:
    """Whether no pixel centre's coordinate lies between the least and the greatest of p, q, r, s
    (False when one is NaN: the triangles decide)."""
    first, last = _centres(min(p, q, r, s), max(p, q, r, s))
    return last < first


@njit(cache=True, nogil=True)
def _draw_triangle(u: np.ndarray, v: np.ndarray, z: np.ndarray, a: int, b: int, c: int, nearest: np.ndarray,
                   unseen: np.ndarray, width: int, height: int, step: float) -> None:
    """Rasterize the triangle of points a, b, c (target image coordinates u, v and depth z) at
    the pixel centres it covers (edges included): into `nearest` where it is a
    surface (its depths within `step`, relative, of the smallest), else into `unseen`."""
    za, zb, zc = z[a], z[b], z[c]
    if not (za > 0 and zb > 0 and zc > 0):
        return
    low = min(za, zb, zc)
    surface = max(za, zb, zc) - low < step * low
    area = (u[b] - u[a]) * (v[c] - v[a]) - (u[c] - u[a]) * (v[b] - v[a])
    if abs(area) < 1e-12:
        return
    first_x, last_x = _centres(min(u[a], u[b], u[c]), max(u[a], u[b], u[c]))
    first_y, last_y = _centres(min(v[a], v[b], v[c]), max(v[a], v[b], v[c]))
    x0, x1 = max(int(first_x), 0), min(int(last_x), width - 1)
    y0, y1 = max(int(first_y), 0), min(int(last_y), height - 1)
    if x1 - x0 > MAX_TRIANGLE_PX or y1 - y0 > MAX_TRIANGLE_PX:
        return
    for y in range(y0, y1 + 1):
        for x in range(x0, x1 + 1):
            wa = ((u[b] - x) * (v[c] - y) - (u[c] - x) * (v[b] - y)) / area
            wb = ((u[c] - x) * (v[a] - y) - (u[a] - x) * (v[c] - y)) / area
            wc = 1.0 - wa - wb
            if min(wa, wb, wc) < -EDGE_TOLERANCE:
                continue
            at = 1.0 / (wa / za + wb / zb + wc / zc)  # 1/z is affine in the image for a plane
            pixel = y * width + x
            if surface:
                nearest[pixel] = min(nearest[pixel], at)
            else:
                unseen[pixel] = min(unseen[pixel], at)


@njit(cache=True, nogil=True)
def _gather_rows(values: np.ndarray, winners: np.ndarray) -> np.ndarray:
    """(H*W, C): the row of `values` (N,C) of each pixel's winner, 0 where none."""
    out = np.zeros((winners.size, values.shape[1]), dtype=values.dtype)
    for pixel in range(winners.size):
        if winners[pixel] >= 0:
            out[pixel] = values[winners[pixel]]
    return out


def _rasterize(rays: np.ndarray, depth: np.ndarray, offset: np.ndarray, camera: Camera) -> np.ndarray:
    """`_zbuffer` of the points rays · depth + offset into `camera`: winners (H*W,), -1: none."""
    if camera.height * camera.width >= 2**31:
        raise InputError(f"a {camera.width}x{camera.height} image is too large to rasterize")
    return _zbuffer(rays, depth, offset, camera.width, camera.height)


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


def warp_within(
    depth: np.ndarray, source: Camera, target: Camera, T: np.ndarray, colors: np.ndarray | None = None,
    tolerance: float = 0.02,
) -> tuple[np.ndarray, np.ndarray | None]:
    """`warp` the depth image (H,W) mm of `source` by the rigid T (4x4, metres) into `target`
    (the same camera, or `source` a crop of it), without the holes forward splatting leaves where
    the surface comes nearer: an empty pixel beside rendered ones is looked up backwards (its
    nearest neighbour's depth, through T⁻¹, into the source image) and takes that source pixel
    when its depth agrees within `tolerance` (relative). Holes of the source itself stay holes."""
    moved, moved_colors = warp(depth, source, target, T, colors)
    T = np.ascontiguousarray(T, dtype=np.float64)
    _fill_holes(moved, np.zeros((*moved.shape, 0), np.uint8) if colors is None else moved_colors,
                np.ascontiguousarray(depth, dtype=np.float32),
                np.zeros((*depth.shape, 0), np.uint8) if colors is None else np.ascontiguousarray(colors),
                _intrinsics(target), _intrinsics(source), T, np.linalg.inv(T), tolerance)
    return moved, moved_colors


def _intrinsics(camera: Camera) -> np.ndarray:
    return np.array([camera.fx, camera.fy, camera.cx, camera.cy])


@njit(cache=True, nogil=True)
def _fill_holes(moved: np.ndarray, moved_colors: np.ndarray, depth: np.ndarray, colors: np.ndarray,
                target: np.ndarray, source: np.ndarray, T: np.ndarray, T_inv: np.ndarray, tolerance: float) -> None:
    """`warp_within`'s backward look-up, in place: each empty pixel of `moved` (H,W) mm with a
    rendered one among its 8 neighbours, lifted at the nearest of their depths, moved by T_inv
    into the source image `depth` and, where the source pixel there agrees within `tolerance`,
    given that pixel's point moved by T and its colors. Intrinsics are (fx, fy, cx, cy)."""
    height, width = moved.shape
    rendered = moved.copy()  # the look-ups see the forward rendering only
    top, bottom, left, right = height, -1, width, -1  # the rendered pixels' box: only it and its border can fill
    for row in range(height):
        for column in range(width):
            if not np.isnan(rendered[row, column]):
                top, bottom = min(top, row), max(bottom, row)
                left, right = min(left, column), max(right, column)
    for row in range(max(top - 1, 0), min(bottom + 2, height)):
        for column in range(max(left - 1, 0), min(right + 2, width)):
            if not np.isnan(rendered[row, column]):
                continue
            nearest = np.inf
            for dy in range(-1, 2):
                for dx in range(-1, 2):
                    r, c = row + dy, column + dx
                    if (dy or dx) and 0 <= r < height and 0 <= c < width and rendered[r, c] < nearest:
                        nearest = rendered[r, c]
            if nearest == np.inf:
                continue
            z = np.float64(nearest) / MM_PER_M
            x, y = (column - target[2]) / target[0] * z, (row - target[3]) / target[1] * z
            bx = T_inv[0, 0] * x + T_inv[0, 1] * y + T_inv[0, 2] * z + T_inv[0, 3]
            by = T_inv[1, 0] * x + T_inv[1, 1] * y + T_inv[1, 2] * z + T_inv[1, 3]
            bz = T_inv[2, 0] * x + T_inv[2, 1] * y + T_inv[2, 2] * z + T_inv[2, 3]
            if not bz > 0:
                continue
            u, v = np.rint(source[0] * bx / bz + source[2]), np.rint(source[1] * by / bz + source[3])
            if not (0 <= u < depth.shape[1] and 0 <= v < depth.shape[0]):
                continue
            u, v = int(u), int(v)
            found = np.float64(depth[v, u]) / MM_PER_M
            if not (np.isfinite(found) and found > 0 and abs(found - bz) < tolerance * bz):
                continue
            px, py = (u - source[2]) / source[0] * found, (v - source[3]) / source[1] * found
            moved[row, column] = (T[2, 0] * px + T[2, 1] * py + T[2, 2] * found + T[2, 3]) * MM_PER_M
            moved_colors[row, column] = colors[v, u]
