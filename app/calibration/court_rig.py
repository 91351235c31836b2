"""The Court page's registered rig: every camera with a court image registered together
(``courtside register-court --camera ...`` on the worker, with a stereo pair's relative pose
as a prior and the last saved rig to report cameras moved since), written atomically as
``courtside.rig/1``, and opened in the Review workspace."""

from __future__ import annotations

from PySide6.QtWidgets import QFileDialog

from courtside.app.review.open_dialog import OpenReviewDialog
from courtside.core.errors import CourtsideError

from . import court_tasks as tasks
from .court_model import METHOD


class CourtRigActions:
    """Saving the registered rig and opening it in Review, for a
    :class:`~.court_page.CourtPage`."""

    def __init__(self, page) -> None:
        self.page = page
        self.review_dialog = None

    def ask_save(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self.page, "Save the registered rig",
                                              "court-rig.json", "Rig (*.json)")
        if path:
            self.save_rig(path)

    def stereo_rig(self):
        """The wizard's stereo rig when the first two cameras here are its pair, in its
        order (its relative pose is then a prior of the registration), else None."""
        out, caps = self.page.ws.model.outcome, self.page.ws.model.cameras
        cams = self.page.court.cameras
        if out is None or not out.stereo or len(caps) != 2 or len(cams) < 2:
            return None
        if [c.capture for c in cams[:2]] != list(caps):
            return None
        return out.stereo[METHOD].rig

    def save_rig(self, path: str) -> None:
        """Register every camera with a court image together (on the worker), then write
        the registered rig to ``path`` atomically."""
        try:
            request = tasks.installation_request(self.page.court.cameras,
                                                 stereo_rig=self.stereo_rig(),
                                                 previous=self.page.court.previous_rig)
        except CourtsideError as exc:
            self.page.say(str(exc), error=True)
            self.page.window.show_error("Save registered rig", str(exc))
            return
        page = self.page
        page.say("registering the cameras together …")
        page.window.run_task(
            "registering the installation", tasks.register_all, request,
            **page.fit_options(),
            on_done=lambda result: self._registered(result, request, path),
            on_failed=lambda m: page.failed(-1, "Save registered rig", m),
            on_cancelled=lambda: page.say("registering: cancelled; nothing was written"))

    def _registered(self, result, request, path: str) -> None:
        try:
            written = tasks.write_rig(path, result.rig)
        except CourtsideError as exc:
            self.page.say(str(exc), error=True)
            self.page.window.show_error("Save registered rig", str(exc))
            return
        court = self.page.court
        for reg in result.cameras:          # the poses as fused, shown as saved
            i = court.index(reg.name) if reg.name in court.names() else -1
            if i >= 0 and court.cameras[i].image is request.images[reg.name] and \
                    tasks.start_clicks(court.cameras[i].clicks) == request.points.get(reg.name):
                court.set_registration(i, reg)
        court.set_rig(result.rig, written, result.warnings)
        how = ("on the painted lines" if result.rig.registration.method == "lines"
               else "on clicked keypoints alone")
        text = f"wrote {written}: {', '.join(n for n, _ in request.cameras)} registered {how}"
        if request.left_out:
            text += f" ({', '.join(request.left_out)} left out: no court image)"
        if result.warnings:
            text += ". Warning: " + " ".join(result.warnings)
        self.page.say(text, error=bool(result.warnings))
        self.page.window.statusBar().showMessage(f"registered rig written to {written}", 8000)

    def open_in_review(self, ask: bool = True) -> bool:
        """Show the Review workspace with its Open dialog holding the registered rig."""
        window = self.page.window
        review = getattr(window, "review", None)
        if self.page.court.rig_path is None:
            self.page.say("save the registered rig first", error=True)
            return False
        if review is None:
            self.page.say("this window has no Review workspace", error=True)
            return False
        window.sidebar.setCurrentRow(window.stack.indexOf(review))
        dlg = OpenReviewDialog(review)
        dlg.rig.edit.setText(str(self.page.court.rig_path))
        self.review_dialog = dlg
        if ask and dlg.exec():
            review.open(*dlg.values())
        return True
