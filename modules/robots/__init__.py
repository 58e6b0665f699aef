"""Robots: the e-puck simulator, visual filtering and the virtual robot head (paper section 3)."""
