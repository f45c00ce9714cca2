"""``playcall evaluate``: simulated missions with uncertain classifiers, their metrics with
confidence intervals, and the effect of ``confirm:`` (docs/evaluate.md)."""
