"""What the reports call the algorithms, and the questions the ablation asks of them.

Report content, beside the learners' own table of algorithms
(:data:`seqq.learners.ALGORITHMS`): the legends of the figures and the pairs the sweep
reports compare. Until issue 25 these lived in :mod:`seqq.learners`; the old names still
work for one release, with a DeprecationWarning.
"""

from __future__ import annotations

__all__ = ["ABLATION", "LABELS"]

#: What each algorithm is, in a few words (the reports' legends).
LABELS: dict[str, str] = {
    "improved": "improved (sequential, K, WSS)",
    "conventional": "conventional (independent)",
    "shared_table": "shared table (Tan 1993)",
    "shared_kb": "shared table + K",
    "shared_kb_wss": "team table + K + WSS",
}
#: The comparisons the ablation makes: (variant, reference, the question the pair answers).
#: The first pair sets the paper's two algorithms side by side; each later one adds one step.
ABLATION: tuple[tuple[str, str, str], ...] = (
    ("improved", "conventional", "Is the improved algorithm faster than conventional?"),
    ("shared_table", "conventional", "Does one shared table help?"),
    ("shared_kb", "shared_table", "Does the knowledge base K help (on a shared table)?"),
    ("shared_kb_wss", "shared_kb", "Does weighted strategy sharing add to K?"),
    ("improved", "shared_kb_wss", "Does the sequential order add to K and WSS?"),
)
