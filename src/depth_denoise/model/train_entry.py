"""One training process of a multi-process run: `python -m depth_denoise.model.train_entry
REQUEST.json`, started by `training.launch` under torchrun or srun (Lightning reads the rank
from their environment). Every process fits its share; rank 0 writes `result.json` beside the
request for the waiting `train` node."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from depth_denoise.entry import exit_without_collecting, importing_without_collecting


def main(request_path: str) -> None:
    exit_without_collecting()
    with importing_without_collecting():  # torch, Lightning: imported here, not above
        import torch.distributed

        from depth_denoise.files import atomic_file
        from depth_denoise.frames import FrameStore
        from depth_denoise.model.params import TrainParams
        from depth_denoise.model.training import train
        from depth_denoise.tracking import TrackedRun
    request_file = Path(request_path)
    request = json.loads(request_file.read_text())
    training = train(FrameStore(request["augmented"]), FrameStore(request["masked"]), request["split"],
                     TrainParams.from_params(request["params"]), Path(request["models_dir"]),
                     TrackedRun(**request["tracked"]) if request["tracked"] else None)
    if not torch.distributed.is_initialized() or torch.distributed.get_rank() == 0:
        with atomic_file(request_file.with_name("result.json")) as file:
            file.write(json.dumps({"summary": training.summary, "metrics_csv": str(training.metrics_csv)}).encode())


if __name__ == "__main__":
    main(*sys.argv[1:])
