"""Reusable Qt views for courtside.

Widgets take plain data (numpy arrays, strings, small dataclasses), draw it and emit Qt
signals. They hold no algorithm and never call into ``core``; ``app`` wires them to the
engine.

Modules (among others)
----------------------
image_view
    ``ImageView``: a zoomable image with corner, residual, epipolar-line, point and
    guide-line overlays.
thumbnail_strip
    ``ThumbnailStrip``: a horizontal strip of lazily loaded thumbnails with status badges.
parameter_table
    ``ParameterTable``: a read-only table of parameters with highlighted rows and TSV copy.
blend_view
    ``BlendView``: an image view with a slider blending between two images.
"""
