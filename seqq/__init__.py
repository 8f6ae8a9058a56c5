"""seqq: sequential Q-learning with knowledge sharing for cooperative robots.

The library holds the concepts of Song et al. (2014), each in its own module, in plain
Python and numpy: sensing (:mod:`seqq.sensing`), the behaviours database
(:mod:`seqq.knowledge`), Q-learning (:mod:`seqq.learning`), expertise and weighted
strategy sharing (:mod:`seqq.sharing`), the algorithms (:mod:`seqq.learners`), K's guidance
(:mod:`seqq.guidance`), the continuous arena (:mod:`seqq.arena`, :mod:`seqq.surround`) and
portable floating point (:mod:`seqq.fpmath`). Mesa appears only in the toolkit
(:mod:`seqq.toolkit`, for your own models) and in ``models/``.
"""

__version__ = "0.1.0"
