"""Security rules of the house, checked on the sources: no pickle, no ``eval``/``exec``, YAML
read with safe loaders only; and the YAML readers refuse Python tags."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from courtside.core.errors import CourtsideError
from courtside.core.io import export_camera, export_rig, import_kalibr_yaml, import_ros_yaml
from tests.test_io_files import make_result, make_rig

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("core", "app", "widgets")
# Modules that run or rebuild code from data.
UNSAFE_MODULES = {"pickle", "_pickle", "cPickle", "dill", "cloudpickle", "marshal", "shelve",
                  "jsonpickle"}
SAFE_LOADERS = {"SafeLoader", "CSafeLoader", "BaseLoader", "CBaseLoader"}
UNSAFE_YAML = {"unsafe_load", "unsafe_load_all", "full_load", "full_load_all", "UnsafeLoader",
               "FullLoader", "Loader", "CLoader", "CUnsafeLoader", "CFullLoader"}


def _dotted(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value)}.{node.attr}"
    return ""


def violations(source: str, name: str = "<source>") -> list[str]:
    """What in ``source`` breaks the rules, one ``"file:line: problem"`` each."""
    found = []
    tree = ast.parse(source, filename=name)
    for node in ast.walk(tree):
        where = f"{name}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in UNSAFE_MODULES:
                    found.append(f"{where}: imports {alias.name}")
        elif isinstance(node, ast.ImportFrom):
            module = (node.module or "").split(".")[0]
            if module in UNSAFE_MODULES:
                found.append(f"{where}: imports from {node.module}")
            if module == "yaml":
                found += [f"{where}: imports yaml.{a.name}" for a in node.names
                          if a.name in UNSAFE_YAML or a.name in ("load", "load_all")]
        elif isinstance(node, ast.Call):
            func = _dotted(node.func)
            keywords = {k.arg: k.value for k in node.keywords}
            if func in ("eval", "exec", "builtins.eval", "builtins.exec", "compile"):
                found.append(f"{where}: calls {func}()")
            elif func.startswith("yaml."):
                attr = func.split(".", 1)[1]
                if attr in UNSAFE_YAML:
                    found.append(f"{where}: calls {func}()")
                elif attr in ("load", "load_all"):
                    loader = keywords.get("Loader", node.args[1] if len(node.args) > 1 else None)
                    if loader is None or _dotted(loader).split(".")[-1] not in SAFE_LOADERS:
                        found.append(f"{where}: calls {func}() without a safe Loader")
            elif func.endswith(("np.load", "numpy.load")):
                allow = keywords.get("allow_pickle")
                if isinstance(allow, ast.Constant) and allow.value is True:
                    found.append(f"{where}: calls {func}(allow_pickle=True)")
            elif func.endswith(("read_pickle", "torch.load", "joblib.load")):
                found.append(f"{where}: calls {func}()")
        elif isinstance(node, ast.Attribute) and _dotted(node).startswith("yaml."):
            if node.attr in UNSAFE_YAML:
                found.append(f"{where}: uses {_dotted(node)}")
    return found


def _sources() -> list[Path]:
    files = [p for pkg in PACKAGES if (ROOT / pkg).is_dir()
             for p in sorted((ROOT / pkg).rglob("*.py"))]
    assert any(p.parts[-2] == "io" for p in files), "the scan found no core/io sources"
    return files


def test_sources_have_no_pickle_eval_exec_or_unsafe_yaml():
    found = []
    for path in _sources():
        found += violations(path.read_text(encoding="utf-8"), str(path.relative_to(ROOT)))
    assert not found, "\n".join(found)


@pytest.mark.parametrize("source", [
    "import pickle",
    "import cPickle as p",
    "from pickle import loads",
    "import marshal",
    "eval(text)",
    "exec(code)",
    "builtins.eval(text)",
    "yaml.load(text)",
    "yaml.load(text, yaml.Loader)",
    "yaml.load(text, Loader=yaml.FullLoader)",
    "yaml.load_all(text)",
    "yaml.unsafe_load(text)",
    "yaml.full_load(text)",
    "from yaml import load",
    "from yaml import UnsafeLoader",
    "x = yaml.UnsafeLoader",
    "np.load(p, allow_pickle=True)",
    "pd.read_pickle(p)",
])
def test_the_scan_catches(source):
    assert violations(source)


@pytest.mark.parametrize("source", [
    "yaml.safe_load(text)",
    "yaml.load(text, Loader=yaml.SafeLoader)",
    "yaml.load(text, yaml.CSafeLoader)",
    "yaml.safe_dump(doc)",
    "app.exec()",
    "dialog.exec()",
    "np.load(p)",
    "json.loads(text)",
])
def test_the_scan_allows(source):
    assert not violations(source)


PYTHON_TAGS = [
    "!!python/object/apply:os.system ['touch PWNED']",
    "!!python/object/new:os.system ['touch PWNED']",
    "!!python/name:os.system",
    "!!python/module:os",
    "!!python/object:core.camera.CameraModel {fx: 1.0}",
    "!<tag:yaml.org,2002:python/object/apply:subprocess.check_call> [[touch, PWNED]]",
]


@pytest.mark.parametrize("tag", PYTHON_TAGS)
@pytest.mark.parametrize("fmt", ["ros", "kalibr"])
def test_yaml_readers_refuse_python_tags(tmp_path, monkeypatch, fmt, tag):
    monkeypatch.chdir(tmp_path)
    if fmt == "ros":
        path = export_camera(make_result(), "ros", tmp_path / "cam.yaml")[0]
        reader, key = import_ros_yaml, "image_width"
    else:
        path = export_rig(make_rig(), "kalibr", tmp_path / "camchain.yaml")[0]
        reader, key = import_kalibr_yaml, "camera_model"
    lines = path.read_text(encoding="utf-8").splitlines()
    i = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{key}:"))
    lines[i] = lines[i].split(":", 1)[0] + ": " + tag
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(CourtsideError, match=path.name):
        reader(path)
    assert not (tmp_path / "PWNED").exists()
