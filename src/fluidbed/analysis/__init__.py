"""The paper's analyses (Section 5): statistics, residence time, bubbles, correlations."""
