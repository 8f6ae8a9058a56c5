"""The experiment tooling: sweeps, sweep files, reports, the reproduction and the command line.

It runs any seqq model (:mod:`seqq.toolkit`) many times and reads the results:

- :mod:`seqq.experiments.batch`: parameter sweeps in the manner of ``mesa.batch_run``, written to
  a folder run by run (resumable, on local processes or Dask);
- :mod:`seqq.experiments.sweepfile`: sweeps declared in TOML (the files in ``batch/``);
- :mod:`seqq.experiments.stats`: the statistics of the reports (bootstrap CIs, Mann-Whitney);
- :mod:`seqq.experiments.experiment`: a model's experiment (its sweeps, figures and claims),
  declared in ``models/<name>/experiment.py``;
- :mod:`seqq.experiments.report`, :mod:`seqq.experiments.figures` and
  :mod:`seqq.experiments.sweep_report`: reports with figures and verdicts;
- :mod:`seqq.experiments.reproduce`: an experiment's reproduction (the paper's by default);
- :mod:`seqq.experiments.sisl`: seqq's learners against a random policy on PettingZoo's SISL
  pursuit (``seqq sisl``);
- :mod:`seqq.experiments.cli`: the ``seqq`` command.
"""
