"""Benchmark of the extrinsic calibration on the simulated rig's ChArUco captures.

For each method (and with ICP refinement), prints the rotation and translation error against the
rig's true extrinsic, the corner RMSE and the time. Usage:
python bench/calibration.py [resolution_scale ...]   (default: 0.25 0.5; conf/base is 0.25)
"""

from __future__ import annotations

import sys
import time

import numpy as np

from common import Record, parameters
from depth_denoise.calibration import CalibrationParams, calibrate
from depth_denoise.geometry import rotation_angle_deg
from depth_denoise.rig.simulated import SimulatedRig


def main() -> None:
    scales = [float(arg) for arg in sys.argv[1:]] or [0.25, 0.5]
    simulate, rig_params, calibration = parameters("simulate"), parameters("rig"), parameters("dataset")["calibration"]
    record = Record("calibration")
    for scale in scales:
        rig = SimulatedRig.from_params({**simulate, "resolution_scale": scale}, rig_params, calibration["board"])
        captures = [(frame_id, rig.render_calibration(k)) for k, frame_id in enumerate(rig.calibration_ids)]
        captured = f"{len(captures)} captures at LQ {rig.lq.width}x{rig.lq.height}"
        for method in ("board_pose", "depth_points"):
            for icp in (False, True):
                params = {**calibration, "method": method, "icp": {**calibration["icp"], "enabled": icp}}
                start = time.perf_counter()
                result = calibrate(captures, rig.lq, rig.hq, CalibrationParams.from_params(params))
                seconds = time.perf_counter() - start
                error = np.linalg.inv(rig.T_lq_from_hq) @ result.T_lq_from_hq
                refined = "" if not icp else (" + ICP " + ("kept" if result.icp["accepted"] else "rejected"))
                where = f"{method}{refined}, {captured}"
                record.add(f"{where}: rotation error", rotation_angle_deg(error[:3, :3]), "deg")
                record.add(f"{where}: translation error", 1000 * np.linalg.norm(error[:3, 3]), "mm")
                record.add(f"{where}: corner RMSE", result.rmse_mm, "mm")
                record.add(f"{where}: time", seconds, "s")
    record.save()


if __name__ == "__main__":
    main()
