"""The parameter panel of the Beacon workspace: the network, the algorithms, the sweep.

Every field has the range the engine accepts, so an impossible value cannot be typed
(spin boxes clamp, the list fields have validators); the rest (a 3D algorithm in 2D, more
beacons than nodes) is checked by ``RunSpec`` and reported in the status line.
"""

from __future__ import annotations

from PySide6.QtCore import QRegularExpression, Signal
from PySide6.QtGui import QRegularExpressionValidator
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QDoubleSpinBox,
    QFormLayout,
    QGroupBox,
    QLineEdit,
    QListWidget,
    QListWidgetItem,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from courtside.core.beacons.experiments import VARIABLES
from courtside.core.beacons.multilateration import LINEARIZATIONS
from courtside.core.beacons.paths import PATHS
from courtside.core.beacons.radio import MODELS
from courtside.core.beacons.region import REGIONS
from courtside.core.beacons.spec import ALGORITHMS, RunSpec

from .view_model import ALGORITHM_LABELS, PARAMETER_LABELS, SweepRequest

THREE_D_ONLY = {"3d-dv-hop", "hierarchy"}
TWO_D_ONLY = {"dv-hop", "mb-dv-hop", "tmb-dv-hop", "amorphous"}
NUMBER_LIST = QRegularExpression(r"^\s*(\d+(\.\d*)?|\.\d+)(\s*[, ]\s*(\d+(\.\d*)?|\.\d+))*"
                                 r"\s*,?\s*$")
DASK_ADDRESS = QRegularExpression(r"^$|^(tcp|tls|ucx|inproc)://[\w.\-:/\[\]]+$")

PRESETS: dict[str, dict] = {
    "Fig. 6: DV-Hop vs MB vs TMB, 2D, the same networks (vary beacons)": dict(
        algorithms=["dv-hop", "mb-dv-hop", "tmb-dv-hop"], dim=2, region="square", side=100,
        nodes=100, beacons=20, radius=25, vary="beacons", values="5, 10, 15, 20, 25, 30",
        trials=20, linearization="mean"),
    "Fig. 7: DV-Hop vs MB vs TMB, 2D, different networks (vary nodes)": dict(
        algorithms=["dv-hop", "mb-dv-hop", "tmb-dv-hop"], dim=2, region="square", side=100,
        nodes=100, beacons=20, radius=25, vary="nodes", values="60, 100, 150, 200, 300",
        trials=20, linearization="mean"),
    "Fig. 8: 3D-DV-Hop vs multi-mobile-beacon hierarchy, 3D (vary beacons)": dict(
        algorithms=["3d-dv-hop", "hierarchy"], dim=3, region="square", side=50, nodes=250,
        beacons=25, radius=15, vary="beacons", values="10, 20, 30, 40", trials=10,
        linearization="mean"),
    "Literature reference: DV-Hop, 100 nodes, 100 x 100 m, 20 beacons, R 20/25/30 m": dict(
        algorithms=["dv-hop"], dim=2, region="square", side=100, nodes=100, beacons=20,
        radius=25, vary="radius", values="20, 25, 30", trials=100, linearization="last"),
}


def _spin(lo: int, hi: int, value: int, suffix: str = "") -> QSpinBox:
    w = QSpinBox()
    w.setRange(lo, hi)
    w.setValue(value)
    w.setSuffix(suffix)
    w.setKeyboardTracking(False)
    return w


def _dspin(lo: float, hi: float, value: float, suffix: str = "", decimals: int = 2,
           step: float = 1.0) -> QDoubleSpinBox:
    w = QDoubleSpinBox()
    w.setRange(lo, hi)
    w.setDecimals(decimals)
    w.setSingleStep(step)
    w.setValue(value)
    w.setSuffix(suffix)
    w.setKeyboardTracking(False)
    return w


def parse_values(text: str) -> tuple[float, ...]:
    """The numbers of a comma- or space-separated list (the validator's format)."""
    return tuple(float(t) for t in text.replace(",", " ").split())


