"""svsdp: harness, simulator bindings and analysis tools for the SvSDP drive."""
