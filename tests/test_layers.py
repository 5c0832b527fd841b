"""The layering rules: the library never imports Kedro, and the deployed chain never imports
Lightning. Every submodule outside the Kedro edge (the two command lines, the configuration reader,
hooks, settings, pipelines and Kedro datasets) is imported in a fresh interpreter and must leave
Kedro unloaded; every submodule of deploy/ and evaluation/ and the predict and evaluate pipelines,
in another, must leave Lightning unloaded."""

import pkgutil
import subprocess
import sys

import pytest

import depth_denoise

EDGE = ("cli", "commands", "config", "hooks", "settings", "pipeline_registry", "__main__", "pipelines", "datasets")


def library_modules() -> list[str]:
    """Every module of the package outside the Kedro edge."""
    return sorted(module.name for module in pkgutil.walk_packages(depth_denoise.__path__, "depth_denoise.")
                  if module.name.split(".")[1] not in EDGE)


def imports_without(modules: list[str], package: str) -> None:
    """Import `modules` in order in a fresh interpreter; fail naming the first that loads `package`."""
    code = "\n".join([
        "import importlib, sys",
        f"for name in {modules!r}:",
        "    importlib.import_module(name)",
        f"    loaded = [m for m in sys.modules if m == {package!r} or m.startswith({package + '.'!r})]",
        "    if loaded:",
        "        sys.exit(f'{name} imported {loaded[0]}')",
    ])
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]


@pytest.mark.slow
def test_every_library_module_imports_without_kedro():
    modules = library_modules()
    assert {"depth_denoise.deploy.run", "depth_denoise.model.training", "depth_denoise.rig.simulated"} <= set(modules)
    imports_without(modules, "kedro")


@pytest.mark.slow
def test_the_deployed_chain_and_the_evaluation_import_without_lightning():
    """`depth-denoise predict`, `live` and `export` and the evaluation load a checkpoint by torch
    alone (`model.network.load_network`): Lightning is the training's."""
    modules = [name for name in library_modules() if name.split(".")[1] in ("deploy", "evaluation")]
    modules += ["depth_denoise.pipelines.evaluate.nodes", "depth_denoise.pipelines.predict.nodes"]
    assert {"depth_denoise.deploy.run", "depth_denoise.evaluation.score"} <= set(modules)
    imports_without(modules, "pytorch_lightning")
