"""Export the 3D scene of a review (court, net, ball path, bounce marks, cameras) as a mesh
file another tool can open: PLY (one triangle mesh with vertex colours) or glTF
(``.gltf`` / ``.glb``), written with open3d.

Court lines are thin white boxes on the ground, the net a thin grey sheet between the
posts (its top sagging to the centre height) with two posts, the ball path a chain of thin
cylinders coloured by speed (a viridis-like colormap, slow dark blue to fast yellow),
bounce marks flat discs of the footprint's size (green IN, red OUT) and, with a rig, each
camera a small wireframe-like frustum of thin triangles.
"""

from __future__ import annotations

import base64
import json
import os
import struct
import tempfile
from pathlib import Path

import numpy as np

from ..court.model import NET_HEIGHT_POSTS_M, NET_POST_Y_M, court_lines
from ..errors import CourtsideError
from ..geometry.rig import PosedCamera, Rig
from ..tracking.pipeline import Track
from .overlays import net_top_points, point_speeds

SUFFIXES = (".ply", ".gltf", ".glb")
LINE_RGB = (1.0, 1.0, 1.0)
NET_RGB = (0.25, 0.25, 0.25)
POST_RGB = (0.15, 0.15, 0.15)
IN_RGB = (0.1, 0.8, 0.2)
OUT_RGB = (0.9, 0.1, 0.1)
CAMERA_RGB = (0.2, 0.5, 1.0)
_VIRIDIS = np.array([[0.267, 0.005, 0.329], [0.229, 0.322, 0.546], [0.128, 0.567, 0.551],
                     [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]])


def speed_colours(speeds: np.ndarray, lo: float | None = None, hi: float | None = None
                  ) -> np.ndarray:
    """RGB in [0, 1] of each speed on a viridis-like map, shape (N, 3); NaN is grey."""
    s = np.asarray(speeds, dtype=float).reshape(-1)
    fin = s[np.isfinite(s)]
    lo = float(fin.min()) if lo is None and fin.size else (lo or 0.0)
    hi = float(fin.max()) if hi is None and fin.size else (hi or 1.0)
    f = np.clip((s - lo) / max(hi - lo, 1e-9), 0.0, 1.0) * (len(_VIRIDIS) - 1)
    f = np.nan_to_num(f, nan=0.0)
    k = np.minimum(f.astype(int), len(_VIRIDIS) - 2)
    w = (f - k)[:, None]
    out = _VIRIDIS[k] * (1 - w) + _VIRIDIS[k + 1] * w
    out[~np.isfinite(s)] = 0.5
    return out


def _o3d():
    try:
        import open3d
    except ImportError as exc:  # pragma: no cover - a dependency of the project
        raise CourtsideError("open3d is needed to export the 3D scene; install it with "
                             "`pip install open3d`") from exc
    return open3d


def _painted(mesh, rgb):
    mesh.paint_uniform_color(list(rgb))
    return mesh


def _box(o3d, x0, y0, z0, x1, y1, z1, rgb):
    m = o3d.geometry.TriangleMesh.create_box(max(x1 - x0, 1e-4), max(y1 - y0, 1e-4),
                                             max(z1 - z0, 1e-4))
    m.translate([x0, y0, z0])
    return _painted(m, rgb)


def _mesh(o3d, vertices, triangles, rgb):
    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(vertices, float)),
                                  o3d.utility.Vector3iVector(np.asarray(triangles, np.int32)))
    return _painted(m, rgb)


def _cylinder(o3d, a, b, radius, rgb):
    d = b - a
    length = float(np.linalg.norm(d))
    if length < 1e-6:
        return None
    m = o3d.geometry.TriangleMesh.create_cylinder(radius=radius, height=length,
                                                  resolution=8, split=1)
    z = np.array([0.0, 0.0, 1.0])
    u = d / length
    axis = np.cross(z, u)
    s, c = np.linalg.norm(axis), float(z @ u)
    if s < 1e-9:
        R = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = axis / s
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        R = np.eye(3) + s * K + (1 - c) * K @ K
    m.rotate(R, center=[0.0, 0.0, 0.0])
    m.translate(0.5 * (a + b))
    return _painted(m, rgb)


def _court(o3d):
    parts = [_box(o3d, ln.x0, ln.y0, 0.0, ln.x1, ln.y1, 0.004, LINE_RGB)
             for ln in court_lines()]
    top = net_top_points(0.25)
    n = len(top)
    verts = np.concatenate([top, top * np.array([1.0, 1.0, 0.0])])   # top row, ground row
    tris = []
    for k in range(n - 1):
        a, b, c, d = k, k + 1, n + k, n + k + 1
        tris += [[a, c, b], [b, c, d], [a, b, c], [b, d, c]]   # both faces
    parts.append(_mesh(o3d, verts, tris, NET_RGB))
    for sy in (-1.0, 1.0):
        y = sy * NET_POST_Y_M
        parts.append(_box(o3d, -0.04, y - 0.04, 0.0, 0.04, y + 0.04, NET_HEIGHT_POSTS_M,
                          POST_RGB))
    return parts


def _path(o3d, track: Track, max_step_frames: int = 3):
    parts = []
    if len(track.points) < 2:
        return parts
    speeds = point_speeds(track, max_step_frames=max_step_frames)
    colours = speed_colours(speeds)
    for k in range(len(track.points) - 1):
        p, q = track.points[k], track.points[k + 1]
        if q.frame - p.frame > max_step_frames:
            continue
        m = _cylinder(o3d, np.asarray(p.xyz, float), np.asarray(q.xyz, float), 0.012,
                      0.5 * (colours[k] + colours[k + 1]))
        if m is not None:
            parts.append(m)
    return parts


