"""seqq: sequential Q-learning with knowledge sharing for cooperative robots.

The library holds the concepts of Song et al. (2014), each in its own module, in plain
Python and numpy: sensing (:mod:`seqq.sensing`), the behaviours database
(:mod:`seqq.knowledge`), Q-learning (:mod:`seqq.learning`), expertise and weighted
strategy sharing (:mod:`seqq.sharing`) and the pursuit world (:mod:`seqq.world`).
Mesa appears only in ``models/``.
"""

__version__ = "0.1.0"
