"""Reusable Qt views for courtside.

Widgets take plain data (numpy arrays, strings, small dataclasses), draw it and emit Qt
signals. They hold no algorithm and never call into ``core``; ``app`` wires them to the
engine.

Modules (among others)
----------------------
style
    The palette (read from ``palette.json`` of ``courtside.resources``, which the report's
    figures read too), the fonts and the plot style every widget uses.
image_view
    ``ImageView``: a zoomable image with corner, residual, epipolar-line, point and
    guide-line overlays, drawn with the items of ``overlay_items``.
layered_image_view
    ``LayeredImageView``: an image view with named overlay layers.
thumbnail_strip
    ``ThumbnailStrip``: a horizontal strip of lazily loaded thumbnails with status badges.
parameter_table
    ``ParameterTable``: a read-only table of parameters with highlighted rows and TSV copy.
blend_view
    ``BlendView``: an image view with a slider blending between two images.
residual_plot, rms_bars, heatmap, sweep_plots
    The calibration and beacon plots.
view_3d
    ``View3D``: the base of the 3D views (``Board3DView``, ``Court3DView``,
    ``NetworkView``), in 3D with OpenGL and in 2D projections without.
bounce_closeup
    ``BounceCloseupView``: the call on one bounce, drawn to scale.
health_strip
    ``HealthStrip``: the tracking health of every frame as a timeline.
"""
