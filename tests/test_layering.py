"""Package layering: ``train`` depends on ``baselines``, never the other way round.

``baselines`` reaches learned runs only through loaders registered with
``baselines.registry.register_loader`` (``train`` registers its own on import and through the
``uav_chase_env.run_loaders`` entry point).
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

from baselines import registry

ROOT = Path(__file__).resolve().parents[1]
PRETRAINED = ROOT / "train" / "pretrained" / "HoverChase-v0"


def _imported_modules(path: Path) -> set[str]:
    """Top-level names of every module ``path`` imports, at module level or inside functions."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_no_baselines_source_imports_train():
    offenders = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "baselines").rglob("*.py"))
                 if "train" in _imported_modules(p)]
    assert offenders == []


def test_importing_every_baselines_module_leaves_train_unimported():
    code = (
        "import importlib, pkgutil, sys\n"
        "import baselines\n"
        "for m in pkgutil.walk_packages(baselines.__path__, 'baselines.'):\n"
        "    importlib.import_module(m.name)\n"
        "print(sorted(m for m in sys.modules if m == 'train' or m.startswith('train.')))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_the_entry_point_declared_in_pyproject_registers_train_s_loader(monkeypatch):
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    value = project["entry-points"][registry.LOADER_GROUP]["sb3"]
    monkeypatch.setattr(registry, "_LOADERS", [])
    hook = metadata.EntryPoint("sb3", value, registry.LOADER_GROUP).load()
    hook()
    hook()  # idempotent

    from train import agent

    assert registry._LOADERS == [(os.path.exists, agent.load_for_env)]


def test_register_loader_rejects_what_it_cannot_call():
    with pytest.raises(ValueError, match="predicate"):
        registry.register_loader(None, lambda d, e: None)
    with pytest.raises(ValueError, match="loader"):
        registry.register_loader(lambda d: True, "train.agent:load_run")


def _no_plugins(monkeypatch, entry_points=()):
    monkeypatch.setattr(registry, "_LOADERS", [])
    monkeypatch.setattr(registry, "_PLUGIN_ERRORS", [])
    monkeypatch.setattr(registry, "_plugins_loaded", False)
    monkeypatch.setattr(registry.metadata, "entry_points", lambda group: list(entry_points))


def test_without_train_the_error_names_the_missing_package(monkeypatch, tmp_path):
    _no_plugins(monkeypatch)
    with pytest.raises(ValueError, match=r"no loader for learned runs.*`train` package.*\[train\]"):
        registry.make_policy(str(tmp_path), None)


@pytest.mark.parametrize("value", ["no_such_plugin_pkg:register", "baselines:no_such_hook"])
def test_a_plugin_that_fails_to_load_is_named(monkeypatch, tmp_path, value):
    broken = metadata.EntryPoint("sb3", value, registry.LOADER_GROUP)
    _no_plugins(monkeypatch, [broken])
    with pytest.raises(ValueError, match=value):
        registry.make_policy(str(tmp_path), None)


def test_a_loader_missing_its_dependencies_names_the_train_extra(monkeypatch, tmp_path):
    def load_run(run_dir, env):
        raise ModuleNotFoundError("No module named 'stable_baselines3'")

    _no_plugins(monkeypatch)
    registry.register_loader(lambda d: True, load_run)
    with pytest.raises(ValueError, match=r"stable_baselines3.*train extra"):
        registry.make_policy(str(tmp_path), None)


def test_a_directory_no_loader_reads_is_reported(monkeypatch, tmp_path):
    _no_plugins(monkeypatch)
    registry.register_loader(lambda d: False, lambda d, e: None)
    with pytest.raises(ValueError, match="no registered run loader reads"):
        registry.make_policy(str(tmp_path), None)


def test_the_cli_without_train_exits_2_naming_it():
    # `train` made unimportable: the entry point (if installed) fails, nothing is registered.
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'train' or name.startswith('train.'):\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}')\n"
        "sys.meta_path.insert(0, Block())\n"
        "from baselines.evaluate import main\n"
        f"sys.exit(main(['--env', 'HoverChase-v0', '--policy', {str(PRETRAINED)!r}, '--episodes', '1',"
        " '--no-progress']))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          cwd=ROOT)
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err, err
    assert "train" in err


def test_the_cli_evaluates_the_shipped_agent():
    if not list(metadata.entry_points(group=registry.LOADER_GROUP)):
        pytest.skip("the installed project metadata predates the run-loader entry point: "
                    "reinstall the project (pip install -e .) to register it")
    proc = subprocess.run(
        [sys.executable, "-m", "baselines.evaluate", "--env", "HoverChase-v0", "--policy",
         "train/pretrained/HoverChase-v0", "--episodes", "1", "--env-kwargs", "episode_seconds=2.0",
         "--no-progress"],
        capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "learned:HoverChase-v0" in proc.stdout
