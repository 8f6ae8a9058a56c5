"""The paper's pursuit experiment: predators learn to follow and surround preys."""

from models.pursuit.agents import Predator, Prey
from models.pursuit.model import PARAMETERS, PursuitModel

__all__ = ["PARAMETERS", "Predator", "Prey", "PursuitModel"]
