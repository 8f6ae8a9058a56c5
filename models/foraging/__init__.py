"""Cooperative foraging on Mesa's grid, built on the public toolkit only (:mod:`seqq.toolkit`)."""

from models.foraging.agents import Forager
from models.foraging.model import PARAMETERS, ForagingModel

__all__ = ["PARAMETERS", "Forager", "ForagingModel"]
