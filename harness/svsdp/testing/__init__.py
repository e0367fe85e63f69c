"""Testing on the svsdp stack: the pytest plugin, the acceptance criteria, svsdp-runtime
in a test."""
