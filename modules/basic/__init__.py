"""Basic signal modules, like Ikaros's: sources, arithmetic, delay, printing."""
