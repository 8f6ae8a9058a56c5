"""Benchmarks of seqq: ``python -m benchmarks.bench`` (see docs/performance.md)."""
