"""The application's look, from :mod:`courtside.resources`: the icon (the window's and the
task bar's) and the Qt style sheet applied at start."""

from __future__ import annotations

from importlib import resources

from PySide6.QtCore import QByteArray, QRectF, QSize, Qt
from PySide6.QtGui import QIcon, QImage, QPainter, QPixmap
from PySide6.QtSvg import QSvgRenderer
from PySide6.QtWidgets import QApplication

from courtside.core.errors import CourtsideError

RESOURCES = "courtside.resources"
ICON = "courtside.svg"
STYLE_SHEET = "courtside.qss"
DESKTOP_FILE = "courtside"      # courtside.desktop: what a desktop matches the windows to
ICON_SIZES = (16, 22, 24, 32, 48, 64, 128, 256)


def resource_bytes(name: str) -> bytes:
    """The bytes of the resource ``name`` (``courtside.svg``, ``courtside.qss`` ...)."""
    try:
        return resources.files(RESOURCES).joinpath(name).read_bytes()
    except OSError as exc:
        raise CourtsideError(f"the resource {name} of courtside is missing ({exc}); "
                             "reinstall courtside") from None


def render_svg(data: bytes, size: int) -> QImage:
    """An SVG drawn into a transparent ``size`` x ``size`` image (ARGB32)."""
    renderer = QSvgRenderer(QByteArray(data))
    if not renderer.isValid():
        raise CourtsideError("the application icon is not a valid SVG; reinstall courtside")
    image = QImage(QSize(size, size), QImage.Format.Format_ARGB32_Premultiplied)
    image.fill(Qt.GlobalColor.transparent)
    painter = QPainter(image)
    painter.setRenderHint(QPainter.RenderHint.Antialiasing)
    renderer.render(painter, QRectF(0, 0, size, size))
    painter.end()
    return image


def app_icon() -> QIcon:
    """The courtside icon (a tennis ball over a court line), at the usual icon sizes."""
    data = resource_bytes(ICON)
    icon = QIcon()
    for size in ICON_SIZES:
        icon.addPixmap(QPixmap.fromImage(render_svg(data, size)))
    return icon


def style_sheet() -> str:
    """The application's Qt style sheet."""
    return resource_bytes(STYLE_SHEET).decode("utf-8")


def apply_appearance(app: QApplication) -> None:
    """Give the application its icon, its desktop entry's name and its style sheet."""
    app.setWindowIcon(app_icon())
    app.setDesktopFileName(DESKTOP_FILE)
    app.setStyleSheet(style_sheet())
