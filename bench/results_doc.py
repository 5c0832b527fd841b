"""docs/results.md and the README's results table from the record of `bench/demo.py` (the default
pipeline's run and the metrics.json its evaluation wrote): every figure in them is read from it."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from depth_denoise.metrics_layout import GROUND_TRUTH, GROUND_TRUTH_FULL, TARGET_TRUSTED, methods

#: the rows of the tables against the aligned HQ depth: name, and where metrics.json keeps them
ROWS = (("input (the D435)", "input"), ("bilateral", "baselines/bilateral"),
        ("RealSense chain (on the registered depth)", "baselines/realsense"),
        ("RealSense chain on the D435's own depth, then registered", "baselines/realsense_native"),
        ("`fine_band_only` (the deployed chain, the network's correction zero)", "ablations/fine_band_only"),
        ("`network_no_band` (the deployed chain without the fine band)", "ablations/network_no_band"),
        ("`no_refinement` (the deployed chain without its refinement head)", "ablations/no_refinement"),
        ("**deployed** (a D435 alone: the LQ-only mask, where the model takes a mask)", "deployed"),
        ("the paper's chain (the HQ-derived mask, where the model takes one)", "prediction"),
        ("the floor: the simulated truth", "target_floor"))
#: the rows of the paired differences and of the tables against the ground truth
PAIRED = (("bilateral", "bilateral"), ("RealSense chain", "realsense"), ("RealSense chain, native", "realsense_native"),
          ("`fine_band_only`", "fine_band_only"), ("`network_no_band`", "network_no_band"),
          ("`no_refinement`", "no_refinement"))
TRUTH = (("the paper's chain", "prediction"), ("deployed", "deployed"), ("bilateral", "baselines/bilateral"),
         ("RealSense chain", "baselines/realsense"), ("RealSense chain, native", "baselines/realsense_native"))
SPLITS = (("test", None), ("unseen", "unseen"))
#: each split as the text names it
WHERE = {"test": "the test split", "unseen": "the unseen objects"}
#: the methods of the regions' table, in its order
REGION_COLUMNS = ("deployed", "fine_band_only", "network_no_band", "bilateral", "realsense", "realsense_native",
                  "prediction")


def interval(values: list[float], digits: int = 2) -> str:
    return f"[{values[0]:.{digits}f}, {values[1]:.{digits}f}]"


def it_ot(figures: dict[str, Any], bold: bool = False) -> str:
    """"60.4 % [48.4, 71.4]", or "" for the input."""
    if "it_ot_percent" not in figures:
        return ""
    value = f"{figures['it_ot_percent']:.1f} %"
    return f"{f'**{value}**' if bold else value} {interval(figures['it_ot_ci95'], 1)}"


def l1(figures: dict[str, Any]) -> str:
    return f"{figures['l1']['median']:.2f} {interval(figures['l1']['ci95'])}"


def paired(value: float, ci95: list[float], digits: int) -> str:
    """A signed difference and its interval, with real minus signs: "−46.2 [−67.7, −24.3]"."""
    return f"{value:+.{digits}f} [{ci95[0]:+.{digits}f}, {ci95[1]:+.{digits}f}]".replace("-", "−")


def splits(metrics: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    return [(name, metrics if key is None else metrics[key]) for name, key in SPLITS]


def learned(section: dict[str, Any]) -> tuple[int, int]:
    """The deployed chain's IT/OT points below 100, and how many of them `fine_band_only` lacks."""
    deployed = section["deployed"]["it_ot_percent"]
    band = section["ablations"]["fine_band_only"]["it_ot_percent"]
    return round(100 - deployed), round(band - deployed)


def left_out(metrics: dict[str, Any]) -> str:
    """What the LQ-only mask leaves out of the evaluated pixels, or that the model takes no mask."""
    if metrics["deployed"].get("mask") == "none":
        return ("The model takes no mask: the deployed chain denoises the whole frame, and on the evaluated pixels "
                "it is the paper's chain.")
    if metrics["deployed"].get("mask") == "box":
        return ("The model takes no mask; the deployed chain denoises the LQ-only mask's bounding box (where its "
                "refinement head runs) and keeps the LQ depth outside it. On the evaluated pixels inside that box it "
                "is the paper's chain.")
    outside = [section["deployed"]["outside_lq_mask"] for _, section in splits(metrics)]

    def both(key: str, scale: float = 100.0) -> str:
        return " and ".join(f"{scale * part[key]:.1f} %" for part in outside)

    return (f"It leaves out {both('pixel_share')} of the evaluated pixels (test, unseen), which hold "
            f"{both('input_squared_error_share')} of the input's squared error (summed over the pixels): the "
            "deployed chain keeps the LQ depth there, where the paper's chain, given the HQ-derived mask, leaves "
            f"{both('prediction_it_ot_percent', 1.0)} of it (IT/OT there).")


