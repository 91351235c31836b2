"""The Court page's per-camera work: reading a court image or a video frame, finding the
court and refining on the lines (on the worker, with the status bar's progress and Cancel),
and the quick pose from the clicks alone (on the GUI thread). Each result goes into the
page's :class:`~.court_model.CourtModel`; each core error into the page's message line, the
camera's state, and (for a task) a dialog."""

from __future__ import annotations

from pathlib import Path

from courtside.core.errors import CourtsideError

from . import court_tasks as tasks


class CourtJobs:
    """Runs the Court page's core calls for its current camera."""

    def __init__(self, page) -> None:
        self.page = page

    def open_court_image(self, path: str, frame: int | None = None) -> None:
        """Read a court image (or frame ``frame`` of a video) for the current camera."""
        page = self.page
        i = page.current_index()
        if i is None:
            page.say("add a camera first: calibrate one in this wizard, or add a camera file",
                     error=True)
            return
        name = Path(path).name
        label = f"reading frame {frame} of {name}" if frame is not None else f"reading {name}"
        page.window.run_task(label, tasks.read_court_image, path, frame, pass_callbacks=False,
                             on_done=lambda img: self._image_read(i, img, path, frame),
                             on_failed=lambda m: self.failed(i, "Court image", m))

    def _image_read(self, i: int, image, path: str, frame: int | None) -> None:
        self.page.court.set_image(i, image, Path(path), frame)
        self.page.window.add_recent(str(path))

    def update_clicked_pose(self, i: int) -> None:
        """The pose from the clicks alone, or core's reason why the clicks cannot pose the
        camera (too few, on one line, contradicting each other at the stated noise)."""
        court = self.page.court
        cam = court.cameras[i]
        if len(cam.clicks) < tasks.MIN_CLICKS or cam.clicked is not None:
            return
        try:
            pose = tasks.pose_from_clicks(cam, point_sigma_px=self.page.noise.value())
        except CourtsideError as exc:
            court.set_error(i, str(exc))
            return
        court.set_clicked_pose(i, pose)

    def _ready(self):
        """The current camera and its index when it has a court image, else says so."""
        page = self.page
        cam = page.current()
        if cam is None or cam.image is None:
            page.say("open a court image for this camera first", error=True)
            return None, None
        return page.current_index(), cam

    def find_court(self) -> None:
        """Find the court in the current camera's image, without clicks."""
        i, cam = self._ready()
        if cam is None:
            return
        page = self.page
        page.say(f"{cam.name}: looking for the court …")
        image = cam.image
        page.window.run_task(
            f"finding the court in {cam.name}'s image", tasks.find_court, cam.camera,
            image, on_done=lambda det: self._found(i, det, image),
            on_failed=lambda m: self.failed(i, "Find the court", m),
            on_cancelled=lambda: page.say("finding the court: cancelled; nothing was changed"))

    def _still(self, i: int, image, clicks=None):
        """Camera ``i`` if it still has the image (and clicks) a job started from; else
        None, and the page says the result was dropped."""
        cameras = self.page.court.cameras
        cam = cameras[i] if 0 <= i < len(cameras) else None
        if cam is None or cam.image is not image or (clicks is not None
                                                     and cam.clicks != clicks):
            self.page.say("the camera's image or clicks changed while it ran: the result "
                          "was dropped; run it again", error=True)
            return None
        return cam

    def _found(self, i: int, detection, image) -> None:
        cam = self._still(i, image)
        if cam is None:
            return
        self.page.court.set_found(i, detection)
        then = ("the refinement starts from your clicks, which take precedence"
                if len(cam.clicks) >= tasks.MIN_CLICKS else
                "check the orange court over the image, then Refine on the lines")
        self.page.say(f"{cam.name}: court found (score {detection.score:.2f}); {then}")

    def refine_lines(self) -> None:
        """Refine the current camera on the painted lines, from its clicks or the court
        found."""
        i, cam = self._ready()
        if cam is None:
            return
        page = self.page
        if len(cam.clicks) < tasks.MIN_CLICKS and cam.found is None:
            page.say(f"click at least {tasks.MIN_CLICKS} keypoints, or press Find the court, "
                     "before refining on the lines", error=True)
            return
        page.say(f"{cam.name}: refining on the lines …")
        image, clicks = cam.image, dict(cam.clicks)
        page.window.run_task(
            f"refining {cam.name} on the painted lines", tasks.refine_camera, cam.name,
            cam.calibration, image, clicks,
            **page.fit_options(),
            found=cam.found, on_done=lambda reg: self._refined(i, reg, image, clicks),
            on_failed=lambda m: self.failed(i, "Refine on the lines", m),
            on_cancelled=lambda: page.say("refining: cancelled; nothing was changed"))

    def _refined(self, i: int, registration, image, clicks) -> None:
        if self._still(i, image, clicks) is None:
            return
        self.page.court.set_registration(i, registration)
        fit = registration.line_fit
        seen = sum(1 for r in registration.lines.values() if r.edge_points > 0)
        points = len(fit.edges.uv) if fit is not None else 0
        self.page.say(f"{registration.name}: refined on {seen} lines, {points} edge points, "
                      f"edge rms {registration.edge_rms_px:.2f} px")

    def failed(self, i: int, title: str, message: str) -> None:
        """A core error for camera ``i`` (-1: for none in particular): in the page's message
        line, in the camera's state and in a dialog."""
        first = message.splitlines()[0] if message else title
        if 0 <= i < len(self.page.court.cameras):
            self.page.court.set_error(i, first)
        self.page.say(first, error=True)
        self.page.window.show_error(title, message)
