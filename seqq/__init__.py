"""seqq: sequential Q-learning with knowledge sharing for cooperative robots.

The library holds the concepts of Song et al. (2014), each in its own module, in plain
Python and numpy: sensing (:mod:`seqq.sensing`), the behaviours database
(:mod:`seqq.knowledge`; its file format :mod:`seqq.knowledge_file`, warm starts
:mod:`seqq.persist`), Q-learning (:mod:`seqq.learning`), expertise and weighted strategy
sharing (:mod:`seqq.sharing`), the algorithms (:mod:`seqq.learners`; their state in arrays
while a model steps, eqs. (3) and (11) compiled: :mod:`seqq.learner_store`), K's guidance
(:mod:`seqq.guidance`), the continuous arena (:mod:`seqq.arena`, :mod:`seqq.surround`),
portable floating point (:mod:`seqq.fpmath`) and the parameter table (:mod:`seqq.params`);
two helpers for packages built on it: names imported on first use or moved (:mod:`seqq.lazy`) and
letting a finished Mesa model go (:mod:`seqq.lifetime`).

Mesa appears in the toolkit (:mod:`seqq.toolkit`, the pieces for your own models), in the
experiment tooling (:mod:`seqq.experiments`: sweeps, reports, the reproduction, the command
line) and in ``models/``. :mod:`seqq.batch` and :mod:`seqq.sweepfile`, the sweep names' old
place, still give them for one release, with a ``DeprecationWarning``.
"""

import warnings

__version__ = "0.1.0"

# Mesa 3.3.1's ComponentsView trips Solara's rules-of-hooks check when mesa.visualization is
# imported (Mesa's code; gone in Mesa 3.4): that one warning only (seqq.mesa_compat says more).
warnings.filterwarnings(
    "ignore",
    message=r".*mesa[/\\]visualization[/\\]solara_viz\.py:\d+: ComponentsView: "
    r"`use_state` found despite early return",
    category=UserWarning,
    module=r"solara\.validate_hooks",
)
