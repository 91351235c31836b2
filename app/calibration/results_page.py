"""Steps 4 and 5: calibrate (on the worker, with progress and Cancel) and the results:
the paper's tables side by side, residual scatters, per-view RMS with a draggable
threshold, the boards in 3D, an undistorted preview, the split-halves map and the model
check (the residual fields fixed in the image and to the board, with the warning)."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import (
    QComboBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QPlainTextEdit,
    QPushButton,
    QSpinBox,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from courtside.core.calibration.model_selection import LENS_CHOICES
from courtside.core.calibration.result import CalibrationResult
from courtside.core.geometry.camera import undistortion_map
from courtside.core.report.text import bow_text, lens_rows
from courtside.widgets.blend_view import BlendView
from courtside.widgets.board_3d_view import Board3DView
from courtside.widgets.heatmap import HeatmapView
from courtside.widgets.parameter_table import ParameterTable
from courtside.widgets.residual_field import ResidualFieldView
from courtside.widgets.residual_plot import ResidualScatter
from courtside.widgets.rms_bars import ViewRmsBars

from .view_model import run_calibration

#: The board-shape choices and what :func:`calibrate` makes of them.
BOARD_SHAPES = {"auto": None, "bowed": True, "flat": False}


def comparison_rows(a: CalibrationResult, b: CalibrationResult):
    """The paper's Tables 2 and 3 side by side: rows and whether the two differ by more
    than their combined 3 sigma."""
    def pm(v, s):
        return f"{v:.5f} ± {s:.5f}"

    ca, cb, sa, sb = a.camera, b.camera, a.sigma3, b.sigma3
    vals = [("fx", ca.fx, sa.fx, cb.fx, sb.fx), ("fy", ca.fy, sa.fy, cb.fy, sb.fy),
            ("cx", ca.cx, sa.cx, cb.cx, sb.cx), ("cy", ca.cy, sa.cy, cb.cy, sb.cy),
            ("alpha_c", ca.skew / ca.fx, sa.skew / ca.fx, cb.skew / cb.fx, sb.skew / cb.fx)]
    rows, hl = [], []
    for n, va, s_a, vb, s_b in vals:
        rows.append((n, pm(va, s_a), pm(vb, s_b), f"{vb - va:+.5f}"))
        hl.append(bool(abs(vb - va) > np.hypot(s_a, s_b) and (s_a > 0 or s_b > 0)))
    rows.append(("lens model", ca.model, cb.model, ""))
    hl.append(ca.model != cb.model)
    for n, ta, tb in lens_rows(a, b):
        rows.append((n, pm(*ta) if ta else "", pm(*tb) if tb else "",
                     f"{tb[0] - ta[0]:+.5f}" if ta and tb else ""))
        hl.append(bool(ta and tb and abs(tb[0] - ta[0]) > np.hypot(ta[1], tb[1])
                       and (ta[1] > 0 or tb[1] > 0)))
    rows.append(("err x, y (px)", f"{a.err_px[0]:.5f}, {a.err_px[1]:.5f}",
                 f"{b.err_px[0]:.5f}, {b.err_px[1]:.5f}", ""))
    rows.append(("RMS (px)", f"{a.rms_px:.5f}", f"{b.rms_px:.5f}", f"{b.rms_px - a.rms_px:+.5f}"))
    used_a = sum(v.used for v in a.views)
    used_b = sum(v.used for v in b.views)
    rows.append(("views used", f"{used_a} of {len(a.views)}", f"{used_b} of {len(b.views)}", ""))
    rows.append(("distortion terms", ", ".join(a.estimated) or "none",
                 ", ".join(b.estimated) or "none", ""))
    rows.append(("board bow x, y (mm)", bow_text(a), bow_text(b), ""))
    hl += [False, False, used_a != used_b, a.estimated != b.estimated,
           (a.warp is None) != (b.warp is None)]
    return ["parameter", "default (Table 2)", "refined (Table 3)", "refined - default"], rows, hl


class CalibratePage(QWidget):
    def __init__(self, workspace) -> None:
        super().__init__()
        self.ws = workspace
        self.model = workspace.model
        self.button = QPushButton("Calibrate (default and refined)")
        self.button.setMinimumHeight(36)
        self.lens = QComboBox()
        self.lens.addItems(LENS_CHOICES)
        self.lens.setToolTip("auto: the 5-term model for the default method, and for the "
                             "refined method the lens model that predicts held-out views best")
        self.shape = QComboBox()
        self.shape.addItems(list(BOARD_SHAPES))
        self.shape.setToolTip("bowed: estimate the board's bow; flat: hold the board flat; "
                              "auto: bowed for the refined method, flat for the default one")
        options = QHBoxLayout()
        options.addWidget(QLabel("Lens model"))
        options.addWidget(self.lens)
        options.addSpacing(16)
        options.addWidget(QLabel("Board shape"))
        options.addWidget(self.shape)
        options.addStretch(1)
        self.summary = QLabel()
        self.summary.setWordWrap(True)
        self.log = QPlainTextEdit(readOnly=True)
        lay = QVBoxLayout(self)
        lay.addWidget(QLabel("<h2>Calibrate</h2>Both methods run on the worker; the window "
                             "stays responsive and Cancel stops them, leaving earlier results "
                             "as they were."))
        lay.addWidget(self.summary)
        lay.addLayout(options)
        lay.addWidget(self.button)
        lay.addWidget(self.log, 1)
        self.button.clicked.connect(self.start)
        self.model.viewsChanged.connect(self._update)
        self.model.resultsChanged.connect(self._update)
        workspace.window.busyChanged.connect(lambda busy: self.button.setEnabled(not busy))
        self._update()

    def _update(self) -> None:
        ok, why = self.model.can_calibrate()
        counts = ", ".join(f"{c.name}: {self.model.usable_count(c.name)} usable views"
                           for c in self.model.cameras)
        self.summary.setText(counts + ("" if ok else f"<br><span style='color:#b00'>{why}"
                                                       f"</span>"))
        self.button.setEnabled(ok and not self.ws.window.busy)

    def start(self) -> None:
        ok, why = self.model.can_calibrate()
        if not ok:
            self.ws.window.show_error("Calibrate", why)
            return
        self.log.appendPlainText("calibrating ...")
        self.ws.window.run_task("calibrating", run_calibration, self.model.board,
                                self.model.cameras, lens_model=self.lens.currentText(),
                                fit_warp=BOARD_SHAPES[self.shape.currentText()],
                                on_done=self._done,
                                on_failed=self._failed, on_cancelled=self._cancelled)

    def _done(self, outcome) -> None:
        self.model.set_outcome(outcome)
        for cam, res in outcome.results.items():
            for method, r in res.items():
                self.log.appendPlainText(f"{cam} {method}: RMS {r.rms_px:.4f} px, fx "
                                         f"{r.camera.fx:.2f} ± {r.sigma3.fx:.2f}")
                for note in r.notes:
                    self.log.appendPlainText(f"    {note}")
        if outcome.stereo_error:
            self.log.appendPlainText(f"stereo: {outcome.stereo_error}")
        self.ws.go(4)

    def _failed(self, message: str) -> None:
        self.log.appendPlainText(f"failed: {message}")
        self.ws.window.show_error("Calibration failed", message)

    def _cancelled(self) -> None:
        self.log.appendPlainText("cancelled; the earlier results are unchanged")


class ResultsPage(QWidget):
    def __init__(self, workspace) -> None:
        super().__init__()
        self.ws = workspace
        self.model = workspace.model
        self.camera = QComboBox()
        self.table = ParameterTable()
        self.scatter_default = ResidualScatter()
        self.scatter_refined = ResidualScatter()
        self.bars = ViewRmsBars()
        self.exclude = QPushButton("Exclude views above the line and recalibrate")
        self.boards = Board3DView()
        self.blend = BlendView()
        self.blend_view = QSpinBox(minimum=1, maximum=1)
        self.blend_view.setPrefix("view ")
        self.split = HeatmapView()
        self.verdict = QLabel()
        self.verdict.setWordWrap(True)
        tabs = QTabWidget()
        t1 = QWidget()
        g = QGridLayout(t1)
        g.addWidget(self.table, 0, 0, 1, 2)
        g.addWidget(self.scatter_default, 1, 0)
        g.addWidget(self.scatter_refined, 1, 1)
        g.setRowStretch(1, 1)
        tabs.addTab(t1, "Tables and residuals")
        t2 = QWidget()
        v2 = QVBoxLayout(t2)
        v2.addWidget(QLabel("Drag the line to choose an RMS threshold; views above it are "
                            "drawn in red."))
        v2.addWidget(self.bars, 1)
        v2.addWidget(self.exclude)
        tabs.addTab(t2, "Per-view RMS")
        tabs.addTab(self.boards, "Boards in 3D")
        t4 = QWidget()
        v4 = QVBoxLayout(t4)
        h4 = QHBoxLayout()
        h4.addWidget(QLabel("Undistorted with the refined model:"))
        h4.addWidget(self.blend_view)
        h4.addStretch(1)
        v4.addLayout(h4)
        v4.addWidget(self.blend, 1)
        tabs.addTab(t4, "Undistorted preview")
        t5 = QWidget()
        v5 = QVBoxLayout(t5)
        v5.addWidget(self.verdict)
        v5.addWidget(self.split, 1)
        tabs.addTab(t5, "Enough views?")
        self.field_default = ResidualFieldView()
        self.field_refined = ResidualFieldView()
        t6 = QWidget()
        v6 = QVBoxLayout(t6)
        v6.addWidget(QLabel("Where the residuals hold a pattern the model cannot explain: "
                            "fixed in the image (the lens model), or fixed to the board (its "
                            "shape). Noise alone means the model fits."))
        v6.addWidget(self.field_default, 1)
        v6.addWidget(self.field_refined, 1)
        tabs.addTab(t6, "Model check")
        self.tabs = tabs
        top = QHBoxLayout()
        top.addWidget(QLabel("<h2>Results</h2>"))
        top.addStretch(1)
        top.addWidget(QLabel("Camera"))
        top.addWidget(self.camera)
        lay = QVBoxLayout(self)
        lay.addLayout(top)
        lay.addWidget(tabs, 1)
        self._stale: set[int] = set()
        self.tabs.currentChanged.connect(self._draw_tab)
        self.camera.currentTextChanged.connect(lambda _: self.refresh())
        self.model.resultsChanged.connect(self.refresh)
        self.scatter_default.pointClicked.connect(lambda v, c: self._open(v, c, "default"))
        self.scatter_refined.pointClicked.connect(lambda v, c: self._open(v, c, "refined"))
        self.bars.viewClicked.connect(lambda v: self._open_view(v))
        self.exclude.clicked.connect(self.exclude_and_recalibrate)
        self.blend_view.valueChanged.connect(lambda _: self._show_blend())
        self.refresh()

    def result(self, method: str) -> CalibrationResult | None:
        out = self.model.outcome
        name = self.camera.currentText()
        if out is None or name not in out.results:
            return None
        return out.results[name][method]

    def refresh(self) -> None:
        """Mark every tab out of date and draw the one in view (drawing all of them at once
        would stall the event loop for half a second on a big capture)."""
        out = self.model.outcome
        names = list(out.results) if out else []
        if [self.camera.itemText(i) for i in range(self.camera.count())] != names:
            self.camera.blockSignals(True)
            self.camera.clear()
            self.camera.addItems(names)
            self.camera.blockSignals(False)
        self._stale = set(range(self.tabs.count()))
        if self.isVisible():
            self._draw_tab(self.tabs.currentIndex())

    def showEvent(self, event) -> None:
        super().showEvent(event)
        self._draw_tab(self.tabs.currentIndex())

    def _draw_tab(self, k: int) -> None:
        if k not in self._stale:
            return
        a, b = self.result("default"), self.result("refined")
        if a is None or b is None:
            return
        self._stale.discard(k)
        [self._draw_tables, self._draw_bars, self._draw_boards, self._draw_blend,
         self._draw_split, self._draw_fields][k](a, b)

    def _draw_tables(self, a: CalibrationResult, b: CalibrationResult) -> None:
        self.table.set_rows(*comparison_rows(a, b))
        names = [v.image for v in a.views]
        lim = max(self._limit(a), self._limit(b))

        def draw(plot, res, label):
            plot.set_data(self._residuals_by_view(res), names,
                          f"{label}: residual (px), RMS {res.rms_px:.3f}")
            plot.set_limits(lim)

        # One plot per turn of the event loop (each takes ~50 ms with 25 views), with a
        # repaint between them, so the window never freezes for their sum.
        QTimer.singleShot(0, lambda: draw(self.scatter_default, a, "default"))
        QTimer.singleShot(40, lambda: draw(self.scatter_refined, b, "refined"))

    def _draw_bars(self, a: CalibrationResult, b: CalibrationResult) -> None:
        series = {"default": [v.rms_px if v.used else None for v in a.views],
                  "refined": [v.rms_px if v.used else None for v in b.views]}
        self.bars.set_data([v.image for v in a.views], series)
        worst = max((r for s in series.values() for r in s if r is not None), default=1.0)
        self.bars.set_threshold(1.15 * worst)

    def _draw_boards(self, a: CalibrationResult, b: CalibrationResult) -> None:
        obj = self.model.board.object_points()
        boards = [obj @ R.T + t for R, t in zip(b.R_cam_board, b.t_cam_board, strict=True)]
        self.boards.set_data(boards, list(b.used_images),
                             frustum_size=0.5 * float(np.median([t[2] for t in b.t_cam_board])))

    def _draw_blend(self, a: CalibrationResult, b: CalibrationResult) -> None:
        cam = self.model.camera(self.camera.currentText())
        self.blend_view.setMaximum(max(1, len(cam)))
        self._show_blend()
        self.blend.set_blend(100)

    def _draw_split(self, a: CalibrationResult, b: CalibrationResult) -> None:
        rep = self.model.outcome.split.get(self.camera.currentText())
        if isinstance(rep, str):
            self.verdict.setText(f"Split halves not possible: {rep}")
        elif rep is not None:
            self.verdict.setText(f"<b>{rep.verdict}</b>. The views were dealt into two halves "
                                 "and each was calibrated alone; the map shows how far their "
                                 "projections differ across the image.")
            self.split.set_data(rep.u, rep.v, rep.difference_px,
                                "difference between the halves' projections", units="px",
                                label="difference", image_size=self.model.camera(
                                    self.camera.currentText()).size)

    def _draw_fields(self, a: CalibrationResult, b: CalibrationResult) -> None:
        board = self.model.board
        for view, res in ((self.field_default, a), (self.field_refined, b)):
            mc = res.model_check
            if mc is None:
                view.clear(f"<b>{res.method}</b>: no model check is stored with this result "
                           "(it was saved before the check existed); calibrate again to see it")
                continue
            shape = "bowed board" if res.warp is not None else "flat board"
            view.set_fields(f"{res.method} ({shape})", res.camera.image_size, mc.image.centres,
                            mc.image.mean_px, mc.image.count, mc.board.centres,
                            mc.board.height_m, (board.cols, board.rows), mc.warning)

    @staticmethod
    def _residuals_by_view(res: CalibrationResult) -> list[np.ndarray]:
        """Residuals per input view (empty for views not used), so indices match views."""
        out, k = [], 0
        n = res.board.n_corners
        for v in res.views:
            if v.used:
                out.append(res.residuals[k])
                k += 1
            else:
                out.append(np.full((n, 2), np.nan))
        return out

    @staticmethod
    def _limit(res: CalibrationResult) -> float:
        r = np.concatenate(res.residuals)
        r = np.abs(r[np.all(np.isfinite(r), axis=1)])
        return float(np.percentile(r, 99.5) * 1.2) if len(r) else 1.0

    def _show_blend(self) -> None:
        b = self.result("refined")
        if b is None:
            return
        import cv2

        cam = self.model.camera(self.camera.currentText())
        i = self.blend_view.value() - 1
        if i >= len(cam):
            return
        img = cam.image_safe(i)
        if img is None:
            self.blend.set_images(None, None)
            return
        c = b.camera
        und = cv2.remap(img, *undistortion_map(c), cv2.INTER_LINEAR)
        self.blend.set_images(img, und)

    def _open(self, view: int, corner: int, method: str) -> None:
        self.ws.review_page.method.setCurrentText(method)
        self.ws.review_page.select(self.camera.currentText(), view, corner)
        self.ws.go(2)

    def _open_view(self, view: int) -> None:
        self.ws.review_page.select(self.camera.currentText(), view)
        self.ws.go(2)

    def exclude_and_recalibrate(self) -> None:
        above = self.bars.views_above(self.bars.threshold())
        cam = self.camera.currentText()
        if not above:
            self.ws.window.statusBar().showMessage("no view is above the line", 5000)
            return
        remaining = self.model.usable_count(cam) - sum(
            1 for i in above if self.model.camera(cam).accepted[i])
        if remaining < 3:
            self.ws.window.show_error(
                "Exclude views", f"excluding {len(above)} views would leave {remaining} usable "
                "views; at least 3 are needed. Lower the line less, or capture more views.")
            return
        for i in above:
            self.model.set_accepted(cam, i, False)
        self.ws.calibrate_page.start()