def source(record: dict[str, Any]) -> str:
    """Where the figures come from: the command, commit, date and machine of the record."""
    machine = record["machine"]
    simd = f", {machine['simd']}" if machine.get("simd") else ""
    return (f"`{record['command']}` at commit `{record['commit'][:12]}`, {record['date']}, on "
            f"{machine['cores']} cores ({machine['cpu']}{simd}), {machine['gpu'] or 'no GPU'}")


def readme_block(record: dict[str, Any]) -> str:
    """The README's table of the test split and the sentences beside it."""
    metrics = record["metrics"]
    lines = [f"On the {len(metrics['test_frames'])} test frames of the default data ({source(record)}; IT/OT with "
             "its 95 % interval):", "", "| method | IT/OT | median L1 (mm) | mean MSE (mm²) |",
             "| --- | --- | --- | --- |"]
    short = {"input": "input (the D435)", "baselines/realsense": "RealSense chain (registered depth)",
             "baselines/realsense_native": "RealSense chain (its own depth, then registered)",
             "ablations/fine_band_only": "`fine_band_only`", "deployed": "**deployed** (D435 alone)",
             "prediction": "the paper's chain (HQ mask)", "target_floor": "the floor (the truth vs the aligned HQ)"}
    for label, where in rows(metrics):
        if where in ("ablations/network_no_band", "ablations/no_refinement"):
            continue
        figures = methods(metrics)[where]
        lines.append(f"| {short.get(where, label)} | {it_ot(figures, where == 'deployed')} | "
                     f"{figures['l1']['median']:.2f} | {figures['mse']['mean']:.1f} |")
    points, from_network = learned(metrics)
    paper = metrics["paper_protocol"]
    lines += ["", f"Of the deployed chain's {points} IT/OT points, {from_network} are learned (it against "
              f"`fine_band_only`). It {beats(metrics)}. The paper's protocol: "
              f"{paper['input']['mse']['mean']:.1f} → {paper['prediction']['mse']['mean']:.1f} mm², IT/OT "
              f"{paper['prediction']['it_ot_percent']:.1f} % (the paper: 261.17 → 103.74, 39.72 %). "
              f"{goals(metrics)} More: [docs/results.md](docs/results.md)."]
    return "\n".join(lines)


#: the edge-learning network's goals: IT/OT bounds (%) of the deployed chain, by split and on the edge band
GOALS = {"test": 50.0, "unseen": 60.0, "edge": 75.0}
#: ...its IT/OT points below `fine_band_only` on each split, at least
LEARNED_POINTS = 20
#: ...and the rows its paired MSE interval must lie below 0 against, on each split
MUST_BEAT = ("bilateral", "realsense", "realsense_native", "fine_band_only")


def goals(metrics: dict[str, Any]) -> str:
    """The goals the deployed chain misses, by how much: IT/OT at most GOALS on each split and on
    the test split's edge band, at least LEARNED_POINTS below `fine_band_only` on each split, a
    paired MSE interval below 0 against each of MUST_BEAT on each split, and the [0,10) mm bin's
    median L1 at most the input's on each split."""
    deployed = {name: section["deployed"]["it_ot_percent"] for name, section in splits(metrics)}
    deployed["edge"] = metrics["regions"]["edge"]["it_ot_percent"]["deployed"]
    where = WHERE | {"edge": "the test split's edge band"}
    missed = [f"IT/OT {deployed[name]:.1f} % on {where[name]} (goal ≤ {bound:.0f} %)"
              for name, bound in GOALS.items() if deployed[name] > bound]
    labels = {key: label for label, key in PAIRED}
    for name, section in splits(metrics):
        points = learned(section)[1]
        if points < LEARNED_POINTS:
            missed.append(f"{points} IT/OT points below `fine_band_only` on {where[name]} "
                          f"(goal ≥ {LEARNED_POINTS})")
        vs = section["deployed"]["vs"]
        ends = [f"{labels[key]} {vs[key]['mse_diff_ci95'][1]:+.1f}".replace("-", "−")
                for key in unbeaten(section, MUST_BEAT)]
        if ends:
            missed.append(f"paired MSE intervals on {where[name]} whose upper end is not below 0 (against "
                          f"{', '.join(ends)} mm²)")
        low_bin = section["deployed"]["prediction_target"]["l1_0_10"]["median"]
        input_bin = section["input_target"]["l1_0_10"]["median"]
        if low_bin > input_bin:
            missed.append(f"a [0,10) mm bin's L1 of {low_bin:.2f} mm on {where[name]} (goal ≤ the input's "
                          f"{input_bin:.2f})")
    return ("The deployed chain meets the accuracy goals set for it." if not missed
            else "Accuracy goals not yet met by the deployed chain: " + "; ".join(missed) + ".")


