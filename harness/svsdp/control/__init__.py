"""The C99 control library through its cffi bindings (double and float builds) and the
controller designed from the plant parameters."""
