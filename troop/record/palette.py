"""Colours shared by every output format, so a group looks the same in Foxglove and Rerun."""

import numpy as np

GROUP_COLOURS = np.array(  # matplotlib's tab10, as 8-bit RGB
    [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ],
    dtype=np.uint8,
)


def group_colour(group: int) -> np.ndarray:
    """(3,) uint8 RGB of a group."""
    return GROUP_COLOURS[group % len(GROUP_COLOURS)]