def unbeaten(section: dict[str, Any], keys: Sequence[str]) -> list[str]:
    """Those of `keys` (rows of `deployed.vs`) the deployed chain does not beat on `section`'s split:
    the paired interval of the per-frame MSE difference (deployed − row) does not lie below 0."""
    vs = section["deployed"]["vs"]
    return [key for key in keys if vs[key]["mse_diff_ci95"][1] >= 0]


def beats(metrics: dict[str, Any]) -> str:
    """Which rows the deployed chain beats on each split by its paired intervals: "beats every
    other row on both splits (...)"."""
    parts = []
    for name, section in splits(metrics):
        where = f"on {WHERE[name]}"
        vs = section["deployed"]["vs"]
        others = [(label, key) for label, key in PAIRED if key in vs]
        lost = unbeaten(section, [key for _, key in others])
        missed = [f"{label} ({paired(vs[key]['mse_diff_mean'], vs[key]['mse_diff_ci95'], 1)} mm²)"
                  for label, key in others if key in lost]
        parts.append(f"every other row {where}" if not missed else f"none of the others {where}"
                     if len(missed) == len(others) else f"all but {', '.join(missed)} {where}")
    text = "every other row on both splits" if all(part.startswith("every") for part in parts) else " and ".join(parts)
    return f"beats {text} (the paired interval of the MSE difference excludes 0)"


def rows(section: dict[str, Any], reference: str = "target") -> list[tuple[str, str]]:
    """The `ROWS` that `section` has figures for against `reference` (a model without a refinement
    head has no `no_refinement`; the trusted region has no prediction)."""
    present = methods(section, reference)
    return [(label, where) for label, where in ROWS if where in present]


def trusted_block(metrics: dict[str, Any]) -> str:
    """The methods on the trusted region: the table and the sentence before it."""
    ratio = [section[TARGET_TRUSTED]["pixel_ratio"] for _, section in splits(metrics)]
    lines = ["**The trusted region** (`target_trusted`): where the aligned HQ depth can be trusted, edges included: "
             "the HQ-derived mask before its LQ refinement, less the pixels whose 3x3 neighbourhood of aligned HQ "
             "depth spans more than 10 mm (a depth step: which surface the pixel sees is uncertain). It holds "
             f"{100 * ratio[0]:.0f} % (test) and {100 * ratio[1]:.0f} % (unseen) as many pixels as the evaluated "
             "ones; `train.loss_region trusted` trains on it. Median L1 over frames (mm) and IT/OT:", "",
             "| against the aligned HQ, trusted region | test: L1 | test: IT/OT | unseen: L1 | unseen: IT/OT |",
             "| --- | --- | --- | --- | --- |"]
    for label, where in rows(metrics, TARGET_TRUSTED):
        lines.append(f"| {label} | " + " | ".join(
            cell for _, section in splits(metrics) for figures in [methods(section, TARGET_TRUSTED)[where]]
            for cell in (l1(figures), it_ot(figures, where == "deployed"))) + " |")
    return "\n".join(lines)


