"""Results: the store (layout, atomic writes, summaries, figures), provenance, metrics, claims,
compare, plots."""
