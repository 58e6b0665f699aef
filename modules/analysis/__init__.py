"""Analysis: figure reproduction and prediction-error measures."""
