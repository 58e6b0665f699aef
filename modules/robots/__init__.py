"""Robots: the e-puck simulator, visual filtering, the virtual robot head and cooperative fusion (paper section 3)."""
