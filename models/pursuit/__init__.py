"""The paper's pursuit experiment: predators learn to follow and surround preys.

The names below are imported on first use (:func:`seqq.lazy.lazy_exports`): reading results
(``models.pursuit.experiment``) does not load Mesa or the compiled kernel.
"""

from typing import TYPE_CHECKING

from seqq.lazy import lazy_exports

if TYPE_CHECKING:
    from models.pursuit.agents import Predator, Prey
    from models.pursuit.model import PARAMETERS, PursuitModel

__all__ = ["PARAMETERS", "Predator", "Prey", "PursuitModel"]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "PARAMETERS": "models.pursuit.model",
        "Predator": "models.pursuit.agents",
        "Prey": "models.pursuit.agents",
        "PursuitModel": "models.pursuit.model",
    },
)