def results_doc(record: dict[str, Any]) -> str:
    """docs/results.md."""
    metrics = record["metrics"]
    test, unseen = metrics, metrics["unseen"]
    head = ["# Results on the default data", "",
            f"Generated by `bench/report.py` from `bench/results/demo.json`, the record of {source(record)}: the "
            "default pipeline (`kedro run`, as `make demo` runs it) on the default simulated data. Brackets are 95 % "
            "bootstrap intervals over frames. `.venv/bin/depth-denoise report` prints these figures from "
            "`data/08_reporting/metrics.json`.", "", "## Evaluation", "",
            "The baselines are tuned by `bench/baselines.py` for the validation frames' mean MSE (the quantity "
            "IT/OT compares; [benchmarks.md](benchmarks.md) has the search). The RealSense chain runs on the depth "
            "registered to color and, as Intel advises, on the D435's own depth frame before the registration "
            "(then registered as `rs.align` does).", "",
            f"On the evaluated pixels (the HQ-derived mask after its LQ refinement, both depths valid), "
            f"{len(test['test_frames'])} test frames and {len(unseen['test_frames'])} unseen-object frames: the "
            "median over frames of the per-frame L1 (mm), the mean and the median over frames of the per-frame MSE "
            "(mm²), and IT/OT = 100 · mean MSE(method) / mean MSE(input) (a ratio of means over frames: the share "
            "of the input's squared error left).", ""]
    table = ["| against the aligned HQ depth | test: L1 | test: MSE mean / median | test: IT/OT | unseen: L1 | "
             "unseen: MSE mean / median | unseen: IT/OT |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for label, where in rows(metrics):
        cells = []
        for _, section in splits(metrics):
            figures = methods(section)[where]
            cells += [l1(figures), f"{figures['mse']['mean']:.1f} / {figures['mse']['median']:.1f}",
                      it_ot(figures, where == "deployed")]
        table.append(f"| {label} | " + " | ".join(cells) + " |")

    points, from_network = learned(test)
    unseen_points, unseen_network = learned(unseen)
    gain = [f"**How much of the gain is learned**: the deployed chain leaves {test['deployed']['it_ot_percent']:.1f} "
            "% of the input's squared error on the test split, the same chain without the network's correction "
            f"{test['ablations']['fine_band_only']['it_ot_percent']:.1f} %: {from_network} of its {points} IT/OT "
            f"points come from the network (on the unseen objects {unseen_network} of {unseen_points}). Paired over "
            "the same frames (deployed − other, mean over frames of the per-frame difference, 95 % bootstrap "
            f"interval), the deployed chain {beats(metrics)}.", "",
            "| deployed − | test: MSE (mm²) | test: L1 (mm) | unseen: MSE (mm²) | unseen: L1 (mm) |",
            "| --- | --- | --- | --- | --- |"]
    for label, name in PAIRED:
        if name not in test["deployed"]["vs"]:
            continue
        cells = []
        for _, section in splits(metrics):
            vs = section["deployed"]["vs"][name]
            cells += [paired(vs["mse_diff_mean"], vs["mse_diff_ci95"], 1),
                      paired(vs["l1_diff_mean"], vs["l1_diff_ci95"], 2)]
        gain.append(f"| {label} | " + " | ".join(cells) + " |")

    floor = test["target_floor"]
    against_truth = test["deployed"]["ground_truth"]["it_ot_percent"]
    floor_text = [f"**The floor**: the aligned HQ depth is not the truth. On the same pixels it differs from the "
                  f"simulated truth by {floor['mse']['mean']:.0f} mm² (mean over frames; median L1 "
                  f"{floor['l1']['median']:.1f} mm): small almost everywhere and large at depth steps, where a "
                  "pixel may take the other surface's depth (on the trusted region, which leaves the steps out, "
                  f"{test[TARGET_TRUSTED]['target_floor']['it_ot_percent']:.1f} %). Scored against the aligned HQ "
                  "the truth itself leaves "
                  f"{floor['it_ot_percent']:.0f} % of the input's squared error; against the truth (the table below) "
                  f"the deployed chain leaves {against_truth:.1f} %."]
    regions = ["**Where the error is**: the edge band (pixels within 2 px of a depth edge of the aligned HQ or of "
               "the mask's border) and the interior, by split: the share of the pixels and of the input's squared "
               "error, and each method's IT/OT there.", "",
               "| region | pixels | input's squared error | deployed | `fine_band_only` | `network_no_band` | "
               "bilateral | RealSense chain | RealSense chain, native | the paper's chain |",
               "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, section in splits(metrics):
        for region, values in section["regions"].items():
            it_ots = values["it_ot_percent"]
            cells = ["" if it_ots.get(key) is None else f"{it_ots[key]:.1f} %" for key in REGION_COLUMNS]
            regions.append(f"| {name}: {region} | {100 * values['pixel_share']:.0f} % | "
                           f"{100 * values['input_squared_error_share']:.0f} % | " + " | ".join(cells) + " |")

    truth_table = ["Against the noise-free ground truth, on the same pixels (median L1 over frames, IT/OT), and on "
                   "the whole true mask:", "",
                   "| against the ground truth | test: L1 (mm) | test: IT/OT | unseen: L1 (mm) | unseen: IT/OT |",
                   "| --- | --- | --- | --- | --- |"]
    for label, where in (("input", "input"), *TRUTH):
        truth_table.append(f"| {label} | " + " | ".join(
            cell for _, section in splits(metrics) for figures in [methods(section, GROUND_TRUTH)[where]]
            for cell in (l1(figures), it_ot(figures))) + " |")
    whole = [("input, whole true mask", "input"), ("the paper's chain, whole true mask", "prediction"),
             ("deployed, whole true mask", "deployed"), ("`no_refinement`, whole true mask", "ablations/no_refinement")]
    for label, where in whole:
        if all(where in methods(section, GROUND_TRUTH_FULL) for _, section in splits(metrics)):
            truth_table.append(f"| {label} | " + " | ".join(
                cell for _, section in splits(metrics) for figures in [methods(section, GROUND_TRUTH_FULL)[where]]
                for cell in (l1(figures), it_ot(figures))) + " |")
    head_gain = [section.get(GROUND_TRUTH_FULL, {}).get("deployed", {}).get("vs", {}).get("no_refinement")
                 for _, section in splits(metrics)]
    if all(head_gain):
        truth_table += ["", "On the whole true mask, edges included, what the refinement head adds (deployed − "
                        "`no_refinement`, per-frame MSE, mean over frames with its paired 95 % interval): test "
                        f"{paired(head_gain[0]['mse_diff_mean'], head_gain[0]['mse_diff_ci95'], 1)} mm², unseen "
                        f"{paired(head_gain[1]['mse_diff_mean'], head_gain[1]['mse_diff_ci95'], 1)} mm²."]
    iou = ("The LQ-only mask's IoU against the true mask, mean over frames: "
           f"{test['deployed']['mask_iou_ground_truth']['mean']:.3f} (test) and "
           f"{unseen['deployed']['mask_iou_ground_truth']['mean']:.3f} (unseen); against the HQ-derived mask "
           f"{test['deployed']['mask_iou']['mean']:.3f} and {unseen['deployed']['mask_iou']['mean']:.3f}.")
    iou += " " + left_out(metrics)

    paper = ["**Beside the paper**: its Table (real D435 and Zivid data, its UNet) against `paper_protocol` (the "
             "input, the paper's chain and the target area-resized to half our evaluated frames' resolution, as the "
             "original evaluation scored at its network's scale; mean MSE over frames):", "",
             "| | input MSE (mm²) | prediction MSE (mm²) | IT/OT |", "| --- | --- | --- | --- |",
             "| the paper | 261.17 | 103.74 | 39.72 % |"]
    for name, section in splits(metrics):
        protocol = section["paper_protocol"]
        paper.append(f"| ours, `paper_protocol`, {'test' if name == 'test' else 'unseen objects'} | "
                     f"{protocol['input']['mse']['mean']:.2f} | {protocol['prediction']['mse']['mean']:.2f} | "
                     f"{it_ot(protocol['prediction'])} |")

    tail = ["## What the network sees (`train.input_mask`)", "",
            "`bench/input_mask.py` trains and evaluates each `train.input_mask` mode (`hq`, `lq`, `none`) on "
            "`make demo`'s data, one tracked run each (the experiment `bench_input_mask` of the project's MLflow "
            "store), and reads their figures back from the runs: IT/OT and median L1 of the paper's chain and of the "
            "deployed chain on both splits, in [benchmarks.md](benchmarks.md#benchinput_maskpy-input_mask). The "
            "configured mode runs last, so `data/` ends as `make demo` left it.", "",
            "## Latency", "",
            "`bench/predict.py` times the deployed chain on one LQ frame of 1280x720 and one of 1920x1080 (the "
            "median of 10 runs, untrained weights: the time does not depend on them), the conf/base model, the same "
            "without its refinement head and the paper's, PyTorch and onnxruntime, one and two threads, with the "
            "LQ-only mask and the network alone; the whole chain is what `depth-denoise predict` runs per frame (with "
            "onnxruntime, conf/base's network runs its coarse part on one thread fewer while another thread computes "
            "the LQ-only mask, which that part does not read). The "
            "refinement head runs on the LQ-only mask's bounding box, so its cost follows the objects' size: the frame "
            "timed is the one of median box among the simulated rig's first 12, and the chain with the head on the "
            "whole frame (`predict.mask none`) is timed too. Its figures, with the commit and machine they come "
            "from: [benchmarks.md](benchmarks.md#benchpredictpy-predict)."]
    blocks = ["\n".join(head + table), "\n".join(gain), "\n".join(floor_text), "\n".join(regions),
              *([trusted_block(metrics)] if TARGET_TRUSTED in metrics else []), "\n".join(truth_table), iou,
              "\n".join(paper), "\n".join(tail)]
    return "\n\n".join(blocks) + "\n"