def _bounces(o3d, track: Track):
    parts = []
    for b in track.bounces:
        r = max(float(b.call.contact_radius_m), 0.02)
        m = o3d.geometry.TriangleMesh.create_cylinder(radius=r, height=0.003, resolution=24)
        m.translate([float(b.xy[0]), float(b.xy[1]), 0.006])
        parts.append(_painted(m, IN_RGB if b.call.call == "IN" else OUT_RGB))
    return parts


def _frustum(o3d, pc: PosedCamera, depth: float = 0.6):
    cam = pc.camera
    w, h = cam.image_size
    corners_px = np.array([[0, 0], [w - 1, 0], [w - 1, h - 1], [0, h - 1]], float)
    rays = cam.rays(corners_px)
    rays = rays / rays[:, 2:3] * depth
    Rt = pc.R_cam_world.T
    c = pc.centre_world
    far = rays @ Rt.T + c
    parts = []
    for k in range(4):
        parts.append(_cylinder(o3d, c, far[k], 0.01, CAMERA_RGB))
        parts.append(_cylinder(o3d, far[k], far[(k + 1) % 4], 0.01, CAMERA_RGB))
    return [p for p in parts if p is not None]


def _gltf_to_glb(gltf: bytes) -> bytes:
    """Pack a glTF whose buffers are base64 data URIs (what open3d writes) into a binary
    glTF (GLB 2.0: a JSON chunk and one BIN chunk holding every buffer, 4-byte aligned).

    open3d 0.20 writes ``.glb`` files whose buffer is still a data URI with no BIN chunk,
    which Assimp (and open3d's own reader) refuse; writing ``.gltf`` and packing it here
    gives a file every glTF reader takes.
    """
    doc = json.loads(gltf.decode("utf-8"))
    blob = bytearray()
    starts = []
    prefix = "base64,"
    for buf in doc.get("buffers", []):
        uri = buf.get("uri", "")
        if prefix not in uri:
            raise CourtsideError("the glTF written by open3d holds an external buffer; "
                                 "export as .gltf or .ply instead")
        raw = base64.b64decode(uri.split(prefix, 1)[1])
        starts.append(len(blob))
        blob += raw + b"\0" * (-len(raw) % 4)
    for view in doc.get("bufferViews", []):
        view["byteOffset"] = int(view.get("byteOffset", 0)) + starts[int(view["buffer"])]
        view["buffer"] = 0
    doc["buffers"] = [{"byteLength": len(blob)}] if blob else []
    js = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    chunks = struct.pack("<II", len(js), 0x4E4F534A) + js
    if blob:
        chunks += struct.pack("<II", len(blob), 0x004E4942) + bytes(blob)
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


def scene_mesh(track: Track, *, rig: Rig | None = None):
    """The whole scene as one open3d ``TriangleMesh`` with vertex colours and normals."""
    o3d = _o3d()
    parts = _court(o3d) + _path(o3d, track) + _bounces(o3d, track)
    if rig is not None:
        for pc in rig.cameras:
            parts += _frustum(o3d, pc)
    mesh = o3d.geometry.TriangleMesh()
    for p in parts:
        mesh += p
    mesh.compute_vertex_normals()
    return mesh


def export_scene(path: str | os.PathLike, track: Track, *, rig: Rig | None = None) -> Path:
    """Write the review's 3D scene as a mesh file, atomically.

    Parameters
    ----------
    path : str or path-like
        ``.ply`` (one triangle mesh with vertex colours) or ``.gltf`` / ``.glb``.
    track : Track
        The ball path and the bounces.
    rig : Rig, optional
        With it, each camera is drawn as a small frustum.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    CourtsideError
        The suffix is not one of ``.ply``, ``.gltf``, ``.glb``, or the file cannot be
        written; the previous file, if any, is left as it was.
    """
    from ..files.atomic import atomic_output, write_bytes_atomic

    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    suffix = target.suffix.lower()
    if suffix not in SUFFIXES:
        raise CourtsideError(f"cannot export the 3D scene as {target.name!r}: the file name "
                             "must end in .ply, .gltf or .glb")
    o3d = _o3d()
    mesh = scene_mesh(track, rig=rig)
    if suffix == ".glb":   # open3d 0.20 writes a .glb that readers refuse: see _gltf_to_glb
        with tempfile.TemporaryDirectory(prefix=".scene-", dir=target.parent) as d:
            tmp = Path(d) / "scene.gltf"
            ok = o3d.io.write_triangle_mesh(str(tmp), mesh, write_vertex_normals=True,
                                            write_vertex_colors=True, print_progress=False)
            if not ok or not tmp.is_file():
                raise CourtsideError(f"open3d could not write {target}; check the free "
                                     "space and the permissions of its folder")
            data = _gltf_to_glb(tmp.read_bytes())
        write_bytes_atomic(target, data)
        return target
    with atomic_output(target) as tmp:
        ok = o3d.io.write_triangle_mesh(str(tmp), mesh, write_ascii=False,
                                        write_vertex_normals=True, write_vertex_colors=True,
                                        print_progress=False)
        if not ok or tmp.stat().st_size == 0:
            raise CourtsideError(f"open3d could not write {target}; check the free space "
                                 "and the permissions of its folder")
    return target
