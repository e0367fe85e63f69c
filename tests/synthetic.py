"""For tests that step the controller on synthetic measurements (held still,
or the reference fed back as the position) instead of a plant: no real drive
and cylinder behave like that, so the drive-speed model and the position
cross-check (tests/test_safety.py tests them) are set out of reach."""
QUIET_MONITORS = {"supervisor.speed_deviation": 1e9, "supervisor.crosscheck_speed_min": 1e9}
