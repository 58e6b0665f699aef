"""Vision: a rendered track scene, video input/output, colour and motion trackers (paper Fig. 1)."""
