"""The random rigs' seeds, drawn once per run in the process that collects the tests (with
pytest-xdist, the controller: its workers inherit them and so collect the same test ids)."""

import os
import secrets

# Rigs drawn per board type each run (two per board type, with the one of
# test_calibration.py's model test, which is a chessboard's).
RIGS_PER_BOARD = {"charuco": 2, "chessboard": 1}


def pytest_configure(config):
    if hasattr(config, "workerinput"):  # an xdist worker: the controller drew them
        return
    for kind, n in RIGS_PER_BOARD.items():
        os.environ.setdefault(f"SW_CALIB_{kind.upper()}_SEEDS", " ".join(str(secrets.randbelow(2**31)) for _ in range(n)))
