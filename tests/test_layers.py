"""The layering rule: the library never imports Kedro. Every submodule outside the Kedro edge
(the two command lines, the configuration reader, hooks, settings, pipelines and Kedro datasets) is
imported in a fresh interpreter and must leave Kedro unloaded."""

import pkgutil
import subprocess
import sys

import depth_denoise

EDGE = ("cli", "commands", "config", "hooks", "settings", "pipeline_registry", "__main__", "pipelines", "datasets")


def library_modules() -> list[str]:
    """Every module of the package outside the Kedro edge."""
    return sorted(module.name for module in pkgutil.walk_packages(depth_denoise.__path__, "depth_denoise.")
                  if module.name.split(".")[1] not in EDGE)


def test_every_library_module_imports_without_kedro():
    modules = library_modules()
    assert {"depth_denoise.deploy.run", "depth_denoise.model.training", "depth_denoise.rig.simulated"} <= set(modules)
    code = "\n".join([
        "import importlib, sys",
        f"for name in {modules!r}:",
        "    importlib.import_module(name)",
        "    loaded = [m for m in sys.modules if m == 'kedro' or m.startswith('kedro.')]",
        "    if loaded:",
        "        sys.exit(f'{name} imported {loaded[0]}')",
    ])
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
