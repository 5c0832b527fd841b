"""The rig's cameras and extrinsic, from parameters or from what a frame source recorded."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from depth_denoise.errors import InputError
from depth_denoise.geometry import Camera, DepthStream, validate_extrinsic


def rig_cameras(
    rig: Mapping[str, Any], recorded: Mapping[str, Any] | None = None
) -> tuple[Camera, Camera]:
    """(lq, hq) cameras: from `data/01_raw/rig.yml` (`recorded`) when a frame source wrote it,
    else from the `rig` parameters."""
    if recorded:
        return (Camera.from_dict(_section(recorded, "lq", "data/01_raw/rig.yml"), "data/01_raw/rig.yml lq"),
                Camera.from_dict(_section(recorded, "hq", "data/01_raw/rig.yml"), "data/01_raw/rig.yml hq"))
    return (Camera.from_dict(_section(rig, "lq", "parameters rig"), "rig.lq"),
            Camera.from_dict(_section(rig, "hq", "parameters rig"), "rig.hq"))


def rig_depth_stream(rig: Mapping[str, Any], recorded: Mapping[str, Any] | None = None) -> DepthStream | None:
    """The LQ camera's depth stream before its registration to color (`lq_depth`: its imager and
    the factory depth → color extrinsic), from the same source as `rig_cameras`; None when it
    records none (frames then carry no `lq_depth_native`)."""
    values, source = (recorded, "data/01_raw/rig.yml lq_depth") if recorded else (rig, "parameter rig.lq_depth")
    return None if values.get("lq_depth") is None else DepthStream.from_dict(values["lq_depth"], source)


def rig_extrinsic(rig: Mapping[str, Any], calibration: Mapping[str, Any] | None = None,
                  max_rmse_mm: float | None = None) -> np.ndarray:
    """The HQ → LQ extrinsic (4x4, metres): `T_lq_from_hq` of `data/02_aligned/extrinsic.json`
    when calibration has run (refused when its corner RMSE exceeds `max_rmse_mm`), else the
    `rig.extrinsic` parameter."""
    if calibration:
        if "T_lq_from_hq" not in calibration:
            raise InputError("data/02_aligned/extrinsic.json has no key T_lq_from_hq")
        rmse = calibration.get("rmse_mm")
        if max_rmse_mm is not None and calibration.get("num_frames") and not (rmse is not None and rmse <= max_rmse_mm):
            raise InputError(f"data/02_aligned/extrinsic.json: the calibration's corner RMSE is {rmse} mm, above "
                             f"dataset.calibration.max_rmse_mm = {max_rmse_mm}: the extrinsic is wrong. Check the "
                             "cameras' intrinsics (data/01_raw/rig.yml, rig.lq / rig.hq) and the board "
                             "(dataset.calibration.board); the residuals per capture are in "
                             "data/08_reporting/calibration_residuals.png")
        return validate_extrinsic(calibration["T_lq_from_hq"], "data/02_aligned/extrinsic.json T_lq_from_hq")
    if "extrinsic" not in rig:
        raise InputError("parameter rig.extrinsic is missing (and no calibration result exists)")
    return validate_extrinsic(rig["extrinsic"], "parameter rig.extrinsic")


def _section(values: Mapping[str, Any], key: str, source: str) -> Mapping[str, Any]:
    if not isinstance(values.get(key), Mapping):
        raise InputError(f"{source} has no camera section {key!r}")
    return values[key]
