"""The recorder helpers: whose cost vectors are recorded."""

import numpy as np
from troop.recorder import cost_vehicles

from troop.config import CostsConfig, CostSelection


def test_all_first_and_listed_selections():
    assert cost_vehicles(CostsConfig(vehicles=CostSelection.all), 5).tolist() == [0, 1, 2, 3, 4]
    assert cost_vehicles(CostsConfig(vehicles=CostSelection.first, first=3), 5).tolist() == [
        0,
        1,
        2,
    ]
    assert cost_vehicles(CostsConfig(vehicles=CostSelection.first, first=8), 5).tolist() == list(
        range(5)
    )
    listed = CostsConfig(vehicles=CostSelection.listed, listed=[4, 0, 4])
    assert cost_vehicles(listed, 5).tolist() == [0, 4]
    assert cost_vehicles(CostsConfig(vehicles=CostSelection.listed), 5).dtype == np.intp
