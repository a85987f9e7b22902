"""Every timeout of the suite is a hang guard, never a verdict: ``patience(seconds)`` scales the seconds a
quiet machine needs by PATIENCE (``DRONETUNE_TEST_PATIENCE``, default 5), since a loaded machine of this
kind ran the whole suite 2.5 times slower than a quiet one (17 min against 7)."""
import os

PATIENCE = float(os.environ.get('DRONETUNE_TEST_PATIENCE', '5'))


def patience(seconds: float) -> float:
    """``seconds`` as long as a wait may take on a loaded machine before it counts as hung."""
    return seconds * PATIENCE
