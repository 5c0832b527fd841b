"""Wiring of the dataset pipeline."""

from kedro.pipeline import Node, Pipeline

from depth_denoise.pipelines.dataset.nodes import (
    align_frames,
    augment_frames,
    augmentation_figures,
    calibrate_extrinsic,
    mask_frames,
    mask_overlays,
    split_frames,
)


def create_pipeline(**kwargs) -> Pipeline:  # noqa: ANN003 - Kedro's signature
    return Pipeline(
        [
            Node(
                calibrate_extrinsic,
                inputs=["calibration_frames", "recorded_rig", "params:rig", "params:dataset.calibration"],
                outputs=["extrinsic", "calibration_residuals_plot"],
                name="calibrate",
            ),
            Node(
                align_frames,
                inputs=["raw_frames", "extrinsic", "recorded_rig", "params:rig", "params:dataset.align",
                        "params:dataset.calibration", "params:dataset.workers",
                        "params:dataset.cluster"],
                outputs="aligned_frames",
                name="align",
            ),
            Node(mask_frames, inputs=["aligned_frames", "params:dataset.mask", "params:dataset.lq_mask",
                                      "params:dataset.workers", "params:dataset.cluster"],
                 outputs="masked_frames", name="mask"),
            Node(mask_overlays, inputs=["masked_frames", "params:dataset.mask_overlays"], outputs="mask_overlays",
                 name="mask_overlays"),
            Node(split_frames, inputs=["masked_frames", "params:dataset.split"], outputs="split", name="split"),
            Node(augment_frames,
                 inputs=["masked_frames", "split", "params:dataset.augment", "params:train", "params:dataset.workers",
                         "params:dataset.cluster"],
                 outputs="augmented_frames", name="augment"),
            Node(augmentation_figures, inputs=["augmented_frames", "params:dataset.augmentation_figures"],
                 outputs="augmentation_figures", name="augmentation_figures"),
        ]
    )
