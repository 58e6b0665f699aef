"""Attention: the event-predicting AttentiveTracker (paper section 2.1) and baseline trackers."""
