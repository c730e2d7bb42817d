"""The missing-pair diagnosis (training/chmm/diagnose.py) counts what it says: clips sent to the
other content's model of their own style, and the control with the own style taken from both."""

import numpy as np

from training.chmm.diagnose import _groups


def test_counts_of_a_clip_that_goes_to_the_other_contents_model_of_its_style():
    # clip 0: (content 0, style 1), missing, best model (1, 1) but (0, 2) beats (1, 0) and (1, 2)
    # clip 1: (content 1, style 0), seen, best model its own (1, 0)
    scores = np.array(
        [[[-9.0, -np.inf, -5.0], [-8.0, -1.0, -7.0]], [[-6.0, -4.0, -9.0], [-2.0, -5.0, -3.0]]]
    )  # [K, C, S]
    out = _groups(scores, np.array([10.0, 10.0]), np.array([0, 1]), np.array([1, 0]), np.array([True, False]))
    missing, seen = out["missing"], out["seen"]
    assert missing["content"] == {"correct": 0, "total": 1} and missing["style"] == {"correct": 1, "total": 1}
    assert missing["to_other_content_own_style"] == {"correct": 1, "total": 1}
    assert missing["control_content"] == {"correct": 1, "total": 1}  # without style 1 anywhere, (0, 2) wins
    assert missing["median_margin_per_frame"] == (-1.0 - -5.0) / 10
    assert seen["content"] == {"correct": 1, "total": 1} and seen["to_other_content_own_style"]["correct"] == 0
    assert seen["control_content"] == {"correct": 1, "total": 1}  # without style 0: (1, 2) at −3 beats (0, 1) at −4
