"""``python -m seqq``: the ``seqq`` command (:mod:`seqq.experiments.cli`)."""

import sys

from seqq.experiments.cli import main

if __name__ == "__main__":  # not in the processes that multiprocessing's spawn starts
    sys.exit(main())
