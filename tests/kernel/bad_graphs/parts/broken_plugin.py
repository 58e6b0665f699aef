"""A plugin whose import fails (used by tests/bad_graphs/plugin_fails_to_import.yaml)."""

import no_such_driver  # noqa: F401
