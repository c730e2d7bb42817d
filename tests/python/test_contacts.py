"""Foot contacts by the per-foot floor and horizontal speed (training/retarget/contacts.py; the
same clips and answers as tests/web/contacts.test.ts)."""

import numpy as np

from training.retarget.contacts import detect_contacts, percentile

FRAMES, FRAME_TIME = 60, 1.0 / 30.0


def standing(left_y: float, right_y: float) -> np.ndarray:
    """Both feet still, 20 cm apart, at their own heights → feet [F, 2, 3]."""
    feet = np.zeros((FRAMES, 2, 3))
    feet[:, 0] = [10.0, left_y, 0.0]
    feet[:, 1] = [-10.0, right_y, 0.0]
    return feet


def test_a_foot_standing_lower_than_the_other_lifts_neither_out_of_contact():
    # 8 cm apart: the lowest ankle of both feet put the left 3 cm above the 5 cm band
    assert detect_contacts(standing(12.0, 4.0), FRAME_TIME) == [(0, 0, FRAMES - 1), (1, 0, FRAMES - 1)]


def test_one_foots_brief_dip_moves_neither_floor():
    feet = standing(8.0, 8.0)
    feet[20:22, 1, 1] = -3.0  # 2 of 60 frames (under the 5th percentile) 11 cm down, straight down and up
    assert detect_contacts(feet, FRAME_TIME) == [(0, 0, FRAMES - 1), (1, 0, FRAMES - 1)]
    feet[20:24, 1, 1] = -3.0  # 4 frames: now the right foot's floor, and its stance 11 cm above it
    assert detect_contacts(feet, FRAME_TIME) == [(0, 0, FRAMES - 1), (1, 20, 23)]


def test_only_horizontal_speed_counts():
    feet = standing(2.0, 2.0)
    t = np.arange(FRAMES)
    feet[:, 0, 1] = 2.0 + 2.0 * np.sin(2 * np.pi * t / 8)  # up to 1.4 cm/frame, only vertically: planted
    feet[:, 1, 0] = -10.0 + 1.5 * t  # 1.5 cm/frame along the floor: sliding, never planted
    assert detect_contacts(feet, FRAME_TIME) == [(0, 0, FRAMES - 1)]


def test_the_floor_percentile_is_numpys_linear_one():
    values = np.random.default_rng(3).normal(size=101)
    for q in (0.0, 5.0, 37.5, 100.0):
        assert percentile(values, q) == np.percentile(values, q)
