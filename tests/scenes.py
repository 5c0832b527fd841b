"""Synthetic scenes for the masking, projection and store tests: boxes and spheres on a table,
ray-cast by Open3D into noise-free frames."""

from __future__ import annotations

import numpy as np
import open3d as o3d

from depth_denoise.frames import Frame
from depth_denoise.geometry import Camera, look_at

CAMERA = Camera(width=240, height=180, fx=220.0, fy=220.0, cx=119.5, cy=89.5)


def box(size, centre) -> o3d.t.geometry.TriangleMesh:
    mesh = o3d.geometry.TriangleMesh.create_box(*size)
    mesh.translate(np.array(centre) - np.array(size) / 2 * [1, 1, 0])
    return o3d.t.geometry.TriangleMesh.from_legacy(mesh)


def sphere(radius, centre) -> o3d.t.geometry.TriangleMesh:
    mesh = o3d.geometry.TriangleMesh.create_sphere(radius, resolution=40).translate(centre)
    return o3d.t.geometry.TriangleMesh.from_legacy(mesh)


def cast_depth(meshes, camera: Camera, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The depth (H,W) float32 mm (NaN: nothing) that `camera` at `pose` (4x4 world from camera)
    sees of `meshes` (Open3D tensor meshes, metres) at its pixel centres, and each pixel's mesh
    index (-1: nothing)."""
    scene = o3d.t.geometry.RaycastingScene()
    ids = [scene.add_triangles(mesh) for mesh in meshes]
    rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        o3d.core.Tensor(camera.matrix + [[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]]),  # Open3D's pixel centres are at +0.5
        o3d.core.Tensor(np.linalg.inv(pose)), camera.width, camera.height)
    hit = scene.cast_rays(rays)
    t = hit["t_hit"].numpy()
    direction_z = (rays.numpy()[..., 3:] @ np.linalg.inv(pose)[:3, :3].T)[..., 2]
    depth = np.where(np.isfinite(t), t * direction_z * 1000, np.nan).astype(np.float32)
    lookup = {geometry: index for index, geometry in enumerate(ids)}
    return depth, np.vectorize(lambda g: lookup.get(g, -1))(hit["geometry_ids"].numpy())


def render(meshes) -> tuple[Frame, np.ndarray]:
    """A noise-free frame (LQ = HQ depth) of a 2 m table plus `meshes`, seen from 0.6 m looking
    down at 50 degrees; and the per-pixel mesh labels (0 table, k the k-th mesh, -1 nothing)."""
    table = o3d.geometry.TriangleMesh.create_box(2.0, 2.0, 0.001).translate((-1.0, -1.0, -0.001))
    pose = look_at(np.array([0.0, -0.39, 0.46]), np.zeros(3))
    depth, labels = cast_depth([o3d.t.geometry.TriangleMesh.from_legacy(table), *meshes], CAMERA, pose)
    rgb = np.full((*CAMERA.shape, 3), 128, np.uint8)
    return Frame(lq_rgb=rgb, lq_depth=depth, hq_rgb=rgb, hq_depth=depth.copy()), labels
