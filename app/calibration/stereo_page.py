"""Step 6: the stereo pair: R, T and the baseline with 3 sigma, the rig verdict, the
rectified pair with guide lines, and epipolar lines for a clicked point."""

from __future__ import annotations

import numpy as np
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QSpinBox, QVBoxLayout, QWidget

from courtside.core.calibration.rectify import rectify
from courtside.core.geometry.epipolar import epipolar_lines_in_left, epipolar_lines_in_right
from courtside.core.geometry.rotations import rvec_from_rotation
from courtside.widgets.image_view import ImageView
from courtside.widgets.parameter_table import ParameterTable


def stereo_rows(st):
    """Rows of the stereo table: R (Rodrigues), T, baseline (each ± 3 sigma) and quality."""
    rep = st.rig.stereo
    om = rvec_from_rotation(st.R_right_left)

    def vec(v, s, scale=1.0, fmt="{:.5f}"):
        return ", ".join(fmt.format(x * scale) for x in v) + "  ±  " + ", ".join(
            fmt.format(x * scale) for x in s)

    rows = [("om = R as Rodrigues (rad)", vec(om, rep.rotation_3sigma_rad)),
            ("T (mm)", vec(st.t_right_left, rep.translation_3sigma_m, 1000, "{:.3f}")),
            ("baseline (mm)",
             f"{1000 * rep.baseline_m:.3f}  ±  {1000 * rep.baseline_3sigma_m:.3f}"),
            ("stereo RMS (px)", f"{rep.rms_px:.4f} over {rep.pairs_used} pairs"),
            ("epipolar error (px)", f"{rep.epipolar_px:.4f}"),
            ("rig during capture", "rigid" if rep.rigid else
             f"NOT rigid: {len(rep.flagged_pairs)} pairs flagged and left out")]
    for f in rep.flagged_pairs:
        rows.append((f"pair {f.pair} ({f.left} / {f.right})", f.reason))
    highlight = [False] * 5 + [not rep.rigid] + [True] * len(rep.flagged_pairs)
    return ["", "value"], rows, highlight


class StereoPage(QWidget):
    def __init__(self, workspace) -> None:
        super().__init__()
        self.ws = workspace
        self.model = workspace.model
        self.method = QComboBox()
        self.method.addItems(["refined", "default"])
        self.pair = QSpinBox(minimum=1, maximum=1)
        self.pair.setPrefix("pair ")
        self.view_kind = QComboBox()
        self.view_kind.addItems(["rectified, with guide lines",
                                 "original, click for epipolar lines"])
        self.table = ParameterTable()
        self.table.setMaximumHeight(230)
        self.left = ImageView()
        self.right = ImageView()
        self.info = QLabel("Click a point in either image to see its epipolar line in the other.")
        self.info.setWordWrap(True)
        top = QHBoxLayout()
        top.addWidget(QLabel("<h2>Stereo</h2>"))
        top.addStretch(1)
        for w in (QLabel("Method"), self.method, self.pair, self.view_kind):
            top.addWidget(w)
        imgs = QHBoxLayout()
        imgs.addWidget(self.left)
        imgs.addWidget(self.right)
        lay = QVBoxLayout(self)
        lay.addLayout(top)
        lay.addWidget(self.table)
        lay.addLayout(imgs, 1)
        lay.addWidget(self.info)
        self.method.currentTextChanged.connect(lambda _: self.refresh())
        self.pair.valueChanged.connect(lambda _: self.show_pair())
        self.view_kind.currentIndexChanged.connect(lambda _: self.show_pair())
        self.left.pointClicked.connect(lambda u, v: self.epipolar("left", u, v))
        self.right.pointClicked.connect(lambda u, v: self.epipolar("right", u, v))
        self.model.resultsChanged.connect(self.refresh)
        self.rect = None
        self.refresh()

    def stereo(self):
        out = self.model.outcome
        if out is None or out.stereo is None:
            return None
        return out.stereo[self.method.currentText()]

    def refresh(self) -> None:
        st = self.stereo()
        out = self.model.outcome
        if st is None:
            msg = (out.stereo_error if out is not None and out.stereo_error else
                   "Calibrate two cameras to see the pair.")
            self.table.set_rows(["", "value"], [("stereo", msg)], [True])
            return
        self.table.set_rows(*stereo_rows(st))
        self.rect = rectify(st.rig)
        self.pair.setMaximum(max(1, len(self.model.cameras[0])))
        self.show_pair()

    def rectified(self) -> bool:
        return self.view_kind.currentIndex() == 0

    def show_pair(self) -> None:
        st = self.stereo()
        if st is None or len(self.model.cameras) < 2:
            return
        i = self.pair.value() - 1
        a, b = self.model.cameras
        if i >= len(a) or i >= len(b):
            return
        la, rb = a.image_safe(i), b.image_safe(i)
        if la is None or rb is None:
            self.info.setText(f"pair {i + 1}: an image cannot be read")
            return
        for view in (self.left, self.right):
            view.set_lines(None, "yellow")
            view.set_points(None, "yellow")
        if self.rectified():
            ra, rr = self.rect.rectify_images(la, rb)
            self.left.set_image(ra)
            self.right.set_image(rr)
            ys = list(np.linspace(20, ra.shape[0] - 20, 12))
            self.left.set_hlines(ys)
            self.right.set_hlines(ys)
            self.info.setText("Rectified: a point and its match lie on the same row; the guide "
                              "lines help to check it by eye. Click a point to mark its row.")
        else:
            self.left.set_image(la)
            self.right.set_image(rb)
            self.left.set_hlines([])
            self.right.set_hlines([])
            self.info.setText("Click a point in either image to see its epipolar line in the "
                              "other.")

    def epipolar(self, side: str, u: float, v: float) -> None:
        st = self.stereo()
        if st is None:
            return
        if self.rectified():
            for view in (self.left, self.right):
                view.set_hlines([v])
            return
        line = self.epipolar_line(side, u, v)
        src, dst = (self.left, self.right) if side == "left" else (self.right, self.left)
        src.set_points(np.array([[u, v]]), "yellow")
        dst.set_lines(line[None, :], "yellow")
        self.info.setText(f"{side} point ({u:.1f}, {v:.1f}): its epipolar line in the "
                          f"{'right' if side == 'left' else 'left'} image is drawn in yellow.")

    def epipolar_line(self, side: str, u: float, v: float) -> np.ndarray:
        """The line (a, b, c) in the other image, in undistorted pixels of that camera.

        Drawn on the original (distorted) image it is the tangent of the true, slightly
        curved, epipolar curve; the error is the lens distortion at that place.
        """
        st = self.stereo()
        left, right = st.rig.cameras[0].camera, st.rig.cameras[1].camera
        if side == "left":
            return epipolar_lines_in_right(st.F, left.undistort_pixels(np.array([[u, v]])))[0]
        return epipolar_lines_in_left(st.F, right.undistort_pixels(np.array([[u, v]])))[0]
