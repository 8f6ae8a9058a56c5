"""Mesa models built on seqq."""
