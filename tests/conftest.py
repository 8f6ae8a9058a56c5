"""Test options: long checks are marked ``slow`` and run with ``--slow`` (``make test`` does);
``--engine mesa`` runs every model built with the default engine on the Mesa agents' Python
methods instead (``make test`` runs the suite that way too).
"""

from __future__ import annotations

import dataclasses
import os

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--slow",
        action="store_true",
        default=os.environ.get("SEQQ_SLOW") == "1",
        help="also run the tests marked slow (or set SEQQ_SLOW=1)",
    )
    parser.addoption(
        "--engine",
        choices=("auto", "fast", "mesa"),
        default="auto",
        help="the engine of every PursuitModel built without one (default: auto, the model's)",
    )


def pytest_configure(config: pytest.Config) -> None:
    """The ``--engine`` option, as the default of the model's ``engine`` parameter.

    Set before the tests are collected, so the app's inputs show it too. Models built in
    worker processes (``mesa.batch_run``, executors) keep the model's own default.
    """
    engine = config.getoption("--engine")
    if engine != "auto":
        from models.pursuit import model
        from seqq.params import keyword_signature

        param = model.PARAMETERS["engine"]
        model.PARAMETERS["engine"] = dataclasses.replace(param, default=engine)
        model.PursuitModel.__init__.__kwdefaults__["engine"] = engine
        model.PursuitModel.__signature__ = keyword_signature(model.PARAMETERS)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --slow (make test does)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
