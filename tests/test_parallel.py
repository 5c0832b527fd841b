import pytest

from depth_denoise.parallel import ordered_map, resolve_workers


def square(value: int) -> int:
    return value * value


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_back_in_input_order(workers):
    assert list(ordered_map(square, range(20), workers)) == [v * v for v in range(20)]


def test_workers_are_checked():
    assert resolve_workers(3) == 3
    assert resolve_workers(None) >= 1
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="dataset.workers"):
            resolve_workers(bad)
