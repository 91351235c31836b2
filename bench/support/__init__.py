"""What the benchmarks share: the target check and result files (``common``), OpenCV's
side of the calibration comparisons (``calibration``), memory readings (``memory``), and
the parts of the load benchmark (``load_*``). Every script directly in ``bench/`` is a
benchmark; nothing in this package is one."""
