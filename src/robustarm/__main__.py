"""``python -m robustarm``: the ``robustarm`` command (:mod:`robustarm._entry`)."""

from ._entry import run

if __name__ == "__main__":
    run()
