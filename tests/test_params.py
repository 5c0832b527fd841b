"""Typed parameter sections: unknown, misspelled and missing keys are named."""

import pytest

from depth_denoise.calibration import CalibrationParams
from depth_denoise.masking import MaskParams
from depth_denoise.model.params import TrainParams
from tests.helpers import parameters


def test_a_misspelled_key_is_named_with_the_closest_known_one():
    train = parameters("train")
    with pytest.raises(ValueError, match=r"parameter train.max_epoch is not known \(did you mean max_epochs\?\)"):
        TrainParams.from_params({**train, "max_epoch": 3})
    with pytest.raises(ValueError, match=r"train.model.chanels is not known \(did you mean channels\?\)"):
        TrainParams.from_params({**train, "model": {**train["model"], "chanels": 8}})
    with pytest.raises(ValueError, match="parameter train.seed is missing"):
        TrainParams.from_params({k: v for k, v in train.items() if k != "seed"})


def test_sections_become_typed_values():
    params = TrainParams.from_params(parameters("train"))
    assert params.model.channels == parameters("train")["model"]["channels"]
    assert params.model.arguments()["loss"] == params.model.loss


def test_a_flag_must_be_true_or_false_in_every_section():
    train = parameters("train")
    with pytest.raises(ValueError, match="parameter train.online_augmentation must be true or false, got 1"):
        TrainParams.from_params({**train, "online_augmentation": 1})
    with pytest.raises(ValueError, match="parameter train.model.residual must be true or false, got 'yes'"):
        TrainParams.from_params({**train, "model": {**train["model"], "residual": "yes"}})


@pytest.mark.parametrize("value", [-1.0, "6", None])
def test_the_detail_threshold_must_be_a_number_of_at_least_0_mm(value):
    train = parameters("train")
    with pytest.raises(ValueError, match=f"parameter train.detail_threshold_mm must be a number >= 0, got {value!r}"):
        TrainParams.from_params({**train, "detail_threshold_mm": value})


@pytest.mark.parametrize("value", [float("nan"), -1, 0, "abc", True])
def test_the_learning_rate_must_be_a_finite_number_above_0(value):
    train = parameters("train")
    with pytest.raises(ValueError, match=r"parameter train.model.learning_rate must be a number > 0, got"):
        TrainParams.from_params({**train, "model": {**train["model"], "learning_rate": value}})


def test_hints_are_enforced_by_the_shared_parser_with_the_section_path():
    train = parameters("train")
    with pytest.raises(ValueError, match=r"parameter train.model.channels must be an integer >= 1, got 2.5"):
        TrainParams.from_params({**train, "model": {**train["model"], "channels": 2.5}})
    with pytest.raises(ValueError, match=r"parameter train.model.optimizer must be one of \('rmsprop', 'adam'\)"):
        TrainParams.from_params({**train, "model": {**train["model"], "optimizer": "sgd"}})
    with pytest.raises(ValueError, match=r"parameter train.model.loss must be one of \('l1', 'l2', 'huber'\)"):
        TrainParams.from_params({**train, "model": {**train["model"], "loss": "l3"}})
    mask = parameters("dataset")["mask"]
    with pytest.raises(ValueError, match=r"parameter dataset.mask.voxel_m must be a number > 0, got 'abc'"):
        MaskParams.from_params({**mask, "voxel_m": "abc"})
    calibration = parameters("dataset")["calibration"]
    with pytest.raises(ValueError, match=r"parameter dataset.calibration.max_rmse_mm must be a number, got 'abc'"):
        CalibrationParams.from_params({**calibration, "max_rmse_mm": "abc"})


def test_values_are_checked_not_converted():
    train = parameters("train")
    params = TrainParams.from_params({**train, "model": {**train["model"], "learning_rate": 1}, "precision": 32})
    assert params.model.learning_rate == 1 and isinstance(params.model.learning_rate, int)
    assert params.precision == 32