class ParameterPanel(QWidget):
    """The network, algorithm and sweep fields, with the presets.

    Signals
    -------
    changed()
        Any field changed.
    """

    changed = Signal()

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        self.preset = QComboBox()
        self.preset.addItem("Presets: the paper's comparisons, the literature ...")
        self.preset.addItems(list(PRESETS))
        # as wide as the panel, not as its longest preset (the list shows them whole)
        self.preset.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.preset.setMinimumContentsLength(24)
        self.preset.setToolTip("apply the settings of one of the paper's figures, or of the "
                               "literature's reference experiment")
        self.preset.activated.connect(self._preset_chosen)
        lay.addWidget(self.preset)

        box = QGroupBox("Algorithms")
        bl = QVBoxLayout(box)
        self.algorithm_list = QListWidget()
        self.algorithm_list.setSelectionMode(QAbstractItemView.SelectionMode.NoSelection)
        for a in ALGORITHMS:
            item = QListWidgetItem(ALGORITHM_LABELS.get(a, a))
            item.setData(256, a)
            item.setCheckState(pg_checked(a == "dv-hop"))
            self.algorithm_list.addItem(item)
        self.algorithm_list.setMaximumHeight(150)
        bl.addWidget(self.algorithm_list)
        lay.addWidget(box)

        box = QGroupBox("Network")
        f = QFormLayout(box)
        self.dim = QComboBox()
        self.dim.addItems(["2D", "3D"])
        self.region = QComboBox()
        self.region.addItems(list(REGIONS))
        self.region.setToolTip("square (cube in 3D); c and o: the square without a notch or "
                               "a hole, where shortest paths bend")
        self.side = _dspin(1.0, 100_000.0, 100.0, " m", 1)
        self.nodes = _spin(2, 1_000_000, 100)
        self.nodes.setToolTip("every static node, beacons included")
        self.beacons = _spin(0, 100, 20)
        self.radius = _dspin(0.1, 100_000.0, 25.0, " m", 2, 0.5)
        self.radio = QComboBox()
        self.radio.addItems(list(MODELS))
        self.doi = _dspin(0.0, 0.2, 0.05, "", 3, 0.01)
        self.doi.setToolTip("degree of irregularity of the DOI radio model (0 - 0.2)")
        self.linearization = QComboBox()
        self.linearization.addItems(list(LINEARIZATIONS))
        self.linearization.setCurrentText("mean")
        self.linearization.setToolTip("eq. (11): subtract the mean equation (default) or the "
                                      "last beacon's (the literature's classic form)")
        self.seed = _spin(0, 2_000_000_000, 1)
        for name, w in (("dimension", self.dim), ("region", self.region), ("side", self.side),
                        ("nodes", self.nodes), ("static beacons", self.beacons),
                        ("radio range R", self.radius), ("radio model", self.radio),
                        ("DOI", self.doi), ("linearization", self.linearization),
                        ("seed", self.seed)):
            f.addRow(name, w)
        lay.addWidget(box)

        box = QGroupBox("Mobile beacons")
        f = QFormLayout(box)
        self.path = QComboBox()
        self.path.addItems(list(PATHS))
        self.path_spacing = _dspin(0.0, 100_000.0, 0.0, " m", 2, 1.0)
        self.path_spacing.setSpecialValueText("R (default)")
        self.broadcast_spacing = _dspin(0.0, 100_000.0, 0.0, " m", 2, 0.5)
        self.broadcast_spacing.setSpecialValueText("R / 2 (default)")
        self.mobile_beacons = _spin(0, 64, 0)
        self.mobile_beacons.setSpecialValueText("default (MB 1, TMB 3, hierarchy 3)")
        self.mobile_beacons.setToolTip("hierarchy only; MB-DV-Hop uses 1 and TMB-DV-Hop 3")
        for name, w in (("path", self.path), ("path spacing", self.path_spacing),
                        ("broadcast spacing", self.broadcast_spacing),
                        ("mobile beacons", self.mobile_beacons)):
            f.addRow(name, w)
        lay.addWidget(box)

        box = QGroupBox("Comparison sweep")
        f = QFormLayout(box)
        self.vary = QComboBox()
        self.vary.addItems(list(VARIABLES))
        self.vary.setCurrentText("radius")
        self.values = QLineEdit("20, 25, 30")
        self.values.setValidator(QRegularExpressionValidator(NUMBER_LIST, self.values))
        self.values.setToolTip("the values of the swept parameter, separated by commas")
        self.trials = _spin(1, 100_000, 10)
        self.trials.setToolTip("trials per algorithm and value; trial t uses seed S + t")
        self.executor = QComboBox()
        self.executor.addItems(["local", "serial"])
        self.executor.setToolTip("local: a process pool on this machine; serial: in this "
                                 "process (small sweeps)")
        self.dask = QLineEdit()
        self.dask.setPlaceholderText("tcp://scheduler:8786 (empty: this machine)")
        self.dask.setValidator(QRegularExpressionValidator(DASK_ADDRESS, self.dask))
        for name, w in (("vary", self.vary), ("values", self.values),
                        ("trials", self.trials), ("executor", self.executor),
                        ("Dask scheduler", self.dask)):
            f.addRow(name, w)
        lay.addWidget(box)
        lay.addStretch(1)

        self.dim.currentIndexChanged.connect(self._dim_changed)
        self.nodes.valueChanged.connect(lambda v: self.beacons.setMaximum(v))
        self.radio.currentTextChanged.connect(
            lambda t: self.doi.setEnabled(t == "doi"))
        for w in (self.side, self.nodes, self.beacons, self.radius, self.doi, self.seed,
                  self.path_spacing, self.broadcast_spacing, self.mobile_beacons, self.trials):
            w.valueChanged.connect(self.changed)
        for w in (self.region, self.radio, self.linearization, self.path, self.vary,
                  self.executor):
            w.currentIndexChanged.connect(self.changed)
        self.algorithm_list.itemChanged.connect(self.changed)
        self.beacons.setMaximum(self.nodes.value())
        self.doi.setEnabled(False)
        self._dim_changed()

    # ---------------------------------------------------------------- fields
    @property
    def dimension(self) -> int:
        return 3 if self.dim.currentIndex() == 1 else 2

    def _dim_changed(self) -> None:
        d = self.dimension
        for i in range(self.algorithm_list.count()):
            item = self.algorithm_list.item(i)
            a = item.data(256)
            ok = not ((d == 2 and a in THREE_D_ONLY) or (d == 3 and a in TWO_D_ONLY))
            flags = item.flags()
            from PySide6.QtCore import Qt

            item.setFlags(flags | Qt.ItemFlag.ItemIsEnabled if ok
                          else flags & ~Qt.ItemFlag.ItemIsEnabled)
            if not ok:
                item.setCheckState(Qt.CheckState.Unchecked)
            item.setToolTip("" if ok else f"a {'3D' if d == 2 else '2D'} algorithm")
        self.changed.emit()

    def algorithms(self) -> list[str]:
        """The checked algorithms, in list order."""
        from PySide6.QtCore import Qt

        out = []
        for i in range(self.algorithm_list.count()):
            item = self.algorithm_list.item(i)
            if item.checkState() == Qt.CheckState.Checked:
                out.append(item.data(256))
        return out

    def set_algorithms(self, algorithms: list[str]) -> None:
        from PySide6.QtCore import Qt

        for i in range(self.algorithm_list.count()):
            item = self.algorithm_list.item(i)
            item.setCheckState(Qt.CheckState.Checked if item.data(256) in algorithms
                               else Qt.CheckState.Unchecked)

    #: Every field of the panel, as a session stores it (:meth:`state`).
    FIELDS = ("region", "side", "nodes", "beacons", "radius", "radio", "doi", "linearization",
              "seed", "path", "path_spacing", "broadcast_spacing", "mobile_beacons", "vary",
              "values", "trials", "executor", "dask")

    def state(self) -> dict:
        """The panel's fields as plain values (for a session file)."""
        out: dict = {"dim": self.dimension, "algorithms": self.algorithms()}
        for name in self.FIELDS:
            w = getattr(self, name)
            out[name] = (w.value() if hasattr(w, "value") else
                         w.currentText() if hasattr(w, "currentText") else w.text())
        return out

    def set_state(self, state: dict) -> None:
        """Set the fields from :meth:`state`'s output; unknown or invalid values are
        ignored (each field keeps its own range)."""
        if state.get("dim") in (2, 3):
            self.dim.setCurrentIndex(0 if state["dim"] == 2 else 1)
        if isinstance(state.get("algorithms"), list):
            self.set_algorithms([str(a) for a in state["algorithms"]])
        if isinstance(state.get("nodes"), int):
            self.beacons.setMaximum(max(state["nodes"], 1))
        for name in self.FIELDS:
            if name not in state:
                continue
            w, v = getattr(self, name), state[name]
            if hasattr(w, "setValue") and isinstance(v, int | float) and \
                    not isinstance(v, bool):
                w.setValue(v)
            elif hasattr(w, "setCurrentText") and isinstance(v, str):
                if w.findText(v) >= 0:
                    w.setCurrentText(v)
            elif hasattr(w, "setText") and isinstance(v, str):
                w.setText(v)
        self.changed.emit()

    def spec(self, algorithm: str) -> RunSpec:
        """The run of ``algorithm`` with these fields (``RunSpec`` checks the rest).

        Raises
        ------
        BeaconInputError
        """
        mobile = algorithm in ("mb-dv-hop", "tmb-dv-hop", "hierarchy")
        mb = self.mobile_beacons.value() if algorithm == "hierarchy" else 0
        return RunSpec(
            algorithm, nodes=self.nodes.value(), beacons=self.beacons.value(),
            radius=self.radius.value(), dim=self.dimension, region=self.region.currentText(),
            side=self.side.value(), seed=self.seed.value(), radio=self.radio.currentText(),
            doi=self.doi.value() if self.radio.currentText() == "doi" else 0.0,
            linearization=self.linearization.currentText(),
            mobile_beacons=mb or None, path=self.path.currentText(),
            path_spacing=(self.path_spacing.value() or None) if mobile else None,
            broadcast_spacing=(self.broadcast_spacing.value() or None) if mobile else None)

    def sweep_request(self) -> SweepRequest:
        """The sweep these fields describe (checked by core before any trial runs)."""
        algs = self.algorithms()
        from courtside.core.beacons import BeaconInputError

        if not algs:
            raise BeaconInputError("choose at least one algorithm")
        text = self.values.text()
        if not self.values.hasAcceptableInput() or not parse_values(text):
            raise BeaconInputError(f"give the values of {self.vary.currentText()} as numbers "
                                   "separated by commas, e.g. 20, 25, 30")
        dask = self.dask.text().strip() or None
        return SweepRequest(self.spec(algs[0]), tuple(algs), self.vary.currentText(),
                            parse_values(text), self.trials.value(),
                            self.executor.currentText(), dask)

    def x_label(self) -> str:
        return PARAMETER_LABELS.get(self.vary.currentText(), self.vary.currentText())

    # ---------------------------------------------------------------- presets
    def _preset_chosen(self, index: int) -> None:
        if index > 0:
            self.apply_preset(self.preset.itemText(index))

    def apply_preset(self, name: str) -> None:
        """Set every field of preset ``name`` (a key of :data:`PRESETS`)."""
        p = PRESETS[name]
        self.dim.setCurrentIndex(0 if p["dim"] == 2 else 1)
        self.set_algorithms(p["algorithms"])
        self.region.setCurrentText(p["region"])
        self.side.setValue(p["side"])
        self.nodes.setValue(p["nodes"])
        self.beacons.setMaximum(p["nodes"])
        self.beacons.setValue(p["beacons"])
        self.radius.setValue(p["radius"])
        self.radio.setCurrentText("unit-disk")
        self.linearization.setCurrentText(p["linearization"])
        self.vary.setCurrentText(p["vary"])
        self.values.setText(p["values"])
        self.trials.setValue(p["trials"])
        self.path.setCurrentText("scan")
        self.path_spacing.setValue(0.0)
        self.broadcast_spacing.setValue(0.0)
        self.mobile_beacons.setValue(0)
        self.changed.emit()


def pg_checked(on: bool):
    """``Qt.CheckState`` for a bool."""
    from PySide6.QtCore import Qt

    return Qt.CheckState.Checked if on else Qt.CheckState.Unchecked
