"""Typed parameter sections: unknown, misspelled and missing keys are named."""

import pytest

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
