"""What the Court page draws, from what core computed: the court model projected with a
pose, the line table's rows, the cameras on the top view and the pose summary.

Plain functions from core's results to the widgets' plain data; no Qt here beyond what
the widgets' data classes are.
"""

from __future__ import annotations

import math

import numpy as np

from courtside.core.court.line_fit import position_covariance
from courtside.core.court.model import NET_POST_Y_M, court_lines
from courtside.core.geometry.rig import PosedCamera
from courtside.core.review.overlays import court_polylines_px
from courtside.widgets.court_top_view import CameraMark
from courtside.widgets.line_residuals import LineRow

from .court_model import CourtCamera


def court_px(camera, R: np.ndarray, t: np.ndarray) -> list[np.ndarray]:
    """The court's lines and net in a camera's distorted pixels, for a pose
    ``x_cam = R @ x_court + t``; each polyline of shape (K, 2)."""
    return court_polylines_px(PosedCamera("court", camera, np.asarray(R, float),
                                          np.asarray(t, float)))


def start_pose(cam: CourtCamera) -> tuple[str, np.ndarray, np.ndarray] | None:
    """The pose before the refinement: ``("clicks" | "found", R, t)``, or None."""
    if cam.clicked is not None:
        return "clicks", cam.clicked.R_cam_court, cam.clicked.t_cam_court
    if cam.found is not None:
        return "found", cam.found.R_cam_court, cam.found.t_cam_court
    return None


def itf_width(line: str) -> str:
    """What the ITF rules allow for a line's width, millimetres."""
    return "50–100" if line.endswith("baseline") else "50"


def line_rows(registration) -> list[LineRow]:
    """One table row per fitted line, the lines seen first (in the model's order)."""
    rows = []
    for name, rep in registration.lines.items():
        rows.append(LineRow(name, int(rep.edge_points), float(rep.rms_px),
                            1000.0 * float(rep.width_m), 1000.0 * float(rep.width_3sigma_m),
                            itf_width(name), bool(rep.width_measured)))
    return sorted(rows, key=lambda r: r.edge_points <= 0)


def top_view_mark(cam: CourtCamera) -> CameraMark | None:
    """The camera on the top view: refined when it is, else from its clicks alone."""
    reg = cam.registration if cam.registration is not None else cam.clicked
    if reg is None and cam.found is not None:        # found, not yet refined: no covariance
        R, t = np.asarray(cam.found.R_cam_court, float), np.asarray(cam.found.t_cam_court)
        return CameraMark(f"{cam.name} (found)", -R.T @ t, None,
                          (R.T @ np.array([0.0, 0.0, 1.0]))[:2], None)
    if reg is None:
        return None
    R, t = np.asarray(reg.R_cam_court, float), np.asarray(reg.t_cam_court, float)
    cov = position_covariance(R, t, np.asarray(reg.pose_cov, float))
    axis = R.T @ np.array([0.0, 0.0, 1.0])
    name = cam.name if cam.registration is not None else f"{cam.name} (clicks only)"
    return CameraMark(name, np.asarray(reg.position_m, float), cov[:2, :2], axis[:2],
                      np.asarray(reg.position_3sigma_m, float))


def net_ends() -> np.ndarray:
    """The net between its posts on the ground, shape (2, 2), metres."""
    return np.array([[0.0, -NET_POST_Y_M], [0.0, NET_POST_Y_M]])


def edge_samples(cam: CourtCamera) -> tuple[np.ndarray, np.ndarray] | None:
    """The edge points of the camera's line fit and their residuals (px), or None."""
    fit = None if cam.registration is None else cam.registration.line_fit
    if fit is None or len(fit.edges.uv) == 0:
        return None
    return np.asarray(fit.edges.uv, float), np.asarray(fit.edges.residual_px, float)


def click_residuals(cam: CourtCamera) -> dict[str, float] | None:
    """Each click's residual, px: after the refinement when there is one, else from the
    clicks-only pose."""
    for reg in (cam.registration, cam.clicked):
        if reg is not None:
            return {k: float(v) for k, v in reg.click_residuals_px.items()}
    return None


def court_rectangles() -> list[np.ndarray]:
    """The painted lines as ground rectangles (4, 2), metres, for the top view."""
    return [ln.polygon() for ln in court_lines()]


def pose_rows(cam: CourtCamera) -> tuple[list[str], list[tuple[str, str]], list[bool]]:
    """The summary table of one camera: how it was posed, where it stands and how well
    its pose is known; clicks that were refused are in the page's message instead."""
    headers = ["", cam.name]
    reg = cam.registration
    shown = reg if reg is not None else cam.clicked
    if shown is None:
        if cam.found is not None:
            f = cam.found
            centre = -np.asarray(f.R_cam_court).T @ np.asarray(f.t_cam_court)
            return headers, [("court found", f"score {f.score:.2f}, "
                                             f"{len(f.visible_lines)} lines"),
                             ("position x, y, z (m)", ", ".join(f"{v:.2f}" for v in centre)),
                             ("next", "Refine on the lines")], [False] * 3
        if cam.image is None:
            text = "open a court image or a frame of a video"
        else:
            text = "click 4 keypoints, or Find the court"
        return headers, [("pose", text)], [False]
    p = np.asarray(shown.position_m, float)
    s = 1000.0 * np.asarray(shown.position_3sigma_m, float)
    start = "clicks" if shown.start == "clicks" else "court found"
    rows = [("posed on", f"the lines, from {start}" if reg is not None else "clicks alone"),
            ("position x, y, z (m)", ", ".join(f"{v:.3f}" for v in p)),
            ("  ± 3σ (mm)", ", ".join(f"{v:.1f}" for v in s)),
            ("rotation ± 3σ (°)", f"{float(shown.rotation_3sigma_deg):.4f}"),
            ("edge rms (px)", "—" if shown.edge_rms_px is None
             else f"{float(shown.edge_rms_px):.3f}")]
    clicks = dict(shown.click_residuals_px)
    if clicks:
        worst = max(clicks, key=clicks.get)
        rms = math.sqrt(sum(v * v for v in clicks.values()) / len(clicks))
        rows.append(("clicks rms (px)", f"{rms:.2f}"))
        rows.append(("worst click (px)", f"{clicks[worst]:.2f} {worst}"))
    refined = reg.line_fit.refined if reg is not None and reg.line_fit is not None else ()
    if "cx" in refined:
        rows.append(("cx, cy refined", f"{reg.camera.cx:.2f}, {reg.camera.cy:.2f}"))
    if "k1" in refined:
        k = reg.camera.dist
        rows.append(("k1, k2 refined", f"{k[0]:.5f}, {k[1]:.5f}"))
    return headers, rows, [False] * len(rows)


__all__ = ["click_residuals", "court_px", "court_rectangles", "edge_samples", "itf_width",
           "line_rows", "net_ends", "pose_rows", "start_pose",
           "top_view_mark"]
