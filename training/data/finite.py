"""Refusing NaN and infinity where motion leaves the program (web/src/skeleton/finite.ts):
the first non-finite number of an array, named by the caller's description of its index,
raises a NonFiniteError, e.g. `retargeted clip: frame 12, joint Neck (rotation x) is NaN`."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import NonFiniteError
from ..jsonio import non_finite_word


def refuse_non_finite(where: str, values: np.ndarray, describe: Callable[..., str]) -> None:
    """Raises NonFiniteError for the first non-finite entry of `values` (in C order), named by
    describe(*its index), e.g. describe(frame, channel) = 'frame 12, joint Neck (Zrotation)'."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        index = tuple(int(i) for i in np.unravel_index(bad[0], values.shape))
        raise NonFiniteError(f"{where}: {describe(*index)} is {non_finite_word(values[index])}")


def finite_local(
    names: list[str], rotations: np.ndarray, translations: np.ndarray, where: str
) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations [F, J, 4] (w, x, y, z) and translations [F, J, 3], unchanged when every
    number is finite."""
    refuse_non_finite(where, rotations, lambda f, j, k: f"frame {f + 1}, joint {names[j]} (rotation {'wxyz'[k]})")
    refuse_non_finite(where, translations, lambda f, j, k: f"frame {f + 1}, joint {names[j]} (translation {'xyz'[k]})")
    return rotations, translations
