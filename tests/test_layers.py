"""The layering rules: the library never imports Kedro, and the deployed chain never imports
Lightning. In one fresh interpreter every submodule of deploy/ and evaluation/ is imported and must
leave both unloaded; then a forked copy imports the predict and evaluate pipelines, which must
leave Lightning unloaded, while the interpreter imports every other submodule outside the Kedro
edge (the two command lines, the configuration reader, hooks, settings, pipelines and Kedro
datasets), which must leave Kedro unloaded."""

import json
import pkgutil
import subprocess
import sys

import pytest

import depth_denoise

EDGE = ("cli", "commands", "config", "hooks", "settings", "pipeline_registry", "__main__", "pipelines", "datasets")
DEPLOYED = ("deploy", "evaluation")
CHECK = """
import importlib, json, os, sys

def check(names, packages):
    for name in names:
        importlib.import_module(name)
        loaded = [m for m in sys.modules if m.split(".")[0] in packages]
        if loaded:
            sys.exit(f"{name} imported {loaded[0]}")

deployed, nodes, rest = json.loads(sys.argv[1])
check(deployed, ("kedro", "pytorch_lightning"))
child = os.fork()  # the two rules part here: the pipelines' nodes load Kedro, the training Lightning
if child == 0:
    try:
        check(nodes, ("pytorch_lightning",))
    except SystemExit as stop:
        print(stop, file=sys.stderr, flush=True)
        os._exit(1)
    os._exit(0)
check(rest, ("kedro",))
sys.exit(os.waitstatus_to_exitcode(os.waitpid(child, 0)[1]))
"""


def library_modules() -> list[str]:
    """Every module of the package outside the Kedro edge."""
    return sorted(module.name for module in pkgutil.walk_packages(depth_denoise.__path__, "depth_denoise.")
                  if module.name.split(".")[1] not in EDGE)


@pytest.mark.slow(seconds=10)
def test_the_library_never_imports_kedro_and_the_deployed_chain_never_imports_lightning():
    """`depth-denoise predict`, `live` and `export` and the evaluation load a checkpoint by torch
    alone (`model.network.load_network`): Lightning is the training's."""
    modules = library_modules()
    assert {"depth_denoise.deploy.run", "depth_denoise.model.training", "depth_denoise.rig.simulated",
            "depth_denoise.evaluation.score"} <= set(modules)
    deployed = [name for name in modules if name.split(".")[1] in DEPLOYED]
    nodes = ["depth_denoise.pipelines.evaluate.nodes", "depth_denoise.pipelines.predict.nodes"]
    rest = [name for name in modules if name not in deployed]
    result = subprocess.run([sys.executable, "-c", CHECK, json.dumps([deployed, nodes, rest])],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
