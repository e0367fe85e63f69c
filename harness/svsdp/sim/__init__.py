"""Simulation: the plant simulator (cffi binding), its parameters and scenarios, open- and
closed-loop runs, and the valve-controlled baseline drive."""
