"""The layout of an evaluation's metrics.json, which the evaluation writes and the report, the
tracking and the docs read: its methods' names and where each one's figures lie."""

from __future__ import annotations

from typing import Any

INPUT, PREDICTION, DEPLOYED = "input", "prediction", "deployed"
TARGET, GROUND_TRUTH, GROUND_TRUTH_FULL = "target", "ground_truth", "ground_truth_full_mask"
TARGET_TRUSTED = "target_trusted"  # the aligned HQ depth over the trusted region (`geometry.trusted_region`)
_IT_OT = ("it_ot_percent", "it_ot_ci95")


def methods(section: dict[str, Any], reference: str = TARGET) -> dict[str, dict[str, Any]]:
    """Each method's figures on one split of metrics.json (its `l1`, `mse`, ... summaries and, but
    for the input, `it_ot_percent` and `it_ot_ci95`) against `reference` (TARGET: the aligned HQ
    depth; TARGET_TRUSTED: the same over the trusted region, where the store has it, without the
    prediction, which has depth only inside the paper's mask; GROUND_TRUTH or GROUND_TRUTH_FULL:
    the simulated truth, where measured), by the names metrics.json nests them under: input,
    prediction, deployed, baselines/<name>, ablations/<name> (against the target, and the truth
    over the whole true mask) and target_floor (against the target only, over either region)."""
    deployed = section.get(DEPLOYED, {})
    if reference == TARGET_TRUSTED:
        trusted = section[reference]
        return ({INPUT: trusted["input"], DEPLOYED: trusted[DEPLOYED]}
                | {f"{group}/{name}": figures for group in ("baselines", "ablations")
                   for name, figures in trusted[group].items()}
                | ({"target_floor": trusted["target_floor"]} if "target_floor" in trusted else {}))
    if reference != TARGET:
        truth = section[reference]
        chain = truth.get(DEPLOYED, deployed.get(reference))
        return ({INPUT: truth["input"], PREDICTION: truth["prediction"]}
                | ({DEPLOYED: chain} if chain is not None else {})
                | {f"baselines/{name}": figures for name, figures in truth["baselines"].items()}
                | {f"ablations/{name}": figures for name, figures in truth.get("ablations", {}).items()})
    return ({INPUT: section["input_target"],
             PREDICTION: section["prediction_target"] | {key: section[key] for key in _IT_OT}}
            | ({DEPLOYED: deployed["prediction_target"] | {key: deployed[key] for key in _IT_OT}} if deployed else {})
            | {f"baselines/{name}": figures for name, figures in section["baselines"].items()}
            | {f"ablations/{name}": figures for name, figures in section.get("ablations", {}).items()}
            | ({"target_floor": section["target_floor"]} if "target_floor" in section else {}))
